/* The appearance layer's marks as skin shape, not lit patches and dark dashes (synth/appearance.c
 * build_chin, build_nose, add_fold; docs/rendering.md "The chin boss as a shaded bulge (session
 * 18)" and "Disgust's nose wrinkles as soft folds (session 17)"). The appearance alone, as in
 * test_render_disgust_folds.c: per pixel the log luma ratio of the full render over the
 * geometry-only one (the same warp), on London 001 003 006 022 061 082 at the synthesized apexes
 * of scripts/judge_emotions.sh (FAPs 3 19 21 31 33 35 37 51 52 53 59 61).
 * - The chin boss (AU 17, anger's and sadness' apexes) is a bulge lit on its upper slope and
 *   shaded on its lower one. Session 17's cold review saw a bright pale oval with a hard upper
 *   edge. On the chin's midline band (0.08 eye distances either side of point 57, 3-row means),
 *   from 0.04 eye distances below the lower lip (57) to the chin (8):
 *   - below the profile's brightest row, some row is at least 1.5 % darker than the
 *     geometry-only render (the shaded lower slope; main's lighter blob: 0.000 on all twelve
 *     renders, session 17 measured the same; now -0.10..-0.11 log);
 *   - the brightest 5 x 5 mean within 0.22 eye distances of the midline is at most 13 % over
 *     the geometry-only render (main 2654177: +0.15..+0.18 log on anger, at most 0.179; now +0.05..+0.06);
 *   - no hard upper edge: the steepest brightening down the profile is at most 3 log-luma per
 *     eye distance (main's crease over its lit band: 6.5-7.1 on anger, at most 7.13; now 1.3-1.7).
 *   Measured with this test on both renderers (main 2654177 fails all three).
 * - Disgust's nose wrinkles (AU 9) are soft folds. In the nose's box (between the inner eye
 *   corners, from 0.05 eye distances below point 27, under the glabella's nasion crease, to 0.45
 *   of the way to 30), the steepest vertical step of the ratio (central difference, pixels) over
 *   the darkest 3 x 3 mean's depth is at most 45 per eye distance. A Gaussian shadow's is
 *   0.61 / its sd, so this allows a fall-off of 0.014 eye distances or wider. Session 16's
 *   wrinkles (a 0.009 fall-off on their crisp side and a crease core of half that): 54-74; now
 *   29-40. */
#include "tests/render_util.h"

#include <stdlib.h>

static const double k_anger[12] = {-3, -365, 253, -214, -194, -126, 79, -79, 536, -103, 4, 3};
static const double k_sad[12] = {3, 190, 2, 225, -80, -89, 36, -4, 577, 2, -255, -4};
static const double k_disgust[12] = {-3, -1, 275, -58, -71, 2, 1, -433, -187, -7, -186, 157};

static const int k_faces[] = {1, 3, 6, 22, 61, 82};

static double luma_px(const EfImage *img, int x, int y)
{
    const uint8_t *p = ef_image_u8(img) + ((size_t)y * img->width + x) * 3;
    return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

/* the appearance's log luma ratio at (x, y), mean over the (2 r + 1)^2 square */
static double lr_at(const EfImage *full, const EfImage *none, int x, int y, int r)
{
    double a = 0, b = 0;
    for (int dy = -r; dy <= r; dy++)
        for (int dx = -r; dx <= r; dx++) a += luma_px(full, x + dx, y + dy), b += luma_px(none, x + dx, y + dy);
    const double n = (2 * r + 1) * (2 * r + 1);
    return log((a / n + 1) / (b / n + 1));
}

static double iod_of(const EfShape *d)
{
    double rx, ry, lx, ly;
    ef_shape_eye_centres(d, &rx, &ry, &lx, &ly);
    return hypot(lx - rx, ly - ry);
}

/* renders fap with and without the appearance into full / none; returns the drawn shape */
static EfShape render_pair(EfSynthRenderer *r, const EfFapMap *map, const double *fap, EfImage *full, EfImage *none)
{
    assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_FULL), 0);
    assert_int_equal(ef_synth_renderer_fap(r, map, fap, full, NULL), 0);
    const EfShape d = *ef_synth_renderer_drawn_shape(r);
    assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_NONE), 0);
    assert_int_equal(ef_synth_renderer_fap(r, map, fap, none, NULL), 0);
    assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_FULL), 0);
    return d;
}

/* the chin: *shadow the darkest row below the brightest (log), *peak the brightest 5 x 5 mean,
 * *steep the steepest brightening down the profile (log per eye distance) */
