/* emofap synth: rendering FAPs on a face image.
 *
 * FAPs -> 68 points: fapgen's linear map (fapgen/fapmap.h, ef_fapmap_apply) when one is
 * given, else the "direct" map: each FAP's own defining point(s) (fapgen/fapgen.h
 * ef_fapgen_fap_def) moved by sign * value * FAPU along its face axis, the subject's-left FAPs
 * mirrored onto their right-side partners (19->20, 21->22, 31->32, 33->34, 35->36, 37->38,
 * 53->54, 59->60, 61->62) so the face stays symmetric; the points around a FAP's own follow
 * it with fixed weights (influence zones, as MPEG-4 face animation tables: the jaw line with
 * the chin, the inner lips with the mid lips and the corners, the brow points between the
 * three brow FAPs). None of those points defines a FAP or aligns the head, so fapgen measures
 * the FAPs back exactly from the moved shape.
 *
 * 68 points -> image: a piecewise-affine warp of the neutral image over a Delaunay
 * triangulation (cv::Subdiv2D) of the mesh: the 68 points, 16 skin points that move with the
 * landmarks around them (forehead, glabella, cheeks, nasolabial region, chin), a ring of 28
 * fixed anchors around the face forced in as edges (nothing outside it moves: the background
 * stays put) and 8 image-border points (when landmarks lie slightly outside the image the box
 * grows to contain them). Every output pixel inside a displaced triangle is sampled (bilinear,
 * cv::remap) at the corresponding point of the neutral triangle, so an undisplaced shape
 * reproduces the neutral image exactly and moving one point changes only the pixels of the
 * triangles around it and the skin points that follow it.
 *
 * Appearance (synth/appearance.c, default on): the skin changes an expression brings --
 * forehead lines, furrows between the brows, nose wrinkles, the real smiles' ratio image,
 * chin boss, depressor fold, lower-lid crease, brow shade -- as gain fields over the neutral
 * texture, scaled by the FAPs fapgen reads back from the drawn points, applied before the
 * warp (zero FAPs: nothing, the neutral byte for byte). docs/rendering.md.
 *
 * The mouth and the folds (docs/rendering.md): the triangulation is computed
 * on the neutral points with the inner lips pulled apart, so no triangle joins the upper lip
 * to the lower one; the triangles of the opening itself (all three vertices on the inner lip,
 * 60..67) are dropped and, when the lips part, the inner-lip polygon is painted as a mouth
 * interior (dark cavity, teeth fixed to the skull and the jaw, gum, tongue; anti-aliased). A neutral whose mouth is
 * already open (inner-lip area > 3 % of the mouth width squared) keeps its own interior
 * triangles instead. Before warping, an upper lid raised under a lowered brow gives back the
 * rise that would squeeze the skin between them below 0.7 of its neutral height (the brow
 * covers it, render_lids.c), inner lips that crossed are met at their midpoint and each
 * triangle the target folds is unfolded by the least move of one of its points (a skin point
 * rather than a landmark, a landmark rather than a FAP's own point; render_mesh.c), what is
 * still folded then pulled toward the neutral (x 0.7 per round) until no triangle folds, so
 * extreme FAPs neither tear nor fold the face. All of it is a function of the target alone:
 * the same FAPs give the same pixels. */
#ifndef EF_SYNTH_RENDER_H
#define EF_SYNTH_RENDER_H

#include "core/image.h"
#include "core/shape.h"
#include "fapgen/fapmap.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The mesh: the 68 landmarks, EF_SYNTH_SKIN_PTS skin points that move with them (forehead,
 * glabella, cheeks, nasolabial region, chin), EF_SYNTH_RING_PTS fixed anchors on a ring around
 * the face (nothing outside it moves) and 8 fixed border points, in that order. */
#define EF_SYNTH_SKIN_PTS 16
#define EF_SYNTH_RING_PTS 28
#define EF_SYNTH_BORDER_PTS 8
#define EF_SYNTH_MESH_PTS (EF_SHAPE_N + EF_SYNTH_SKIN_PTS + EF_SYNTH_RING_PTS + EF_SYNTH_BORDER_PTS)
/* The points that may move: the landmarks and the skin points (indices below this). */
#define EF_SYNTH_MOVING_PTS (EF_SHAPE_N + EF_SYNTH_SKIN_PTS)
/* Beyond the jaw line (below the top of the outline 0..16) the background does not move: the
 * face is drawn over it, with its edge (the chin's soft edge and its shadow on the neck) in a
 * band at most this many eye distances wide beyond the drawn outline (render.c). */
#define EF_SYNTH_JAW_EDGE 0.06
/* Appearance units (synth/appearance.c, docs/rendering.md): forehead lines, glabella furrows,
 * nose wrinkles, the smile (nasolabial fold, raised cheeks, lower-lid bulge), chin boss,
 * lip-corner depressor fold, lower-lid crease, brow shade, the nasolabial furrow of a raised
 * upper lip, pressed lips, the smile's squint (the bulge under the eye, crow's feet). */
#define EF_SYNTH_APP_UNITS 11

