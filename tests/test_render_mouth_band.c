/* Where the upper teeth meet the upper lip (synth/render_mouth.c tooth_under_lip;
 * docs/rendering.md "The upper lip's edge over the teeth"), at happy's, fear's and surprise's
 * apexes as `emofap synth` gives them from the simulated corpus' models
 * (scripts/judge_emotions.sh's OUT/work/fap/E.apex.fap) on single_face's neutral frame and
 * London 001, 003, 006, 061, 082: the pixels between the lip's red and the bright teeth rise in
 * the lip's hue, not as the teeth darkened to grey. In each column between the drawn 61 and 63,
 * from the middle of the upper lip's red down to the first teeth pixel (luma >= 0.8 x the
 * opening's 90th percentile), the pixels after the column's darkest one that are neither lip nor
 * teeth (luma fraction lam = (L - L_lip) / (L_teeth - L_lip) in 0.15 .. 0.7): their warmth
 * w = (R - (G + B) / 2) / L as a share of the lip's over the teeth's, s = (w - w_teeth) /
 * (w_lip - w_teeth), mean(s) / mean(1 - lam) per render (1: a mix of lip and teeth, 0: a
 * darkened tooth) at least 0.45 on every render and 0.67 on average. Real smiles: 0.67 0.80 0.93
 * (quartiles of 54 London smiles, 4 of them under 0.45; scripts/measure_lip_edge.py measures
 * them the same way on dlib's points); main 346ef54's grey band: happy -0.01 to 0.24 on five of
 * the six faces, mean 0.58. The band's darkest pixel against the lip's luma is printed (real
 * 0.68 0.77 0.84), not checked. */
#include "tests/render_util.h"

#include <stdlib.h>
#include <string.h>

#include "core/stats.h"

/* FAPs 3 19 21 31 33 35 37 51 52 53 59 61 */
static const double k_apex[3][12] = {
    {227, 343, -205, -29, -64, -42, -30, -230, -357, 250, 330, 61},     /* happy */
    {508, -393, 62, 104, 17, 66, 65, -89, -738, 222, -304, 0},          /* fear */
    {844, -424, -147, 81, 176, 163, -30, -90, -1281, 24, -508, -16},    /* surprise */
};
static const char *k_what[3] = {"happy", "fear", "surprise"};

/* single_face (0) and light faces and the darkest of the evaluation set */
static const int k_faces[] = {0, 1, 3, 6, 61, 82};

static double luma3(const double c[3]) { return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]; }
static double warmth(const double c[3]) { return (c[0] - 0.5 * (c[1] + c[2])) / fmax(1.0, luma3(c)); }

static void pixel(const EfImage *img, int x, int y, double c[3])
{
    const uint8_t *p = ef_image_u8(img) + ((size_t)y * img->width + x) * 3;
    for (int k = 0; k < 3; k++) c[k] = p[k];
}

static int in_poly(const double *xy, int n, double px, double py)
{
    int in = 0;
    for (int i = 0, j = n - 1; i < n; j = i++)
        if ((xy[2 * i + 1] > py) != (xy[2 * j + 1] > py) &&
            px < (xy[2 * j] - xy[2 * i]) * (py - xy[2 * i + 1]) / (xy[2 * j + 1] - xy[2 * i + 1]) + xy[2 * i])
            in = !in;
    return in;
}

/* The mean colour (into mean) of img's pixels inside the polygon of the points idx[0..n-1] of
 * s, their lumas sorted into l when l is not NULL; returns their number. */
static int poly_pixels(const EfImage *img, const EfShape *s, const int *idx, int n, double mean[3], double *l, int cap)
{
    double xy[2 * 16], x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (int k = 0; k < n; k++) {
        xy[2 * k] = s->x[idx[k]], xy[2 * k + 1] = s->y[idx[k]];
        x0 = fmin(x0, xy[2 * k]), x1 = fmax(x1, xy[2 * k]), y0 = fmin(y0, xy[2 * k + 1]), y1 = fmax(y1, xy[2 * k + 1]);
    }
    int m = 0;
    mean[0] = mean[1] = mean[2] = 0;
    for (int y = (int)fmax(0, floor(y0)); y <= (int)fmin(img->height - 1, ceil(y1) + 1); y++)
        for (int x = (int)fmax(0, floor(x0)); x <= (int)fmin(img->width - 1, ceil(x1) + 1); x++) {
            if (!in_poly(xy, n, x, y) || m >= cap) continue;
            double c[3];
            pixel(img, x, y, c);
            for (int k = 0; k < 3; k++) mean[k] += c[k];
            if (l) l[m] = luma3(c);
            m++;
        }
    for (int k = 0; k < 3; k++) mean[k] /= fmax(1, m);
    if (l) qsort(l, m, sizeof *l, ef_stats_cmp_double);
    return m;
}

