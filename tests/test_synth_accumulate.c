/* Tests for synth/synth.c's ef_synth_accumulate (synth/synth_internal.h), the M-step sums of one
 * frame kept in vector registers: bit for bit the plain loop over components and elements (the
 * same products added in the same order), for the sizes the estimators use (12 and 36 FAPs,
 * diagonal), sizes that leave a remainder past the 24-double chunks, and full covariances. */
#include "tests/testutil.h"

#include <math.h>

#include "core/rng.h"
#include "synth/synth.h"
#include "synth/synth_internal.h"
#include "trainer/ssdbn.h"

static uint64_t g_rng = 0x9E3779B97F4A7C15ULL; /* Marsaglia xorshift64, core/rng.h */
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }

/* S states, M mixtures in the v stream of dimension D, diagonal or full; random means and
 * covariances (full: A A' + 2 I). */
static EfSsdbn *model(int S, int M, int D, int full)
{
    EfSsdbn *m = ef_ssdbn_new(S, 1, M, 1, D, 0, full);
    assert_non_null(m);
    static double mu[64], cov[64 * 64], A[64 * 64];
    double w[16];
    for (int j = 0; j < S; j++) {
        for (int k = 0; k < M; k++) w[k] = 0.2 + urand();
        assert_int_equal(ef_ssdbn_set_weights(m, 1, j, w), 0);
        for (int k = 0; k < M; k++) {
            for (int d = 0; d < D; d++) mu[d] = 100 * (urand() - 0.5);
            if (full) {
                for (int i = 0; i < D * D; i++) A[i] = urand() - 0.5;
                for (int a = 0; a < D; a++)
                    for (int b = 0; b < D; b++) {
                        double v = a == b ? 2.0 : 0.0;
                        for (int c = 0; c < D; c++) v += A[a * D + c] * A[b * D + c];
                        cov[a * D + b] = v;
                    }
            } else {
                for (int d = 0; d < D; d++) cov[d] = 5 + 100 * urand();
            }
            assert_int_equal(ef_ssdbn_set_gaussian(m, 1, j, k, mu, cov), 0);
        }
    }
    return m;
}

EF_TEST(test_accumulate_is_the_plain_loop_bit_for_bit)
{
    const struct {
        int S, M, D, full;
    } cases[] = {{4, 4, 12, 0}, {4, 4, 36, 0}, {3, 2, 13, 0}, {2, 3, 5, 0}, {1, 1, 1, 0}, {4, 4, 40, 0}, {3, 2, 4, 1}, {2, 2, 7, 1}};
    for (size_t q = 0; q < sizeof cases / sizeof *cases; q++) {
        const int S = cases[q].S, M = cases[q].M, D = cases[q].D, full = cases[q].full;
        EfSsdbn *m = model(S, M, D, full);
        EfSynthGauss g;
        assert_int_equal(ef_synth_gauss_init(&g, m), 0);
        const int np = full ? D * D : D, n = np + D;
        for (int rep = 0; rep < 20; rep++) {
            double r[256], z = 0;
            for (int c = 0; c < S * M; c++) {
                /* some exact zeros and weights below the cut of 1e-15 */
                r[c] = rep % 3 == 0 && c % 3 == 1 ? 0.0 : (c % 5 == 2 ? 1e-17 : urand());
                z += r[c];
            }
            for (int c = 0; c < S * M; c++) r[c] /= z;
            double prec[64 * 64], pm[64], rp[64 * 64 + 64];
            ef_synth_accumulate(&g, r, prec, pm);
            /* the reference: each element's sum over the components in order */
            for (int a = 0; a < n; a++) {
                double s = 0.0;
                for (int c = 0; c < S * M; c++)
                    if (r[c] > 1e-15) s += r[c] * g.pp[(size_t)c * n + a];
                rp[a] = s;
            }
            if (memcmp(prec, rp, (size_t)np * sizeof *prec) || memcmp(pm, rp + np, (size_t)D * sizeof *pm))
                fail_msg("S %d M %d D %d full %d: the sums differ from the plain loop's", S, M, D, full);
            /* and the sums are what they claim: sum r P and sum r P mu from the model */
            for (int a = 0; a < D; a++) {
                double sp = 0.0, sm = 0.0;
                for (int j = 0; j < S; j++)
                    for (int k = 0; k < M; k++) {
                        const double w = r[j * M + k];
                        if (!(w > 1e-15)) continue;
                        const double *cv = ef_ssdbn_cov(m, 1, j, k), *mu = ef_ssdbn_mean(m, 1, j, k);
                        if (!full) {
                            sp += w / cv[a];
                            sm += w * mu[a] / cv[a];
                        }
                    }
                if (!full && (fabs(prec[a] - sp) > 1e-12 * fabs(sp) || fabs(pm[a] - sm) > 1e-10 * (fabs(sm) + 1)))
                    fail_msg("D %d: FAP %d: precision %.17g (model %.17g), P mu %.17g (model %.17g)", D, a, prec[a], sp,
                             pm[a], sm);
            }
        }
        ef_synth_gauss_free(&g);
        ef_ssdbn_free(m);
    }
}

EF_TEST_MAIN(test_accumulate_is_the_plain_loop_bit_for_bit)
