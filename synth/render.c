#include "synth/render.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "adapters/cv.h"
#include "core/alloc.h"
#include "core/error.h"
#include "fapgen/fapgen.h"
#include "synth/render_internal.h"

/* ---------------------------------------------------------------- FAPs -> points */

/* MPEG-4 right-side partner of a subject's-left FAP (0 if none). */
static int right_partner(int id)
{
    switch (id) {
    case 19: case 21: case 31: case 33: case 35: case 37: case 53: case 59: case 61: return id + 1;
    default: return 0;
    }
}

/* Influence zones of the direct map, as MPEG-4 face animation tables spread a FAP over the
 * vertices around its feature point: (FAP, point, weight) for the subject's-left FAPs and the
 * midline ones; a left FAP's right partner moves the mirrored points. A FAP's own defining
 * points move with weight 1 (fapgen's definitions); none of these points defines another of
 * the 12 FAPs or is one of fapgen's stable points, so fapgen measuring the drawn shape still
 * gives the FAPs back exactly. Without them a lower lip opened by FAP 52 became a V. */
static const struct {
    short fap, pt;
    float w;
} k_influence[] = {
    /* open_jaw: the jaw line follows the chin by the hinge rule (jaw_hinge below, both maps) */
    /* eyebrows: the points between the inner, middle and outer ones */
    {31, 23, 0.5f}, {33, 23, 0.5f}, {33, 25, 0.5f}, {35, 25, 0.5f}, {37, 23, 0.5f},
    /* upper mid lip: the outer lip around 51 and the inner lip 61..63 */
    {51, 50, 0.75f}, {51, 52, 0.75f}, {51, 49, 0.35f}, {51, 53, 0.35f}, {51, 62, 1.0f}, {51, 61, 0.75f}, {51, 63, 0.75f},
    /* lower mid lip: the outer lip around 57 and the inner lip 65..67 */
    {52, 56, 0.75f}, {52, 58, 0.75f}, {52, 55, 0.35f}, {52, 59, 0.35f}, {52, 66, 1.0f}, {52, 65, 0.75f}, {52, 67, 0.75f},
    /* left lip corner (stretch and raise): the inner corner and the lips beside it */
    {53, 64, 1.0f}, {53, 53, 0.6f}, {53, 55, 0.6f}, {53, 63, 0.6f}, {53, 65, 0.6f}, {53, 52, 0.25f}, {53, 56, 0.25f},
    {59, 64, 1.0f}, {59, 53, 0.8f}, {59, 55, 0.8f}, {59, 63, 0.4f}, {59, 65, 0.4f}, {59, 52, 0.4f}, {59, 56, 0.4f},
};

/* The displacement of FAP def at value in image pixels (dx, dy). */
static void fap_displacement(const EfFapDef *def, const EfFapu *fu, double value, double *dx, double *dy)
{
    const double px = def->sign * value * fu->unit[def->fapu];
    /* face axes: x = (ux, uy), y = (-uy, ux) */
    *dx = def->axis == 0 ? fu->ux * px : -fu->uy * px;
    *dy = def->axis == 0 ? fu->uy * px : fu->ux * px;
}

/* Moves the points of FAP def (and, for the direct map's influence zones, of source_fap: the
 * left or midline FAP whose table rows apply, mirrored when mirror is set) by value. */
static void move_direct(const EfFapDef *def, const EfFapu *fu, double value, int source_fap, int mirror, EfShape *s)
{
    double dx, dy;
    fap_displacement(def, fu, value, &dx, &dy);
    for (int p = 0; p < def->npts; p++) {
        s->x[def->pts[p]] += dx;
        s->y[def->pts[p]] += dy;
    }
    for (size_t k = 0; k < sizeof k_influence / sizeof k_influence[0]; k++) {
        if (k_influence[k].fap != source_fap) continue;
        const int pt = mirror ? ef_shape_mirror(k_influence[k].pt) : k_influence[k].pt;
        s->x[pt] += k_influence[k].w * dx;
        s->y[pt] += k_influence[k].w * dy;
    }
}

/* The jaw line of a dropped jaw (AU 26/27), after either map. The mandible rotates about the
 * hinge of its condyles, in front of the ears: a point's frontal drop is its forward distance
 * from the hinge times the rotation, so the chin (FAP 3's own point 8) drops most, the body of
 * the mandible less toward its angle, and the outline above the ramus (the cheeks over the
 * zygoma, points 0-2 / 14-16) not at all; no point moves sideways (a rotation
 * about the hinge axis keeps the mandible's width; the face lengthens, it does not widen).
 * Weight w of the chin's displacement per outline point: the front of the mandible (points 6-10)
 * lies nearly as far forward of the hinge as the chin, so it drops nearly as much (the chin
 * keeps its round shape), then less toward the angle (4/12: 0.25) and the ramus (3/13: 0.05),
 * a project choice after the mandible's shape (the direct map's MPEG-4 style table before,
 * 0.85 / 0.6 / 0.35 / 0.12 from 7 to 4, made the chin a point). The learned map's FAP 3
 * row moves the whole outline down with the chin instead (0.69 of it at points 0/16, the
 * temples, and 0.1-0.13 mouth widths per unit outward at 0-4), learned from tracked outlines in
 * which the shape model's scale moves with the chin: surprise's apex (FAP 3 = 844 on
 * single_face) then dropped the cheeks' outline 14-19 px and widened the lower face by 13-15 px
 * per side at the mouth's height, bending the door beside it. Only FAP 3's part of the
 * outline is replaced (the map's outline motion from the other FAPs is kept: none in the
 * regional default map); point 8 is the map's, so fapgen measures the same 12 FAPs. */
