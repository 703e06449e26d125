/* Tests for trainer/: the SS_DBN model, its file, inference against brute-force enumeration,
 * EM, accumulators, and the train / score commands. */
#include "tests/testutil.h"
#include "tests/testssdbn.h"

#include <math.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/rng.h"
#include "trainer/ssdbn.h"

/* ------------------------------------------------------------------ helpers */

static uint64_t g_rng = 88172645463325252ull; /* Marsaglia xorshift64, core/rng.h */
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }
static double nrand(void)
{
    const double u = urand(), v = urand();
    return ef_rng_box_muller(u, v);
}

/* Independent Gaussian log density: Gauss-Jordan inverse and determinant (no LAPACK). */
static double ref_lognorm(int D, int full, const double *mu, const double *cov, const double *x)
{
    if (!full) {
        double l = 0;
        for (int d = 0; d < D; d++) l += -0.5 * log(2 * M_PI * cov[d]) - 0.5 * (x[d] - mu[d]) * (x[d] - mu[d]) / cov[d];
        return l;
    }
    double a[16][32];
    for (int i = 0; i < D; i++)
        for (int j = 0; j < 2 * D; j++) a[i][j] = j < D ? cov[i * D + j] : (j - D == i);
    double det = 1;
    for (int c = 0; c < D; c++) {
        int p = c;
        for (int r = c + 1; r < D; r++)
            if (fabs(a[r][c]) > fabs(a[p][c])) p = r;
        if (p != c) {
            for (int j = 0; j < 2 * D; j++) {
                double t = a[c][j];
                a[c][j] = a[p][j];
                a[p][j] = t;
            }
            det = -det;
        }
        double piv = a[c][c];
        det *= piv;
        for (int j = 0; j < 2 * D; j++) a[c][j] /= piv;
        for (int r = 0; r < D; r++)
            if (r != c) {
                double f = a[r][c];
                for (int j = 0; j < 2 * D; j++) a[r][j] -= f * a[c][j];
            }
    }
    double q = 0;
    for (int i = 0; i < D; i++)
        for (int j = 0; j < D; j++) q += (x[i] - mu[i]) * a[i][D + j] * (x[j] - mu[j]);
    return -0.5 * (D * log(2 * M_PI) + log(det)) - 0.5 * q;
}

static double ref_stream(const EfSsdbn *m, int k, int s, const double *x)
{
    double mx = -INFINITY, l[64];
    int M = ef_ssdbn_n_mix(m, k);
    for (int j = 0; j < M; j++) {
        l[j] = ef_ssdbn_log_weight(m, k, s, j) + ref_lognorm(ef_ssdbn_dim(m, k), ef_ssdbn_cov_full(m, k),
                                                             ef_ssdbn_mean(m, k, s, j), ef_ssdbn_cov(m, k, s, j), x);
        if (l[j] > mx) mx = l[j];
    }
    double sum = 0;
    for (int j = 0; j < M; j++) sum += exp(l[j] - mx);
    return mx + log(sum);
}

/* Random model with well-conditioned covariances. */
static EfSsdbn *random_model(int S, int Me, int Mv, int De, int Dv, int fe, int fv, double spread)
{
    EfSsdbn *m = ef_ssdbn_new(S, Me, Mv, De, Dv, fe, fv);
    assert_non_null(m);
    for (int s = 0; s + 1 < S; s++) assert_int_equal(ef_ssdbn_set_self_loop(m, s, 0.3 + 0.6 * urand()), 0);
    int Ms[2] = {Me, Mv}, Ds[2] = {De, Dv}, fs[2] = {fe, fv};
    for (int k = 0; k < 2; k++)
        for (int s = 0; s < S; s++) {
            double w[64];
            for (int j = 0; j < Ms[k]; j++) w[j] = 0.2 + urand();
            assert_int_equal(ef_ssdbn_set_weights(m, k, s, w), 0);
            for (int j = 0; j < Ms[k]; j++) {
                double mu[64], cov[64 * 64], A[64 * 64];
                int D = Ds[k];
                for (int d = 0; d < D; d++) mu[d] = spread * (s + 0.5 * j) + 0.3 * nrand() + d * 0.1;
                if (!fs[k])
                    for (int d = 0; d < D; d++) cov[d] = 0.3 + urand();
                else {
                    for (int i = 0; i < D * D; i++) A[i] = 0.5 * nrand();
                    for (int i = 0; i < D; i++)
                        for (int jj = 0; jj < D; jj++) {
                            double c = (i == jj) ? 0.5 : 0.0;
                            for (int q = 0; q < D; q++) c += A[i * D + q] * A[jj * D + q];
                            cov[i * D + jj] = c;
                        }
                }
                assert_int_equal(ef_ssdbn_set_gaussian(m, k, s, j, mu, cov), 0);
            }
        }
    return m;
}

/* Samples a T-frame sequence (xe T*De, xv T*Dv) and its state path from the model. */
static void sample_seq(const EfSsdbn *m, int T, double *xe, double *xv, int *path)
{
    int S = ef_ssdbn_n_states(m);
    for (;;) {
        int s = 0;
        for (int t = 0; t < T; t++) {
            if (t > 0 && s < S - 1 && urand() >= ef_ssdbn_self_loop(m, s)) s++;
            path[t] = s;
        }
        if (!ef_ssdbn_end_last(m) || path[T - 1] == S - 1) break;
    }
    for (int t = 0; t < T; t++)
        for (int k = 0; k < 2; k++) {
            const int D = ef_ssdbn_dim(m, k);
            const double u = urand();
            double z[64];
            for (int d = 0; d < D; d++) z[d] = nrand();
            ef_test_ssdbn_draw(m, k, path[t], u, z, (k ? xv : xe) + (size_t)t * D);
        }
}

/* All allowed paths by enumeration: returns count; paths (cnt x T) and log p(O, path). */
static int enumerate(const EfSsdbn *m, const double *xe, const double *xv, int T, int use, int *paths, double *lp)
{
    int S = ef_ssdbn_n_states(m), cnt = 0;
    for (long code = 0; code < (1L << (T - 1)); code++) {
        int p[32], s = 0, ok = 1;
        p[0] = 0;
        for (int t = 1; t < T; t++) {
            if (code >> (t - 1) & 1) s++;
            if (s >= S) ok = 0;
            p[t] = s;
        }
        if (!ok) continue;
        /* from the last state a move bit is impossible (absorbing): the code is unique only
         * if no move is requested at s = S-1, which the s >= S check handles */
        if (ef_ssdbn_end_last(m) && p[T - 1] != S - 1) continue;
        double l = 0;
        for (int t = 0; t < T; t++) {
            if (t > 0) {
                double a = ef_ssdbn_self_loop(m, p[t - 1]);
                l += (p[t] == p[t - 1]) ? log(a) : log(1 - a);
            }
            if (use & 1) l += ef_ssdbn_stream_weight(m, 0) * ref_stream(m, 0, p[t], xe + (size_t)t * ef_ssdbn_dim(m, 0));
            if (use & 2) l += ef_ssdbn_stream_weight(m, 1) * ref_stream(m, 1, p[t], xv + (size_t)t * ef_ssdbn_dim(m, 1));
        }
        memcpy(paths + (size_t)cnt * T, p, (size_t)T * sizeof(int));
        lp[cnt++] = l;
    }
    return cnt;
}

static double lse(const double *v, int n)
{
    double mx = -INFINITY, s = 0;
    for (int i = 0; i < n; i++)
        if (v[i] > mx) mx = v[i];
    for (int i = 0; i < n; i++) s += exp(v[i] - mx);
    return mx + log(s);
}

#define NEAR(a, b, tol) assert_true(fabs((a) - (b)) <= (tol) * (1 + fabs(b)))

/* Viterbi on ll finds the brute-force argmax of the np enumerated paths (T states each, log
 * probabilities lp), with its score; the path into vpath (T ints). */
static void check_viterbi_argmax(const EfSsdbn *m, const double *ll, int T, const int *paths, const double *lp, int np,
                                 int *vpath)
{
    int best = 0;
    for (int p = 1; p < np; p++)
        if (lp[p] > lp[best]) best = p;
    double vs;
    assert_int_equal(ef_ssdbn_viterbi_ll(m, ll, T, vpath, &vs), 0);
    NEAR(vs, lp[best], 1e-10);
    assert_memory_equal(vpath, paths + best * T, sizeof(int) * (size_t)T);
}

/* ------------------------------------------------------------------ inference vs brute force */

