/* The renderer's mouth interior (synth/render_internal.h): the opening between the parted
 * inner lips painted as a cavity with teeth fixed to the skull and the jaw, gum and tongue
 * (docs/rendering.md, "A mouth interior"). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "synth/render_internal.h"

/* Is (px, py) inside the inner-lip polygon of xy (even-odd rule)? */
static int in_mouth(const double *xy, double px, double py)
{
    int inside = 0;
    for (int i = EF_MOUTH_INNER_BEGIN, j = EF_MOUTH_INNER_END - 1; i < EF_MOUTH_INNER_END; j = i++) {
        const double xi = xy[2 * i], yi = xy[2 * i + 1], xj = xy[2 * j], yj = xy[2 * j + 1];
        if ((yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi) inside = !inside;
    }
    return inside;
}

/* Paints the mouth opening of dst into out: a dark cavity, the upper teeth down to the
 * neutral's mouth line and the lower teeth below it moved with the jaw (where the opening
 * uncovers them), the gum above the upper teeth, the tongue toward the lower lip; edges
 * anti-aliased by 4x4 supersampling. The shading depends only on dst (same FAPs, same
 * pixels). Nothing is painted unless the opening exceeds the neutral's by a pixel, so the
 * neutral target reproduces the neutral image. Returns the number of pixels touched. */
int ef_rmesh_paint_mouth(const double *src, const double *dst, EfImage *out)
{
    double dx, dy;
    ef_rmesh_face_down(dst, &dx, &dy);
    const double rx = dy, ry = -dx; /* along the mouth, toward the subject's left (image right) */
    const double cx = 0.5 * (dst[2 * 60] + dst[2 * 64]), cy = 0.5 * (dst[2 * 60 + 1] + dst[2 * 64 + 1]);
    const double half_w = 0.5 * fmax(1.0, hypot(dst[2 * 64] - dst[2 * 60], dst[2 * 64 + 1] - dst[2 * 60 + 1]));
    const double open = (dst[2 * 66] - dst[2 * 62]) * dx + (dst[2 * 66 + 1] - dst[2 * 62 + 1]) * dy;
    const double open0 = (src[2 * 66] - src[2 * 62]) * dx + (src[2 * 66 + 1] - src[2 * 62 + 1]) * dy;
    if (!(open - fmax(0.0, open0) > 0.75)) return 0; /* not opened beyond the neutral by a pixel */
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int i = EF_MOUTH_INNER_BEGIN; i < EF_MOUTH_INNER_END; i++) {
        x0 = fmin(x0, dst[2 * i]), x1 = fmax(x1, dst[2 * i]);
        y0 = fmin(y0, dst[2 * i + 1]), y1 = fmax(y1, dst[2 * i + 1]);
    }
    const int ix0 = (int)fmax(0, floor(x0)), ix1 = (int)fmin(out->width - 1, ceil(x1));
    const int iy0 = (int)fmax(0, floor(y0)), iy1 = (int)fmin(out->height - 1, ceil(y1));
    /* depths are measured below the drawn upper-lip line (through 62, along the mouth) */
    const double ulx = dst[2 * 62], uly = dst[2 * 62 + 1];
    /* The teeth belong to the skull and the jaw, not to the lips: the upper incisors' edge lies
     * on the neutral's mouth line (the middle of its inner lips 62/66), the lower incisors' edge
     * on that line moved down with the chin (8). Lips retracted with the jaw nearly closed (a
     * smile) show both rows; an open jaw shows the cavity between them. Crown heights from the
     * neutral mouth width (teeth do not stretch with the lips). */
    const double half_w0 = 0.5 * fmax(1.0, hypot(src[2 * 64] - src[2 * 60], src[2 * 64 + 1] - src[2 * 60 + 1]));
    const double occ = (0.5 * (src[2 * 62] + src[2 * 66]) - ulx) * dx + (0.5 * (src[2 * 62 + 1] + src[2 * 66 + 1]) - uly) * dy;
    const double jaw = fmax(0.0, (dst[2 * 8] - src[2 * 8]) * dx + (dst[2 * 8 + 1] - src[2 * 8 + 1]) * dy);
    const double up_h = 0.40 * half_w0, lo_h = 0.32 * half_w0; /* visible crowns: upper, lower */
    const double lo_top = occ + jaw;                           /* the lower incisors' edge */
    uint8_t *px = ef_image_u8(out);
    const int ch = out->channels;
    int touched = 0;
    for (int y = iy0; y <= iy1; y++)
        for (int x = ix0; x <= ix1; x++) {
            int hits = 0;
            for (int sy = 0; sy < 4; sy++)
                for (int sx = 0; sx < 4; sx++) hits += in_mouth(dst, x + (sx - 1.5) / 4, y + (sy - 1.5) / 4);
            if (!hits) continue;
            const double cov = hits / 16.0;
            const double u = ((x - cx) * rx + (y - cy) * ry) / half_w;      /* -1 .. 1 across */
            const double depth = (x - ulx) * dx + (y - uly) * dy;           /* px below the upper lip */
            const double v = fmin(1.0, fmax(0.0, depth / open));            /* 0 upper lip .. 1 lower */
            const double side = fmax(0.0, 1.0 - 0.55 * u * u);             /* darker toward the corners */
            double rgb[3];
            /* the gaps between the teeth (incisors, laterals, canines, premolars: about a
             * quarter of the half mouth each, narrower toward the corners) darken a thin line */
            const double au = fabs(u) * half_w / half_w0;
            const double gap_d = fmin(fmin(fabs(au), fabs(au - 0.30)), fmin(fabs(au - 0.55), fabs(au - 0.76)));
            const double seam = 1.0 - 0.14 * fmax(0.0, 1.0 - gap_d * half_w0 / 0.8);
            if (depth < occ && depth >= occ - up_h) {
                /* upper teeth: brightest at the edge, darker toward the gum line and the corners */
                const double g = (occ - depth) / up_h; /* 0 edge .. 1 gum line */
                const double shade = side * seam * (0.95 - 0.30 * g * g);
                rgb[0] = 226 * shade, rgb[1] = 218 * shade, rgb[2] = 200 * shade;
            } else if (depth < occ) {
                /* the gum above the upper teeth */
                rgb[0] = 150 * side, rgb[1] = 62 * side, rgb[2] = 66 * side;
            } else if (depth >= lo_top && depth < lo_top + lo_h) {
                /* lower teeth: a little darker (in the upper teeth's shadow), darker downward */
                const double g = (depth - lo_top) / lo_h;
                const double shade = side * seam * (0.82 - 0.30 * g * g);
                rgb[0] = 220 * shade, rgb[1] = 210 * shade, rgb[2] = 192 * shade;
            } else {
                const double t = fmax(0.0, (v - 0.55) / 0.45); /* tongue toward the lower lip */
                const double shade = 0.55 + 0.45 * side;
                rgb[0] = (38 + 90 * t) * shade, rgb[1] = (14 + 28 * t) * shade, rgb[2] = (18 + 30 * t) * shade;
            }
            uint8_t *p = px + ((size_t)y * out->width + x) * ch;
            if (ch == 3) {
                for (int c = 0; c < 3; c++) p[c] = (uint8_t)lround(p[c] * (1 - cov) + rgb[c] * cov);
            } else {
                const double g = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2];
                p[0] = (uint8_t)lround(p[0] * (1 - cov) + g * cov);
            }
            touched++;
        }
    return touched;
}