static const float k_jaw_hinge[17] = {0, 0, 0, 0.05f, 0.25f, 0.6f, 0.85f, 0.97f, 1, 0.97f, 0.85f, 0.6f, 0.25f, 0.05f, 0, 0, 0};

static int jaw_hinge(const EfFapMap *map, const EfShape *neutral, const double fap12[12], EfShape *out)
{
    if (fap12[0] == 0.0) return 0; /* ef_fapgen_fap12_ids[0] is FAP 3 */
    double jaw_only[12] = {0};
    jaw_only[0] = fap12[0];
    EfShape j;
    if (map) {
        const int rc = ef_fapmap_apply(map, neutral, jaw_only, &j);
        if (rc) return rc;
    } else {
        j = *neutral; /* the direct map moves no outline point but 8 with FAP 3 */
    }
    const double cx = out->x[8] - neutral->x[8], cy = out->y[8] - neutral->y[8];
    for (int i = 0; i < 17; i++) {
        if (i == 8) continue;
        /* the outline's motion from the other FAPs, plus the hinge's share of the chin's */
        out->x[i] += -(j.x[i] - neutral->x[i]) + k_jaw_hinge[i] * cx;
        out->y[i] += -(j.y[i] - neutral->y[i]) + k_jaw_hinge[i] * cy;
    }
    return 0;
}

int ef_synth_fap_to_shape(const EfFapMap *map, const EfShape *neutral, const double fap12[12], EfShape *out)
{
    EfFapu fu;
    int rc = ef_fapgen_fapu(neutral, &fu);
    if (rc) return rc;
    if (map) {
        if ((rc = ef_fapmap_apply(map, neutral, fap12, out)) != 0) return rc;
    } else {
        *out = *neutral;
        for (int k = 0; k < 12; k++) {
            const int id = ef_fapgen_fap12_ids[k];
            const EfFapDef *def = ef_fapgen_fap_def(id);
            if (def) move_direct(def, &fu, fap12[k], id, 0, out);
            const int rid = right_partner(id);
            const EfFapDef *rdef = rid ? ef_fapgen_fap_def(rid) : NULL;
            if (rdef) move_direct(rdef, &fu, fap12[k], id, 1, out);
        }
    }
    /* the jaw line of a dropped jaw, and the lips' shape the maps draw poorly (AU 10, AU 20):
     * no FAP's defining point moves */
    if ((rc = jaw_hinge(map, neutral, fap12, out)) != 0) return rc;
    ef_rlips_shape(neutral, &fu, fap12, out);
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
    ef_synth_warp_maps_into(src, dst, tris, n_tris, width, height, map_x, map_y);
}

void ef_synth_warp_maps_into(const double *src, const double *dst, const int *tris, int n_tris, int width, int height,
                             float *map_x, float *map_y)
{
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
    EfImage *img;            /* the neutral image (a copy) */
    EfImage *tex;            /* the neutral with the current render's appearance */
    EfShape neutral;
    EfRFrame frame;          /* the neutral's face frame */
    double src[2 * EF_SYNTH_MESH_PTS];
    double dst[2 * EF_SYNTH_MESH_PTS];
    int tris[3 * EF_RMESH_MAX_TRIS];
    int n_tris;
    int keep_mouth_interior; /* the neutral mouth is open: warp its own interior */
    int bx0, by0, bx1, by1;  /* pixel box around the ring: nothing outside it ever moves */
    int grey_tol;            /* a grey photo in RGB: its largest chroma in the box; -1: colour */
    float *map_x, *map_y;    /* identity outside the box, kept between renders */
    /* the jaw's edge beyond the drawn outline (jaw_edge), per pixel of the ring's box: the
     * weight of the face's edge there (0: none), where it samples, and scratch */
    float *edge_w, *edge_x, *edge_y, *edge_d, *edge_a, *edge_qx, *edge_qy;
    int ex0, ey0, ex1, ey1; /* the pixels of the last render's edge (ex0 > ex1: none) */
    EfShape drawn;           /* the target after fold clamping */
    EfSynthRenderStats stats;
    EfSynthAppearance appearance;
    EfRAppearance *app;      /* the appearance units' fields (NULL with EF_SYNTH_APPEARANCE_NONE) */
    double act[EF_SYNTH_APP_UNITS];
};

void ef_synth_renderer_free(EfSynthRenderer *r)
{
    if (!r) return;
    ef_image_free(r->img);
    ef_image_free(r->tex);
    ef_rappearance_free(r->app);
    free(r->map_x);
    free(r->map_y);
    free(r->edge_w), free(r->edge_x), free(r->edge_y), free(r->edge_d), free(r->edge_a);
    free(r->edge_qx), free(r->edge_qy);
    free(r);
}

