/* The renderer's eyes (synth/render_internal.h, docs/rendering.md "Eyes over a fixed eyeball"):
 * inside each drawn eye opening the eyeball of the neutral image, which the lids slide over. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "synth/render_internal.h"

/* The eye opening of xy (points first..first+5 of an eye, the contour 36-41 or 42-47) as a
 * polygon smoothed by Catmull-Rom subdivision (4 points per contour edge): out gets 24 points. */
static void eye_polygon(const double *xy, int first, double *out) { ef_rmesh_smooth_contour(xy, first, 6, 4, 0.5, out); }

static int in_poly24(const double *poly, double x, double y) { return ef_rmesh_in_poly(poly, 24, x, y); }

static int imin(int a, int b) { return a < b ? a : b; }
static int imax(int a, int b) { return a > b ? a : b; }

static double luma_of(const uint8_t *p, int ch) { return ch == 3 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[0]; }

/* The value of rank want (0-based, ascending) among v[0..n-1] (partial selection sort on a
 * copy; n is small). */
static double rank_value(const double *v, int n, int want)
{
    double tmp[4096];
    memcpy(tmp, v, sizeof(double) * n);
    for (int i = 0; i <= want; i++)
        for (int j = i + 1; j < n; j++)
            if (tmp[j] < tmp[i]) {
                const double t = tmp[i];
                tmp[i] = tmp[j];
                tmp[j] = t;
            }
    return tmp[want];
}

/* Over the pixels of img inside the 24-point polygon poly (and the box x0 x1 y0 y1) whose luma
 * is within [lo, hi]: adds their x to *sx and their colour to sum; returns their number. */
static int eye_sum(const EfImage *img, const double *poly, const int box[4], double lo, double hi, double *sx, double sum[3])
{
    const uint8_t *px = ef_image_u8(img);
    const int ch = img->channels;
    int n = 0;
    for (int y = box[2]; y <= box[3]; y++)
        for (int x = box[0]; x <= box[1]; x++)
            if (in_poly24(poly, x, y)) {
                const uint8_t *p = px + ((size_t)y * img->width + x) * ch;
                const double l = luma_of(p, ch);
                if (l < lo || l > hi) continue;
                *sx += x, n++;
                for (int c = 0; c < ch; c++) sum[c] += p[c];
            }
    return n;
}

/* The sclera's colour of the eye first.. of src on the neutral nb: the mean of the brightest
 * quarter of the pixels inside its smoothed outline p0 (box: p0's pixel box; lum gets those
 * pixels' luma, *n their number). Returns the number of pixels averaged (0: none). */
static int sclera_of(const EfImage *neutral, const double *p0, const int box[4], double *lum, int *n, double sum[3])
{
    const uint8_t *nb = ef_image_u8(neutral);
    const int ch = neutral->channels, W = neutral->width;
    *n = 0;
    for (int y = box[2]; y <= box[3]; y++)
        for (int x = box[0]; x <= box[1] && *n < 4096; x++)
            if (in_poly24(p0, x, y)) lum[(*n)++] = luma_of(nb + ((size_t)y * W + x) * ch, ch);
    if (*n < 4) return 0;
    double unused = 0;
    return eye_sum(neutral, p0, box, rank_value(lum, *n, (3 * *n) / 4), 1e300, &unused, sum);
}

/* the pixel box of the 24-point polygon p, clamped to the image */
static void poly_box(const double *p, int W, int H, int box[4])
{
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int k = 0; k < 24; k++) {
        x0 = fmin(x0, p[2 * k]), x1 = fmax(x1, p[2 * k]);
        y0 = fmin(y0, p[2 * k + 1]), y1 = fmax(y1, p[2 * k + 1]);
    }
    box[0] = (int)fmax(0, floor(x0)), box[1] = (int)fmin(W - 1, ceil(x1));
    box[2] = (int)fmax(0, floor(y0)), box[3] = (int)fmin(H - 1, ceil(y1));
}