static void check_against_enumeration(int fe, int fv, int end_last, double we, int use)
{
    const int S = 3, T = 7;
    EfSsdbn *m = random_model(S, 2, 3, 2, 3, fe, fv, 1.0);
    ef_ssdbn_set_end_last(m, end_last);
    assert_int_equal(ef_ssdbn_set_stream_weight(m, 0, we), 0);
    assert_int_equal(ef_ssdbn_set_stream_weight(m, 1, 2 - we), 0);
    double xe[T * 2], xv[T * 3];
    for (int i = 0; i < T * 2; i++) xe[i] = 2 * urand();
    for (int i = 0; i < T * 3; i++) xv[i] = 2 * urand();
    int paths[128 * T];
    double lp[128];
    int np = enumerate(m, xe, xv, T, use, paths, lp);
    assert_true(np > 1);
    double ref = lse(lp, np);
    double logp, gamma[T * S], ll[T * S];
    assert_int_equal(ef_ssdbn_posteriors(m, xe, xv, T, use, gamma, &logp), 0);
    NEAR(logp, ref, 1e-10);
    double lp2;
    assert_int_equal(ef_ssdbn_loglik(m, xe, xv, T, use, &lp2), 0);
    NEAR(lp2, ref, 1e-10);
    /* posteriors: brute force, and sum to 1 per frame */
    for (int t = 0; t < T; t++) {
        double sum = 0;
        for (int s = 0; s < S; s++) {
            double g = 0;
            for (int p = 0; p < np; p++)
                if (paths[p * T + t] == s) g += exp(lp[p] - ref);
            NEAR(gamma[t * S + s], g, 1e-9);
            sum += gamma[t * S + s];
        }
        NEAR(sum, 1.0, 1e-12);
    }
    /* Viterbi = brute-force argmax */
    assert_int_equal(ef_ssdbn_emission_loglik(m, xe, xv, T, use, ll), 0);
    int vpath[T];
    check_viterbi_argmax(m, ll, T, paths, lp, np, vpath);
    /* N-best with N = all paths: the brute-force ranking, and the full posterior */
    int nb_paths[130 * T], nf = 0;
    double nb_scores[130];
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, T, np + 3, nb_paths, nb_scores, &nf), 0);
    assert_int_equal(nf, np);
    double sorted[128];
    memcpy(sorted, lp, sizeof(double) * np);
    for (int i = 0; i < np; i++)
        for (int j = i + 1; j < np; j++)
            if (sorted[j] > sorted[i]) {
                double t = sorted[i];
                sorted[i] = sorted[j];
                sorted[j] = t;
            }
    for (int i = 0; i < np; i++) {
        NEAR(nb_scores[i], sorted[i], 1e-10);
        if (i) assert_true(nb_scores[i] <= nb_scores[i - 1]);
        /* the path's score is its own brute-force score, and paths are distinct */
        int found = -1;
        for (int p = 0; p < np; p++)
            if (!memcmp(paths + p * T, nb_paths + i * T, sizeof(int) * T)) found = p;
        assert_true(found >= 0);
        NEAR(nb_scores[i], lp[found], 1e-10);
        for (int j = 0; j < i; j++) assert_true(memcmp(nb_paths + j * T, nb_paths + i * T, sizeof(int) * T) != 0);
    }
    NEAR(lse(nb_scores, nf), ref, 1e-10);
    for (int t = 0; t < T; t++)
        for (int s = 0; s < S; s++) {
            double g = 0;
            for (int i = 0; i < nf; i++)
                if (nb_paths[i * T + t] == s) g += exp(nb_scores[i] - ref);
            NEAR(g, gamma[t * S + s], 1e-9);
        }
    /* fewer paths than asked: the top ones */
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, T, 3, nb_paths, nb_scores, &nf), 0);
    assert_int_equal(nf, 3);
    for (int i = 0; i < 3; i++) NEAR(nb_scores[i], sorted[i], 1e-10);
    /* mixture posteriors sum to gamma over mixtures, and match the brute-force ratio */
    double mp[T * S * 3];
    assert_int_equal(ef_ssdbn_mix_posteriors(m, 1, xv, T, gamma, mp), 0);
    for (int t = 0; t < T; t++)
        for (int s = 0; s < S; s++) {
            double sum = 0, tot = ref_stream(m, 1, s, xv + t * 3);
            for (int j = 0; j < 3; j++) {
                double r = exp(ef_ssdbn_log_weight(m, 1, s, j) +
                               ref_lognorm(3, fv, ef_ssdbn_mean(m, 1, s, j), ef_ssdbn_cov(m, 1, s, j), xv + t * 3) - tot);
                NEAR(mp[(t * S + s) * 3 + j], gamma[t * S + s] * r, 1e-9);
                sum += mp[(t * S + s) * 3 + j];
            }
            NEAR(sum, gamma[t * S + s], 1e-12);
        }
    ef_ssdbn_free(m);
}

static void test_forward_equals_enumeration(void **state)
{
    (void)state;
    for (int fe = 0; fe < 2; fe++)
        for (int fv = 0; fv < 2; fv++)
            for (int end = 0; end < 2; end++) {
                check_against_enumeration(fe, fv, end, 1.0, EF_SSDBN_USE_EV);
                check_against_enumeration(fe, fv, end, 0.6, EF_SSDBN_USE_EV);
            }
    check_against_enumeration(0, 1, 1, 1.4, EF_SSDBN_USE_E);
    check_against_enumeration(1, 0, 0, 0.7, EF_SSDBN_USE_V);
}

static void test_stream_loglik_and_short_sequence(void **state)
{
    (void)state;
    EfSsdbn *m = random_model(4, 2, 2, 2, 3, 0, 1, 1.0);
    double xv[3 * 3], sll[3 * 4], mll[3 * 4 * 2], ll[3 * 4], g[3 * 4], lp;
    for (int i = 0; i < 9; i++) xv[i] = urand();
    assert_int_equal(ef_ssdbn_stream_loglik(m, 1, xv, 3, sll, mll), 0);
    for (int t = 0; t < 3; t++)
        for (int s = 0; s < 4; s++) {
            NEAR(sll[t * 4 + s], ref_stream(m, 1, s, xv + t * 3), 1e-12);
            NEAR(lse(mll + (t * 4 + s) * 2, 2), sll[t * 4 + s], 1e-12);
        }
    /* T = 3 < S = 4 with the end constraint: no path, a clear error */
    for (int i = 0; i < 12; i++) ll[i] = -1;
    assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, 3, g, &lp), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "shorter"));
    ef_ssdbn_set_end_last(m, 0);
    assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, 3, g, &lp), 0);
    assert_true(isfinite(lp));
    ef_ssdbn_free(m);
}

static void test_no_underflow_on_long_sequences(void **state)
{
    (void)state;
    const int T = 100000, S = 4;
    EfSsdbn *m = random_model(S, 2, 2, 2, 12, 0, 0, 1.0);
    for (int s = 0; s + 1 < S; s++) ef_ssdbn_set_self_loop(m, s, 0.9999);
    double *xe = malloc(sizeof(double) * T * 2), *xv = malloc(sizeof(double) * T * 12);
    double *g = malloc(sizeof(double) * T * S);
    int *path = malloc(sizeof(int) * T);
    sample_seq(m, T, xe, xv, path);
    double lp;
    assert_int_equal(ef_ssdbn_posteriors(m, xe, xv, T, EF_SSDBN_USE_EV, g, &lp), 0);
    assert_true(isfinite(lp));
    assert_true(lp < -1e5); /* per-frame likelihoods multiply to far below DBL_MIN */
    for (int t = 0; t < T; t += 997) {
        double sum = 0;
        for (int s = 0; s < S; s++) {
            assert_true(isfinite(g[t * S + s]));
            sum += g[t * S + s];
        }
        NEAR(sum, 1.0, 1e-9);
    }
    NEAR(g[(T - 1) * S + S - 1], 1.0, 1e-12);
    free(xe);
    free(xv);
    free(g);
    free(path);
    ef_ssdbn_free(m);
}

/* ------------------------------------------------------------------ model file */

static void assert_models_bit_identical(const EfSsdbn *a, const EfSsdbn *b)
{
    assert_int_equal(ef_ssdbn_n_states(a), ef_ssdbn_n_states(b));
    assert_int_equal(ef_ssdbn_end_last(a), ef_ssdbn_end_last(b));
    assert_int_equal(ef_ssdbn_deltas(a), ef_ssdbn_deltas(b));
    assert_string_equal(ef_ssdbn_emotion(a), ef_ssdbn_emotion(b));
    assert_string_equal(ef_ssdbn_traces(a), ef_ssdbn_traces(b));
    int S = ef_ssdbn_n_states(a);
    for (int s = 0; s < S; s++) assert_true(ef_ssdbn_self_loop(a, s) == ef_ssdbn_self_loop(b, s));
    for (int k = 0; k < 2; k++) {
        int D = ef_ssdbn_dim(a, k), M = ef_ssdbn_n_mix(a, k);
        assert_int_equal(D, ef_ssdbn_dim(b, k));
        assert_int_equal(M, ef_ssdbn_n_mix(b, k));
        assert_int_equal(ef_ssdbn_cov_full(a, k), ef_ssdbn_cov_full(b, k));
        assert_true(ef_ssdbn_stream_weight(a, k) == ef_ssdbn_stream_weight(b, k));
        assert_memory_equal(ef_ssdbn_var_floor(a, k), ef_ssdbn_var_floor(b, k), sizeof(double) * D);
        size_t C = ef_ssdbn_cov_full(a, k) ? (size_t)D * D : (size_t)D;
        for (int s = 0; s < S; s++)
            for (int j = 0; j < M; j++) {
                assert_true(ef_ssdbn_log_weight(a, k, s, j) == ef_ssdbn_log_weight(b, k, s, j));
                assert_memory_equal(ef_ssdbn_mean(a, k, s, j), ef_ssdbn_mean(b, k, s, j), sizeof(double) * D);
                assert_memory_equal(ef_ssdbn_cov(a, k, s, j), ef_ssdbn_cov(b, k, s, j), sizeof(double) * C);
                assert_memory_equal(ef_ssdbn_precision(a, k, s, j), ef_ssdbn_precision(b, k, s, j), sizeof(double) * C);
                assert_memory_equal(ef_ssdbn_chol(a, k, s, j), ef_ssdbn_chol(b, k, s, j), sizeof(double) * C);
                assert_true(ef_ssdbn_log_norm(a, k, s, j) == ef_ssdbn_log_norm(b, k, s, j));
            }
    }
}

/* ------------------------------------------------------------------ the chain that goes back */

/* Every one of the S^T state sequences from state 0, scored with the stay/up/down getters. */
static int enumerate_bidir(const EfSsdbn *m, const double *xe, const double *xv, int T, int *paths, double *lp)
{
    int S = ef_ssdbn_n_states(m), cnt = 0;
    long total = 1;
    for (int t = 1; t < T; t++) total *= S;
    for (long code = 0; code < total; code++) {
        int p[16];
        long c = code;
        p[0] = 0;
        for (int t = 1; t < T; t++, c /= S) p[t] = (int)(c % S);
        double l = 0;
        for (int t = 0; t < T && l > -INFINITY; t++) {
            if (t > 0) {
                int a = p[t - 1], b = p[t];
                double pr = b == a ? ef_ssdbn_self_loop(m, a)
                          : b == a + 1 ? ef_ssdbn_up_prob(m, a)
                          : b == a - 1 ? ef_ssdbn_down_prob(m, a) : 0.0;
                l += log(pr);
            }
            l += ef_ssdbn_stream_weight(m, 0) * ref_stream(m, 0, p[t], xe + (size_t)t * ef_ssdbn_dim(m, 0));
            l += ef_ssdbn_stream_weight(m, 1) * ref_stream(m, 1, p[t], xv + (size_t)t * ef_ssdbn_dim(m, 1));
        }
        if (!(l > -INFINITY)) continue;
        if (ef_ssdbn_end_last(m) && p[T - 1] != S - 1) continue;
        memcpy(paths + (size_t)cnt * T, p, (size_t)T * sizeof(int));
        lp[cnt++] = l;
    }
    return cnt;
}