/* y of the polyline through the points idx[0..n-1] of s at column x (linear, ends held) */
static double polyline_y(const EfShape *s, const int *idx, int n, double x)
{
    if (x <= s->x[idx[0]]) return s->y[idx[0]];
    for (int k = 0; k + 1 < n; k++)
        if (x <= s->x[idx[k + 1]]) {
            const double w = fmax(1e-9, s->x[idx[k + 1]] - s->x[idx[k]]);
            return s->y[idx[k]] + (s->y[idx[k + 1]] - s->y[idx[k]]) * (x - s->x[idx[k]]) / w;
        }
    return s->y[idx[n - 1]];
}

/* The upper lip's and the teeth's colours in the opening of a render (scripts/smile_mouth.py's
 * lip_and_teeth()): the lip the mean of the upper lip's red (outer 48..54, inner 64..60), the
 * teeth the mean of the opening's (inner 60..67) pixels over 0.8 of its 90th percentile luma. */
typedef struct {
    double xy[16];                         /* the opening's polygon (x, y of the drawn 60..67) */
    double p90;                            /* the opening's 90th percentile luma */
    double l_lip, l_teeth, w_lip, w_teeth; /* their lumas and warmths */
} Mouth;

/* The Mouth of render img with drawn points d into m; 0 when the opening has under 30 pixels or
 * shows no teeth (their luma under 1.3 x the lip's, or their warmth within 0.1 of it). */
static int lip_and_teeth(const EfImage *img, const EfShape *d, Mouth *m)
{
    static const int k_lip[12] = {48, 49, 50, 51, 52, 53, 54, 64, 63, 62, 61, 60};
    static const int k_inner[8] = {60, 61, 62, 63, 64, 65, 66, 67};
    static double l[16384];
    double lip[3], open[3], teeth[3] = {0, 0, 0};
    poly_pixels(img, d, k_lip, 12, lip, NULL, 16384);
    const int no = poly_pixels(img, d, k_inner, 8, open, l, 16384);
    if (no < 30) return 0;
    m->p90 = l[9 * no / 10];
    for (int k = 0; k < 8; k++) m->xy[2 * k] = d->x[k_inner[k]], m->xy[2 * k + 1] = d->y[k_inner[k]];
    int nt = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            double c[3];
            if (!in_poly(m->xy, 8, x, y)) continue;
            pixel(img, x, y, c);
            if (luma3(c) < 0.8 * m->p90) continue;
            for (int k = 0; k < 3; k++) teeth[k] += c[k];
            nt++;
        }
    for (int k = 0; k < 3; k++) teeth[k] /= fmax(1, nt);
    m->l_lip = luma3(lip), m->l_teeth = luma3(teeth), m->w_lip = warmth(lip), m->w_teeth = warmth(teeth);
    return !(m->l_teeth < 1.3 * m->l_lip || m->w_lip - m->w_teeth < 0.1);
}

typedef struct {
    double ratio, darkest; /* mean(s) / mean(1 - lam); the band's darkest luma / the lip's */
    int n;                 /* band pixels */
} Band;

/* The band between the upper lip and the upper teeth of render img with drawn points d
 * (scripts/measure_lip_edge.py's band()); n = 0 when the opening shows no teeth. */
