/* emofap synth: rendering FAPs on a face image.
 *
 * FAPs -> 68 points: fapgen's linear map (fapgen/fapmap.h, ef_fapmap_apply) when one is
 * given, else the "direct" map: each FAP's own defining point(s) (fapgen/fapgen.h
 * ef_fapgen_fap_def) moved by sign * value * FAPU along its face axis, the subject's-left FAPs
 * mirrored onto their right-side partners (19->20, 21->22, 31->32, 33->34, 35->36, 37->38,
 * 53->54, 59->60, 61->62) so the face stays symmetric.
 *
 * 68 points -> image: a piecewise-affine warp of the neutral image over a Delaunay
 * triangulation (cv::Subdiv2D) of the neutral 68 points plus 8 image-border points (corners
 * and edge midpoints, which never move; when landmarks lie slightly outside the image the box
 * grows to contain them). Every output pixel inside a displaced triangle is
 * sampled (bilinear, cv::remap) at the corresponding point of the neutral triangle, so an
 * undisplaced shape reproduces the neutral image exactly and moving one point changes only
 * the pixels of the triangles around it. */
#ifndef EF_SYNTH_RENDER_H
#define EF_SYNTH_RENDER_H

#include "core/image.h"
#include "core/shape.h"
#include "fapgen/fapmap.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EF_SYNTH_BORDER_PTS 8
#define EF_SYNTH_MESH_PTS (EF_SHAPE_N + EF_SYNTH_BORDER_PTS)

/* The 12 FAPs (obs.csv order, FAPU) -> the 68 points of neutral. map NULL = the direct map.
 * Returns 0 or EF_ERR_RANGE (degenerate neutral face: its FAPU cannot be measured). */
int ef_synth_fap_to_shape(const EfFapMap *map, const EfShape *neutral, const double fap12[12], EfShape *out);

/* Kernel: the inverse maps of the piecewise-affine warp. For every pixel (x, y) of a
 * width x height output inside a triangle of dst (n points xy interleaved, triangles tris
 * n_tris x 3 indices), (map_x, map_y) = the same barycentric point of the triangle in src;
 * pixels outside every triangle map to themselves. map_x/map_y: width*height, caller-owned.
 * Triangles whose dst area is below 1e-9 pixel^2 are skipped. */
void ef_synth_warp_maps(const double *src, const double *dst, const int *tris, int n_tris, int width, int height,
                        float *map_x, float *map_y);

typedef struct EfSynthRenderer EfSynthRenderer;

/* A renderer for one neutral face: img (8-bit gray or RGB; copied) and its 68 points
 * (inside the image or near it: within half the image size). Triangulates once. NULL on error
 * (EF_ERR_RANGE for points far outside the image, EF_ERR_NOMEM, EF_ERR_INTERNAL). Free with ef_synth_renderer_free. */
EfSynthRenderer *ef_synth_renderer_new(const EfImage *img, const EfShape *neutral);
void ef_synth_renderer_free(EfSynthRenderer *r);
/* The neutral shape and the triangulation (n_tris x 3 indices into the 68 points followed by
 * the 8 border points; pointers valid while r lives). */
const EfShape *ef_synth_renderer_neutral(const EfSynthRenderer *r);
const int *ef_synth_renderer_triangles(const EfSynthRenderer *r, int *n_tris);
/* Renders the face with its points moved to target into out (same size and channels as the
 * neutral image; caller-owned, e.g. ef_image_clone of it). Returns 0 or an error. */
int ef_synth_renderer_shape(EfSynthRenderer *r, const EfShape *target, EfImage *out);
/* FAPs (12, FAPU) -> shape (ef_synth_fap_to_shape with map, NULL = direct) -> image. The
 * shape used is written to shape_out when non-NULL. */
int ef_synth_renderer_fap(EfSynthRenderer *r, const EfFapMap *map, const double fap12[12], EfImage *out,
                          EfShape *shape_out);

#ifdef __cplusplus
}
#endif
#endif