static void test_bidirectional_chain(void **state)
{
    (void)state;
    const int S = 3, T = 7;
    EfSsdbn *m = random_model(S, 2, 3, 2, 3, 0, 1, 1.0);
    const double a0 = ef_ssdbn_self_loop(m, 0), a1 = ef_ssdbn_self_loop(m, 1);
    assert_int_equal(ef_ssdbn_bidirectional(m), 0);
    assert_int_equal(ef_ssdbn_make_bidirectional(m), 0);
    assert_int_equal(ef_ssdbn_bidirectional(m), 1);
    assert_int_equal(ef_ssdbn_end_last(m), 0);
    /* the closed form of the forward + reversed transition counts */
    NEAR(ef_ssdbn_up_prob(m, 0), (1 - a0) / 2, 1e-15);
    NEAR(ef_ssdbn_down_prob(m, 0), 0.0, 0);
    NEAR(ef_ssdbn_up_prob(m, 1), (1 - a1) / 2, 1e-15);
    NEAR(ef_ssdbn_down_prob(m, 1), (1 - a1) / 2, 1e-15);
    NEAR(ef_ssdbn_down_prob(m, 2), (1 - a1) / 2, 1e-15);
    NEAR(ef_ssdbn_up_prob(m, 2), 0.0, 0);
    for (int i = 0; i < S; i++)
        NEAR(ef_ssdbn_self_loop(m, i) + ef_ssdbn_up_prob(m, i) + ef_ssdbn_down_prob(m, i), 1.0, 1e-15);
    double xe[T * 2], xv[T * 3];
    for (int i = 0; i < T * 2; i++) xe[i] = 2 * urand();
    for (int i = 0; i < T * 3; i++) xv[i] = 2 * urand();
    static int paths[729 * 7];
    static double lp[729];
    for (int end = 0; end < 2; end++) {
        ef_ssdbn_set_end_last(m, end);
        int np = enumerate_bidir(m, xe, xv, T, paths, lp);
        assert_true(np > 20);
        double ref = lse(lp, np), logp, gamma[T * S], ll[T * S];
        assert_int_equal(ef_ssdbn_posteriors(m, xe, xv, T, EF_SSDBN_USE_EV, gamma, &logp), 0);
        NEAR(logp, ref, 1e-10);
        for (int t = 0; t < T; t++)
            for (int s = 0; s < S; s++) {
                double g = 0;
                for (int p = 0; p < np; p++)
                    if (paths[p * T + t] == s) g += exp(lp[p] - ref);
                NEAR(gamma[t * S + s], g, 1e-9);
            }
        assert_int_equal(ef_ssdbn_emission_loglik(m, xe, xv, T, EF_SSDBN_USE_EV, ll), 0);
        int vpath[T];
        check_viterbi_argmax(m, ll, T, paths, lp, np, vpath);
        int nf;
        double sc[4];
        assert_int_equal(ef_ssdbn_nbest_ll(m, ll, T, 2, vpath, sc, &nf), EF_ERR_RANGE);
    }
    /* version-2 file: round trip bit-identical; a chain still writes version 1 */
    char *t1, *t2;
    size_t n1, n2;
    EfSsdbn *r = NULL;
    assert_int_equal(ef_ssdbn_to_text(m, &t1, &n1), 0);
    assert_true(!strncmp(t1, "emofap-ssdbn 2\n", 15));
    assert_int_equal(ef_ssdbn_parse(t1, n1, "m.ssdbn", &r), 0);
    assert_models_bit_identical(m, r);
    for (int i = 0; i < S; i++) assert_true(ef_ssdbn_down_prob(r, i) == ef_ssdbn_down_prob(m, i));
    assert_int_equal(ef_ssdbn_to_text(r, &t2, &n2), 0);
    assert_int_equal(n1, n2);
    assert_memory_equal(t1, t2, n1);
    free(t2);
    ef_ssdbn_free(r);
    /* a version-2 file with no down move, or a bad one, is rejected */
    char *d = strstr(t1, "\ndown ");
    assert_non_null(d);
    char *bad = strdup(t1);
    memcpy(bad + (d - t1), "\ndown 0.5 ", 11);
    assert_int_equal(ef_ssdbn_parse(bad, strlen(bad), "bad.ssdbn", &r), EF_ERR_FORMAT);
    free(bad);
    free(t1);
    /* EM trains only the chain */
    assert_null(ef_ssdbn_acc_new(m));
    EfSsdbn *c = random_model(S, 2, 3, 2, 3, 0, 0, 1.0);
    assert_int_equal(ef_ssdbn_to_text(c, &t1, &n1), 0);
    assert_true(!strncmp(t1, "emofap-ssdbn 1\n", 15));
    free(t1);
    ef_ssdbn_free(c);
    ef_ssdbn_free(m);
}

static void test_model_file_round_trip(void **state)
{
    (void)state;
    char path[600];
    const char *dir = ef_test_tmpfile("ssdbn", "m.ssdbn", path, sizeof path);
    for (int full = 0; full < 2; full++) {
        EfSsdbn *m = random_model(4, 3, 2, 2, 12, full, full, 1.0 / 3.0);
        ef_ssdbn_set_emotion(m, "happy");
        ef_ssdbn_set_stream_weight(m, 0, 0.7000000000000001);
        ef_ssdbn_set_stream_weight(m, 1, 1.3);
        double fl[12];
        for (int d = 0; d < 12; d++) fl[d] = 1e-3 / 7 * (d + 1);
        ef_ssdbn_set_var_floor(m, 1, fl);
        ef_ssdbn_set_end_last(m, full);
        /* the traces record (raters.h): written as a 'traces' line when set, read back */
        if (full) assert_int_equal(ef_ssdbn_set_traces(m, "mixed: fuse=ewe lag=auto x12, fuse=mean lag=none x2"), 0);
        assert_int_equal(ef_ssdbn_write(m, path), 0);
        EfSsdbn *r = NULL;
        assert_int_equal(ef_ssdbn_read(path, &r), 0);
        assert_models_bit_identical(m, r);
        /* and the text of the re-written model is the same text */
        char *t1, *t2;
        size_t n1, n2;
        assert_int_equal(ef_ssdbn_to_text(m, &t1, &n1), 0);
        assert_int_equal(ef_ssdbn_to_text(r, &t2, &n2), 0);
        assert_int_equal(n1, n2);
        assert_memory_equal(t1, t2, n1);
        free(t1);
        free(t2);
        ef_ssdbn_free(r);
        ef_ssdbn_free(m);
    }
    /* a delta model */
    EfSsdbn *m = ef_ssdbn_new(2, 1, 1, 2, 36, 0, 0);
    assert_int_equal(ef_ssdbn_set_deltas(m, 1), 0);
    assert_int_equal(ef_ssdbn_write(m, path), 0);
    EfSsdbn *r = NULL;
    assert_int_equal(ef_ssdbn_read(path, &r), 0);
    assert_int_equal(ef_ssdbn_deltas(r), 1);
    ef_ssdbn_free(r);
    ef_ssdbn_free(m);
    EfSsdbn *bad = ef_ssdbn_new(2, 1, 1, 2, 13, 0, 0);
    assert_int_equal(ef_ssdbn_set_deltas(bad, 1), EF_ERR_RANGE);
    assert_int_equal(ef_ssdbn_set_traces(bad, " fuse=ewe"), EF_ERR_RANGE);
    assert_int_equal(ef_ssdbn_set_traces(bad, "fuse=ewe\nstates 9"), EF_ERR_RANGE);
    assert_string_equal(ef_ssdbn_traces(bad), "");
    ef_ssdbn_free(bad);
    ef_remove_tree(dir);
}