static Band measure_band(const EfImage *img, const EfShape *d)
{
    static const int k_outer_mid[3] = {50, 51, 52}, k_inner_up[3] = {61, 62, 63}, k_inner_lo[3] = {67, 66, 65};
    Band b = {0, 0, 0};
    Mouth m;
    if (!lip_and_teeth(img, d, &m)) return b;
    const double p90 = m.p90, l_lip = m.l_lip, l_teeth = m.l_teeth, w_lip = m.w_lip, w_teeth = m.w_teeth;
    double s_sum = 0, k_sum = 0, darkest = 1e300;
    for (int x = (int)ceil(d->x[61]); x <= (int)floor(d->x[63]); x++) {
        const double y_mid = 0.5 * (polyline_y(d, k_outer_mid, 3, x) + polyline_y(d, k_inner_up, 3, x));
        const double y_lo = polyline_y(d, k_inner_lo, 3, x);
        double col_l[64], col_s[64];
        int nc = 0, found = 0;
        for (int y = (int)lround(y_mid); y < img->height && y < y_lo + 2 && nc < 64; y++) {
            double c[3];
            pixel(img, x, y, c);
            if (luma3(c) >= 0.8 * p90) {
                found = 1;
                break;
            }
            col_l[nc] = luma3(c), col_s[nc] = (warmth(c) - w_teeth) / (w_lip - w_teeth), nc++;
        }
        if (!found || !nc) continue;
        /* the rise from the column's darkest pixel (the lip's edge) to the teeth */
        int kd = 0;
        for (int k = 1; k < nc; k++)
            if (col_l[k] <= col_l[kd]) kd = k;
        darkest = fmin(darkest, col_l[kd]);
        for (int k = kd + 1; k < nc; k++) {
            const double lam = (col_l[k] - l_lip) / (l_teeth - l_lip);
            if (lam < 0.15 || lam > 0.7) continue;
            s_sum += col_s[k], k_sum += 1 - lam, b.n++;
        }
    }
    if (b.n < 3) {
        b.n = 0;
        return b;
    }
    b.ratio = s_sum / k_sum, b.darkest = darkest / l_lip;
    return b;
}

EF_TEST(test_teeth_meet_the_lip_in_its_colours)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    int measured = 0, bad = 0;
    double sum = 0, worst = 1e300, darkest = 0;
    LondonFace lf = {.data = data, LONDON_IDS(k_faces)};
    while (london_next(&lf)) {
        assert_non_null(lf.out);
        for (int e = 0; e < 3; e++) {
            assert_int_equal(ef_synth_renderer_fap(lf.r, map, k_apex[e], lf.out, NULL), 0);
            const Band b = measure_band(lf.out, ef_synth_renderer_drawn_shape(lf.r));
            fprintf(stderr, "%s %s: %d band pixels, warmth ratio %.2f, darkest %.2f x the lip's luma\n",
                    lf.id ? "London" : "single_face", k_what[e], b.n, b.ratio, b.darkest);
            if (!b.n) continue;
            bad += b.ratio < 0.45;
            sum += b.ratio, worst = fmin(worst, b.ratio), darkest = fmax(darkest, b.darkest);
            measured++;
        }
    }
    ef_fapmap_free(map);
    fprintf(stderr, "%d renders: warmth ratio mean %.2f, lowest %.2f; band's darkest at most %.2f x the lip's luma\n",
            measured, sum / fmax(1, measured), worst, darkest);
    assert_true(measured >= 12);
    assert_int_equal(bad, 0);
    assert_true(sum / measured >= 0.67);
}



/* The shadowed teeth's hue (synth/render_mouth.c corridor, the lower teeth; docs/rendering.md
 * "Shadowed teeth in the lips' hue"): at happy's apex (x1 and x2) and fear's on single_face and
 * London 001, 003, 006, 017, 041 (light), 061, 082 (dark): the opening's pixels that are neither
 * teeth (luma >= 0.8 x its 90th percentile) nor dark cavity (under 0.5 x the lip's luma), at
 * the corners (|u| >= 0.55 between the drawn inner corners 60, 64) and in the lower middle (|u|
 * < 0.55, below the middle between the inner lips' polylines): the mean of their warmth as a
 * share of the lip's over the teeth's, s = (w - w_teeth) / (w_lip - w_teeth) (1: the lip's hue,
 * 0: the teeth's; a tooth darkened to grey keeps about 0), per part and render. Real smiles
 * (scripts/measure_teeth_hue.py, the same measure on dlib's points of the 54 London smiles that
 * part over teeth): corners 0.43 0.60 0.70, lower middle 0.64 0.79 1.13 (quartiles). Checked:
 * the corners' mean over the renders between the real lower quartile and 1 (the lip's own hue),
 * the lower middle's over the smiles (happy x1, x2: the real ones are smiles) at least its real
 * lower quartile, and no render's part under 0.2 (a grey crown in a red mouth). Main e0b8856:
 * corners 0.34 (0.18 .. 0.50), lower middle 0.64 on the smiles, 6 fear renders 0.06 .. 0.10
 * (the lower teeth grey-blue). */
static const int k_hue_faces[] = {0, 1, 3, 6, 17, 41, 61, 82};

/* part[0] the corners' mean s, part[1] the lower middle's (NAN: under 5 pixels); 0 when the
 * opening shows no teeth (scripts/measure_teeth_hue.py's parts()). */
