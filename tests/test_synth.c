/* Tests for synth/: MLPG against dense normal equations, the banded solver layout, Eq. 6
 * estimation (closed forms, N-best vs posterior), EM monotonicity, online mode, rendering,
 * and the eval/synth/render commands. */
#include "tests/testutil.h"
#include "tests/testcorpus.h"
#include "tests/testssdbn.h"

#include <dirent.h>
#include <math.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/linalg.h"
#include "adapters/cv.h"
#include "synth/mlpg.h"
#include "core/stats.h"
#include "trainer/modelset.h"
#include "core/corpus.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "core/trace.h"
#include "synth/render.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/rng.h"
#include "fapgen/fapgen.h"
#include "synth/synth.h"
#include "trainer/ssdbn.h"

/* Deterministic uniform random numbers in [0,1). */
static uint64_t g_rng = 88172645463325252ULL; /* Marsaglia xorshift64, core/rng.h */
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }

/* core/linalg.h's banded SPD solve (LAPACKE row-major 'L' band layout) against a dense LU
 * solve of the same random banded SPD matrix. */
static void test_band_solve_layout_matches_dense(void **state)
{
    (void)state;
    const int n = 9, kd = 3, nrhs = 2;
    double A[81] = {0}, ab[4 * 9], b[18], bd[18];
    for (int i = 0; i < n; i++)
        for (int j = i - kd < 0 ? 0 : i - kd; j <= i; j++) {
            double v = urand() - 0.5;
            if (i == j) v = 4.0 + urand();
            A[i * n + j] = A[j * n + i] = v;
        }
    for (int i = 0; i < n * nrhs; i++) b[i] = bd[i] = urand() * 2 - 1;
    for (int d = 0; d <= kd; d++)
        for (int j = 0; j < n; j++) ab[d * n + j] = (j + d < n) ? A[(j + d) * n + j] : 0.0;
    double Acopy[81];
    memcpy(Acopy, A, sizeof A);
    assert_int_equal(ef_linalg_band_spd_solve(n, kd, ab, nrhs, b), 0);
    assert_int_equal(ef_linalg_solve(n, Acopy, nrhs, bd), 0);
    for (int i = 0; i < n * nrhs; i++) assert_true(fabs(b[i] - bd[i]) < 1e-10);
}

/* Dense reference: builds W explicitly (T*od x T*D), forms W^T P W and W^T P mu, solves. */
static void dense_mlpg(int T, int D, const EfMlpgWindows *w, const double *prec, const double *pm, double *c)
{
    const int od = w->n_win * D, N = T * D, R = T * od;
    double *W = calloc((size_t)R * N, sizeof *W);
    double *A = calloc((size_t)N * N, sizeof *A);
    double *b = calloc((size_t)N, sizeof *b);
    for (int t = 0; t < T; t++)
        for (int k = 0; k < w->n_win; k++)
            for (int d = 0; d < D; d++) {
                int row = t * od + k * D + d;
                for (int tau = -w->half[k]; tau <= w->half[k]; tau++) {
                    int s = t + tau;
                    s = s < 0 ? 0 : (s > T - 1 ? T - 1 : s);
                    W[(size_t)row * N + s * D + d] += w->coef[k][tau + w->half[k]];
                }
            }
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < N; j++) {
            double s = 0;
            for (int r = 0; r < R; r++) s += W[(size_t)r * N + i] * prec[r] * W[(size_t)r * N + j];
            A[(size_t)i * N + j] = s;
        }
        double s = 0;
        for (int r = 0; r < R; r++) s += W[(size_t)r * N + i] * pm[r];
        b[i] = s;
    }
    assert_int_equal(ef_linalg_solve(N, A, 1, b), 0);
    memcpy(c, b, (size_t)N * sizeof *c);
    free(W);
    free(A);
    free(b);
}

static void test_mlpg_equals_dense_normal_equations(void **state)
{
    (void)state;
    for (int nw = 1; nw <= 3; nw++) {
        for (int T = 1; T <= 9; T += 4) {
            const int D = 3, od = nw * D;
            EfMlpgWindows w;
            ef_synth_mlpg_default_windows(&w, nw);
            double *prec = malloc(sizeof(double) * T * od), *pm = malloc(sizeof(double) * T * od);
            double *c = malloc(sizeof(double) * T * D), *cd = malloc(sizeof(double) * T * D);
            for (int i = 0; i < T * od; i++) {
                prec[i] = 0.2 + urand() * 3;
                pm[i] = prec[i] * (urand() * 10 - 5);
            }
            assert_int_equal(ef_synth_mlpg_diag(T, D, &w, prec, pm, c), 0);
            dense_mlpg(T, D, &w, prec, pm, cd);
            for (int i = 0; i < T * D; i++) assert_true(fabs(c[i] - cd[i]) < 1e-9 * (1 + fabs(cd[i])));
            free(prec);
            free(pm);
            free(c);
            free(cd);
        }
    }
    /* D = 12 (the FAPs: mlpg.c's own vector build), values from a formula so that the random
     * stream of the tests after this one is unchanged */
    {
        const int T = 30, D = 12, od = 3 * D;
        EfMlpgWindows w;
        ef_synth_mlpg_default_windows(&w, 3);
        double *prec = malloc(sizeof(double) * T * od), *pm = malloc(sizeof(double) * T * od);
        double *c = malloc(sizeof(double) * T * D), *cd = malloc(sizeof(double) * T * D);
        for (int i = 0; i < T * od; i++) {
            prec[i] = 0.2 + 3 * fabs(sin(1.7 * i + 0.3));
            pm[i] = prec[i] * 5 * sin(0.37 * i);
        }
        assert_int_equal(ef_synth_mlpg_diag(T, D, &w, prec, pm, c), 0);
        dense_mlpg(T, D, &w, prec, pm, cd);
        for (int i = 0; i < T * D; i++) assert_true(fabs(c[i] - cd[i]) < 1e-9 * (1 + fabs(cd[i])));
        free(prec);
        free(pm);
        free(c);
        free(cd);
    }
}

/* Full per-frame precision matrices: the block-banded MLPG against the dense normal equations
 * built from an explicit W. */
static void test_mlpg_full_equals_dense(void **state)
{
    (void)state;
    for (int T = 1; T <= 7; T += 3) {
        const int D = 3, nw = 3, od = nw * D, N = T * D, R = T * od;
        EfMlpgWindows w;
        ef_synth_mlpg_default_windows(&w, nw);
        double *P = calloc((size_t)T * od * od, sizeof *P), *pm = malloc(sizeof(double) * T * od);
        double *c = malloc(sizeof(double) * N), *W = calloc((size_t)R * N, sizeof *W);
        double *A = calloc((size_t)N * N, sizeof *A), *b = calloc(N, sizeof *b);
        for (int t = 0; t < T; t++) {
            double B[81];
            for (int i = 0; i < od * od; i++) B[i] = urand() - 0.5;
            for (int i = 0; i < od; i++)
                for (int j = 0; j < od; j++) {
                    double v = i == j ? 1.0 : 0.0;
                    for (int k = 0; k < od; k++) v += B[i * od + k] * B[j * od + k];
                    P[(size_t)t * od * od + i * od + j] = v;
                }
            for (int i = 0; i < od; i++) pm[t * od + i] = 10 * (urand() - 0.5);
        }
        assert_int_equal(ef_synth_mlpg_full(T, D, &w, P, pm, c), 0);
        for (int t = 0; t < T; t++)
            for (int k = 0; k < nw; k++)
                for (int d = 0; d < D; d++)
                    for (int tau = -w.half[k]; tau <= w.half[k]; tau++) {
                        int s2 = t + tau;
                        s2 = s2 < 0 ? 0 : (s2 > T - 1 ? T - 1 : s2);
                        W[(size_t)(t * od + k * D + d) * N + s2 * D + d] += w.coef[k][tau + w.half[k]];
                    }
        /* A = W^T blockdiag(P) W, b = W^T pm */
        for (int i = 0; i < N; i++) {
            for (int j = 0; j < N; j++) {
                double sum = 0;
                for (int t = 0; t < T; t++)
                    for (int r1 = 0; r1 < od; r1++)
                        for (int r2 = 0; r2 < od; r2++)
                            sum += W[(size_t)(t * od + r1) * N + i] * P[(size_t)t * od * od + r1 * od + r2] *
                                   W[(size_t)(t * od + r2) * N + j];
                A[(size_t)i * N + j] = sum;
            }
            double sum = 0;
            for (int r = 0; r < R; r++) sum += W[(size_t)r * N + i] * pm[r];
            b[i] = sum;
        }
        assert_int_equal(ef_linalg_solve(N, A, 1, b), 0);
        for (int i = 0; i < N; i++) assert_true(fabs(c[i] - b[i]) < 1e-8 * (1 + fabs(b[i])));
        free(P);
        free(pm);
        free(c);
        free(W);
        free(A);
        free(b);
    }
}

/* With only the static window MLPG is the per-frame precision-weighted mean (closed form);
 * with delta windows and a very confident zero-delta prior the trajectory is flat (the mean
 * of the static means weighted by their precisions). */
static void test_mlpg_closed_forms(void **state)
{
    (void)state;
    const int T = 6, D = 1;
    EfMlpgWindows w;
    ef_synth_mlpg_default_windows(&w, 1);
    double prec[6], pm[6], c[6];
    for (int t = 0; t < T; t++) {
        prec[t] = 1.0 + t;
        pm[t] = prec[t] * (t * 2.0 - 3);
    }
    assert_int_equal(ef_synth_mlpg_diag(T, D, &w, prec, pm, c), 0);
    for (int t = 0; t < T; t++) assert_true(fabs(c[t] - (t * 2.0 - 3)) < 1e-12);

    ef_synth_mlpg_default_windows(&w, 2);
    double p2[12], m2[12], c2[6], num = 0, den = 0;
    for (int t = 0; t < T; t++) {
        p2[2 * t] = 1.0 + t;
        m2[2 * t] = p2[2 * t] * (t * 2.0 - 3);
        num += m2[2 * t];
        den += p2[2 * t];
        p2[2 * t + 1] = 1e9;
        m2[2 * t + 1] = 0.0;
    }
    assert_int_equal(ef_synth_mlpg_diag(T, D, &w, p2, m2, c2), 0);
    for (int t = 0; t < T; t++) assert_true(fabs(c2[t] - num / den) < 1e-5);

    /* zero precision on the only window: not positive definite */
    for (int t = 0; t < T; t++) prec[t] = 0.0;
    ef_synth_mlpg_default_windows(&w, 1);
    assert_int_equal(ef_synth_mlpg_diag(T, D, &w, prec, pm, c), EF_ERR_NUMERIC);
}

/* ---------------------------------------------------------------- estimator */

