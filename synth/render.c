#include "synth/render.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "adapters/cv.h"
#include "core/alloc.h"
#include "core/error.h"
#include "fapgen/fapgen.h"

/* ---------------------------------------------------------------- FAPs -> points */

/* MPEG-4 right-side partner of a subject's-left FAP (0 if none). */
static int right_partner(int id)
{
    switch (id) {
    case 19: case 21: case 31: case 33: case 35: case 37: case 53: case 59: case 61: return id + 1;
    default: return 0;
    }
}

static void move_direct(const EfFapDef *def, const EfFapu *fu, double value, EfShape *s)
{
    const double px = def->sign * value * fu->unit[def->fapu];
    /* face axes: x = (ux, uy), y = (-uy, ux) */
    const double dx = def->axis == 0 ? fu->ux * px : -fu->uy * px;
    const double dy = def->axis == 0 ? fu->uy * px : fu->ux * px;
    for (int p = 0; p < def->npts; p++) {
        s->x[def->pts[p]] += dx;
        s->y[def->pts[p]] += dy;
    }
}

int ef_synth_fap_to_shape(const EfFapMap *map, const EfShape *neutral, const double fap12[12], EfShape *out)
{
    if (map) return ef_fapmap_apply(map, neutral, fap12, out);
    EfFapu fu;
    int rc = ef_fapgen_fapu(neutral, &fu);
    if (rc) return rc;
    *out = *neutral;
    for (int k = 0; k < 12; k++) {
        const int id = ef_fapgen_fap12_ids[k];
        const EfFapDef *def = ef_fapgen_fap_def(id);
        if (def) move_direct(def, &fu, fap12[k], out);
        const int rid = right_partner(id);
        const EfFapDef *rdef = rid ? ef_fapgen_fap_def(rid) : NULL;
        if (rdef) move_direct(rdef, &fu, fap12[k], out);
    }
    return 0;
}

/* ---------------------------------------------------------------- warp */

void ef_synth_warp_maps(const double *src, const double *dst, const int *tris, int n_tris, int width, int height,
                        float *map_x, float *map_y)
{
    for (int y = 0; y < height; y++)
        for (int x = 0; x < width; x++) {
            map_x[(size_t)y * width + x] = (float)x;
            map_y[(size_t)y * width + x] = (float)y;
        }
    for (int t = 0; t < n_tris; t++) {
        const int a = tris[3 * t], b = tris[3 * t + 1], c = tris[3 * t + 2];
        const double ax = dst[2 * a], ay = dst[2 * a + 1], bx = dst[2 * b], by = dst[2 * b + 1];
        const double cx = dst[2 * c], cy = dst[2 * c + 1];
        const double det = (bx - ax) * (cy - ay) - (cx - ax) * (by - ay);
        if (fabs(det) < 1e-9) continue;
        /* the affine map dst -> src: src = A * (p - a_dst) + a_src */
        const double sax = src[2 * a], say = src[2 * a + 1];
        const double e1x = src[2 * b] - sax, e1y = src[2 * b + 1] - say;
        const double e2x = src[2 * c] - sax, e2y = src[2 * c + 1] - say;
        /* clamp in double first: a wild target (huge FAPs) must not overflow the int conversion */
        const double fx0 = fmax(0.0, floor(fmin(ax, fmin(bx, cx)))), fx1 = fmin(width - 1.0, ceil(fmax(ax, fmax(bx, cx))));
        const double fy0 = fmax(0.0, floor(fmin(ay, fmin(by, cy)))), fy1 = fmin(height - 1.0, ceil(fmax(ay, fmax(by, cy))));
        if (!(fx0 <= fx1) || !(fy0 <= fy1)) continue; /* outside the image (or not finite) */
        const int x0 = (int)fx0, x1 = (int)fx1, y0 = (int)fy0, y1 = (int)fy1;
        const double eps = 1e-9;
        for (int y = y0; y <= y1; y++)
            for (int x = x0; x <= x1; x++) {
                const double px = x - ax, py = y - ay;
                /* barycentric (l1 along b, l2 along c) */
                const double l1 = (px * (cy - ay) - (cx - ax) * py) / det;
                const double l2 = ((bx - ax) * py - px * (by - ay)) / det;
                if (l1 < -eps || l2 < -eps || l1 + l2 > 1 + eps) continue;
                map_x[(size_t)y * width + x] = (float)(sax + l1 * e1x + l2 * e2x);
                map_y[(size_t)y * width + x] = (float)(say + l1 * e1y + l2 * e2y);
            }
    }
}

/* ---------------------------------------------------------------- renderer */

struct EfSynthRenderer {
    EfImage *img;
    EfShape neutral;
    double src[2 * EF_SYNTH_MESH_PTS];
    double dst[2 * EF_SYNTH_MESH_PTS];
    int tris[3 * 4 * EF_SYNTH_MESH_PTS];
    int n_tris;
    float *map_x, *map_y;
};

void ef_synth_renderer_free(EfSynthRenderer *r)
{
    if (!r) return;
    ef_image_free(r->img);
    free(r->map_x);
    free(r->map_y);
    free(r);
}

/* The 8 fixed border points: corners and edge midpoints of the box [x0,x1] x [y0,y1] (the image,
 * grown to contain every landmark). */