/* The 8 fixed border points: corners and edge midpoints of the box [x0,x1] x [y0,y1]. */
static void border_points(double x0, double y0, double x1, double y1, double *xy)
{
    const double xm = 0.5 * (x0 + x1), ym = 0.5 * (y0 + y1);
    const double pts[EF_SYNTH_BORDER_PTS][2] = {{x0, y0}, {xm, y0}, {x1, y0}, {x1, ym}, {x1, y1}, {xm, y1}, {x0, y1}, {x0, ym}};
    for (int i = 0; i < EF_SYNTH_BORDER_PTS; i++) {
        xy[2 * i] = pts[i][0];
        xy[2 * i + 1] = pts[i][1];
    }
}

/* The layout the mesh topology is computed on: the neutral points with the inner lips pulled
 * apart (a closed neutral mouth has its upper and lower inner lips on top of each other, and
 * Delaunay would then join the upper lip to the lower one across the future opening). */
static void opened_layout(const double *src, double *lay)
{
    static const int pairs[3][2] = {{61, 67}, {62, 66}, {63, 65}};
    /* outer-lip points facing each inner pair: (50, 58), (51, 57), (52, 56) */
    static const int outer[3][2] = {{50, 58}, {51, 57}, {52, 56}};
    memcpy(lay, src, 2 * EF_SYNTH_MESH_PTS * sizeof(double));
    double dx, dy;
    ef_rmesh_face_down(src, &dx, &dy);
    for (int k = 0; k < 3; k++) {
        const int u = pairs[k][0], l = pairs[k][1];
        const double mx = 0.5 * (src[2 * u] + src[2 * l]), my = 0.5 * (src[2 * u + 1] + src[2 * l + 1]);
        /* each inner point moves to 40 % of the way to its outer lip: it stays inside the lip */
        const double up = (mx - src[2 * outer[k][0]]) * dx + (my - src[2 * outer[k][0] + 1]) * dy;
        const double down = (src[2 * outer[k][1]] - mx) * dx + (src[2 * outer[k][1] + 1] - my) * dy;
        const double a = 0.4 * fmax(0.0, up), b = 0.4 * fmax(0.0, down);
        lay[2 * u] = mx - a * dx, lay[2 * u + 1] = my - a * dy;
        lay[2 * l] = mx + b * dx, lay[2 * l + 1] = my + b * dy;
    }
}

static double mouth_width(const double *xy) { return hypot(xy[2 * 54] - xy[2 * 48], xy[2 * 54 + 1] - xy[2 * 48 + 1]); }

/* A grey photo read as RGB (CK+'s frames, a black-and-white camera, a desaturated still): the
 * largest chroma (max - min of a pixel's channels) in the box when no pixel there exceeds
 * EF_GREY_MAX_CHROMA, else -1. The renderer draws colours of its own (the teeth's ivory, the
 * mouth's red interior, a smile's flushed cheeks, a ball's white): on a grey face they show as
 * yellow teeth and pink cheeks, so a grey neutral's renders are kept grey (keep_grey). */
#define EF_GREY_MAX_CHROMA 3

/* a pixel's chroma: the largest of its three channels minus the smallest */
static int chroma3(const uint8_t *p)
{
    const int hi = p[0] > p[1] ? (p[0] > p[2] ? p[0] : p[2]) : (p[1] > p[2] ? p[1] : p[2]);
    const int lo = p[0] < p[1] ? (p[0] < p[2] ? p[0] : p[2]) : (p[1] < p[2] ? p[1] : p[2]);
    return hi - lo;
}

static int grey_tolerance(const EfImage *img, int bx0, int by0, int bx1, int by1)
{
    if (img->channels != 3) return -1;
    const uint8_t *px = ef_image_u8(img);
    int tol = 0;
    for (int y = by0; y <= by1; y++)
        for (int x = bx0; x <= bx1; x++) {
            const uint8_t *p = px + ((size_t)y * img->width + x) * 3;
            const int c = chroma3(p);
            if (c > EF_GREY_MAX_CHROMA) return -1;
            if (c > tol) tol = c;
        }
    return tol;
}

/* Every pixel of the box whose chroma exceeds the neutral's (+1 for the interpolation's
 * rounding) becomes its luma: what the renderer painted in colour, seen by a grey camera. The
 * warped pixels are convex mixes of the neutral's, whose chroma (a seminorm) is no larger, so
 * they are left as they are: zero FAPs still give the neutral byte for byte. */
static void keep_grey(const EfSynthRenderer *r, EfImage *out)
{
    uint8_t *px = ef_image_u8(out);
    for (int y = r->by0; y <= r->by1; y++)
        for (int x = r->bx0; x <= r->bx1; x++) {
            uint8_t *p = px + ((size_t)y * out->width + x) * 3;
            if (chroma3(p) <= r->grey_tol + 1) continue;
            /* Rec. 601 weights in thousandths (an exact grey stays itself) */
            const uint8_t l = (uint8_t)((299 * p[0] + 587 * p[1] + 114 * p[2] + 500) / 1000);
            p[0] = p[1] = p[2] = l;
        }
}