/* A random model: S states, Me/Mv mixtures, dim_e 2, dim_v Dv, diagonal (or full v). */
static EfSsdbn *random_model(int S, int Me, int Mv, int Dv, int fullv, int end_last)
{
    EfSsdbn *m = ef_ssdbn_new(S, Me, Mv, 2, Dv, 0, fullv);
    assert_non_null(m);
    ef_ssdbn_set_end_last(m, end_last);
    double w[16], mu[64], cov[64 * 64];
    for (int j = 0; j < S; j++) {
        if (j < S - 1) assert_int_equal(ef_ssdbn_set_self_loop(m, j, 0.3 + 0.6 * urand()), 0);
        for (int s = 0; s < 2; s++) {
            const int M = s ? Mv : Me, D = s ? Dv : 2;
            for (int k = 0; k < M; k++) w[k] = 0.2 + urand();
            assert_int_equal(ef_ssdbn_set_weights(m, s, j, w), 0);
            for (int k = 0; k < M; k++) {
                for (int d = 0; d < D; d++) mu[d] = (s ? 40.0 : 1.0) * (urand() - 0.5) + (s ? 10.0 * j : 0.3 * j);
                if (s == 1 && fullv) {
                    double A[64 * 64];
                    for (int i = 0; i < D * D; i++) A[i] = urand() - 0.5;
                    for (int a = 0; a < D; a++)
                        for (int b = 0; b < D; b++) {
                            double v = a == b ? 2.0 : 0.0;
                            for (int c = 0; c < D; c++) v += A[a * D + c] * A[b * D + c];
                            cov[a * D + b] = v * (s ? 10.0 : 0.05);
                        }
                } else {
                    for (int d = 0; d < D; d++) cov[d] = (s ? 10.0 : 0.05) * (0.5 + 1.5 * urand());
                }
                assert_int_equal(ef_ssdbn_set_gaussian(m, s, j, k, mu, cov), 0);
            }
        }
    }
    return m;
}

/* Samples T frames of the e stream (and v, static) from a model along a random path. */
static void sample_model(const EfSsdbn *m, int T, double *ea, double *v)
{
    const int S = ef_ssdbn_n_states(m);
    int q = 0;
    for (int t = 0; t < T; t++) {
        if (t > 0 && q < S - 1 && urand() > ef_ssdbn_self_loop(m, q)) q++;
        /* force reaching the last state by the end */
        if (S - 1 - q > T - 1 - t) q++;
        for (int s = 0; s < 2; s++) {
            if (s == 1 && !v) continue;
            const int D = ef_ssdbn_dim(m, s);
            const double u = urand();
            double z[64];
            for (int d = 0; d < D; d++) {
                double u1 = urand() + 1e-12, u2 = urand();
                z[d] = sqrt(-2 * log(u1)) * cos(2 * M_PI * u2);
            }
            double *out = s ? v + (size_t)t * D : ea + (size_t)t * 2;
            ef_test_ssdbn_draw(m, s, q, u, z, out);
            if (s == 0)
                for (int d = 0; d < D; d++) out[d] = fmax(-1.0, fmin(1.0, out[d]));
        }
    }
}

/* Independent brute force: log of a diagonal GMM at y, computed here from the parameters. */
static double bf_gmm(const EfSsdbn *m, int s, int j, const double *y)
{
    const int M = ef_ssdbn_n_mix(m, s), D = ef_ssdbn_dim(m, s);
    double tot = 0;
    for (int k = 0; k < M; k++) {
        const double *mu = ef_ssdbn_mean(m, s, j, k), *cv = ef_ssdbn_cov(m, s, j, k);
        double l = log(exp(ef_ssdbn_log_weight(m, s, j, k)));
        for (int d = 0; d < D; d++) l += -0.5 * log(2 * M_PI * cv[d]) - 0.5 * (y[d] - mu[d]) * (y[d] - mu[d]) / cv[d];
        tot += exp(l);
    }
    return log(tot);
}

/* Brute force over every allowed state path: log p(E [, V]) and the state posteriors (gamma
 * may be NULL). Frames 0..T-1; with_v 0 = E only. Diagonal models only. */
static double bf_posterior(const EfSsdbn *m, const double *ea, const double *v, int T, double *gamma)
{
    const int S = ef_ssdbn_n_states(m), Dv = ef_ssdbn_dim(m, 1), end_last = ef_ssdbn_end_last(m);
    const double we = ef_ssdbn_stream_weight(m, 0), wv = ef_ssdbn_stream_weight(m, 1);
    int q[64];
    double tot = 0, ref = NAN;
    if (gamma) memset(gamma, 0, sizeof(double) * T * S);
    /* enumerate the T-1 binary move decisions */
    for (long code = 0; code < (1L << (T - 1)); code++) {
        q[0] = 0;
        int ok = 1;
        double lp = 0;
        for (int t = 1; t < T && ok; t++) {
            const int move = (code >> (t - 1)) & 1;
            const double a = ef_ssdbn_self_loop(m, q[t - 1]);
            if (move) {
                if (q[t - 1] == S - 1) ok = 0;
                q[t] = q[t - 1] + 1;
                lp += log(1 - a);
            } else {
                q[t] = q[t - 1];
                lp += log(a);
            }
        }
        if (!ok || (end_last && q[T - 1] != S - 1)) continue;
        for (int t = 0; t < T; t++) {
            lp += we * bf_gmm(m, 0, q[t], ea + 2 * t);
            if (v) lp += wv * bf_gmm(m, 1, q[t], v + (size_t)Dv * t);
        }
        if (isnan(ref)) ref = lp;
        const double p = exp(lp - ref);
        tot += p;
        if (gamma)
            for (int t = 0; t < T; t++) gamma[t * S + q[t]] += p;
    }
    if (gamma)
        for (int i = 0; i < T * S; i++) gamma[i] /= tot;
    return ref + log(tot);
}

/* One EM update computed by brute force: v'_t = sum_jk r P mu / sum_jk r P (diagonal). */
static void bf_em_update(const EfSsdbn *m, const double *ea, const double *v, int T, double *out)
{
    const int S = ef_ssdbn_n_states(m), M = ef_ssdbn_n_mix(m, 1), D = ef_ssdbn_dim(m, 1);
    double gamma[64 * 8];
    bf_posterior(m, ea, v, T, gamma);
    for (int t = 0; t < T; t++)
        for (int d = 0; d < D; d++) {
            double num = 0, den = 0;
            for (int j = 0; j < S; j++) {
                double rj[16], z = 0;
                for (int k = 0; k < M; k++) {
                    const double *mu = ef_ssdbn_mean(m, 1, j, k), *cv = ef_ssdbn_cov(m, 1, j, k);
                    double l = ef_ssdbn_log_weight(m, 1, j, k);
                    if (v)
                        for (int e = 0; e < D; e++)
                            l += -0.5 * log(2 * M_PI * cv[e]) - 0.5 * pow(v[t * D + e] - mu[e], 2) / cv[e];
                    rj[k] = exp(l);
                    z += rj[k];
                }
                for (int k = 0; k < M; k++) {
                    const double r = gamma[t * S + j] * rj[k] / z;
                    const double *mu = ef_ssdbn_mean(m, 1, j, k), *cv = ef_ssdbn_cov(m, 1, j, k);
                    num += r * mu[d] / cv[d];
                    den += r / cv[d];
                }
            }
            out[t * D + d] = num / den;
        }
}

static void test_single_state_single_mixture_gives_the_mean(void **state)
{
    (void)state;
    for (int full = 0; full <= 1; full++) {
        EfSsdbn *m = random_model(1, 2, 1, 5, full, 1);
        const int T = 7;
        double ea[14], fap[35];
        sample_model(m, T, ea, NULL);
        for (int meth = 0; meth < 2; meth++) {
            EfSynthOpts o;
            ef_synth_opts_default(&o);
            o.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
            o.method = meth ? EF_SYNTH_POSTERIOR : EF_SYNTH_NBEST;
            EfSynthInfo info;
            assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap, NULL, &info), 0);
            const double *mu = ef_ssdbn_mean(m, 1, 0, 0);
            for (int t = 0; t < T; t++)
                for (int d = 0; d < 5; d++) assert_true(fabs(fap[t * 5 + d] - mu[d]) < 1e-9);
        }
        ef_ssdbn_free(m);
    }
}

/* The first estimate is Eq. 6 as printed (weights c, E-only state posterior), and every EM
 * iteration equals a brute-force EM update over all paths and mixtures. */
static void test_em_iterations_match_brute_force(void **state)
{
    (void)state;
    EfSsdbn *m = random_model(3, 2, 3, 2, 0, 1);
    const int T = 8, D = 2;
    double ea[16], v[16], ref[16], fap[16];
    sample_model(m, T, ea, v);
    bf_em_update(m, ea, NULL, T, ref); /* V^(0) */
    for (int k = 0; k <= 4; k++) {
        EfSynthOpts o;
        ef_synth_opts_default(&o);
        o.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
        o.max_iters = k;
        o.tol = 0;
        EfSynthInfo info;
        double lps[8];
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap, lps, &info), 0);
        assert_int_equal(info.iters, k);
        for (int i = 0; i < T * D; i++) assert_true(fabs(fap[i] - ref[i]) < 1e-8 * (1 + fabs(ref[i])));
        /* log p(E, V^(k)) by brute force */
        assert_true(fabs(lps[k] - bf_posterior(m, ea, ref, T, NULL)) < 1e-8 * fabs(lps[k]));
        assert_true(fabs(info.logp_e - bf_posterior(m, ea, NULL, T, NULL)) < 1e-8 * fabs(info.logp_e));
        double next[16];
        bf_em_update(m, ea, ref, T, next);
        memcpy(ref, next, sizeof next);
    }
    ef_ssdbn_free(m);
}

static void test_nbest_with_all_paths_equals_posterior(void **state)
{
    (void)state;
    for (int end_last = 0; end_last <= 1; end_last++) {
        EfSsdbn *m = random_model(3, 2, 2, 3, 0, end_last);
        const int T = 7, D = 3;
        double ea[14], a[21], b[21], c[21];
        sample_model(m, T, ea, NULL);
        EfSynthOpts o;
        ef_synth_opts_default(&o);
        o.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
        o.max_iters = 6;
        o.tol = 0;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, a, NULL, NULL), 0);
        o.method = EF_SYNTH_NBEST;
        o.n_best = 1000; /* more than the 64 paths of 7 frames */
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, b, NULL, NULL), 0);
        for (int i = 0; i < T * D; i++) assert_true(fabs(a[i] - b[i]) < 1e-7 * (1 + fabs(a[i])));
        /* and with a single path it is something else (the test can fail) */
        o.n_best = 1;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, c, NULL, NULL), 0);
        double diff = 0;
        for (int i = 0; i < T * D; i++) diff = fmax(diff, fabs(a[i] - c[i]));
        assert_true(diff > 1e-6);
        ef_ssdbn_free(m);
    }
}