static void test_malformed_model_files_rejected(void **state)
{
    (void)state;
    EfSsdbn *m = random_model(2, 1, 2, 2, 3, 0, 1, 1.0);
    char *text;
    size_t n;
    assert_int_equal(ef_ssdbn_to_text(m, &text, &n), 0);
    EfSsdbn *r = NULL;
    assert_int_equal(ef_ssdbn_parse(text, n, "ok.ssdbn", &r), 0);
    ef_ssdbn_free(r);
    struct {
        const char *from, *to, *expect;
    } cases[] = {
        {"emofap-ssdbn 1", "emofap-ssdbn 3", "m.ssdbn:1:"},
        {"emofap-ssdbn 1", "emofap-ssdbn 2", "m.ssdbn:11: expected 'down'"},
        {"states 2", "states 0", "m.ssdbn:3:"},
        {"states 2", "states x", "m.ssdbn:3:"},
        {"cov diag", "cov band", "m.ssdbn:6:"},
        {"self_loop ", "self_loop 1.5 ", "m.ssdbn:10:"},
        {"gaussian e 0 0", "gaussian e 0 7", "m.ssdbn:11:"},
        {"\nmean ", "\nmean nan ", "m.ssdbn:12:"},
        {"\ncov ", "\ncov -1 ", "m.ssdbn:13:"},
        {"\nend\n", "\n", "end of file"},
        {"\nend\n", "\nend\nextra\n", "after 'end'"},
        {"logw ", "logw 1", "m.ssdbn:11:"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const char *p = strstr(text, cases[i].from);
        assert_non_null(p);
        char buf[65536];
        size_t pre = (size_t)(p - text);
        snprintf(buf, sizeof buf, "%.*s%s%s", (int)pre, text, cases[i].to, p + strlen(cases[i].from));
        r = NULL;
        int rc = ef_ssdbn_parse(buf, strlen(buf), "m.ssdbn", &r);
        if (rc != EF_ERR_FORMAT) fprintf(stderr, "case %zu: rc %d\n", i, rc);
        assert_int_equal(rc, EF_ERR_FORMAT);
        assert_null(r);
        if (!strstr(ef_error_message(), cases[i].expect))
            fprintf(stderr, "case %zu: message '%s' lacks '%s'\n", i, ef_error_message(), cases[i].expect);
        assert_non_null(strstr(ef_error_message(), cases[i].expect));
    }
    /* mixture weights that do not sum to 1 */
    char buf[65536];
    snprintf(buf, sizeof buf, "%s", text);
    char *p = strstr(buf, "gaussian v 0 0 logw ");
    assert_non_null(p);
    p += strlen("gaussian v 0 0 logw ");
    memcpy(p, "-9", 2); /* overwrites the start of the number: weights no longer sum to 1 */
    assert_int_equal(ef_ssdbn_parse(buf, strlen(buf), "m.ssdbn", &r), EF_ERR_FORMAT);
    /* binary garbage and empty */
    assert_int_equal(ef_ssdbn_parse("\0\1\2", 3, "m.ssdbn", &r), EF_ERR_FORMAT);
    assert_int_equal(ef_ssdbn_parse("", 0, "m.ssdbn", &r), EF_ERR_FORMAT);
    free(text);
    ef_ssdbn_free(m);
}

static void test_deltas_windows(void **state)
{
    (void)state;
    double x[4 * 2] = {1, 10, 2, 20, 4, 40, 8, 80}, out[4 * 6];
    ef_ssdbn_append_deltas(x, 4, 2, out);
    /* t=0: prev = x0 (replicated): delta = (2-1)/2, delta2 = 2 - 2 + 1 = 1 */
    double expect[4][6] = {{1, 10, 0.5, 5, 1, 10},
                           {2, 20, 1.5, 15, 1, 10},
                           {4, 40, 3, 30, 2, 20},
                           {8, 80, 2, 20, -4, -40}};
    for (int t = 0; t < 4; t++)
        for (int d = 0; d < 6; d++) assert_true(out[t * 6 + d] == expect[t][d]);
    double obs[3 * 14], xe[6], xv[3 * 36];
    for (int i = 0; i < 42; i++) obs[i] = i;
    ef_ssdbn_split_obs(obs, 3, 1, xe, xv);
    assert_true(xe[2] == 14 && xe[3] == 15);
    assert_true(xv[36 + 0] == 16);                       /* static fap3 at t=1 */
    assert_true(xv[36 + 12] == (30.0 - 2.0) / 2.0);     /* delta fap3 at t=1 */
    assert_true(xv[36 + 24] == 30.0 - 2 * 16.0 + 2.0);  /* delta2 fap3 at t=1 */
}

/* ------------------------------------------------------------------ training */

typedef struct {
    int n, T;
    double *xe, *xv;
    EfSsdbnSeq *seqs;
} Data;

static Data sample_data(const EfSsdbn *m, int n, int T)
{
    Data d = {n, T, NULL, NULL, NULL};
    int De = ef_ssdbn_dim(m, 0), Dv = ef_ssdbn_dim(m, 1);
    d.xe = malloc(sizeof(double) * n * T * De);
    d.xv = malloc(sizeof(double) * n * T * Dv);
    d.seqs = malloc(sizeof(EfSsdbnSeq) * n);
    int *path = malloc(sizeof(int) * T);
    for (int i = 0; i < n; i++) {
        sample_seq(m, T, d.xe + (size_t)i * T * De, d.xv + (size_t)i * T * Dv, path);
        d.seqs[i].xe = d.xe + (size_t)i * T * De;
        d.seqs[i].xv = d.xv + (size_t)i * T * Dv;
        d.seqs[i].T = T;
    }
    free(path);
    return d;
}
static void data_free(Data *d)
{
    free(d->xe);
    free(d->xv);
    free(d->seqs);
}

static void test_em_is_monotone(void **state)
{
    (void)state;
    for (int full = 0; full < 2; full++) {
        EfSsdbn *truth = random_model(4, 2, 3, 2, 4, full, full, 1.5);
        Data d = sample_data(truth, 30, 30);
        EfSsdbnTrainOpts o = ef_test_train_opts(0, 2, 3, 15);
        o.cov_e_full = o.cov_v_full = full;
        o.tol = 0;
        o.threads = 2;
        double L[16];
        int done = 0;
        EfSsdbn *m = ef_ssdbn_train(d.seqs, d.n, 2, 4, &o, L, &done);
        assert_non_null(m);
        assert_int_equal(done, 15);
        for (int k = 1; k <= done; k++) {
            if (L[k] < L[k - 1] - 1e-9 * fabs(L[k - 1])) fprintf(stderr, "iter %d: %.17g < %.17g\n", k, L[k], L[k - 1]);
            assert_true(L[k] >= L[k - 1] - 1e-9 * fabs(L[k - 1]));
        }
        assert_true(L[done] > L[0]);
        ef_ssdbn_free(m);
        ef_ssdbn_free(truth);
        data_free(&d);
    }
}

static void test_training_recovers_known_models(void **state)
{
    (void)state;
    const int S = 3;
    EfSsdbn *truth[2];
    for (int e = 0; e < 2; e++) {
        truth[e] = ef_ssdbn_new(S, 1, 2, 2, 3, 0, 0);
        for (int s = 0; s + 1 < S; s++) ef_ssdbn_set_self_loop(truth[e], s, 0.85);
        for (int s = 0; s < S; s++) {
            double mu_e[2] = {e ? 0.5 : -0.5, (s - 1) * 0.4}, var_e[2] = {0.01, 0.01};
            ef_ssdbn_set_gaussian(truth[e], 0, s, 0, mu_e, var_e);
            for (int j = 0; j < 2; j++) {
                double mu[3], var[3] = {0.25, 0.25, 0.25};
                for (int d = 0; d < 3; d++)
                    mu[d] = (e ? -1.0 : 1.0) * (4.0 * s + d) + (j ? (d == 0 ? 1.5 : -1.5) : 0.0);
                ef_ssdbn_set_gaussian(truth[e], 1, s, j, mu, var);
            }
            double w[2] = {0.4, 0.6};
            ef_ssdbn_set_weights(truth[e], 1, s, w);
        }
    }
    EfSsdbnTrainOpts o = ef_test_train_opts(S, 1, 2, 40);
    EfSsdbn *model[2];
    for (int e = 0; e < 2; e++) {
        Data d = sample_data(truth[e], 60, 40);
        model[e] = ef_ssdbn_train(d.seqs, d.n, 2, 3, &o, NULL, NULL);
        assert_non_null(model[e]);
        data_free(&d);
        for (int s = 0; s < S; s++) {
            const double *a = ef_ssdbn_mean(model[e], 0, s, 0), *b = ef_ssdbn_mean(truth[e], 0, s, 0);
            for (int q = 0; q < 2; q++) {
                if (!(fabs(a[q] - b[q]) < 0.05)) fprintf(stderr, "e %d s %d q %d: %g vs %g\n", e, s, q, a[q], b[q]);
                assert_true(fabs(a[q] - b[q]) < 0.05);
            }
            for (int j = 0; j < 2; j++) {
                /* mixtures may come out permuted: match by nearest mean */
                const double *t = ef_ssdbn_mean(truth[e], 1, s, j);
                double best = INFINITY;
                int bj = 0;
                for (int q = 0; q < 2; q++) {
                    const double *mm = ef_ssdbn_mean(model[e], 1, s, q);
                    double dd = 0;
                    for (int x = 0; x < 3; x++) dd += (mm[x] - t[x]) * (mm[x] - t[x]);
                    if (dd < best) {
                        best = dd;
                        bj = q;
                    }
                }
                if (!(sqrt(best) < 0.2)) {
                    const double *mm = ef_ssdbn_mean(model[e], 1, s, bj);
                    fprintf(stderr, "e %d s %d j %d: truth %g %g %g, model %g %g %g\n", e, s, j, t[0], t[1], t[2],
                            mm[0], mm[1], mm[2]);
                }
                assert_true(sqrt(best) < 0.2);
                NEAR(exp(ef_ssdbn_log_weight(model[e], 1, s, bj)), j ? 0.6 : 0.4, 0.15);
            }
            if (s + 1 < S) assert_true(fabs(ef_ssdbn_self_loop(model[e], s) - 0.85) < 0.05);
        }
    }
    /* held-out sequences are classified correctly */
    for (int e = 0; e < 2; e++) {
        Data d = sample_data(truth[e], 20, 40);
        for (int i = 0; i < d.n; i++) {
            double l0, l1;
            assert_int_equal(ef_ssdbn_loglik(model[0], d.seqs[i].xe, d.seqs[i].xv, 40, EF_SSDBN_USE_EV, &l0), 0);
            assert_int_equal(ef_ssdbn_loglik(model[1], d.seqs[i].xe, d.seqs[i].xv, 40, EF_SSDBN_USE_EV, &l1), 0);
            assert_int_equal(l1 > l0, e);
        }
        data_free(&d);
    }
    for (int e = 0; e < 2; e++) {
        ef_ssdbn_free(truth[e]);
        ef_ssdbn_free(model[e]);
    }
}

/* One EM iteration against brute force: exact path posteriors by enumeration give the state
 * occupancies, the mixture responsibilities are computed from ref_lognorm, and the re-estimated
 * self-loops, mixture weights, means and (diag and full) covariances follow in closed form. */
static void test_mstep_equals_enumeration(void **state)
{
    (void)state;
    enum { S = 3, T = 8, NS = 6, M = 2, De = 2, Dv = 3 };
    EfSsdbn *m = random_model(S, M, M, De, Dv, 0, 1, 1.5);
    double xe[NS][T * De], xv[NS][T * Dv];
    int path[T];
    EfSsdbnSeq seqs[NS];
    for (int n = 0; n < NS; n++) {
        sample_seq(m, T, xe[n], xv[n], path);
        seqs[n] = (EfSsdbnSeq){xe[n], xv[n], T};
    }
    /* reference statistics */
    static double occ[2][S * M], sx[2][S * M * Dv], sxx[2][S * M * Dv * Dv];
    double stay[S] = {0}, den[S] = {0};
    memset(occ, 0, sizeof occ);
    memset(sx, 0, sizeof sx);
    memset(sxx, 0, sizeof sxx);
    static int paths[1 << (T - 1)][T];
    static double lp[1 << (T - 1)];
    const int Ds[2] = {De, Dv};
    for (int n = 0; n < NS; n++) {
        int cnt = enumerate(m, xe[n], xv[n], T, EF_SSDBN_USE_EV, &paths[0][0], lp);
        double tot = lse(lp, cnt);
        for (int c = 0; c < cnt; c++) {
            double pp = exp(lp[c] - tot);
            for (int t = 0; t < T; t++) {
                int s = paths[c][t];
                if (t + 1 < T && s < S - 1) {
                    den[s] += pp;
                    if (paths[c][t + 1] == s) stay[s] += pp;
                }
                for (int k = 0; k < 2; k++) {
                    const int D = Ds[k];
                    const double *x = (k ? xv[n] : xe[n]) + (size_t)t * D;
                    double l[M];
                    for (int j = 0; j < M; j++)
                        l[j] = ef_ssdbn_log_weight(m, k, s, j) +
                               ref_lognorm(D, ef_ssdbn_cov_full(m, k), ef_ssdbn_mean(m, k, s, j),
                                           ef_ssdbn_cov(m, k, s, j), x);
                    double ls = lse(l, M);
                    for (int j = 0; j < M; j++) {
                        double r = pp * exp(l[j] - ls);
                        int g = s * M + j;
                        occ[k][g] += r;
                        for (int d = 0; d < D; d++) {
                            sx[k][g * D + d] += r * x[d];
                            for (int e = 0; e < D; e++) sxx[k][(g * D + d) * D + e] += r * x[d] * x[e];
                        }
                    }
                }
            }
        }
    }
    EfSsdbnAcc *a = ef_ssdbn_acc_new(m);
    assert_non_null(a);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a, seqs, NS, 1), 0);
    EfSsdbn *m1 = ef_ssdbn_acc_mstep(a);
    assert_non_null(m1);
    for (int s = 0; s + 1 < S; s++) NEAR(ef_ssdbn_self_loop(m1, s), stay[s] / den[s], 1e-8);
    for (int k = 0; k < 2; k++) {
        const int D = Ds[k], full = ef_ssdbn_cov_full(m, k);
        for (int s = 0; s < S; s++) {
            double tot = 0;
            for (int j = 0; j < M; j++) tot += occ[k][s * M + j];
            for (int j = 0; j < M; j++) {
                int g = s * M + j;
                double o = occ[k][g], mu[Dv];
                assert_true(o > 0.5); /* the floors stay inactive: a closed-form check */
                NEAR(exp(ef_ssdbn_log_weight(m1, k, s, j)), o / tot, 1e-8);
                const double *mm = ef_ssdbn_mean(m1, k, s, j), *cc = ef_ssdbn_cov(m1, k, s, j);
                for (int d = 0; d < D; d++) {
                    mu[d] = sx[k][g * D + d] / o;
                    NEAR(mm[d], mu[d], 1e-8);
                }
                for (int d = 0; d < D; d++)
                    for (int e = 0; e < D; e++) {
                        double c = sxx[k][(g * D + d) * D + e] / o - mu[d] * mu[e];
                        if (full)
                            NEAR(cc[d * D + e], c, 1e-7);
                        else if (d == e)
                            NEAR(cc[d], c, 1e-7);
                    }
            }
        }
    }
    ef_ssdbn_free(m1);
    ef_ssdbn_acc_free(a);
    ef_ssdbn_free(m);
}