static void chin_profile(const EfImage *full, const EfImage *none, const EfShape *d, double *shadow, double *peak, double *steep)
{
    const double iod = iod_of(d);
    const int xc = (int)lround(d->x[57]), hw = (int)lround(0.08 * iod);
    const int y0 = (int)ceil(d->y[57] + 0.04 * iod), y1 = (int)floor(d->y[8]) - 2;
    assert_true(y1 - y0 > 10 && y1 - y0 < 1000);
    double prof[1000];
    int n = 0, ib = 0;
    for (int y = y0; y <= y1; y++) {
        double a = 0, b = 0;
        for (int yy = y - 1; yy <= y + 1; yy++) /* 3 rows: the profile, not single pixels */
            for (int x = xc - hw; x <= xc + hw; x++) a += luma_px(full, x, yy), b += luma_px(none, x, yy);
        prof[n] = log((a + 1) / (b + 1));
        if (prof[n] > prof[ib]) ib = n;
        n++;
    }
    *shadow = 0;
    for (int k = ib; k < n; k++) *shadow = fmin(*shadow, prof[k]);
    *steep = 0;
    for (int k = 2; k < n; k++) *steep = fmax(*steep, (prof[k] - prof[k - 2]) / 2 * iod);
    *peak = -1;
    const int xr = (int)lround(0.22 * iod);
    for (int y = y0; y <= y1; y += 2)
        for (int x = xc - xr; x <= xc + xr; x += 2) *peak = fmax(*peak, lr_at(full, none, x, y, 2));
}

EF_TEST(test_chin_boss_is_a_lit_bulge)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    LondonFace lf = {.data = data, LONDON_IDS(k_faces)};
    double worst_shadow = -1, worst_peak = 0, worst_steep = 0;
    while (london_next(&lf)) {
        EfImage *none = ef_image_clone(lf.img);
        for (int e = 0; e < 2; e++) {
            const EfShape d = render_pair(lf.r, map, e ? k_sad : k_anger, lf.out, none);
            double shadow, peak, steep;
            chin_profile(lf.out, none, &d, &shadow, &peak, &steep);
            fprintf(stderr, "London %03d %s: the boss's lower slope %.3f, brightest %.3f, steepest brightening down %.2f / eye distance\n",
                    lf.id, e ? "sadness" : "anger", shadow, peak, steep);
            worst_shadow = fmax(worst_shadow, shadow), worst_peak = fmax(worst_peak, peak), worst_steep = fmax(worst_steep, steep);
        }
        ef_image_free(none);
    }
    ef_fapmap_free(map);
    assert_true(lf.tested >= 5);
    fprintf(stderr, "worst: lower slope %.3f (<= -0.015), brightest %.3f (<= log 1.13 = 0.122), steepest %.2f (<= 3)\n", worst_shadow, worst_peak,
            worst_steep);
    assert_true(worst_shadow <= -0.015);
    assert_true(worst_peak <= log(1.13));
    assert_true(worst_steep <= 3.0);
}

/* the nose's box: the steepest vertical step over the darkest 3 x 3 mean's depth (per eye
 * distance) */
static double nose_sharpness(const EfImage *full, const EfImage *none, const EfShape *d)
{
    const double iod = iod_of(d);
    const int x0 = (int)ceil(d->x[39]), x1 = (int)floor(d->x[42]);
    const int y0 = (int)ceil(d->y[27] + 0.05 * iod), y1 = (int)floor(d->y[27] + 0.45 * (d->y[30] - d->y[27]));
    double dark = 0, step = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            const double v = lr_at(full, none, x, y, 1);
            dark = fmin(dark, v);
            const double g = fabs(lr_at(full, none, x, y + 1, 0) - lr_at(full, none, x, y - 1, 0)) / 2 * iod;
            step = fmax(step, g);
        }
    assert_true(dark < -0.02);
    return step / -dark;
}

EF_TEST(test_nose_wrinkles_are_soft_folds)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    LondonFace lf = {.data = data, LONDON_IDS(k_faces)};
    double worst = 0;
    while (london_next(&lf)) {
        EfImage *none = ef_image_clone(lf.img);
        const EfShape d = render_pair(lf.r, map, k_disgust, lf.out, none);
        const double sharp = nose_sharpness(lf.out, none, &d);
        fprintf(stderr, "London %03d disgust: the nose's steepest step / depth %.1f per eye distance\n", lf.id, sharp);
        worst = fmax(worst, sharp);
        ef_image_free(none);
    }
    ef_fapmap_free(map);
    assert_true(lf.tested >= 5);
    fprintf(stderr, "worst %.1f (<= 45)\n", worst);
    assert_true(worst <= 45);
}

EF_TEST_MAIN(test_chin_boss_is_a_lit_bulge, test_nose_wrinkles_are_soft_folds)