/* The default topology (the chain made bidirectional): EM is exact (monotone, log p that of the
 * bidirectional model); on a two-state model whose states are "neutral" and "apex" the FAPs
 * follow a curve up, back down and up again, where the paper's chain stays up. */
static void test_bidirectional_follows_the_curve(void **state)
{
    (void)state;
    EfSsdbn *m = random_model(4, 3, 4, 12, 0, 1);
    const int T = 80, D = 12;
    double *ea = malloc(sizeof(double) * T * 2), *fap = malloc(sizeof(double) * T * D);
    sample_model(m, T, ea, NULL);
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    o.max_iters = 20;
    o.tol = 0;
    double lps[21];
    EfSynthInfo info;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap, lps, &info), 0);
    for (int k = 1; k <= 20; k++) assert_true(lps[k] >= lps[k - 1] - 1e-9 * fabs(lps[k]));
    EfSsdbn *bm = ef_ssdbn_clone(m);
    assert_int_equal(ef_ssdbn_make_bidirectional(bm), 0);
    double check;
    assert_int_equal(ef_synth_loglik_ev(bm, ea, fap, T, &check), 0);
    assert_true(fabs(check - info.logp) < 1e-9 * fabs(check));
    /* the bidirectional model given explicitly gives the same estimate */
    double *fap2 = malloc(sizeof(double) * T * D);
    assert_int_equal(ef_synth_estimate(bm, ea, T, &o, fap2, NULL, NULL), 0);
    for (int i = 0; i < T * D; i++) assert_true(fap2[i] == fap[i]);
    o.method = EF_SYNTH_NBEST;
    o.topology = EF_SYNTH_TOPO_BIDIR;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap2, NULL, NULL), EF_ERR_RANGE);
    o.topology = EF_SYNTH_TOPO_CHAIN;
    assert_int_equal(ef_synth_estimate(bm, ea, T, &o, fap2, NULL, NULL), EF_ERR_RANGE);
    free(fap2);
    ef_ssdbn_free(bm);
    ef_ssdbn_free(m);
    /* neutral / apex: state 0 at (E, A) = 0 with FAPs 0, state 1 at (0.7, 0.5) with FAPs 100 */
    EfSsdbn *h = ef_ssdbn_new(2, 1, 1, 2, D, 0, 0);
    double mu0[2] = {0, 0}, mu1[2] = {0.7, 0.5}, ce[2] = {0.01, 0.01}, v0[12] = {0}, v1[12], cv[12];
    for (int d = 0; d < D; d++) v1[d] = 100, cv[d] = 25;
    assert_int_equal(ef_ssdbn_set_gaussian(h, 0, 0, 0, mu0, ce), 0);
    assert_int_equal(ef_ssdbn_set_gaussian(h, 0, 1, 0, mu1, ce), 0);
    assert_int_equal(ef_ssdbn_set_gaussian(h, 1, 0, 0, v0, cv), 0);
    assert_int_equal(ef_ssdbn_set_gaussian(h, 1, 1, 0, v1, cv), 0);
    assert_int_equal(ef_ssdbn_set_self_loop(h, 0, 0.9), 0);
    for (int t = 0; t < T; t++) { /* up on 10..29 and 50..69 */
        const int up = (t >= 10 && t < 30) || (t >= 50 && t < 70);
        ea[2 * t] = up ? 0.7 : 0.0;
        ea[2 * t + 1] = up ? 0.5 : 0.0;
    }
    ef_synth_opts_default(&o);
    assert_int_equal(ef_synth_estimate(h, ea, T, &o, fap, NULL, NULL), 0);
    for (int t = 0; t < T; t++) {
        const int up = (t >= 10 && t < 30) || (t >= 50 && t < 70);
        assert_true(fabs(fap[t * D] - (up ? 100.0 : 0.0)) < 1e-3);
    }
    o.topology = EF_SYNTH_TOPO_CHAIN;
    assert_int_equal(ef_synth_estimate(h, ea, T, &o, fap, NULL, NULL), 0);
    assert_true(fap[40 * D] > 99.0); /* the paper's chain: stays at the apex between the bumps */
    ef_ssdbn_free(h);
    free(ea);
    free(fap);
}

static void test_posterior_em_is_monotone(void **state)
{
    (void)state;
    for (int full = 0; full <= 1; full++) {
        EfSsdbn *m = random_model(4, 3, 4, 12, full, 1);
        const int T = 60, D = 12;
        double *ea = malloc(sizeof(double) * T * 2), *fap = malloc(sizeof(double) * T * D);
        sample_model(m, T, ea, NULL);
        EfSynthOpts o;
        ef_synth_opts_default(&o);
        o.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
        o.max_iters = 25;
        o.tol = 0;
        double lps[26];
        EfSynthInfo info;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap, lps, &info), 0);
        assert_int_equal(info.iters, 25);
        for (int k = 1; k <= 25; k++) assert_true(lps[k] >= lps[k - 1] - 1e-9 * fabs(lps[k]));
        assert_true(lps[25] > lps[0]);
        double check;
        assert_int_equal(ef_synth_loglik_ev(m, ea, fap, T, &check), 0);
        assert_true(fabs(check - info.logp) < 1e-9 * fabs(check));
        free(ea);
        free(fap);
        ef_ssdbn_free(m);
    }
}

/* A delta model: MLPG's EM is monotone too; its deltas equal the trainer's windows; with
 * uninformative delta Gaussians MLPG reduces to the posterior method on the static part. */
static EfSsdbn *delta_model(int S, int M, int D, double delta_var)
{
    EfSsdbn *st = random_model(S, 2, M, D, 0, 1);
    EfSsdbn *m = ef_ssdbn_new(S, 2, M, 2, 3 * D, 0, 0);
    assert_non_null(m);
    assert_int_equal(ef_ssdbn_set_deltas(m, 1), 0);
    double w[16], mu[64], cov[64];
    for (int j = 0; j < S; j++) {
        if (j < S - 1) ef_ssdbn_set_self_loop(m, j, ef_ssdbn_self_loop(st, j));
        for (int s = 0; s < 2; s++) {
            const int Ms = ef_ssdbn_n_mix(st, s);
            for (int k = 0; k < Ms; k++) w[k] = exp(ef_ssdbn_log_weight(st, s, j, k));
            ef_ssdbn_set_weights(m, s, j, w);
            for (int k = 0; k < Ms; k++) {
                if (s == 0) {
                    ef_ssdbn_set_gaussian(m, 0, j, k, ef_ssdbn_mean(st, 0, j, k), ef_ssdbn_cov(st, 0, j, k));
                    continue;
                }
                for (int d = 0; d < D; d++) {
                    mu[d] = ef_ssdbn_mean(st, 1, j, k)[d];
                    cov[d] = ef_ssdbn_cov(st, 1, j, k)[d];
                    mu[D + d] = urand() - 0.5;
                    mu[2 * D + d] = urand() - 0.5;
                    cov[D + d] = delta_var * (0.5 + urand());
                    cov[2 * D + d] = delta_var * (0.5 + urand());
                }
                assert_int_equal(ef_ssdbn_set_gaussian(m, 1, j, k, mu, cov), 0);
            }
        }
    }
    ef_ssdbn_free(st);
    return m;
}

static void test_mlpg_method(void **state)
{
    (void)state;
    const int T = 50, D = 4;
    double ea[100], a[200], b[200];
    /* windows = the trainer's deltas */
    {
        double c[200], o1[600], o2[600];
        for (int i = 0; i < T * D; i++) c[i] = urand() * 10;
        EfMlpgWindows w;
        ef_synth_mlpg_default_windows(&w, 3);
        ef_synth_mlpg_apply_windows(T, D, &w, c, o1);
        ef_ssdbn_append_deltas(c, T, D, o2);
        for (int i = 0; i < T * 3 * D; i++) assert_true(fabs(o1[i] - o2[i]) < 1e-12);
    }
    EfSsdbn *m = delta_model(3, 3, D, 0.5);
    sample_model(m, T, ea, NULL);
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    o.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
    o.method = EF_SYNTH_MLPG;
    o.max_iters = 15;
    o.tol = 0;
    double lps[16];
    EfSynthInfo info;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, a, lps, &info), 0);
    for (int k = 1; k <= 15; k++) assert_true(lps[k] >= lps[k - 1] - 1e-9 * fabs(lps[k]));
    double check;
    assert_int_equal(ef_synth_loglik_ev(m, ea, a, T, &check), 0);
    assert_true(fabs(check - info.logp) < 1e-9 * fabs(check));
    /* the posterior method on a delta model is not smoother; MLPG is */
    o.method = EF_SYNTH_POSTERIOR;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, b, NULL, NULL), 0);
    double s2a = 0, s2b = 0;
    for (int t = 1; t < T - 1; t++)
        for (int d = 0; d < D; d++) {
            s2a += pow(a[(t + 1) * D + d] - 2 * a[t * D + d] + a[(t - 1) * D + d], 2);
            s2b += pow(b[(t + 1) * D + d] - 2 * b[t * D + d] + b[(t - 1) * D + d], 2);
        }
    assert_true(s2a < s2b);
    ef_ssdbn_free(m);

    /* huge delta variances: MLPG == posterior on the static marginal */
    m = delta_model(3, 2, D, 1e12);
    sample_model(m, T, ea, NULL);
    o.method = EF_SYNTH_MLPG;
    o.max_iters = 5;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, a, NULL, NULL), 0);
    o.method = EF_SYNTH_POSTERIOR;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, b, NULL, NULL), 0);
    for (int i = 0; i < T * D; i++) assert_true(fabs(a[i] - b[i]) < 1e-4 * (1 + fabs(b[i])));
    /* mlpg on a model without deltas is refused */
    EfSsdbn *nd = random_model(2, 1, 1, 2, 0, 1);
    assert_int_equal(ef_synth_estimate(nd, ea, T, &o, a, NULL, NULL), 0);
    o.method = EF_SYNTH_MLPG;
    assert_int_equal(ef_synth_estimate(nd, ea, T, &o, a, NULL, NULL), EF_ERR_RANGE);
    ef_ssdbn_free(nd);
    ef_ssdbn_free(m);
}

/* One workspace reused over different models, lengths and methods gives the same results as
 * fresh allocations. */