EfSynthRenderer *ef_synth_renderer_new(const EfImage *img, const EfShape *neutral)
{
    if (!img || img->type != EF_PIX_U8 || (img->channels != 1 && img->channels != 3) || img->width < 2 ||
        img->height < 2) {
        ef_error_set(EF_ERR_RANGE, "renderer: need an 8-bit gray or RGB image of at least 2x2 pixels");
        return NULL;
    }
    const double W = img->width - 1, H = img->height - 1;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        const double x = neutral->x[i], y = neutral->y[i];
        if (!(x >= -0.5 * W && x <= 1.5 * W && y >= -0.5 * H && y <= 1.5 * H)) {
            ef_error_set(EF_ERR_RANGE, "renderer: landmark %d (%.1f, %.1f) is far outside the %dx%d image", i, x, y,
                         img->width, img->height);
            return NULL;
        }
    }
    EfSynthRenderer *r = ef_calloc(1, sizeof *r);
    if (!r) return NULL;
    r->neutral = *neutral;
    r->img = ef_image_clone(img);
    r->tex = ef_image_clone(img);
    const size_t np = (size_t)img->width * img->height;
    r->map_x = ef_malloc_array(np, sizeof(float));
    r->map_y = ef_malloc_array(np, sizeof(float));
    if (!r->img || !r->tex || !r->map_x || !r->map_y) goto fail;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        r->src[2 * i] = neutral->x[i];
        r->src[2 * i + 1] = neutral->y[i];
    }
    if (ef_rmesh_frame(r->src, &r->frame) != 0) goto fail;
    ef_rmesh_skin_layout(&r->frame, r->src);
    ef_rmesh_ring_layout(&r->frame, r->src);
    /* the border box: the image, grown to contain every mesh point (landmarks may lie a little
     * outside the image, a chin at the bottom edge; the ring further out) */
    double x0 = 0, y0 = 0, x1 = W, y1 = H;
    for (int i = 0; i < EF_RMESH_BORDER0; i++) {
        const double x = r->src[2 * i], y = r->src[2 * i + 1];
        if (x < x0 + 1) x0 = fmin(x0, x - 1);
        if (y < y0 + 1) y0 = fmin(y0, y - 1);
        if (x > x1 - 1) x1 = fmax(x1, x + 1);
        if (y > y1 - 1) y1 = fmax(y1, y + 1);
    }
    x0 = floor(x0), y0 = floor(y0), x1 = ceil(x1), y1 = ceil(y1);
    border_points(x0, y0, x1, y1, r->src + 2 * EF_RMESH_BORDER0);
    /* the pixels that may move: the ring's box */
    {
        double bx0 = 1e300, by0 = 1e300, bx1 = -1e300, by1 = -1e300;
        for (int k = 0; k < EF_SYNTH_RING_PTS; k++) {
            const double x = r->src[2 * (EF_RMESH_RING0 + k)], y = r->src[2 * (EF_RMESH_RING0 + k) + 1];
            bx0 = fmin(bx0, x), by0 = fmin(by0, y), bx1 = fmax(bx1, x), by1 = fmax(by1, y);
        }
        r->bx0 = (int)fmax(0, floor(bx0)), r->by0 = (int)fmax(0, floor(by0));
        r->bx1 = (int)fmin(W, ceil(bx1)), r->by1 = (int)fmin(H, ceil(by1));
    }
    r->grey_tol = grey_tolerance(img, r->bx0, r->by0, r->bx1, r->by1);
    {
        const size_t nb = (size_t)(r->bx1 - r->bx0 + 1) * (size_t)(r->by1 - r->by0 + 1);
        r->edge_w = ef_malloc_array(nb, sizeof(float)), r->edge_x = ef_malloc_array(nb, sizeof(float));
        r->edge_y = ef_malloc_array(nb, sizeof(float)), r->edge_d = ef_malloc_array(nb, sizeof(float));
        r->edge_a = ef_malloc_array(nb, sizeof(float)), r->edge_qx = ef_malloc_array(nb, sizeof(float));
        r->edge_qy = ef_malloc_array(nb, sizeof(float));
        if (!r->edge_w || !r->edge_x || !r->edge_y || !r->edge_d || !r->edge_a || !r->edge_qx || !r->edge_qy) goto fail;
        r->ex0 = 1, r->ex1 = 0;
    }
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            r->map_x[(size_t)y * img->width + x] = (float)x;
            r->map_y[(size_t)y * img->width + x] = (float)y;
        }
    /* a neutral mouth open by more than 3 % of its width squared shows its own interior (crossed
     * inner lips are a closed mouth: their inverted polygon's area must not count as open) */
    r->keep_mouth_interior = !ef_rmesh_lips_cross(r->src) &&
                             ef_rmesh_mouth_area(r->src) > 0.03 * mouth_width(r->src) * mouth_width(r->src);
    {
        double lay[2 * EF_SYNTH_MESH_PTS];
        if (r->keep_mouth_interior)
            memcpy(lay, r->src, sizeof lay);
        else
            opened_layout(r->src, lay);
        for (int i = 0; i < EF_SYNTH_MESH_PTS; i++) {
            lay[2 * i] -= x0;
            lay[2 * i + 1] -= y0;
        }
        if (ef_rmesh_triangulate(lay, (int)(x1 - x0), (int)(y1 - y0), !r->keep_mouth_interior, r->tris, &r->n_tris) != 0)
            goto fail;
    }
    memcpy(r->dst, r->src, sizeof r->dst);
    r->drawn = *neutral;
    r->appearance = EF_SYNTH_APPEARANCE_NONE;
    if (ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_FULL) != 0) goto fail;
    return r;