static void assert_models_close(const EfSsdbn *a, const EfSsdbn *b, double rel)
{
    int S = ef_ssdbn_n_states(a);
    for (int s = 0; s < S; s++) NEAR(ef_ssdbn_self_loop(a, s), ef_ssdbn_self_loop(b, s), rel);
    for (int k = 0; k < 2; k++) {
        int D = ef_ssdbn_dim(a, k), M = ef_ssdbn_n_mix(a, k);
        size_t C = ef_ssdbn_cov_full(a, k) ? (size_t)D * D : (size_t)D;
        for (int s = 0; s < S; s++)
            for (int j = 0; j < M; j++) {
                NEAR(ef_ssdbn_log_weight(a, k, s, j), ef_ssdbn_log_weight(b, k, s, j), rel);
                for (int d = 0; d < D; d++) NEAR(ef_ssdbn_mean(a, k, s, j)[d], ef_ssdbn_mean(b, k, s, j)[d], rel);
                for (size_t c = 0; c < C; c++) NEAR(ef_ssdbn_cov(a, k, s, j)[c], ef_ssdbn_cov(b, k, s, j)[c], rel);
            }
    }
}

static void test_accumulate_merge_equals_single_run(void **state)
{
    (void)state;
    const char *dir = ef_test_tmpdir("acc");
    for (int full = 0; full < 2; full++) {
        EfSsdbn *truth = random_model(4, 2, 2, 2, 5, full, 0, 1.0);
        Data d = sample_data(truth, 24, 25);
        EfSsdbnTrainOpts o = ef_test_train_opts(0, 2, 2, 0);
        o.cov_e_full = full;
        EfSsdbn *m0 = ef_ssdbn_init(d.seqs, d.n, 2, 5, &o);
        assert_non_null(m0);
        /* one run: one EM iteration over all data */
        EfSsdbn *one = ef_ssdbn_clone(m0);
        o.max_iters = 1;
        assert_int_equal(ef_ssdbn_em(one, d.seqs, d.n, &o, NULL, NULL), 0);
        /* shards of 5, 11 and 8 sequences, written and read back, merged */
        int cuts[4] = {0, 5, 16, 24};
        EfSsdbnAcc *sum = NULL;
        for (int p = 0; p < 3; p++) {
            EfSsdbnAcc *a = ef_ssdbn_acc_new(m0);
            assert_int_equal(ef_ssdbn_acc_add_seqs(a, d.seqs + cuts[p], cuts[p + 1] - cuts[p], 1), 0);
            char path[700];
            snprintf(path, sizeof path, "%s/part%d.acc", dir, p);
            assert_int_equal(ef_ssdbn_acc_write(a, path), 0);
            ef_ssdbn_acc_free(a);
            EfSsdbnAcc *r = NULL;
            assert_int_equal(ef_ssdbn_acc_read(path, &r), 0);
            if (!sum)
                sum = r;
            else {
                assert_int_equal(ef_ssdbn_acc_merge(sum, r), 0);
                ef_ssdbn_acc_free(r);
            }
        }
        int ns;
        long nfr;
        ef_ssdbn_acc_totals(sum, NULL, &nfr, &ns);
        assert_int_equal(ns, 24);
        assert_int_equal(nfr, 24 * 25);
        EfSsdbn *merged = ef_ssdbn_acc_mstep(sum);
        assert_non_null(merged);
        assert_models_close(merged, one, 1e-9);
        /* and it really moved away from the initial model */
        assert_true(fabs(ef_ssdbn_mean(merged, 1, 0, 0)[0] - ef_ssdbn_mean(m0, 1, 0, 0)[0]) > 1e-6 ||
                    fabs(ef_ssdbn_self_loop(merged, 0) - ef_ssdbn_self_loop(m0, 0)) > 1e-6);
        /* accumulators under a different model are refused */
        EfSsdbnAcc *other = ef_ssdbn_acc_new(one);
        assert_int_equal(ef_ssdbn_acc_merge(sum, other), EF_ERR_RANGE);
        ef_ssdbn_acc_free(other);
        ef_ssdbn_acc_free(sum);
        ef_ssdbn_free(merged);
        ef_ssdbn_free(one);
        ef_ssdbn_free(m0);
        ef_ssdbn_free(truth);
        data_free(&d);
    }
}

static void test_bad_training_data(void **state)
{
    (void)state;
    EfSsdbnTrainOpts o = ef_test_train_opts(0, 2, 2, 5);
    /* a constant feature, and one too-short sequence: trained, no NaN */
    const int T = 20, n = 6;
    double xe[6][T * 2], xv[6][T * 12];
    EfSsdbnSeq seqs[6];
    for (int i = 0; i < n; i++) {
        for (int t = 0; t < T; t++) {
            xe[i][t * 2] = 0.25; /* constant */
            xe[i][t * 2 + 1] = nrand() * 0.1 + t * 0.01;
            for (int d = 0; d < 12; d++) xv[i][t * 12 + d] = d == 3 ? 7.0 : nrand() + t * 0.1;
        }
        seqs[i].xe = xe[i];
        seqs[i].xv = xv[i];
        seqs[i].T = i == 0 ? 2 : T;
    }
    EfSsdbn *m = ef_ssdbn_train(seqs, n, 2, 12, &o, NULL, NULL);
    assert_non_null(m);
    char *text;
    size_t len;
    assert_int_equal(ef_ssdbn_to_text(m, &text, &len), 0);
    assert_null(strstr(text, "nan"));
    assert_null(strstr(text, "inf"));
    free(text);
    ef_ssdbn_free(m);
    /* NaN in the data: refused with the sequence and frame */
    xv[2][5 * 12 + 1] = NAN;
    assert_null(ef_ssdbn_train(seqs, n, 2, 12, &o, NULL, NULL));
    assert_int_equal(ef_error_code(), EF_ERR_NUMERIC);
    assert_non_null(strstr(ef_error_message(), "sequence 2 frame 6"));
    xv[2][5 * 12 + 1] = 0;
    /* every sequence too short */
    for (int i = 0; i < n; i++) seqs[i].T = 3;
    assert_null(ef_ssdbn_train(seqs, n, 2, 12, &o, NULL, NULL));
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    /* no sequence at all */
    assert_null(ef_ssdbn_train(seqs, 0, 2, 12, &o, NULL, NULL));
}


static void test_threads_give_the_same_statistics(void **state)
{
    (void)state;
    EfSsdbn *truth = random_model(4, 2, 3, 2, 4, 0, 1, 1.0);
    Data d = sample_data(truth, 17, 23);
    EfSsdbnAcc *a1 = ef_ssdbn_acc_new(truth), *a3 = ef_ssdbn_acc_new(truth);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a1, d.seqs, d.n, 1), 0);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a3, d.seqs, d.n, 3), 0);
    double l1, l3;
    int n1, n3;
    ef_ssdbn_acc_totals(a1, &l1, NULL, &n1);
    ef_ssdbn_acc_totals(a3, &l3, NULL, &n3);
    assert_int_equal(n1, 17);
    assert_int_equal(n3, 17);
    NEAR(l1, l3, 1e-12);
    EfSsdbn *m1 = ef_ssdbn_acc_mstep(a1), *m3 = ef_ssdbn_acc_mstep(a3);
    assert_models_close(m1, m3, 1e-9);
    ef_ssdbn_free(m1);
    ef_ssdbn_free(m3);
    ef_ssdbn_acc_free(a1);
    ef_ssdbn_acc_free(a3);
    ef_ssdbn_free(truth);
    data_free(&d);
}

/* Degenerate data for a full covariance (v dim 1 == v dim 0 exactly): the eigenvalue floor
 * keeps every covariance positive definite with G^-1 C G^-1 >= I, G = diag(sqrt floor). */