static int measure_hue(const EfImage *img, const EfShape *d, double part[2])
{
    static const int k_up[5] = {60, 61, 62, 63, 64}, k_lo[5] = {60, 67, 66, 65, 64};
    Mouth m;
    if (!lip_and_teeth(img, d, &m)) return 0;
    const double p90 = m.p90, l_lip = m.l_lip, w_lip = m.w_lip, w_teeth = m.w_teeth, *xy = m.xy;
    const double cx = 0.5 * (d->x[60] + d->x[64]), cy = 0.5 * (d->y[60] + d->y[64]);
    const double ux = d->x[64] - cx, uy = d->y[64] - cy, hw2 = ux * ux + uy * uy;
    double sum[2] = {0, 0};
    int n[2] = {0, 0};
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            double c[3];
            if (!in_poly(xy, 8, x, y)) continue;
            pixel(img, x, y, c);
            const double lc = luma3(c);
            if (lc >= 0.8 * p90 || lc < 0.5 * l_lip) continue;
            const double u = ((x - cx) * ux + (y - cy) * uy) / hw2;
            const int k = fabs(u) >= 0.55 ? 0 : y > 0.5 * (polyline_y(d, k_up, 5, x) + polyline_y(d, k_lo, 5, x)) ? 1 : -1;
            if (k < 0) continue;
            sum[k] += (warmth(c) - w_teeth) / (w_lip - w_teeth), n[k]++;
        }
    for (int k = 0; k < 2; k++) part[k] = n[k] >= 5 ? sum[k] / n[k] : NAN;
    return 1;
}

EF_TEST(test_shadowed_teeth_take_the_lips_hue)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = NULL;
    assert_int_equal(ef_fapmap_read(EF_SOURCE_DIR "/sample_data/models/default.fapmap", &map), 0);
    static const int k_which[3] = {0, 0, 1}; /* happy x1, happy x2, fear x1 */
    static const double k_scale[3] = {1, 2, 1}, k_real_q1[2] = {0.43, 0.64};
    static const char *k_render[3] = {"happy", "happy x2", "fear"}, *k_part[2] = {"corners", "lower middle"};
    int measured[2] = {0, 0}, grey[2] = {0, 0}, smiles = 0;
    double sum[2] = {0, 0}, worst[2] = {1e300, 1e300}, smile_lower = 0;
    for (size_t fi = 0; fi < sizeof k_hue_faces / sizeof k_hue_faces[0]; fi++) {
        EfShape pts;
        EfImage *img = NULL;
        const int id = k_hue_faces[fi];
        EfSynthRenderer *r = id ? london_renderer(data, id, &img, &pts) : single_face_renderer(data, &pts, &img);
        if (!r) continue;
        EfImage *out = ef_image_clone(img);
        assert_non_null(out);
        for (int e = 0; e < 3; e++) {
            double fap[12], part[2];
            for (int k = 0; k < 12; k++) fap[k] = k_scale[e] * k_apex[k_which[e]][k];
            assert_int_equal(ef_synth_renderer_fap(r, map, fap, out, NULL), 0);
            if (!measure_hue(out, ef_synth_renderer_drawn_shape(r), part)) continue;
            fprintf(stderr, "%s %03d %s: lip-hue share corners %.2f, lower middle %.2f\n", id ? "London" : "single_face", id,
                    k_render[e], part[0], part[1]);
            for (int k = 0; k < 2; k++) {
                if (isnan(part[k])) continue;
                sum[k] += part[k], worst[k] = fmin(worst[k], part[k]), grey[k] += part[k] < 0.2, measured[k]++;
            }
            if (k_which[e] == 0 && !isnan(part[1])) smile_lower += part[1], smiles++;
        }
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
    }
    ef_fapmap_free(map);
    for (int k = 0; k < 2; k++)
        fprintf(stderr, "%s: %d renders, lip-hue share mean %.2f (real lower quartile %.2f), lowest %.2f, %d under 0.2\n",
                k_part[k], measured[k], sum[k] / fmax(1, measured[k]), k_real_q1[k], worst[k], grey[k]);
    fprintf(stderr, "lower middle of the smiles: %d renders, mean %.2f\n", smiles, smile_lower / fmax(1, smiles));
    for (int k = 0; k < 2; k++) {
        assert_true(measured[k] >= 12);
        assert_int_equal(grey[k], 0);
    }
    assert_true(sum[0] / measured[0] >= k_real_q1[0] && sum[0] / measured[0] <= 1.0);
    assert_true(smiles >= 10);
    assert_true(smile_lower / smiles >= k_real_q1[1]);
}