fail:
    ef_synth_renderer_free(r);
    return NULL;
}

int ef_synth_renderer_set_appearance(EfSynthRenderer *r, EfSynthAppearance mode)
{
    if (mode != EF_SYNTH_APPEARANCE_FULL && mode != EF_SYNTH_APPEARANCE_NONE)
        return ef_error_set(EF_ERR_RANGE, "renderer: unknown appearance mode %d", (int)mode);
    if (mode == EF_SYNTH_APPEARANCE_FULL && !r->app) {
        r->app = ef_rappearance_new(r->img, &r->neutral, &r->frame);
        if (!r->app) return ef_error_code() ? ef_error_code() : EF_ERR_NOMEM;
    }
    r->appearance = mode;
    return 0;
}

EfSynthAppearance ef_synth_renderer_appearance(const EfSynthRenderer *r) { return r->appearance; }

const EfShape *ef_synth_renderer_neutral(const EfSynthRenderer *r) { return &r->neutral; }

int ef_synth_renderer_neutral_mouth_open(const EfSynthRenderer *r, double *ratio)
{
    const double w = mouth_width(r->src);
    if (ratio) *ratio = w > 0 && !ef_rmesh_lips_cross(r->src) ? ef_rmesh_mouth_area(r->src) / (w * w) : 0.0;
    return r->keep_mouth_interior;
}

const int *ef_synth_renderer_triangles(const EfSynthRenderer *r, int *n_tris)
{
    *n_tris = r->n_tris;
    return r->tris;
}

void ef_synth_renderer_mesh(const EfSynthRenderer *r, const double **neutral_xy, const double **drawn_xy)
{
    if (neutral_xy) *neutral_xy = r->src;
    if (drawn_xy) *drawn_xy = r->dst;
}

/* Where the triangles beyond the jaw line put the outline (bg: a copy of the neutral mesh src,
 * changed at the outline points; dst: the drawn mesh): the background does not follow the face. Where the outline moves out
 * or along itself (a dropped chin, the jaw line lengthening) the face is drawn over the
 * background, as the real chin covers the neck, and the background stays where it is; only
 * where the outline moves in (the chin raised above the neutral) does the background stretch
 * in after it, by the inward part of the outline's motion, so that nothing opens between them. */
static void background_outline(const double *src, const double *dst, double *bg)
{
    const double cx = src[2 * 30], cy = src[2 * 30 + 1]; /* the nose tip: inside the outline */
    for (int i = 0; i <= 16; i++) {
        const int a = i > 0 ? i - 1 : 0, b = i < 16 ? i + 1 : 16;
        double tx = src[2 * b] - src[2 * a], ty = src[2 * b + 1] - src[2 * a + 1];
        const double tl = hypot(tx, ty);
        if (!(tl > 1e-9)) continue;
        double nx = ty / tl, ny = -tx / tl;
        if (nx * (src[2 * i] - cx) + ny * (src[2 * i + 1] - cy) < 0) nx = -nx, ny = -ny; /* outward */
        const double out = (dst[2 * i] - src[2 * i]) * nx + (dst[2 * i + 1] - src[2 * i + 1]) * ny;
        if (out < 0) bg[2 * i] = src[2 * i] + out * nx, bg[2 * i + 1] = src[2 * i + 1] + out * ny;
    }
}

/* The jaw line as a smooth curve: uniform Catmull-Rom through the outline points 0..16 of xy
 * (the end points doubled), JAW_SUB samples a span, JAW_N points in all. A real jaw is round
 * between its landmarks; the polyline through them is what the triangles give. */
#define JAW_SUB 6
#define JAW_N (16 * JAW_SUB + 1)
static void jaw_curve(const double *xy, double *out)
{
    for (int i = 0; i < 16; i++) {
        const int a = i > 0 ? i - 1 : 0, c = i + 1, d = i < 15 ? i + 2 : 16;
        for (int k = 0; k < JAW_SUB; k++) {
            const double t = (double)k / JAW_SUB, t2 = t * t, t3 = t2 * t;
            for (int ax = 0; ax < 2; ax++) {
                const double p0 = xy[2 * a + ax], p1 = xy[2 * i + ax], p2 = xy[2 * c + ax], p3 = xy[2 * d + ax];
                out[2 * (i * JAW_SUB + k) + ax] = 0.5 * (2 * p1 + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 +
                                                         (3 * p1 - p0 - 3 * p2 + p3) * t3);
            }
        }
    }
    out[2 * (JAW_N - 1)] = xy[32], out[2 * (JAW_N - 1) + 1] = xy[33];
}