static void test_full_covariance_eigenvalue_floor(void **state)
{
    (void)state;
    EfSsdbn *truth = random_model(3, 1, 2, 2, 3, 0, 1, 1.0);
    Data d = sample_data(truth, 20, 20);
    for (int i = 0; i < d.n * d.T; i++) d.xv[i * 3 + 1] = d.xv[i * 3];
    EfSsdbnTrainOpts o = ef_test_train_opts(3, 1, 2, 5);
    o.cov_v_full = 1;
    EfSsdbn *m = ef_ssdbn_train(d.seqs, d.n, 2, 3, &o, NULL, NULL);
    assert_non_null(m);
    const double *f = ef_ssdbn_var_floor(m, 1);
    for (int s = 0; s < 3; s++)
        for (int j = 0; j < 2; j++) {
            const double *c = ef_ssdbn_cov(m, 1, s, j);
            double a[9];
            for (int p = 0; p < 3; p++)
                for (int q = 0; q < 3; q++) {
                    assert_true(isfinite(c[p * 3 + q]));
                    a[p * 3 + q] = c[p * 3 + q] / sqrt(f[p] * f[q]);
                }
            /* the Rayleigh quotient of G^-1 C G^-1 along the direction the data made degenerate,
             * (1, -1, 0): without the floor it would be ~0 */
            double v[3] = {1 / sqrt(2.0), -1 / sqrt(2.0), 0}, r = 0;
            for (int p = 0; p < 3; p++)
                for (int q = 0; q < 3; q++) r += v[p] * a[p * 3 + q] * v[q];
            assert_true(r >= 1.0 - 1e-9);
            assert_true(isfinite(ef_ssdbn_log_norm(m, 1, s, j)));
        }
    ef_ssdbn_free(m);
    ef_ssdbn_free(truth);
    data_free(&d);
}

static void test_training_with_deltas(void **state)
{
    (void)state;
    const int T = 30, n = 10;
    double *obs = malloc(sizeof(double) * n * T * 14), *xe = malloc(sizeof(double) * n * T * 2),
           *xv = malloc(sizeof(double) * n * T * 36);
    EfSsdbnSeq seqs[10];
    for (int i = 0; i < n; i++) {
        for (int t = 0; t < T; t++)
            for (int c = 0; c < 14; c++)
                obs[(i * T + t) * 14 + c] = (c < 2 ? 0.02 : 1.0) * (sin(0.2 * t + c) * (c + 1) + 0.3 * nrand());
        ef_ssdbn_split_obs(obs + i * T * 14, T, 1, xe + i * T * 2, xv + i * T * 36);
        seqs[i].xe = xe + i * T * 2;
        seqs[i].xv = xv + i * T * 36;
        seqs[i].T = T;
    }
    EfSsdbnTrainOpts o = ef_test_train_opts(0, 0, 2, 5);
    o.deltas = 1;
    EfSsdbn *m = ef_ssdbn_train(seqs, n, 2, 36, &o, NULL, NULL);
    assert_non_null(m);
    assert_int_equal(ef_ssdbn_deltas(m), 1);
    assert_int_equal(ef_ssdbn_dim(m, 1), 36);
    double lp;
    assert_int_equal(ef_ssdbn_loglik(m, seqs[0].xe, seqs[0].xv, T, EF_SSDBN_USE_EV, &lp), 0);
    assert_true(isfinite(lp));
    ef_ssdbn_free(m);
    free(obs);
    free(xe);
    free(xv);
}

/* ------------------------------------------------------------------ the train / score commands */

static char *slurp(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp) return NULL;
    static char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    buf[n] = 0;
    fclose(fp);
    return buf;
}

static void test_cli_train_score_confusion(void **state)
{
    (void)state;
    char dir[600], cmd[4096], err[8192];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-train"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "simulate %s/c --subjects 8 --seed 3 >/dev/null", dir), 0);
    snprintf(cmd, sizeof cmd, "%s train %s/c -o %s/m --iters 10 -j 2 >%s/train.txt", EF_EMOFAP_BIN, dir, dir, dir);
    int rc = ef_test_run(cmd, err, sizeof err);
    if (rc) fprintf(stderr, "%s\n", err);
    assert_int_equal(rc, 0);
    char path[700];
    const char *emos[] = {"anger", "disgust", "fear", "happy", "sadness", "surprise"};
    for (int i = 0; i < 6; i++) {
        snprintf(path, sizeof path, "%s/m/%s.ssdbn", dir, emos[i]);
        EfSsdbn *m = NULL;
        assert_int_equal(ef_ssdbn_read(path, &m), 0);
        assert_string_equal(ef_ssdbn_emotion(m), emos[i]);
        assert_int_equal(ef_ssdbn_n_states(m), 4);
        assert_int_equal(ef_ssdbn_n_mix(m, 1), 4);
        ef_ssdbn_free(m);
    }
    /* score: one line per file, argmax = the emotion of the sequence (simulated: separable) */
    assert_int_equal(ef_test_emofap(err, sizeof err, "score %s/m %s/c/seq/P001_happy/obs.csv %s/c/seq/P002_anger/obs.csv >%s/score.txt", dir, dir, dir, dir), 0);
    snprintf(path, sizeof path, "%s/score.txt", dir);
    char *out = slurp(path);
    assert_non_null(out);
    assert_non_null(strstr(out, "file\tanger\tdisgust\tfear\thappy\tsadness\tsurprise\tbest\n"));
    assert_non_null(strstr(out, "P001_happy/obs.csv\t"));
    assert_non_null(strstr(out, "\thappy\n"));
    assert_non_null(strstr(out, "\tanger\n"));
    /* confusion on the test split, CSV + PNG */
    assert_int_equal(ef_test_emofap(err, sizeof err, "score --confusion %s/c %s/m --out %s/report >%s/conf.txt", dir, dir,
             dir, dir), 0);
    snprintf(path, sizeof path, "%s/report/confusion.png", dir);
    assert_true(ef_is_file(path));
    snprintf(path, sizeof path, "%s/report/confusion.csv", dir);
    out = slurp(path);
    assert_non_null(out);
    assert_non_null(strstr(out, "true\\recognised,anger,disgust,fear,happy,sadness,surprise,none,sequences,rate\n"));
    /* count the diagonal: the simulated emotions are well separated */
    long total = 0, diag = 0;
    char *line = strchr(out, '\n') + 1;
    for (int i = 0; i < 6; i++) {
        char *f[16];
        char row[512];
        char *nl = strchr(line, '\n');
        assert_non_null(nl);
        snprintf(row, sizeof row, "%.*s", (int)(nl - line), line);
        int nf = 0;
        for (char *t = strtok(row, ","); t && nf < 16; t = strtok(NULL, ",")) f[nf++] = t;
        assert_int_equal(nf, 10);
        assert_string_equal(f[0], emos[i]);
        diag += atol(f[1 + i]);
        total += atol(f[8]);
        line = nl + 1;
    }
    assert_true(total > 0);
    assert_true(diag >= total * 8 / 10);
    snprintf(path, sizeof path, "%s/conf.txt", dir);
    out = slurp(path);
    assert_non_null(strstr(out, "overall recognition rate"));
    /* a bad obs.csv: exit 2 naming it, and the existing model folder is left as it was */
    snprintf(path, sizeof path, "%s/m/anger.ssdbn", dir);
    char *before = strdup(slurp(path));
    snprintf(path, sizeof path, "%s/c/seq/P008_surprise/obs.csv", dir);
    FILE *fp = fopen(path, "ab");
    assert_non_null(fp);
    fputs("999,1\n", fp);
    fclose(fp);
    assert_int_equal(ef_test_emofap(err, sizeof err, "train %s/c -o %s/m --split all --iters 2 >/dev/null", dir, dir), 2);
    assert_non_null(strstr(err, "P008_surprise/obs.csv:"));
    snprintf(path, sizeof path, "%s/m/anger.ssdbn", dir);
    assert_string_equal(slurp(path), before);
    free(before);
}

static void test_cli_accumulate_merge_equals_one_iteration(void **state)
{
    (void)state;
    char dir[600], err[8192], files[4][700];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-acc"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "simulate %s/c --subjects 4 --seed 5 >/dev/null", dir), 0);
    const char *ids[4] = {"P001_happy", "P002_happy", "P003_happy", "P004_happy"};
    for (int i = 0; i < 4; i++) snprintf(files[i], sizeof files[i], "%s/c/seq/%s/obs.csv", dir, ids[i]);
    /* initial model, one EM iteration in one run */
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --obs %s %s %s %s -o %s/init.ssdbn --iters 0 --mixtures 2 >/dev/null", files[0], files[1], files[2], files[3], dir), 0);
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --obs %s %s %s %s -o %s/one.ssdbn --iters 1 --tol 0 --mixtures 2 >/dev/null", files[0], files[1], files[2], files[3], dir), 0);
    /* two shards, merged */
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --obs %s --model %s/init.ssdbn --accumulate %s/a.acc >/dev/null",
             files[0], dir, dir), 0);
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --obs %s %s %s --model %s/init.ssdbn --accumulate %s/b.acc -j 2 >/dev/null", files[1], files[2], files[3], dir, dir), 0);
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --merge %s/a.acc %s/b.acc -o %s/merged.ssdbn >/dev/null", dir,
             dir, dir), 0);
    char p1[700], p2[700];
    snprintf(p1, sizeof p1, "%s/one.ssdbn", dir);
    snprintf(p2, sizeof p2, "%s/merged.ssdbn", dir);
    EfSsdbn *a = NULL, *b = NULL;
    assert_int_equal(ef_ssdbn_read(p1, &a), 0);
    assert_int_equal(ef_ssdbn_read(p2, &b), 0);
    assert_models_close(a, b, 1e-9);
    ef_ssdbn_free(a);
    ef_ssdbn_free(b);
    /* an accumulator from another model is refused */
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --obs %s --model %s/one.ssdbn --accumulate %s/c.acc >/dev/null",
             files[0], dir, dir), 0);
    snprintf(p1, sizeof p1, "%s/bad.ssdbn", dir);
    ef_test_emofap_refused("different models", p1, "train --merge %s/a.acc %s/c.acc -o %s", dir, dir, p1);
}