static void test_workspace_reuse(void **state)
{
    (void)state;
    EfSsdbn *a = random_model(3, 2, 3, 4, 0, 1), *b = delta_model(2, 2, 4, 0.5);
    EfSynthWork *w = ef_synth_work_new();
    assert_non_null(w);
    const int Ts[4] = {30, 8, 45, 12};
    for (int i = 0; i < 8; i++) {
        const int T = Ts[i % 4];
        const EfSsdbn *m = i % 3 == 2 ? b : a;
        double ea[90], x[180], y[180];
        sample_model(m, T, ea, NULL);
        EfSynthOpts o;
        ef_synth_opts_default(&o);
        o.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
        o.method = (EfSynthMethod)(i % 3);
        o.n_best = 3 + i;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, x, NULL, NULL), 0);
        memset(y, 0, sizeof y);
        assert_int_equal(ef_synth_estimate_ws(w, m, ea, T, &o, y, NULL, NULL), 0);
        assert_memory_equal(x, y, sizeof(double) * T * 4);
    }
    ef_synth_work_free(w);
    ef_synth_work_free(NULL);
    ef_ssdbn_free(a);
    ef_ssdbn_free(b);
}

static void test_pick_model_and_errors(void **state)
{
    (void)state;
    EfSsdbn *ms[3];
    for (int i = 0; i < 3; i++) ms[i] = random_model(3, 2, 2, 3, 0, 1);
    const int T = 40;
    double ea[80], lp[3], fap[120];
    for (int truth = 0; truth < 3; truth++) {
        sample_model(ms[truth], T, ea, NULL);
        int best = ef_synth_pick_model((const EfSsdbn *const *)ms, 3, ea, T, lp);
        assert_true(best >= 0);
        for (int i = 0; i < 3; i++) assert_true(lp[best] >= lp[i]);
        assert_true(isfinite(lp[best]));
        assert_true(fabs(lp[best] - bf_posterior(ms[best], ea, NULL, 12, NULL)) > 0);
    }
    /* fewer frames than states with the end constraint: no path */
    EfSynthOpts co;
    ef_synth_opts_default(&co);
    co.topology = EF_SYNTH_TOPO_CHAIN;
    assert_int_equal(ef_synth_estimate(ms[0], ea, 2, &co, fap, NULL, NULL), EF_ERR_RANGE);
    /* the default (bidirectional, no end constraint) has paths of any length */
    assert_int_equal(ef_synth_estimate(ms[0], ea, 2, NULL, fap, NULL, NULL), 0);
    assert_true(ef_synth_pick_model((const EfSsdbn *const *)ms, 3, ea, 2, lp) < 0);
    EfSynthMethod meth;
    assert_int_equal(ef_synth_method_parse("mlpg", &meth), 0);
    assert_int_equal(meth, EF_SYNTH_MLPG);
    assert_int_equal(ef_synth_method_parse("viterbi", &meth), EF_ERR_USAGE);
    for (int i = 0; i < 3; i++) ef_ssdbn_free(ms[i]);
}


/* Brute force over all S^T state paths of a chain with stay/up/down transitions (read back
 * through the model's getters): the E-only state posteriors of frames 0..T-1 (diagonal). */
static void bf_posterior_tri(const EfSsdbn *m, const double *ea, int T, double *gamma)
{
    const int S = ef_ssdbn_n_states(m);
    const double we = ef_ssdbn_stream_weight(m, 0);
    long total = 1;
    for (int t = 0; t < T; t++) total *= S;
    double ref = NAN, tot = 0;
    memset(gamma, 0, sizeof(double) * T * S);
    for (long code = 0; code < total; code++) {
        int q[16];
        long c = code;
        for (int t = 0; t < T; t++) q[t] = (int)(c % S), c /= S;
        if (q[0] != 0) continue;
        double lp = 0;
        int ok = 1;
        for (int t = 1; t < T && ok; t++) {
            const int a = q[t - 1], b = q[t];
            const double p = b == a ? (a == S - 1 ? 1.0 - ef_ssdbn_down_prob(m, a) : ef_ssdbn_self_loop(m, a))
                             : b == a + 1 ? ef_ssdbn_up_prob(m, a)
                             : b == a - 1 ? ef_ssdbn_down_prob(m, a)
                                          : 0.0;
            if (!(p > 0)) ok = 0;
            else lp += log(p);
        }
        if (!ok) continue;
        for (int t = 0; t < T; t++) lp += we * bf_gmm(m, 0, q[t], ea + 2 * t);
        if (isnan(ref)) ref = lp;
        const double w = exp(lp - ref);
        tot += w;
        for (int t = 0; t < T; t++) gamma[t * S + q[t]] += w;
    }
    for (int i = 0; i < T * S; i++) gamma[i] /= tot;
}

/* Eq. 6 at one frame of a 3-state, 2-mixture model: got (D values) is the mean of the
 * v-stream Gaussians weighted by the state posteriors gamma (3 values), the mixture weights
 * and the precisions. */
static void check_eq6_frame(const EfSsdbn *m, const double *gamma, const double *got, int D)
{
    for (int d = 0; d < D; d++) {
        double num = 0, den = 0;
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 2; k++) {
                const double r = gamma[j] * exp(ef_ssdbn_log_weight(m, 1, j, k));
                const double *mu = ef_ssdbn_mean(m, 1, j, k), *cv = ef_ssdbn_cov(m, 1, j, k);
                num += r * mu[d] / cv[d];
                den += r / cv[d];
            }
        assert_true(fabs(got[d] - num / den) < 1e-8 * (1 + fabs(num / den)));
    }
}

/* Online with the bidirectional topology (the review mode's live face): fixed-lag posteriors
 * equal brute force over every path of the chain made bidirectional; the chain topology is
 * ef_synth_online_new's, bit for bit. */
static void test_online_bidirectional_matches_brute_force(void **state)
{
    (void)state;
    EfSsdbn *m = random_model(3, 2, 2, 2, 0, 0);
    EfSsdbn *bi = ef_ssdbn_clone(m);
    assert_int_equal(ef_ssdbn_make_bidirectional(bi), 0);
    assert_true(ef_ssdbn_bidirectional(bi));
    const int T = 8, D = 2;
    double ea[16], got[16], ref_chain[16];
    sample_model(m, T, ea, NULL);
    for (int lag = 0; lag <= 2; lag++) {
        EfSynthOnline *on = ef_synth_online_new_topology(m, lag, 0, EF_SYNTH_TOPO_AUTO);
        EfSynthOnline *ch = ef_synth_online_new_topology(m, lag, 0, EF_SYNTH_TOPO_CHAIN);
        EfSynthOnline *old = ef_synth_online_new(m, lag, 0);
        assert_non_null(on);
        assert_non_null(ch);
        assert_non_null(old);
        int n = 0, f;
        double tmp[2];
        for (int t = 0; t < T; t++) {
            int r = ef_synth_online_push(on, ea + 2 * t, got + D * n, &f);
            assert_true(r >= 0);
            n += r;
            r = ef_synth_online_push(ch, ea + 2 * t, ref_chain + D * (t - lag >= 0 ? t - lag : 0), &f);
            assert_true(r >= 0);
            if (r) {
                assert_int_equal(ef_synth_online_push(old, ea + 2 * t, tmp, &f), 1);
                assert_memory_equal(tmp, ref_chain + D * f, sizeof tmp);
            } else {
                assert_int_equal(ef_synth_online_push(old, ea + 2 * t, tmp, &f), 0);
            }
        }
        while (ef_synth_online_flush(on, got + D * n, &f) == 1) n++;
        assert_int_equal(n, T);
        for (int fr = 0; fr < T; fr++) {
            const int last = fr + lag < T - 1 ? fr + lag : T - 1;
            double gamma[16 * 3];
            bf_posterior_tri(bi, ea, last + 1, gamma);
            check_eq6_frame(bi, gamma + fr * 3, got + fr * D, D);
        }
        ef_synth_online_free(on);
        ef_synth_online_free(ch);
        ef_synth_online_free(old);
    }
    ef_ssdbn_free(bi);
    ef_ssdbn_free(m);
}

/* Online: fixed-lag smoothed posteriors equal brute force over the frames seen so far. */
static void test_online_matches_brute_force(void **state)
{
    (void)state;
    EfSsdbn *m = random_model(3, 2, 2, 2, 0, 0);
    const int T = 10, D = 2;
    double ea[20], got[20];
    sample_model(m, T, ea, NULL);
    for (int lag = 0; lag <= 3; lag++) {
        EfSynthOnline *on = ef_synth_online_new(m, lag, 0);
        assert_non_null(on);
        int nout = 0, f;
        for (int t = 0; t < T; t++) {
            int r = ef_synth_online_push(on, ea + 2 * t, got + D * nout, &f);
            assert_true(r >= 0);
            if (r) {
                assert_int_equal(f, nout);
                nout++;
            }
        }
        assert_int_equal(nout, T - lag);
        while (ef_synth_online_flush(on, got + D * nout, &f) == 1) {
            assert_int_equal(f, nout);
            nout++;
        }
        assert_int_equal(nout, T);
        /* reference: frame f's posterior from frames 0..min(f+lag, T-1), then Eq. 6 with c */
        for (int fr = 0; fr < T; fr++) {
            const int last = fr + lag < T - 1 ? fr + lag : T - 1;
            double gamma[64 * 3];
            bf_posterior(m, ea, NULL, last + 1, gamma);
            check_eq6_frame(m, gamma + fr * 3, got + fr * D, D);
        }
        ef_synth_online_free(on);
    }
    ef_synth_online_free(NULL);
    ef_ssdbn_free(m);

    /* local EM at the frame: a single-state model (gamma = 1) makes it the GMM mode search,
     * so log GMM(v) must not decrease with more local iterations, and must rise overall */
    m = random_model(1, 1, 4, 2, 0, 0);
    double prev = -INFINITY, first = 0, last = 0;
    for (int it = 0; it <= 8; it++) {
        EfSynthOnline *on = ef_synth_online_new(m, 0, it);
        assert_non_null(on);
        double v[2], sll[1];
        int f;
        assert_int_equal(ef_synth_online_push(on, ea, v, &f), 1);
        assert_int_equal(ef_ssdbn_stream_loglik(m, 1, v, 1, sll, NULL), 0);
        assert_true(sll[0] >= prev - 1e-9);
        if (it == 0) first = sll[0];
        last = sll[0];
        prev = sll[0];
        ef_synth_online_free(on);
    }
    assert_true(last > first);
    ef_ssdbn_free(m);
}

/* ---------------------------------------------------------------- rendering */

/* The warp maps of a globally affine displacement are that affine map's inverse everywhere
 * inside the mesh (independent closed form). */