int ef_rmesh_sclera_colour(const double *src, const EfImage *neutral, double rgb[3])
{
    double sum[3] = {0, 0, 0}, lum[4096];
    int ns = 0;
    for (int e = 0; e < 2; e++) {
        double p0[48];
        int box[4], n;
        eye_polygon(src, e ? 42 : 36, p0);
        poly_box(p0, neutral->width, neutral->height, box);
        ns += sclera_of(neutral, p0, box, lum, &n, sum);
    }
    if (ns < 8) return 0;
    for (int c = 0; c < 3; c++) rgb[c] = sum[c] / ns;
    if (neutral->channels == 1) rgb[1] = rgb[2] = rgb[0];
    return 1;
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
        /* the neutral eye's pixels (p0's box) and the drawn opening's (p1's box) */
        int box[4], dbox[4];
        poly_box(p0, W, H, box);
        poly_box(p1, W, H, dbox);
        const int nx0 = box[0], nx1 = box[1], ny0 = box[2], ny1 = box[3];
        const int ix0 = imin(nx0, dbox[0]), ix1 = imax(nx1, dbox[1]), iy0 = imin(ny0, dbox[2]), iy1 = imax(ny1, dbox[3]);
        /* the sclera's colour: the mean of the brightest quarter of the neutral eye's pixels */
        double lum[4096], sum[3] = {0};
        int n;
        const int ns = sclera_of(neutral, p0, box, lum, &n, sum);
        if (!ns) continue;
        /* The iris, a disc on the eyeball the neutral lids cut: its centre across the eye the
         * mean column of the darkest 35 % of the neutral eye's pixels, its radius 0.195 of the
         * eye's width (an iris of 11.7 mm in a 30 mm fissure: the darkest row's width also
         * counts the lashes' shadow, and overestimated it by up to half), its centre down the
         * eye one radius above their lowest pixel near that column (the lower lid touches it). Where
         * the lids open past the neutral's inside that disc they show iris, not sclera: an
         * upper lid raised by AU 5 first shows the iris' top, then the white above it. */
        double ir_x = 0, ir_y = 0, ir_r = 0, ir_c[3] = {0, 0, 0};
        {
            const double thr_d = rank_value(lum, n, (35 * n) / 100);
            const int nd = eye_sum(neutral, p0, box, -1, thr_d, &ir_x, ir_c);
            const double eye_w = hypot(src[2 * (first + 3)] - src[2 * first], src[2 * (first + 3) + 1] - src[2 * first + 1]);
            if (nd >= 4) {
                ir_x /= nd;
                for (int c = 0; c < ch; c++) ir_c[c] /= nd;
                ir_r = 0.195 * eye_w;
                double ybot = -1;
                for (int y = ny0; y <= ny1; y++)
                    for (int x = (int)floor(ir_x - 0.3 * ir_r); x <= (int)ceil(ir_x + 0.3 * ir_r); x++)
                        if (x >= nx0 && x <= nx1 && in_poly24(p0, x, y) && luma_of(nb + ((size_t)y * W + x) * ch, ch) <= thr_d)
                            ybot = fmax(ybot, y);
                if (ybot < 0) ir_r = 0;
                ir_y = ybot - ir_r + 0.5;
            }
        }
        /* the drawn opening's height (upper to lower lid, across the middle), for the lid's shadow */
        const double open_h = fmax(1.0, hypot(0.5 * (p1[2 * 6] + p1[2 * 8]) - 0.5 * (p1[2 * 18] + p1[2 * 20]),
                                              0.5 * (p1[2 * 6 + 1] + p1[2 * 8 + 1]) - 0.5 * (p1[2 * 18 + 1] + p1[2 * 20 + 1])));
        /* inside the drawn opening: the eyeball, which does not move with the lids (the
         * neutral's own pixels where it showed them, iris or sclera where the lids opened past
         * the neutral's), anti-aliased by 4x4 supersampling of the drawn opening */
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
                /* revealed eyeball: in the upper lid's shadow below its drawn edge (the upper
                 * lid's polyline is the first 12 points, 36 -> 39), over a fifth of the
                 * opening's height (at least 2 px) */
                double col[3];
                if (seen) {
                    for (int c = 0; c < ch; c++) col[c] = q[c];
                } else {
                    double ytop = y;
                    for (int k = 0; k < 12; k++) {
                        const double ax = p1[2 * k], cx = p1[2 * k + 2];
                        if ((x - ax) * (x - cx) <= 0 && fabs(cx - ax) > 1e-9) {
                            ytop = p1[2 * k + 1] + (p1[2 * k + 3] - p1[2 * k + 1]) * (x - ax) / (cx - ax);
                            break;
                        }
                    }
                    const double lid = fmin(1.0, fmax(0.0, (y - ytop) / fmax(2.0, 0.2 * open_h)));
                    const double shade = 0.64 + 0.22 * lid;
                    const double di = hypot(x - ir_x, y - ir_y) / fmax(1e-9, ir_r);
                    if (ir_r > 0 && di < 1.0) {
                        /* the iris, its rim (the limbus) darker, in the lid's shadow too */
                        const double limb = 0.78 + 0.22 * (1 - pow(di, 4));
                        for (int c = 0; c < ch; c++) col[c] = ir_c[c] * limb * (shade / 0.86);
                    } else {
                        for (int c = 0; c < ch; c++) col[c] = shade * sum[c] / ns;
                    }
                }
                for (int c = 0; c < ch; c++) o[c] = (uint8_t)lround(o[c] * (1 - cov) + col[c] * cov);
                touched++;
            }
    }
    return touched;
}