static void border_points(double x0, double y0, double x1, double y1, double *xy)
{
    const double xm = 0.5 * (x0 + x1), ym = 0.5 * (y0 + y1);
    const double pts[EF_SYNTH_BORDER_PTS][2] = {{x0, y0}, {xm, y0}, {x1, y0}, {x1, ym}, {x1, y1}, {xm, y1}, {x0, y1}, {x0, ym}};
    for (int i = 0; i < EF_SYNTH_BORDER_PTS; i++) {
        xy[2 * i] = pts[i][0];
        xy[2 * i + 1] = pts[i][1];
    }
}

EfSynthRenderer *ef_synth_renderer_new(const EfImage *img, const EfShape *neutral)
{
    if (!img || img->type != EF_PIX_U8 || (img->channels != 1 && img->channels != 3) || img->width < 2 ||
        img->height < 2) {
        ef_error_set(EF_ERR_RANGE, "renderer: need an 8-bit gray or RGB image of at least 2x2 pixels");
        return NULL;
    }
    /* landmarks may lie a little outside the image (a chin at the bottom edge): the border
     * points then frame the union of both; far outside is an error */
    const double W = img->width - 1, H = img->height - 1;
    double x0 = 0, y0 = 0, x1 = W, y1 = H;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        const double x = neutral->x[i], y = neutral->y[i];
        if (!(x >= -0.5 * W && x <= 1.5 * W && y >= -0.5 * H && y <= 1.5 * H)) {
            ef_error_set(EF_ERR_RANGE, "renderer: landmark %d (%.1f, %.1f) is far outside the %dx%d image", i, x, y,
                         img->width, img->height);
            return NULL;
        }
        if (x < x0 + 1) x0 = fmin(x0, x - 1);
        if (y < y0 + 1) y0 = fmin(y0, y - 1);
        if (x > x1 - 1) x1 = fmax(x1, x + 1);
        if (y > y1 - 1) y1 = fmax(y1, y + 1);
    }
    x0 = floor(x0), y0 = floor(y0), x1 = ceil(x1), y1 = ceil(y1);
    EfSynthRenderer *r = ef_calloc(1, sizeof *r);
    if (!r) return NULL;
    r->neutral = *neutral;
    r->img = ef_image_clone(img);
    const size_t np = (size_t)img->width * img->height;
    r->map_x = ef_malloc_array(np, sizeof(float));
    r->map_y = ef_malloc_array(np, sizeof(float));
    if (!r->img || !r->map_x || !r->map_y) goto fail;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        r->src[2 * i] = neutral->x[i];
        r->src[2 * i + 1] = neutral->y[i];
    }
    border_points(x0, y0, x1, y1, r->src + 2 * EF_SHAPE_N);
    {
        double shifted[2 * EF_SYNTH_MESH_PTS];
        for (int i = 0; i < EF_SYNTH_MESH_PTS; i++) {
            shifted[2 * i] = r->src[2 * i] - x0;
            shifted[2 * i + 1] = r->src[2 * i + 1] - y0;
        }
        if (ef_cv_delaunay(shifted, EF_SYNTH_MESH_PTS, (int)(x1 - x0), (int)(y1 - y0), r->tris, 4 * EF_SYNTH_MESH_PTS,
                           &r->n_tris) != 0)
            goto fail;
    }
    if (r->n_tris < 1) {
        ef_error_set(EF_ERR_INTERNAL, "renderer: empty triangulation");
        goto fail;
    }
    return r;
fail:
    ef_synth_renderer_free(r);
    return NULL;
}

const EfShape *ef_synth_renderer_neutral(const EfSynthRenderer *r) { return &r->neutral; }

const int *ef_synth_renderer_triangles(const EfSynthRenderer *r, int *n_tris)
{
    *n_tris = r->n_tris;
    return r->tris;
}

int ef_synth_renderer_shape(EfSynthRenderer *r, const EfShape *target, EfImage *out)
{
    if (!out || out->width != r->img->width || out->height != r->img->height || out->channels != r->img->channels ||
        out->type != EF_PIX_U8)
        return ef_error_set(EF_ERR_RANGE, "renderer: output image must be %dx%d with %d channels", r->img->width,
                            r->img->height, r->img->channels);
    if (!ef_shape_is_finite(target)) return ef_error_set(EF_ERR_RANGE, "renderer: target shape is not finite");
    for (int i = 0; i < EF_SHAPE_N; i++) {
        r->dst[2 * i] = target->x[i];
        r->dst[2 * i + 1] = target->y[i];
    }
    memcpy(r->dst + 2 * EF_SHAPE_N, r->src + 2 * EF_SHAPE_N, 2 * EF_SYNTH_BORDER_PTS * sizeof(double));
    ef_synth_warp_maps(r->src, r->dst, r->tris, r->n_tris, r->img->width, r->img->height, r->map_x, r->map_y);
    return ef_cv_remap(ef_image_u8(r->img), r->img->width, r->img->height, r->img->channels, r->map_x, r->map_y,
                       ef_image_u8(out));
}

int ef_synth_renderer_fap(EfSynthRenderer *r, const EfFapMap *map, const double fap12[12], EfImage *out,
                          EfShape *shape_out)
{
    EfShape s;
    int rc = ef_synth_fap_to_shape(map, &r->neutral, fap12, &s);
    if (rc) return rc;
    if (shape_out) *shape_out = s;
    return ef_synth_renderer_shape(r, &s, out);
}