/* The jaw's edge, beyond the drawn jaw line (below the top of the outline): where the
 * triangles put the still background, the face's own edge is drawn over it. The face reaches
 * the smooth curve through the drawn outline points (jaw_curve; the triangles end on the
 * polyline, a hard polygon at twice surprise's apex; where the curve runs inside the polyline
 * the triangles' face stays) and carries its edge beyond it. A pixel at signed distance s from
 * the drawn curve (+ beyond it; its nearest point q, moved by d(q) from the neutral's curve)
 * mixes over the background, in proportion to how much of d(q) crosses the curve: the neutral
 * at p - d(q) (a dropped chin's soft edge and the shadow it casts on the neck come with it),
 * weight 1 inside the curve and a smoothstep down to 0 at EF_SYNTH_JAW_EDGE eye distances
 * beyond it; and, for the part of d(q) along the curve (the jaw's sides sliding along
 * themselves), the skin 1.5 px inside the neutral's edge, 1 inside and (1 - s / 1.5)^2 beyond
 * (an antialiased edge: the neutral's edge pixels hold what was behind them, the door, a light
 * fringe over the shirt). Both fade in with the square of |d(q)| up to 1.5 px: a sub-pixel
 * motion (anger's and disgust's FAP 3 = -3) keeps the neutral's own edge (a full edge there grew
 * the jaw a 1 px rim of skin). Nothing farther than the band from the polyline. The colours are
 * mixed after the warp (jaw_edge_blend): mixing the sampling positions instead squeezed the
 * neutral's strip between the old and the new chin into the band, a dark stippled seam. Fills
 * r->edge_* and the box ex0..ey1; nothing when the outline did not move. */
static void jaw_edge(EfSynthRenderer *r)
{
    const double *s = r->src, *d = r->dst;
    r->ex0 = 1, r->ex1 = 0;
    int moved = 0;
    for (int i = 0; i <= 16 && !moved; i++) moved = d[2 * i] != s[2 * i] || d[2 * i + 1] != s[2 * i + 1];
    if (!moved) return;
    const EfRFrame *f = &r->frame;
    const double band = EF_SYNTH_JAW_EDGE * f->iod;
    const double top = fmax((d[0] - f->ox) * f->vx + (d[1] - f->oy) * f->vy, (d[32] - f->ox) * f->vx + (d[33] - f->oy) * f->vy);
    double cn[2 * JAW_N], cd[2 * JAW_N];
    jaw_curve(s, cn), jaw_curve(d, cd);
    /* which side is out: the orientation of the outline closed across the face */
    double area = 0;
    for (int i = 0; i < 16; i++) area += d[2 * i] * d[2 * i + 3] - d[2 * i + 2] * d[2 * i + 1];
    area += d[32] * d[1] - d[0] * d[33];
    const double orient = area > 0 ? 1 : -1;
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int i = 0; i < JAW_N; i++)
        x0 = fmin(x0, cd[2 * i]), x1 = fmax(x1, cd[2 * i]), y0 = fmin(y0, cd[2 * i + 1]), y1 = fmax(y1, cd[2 * i + 1]);
    const int X0 = (int)fmax(r->bx0, floor(x0 - band)), X1 = (int)fmin(r->bx1, ceil(x1 + band));
    const int Y0 = (int)fmax(r->by0, floor(y0 - band)), Y1 = (int)fmin(r->by1, ceil(y1 + band));
    if (X0 > X1 || Y0 > Y1) return;
    const int BW = r->bx1 - r->bx0 + 1;