/* ---------------------------------------------------------------- the eyes */

/* The eye opening of xy (points first..first+5 of an eye, the contour 36-41 or 42-47) as a
 * polygon smoothed by Catmull-Rom subdivision (4 points per contour edge): out gets 24 points. */
static void eye_polygon(const double *xy, int first, double *out)
{
    for (int k = 0; k < 6; k++) {
        const int i0 = first + (k + 5) % 6, i1 = first + k, i2 = first + (k + 1) % 6, i3 = first + (k + 2) % 6;
        for (int s = 0; s < 4; s++) {
            const double t = s / 4.0, t2 = t * t, t3 = t2 * t;
            for (int c = 0; c < 2; c++) {
                const double p0 = xy[2 * i0 + c], p1 = xy[2 * i1 + c], p2 = xy[2 * i2 + c], p3 = xy[2 * i3 + c];
                out[2 * (4 * k + s) + c] =
                    0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 + (-p0 + 3 * p1 - 3 * p2 + p3) * t3);
            }
        }
    }
}

static int in_poly24(const double *poly, double x, double y)
{
    int inside = 0;
    for (int i = 0, j = 23; i < 24; j = i++) {
        const double xi = poly[2 * i], yi = poly[2 * i + 1], xj = poly[2 * j], yj = poly[2 * j + 1];
        if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) inside = !inside;
    }
    return inside;
}

