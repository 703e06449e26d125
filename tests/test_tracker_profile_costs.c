/* Tests the search's vector kernels (session 17): ef_profile_costs, the 2m+1 window costs of a
 * strip two or four windows at a time, must give the costs of ef_profile_normalise +
 * ef_profile_mahal bit for bit (the tracker's output is unchanged by it: docs/tracker.md,
 * "Cost"), on either path; ef_profile_strip's unclamped inside path and its memoised pyramid
 * level must give the strips an independent bilinear sampler gives. */
#include "tests/testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "tracker/asm_internal.h"
#include "tracker/profile_internal.h"

#define MODEL EF_SOURCE_DIR "/sample_data/models/tracker.efasm"

/* The costs one window at a time, as the search computed them before the kernel. */
static void scalar_costs(const double *g, int n, int plen, double eps, const double *mu, const double *ic, double *cost)
{
    double v[EF_ASM_MAX_PLEN];
    for (int c = 0; c < n; c++) {
        ef_profile_normalise(g + c, plen, eps, v);
        cost[c] = ef_profile_mahal(v, mu, ic, plen);
    }
}

/* Random strips (flat ones, steps, large and tiny values among them), means and inverse
 * covariances (not symmetric: the kernel must read the rows as the scalar code does), every
 * profile length and window count the model file allows: the same bits on both paths. */
static void test_costs_bitwise(void **state)
{
    (void)state;
    uint64_t rng = ef_rng_seed(17);
    int widths_seen[5] = {0}, cases = 0;
    for (int plen = 3; plen <= EF_ASM_MAX_PLEN; plen += 2)
        for (int n = 1; n <= 33; n++)
            for (int rep = 0; rep < 6; rep++) {
                double g[2 * (EF_ASM_MAX_PLEN + 16) + 1], mu[EF_ASM_MAX_PLEN], ic[EF_ASM_MAX_PLEN * EF_ASM_MAX_PLEN];
                int len = n + plen - 1;
                for (int j = 0; j < len; j++) {
                    double u = ef_rng_uniform(&rng) - 0.5;
                    g[j] = rep == 0 ? 0 : rep == 1 ? (j < len / 2 ? -40.0 : 90.0) : rep == 2 ? u * 1e-7 : rep == 3 ? u * 1e6 : u * 120;
                }
                for (int j = 0; j < plen; j++) mu[j] = 2 * ef_rng_uniform(&rng) - 1;
                for (int k = 0; k < plen * plen; k++) ic[k] = 4 * ef_rng_uniform(&rng) - 1;
                double eps = rep == 5 ? 0.5 : 2.0, want[64], got[64];
                scalar_costs(g, n, plen, eps, mu, ic, want);
                double untouched;
                memset(&untouched, 0xff, sizeof untouched);
                for (int w = 0; w <= 4; w += 2) { /* 0: ef_profile_costs itself */
                    memset(got, 0xff, sizeof got);
                    int used = w ? ef_profile_costs_width(w, g, n, plen, eps, mu, ic, got) : 0;
                    if (!w) ef_profile_costs(g, n, plen, eps, mu, ic, got);
                    if (w) assert_true(used == 2 || used == 4);
                    widths_seen[used] = 1;
                    if (memcmp(want, got, sizeof(double) * (size_t)n)) {
                        for (int c = 0; c < n; c++)
                            if (memcmp(&want[c], &got[c], sizeof(double)))
                                printf("plen %d n %d rep %d width %d window %d: %.17g vs %.17g\n", plen, n, rep, used, c,
                                       want[c], got[c]);
                        fail();
                    }
                    assert_memory_equal(&got[n], &untouched, sizeof untouched); /* nothing written past the n costs */
                }
                cases++;
            }
    printf("%d cases bit-identical; paths run: two-double %s, AVX2 %s\n", cases, widths_seen[2] ? "yes" : "no",
           widths_seen[4] ? "yes" : "no (no AVX2 here)");
    assert_true(widths_seen[2]);
}

/* ef_profile_strip against a bilinear sampler written here, for strips inside the image and
 * across its border, with the step (and so the memoised pyramid level) changing between calls. */
static double ref_sample(const uint8_t *px, int w, int h, double x, double y)
{
    x = x < 0 ? 0 : x > w - 1.001 ? w - 1.001 : x;
    y = y < 0 ? 0 : y > h - 1.001 ? h - 1.001 : y;
    int x0 = (int)x, y0 = (int)y;
    double fx = x - x0, fy = y - y0;
    double a = px[y0 * w + x0] * (1 - fx) + px[y0 * w + x0 + 1] * fx;
    double b = px[(y0 + 1) * w + x0] * (1 - fx) + px[(y0 + 1) * w + x0 + 1] * fx;
    return a * (1 - fy) + b * fy;
}

static void test_strip(void **state)
{
    (void)state;
    enum { W = 97, H = 83 };
    static uint8_t px[W * H];
    uint64_t rng = ef_rng_seed(22);
    for (int k = 0; k < W * H; k++) px[k] = (uint8_t)(255 * ef_rng_uniform(&rng));
    EfPyr pyr;
    ef_pyr_init(&pyr, px, W, H);
    const int half = 6, m = 3, ns = 2 * (half + m) + 1;
    int n_in = 0, n_out = 0;
    for (int k = 0; k < 400; k++) {
        double x = -10 + (W + 20) * ef_rng_uniform(&rng), y = -10 + (H + 20) * ef_rng_uniform(&rng);
        double a = 6.283185307179586 * ef_rng_uniform(&rng), nx = cos(a), ny = sin(a);
        double scale = k % 3 == 2 ? 1.7 : 0.4 + 0.3 * ef_rng_uniform(&rng); /* level 0 (or 1 at 1.7) */
        double g[2 * (EF_ASM_MAX_PLEN + 16) + 1];
        assert_int_equal(ef_profile_strip(&pyr, x, y, nx, ny, scale, 0, half, m, g), 0);
        int p = scale > 1.5 ? 1 : 0; /* floor(log2(step) + 0.5) */
        assert_true(ef_pyr_get(&pyr, p) == p);
        double f = 1.0 / (1 << p), st = scale * f, s[64];
        int r = half + m + 1, inside = 1;
        for (int j = 0; j < ns + 2; j++) {
            double o = (j - r) * st, sx = x * f + o * nx, sy = y * f + o * ny;
            inside &= sx >= 0 && sy >= 0 && sx <= pyr.w[p] - 1.001 && sy <= pyr.h[p] - 1.001;
            s[j] = ref_sample(pyr.px[p], pyr.w[p], pyr.h[p], sx, sy);
        }
        n_in += inside;
        n_out += !inside;
        for (int j = 0; j < ns; j++) assert_true(fabs(g[j] - 0.5 * (s[j + 2] - s[j])) < 1e-9);
    }
    ef_pyr_free(&pyr);
    printf("strips: %d inside the image, %d across its border\n", n_in, n_out);
    assert_true(n_in > 50 && n_out > 50);
}

EF_TEST_MAIN(test_costs_bitwise, test_strip)