/* What the renderer draws: geometry and the appearance changes an expression brings (wrinkles,
 * folds, bulges: the default), or geometry only. */
typedef enum { EF_SYNTH_APPEARANCE_FULL = 0, EF_SYNTH_APPEARANCE_NONE = 1 } EfSynthAppearance;


/* The 12 FAPs (obs.csv order, FAPU) -> the 68 points of neutral. map NULL = the direct map.
 * Either map is followed by the lips' shape it draws poorly (synth/render_lips.c): a raised
 * upper lip without a smile (AU 10) lifts the lip as a whole, stretched corners that do not
 * rise (AU 20) thin the lips; only points that define none of the 12 FAPs move, so fapgen
 * measures the same FAPs. Returns 0 or EF_ERR_RANGE (degenerate neutral face: its FAPU cannot
 * be measured). */
int ef_synth_fap_to_shape(const EfFapMap *map, const EfShape *neutral, const double fap12[12], EfShape *out);

/* Kernel: as ef_synth_warp_maps, but only the pixels inside the triangles are written (the
 * others keep what map_x/map_y hold). */
void ef_synth_warp_maps_into(const double *src, const double *dst, const int *tris, int n_tris, int width, int height,
                             float *map_x, float *map_y);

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
/* The neutral shape and the triangulation (n_tris x 3 indices into the EF_SYNTH_MESH_PTS mesh
 * points; pointers valid while r lives). */
const EfShape *ef_synth_renderer_neutral(const EfSynthRenderer *r);
/* 1 if the neutral's lips are apart (the inner lips enclose more than 3 % of the mouth's width
 * squared): the renders then warp the neutral's own mouth interior instead of drawing one, and
 * an expression that opens or closes the mouth looks wrong on it (a smiling photo's teeth
 * stretched into a wall, pressed lips over a smear of teeth). *ratio (may be NULL) gets that
 * area over the width squared. A neutral should have closed lips; front ends warn. */
int ef_synth_renderer_neutral_mouth_open(const EfSynthRenderer *r, double *ratio);
const int *ef_synth_renderer_triangles(const EfSynthRenderer *r, int *n_tris);
/* The mesh points (EF_SYNTH_MESH_PTS, xy interleaved): on the neutral, and as the last render
 * drew them (the neutral before any render). Either pointer may be NULL; valid while r lives. */
void ef_synth_renderer_mesh(const EfSynthRenderer *r, const double **neutral_xy, const double **drawn_xy);
/* Sets what the renders draw (default EF_SYNTH_APPEARANCE_FULL). The appearance fields of
 * the face are computed on first use. Returns 0 or an error (EF_ERR_NOMEM, EF_ERR_RANGE). */
int ef_synth_renderer_set_appearance(EfSynthRenderer *r, EfSynthAppearance mode);
EfSynthAppearance ef_synth_renderer_appearance(const EfSynthRenderer *r);
/* The appearance units' activations of the last render (0 = not shown; 1 = the unit's
 * reference strength; all 0 with EF_SYNTH_APPEARANCE_NONE), in the order of EF_SYNTH_APP_UNITS. */
void ef_synth_renderer_activations(const EfSynthRenderer *r, double act[EF_SYNTH_APP_UNITS]);
/* What the last ef_synth_renderer_shape call did to stay plausible. */
typedef struct {
    int lips_crossed;  /* inner-lip pairs that had crossed and were met at their midpoint */
    int folded_in;     /* triangles the target folded (orientation flipped vs the neutral) */
    int folded_out;    /* folded triangles left after unfolding (0 unless 40 rounds did not do) */
    int unfold_rounds; /* rounds of unfolding (least moves, then pulls toward the neutral) */
    int mouth_pixels;  /* pixels of the painted mouth interior (0: lips closed) */
    int lids_covered;  /* eye points render_lids.c moved: upper lids a lowered brow pushed
                        * down, lower lids and eye corners a raised cheek pushed up */
    int skin_kept;     /* brow, eye-corner, eyelid and lip points moved so that the skin between
                        * brow and eye and the lips' red keep part of their height (render_mesh.c) */
} EfSynthRenderStats;

/* Renders the face with its points moved to target into out (same size and channels as the
 * neutral image; caller-owned, e.g. ef_image_clone of it). Returns 0 or an error. */
int ef_synth_renderer_shape(EfSynthRenderer *r, const EfShape *target, EfImage *out);
/* The 68 points the last render drew (target after the lip and fold clamps; the neutral
 * before any render). Valid while r lives. */
const EfShape *ef_synth_renderer_drawn_shape(const EfSynthRenderer *r);
/* The clamps and the mouth interior of the last render. */
void ef_synth_renderer_stats(const EfSynthRenderer *r, EfSynthRenderStats *stats);
/* FAPs (12, FAPU) -> shape (ef_synth_fap_to_shape with map, NULL = direct) -> image. The
 * shape used is written to shape_out when non-NULL. */
int ef_synth_renderer_fap(EfSynthRenderer *r, const EfFapMap *map, const double fap12[12], EfImage *out,
                          EfShape *shape_out);

#ifdef __cplusplus
}
#endif
#endif