static void test_cli_bad_input(void **state)
{
    (void)state;
    char dir[600], cmd[4096], err[8192], path[700], p1[700];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-bad"));
    /* wrong column count: path:line */
    snprintf(path, sizeof path, "%s/bad.csv", dir);
    ef_test_write(path, "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,"
                        "fap61\n1,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n2,0,0,1,2,3\n");
    snprintf(p1, sizeof p1, "%s/m.ssdbn", dir);
    ef_test_emofap_refused("bad.csv:3", p1, "train --obs %s -o %s", path, p1);
    /* a too-short sequence only: a clear message */
    snprintf(path, sizeof path, "%s/short.csv", dir);
    ef_test_write(path, "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,"
                        "fap61\n1,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n2,0.1,0,1,2,3,4,5,6,7,8,9,10,11,13\n");
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --obs %s -o %s/m.ssdbn", path, dir), 2);
    assert_non_null(strstr(err, "shorter than the 4 states"));
    /* ... but scoring it gives -inf with a warning, not a failure */
    EfSsdbn *m = random_model(4, 1, 1, 2, 12, 0, 0, 1.0);
    ef_ssdbn_set_emotion(m, "happy");
    char mp[700];
    snprintf(mp, sizeof mp, "%s/happy.ssdbn", dir);
    assert_int_equal(ef_ssdbn_write(m, mp), 0);
    ef_ssdbn_free(m);
    snprintf(cmd, sizeof cmd, "EMOFAP_LOG=warn %s score %s %s >%s/s.txt", EF_EMOFAP_BIN, mp, path, dir);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    assert_non_null(strstr(err, "fewer than the 4 states"));
    snprintf(path, sizeof path, "%s/s.txt", dir);
    assert_non_null(strstr(slurp(path), "\t-inf\tnone\n"));
    /* a bad file after a good one: exit 2 naming it, and no partial table on stdout */
    assert_int_equal(ef_test_emofap(err, sizeof err, "score %s %s/short.csv %s/missing.csv >%s/s2.txt", mp, dir, dir, dir), 2);
    assert_non_null(strstr(err, "missing.csv"));
    snprintf(path, sizeof path, "%s/s2.txt", dir);
    assert_string_equal(slurp(path), "");
    /* a model whose dims are not those of obs.csv files: exit 2 naming them */
    m = random_model(4, 1, 1, 2, 5, 0, 0, 1.0);
    snprintf(path, sizeof path, "%s/odd.ssdbn", dir);
    assert_int_equal(ef_ssdbn_write(m, path), 0);
    ef_ssdbn_free(m);
    assert_int_equal(ef_test_emofap(err, sizeof err, "score %s %s/short.csv", path, dir), 2);
    assert_non_null(strstr(err, "model dims 2+5"));
    /* malformed model: path:line */
    snprintf(path, sizeof path, "%s/broken.ssdbn", dir);
    ef_test_write(path, "emofap-ssdbn 1\nemotion x\nstates 4\nend_last 2\n");
    assert_int_equal(ef_test_emofap(err, sizeof err, "score %s %s/short.csv", path, dir), 2);
    assert_non_null(strstr(err, "broken.ssdbn:4"));
    /* empty corpus: clear message, no model folder left */
    snprintf(path, sizeof path, "%s/empty", dir);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/empty/corpus.tsv", dir);
    ef_test_write(path, "id\temotion\tsplit\tn_frames\n");
    snprintf(path, sizeof path, "%s/models", dir);
    ef_test_emofap_refused("no sequence", path, "train %s/empty -o %s", dir, path);
    /* missing corpus, bad options */
    assert_int_equal(ef_test_emofap(err, sizeof err, "train %s/nope -o %s/models", dir, dir), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "train %s/empty -o %s/models --states 0", dir, dir), 2);
    assert_non_null(strstr(err, "--states"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "train %s/empty -o %s/models --cov-v band", dir, dir), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "score --streams x a b"), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "train --help >/dev/null"), 0);
    assert_int_equal(ef_test_emofap(err, sizeof err, "score --help >/dev/null"), 0);
}

/* The E-step's diagonal kernel (trainer/estep_diag.h: emissions relative to a per-frame
 * offset, the scaled forward-backward, moments in transposed sums), in every build this CPU
 * can run (base, AVX2 + FMA, AVX-512), against the general path (log-domain forward-backward,
 * per-Gaussian sums, forced by ef_ssdbn_fb_log_domain): occupancies, moments, stay and leave
 * counts and log p agree to 1e-9 relative. Models: the default (4 states, 4 + 4 mixtures,
 * the specialised code), 3 and 6 states (the generic code, 2 blocks of states), an odd number
 * of mixtures, stream weights other than 1, odd and even lengths, and one sequence longer than
 * EF_ESTEP_KEEP_MAX (its responsibilities computed twice). The kernel must not hand over
 * (ef_ssdbn_fb_fallbacks unchanged), so the comparison is of the kernel itself. */
#include "trainer/estep_internal.h"
static void acc_close(const EfSsdbnAcc *a, const EfSsdbnAcc *b, const char *what)
{
    const EfSsdbn *m = a->m;
    const double tol = 1e-9;
#define CLOSE(x, y, scale)                                                                                      \
    do {                                                                                                      \
        if (!(fabs((x) - (y)) <= tol * (scale)))                                                              \
            fail_msg("%s: %s %.17g vs %.17g", what, #x, (double)(x), (double)(y));                          \
    } while (0)
    CLOSE(a->loglik, b->loglik, fabs(b->loglik));
    assert_int_equal(a->seqs, b->seqs);
    assert_int_equal(a->frames, b->frames);
    for (int s = 0; s + 1 < m->S; s++) {
        CLOSE(a->stay[s], b->stay[s], b->den[s] + 1);
        CLOSE(a->den[s], b->den[s], b->den[s] + 1);
    }
    for (int k = 0; k < 2; k++) {
        const int G = m->S * m->M[k], D = m->D[k];
        for (int g = 0; g < G; g++) {
            double xs = 1;
            for (int d = 0; d < D; d++) xs += fabs(b->sxx[k][(size_t)g * D + d]);
            CLOSE(a->occ[k][g], b->occ[k][g], b->occ[k][g] + 1);
            for (int d = 0; d < D; d++) {
                CLOSE(a->sx[k][(size_t)g * D + d], b->sx[k][(size_t)g * D + d], sqrt(xs * (b->occ[k][g] + 1)));
                CLOSE(a->sxx[k][(size_t)g * D + d], b->sxx[k][(size_t)g * D + d], xs);
            }
        }
    }
#undef CLOSE
}

static void test_estep_kernels_match_general_path(void **state)
{
    (void)state;
    struct {
        int S, Me, Mv, De, Dv;
        double we, wv;
        int T, long_seq;
    } cfg[] = {{4, 4, 4, 2, 12, 1.0, 1.0, 31, 0}, {4, 4, 4, 2, 12, 1.0, 1.0, 40, 1}, {3, 2, 3, 2, 5, 1.0, 1.0, 24, 0},
               {6, 3, 1, 2, 4, 0.7, 1.3, 27, 0}, {4, 4, 4, 2, 36, 0.5, 1.5, 20, 0}};
    int kernels = 0;
    for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++) {
        EfSsdbn *m = random_model(cfg[c].S, cfg[c].Me, cfg[c].Mv, cfg[c].De, cfg[c].Dv, 0, 0, 1.0);
        assert_int_equal(ef_ssdbn_set_stream_weight(m, 0, cfg[c].we), 0);
        assert_int_equal(ef_ssdbn_set_stream_weight(m, 1, cfg[c].wv), 0);
        Data d = sample_data(m, 7, cfg[c].T);
        Data big = {0};
        EfSsdbnSeq seqs[8];
        int n = 7;
        memcpy(seqs, d.seqs, sizeof(EfSsdbnSeq) * 7);
        if (cfg[c].long_seq) { /* longer than EF_ESTEP_KEEP_MAX */
            big = sample_data(m, 1, EF_ESTEP_KEEP_MAX + 101);
            seqs[n++] = big.seqs[0];
            /* and the scaled forward-backward takes it too (its bounds once doubled every frame:
             * every sequence past ~1000 frames went to the log domain) */
            const long fell = ef_ssdbn_fb_fallbacks;
            double *g = malloc(sizeof(double) * (size_t)big.T * cfg[c].S), lp;
            assert_int_equal(ef_ssdbn_posteriors(m, big.xe, big.xv, big.T, EF_SSDBN_USE_EV, g, &lp), 0);
            assert_int_equal(ef_ssdbn_fb_fallbacks, fell);
            free(g);
        }
        EfSsdbnAcc *ref = ef_ssdbn_acc_new(m);
        ef_ssdbn_fb_log_domain = 1;
        assert_int_equal(ef_ssdbn_acc_add_seqs(ref, seqs, n, 1), 0);
        ef_ssdbn_fb_log_domain = 0;
        for (int isa = 1; isa <= 3; isa++) {
            if (!ef_estep_isa_available(isa)) continue;
            EfSsdbnAcc *a = ef_ssdbn_acc_new(m);
            const long fell = ef_ssdbn_fb_fallbacks;
            ef_estep_isa = isa;
            assert_int_equal(ef_ssdbn_acc_add_seqs(a, seqs, n, 1), 0);
            ef_estep_isa = 0;
            if (ef_ssdbn_fb_fallbacks != fell) /* the kernel did it all */
                fail_msg("config %zu, build %d: %ld sequence(s) handed over", c, isa, ef_ssdbn_fb_fallbacks - fell);
            char what[64];
            snprintf(what, sizeof what, "config %zu, build %d", c, isa);
            acc_close(a, ref, what);
            ef_ssdbn_acc_free(a);
            kernels++;
        }
        ef_ssdbn_acc_free(ref);
        data_free(&d);
        if (cfg[c].long_seq) data_free(&big);
        ef_ssdbn_free(m);
    }
    assert_true(kernels >= 5); /* at least the base build of every configuration */

    /* Hard data: 4 states 60 standard deviations apart, sequences that run through them in
     * segments of random length and fall back to an earlier state's values for a few frames (the
     * chain cannot follow): emissions thousands of nats below the best, cut where states have
     * mass. The kernel carries its bounds (ef_estep_bounded) or hands over, and the statistics
     * are those of the log domain either way. */
    EfSsdbn *m = ef_ssdbn_new(4, 2, 2, 2, 3, 0, 0);
    for (int s = 0; s < 4; s++) {
        if (s < 3) assert_int_equal(ef_ssdbn_set_self_loop(m, s, 0.8), 0);
        for (int k = 0; k < 2; k++)
            for (int j = 0; j < 2; j++) {
                double mu[3], var[3] = {1, 1, 1};
                for (int d = 0; d < 3; d++) mu[d] = 60.0 * s + (j ? 2.0 : -2.0);
                assert_int_equal(ef_ssdbn_set_gaussian(m, k, s, j, mu, var), 0);
            }
    }
    enum { NS = 40, TMAX = 60 };
    static double xe[NS][TMAX * 2], xv[NS][TMAX * 3];
    EfSsdbnSeq hs[NS];
    for (int i = 0; i < NS; i++) {
        int T = 20 + (int)(urand() * 40), state = 0;
        for (int t = 0; t < T; t++) {
            if (state < 3 && urand() < 0.12) state++;
            int shown = urand() < 0.08 && state > 0 ? (int)(urand() * state) : state; /* a fall back */
            for (int d = 0; d < 2; d++) xe[i][t * 2 + d] = 60.0 * shown + nrand();
            for (int d = 0; d < 3; d++) xv[i][t * 3 + d] = 60.0 * shown + nrand();
        }
        hs[i] = (EfSsdbnSeq){xe[i], xv[i], T};
    }
    EfSsdbnAcc *ref = ef_ssdbn_acc_new(m);
    ef_ssdbn_fb_log_domain = 1;
    assert_int_equal(ef_ssdbn_acc_add_seqs(ref, hs, NS, 1), 0);
    ef_ssdbn_fb_log_domain = 0;
    const long b0 = ef_estep_bounded, f0 = ef_ssdbn_fb_fallbacks;
    EfSsdbnAcc *a = ef_ssdbn_acc_new(m);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a, hs, NS, 1), 0);
    fprintf(stderr, "hard data: %d sequences, %ld with bounds carried, %ld handed over\n", ref->seqs,
            ef_estep_bounded - b0, ef_ssdbn_fb_fallbacks - f0);
    assert_true(ef_estep_bounded > b0);
    assert_true(ref->seqs > NS / 2);
    acc_close(a, ref, "hard data");
    ef_ssdbn_acc_free(a);
    ef_ssdbn_acc_free(ref);
    ef_ssdbn_free(m);
}