#define EDGE_AT(x, y) ((size_t)((y) - r->by0) * BW + (size_t)((x) - r->bx0))
    for (int y = Y0; y <= Y1; y++)
        for (int x = X0; x <= X1; x++) {
            const size_t k = EDGE_AT(x, y);
            r->edge_d[k] = INFINITY, r->edge_w[k] = 0, r->edge_a[k] = 0;
        }
    /* the nearest point of the drawn curve within the band, span by span */
    for (int j = 0; j + 1 < JAW_N; j++) {
        const double ax = cd[2 * j], ay = cd[2 * j + 1], ex = cd[2 * j + 2] - ax, ey = cd[2 * j + 3] - ay;
        const double l2 = ex * ex + ey * ey;
        const int sx0 = (int)fmax(X0, floor(fmin(ax, ax + ex) - band)), sx1 = (int)fmin(X1, ceil(fmax(ax, ax + ex) + band));
        const int sy0 = (int)fmax(Y0, floor(fmin(ay, ay + ey) - band)), sy1 = (int)fmin(Y1, ceil(fmax(ay, ay + ey) + band));
        for (int y = sy0; y <= sy1; y++)
            for (int x = sx0; x <= sx1; x++) {
                const double u = l2 > 0 ? fmin(1.0, fmax(0.0, ((x - ax) * ex + (y - ay) * ey) / l2)) : 0;
                const double e = hypot(x - ax - u * ex, y - ay - u * ey);
                const size_t k = EDGE_AT(x, y);
                if (!(e < r->edge_d[k])) continue;
                const double qx = (1 - u) * (cd[2 * j] - cn[2 * j]) + u * (cd[2 * j + 2] - cn[2 * j + 2]);
                const double qy = (1 - u) * (cd[2 * j + 1] - cn[2 * j + 1]) + u * (cd[2 * j + 3] - cn[2 * j + 3]);
                const double q = hypot(qx, qy), l = sqrt(l2);
                r->edge_d[k] = (float)e;
                r->edge_x[k] = (float)qx, r->edge_y[k] = (float)qy;
                r->edge_qx[k] = (float)(ax + u * ex), r->edge_qy[k] = (float)(ay + u * ey);
                r->edge_a[k] = (float)(q > 1e-9 && l > 1e-9 ? fabs(qx * ey - qy * ex) / (q * l) : 0);
                /* the side of the curve: + outside (for the span's own line) */
                r->edge_w[k] = (float)(orient * (ex * (y - ay) - ey * (x - ax)) < 0 ? 1 : -1);
            }
    }
    int any = 0;
    for (int y = Y0; y <= Y1; y++)
        for (int x = X0; x <= X1; x++) {
            const size_t k = EDGE_AT(x, y);
            const double e = r->edge_d[k], side = r->edge_w[k], across = r->edge_a[k];
            r->edge_w[k] = 0, r->edge_a[k] = 0;
            if (!(e < band) || (x - f->ox) * f->vx + (y - f->oy) * f->vy <= top) continue;
            if (ef_rmesh_in_poly(d, 17, x, y)) continue; /* the face's own triangles */
            /* nothing farther than the band from the polyline (the background's own pixels) */
            double dl = 1e300;
            for (int i = 0; i < 16; i++) {
                const double ax = d[2 * i], ay = d[2 * i + 1], ex = d[2 * i + 2] - ax, ey = d[2 * i + 3] - ay;
                const double l2 = ex * ex + ey * ey;
                const double u = l2 > 0 ? fmin(1.0, fmax(0.0, ((x - ax) * ex + (y - ay) * ey) / l2)) : 0;
                dl = fmin(dl, hypot(x - ax - u * ex, y - ay - u * ey));
            }
            if (!(dl < band)) continue;
            /* sg: the signed distance, n: the curve's outward normal at q; w1: the skin along the
             * curve, w2: the face and its edge moved across it */
            const double dx = r->edge_x[k], dy = r->edge_y[k], sg = side > 0 ? e : -e;
            const double nx = e > 1e-9 ? (x - r->edge_qx[k]) / sg : 0, ny = e > 1e-9 ? (y - r->edge_qy[k]) / sg : 0;
            const double cov = sg <= 0 ? 1 : sg < 1.5 ? (1 - sg / 1.5) * (1 - sg / 1.5) : 0;
            const double g = sg <= 0 ? 0 : sg / band, shade = 1 - g * g * (3 - 2 * g);
            /* a sub-pixel motion (the chin raised by FAP 3 = -3: anger, disgust) leaves the
             * neutral's own edge: both fade in with |d(q)|^2 up to 1.5 px */
            const double m = fmin(1.0, (dx * dx + dy * dy) / (1.5 * 1.5));
            const double w1 = m * (1 - across) * cov, w2 = m * across * shade;
            if (!(w1 + w2 > 1e-6)) continue;
            const double s1x = x - dx - 1.5 * nx, s1y = y - dy - 1.5 * ny, s2x = x - dx, s2y = y - dy;
            r->edge_w[k] = (float)w1, r->edge_x[k] = (float)s1x, r->edge_y[k] = (float)s1y;
            r->edge_a[k] = (float)w2, r->edge_qx[k] = (float)s2x, r->edge_qy[k] = (float)s2y;
            any = 1;
        }
#undef EDGE_AT
    if (any) r->ex0 = X0, r->ey0 = Y0, r->ex1 = X1, r->ey1 = Y1;
}

/* tex's channel values at (x, y), bilinear, clamped to the image */
static void sample_bilinear(const EfImage *tex, double x, double y, double *v)
{
    const int W = tex->width, H = tex->height, ch = tex->channels;
    x = fmin(W - 1.0, fmax(0.0, x)), y = fmin(H - 1.0, fmax(0.0, y));
    const int ix = (int)fmin(W - 2.0, floor(x)), iy = (int)fmin(H - 2.0, floor(y));
    const double fx = x - ix, fy = y - iy;
    const uint8_t *p = ef_image_u8(tex) + ((size_t)iy * W + ix) * ch, *q = p + (size_t)W * ch;
    for (int c = 0; c < ch; c++)
        v[c] = (1 - fy) * ((1 - fx) * p[c] + fx * p[ch + c]) + fy * ((1 - fx) * q[c] + fx * q[ch + c]);
}

/* The jaw's edge (jaw_edge) blended over the warped image out: tex sampled where each edge
 * pixel's face (and its shadow) lies, mixed into out by their weights. */