static void test_warp_maps_affine_closed_form(void **state)
{
    (void)state;
    const int W = 40, H = 30;
    /* a 3x3 grid of points covering the image, two triangles per cell */
    double src[18], dst[18];
    int tris[8 * 3], nt = 0;
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 3; i++) {
            src[2 * (j * 3 + i)] = i * (W - 1) / 2.0;
            src[2 * (j * 3 + i) + 1] = j * (H - 1) / 2.0;
        }
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            int a = j * 3 + i, b = a + 1, c = a + 3, d = a + 4;
            tris[3 * nt] = a, tris[3 * nt + 1] = b, tris[3 * nt + 2] = d, nt++;
            tris[3 * nt] = a, tris[3 * nt + 1] = d, tris[3 * nt + 2] = c, nt++;
        }
    /* dst = A src + t, A = [[1.1, 0.05], [-0.03, 0.95]], t = (0.7, -0.4) (stays mostly inside) */
    const double A[4] = {0.9, 0.05, -0.03, 0.95}, tx = 0.7, ty = 0.4;
    for (int i = 0; i < 9; i++) {
        dst[2 * i] = A[0] * src[2 * i] + A[1] * src[2 * i + 1] + tx;
        dst[2 * i + 1] = A[2] * src[2 * i] + A[3] * src[2 * i + 1] + ty;
    }
    float *mx = malloc(sizeof(float) * W * H), *my = malloc(sizeof(float) * W * H);
    ef_synth_warp_maps(src, dst, tris, nt, W, H, mx, my);
    const double det = A[0] * A[3] - A[1] * A[2];
    int inside = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            /* expected: A^-1 (p - t) */
            const double px = x - tx, py = y - ty;
            const double ex = (A[3] * px - A[1] * py) / det, ey = (-A[2] * px + A[0] * py) / det;
            if (ex < 0 || ey < 0 || ex > W - 1 || ey > H - 1) continue; /* outside the mesh */
            inside++;
            assert_true(fabs(mx[y * W + x] - ex) < 1e-4);
            assert_true(fabs(my[y * W + x] - ey) < 1e-4);
        }
    assert_true(inside > W * H / 2);
    /* a wild target vertex far outside the image (huge FAPs): the part of the triangle inside
     * the image is still warped (the bounding box is clamped before the int conversion) */
    const double s3[6] = {3, 0, 1e12 + 3, 0, 3, 10}, d3[6] = {0, 0, 1e12, 0, 0, 10};
    const int t3[3] = {0, 1, 2};
    ef_synth_warp_maps(s3, d3, t3, 1, W, H, mx, my);
    assert_true(fabs(mx[1 * W + 2] - 5.0) < 1e-3); /* pixel (2, 1) is inside: src = dst + (3, 0) */
    assert_true(fabs(my[1 * W + 2] - 1.0) < 1e-3);
    assert_true(fabs(mx[20 * W + 2] - 2.0) < 1e-6); /* (2, 20) is outside: identity */
    free(mx);
    free(my);
}

/* The direct FAP -> points map inverts fapgen's measurement: measuring the rendered shape
 * gives the FAPs back (fapgen's own code, an independent computation). */
static void test_direct_fap_map_round_trips_through_fapgen(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char path[1024];
    snprintf(path, sizeof path, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data);
    EfShape neutral, moved;
    assert_int_equal(ef_pts_read(path, &neutral), 0);
    double fap12[12];
    for (int k = 0; k < 12; k++) fap12[k] = 40.0 * (urand() - 0.5) + (k == 0 ? 200 : 0);
    assert_int_equal(ef_synth_fap_to_shape(NULL, &neutral, fap12, &moved), 0);
    EfFapu fu;
    assert_int_equal(ef_fapgen_fapu(&neutral, &fu), 0);
    double values[EF_FAP_COUNT], got[12];
    assert_int_equal(ef_fapgen_frame(&neutral, &fu, &moved, EF_FAPGEN_ALIGN_SIMILARITY, values, NULL), 0);
    ef_fapgen_select12(values, got);
    for (int k = 0; k < 12; k++) assert_true(fabs(got[k] - fap12[k]) < 1e-6);
    /* the mirrored right-side partner moves too (FAP 53 -> 54: right mouth corner x) */
    ef_fapgen_frame(&neutral, &fu, &moved, EF_FAPGEN_ALIGN_SIMILARITY, values, NULL);
    assert_true(fabs(values[54 - 1] - fap12[9]) < 1e-6);
}

static EfImage *load_face(const char *data, EfShape *pts)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data);
    assert_int_equal(ef_pts_read(path, pts), 0);
    snprintf(path, sizeof path, "%s/faces/frl-london/smiling/001_08.jpg", data);
    EfImage *img = ef_image_read(path, 3);
    assert_non_null(img);
    return img;
}

static void test_render_zero_faps_reproduces_the_face(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape pts;
    EfImage *img = load_face(data, &pts);
    EfSynthRenderer *r = ef_synth_renderer_new(img, &pts);
    assert_non_null(r);
    int nt;
    ef_synth_renderer_triangles(r, &nt);
    assert_true(nt > 100);
    EfImage *out = ef_image_clone(img);
    memset(out->data, 0, (size_t)img->width * img->height * 3);
    double zero[12] = {0};
    assert_int_equal(ef_synth_renderer_fap(r, NULL, zero, out, NULL), 0);
    const uint8_t *a = ef_image_u8(img), *b = ef_image_u8(out);
    int maxd = 0;
    for (size_t i = 0; i < (size_t)img->width * img->height * 3; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        if (d > maxd) maxd = d;
    }
    assert_true(maxd <= 1);
    /* a big jaw opening changes the chin region and not the forehead */
    double open[12] = {0};
    open[0] = 400; /* FAP 3 open_jaw, MNS units */
    EfShape moved;
    assert_int_equal(ef_synth_renderer_fap(r, NULL, open, out, &moved), 0);
    assert_true(moved.y[8] > pts.y[8] + 5);
    char path[1024];
    snprintf(path, sizeof path, "%s/synth-open-jaw.png", ef_test_output_dir());
    assert_int_equal(ef_image_write(path, out), 0);
    long changed_chin = 0, changed_top = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const size_t i = ((size_t)y * img->width + x) * 3;
            const int d = abs(a[i] - b[i]) + abs(a[i + 1] - b[i + 1]) + abs(a[i + 2] - b[i + 2]);
            if (d == 0) continue;
            if (y > pts.y[57] && fabs(x - pts.x[8]) < 60) changed_chin++;
            if (y < pts.y[19] - 20) changed_top++;
        }
    assert_true(changed_chin > 500);
    assert_int_equal(changed_top, 0);
    ef_image_free(out);
    ef_synth_renderer_free(r);

    /* landmarks a little outside the image (the chin 5 px below the bottom edge) still work and
     * zero FAPs still reproduce the image; far outside is refused */
    EfShape low = pts;
    const double dy = img->height - 1 - pts.y[8] + 5;
    for (int i = 0; i < EF_SHAPE_N; i++) low.y[i] += dy;
    r = ef_synth_renderer_new(img, &low);
    assert_non_null(r);
    out = ef_image_clone(img);
    memset(out->data, 0, (size_t)img->width * img->height * 3);
    assert_int_equal(ef_synth_renderer_fap(r, NULL, zero, out, NULL), 0);
    assert_memory_equal(out->data, img->data, (size_t)img->width * img->height * 3);
    ef_synth_renderer_free(r);
    for (int i = 0; i < EF_SHAPE_N; i++) low.y[i] += img->height;
    assert_null(ef_synth_renderer_new(img, &low));
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    ef_image_free(out);
    ef_image_free(img);
}

static void test_render_moving_one_point_is_local(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape pts;
    EfImage *img = load_face(data, &pts);
    EfSynthRenderer *r = ef_synth_renderer_new(img, &pts);
    assert_non_null(r);
    ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_NONE); /* geometry: the warp's locality */
    const int moved_pt = EF_PT_MOUTH_LCORNER;
    EfShape target = pts;
    target.x[moved_pt] += 6;
    target.y[moved_pt] -= 4;
    EfImage *out = ef_image_clone(img);
    assert_int_equal(ef_synth_renderer_shape(r, &target, out), 0);
    /* the mesh points that moved (the corner and the skin points that follow it), and the
     * reach of their triangles: the farthest vertex of any triangle with a moved vertex */
    int nt;
    const int *tris = ef_synth_renderer_triangles(r, &nt);
    const double *src, *dst;
    ef_synth_renderer_mesh(r, &src, &dst);
    int n_moved = 0;
    double reach = 0;
    for (int t = 0; t < nt; t++) {
        int moves = 0;
        for (int k = 0; k < 3; k++) {
            const int q = tris[3 * t + k];
            moves |= src[2 * q] != dst[2 * q] || src[2 * q + 1] != dst[2 * q + 1];
        }
        if (!moves) continue;
        for (int k = 0; k < 3; k++) {
            const int q = tris[3 * t + k];
            assert_true(q < EF_SYNTH_MOVING_PTS || (src[2 * q] == dst[2 * q] && src[2 * q + 1] == dst[2 * q + 1]));
            reach = fmax(reach, hypot(src[2 * q] - pts.x[moved_pt], src[2 * q + 1] - pts.y[moved_pt]));
        }
    }
    for (int q = 0; q < EF_SYNTH_MESH_PTS; q++) n_moved += src[2 * q] != dst[2 * q] || src[2 * q + 1] != dst[2 * q + 1];
    assert_true(n_moved >= 2 && n_moved <= 8); /* the corner and a few cheek points */
    assert_true(reach < 200);
    const uint8_t *a = ef_image_u8(img), *b = ef_image_u8(out);
    long near_changed = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const size_t i = ((size_t)y * img->width + x) * 3;
            const int d = abs(a[i] - b[i]) + abs(a[i + 1] - b[i + 1]) + abs(a[i + 2] - b[i + 2]);
            const double dist = hypot(x - pts.x[moved_pt], y - pts.y[moved_pt]);
            if (dist > reach + 1) assert_int_equal(d, 0);
            if (dist < 10 && d > 0) near_changed++;
        }
    assert_true(near_changed > 20);
    ef_image_free(out);
    ef_synth_renderer_free(r);
    ef_image_free(img);
}

/* A model trained with the trainer's delta features: MLPG gives smoother FAP curves than the
 * frame-wise posterior method without losing accuracy against the true FAPs. */
