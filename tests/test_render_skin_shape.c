/* Disgust's nose wrinkles (AU 9) as soft skin folds, not dark dashes (synth/appearance.c
 * build_nose, add_fold; docs/rendering.md "Disgust's nose wrinkles as soft folds (session
 * 17)"). The appearance alone, as in test_render_disgust_folds.c: per pixel the log luma ratio of
 * the full render over the geometry-only one (the same warp), on London 001 003 006 022 061 082 at
 * disgust's synthesized apex (scripts/judge_emotions.sh's; FAPs 3 19 21 31 33 35 37 51 52 53 59
 * 61). Session 17's cold review saw the wrinkles as dark dash strokes across the bridge.
 * In the nose's box (between the inner eye corners, from 0.05 eye distances below point 27, under
 * the glabella's nasion crease, to 0.45 of the way to 30) the steepest vertical step of the
 * ratio (central difference, pixels) over the darkest 3 x 3 mean's depth is at most 45 per eye
 * distance: a Gaussian shadow's is 0.61 / its sd, so a fall-off of 0.014 eye distances or wider.
 * Session 16's wrinkles (a 0.009 fall-off on their crisp side and a crease core of half that):
 * 54-74; now 29-40 (measured with this test on both renderers). */
#include "tests/render_util.h"

#include <stdlib.h>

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

EF_TEST_MAIN(test_nose_wrinkles_are_soft_folds)