static void jaw_edge_blend(const EfSynthRenderer *r, const EfImage *tex, EfImage *out)
{
    const int W = tex->width, ch = tex->channels, BW = r->bx1 - r->bx0 + 1;
    uint8_t *o = ef_image_u8(out);
    for (int y = r->ey0; y <= r->ey1; y++)
        for (int x = r->ex0; x <= r->ex1; x++) {
            const size_t k = (size_t)(y - r->by0) * BW + (size_t)(x - r->bx0);
            const double w1 = r->edge_w[k], w2 = r->edge_a[k];
            if (!(w1 > 0) && !(w2 > 0)) continue;
            double v1[3] = {0, 0, 0}, v2[3] = {0, 0, 0};
            if (w1 > 0) sample_bilinear(tex, r->edge_x[k], r->edge_y[k], v1);
            if (w2 > 0) sample_bilinear(tex, r->edge_qx[k], r->edge_qy[k], v2);
            uint8_t *q = o + ((size_t)y * W + x) * ch;
            for (int c = 0; c < ch; c++)
                q[c] = (uint8_t)lrint(fmin(255.0, fmax(0.0, w1 * v1[c] + w2 * v2[c] + (1 - w1 - w2) * q[c])));
        }
}

/* The inverse maps inside the ring's box: identity, then the triangles beyond the jaw line that
 * the background's outline moves, then every other triangle with a moving vertex drawn over
 * them (the others are identity already, and so is everything outside the box). */
static void warp_box(EfSynthRenderer *r)
{
    const int W = r->img->width;
    for (int y = r->by0; y <= r->by1; y++)
        for (int x = r->bx0; x <= r->bx1; x++) {
            r->map_x[(size_t)y * W + x] = (float)x;
            r->map_y[(size_t)y * W + x] = (float)y;
        }
    double bg[2 * EF_SYNTH_MESH_PTS];
    memcpy(bg, r->src, sizeof bg);
    background_outline(r->src, r->dst, bg);
    int moving[EF_RMESH_MAX_TRIS * 3], nm = 0, beyond[EF_RMESH_MAX_TRIS * 3], nb = 0;
    for (int t = 0; t < r->n_tris; t++) {
        const int *v = r->tris + 3 * t;
        const int out = ef_rmesh_tri_beyond_jaw(v);
        const double *to = out ? bg : r->dst;
        int moves = 0;
        for (int k = 0; k < 3; k++) {
            const int p = v[k];
            moves |= to[2 * p] != r->src[2 * p] || to[2 * p + 1] != r->src[2 * p + 1];
        }
        if (!moves) continue;
        if (out)
            memcpy(beyond + 3 * nb++, v, 3 * sizeof(int));
        else
            memcpy(moving + 3 * nm++, v, 3 * sizeof(int));
    }
    if (nb) ef_synth_warp_maps_into(r->src, bg, beyond, nb, W, r->img->height, r->map_x, r->map_y);
    if (nm) ef_synth_warp_maps_into(r->src, r->dst, moving, nm, W, r->img->height, r->map_x, r->map_y);
    jaw_edge(r);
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
    memcpy(r->dst + 2 * EF_RMESH_RING0, r->src + 2 * EF_RMESH_RING0,
           2 * (EF_SYNTH_MESH_PTS - EF_RMESH_RING0) * sizeof(double));
    EfSynthRenderStats *st = &r->stats;
    memset(st, 0, sizeof *st);
    double rise[2];
    ef_rlids_corner_rise(&r->frame, r->src, r->dst, rise);
    st->lids_covered = ef_rlids_cover(&r->frame, r->src, r->dst);
    ef_rmesh_clamp(&r->frame, r->src, r->dst, r->tris, r->n_tris, st);
    ef_rlids_cheeks(&r->frame, r->src, rise, r->dst, r->tris, r->n_tris);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        r->drawn.x[i] = r->dst[2 * i];
        r->drawn.y[i] = r->dst[2 * i + 1];
    }
    /* the appearance of the drawn expression, in the neutral's own frame; the warp then moves
     * it with the skin */
    const EfImage *tex = r->img;
    memset(r->act, 0, sizeof r->act);
    if (r->appearance == EF_SYNTH_APPEARANCE_FULL && r->app) {
        ef_rappearance_set_rise(r->app, rise);
        if (ef_rappearance_apply(r->app, &r->drawn, r->img, r->tex, r->act)) tex = r->tex;
    }
    warp_box(r);
    int rc = ef_cv_remap(ef_image_u8(tex), r->img->width, r->img->height, r->img->channels, r->map_x, r->map_y,
                         ef_image_u8(out));
    if (rc) return rc;
    jaw_edge_blend(r, tex, out);
    ef_rmesh_paint_eyes(r->src, r->dst, r->tris, r->n_tris, r->img, out);
    if (!r->keep_mouth_interior) st->mouth_pixels = ef_rmesh_paint_mouth(r->src, r->dst, r->img, out);
    if (r->grey_tol >= 0) keep_grey(r, out);
    return 0;
}

const EfShape *ef_synth_renderer_drawn_shape(const EfSynthRenderer *r) { return &r->drawn; }

void ef_synth_renderer_stats(const EfSynthRenderer *r, EfSynthRenderStats *stats) { *stats = r->stats; }

void ef_synth_renderer_activations(const EfSynthRenderer *r, double act[EF_SYNTH_APP_UNITS])
{
    memcpy(act, r->act, sizeof r->act);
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