static void test_mlpg_with_a_trained_delta_model(void **state)
{
    (void)state;
    const int N = 10, T = 40, D = 12;
    double *xe[10], *xs[10], *xv[10];
    EfSsdbnSeq seqs[10];
    for (int i = 0; i < N; i++) {
        xe[i] = malloc(sizeof(double) * T * 2);
        xs[i] = malloc(sizeof(double) * T * D);
        xv[i] = malloc(sizeof(double) * T * 3 * D);
        /* a neutral -> apex onset (smoothstep), as in Cohn-Kanade, with a little noise */
        const double t0 = T * (0.15 + 0.1 * urand()), t1 = T * (0.6 + 0.1 * urand());
        for (int t = 0; t < T; t++) {
            double u = (t - t0) / (t1 - t0);
            u = u < 0 ? 0 : (u > 1 ? 1 : u);
            const double p = u * u * (3 - 2 * u);
            xe[i][2 * t] = 0.7 * p + 0.03 * (urand() - 0.5);
            xe[i][2 * t + 1] = 0.5 * p + 0.03 * (urand() - 0.5);
            for (int d = 0; d < D; d++) xs[i][t * D + d] = (20.0 + 15.0 * d) * p + 4.0 * (urand() - 0.5);
        }
        ef_ssdbn_append_deltas(xs[i], T, D, xv[i]);
        seqs[i] = (EfSsdbnSeq){xe[i], xv[i], T};
    }
    EfSsdbnTrainOpts o = ef_test_train_opts(3, 1, 2, 10);
    o.deltas = 1;
    EfSsdbn *m = ef_ssdbn_train(seqs, N - 2, 2, 3 * D, &o, NULL, NULL);
    assert_non_null(m);
    assert_int_equal(ef_ssdbn_deltas(m), 1);
    double sm_mlpg = 0, sm_post = 0, rm_mlpg = 0, rm_post = 0;
    double *a = malloc(sizeof(double) * T * D), *b = malloc(sizeof(double) * T * D);
    for (int i = N - 2; i < N; i++) {
        EfSynthOpts so;
        ef_synth_opts_default(&so);
        so.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
        so.method = EF_SYNTH_MLPG;
        assert_int_equal(ef_synth_estimate(m, xe[i], T, &so, a, NULL, NULL), 0);
        so.method = EF_SYNTH_POSTERIOR;
        assert_int_equal(ef_synth_estimate(m, xe[i], T, &so, b, NULL, NULL), 0);
        for (int d = 0; d < D; d++) {
            sm_mlpg += ef_stats_smoothness(a + d, D, T);
            sm_post += ef_stats_smoothness(b + d, D, T);
            rm_mlpg += pow(ef_stats_rmse(a + d, D, xs[i] + d, D, T), 2);
            rm_post += pow(ef_stats_rmse(b + d, D, xs[i] + d, D, T), 2);
        }
    }
    assert_true(sm_mlpg < 0.1 * sm_post);
    assert_true(rm_mlpg < rm_post);
    /* full covariances (36 x 36): the block-banded MLPG; EM still monotone */
    o.cov_v_full = 1;
    o.n_mix_v = 1;
    EfSsdbn *mf = ef_ssdbn_train(seqs, N - 2, 2, 3 * D, &o, NULL, NULL);
    assert_non_null(mf);
    EfSynthOpts so;
    ef_synth_opts_default(&so);
    so.topology = EF_SYNTH_TOPO_CHAIN; /* the paper's method */
    so.method = EF_SYNTH_MLPG;
    so.tol = 0;
    so.max_iters = 6;
    double lps[7];
    assert_int_equal(ef_synth_estimate(mf, xe[N - 1], T, &so, a, lps, NULL), 0);
    for (int k = 1; k <= 6; k++) assert_true(lps[k] >= lps[k - 1] - 1e-9 * fabs(lps[k]));
    double check;
    assert_int_equal(ef_synth_loglik_ev(mf, xe[N - 1], a, T, &check), 0);
    assert_true(fabs(check - lps[6]) < 1e-9 * fabs(check));
    ef_ssdbn_free(mf);
    free(a);
    free(b);
    for (int i = 0; i < N; i++) {
        free(xe[i]);
        free(xs[i]);
        free(xv[i]);
    }
    ef_ssdbn_free(m);
}

/* ---------------------------------------------------------------- metrics */

static void test_metrics_closed_forms(void **state)
{
    (void)state;
    const double x[5] = {1, 2, 3, 4, 5}, y[10] = {2, 0, 4, 0, 6, 0, 8, 0, 10, 0}, q[5] = {0, 1, 4, 9, 16};
    assert_true(fabs(ef_stats_rmse(x, 1, x, 1, 5)) < 1e-15);
    assert_true(fabs(ef_stats_rmse(x, 1, y, 2, 5) - sqrt((1 + 4 + 9 + 16 + 25) / 5.0)) < 1e-12);
    assert_true(fabs(ef_stats_pearson(x, 1, y, 2, 5) - 1.0) < 1e-12);
    const double neg[5] = {5, 4, 3, 2, 1};
    assert_true(fabs(ef_stats_pearson(x, 1, neg, 1, 5) + 1.0) < 1e-12);
    assert_true(isnan(ef_stats_pearson(x, 1, y + 1, 2, 5))); /* constant */
    assert_true(fabs(ef_stats_smoothness(x, 1, 5)) < 1e-15);  /* linear: zero curvature */
    assert_true(fabs(ef_stats_smoothness(q, 1, 5) - 4.0) < 1e-12); /* second difference 2 */
}

/* ---------------------------------------------------------------- commands */

#define CLI_EMO 3
static const char *k_emos[CLI_EMO] = {"anger", "happy", "surprise"};

/* A corpus sampled from three known, well separated 12-FAP models, the models trained from
 * it with the trainer's API. Returns the temporary root; corpus in root/corpus, models in
 * root/models. */
static const char *make_cli_fixture(void)
{
    static char root[512];
    snprintf(root, sizeof root, "%s", ef_test_tmpdir("synth-cli"));
    char corpus[1024], models[1024], path[2048];
    snprintf(corpus, sizeof corpus, "%s/corpus", root);
    snprintf(models, sizeof models, "%s/models", root);
    assert_int_equal(ef_mkdirs(models), 0);
    EfCorpus *c = ef_corpus_create(corpus);
    assert_non_null(c);
    const int NS = 10, T = 36;
    for (int e = 0; e < CLI_EMO; e++) {
        EfSsdbn *truth = random_model(3, 2, 2, 12, 0, 1);
        /* separate the emotions in (E, A) and in the FAPs */
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 2; k++) {
                double mu[12], cv[12];
                memcpy(mu, ef_ssdbn_mean(truth, 0, j, k), 2 * sizeof(double));
                memcpy(cv, ef_ssdbn_cov(truth, 0, j, k), 2 * sizeof(double));
                mu[0] = 0.6 * cos(2.1 * e) * j / 2.0 + 0.05 * mu[0];
                mu[1] = 0.6 * sin(2.1 * e) * j / 2.0 + 0.05 * mu[1];
                ef_ssdbn_set_gaussian(truth, 0, j, k, mu, cv);
                memcpy(mu, ef_ssdbn_mean(truth, 1, j, k), 12 * sizeof(double));
                memcpy(cv, ef_ssdbn_cov(truth, 1, j, k), 12 * sizeof(double));
                for (int d = 0; d < 12; d++) mu[d] += (d % CLI_EMO == e ? 60.0 : -20.0) * j;
                ef_ssdbn_set_gaussian(truth, 1, j, k, mu, cv);
            }
        double *xe[16], *xv[16];
        EfSsdbnSeq seqs[16];
        int ntrain = 0;
        for (int i = 0; i < NS; i++) {
            char id[64];
            snprintf(id, sizeof id, "S%03d_%s", i, k_emos[e]);
            ef_test_corpus_put(c, id, k_emos[e], i < 7 ? "train" : "test", T);
            assert_int_equal(ef_corpus_make_seq_dirs(c, id), 0);
            xe[i] = malloc(sizeof(double) * T * 2);
            xv[i] = malloc(sizeof(double) * T * 12);
            sample_model(truth, T, xe[i], xv[i]);
            EfObs *ob = ef_obs_new(T);
            for (int t = 0; t < T; t++) {
                ob->x[t * EF_OBS_DIM] = xe[i][2 * t];
                ob->x[t * EF_OBS_DIM + 1] = xe[i][2 * t + 1];
                for (int d = 0; d < 12; d++) ob->x[t * EF_OBS_DIM + 2 + d] = xv[i][12 * t + d];
            }
            assert_int_equal(ef_corpus_seq_path(c, id, "obs.csv", path, sizeof path), 0);
            assert_int_equal(ef_obs_write(path, ob), 0);
            ef_obs_free(ob);
            if (i < 7) seqs[ntrain++] = (EfSsdbnSeq){xe[i], xv[i], T};
        }
        EfSsdbnTrainOpts o = ef_test_train_opts(3, 1, 2, 8);
        EfSsdbn *m = ef_ssdbn_train(seqs, ntrain, 2, 12, &o, NULL, NULL);
        assert_non_null(m);
        ef_ssdbn_set_emotion(m, k_emos[e]);
        snprintf(path, sizeof path, "%s/%s.ssdbn", models, k_emos[e]);
        assert_int_equal(ef_ssdbn_write(m, path), 0);
        ef_ssdbn_free(m);
        ef_ssdbn_free(truth);
        for (int i = 0; i < NS; i++) {
            free(xe[i]);
            free(xv[i]);
        }
    }
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);
    return root;
}

/* snprintf for command lines (vsnprintf: long paths are the test's own, truncation asserted) */
static void cmdf(char *buf, size_t n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(buf, n, fmt, ap);
    va_end(ap);
    assert_true(k > 0 && (size_t)k < n);
}

static char *slurp(const char *path)
{
    return ef_read_file(path, 1 << 24, NULL);
}