/* The scaled forward-backward (trainer/infer.c fb_scaled, the default path of
 * ef_ssdbn_forward_backward_ll) against the log-domain pass (fb_core, forced by
 * ef_ssdbn_fb_log_domain): chain and bidirectional, with and without the end constraint,
 * 1..300 frames. Mild emissions: the scaled path is taken and agrees (gamma to 1e-12, log p to
 * 1e-13 relative). Emissions thousands of nats apart, with the data leaving a state and
 * coming back to it (a scaled pass underflows there: a frame no surviving state explains): the
 * guards (scale 0, backward overflow, the error bounds) hand over to the log domain, whose
 * result is then returned exactly. Without the handover these trials return -inf or NaN. */
#include "trainer/ssdbn_internal.h"
static void test_scaled_forward_backward_matches_log_domain(void **state)
{
    (void)state;
    int taken = 0, handed = 0;
    for (int trial = 0; trial < 120; trial++) {
        const int S = 1 + trial % 6, T = trial % 5 == 0 ? 1 + trial % 7 : 20 + (trial * 37) % 281;
        const int bidir = (trial / 6) % 2, end_last = (trial / 12) % 2, extreme = (trial / 24) % 2;
        EfSsdbn *m = ef_ssdbn_new(S, 1, 1, 1, 1, 0, 0);
        assert_non_null(m);
        for (int j = 0; j < S - 1; j++) assert_int_equal(ef_ssdbn_set_self_loop(m, j, 0.5 + 0.45 * urand()), 0);
        if (bidir) assert_int_equal(ef_ssdbn_make_bidirectional(m), 0);
        ef_ssdbn_set_end_last(m, end_last && !bidir);
        if (ef_ssdbn_end_last(m) && T < S) {
            ef_ssdbn_free(m);
            continue;
        }
        double *ll = malloc(sizeof(double) * T * S), *g0 = malloc(sizeof(double) * T * S), *g1 = malloc(sizeof(double) * T * S);
        for (int t = 0; t < T; t++) {
            /* extreme: the data sits in one state for a stretch, then another, far apart */
            const int here = (t / 15) % S;
            for (int j = 0; j < S; j++)
                ll[t * S + j] = extreme ? -3000.0 * abs(j - here) - 50 * urand() : -5.0 * urand() - 2.0 * abs(j - here);
        }
        double lp0, lp1;
        ef_ssdbn_fb_log_domain = 1;
        const int r0 = ef_ssdbn_forward_backward_ll(m, ll, T, g0, &lp0);
        ef_ssdbn_fb_log_domain = 0;
        const long before = ef_ssdbn_fb_fallbacks;
        const int r1 = ef_ssdbn_forward_backward_ll(m, ll, T, g1, &lp1);
        const int fell = ef_ssdbn_fb_fallbacks != before;
        assert_int_equal(r0, r1);
        if (r0 == 0) {
            if (!(fabs(lp1 - lp0) <= 1e-13 * fabs(lp0)))
                fail_msg("trial %d (S %d T %d bidir %d end %d extreme %d): log p %.17g vs %.17g", trial, S, T, bidir,
                         ef_ssdbn_end_last(m), extreme, lp1, lp0);
            for (int i = 0; i < T * S; i++)
                if (!(fabs(g1[i] - g0[i]) <= 1e-12)) fail_msg("trial %d: gamma[%d] %.17g vs %.17g", trial, i, g1[i], g0[i]);
            double lq;
            assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, T, NULL, &lq), 0); /* forward only */
            assert_true(fabs(lq - lp0) <= 1e-13 * fabs(lp0));
            if (fell) {
                handed++;
                assert_true(lp1 == lp0); /* the log domain's own result */
            } else {
                taken++;
            }
            if (!extreme && T > 10) assert_false(fell);
        }
        free(ll);
        free(g0);
        free(g1);
        ef_ssdbn_free(m);
    }
    fprintf(stderr, "scaled forward-backward: taken %d times, handed to the log domain %d times\n", taken, handed);
    assert_true(taken > 40);
    assert_true(handed > 5);
}

/* A frame log emission that is not finite is treated the same by the scaled and the
 * log-domain forward-backward: -inf is probability 0 (both succeed and agree, the state's
 * posterior there is 0; a frame no state explains is a zero likelihood in both), NaN or +inf
 * is refused with EF_ERR_NUMERIC by both, wherever it sits (the scaled pass used to take a NaN
 * beside a finite maximum as probability 0 while the log domain failed on it). */
static void test_forward_backward_nonfinite_emissions(void **state)
{
    (void)state;
    enum { S = 3, T = 12 };
    EfSsdbn *m = ef_ssdbn_new(S, 1, 1, 1, 1, 0, 0);
    assert_non_null(m);
    for (int j = 0; j < S - 1; j++) assert_int_equal(ef_ssdbn_set_self_loop(m, j, 0.7), 0);
    for (int end_last = 0; end_last < 2; end_last++) {
        ef_ssdbn_set_end_last(m, end_last);
        static const double bad[] = {NAN, INFINITY, -INFINITY};
        for (int b = 0; b < 3; b++)
            for (int at = 0; at < T * S; at += 5) { /* every state, early and late frames */
                double ll[T * S], g0[T * S], g1[T * S], lp0 = 0, lp1 = 0;
                for (int i = 0; i < T * S; i++) ll[i] = -1.0 - 0.3 * ((i * 7) % 5);
                ll[at] = bad[b];
                ef_ssdbn_fb_log_domain = 1;
                const int r0 = ef_ssdbn_forward_backward_ll(m, ll, T, g0, &lp0);
                ef_ssdbn_fb_log_domain = 0;
                const int r1 = ef_ssdbn_forward_backward_ll(m, ll, T, g1, &lp1);
                if (r0 != r1) fail_msg("emission %g at %d (end %d): log domain %d, scaled %d", bad[b], at, end_last, r0, r1);
                if (b < 2) {
                    assert_int_equal(r0, EF_ERR_NUMERIC);
                    assert_non_null(strstr(ef_error_message(), b == 0 ? "NaN" : "+inf"));
                    continue;
                }
                if (r0 != 0) { /* -inf where every path must pass (state 0 at frame 0): zero likelihood */
                    assert_int_equal(r0, EF_ERR_RANGE);
                    continue;
                }
                assert_true(fabs(lp1 - lp0) <= 1e-12 * fabs(lp0));
                for (int i = 0; i < T * S; i++) assert_true(fabs(g1[i] - g0[i]) <= 1e-12);
                assert_true(g0[at] == 0.0 && g1[at] == 0.0);
            }
    }
    /* a frame that no state explains (every emission -inf): zero likelihood in both */
    double ll[T * S], g[T * S], lp;
    for (int i = 0; i < T * S; i++) ll[i] = i / S == 4 ? -INFINITY : -1.0;
    for (int dom = 0; dom < 2; dom++) {
        ef_ssdbn_fb_log_domain = dom;
        assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, T, g, &lp), EF_ERR_RANGE);
    }
    ef_ssdbn_fb_log_domain = 0;
    ef_ssdbn_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_forward_equals_enumeration),
        cmocka_unit_test(test_forward_backward_nonfinite_emissions),
        cmocka_unit_test(test_stream_loglik_and_short_sequence),
        cmocka_unit_test(test_no_underflow_on_long_sequences),
        cmocka_unit_test(test_model_file_round_trip),
        cmocka_unit_test(test_malformed_model_files_rejected),
        cmocka_unit_test(test_deltas_windows),
        cmocka_unit_test(test_em_is_monotone),
        cmocka_unit_test(test_training_recovers_known_models),
        cmocka_unit_test(test_mstep_equals_enumeration),
        cmocka_unit_test(test_accumulate_merge_equals_single_run),
        cmocka_unit_test(test_bad_training_data),
        cmocka_unit_test(test_threads_give_the_same_statistics),
        cmocka_unit_test(test_full_covariance_eigenvalue_floor),
        cmocka_unit_test(test_training_with_deltas),
        cmocka_unit_test(test_cli_train_score_confusion),
        cmocka_unit_test(test_cli_accumulate_merge_equals_one_iteration),
        cmocka_unit_test(test_cli_bad_input),
        cmocka_unit_test(test_bidirectional_chain), /* last: its random draws move no other test's */
        cmocka_unit_test(test_scaled_forward_backward_matches_log_domain),
        cmocka_unit_test(test_estep_kernels_match_general_path),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