/* The opening's edges are gradients, not cut-outs (render_mouth.c k_lip_edge, translucent_edge,
 * the crowns' backs, the tongue's tip TONGUE_TIP; docs/rendering.md "Open mouths with depth
 * (session 18)"; first tried in session 17 with an overbite): in each column between the drawn 61 and 63 (the middle of the mouth), from 3 px above
 * the inner upper lip to 3 px below the inner lower lip, the largest luma change between two
 * neighbouring pixels as a share of the column's luma range (1: the whole range in one step,
 * a shape pasted on with hard edges); per render the median over the columns. Checked: every
 * render's at most 0.65, their mean at most 0.55 (the lead's renderer 1ca6c7e: mean 0.69,
 * largest 0.87: the upper teeth's edge 205 -> 186 -> 26 in one column of London 001's smile;
 * session 17: 0.44, 0.57; main 2654177 0.69, 0.87; session 18 0.44, 0.58). And on the smiles: the
 * dark rows (luma under 0.5 x the lip's) of the middle column as a share of the opening's height
 * there (the dark crescent between a smile's rows of teeth) at most 0.2 on average (1ca6c7e 0.28,
 * 0.24-0.31 per face; session 17 with its overbite 0.11; 2654177 0.28; session 18 0.18). */
static void column_steps(const EfImage *img, const EfShape *d, double *step, double *dark)
{
    static const int k_up[5] = {60, 61, 62, 63, 64}, k_lo[5] = {60, 67, 66, 65, 64};
    static const int k_lip[12] = {48, 49, 50, 51, 52, 53, 54, 64, 63, 62, 61, 60};
    double lipc[3], v[4096];
    poly_pixels(img, d, k_lip, 12, lipc, NULL, 16384);
    const double l_lip = luma3(lipc);
    int nc = 0;
    const int xa = (int)ceil(d->x[61]), xb = (int)floor(d->x[63]), xm = (int)lround(d->x[62]);
    *dark = NAN;
    for (int x = xa; x <= xb && nc < 4096; x++) {
        const int y0 = (int)floor(polyline_y(d, k_up, 5, x)) - 3, y1 = (int)ceil(polyline_y(d, k_lo, 5, x)) + 3;
        if (y0 < 0 || y1 >= img->height || y1 - y0 < 10) continue;
        double lo = 1e300, hi = -1e300, big = 0, prev = 0;
        int ndark = 0;
        for (int y = y0; y <= y1; y++) {
            double c[3];
            pixel(img, x, y, c);
            const double l = luma3(c);
            lo = fmin(lo, l), hi = fmax(hi, l);
            if (y > y0) big = fmax(big, fabs(l - prev));
            ndark += l < 0.5 * l_lip;
            prev = l;
        }
        if (hi - lo < 20) continue;
        v[nc++] = big / (hi - lo);
        if (x == xm) *dark = (double)ndark / (y1 - y0 - 5);
    }
    *step = nc >= 3 ? sort_median(v, nc) : NAN;
}

EF_TEST(test_opening_edges_are_soft)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = NULL;
    assert_int_equal(ef_fapmap_read(EF_SOURCE_DIR "/sample_data/models/default.fapmap", &map), 0);
    int n = 0, smiles = 0;
    double sum = 0, worst = 0, dark_sum = 0;
    LondonFace lf = {.data = data, LONDON_IDS(k_faces)};
    while (london_next(&lf))
        for (int e = 0; e < 3; e++) {
            assert_int_equal(ef_synth_renderer_fap(lf.r, map, k_apex[e], lf.out, NULL), 0);
            double step, dark;
            column_steps(lf.out, ef_synth_renderer_drawn_shape(lf.r), &step, &dark);
            fprintf(stderr, "%s %03d %s: largest step / range %.2f, dark share of the middle column %.2f\n",
                    lf.id ? "London" : "single_face", lf.id, k_what[e], step, dark);
            if (isnan(step)) continue;
            sum += step, worst = fmax(worst, step), n++;
            if (e == 0 && !isnan(dark)) dark_sum += dark, smiles++;
        }
    ef_fapmap_free(map);
    fprintf(stderr, "%d renders: step / range mean %.2f, largest %.2f; smiles' dark share mean %.2f (%d)\n", n,
            sum / fmax(1, n), worst, dark_sum / fmax(1, smiles), smiles);
    assert_true(n >= 15);
    assert_true(worst <= 0.65);
    assert_true(sum / n <= 0.55);
    assert_true(smiles >= 5);
    assert_true(dark_sum / smiles <= 0.2);
}

EF_TEST_MAIN(test_teeth_meet_the_lip_in_its_colours, test_shadowed_teeth_take_the_lips_hue, test_opening_edges_are_soft)