static void test_cli_synth_eval_render(void **state)
{
    (void)state;
    const char *root = make_cli_fixture();
    char cmd[4096], err[8192], path[1024], out[1024];

    /* ---- eval with a report */
    cmdf(cmd, sizeof cmd, "%s eval %s/corpus %s/models --report %s/report >%s/eval.txt", EF_EMOFAP_BIN, root, root,
             root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    cmdf(path, sizeof path, "%s/eval.txt", root);
    char *txt = slurp(path);
    assert_non_null(txt);
    assert_non_null(strstr(txt, "eval: 9 sequence(s) of split 'test'"));
    const char *rec = strstr(txt, "synthesized ");
    assert_non_null(rec);
    double rate = atof(rec + strlen("synthesized "));
    assert_true(rate >= 66.0); /* the emotions are separated in E and in V */
    free(txt);
    const char *files[] = {"index.html", "metrics.tsv", "confusion.png", "curves_happy.png"};
    for (int i = 0; i < 4; i++) {
        cmdf(path, sizeof path, "%s/report/%s", root, files[i]);
        assert_true(ef_is_file(path));
    }
    /* the RMSE in metrics.tsv beats the zero predictor computed here from obs.csv */
    cmdf(path, sizeof path, "%s/report/metrics.tsv", root);
    txt = slurp(path);
    assert_non_null(txt);
    char id[128], emo[32];
    int T;
    double rmse;
    const char *line2 = strchr(txt, '\n') + 1;
    assert_int_equal(sscanf(line2, "%127s %31s %d %lf", id, emo, &T, &rmse), 4);
    free(txt);
    cmdf(path, sizeof path, "%s/corpus/seq/%s/obs.csv", root, id);
    EfObs *ob = NULL;
    assert_int_equal(ef_obs_read(path, &ob), 0);
    double z = 0;
    for (int t = 0; t < ob->n; t++)
        for (int d = 0; d < 12; d++) z += pow(ob->x[t * EF_OBS_DIM + 2 + d], 2);
    z = sqrt(z / (ob->n * 12.0));
    assert_true(rmse < 0.5 * z);
    /* a second run into the same (now non-empty) report folder is refused */
    cmdf(cmd, sizeof cmd, "%s eval %s/corpus %s/models --report %s/report >/dev/null", EF_EMOFAP_BIN, root, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "not empty"));

    /* ---- synth from that sequence's trace, --emotion auto */
    EfTrace *tr = ef_trace_new(ob->n);
    for (int t = 0; t < ob->n; t++) {
        tr->frame[t] = t + 1;
        tr->time[t] = t / 25.0;
        tr->e[t] = ob->x[t * EF_OBS_DIM];
        tr->a[t] = ob->x[t * EF_OBS_DIM + 1];
    }
    cmdf(path, sizeof path, "%s/trace.csv", root);
    assert_int_equal(ef_trace_write(path, tr), 0);
    cmdf(out, sizeof out, "%s/out.fap", root);
    cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion auto --trace %s -o %s --obs %s/out.csv >%s/synth.txt",
             EF_EMOFAP_BIN, root, path, out, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    EfFapSeq *fs = NULL;
    assert_int_equal(ef_fap_read(out, &fs), 0);
    assert_int_equal(fs->n_frames, ob->n);
    assert_true(fabs(fs->fps - 25.0) < 1e-6);
    /* the models and the curve, for the in-process estimate below */
    EfModelSet *ms = ef_modelset_read(strcat(strcpy(path, root), "/models"));
    assert_non_null(ms);
    const int mi = ef_modelset_find(ms, emo);
    assert_true(mi >= 0);
    double *ea = malloc(sizeof(double) * ob->n * 2), *est = malloc(sizeof(double) * ob->n * 12);
    for (int t = 0; t < ob->n; t++) {
        ea[2 * t] = tr->e[t];
        ea[2 * t + 1] = tr->a[t];
    }
    cmdf(path, sizeof path, "%s/synth.txt", root);
    txt = slurp(path);
    char want[64];
    snprintf(want, sizeof want, " %s\n", emo);
    assert_non_null(strstr(txt, "emotion auto,"));
    assert_non_null(strstr(txt, want)); /* auto found the true emotion's stretch (synth/run.h: tested in test_segment) */
    free(txt);
    /* --emotion E: the estimate in-process under that model, rounded as the file stores it */
    ef_fap_free(fs);
    fs = NULL;
    cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s --force >%s/synth.txt", EF_EMOFAP_BIN,
         root, emo, root, out, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    assert_int_equal(ef_fap_read(out, &fs), 0);
    assert_int_equal(ef_synth_estimate(ms->models[mi], ea, ob->n, NULL, est, NULL, NULL), 0);
    for (int t = 0; t < ob->n; t++)
        for (int k = 0; k < 12; k++) {
            const int id12 = ef_obs_fap_ids[k];
            assert_int_equal(fs->mask[t * EF_FAP_COUNT + id12 - 1], 1);
            assert_int_equal(fs->value[t * EF_FAP_COUNT + id12 - 1], (int)nearbyint(est[t * 12 + k]));
        }
    assert_int_equal(fs->mask[0], 0); /* FAP 1 (viseme) is not written */
    /* online mode runs and writes the same number of frames */
    cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s/online.fap --online 4 >/dev/null",
             EF_EMOFAP_BIN, root, emo, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    EfFapSeq *fo = NULL;
    cmdf(path, sizeof path, "%s/online.fap", root);
    assert_int_equal(ef_fap_read(path, &fo), 0);
    assert_int_equal(fo->n_frames, ob->n);
    ef_fap_free(fo);
    /* an existing -o or --obs is replaced only with --force (issue 21: synth -o overwrote
     * silently); the refused run leaves the file byte for byte as it was */
    {
        size_t len0 = 0, len1 = 0;
        char *before = ef_read_file(out, 1u << 26, &len0);
        assert_non_null(before);
        cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s --online 4", EF_EMOFAP_BIN, root,
             emo, root, out);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
        assert_non_null(strstr(err, "exists (--force replaces it)"));
        char *after = ef_read_file(out, 1u << 26, &len1);
        assert_true(after && len0 == len1 && !memcmp(before, after, len0));
        free(before);
        free(after);
        cmdf(path, sizeof path, "%s/synth.txt", root); /* an existing --obs, a new -o */
        cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s/new.fap --obs %s", EF_EMOFAP_BIN,
             root, emo, root, root, path);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
        assert_non_null(strstr(err, "--obs:"));
        cmdf(path, sizeof path, "%s/new.fap", root);
        assert_false(ef_is_file(path));
        cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s --online 4 --force >/dev/null",
             EF_EMOFAP_BIN, root, emo, root, out);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    }
    /* a trace with a gap in its frame column (frames 6..15 cleared, as the annotator leaves
     * them): one FAP frame per frame of the span, at the trace's true rate, the gap
     * interpolated with a warning (it used to write n - 10 frames at 25 (n - 11) / (n - 1) fps) */
    assert_true(ob->n > 20);
    {
        EfTrace *gap = ef_trace_new(ob->n - 10);
        for (int t = 0, k = 0; t < ob->n; t++)
            if (t < 5 || t >= 15) {
                gap->frame[k] = tr->frame[t];
                gap->time[k] = tr->time[t];
                gap->e[k] = tr->e[t];
                gap->a[k++] = tr->a[t];
            }
        cmdf(path, sizeof path, "%s/gap.csv", root);
        assert_int_equal(ef_trace_write(path, gap), 0);
        ef_trace_free(gap);
        cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s -o %s/gap.fap --obs %s/gap.obs.csv >/dev/null",
             EF_EMOFAP_BIN, root, emo, path, root, root);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
        assert_non_null(strstr(err, "10 frame(s) missing between frames 1 and"));
        cmdf(path, sizeof path, "%s/gap.fap", root);
        assert_int_equal(ef_fap_read(path, &fo), 0);
        assert_int_equal(fo->n_frames, ob->n);
        assert_true(fabs(fo->fps - 25.0) < 1e-6);
        ef_fap_free(fo);
        EfObs *go = NULL;
        cmdf(path, sizeof path, "%s/gap.obs.csv", root);
        assert_int_equal(ef_obs_read(path, &go), 0);
        assert_int_equal(go->n, ob->n);
        for (int t = 0; t < go->n; t++) assert_int_equal(go->frame[t], t + 1);
        ef_obs_free(go);
    }

    /* ---- errors: exit 2, the message names what is wrong, no output */
    cmdf(path, sizeof path, "%s/x.fap", root);
    ef_test_emofap_refused("fear", path, "synth %s/models --emotion fear --trace %s/trace.csv -o %s", root, root, path);
    cmdf(path, sizeof path, "%s/bad.csv", root);
    ef_test_write(path, "frame,time,evaluation,activation\n1,0,0.1,0.2\n2,0.04,zero,0.2\n");
    cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s -o %s/x.fap", EF_EMOFAP_BIN, root, emo, path,
             root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "bad.csv:3"));
    cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s/x.fap --method mlpg",
             EF_EMOFAP_BIN, root, emo, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "delta"));
    cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s/x.fap --method viterbi",
             EF_EMOFAP_BIN, root, emo, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "viterbi"));
    cmdf(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s/x.fap --online 2 --method nbest",
             EF_EMOFAP_BIN, root, emo, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "--method"));
    cmdf(cmd, sizeof cmd, "%s synth --help >/dev/null", EF_EMOFAP_BIN);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    cmdf(cmd, sizeof cmd, "%s eval %s/corpus %s/nomodels", EF_EMOFAP_BIN, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "nomodels"));

    /* ---- render the synthesized FAPs on a real face */
    const char *data = ef_test_shared_data();
    if (data) {
        char face[1024], pts[1024], q[1024];
        snprintf(face, sizeof face, "%s/faces/frl-london/smiling/001_08.jpg", data);
        snprintf(pts, sizeof pts, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data);
        /* the first 6 frames only (PNG writing is slow) */
        EfFapSeq *short_fs = ef_fap_new(6, fs->fps, "short");
        memcpy(short_fs->mask, fs->mask, 6 * EF_FAP_COUNT);
        memcpy(short_fs->value, fs->value, 6 * EF_FAP_COUNT * sizeof(int));
        cmdf(out, sizeof out, "%s/short.fap", root);
        assert_int_equal(ef_fap_write(out, short_fs), 0);
        ef_fap_free(short_fs);
        cmdf(cmd, sizeof cmd, "%s render --face %s --landmarks %s --fap %s -o %s/frames --map none >/dev/null",
                 EF_EMOFAP_BIN, face, pts, out, root);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
        char **names = NULL;
        int n = 0;
        cmdf(path, sizeof path, "%s/frames", root);
        assert_int_equal(ef_list_dir(path, ".png", &names, &n), 0);
        assert_int_equal(n, 6);
        ef_free_names(names, n);
        cmdf(cmd, sizeof cmd,
                 "%s render --face %s --landmarks %s --fap %s -o %s/sbs.mp4 --side-by-side %s/frames --original-fap %s "
                 ">/dev/null",
                 EF_EMOFAP_BIN, face, pts, out, root, root, out);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
        cmdf(path, sizeof path, "%s/sbs.mp4", root);
        assert_true(ef_is_file(path));
        /* the video decodes: 6 frames of original | synthesized over the curves */
        EfCvVideo *vid = ef_cv_video_open(path);
        assert_non_null(vid);
        assert_int_equal(ef_cv_video_width(vid), 2 * 675);
        assert_true(ef_cv_video_height(vid) > 675);
        uint8_t *rgb = malloc((size_t)ef_cv_video_width(vid) * ef_cv_video_height(vid) * 3);
        int nfr = 0;
        while (ef_cv_video_read_rgb(vid, rgb) == 1) nfr++;
        assert_int_equal(nfr, 6);
        free(rgb);
        ef_cv_video_close(vid);
        /* onto the existing video: refused without --force, the video byte for byte as it was
         * (issue 21: it was replaced silently); --force replaces it */
        {
            size_t l0 = 0, l1 = 0;
            char *v0 = ef_read_file(path, 1u << 28, &l0);
            assert_non_null(v0);
            cmdf(cmd, sizeof cmd, "%s render --face %s --landmarks %s --fap %s -o %s", EF_EMOFAP_BIN, face, pts, out, path);
            assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
            assert_non_null(strstr(err, "exists (--force replaces it)"));
            char *v1 = ef_read_file(path, 1u << 28, &l1);
            assert_true(v1 && l0 == l1 && !memcmp(v0, v1, l0));
            free(v0);
            free(v1);
            cmdf(cmd, sizeof cmd, "%s render --face %s --landmarks %s --fap %s -o %s --force >/dev/null", EF_EMOFAP_BIN, face,
                 pts, out, path);
            assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
        }
        /* into the existing non-empty folder: refused, nothing touched */
        cmdf(cmd, sizeof cmd, "%s render --face %s --landmarks %s --fap %s -o %s/frames", EF_EMOFAP_BIN, face, pts,
                 out, root);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
        assert_non_null(strstr(err, "not empty"));
        /* a landmark file with the wrong point count */
        cmdf(path, sizeof path, "%s/bad.pts", root);
        ef_test_write(path, "version: 1\nn_points: 2\n{\n1 2\n3 4\n}\n");
        cmdf(q, sizeof q, "%s/y.mp4", root);
        ef_test_emofap_refused("bad.pts", q, "render --face %s --landmarks %s --fap %s -o %s", face, path, out, q);
        /* a video extension OpenCV is not asked to write: refused (it used to become a folder) */
        cmdf(q, sizeof q, "%s/z.mkv", root);
        ef_test_emofap_refused("z.mkv", q, "render --face %s --landmarks %s --fap %s -o %s", face, pts, out, q);
        /* an image's name for the folder of frames (-o out.png): refused, suggesting a folder name */
        cmdf(q, sizeof q, "%s/out.png", root);
        ef_test_emofap_refused("give a folder name", q, "render --face %s --landmarks %s --fap %s -o %s --force", face,
                               pts, out, q);
        /* a FAP file whose masks set none of the 12 FAPs: nothing to animate */
        EfFapSeq *nf = ef_fap_new(3, 25, "none");
        for (int t = 0; t < 3; t++) nf->mask[(size_t)t * EF_FAP_COUNT + 5] = 1; /* FAP 6 only */
        cmdf(path, sizeof path, "%s/nofap.fap", root);
        assert_int_equal(ef_fap_write(path, nf), 0);
        ef_fap_free(nf);
        cmdf(q, sizeof q, "%s/w", root);
        ef_test_emofap_refused("nofap.fap", q, "render --face %s --landmarks %s --fap %s -o %s", face, pts, path, q);
    }
    ef_modelset_free(ms);
    ef_trace_free(tr);
    ef_fap_free(fs);
    ef_obs_free(ob);
    free(ea);
    free(est);
    ef_remove_tree(root);
}

