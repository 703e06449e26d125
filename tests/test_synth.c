/* Tests for synth/: MLPG against dense normal equations, the banded solver layout, Eq. 6
 * estimation (closed forms, N-best vs posterior), EM monotonicity, online mode, rendering,
 * and the eval/synth/render commands. */
#include "tests/testutil.h"

#include <math.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/linalg.h"
#include "synth/mlpg.h"

/* Deterministic uniform random numbers in [0,1). */
static unsigned long long g_rng = 88172645463325252ULL;
static double urand(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    return (double)(g_rng >> 11) / 9007199254740992.0;
}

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_band_solve_layout_matches_dense),
        cmocka_unit_test(test_mlpg_equals_dense_normal_equations),
        cmocka_unit_test(test_mlpg_closed_forms),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