int ef_rmesh_paint_eyes(const double *src, const double *dst, const EfImage *neutral, EfImage *out)
{
    const uint8_t *nb = ef_image_u8(neutral);
    uint8_t *ob = ef_image_u8(out);
    const int ch = out->channels, W = out->width, H = out->height;
    int touched = 0;
    for (int e = 0; e < 2; e++) {
        const int first = e ? 42 : 36;
        double moved = 0;
        for (int i = first; i < first + 6; i++) moved = fmax(moved, hypot(dst[2 * i] - src[2 * i], dst[2 * i + 1] - src[2 * i + 1]));
        if (moved < 0.25) continue; /* the lids did not move: the warp drew the neutral eye */
        double p0[48], p1[48];
        eye_polygon(src, first, p0);
        eye_polygon(dst, first, p1);
        {   /* the opening drawn 0.8 px inside the lids' edges: the lash lines stay */
            double cx = 0, cy = 0;
            for (int k = 0; k < 24; k++) cx += p1[2 * k] / 24, cy += p1[2 * k + 1] / 24;
            for (int k = 0; k < 24; k++) {
                const double dx = p1[2 * k] - cx, dy = p1[2 * k + 1] - cy, d = hypot(dx, dy);
                if (d > 1.6) p1[2 * k] = cx + dx * (d - 0.8) / d, p1[2 * k + 1] = cy + dy * (d - 0.8) / d;
            }
        }
        double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
        for (int k = 0; k < 24; k++) {
            x0 = fmin(x0, fmin(p0[2 * k], p1[2 * k])), x1 = fmax(x1, fmax(p0[2 * k], p1[2 * k]));
            y0 = fmin(y0, fmin(p0[2 * k + 1], p1[2 * k + 1])), y1 = fmax(y1, fmax(p0[2 * k + 1], p1[2 * k + 1]));
        }
        const int ix0 = (int)fmax(0, floor(x0)), ix1 = (int)fmin(W - 1, ceil(x1));
        const int iy0 = (int)fmax(0, floor(y0)), iy1 = (int)fmin(H - 1, ceil(y1));
        /* the sclera's colour: the mean of the brightest quarter of the neutral eye's pixels */
        double lum[4096], sum[3] = {0};
        int n = 0;
        for (int y = iy0; y <= iy1; y++)
            for (int x = ix0; x <= ix1 && n < 4096; x++)
                if (in_poly24(p0, x, y)) {
                    const uint8_t *p = nb + ((size_t)y * W + x) * ch;
                    lum[n++] = ch == 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0];
                }
        if (n < 4) continue;
        double thr = 0;
        {   /* the 75th percentile by partial selection sort on a copy (n is small) */
            double tmp[4096];
            memcpy(tmp, lum, sizeof(double) * n);
            const int want = (3 * n) / 4;
            for (int i = 0; i <= want; i++)
                for (int j = i + 1; j < n; j++)
                    if (tmp[j] < tmp[i]) { const double t = tmp[i]; tmp[i] = tmp[j]; tmp[j] = t; }
            thr = tmp[want];
        }
        int ns = 0;
        for (int y = iy0; y <= iy1; y++)
            for (int x = ix0; x <= ix1; x++)
                if (in_poly24(p0, x, y)) {
                    const uint8_t *p = nb + ((size_t)y * W + x) * ch;
                    const double l = ch == 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0];
                    if (l >= thr) {
                        for (int c = 0; c < ch; c++) sum[c] += p[c];
                        ns++;
                    }
                }
        if (!ns) continue;
        /* inside the drawn opening: the eyeball, which does not move with the lids (the
         * neutral's own pixels where it showed them, sclera where the lids opened past the
         * neutral's), anti-aliased by 4x4 supersampling of the drawn opening */
        for (int y = iy0; y <= iy1; y++)
            for (int x = ix0; x <= ix1; x++) {
                int hits = 0;
                for (int sy = 0; sy < 4; sy++)
                    for (int sx = 0; sx < 4; sx++) hits += in_poly24(p1, x + (sx - 1.5) / 4, y + (sy - 1.5) / 4);
                if (!hits) continue;
                const double cov = hits / 16.0;
                uint8_t *o = ob + ((size_t)y * W + x) * ch;
                const uint8_t *q = nb + ((size_t)y * W + x) * ch;
                const int seen = in_poly24(p0, x, y);
                /* revealed sclera: shaded under the upper lid (its first 2 px below the lid's
                 * drawn edge: the upper lid's polyline is the first 12 points, 36 -> 39) */
                double shade = 0.86;
                if (!seen) {
                    double ytop = y;
                    for (int k = 0; k < 12; k++) {
                        const double ax = p1[2 * k], bx = p1[2 * k + 2];
                        if ((x - ax) * (x - bx) <= 0 && fabs(bx - ax) > 1e-9) {
                            ytop = p1[2 * k + 1] + (p1[2 * k + 3] - p1[2 * k + 1]) * (x - ax) / (bx - ax);
                            break;
                        }
                    }
                    shade = 0.70 + 0.16 * fmin(1.0, fmax(0.0, (y - ytop) / 2.0));
                }
                for (int c = 0; c < ch; c++) {
                    const double v = seen ? q[c] : shade * sum[c] / ns;
                    o[c] = (uint8_t)lround(o[c] * (1 - cov) + v * cov);
                }
                touched++;
            }
    }
    return touched;
}