/* One FAP clamp rule for both outputs of `emofap synth` (issue 15): a model whose FAP means lie
 * beyond +-100000 FAPU drives the estimate past the clamp; the --obs CSV and the .fap must hold
 * the same clamped values there (+-100000 exactly), and agree to the .fap's rounding elsewhere.
 * The unclamped estimate, computed here in-process, shows that the clamp was needed. */
static void test_synth_obs_and_fap_share_the_clamp(void **state)
{
    (void)state;
    const char *root = ef_test_tmpdir("synth-clamp");
    char models[600], path[1024], fap_path[700], obs_path[700], cmd[4096], err[4096];
    snprintf(models, sizeof models, "%.500s/models", root);
    assert_int_equal(ef_mkdirs(models), 0);
    EfSsdbn *m = random_model(3, 2, 2, 12, 0, 0);
    assert_int_equal(ef_ssdbn_set_emotion(m, "happy"), 0);
    /* FAP 0 far above the clamp, FAP 1 far below, FAP 2 crossing it from state to state */
    for (int j = 0; j < 3; j++)
        for (int k = 0; k < 2; k++) {
            double mu[12], cv[12];
            memcpy(mu, ef_ssdbn_mean(m, 1, j, k), sizeof mu);
            memcpy(cv, ef_ssdbn_cov(m, 1, j, k), sizeof cv);
            mu[0] = 250000 + 1000 * j;
            mu[1] = -400000 - 1000 * k;
            mu[2] = 60000 + 45000 * j;
            ef_ssdbn_set_gaussian(m, 1, j, k, mu, cv);
        }
    snprintf(path, sizeof path, "%s/happy.ssdbn", models);
    assert_int_equal(ef_ssdbn_write(m, path), 0);
    const int T = 40;
    EfTrace *tr = ef_trace_new(T);
    double *ea = malloc(sizeof(double) * T * 2), *est = malloc(sizeof(double) * T * 12);
    for (int t = 0; t < T; t++) {
        tr->frame[t] = t + 1;
        tr->time[t] = t / 25.0;
        tr->e[t] = ea[2 * t] = 0.6 * t / (T - 1.0) - 0.2;
        tr->a[t] = ea[2 * t + 1] = 0.3 * sin(0.2 * t);
    }
    snprintf(path, sizeof path, "%.500s/trace.csv", root);
    assert_int_equal(ef_trace_write(path, tr), 0);
    snprintf(fap_path, sizeof fap_path, "%.500s/out.fap", root);
    snprintf(obs_path, sizeof obs_path, "%.500s/out.csv", root);
    cmdf(cmd, sizeof cmd, "%s synth %s --emotion happy --trace %s -o %s --obs %s >/dev/null", EF_EMOFAP_BIN, models, path,
         fap_path, obs_path);
    if (ef_test_run(cmd, err, sizeof err) != 0) fail_msg("%s", err);
    /* the estimate without any clamp: beyond +-100000 for FAPs 0 and 1 in every frame */
    assert_int_equal(ef_synth_estimate(m, ea, T, NULL, est, NULL, NULL), 0);
    int above = 0, below = 0, inside = 0;
    for (int t = 0; t < T; t++) {
        above += est[t * 12] > 100000;
        below += est[t * 12 + 1] < -100000;
        inside += fabs(est[t * 12 + 2]) < 100000;
    }
    assert_int_equal(above, T);
    assert_int_equal(below, T);
    EfFapSeq *fs = NULL;
    EfObs *ob = NULL;
    assert_int_equal(ef_fap_read(fap_path, &fs), 0);
    assert_int_equal(ef_obs_read(obs_path, &ob), 0);
    assert_int_equal(fs->n_frames, T);
    assert_int_equal(ob->n, T);
    int clamped = 0;
    for (int t = 0; t < T; t++)
        for (int k = 0; k < 12; k++) {
            const double e = est[t * 12 + k];
            const double want = e > 100000 ? 100000 : e < -100000 ? -100000 : e; /* the rule, independently */
            const double o = ob->x[(size_t)t * EF_OBS_DIM + 2 + k];
            const int f = fs->value[(size_t)t * EF_FAP_COUNT + ef_obs_fap_ids[k] - 1];
            if (fabs(e) > 100000) {
                clamped++;
                if (o != want || f != (int)want) fail_msg("frame %d FAP %d: estimate %.3f, obs %.3f, fap %d", t, k, e, o, f);
            } else {
                assert_true(fabs(o - e) <= 1e-6 * (1 + fabs(e))); /* the CSV keeps the fraction */
                assert_true(fabs(f - o) <= 0.5);
            }
        }
    fprintf(stderr, "synth clamp: %d of %d values beyond +-100000 FAPU, clamped alike in .fap and --obs (%d of FAP 2 inside)\n",
            clamped, T * 12, inside);
    assert_true(clamped >= 2 * T);
    /* a .fap that cannot be written: the earlier --obs file stays as it was (before, the new
     * one had replaced it and was then removed: the old one lost), no temporary is left */
    size_t len0 = 0, len1 = 0;
    char *before = ef_read_file(obs_path, 1 << 24, &len0);
    assert_non_null(before);
    cmdf(cmd, sizeof cmd, "%s synth %s --emotion happy --trace %s -o %.500s/no/such/dir/x.fap --obs %s 2>/dev/null",
         EF_EMOFAP_BIN, models, path, root, obs_path);
    assert_int_not_equal(ef_test_run(cmd, err, sizeof err), 0);
    char *after = ef_read_file(obs_path, 1 << 24, &len1);
    assert_non_null(after);
    assert_true(len0 == len1 && memcmp(before, after, len0) == 0);
    free(before);
    free(after);
    DIR *d = opendir(root);
    assert_non_null(d);
    for (struct dirent *e; (e = readdir(d)) != NULL;)
        if (strstr(e->d_name, ".synth-") || strstr(e->d_name, ".tmp-")) fail_msg("leftover %s", e->d_name);
    closedir(d);
    ef_fap_free(fs);
    ef_obs_free(ob);
    ef_trace_free(tr);
    ef_ssdbn_free(m);
    free(ea);
    free(est);
    ef_remove_tree(root);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_band_solve_layout_matches_dense),
        cmocka_unit_test(test_mlpg_equals_dense_normal_equations),
        cmocka_unit_test(test_mlpg_closed_forms),
        cmocka_unit_test(test_mlpg_full_equals_dense),
        cmocka_unit_test(test_single_state_single_mixture_gives_the_mean),
        cmocka_unit_test(test_em_iterations_match_brute_force),
        cmocka_unit_test(test_nbest_with_all_paths_equals_posterior),
        cmocka_unit_test(test_posterior_em_is_monotone),
        cmocka_unit_test(test_mlpg_method),
        cmocka_unit_test(test_workspace_reuse),
        cmocka_unit_test(test_pick_model_and_errors),
        cmocka_unit_test(test_online_matches_brute_force),
        cmocka_unit_test(test_online_bidirectional_matches_brute_force),
        cmocka_unit_test(test_warp_maps_affine_closed_form),
        cmocka_unit_test(test_direct_fap_map_round_trips_through_fapgen),
        cmocka_unit_test(test_render_zero_faps_reproduces_the_face),
        cmocka_unit_test(test_render_moving_one_point_is_local),
        cmocka_unit_test(test_mlpg_with_a_trained_delta_model),
        cmocka_unit_test(test_metrics_closed_forms),
        cmocka_unit_test(test_cli_synth_eval_render),
        cmocka_unit_test(test_bidirectional_follows_the_curve),
        cmocka_unit_test(test_synth_obs_and_fap_share_the_clamp),
    };
    if (getenv("EF_TEST_FILTER")) cmocka_set_test_filter(getenv("EF_TEST_FILTER")); /* e.g. test_synth_obs* */
    return cmocka_run_group_tests(tests, NULL, NULL);
}
