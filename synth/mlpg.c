#include "synth/mlpg.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/linalg.h"

void ef_synth_mlpg_default_windows(EfMlpgWindows *w, int n_win)
{
    memset(w, 0, sizeof *w);
    if (n_win < 1) n_win = 1;
    if (n_win > 3) n_win = 3;
    w->n_win = n_win;
    w->half[0] = 0;
    w->coef[0][0] = 1.0;
    if (n_win >= 2) {
        w->half[1] = 1;
        w->coef[1][0] = -0.5;
        w->coef[1][1] = 0.0;
        w->coef[1][2] = 0.5;
    }
    if (n_win >= 3) {
        w->half[2] = 1;
        w->coef[2][0] = 1.0;
        w->coef[2][1] = -2.0;
        w->coef[2][2] = 1.0;
    }
}

static int clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }
static int window_taps(const EfMlpgWindows *w, int k, int t, int T, int *idx, double *cf);

static int mlpg_check(int T, int D, const EfMlpgWindows *w, int *maxl_out)
{
    if (T < 1 || D < 1 || !w || w->n_win < 1 || w->n_win > EF_MLPG_MAX_WIN)
        return ef_error_set(EF_ERR_RANGE, "mlpg: bad sizes (T %d, D %d)", T, D);
    int maxl = 0;
    for (int k = 0; k < w->n_win; k++) {
        if (w->half[k] < 0 || w->half[k] > EF_MLPG_MAX_HALF)
            return ef_error_set(EF_ERR_RANGE, "mlpg: window %d half-width %d out of range", k, w->half[k]);
        if (w->half[k] > maxl) maxl = w->half[k];
    }
    *maxl_out = maxl;
    return 0;
}

static int diag_kd(int T, int maxl) { return T > 1 ? (2 * maxl < T - 1 ? 2 * maxl : T - 1) : 0; }

size_t ef_synth_mlpg_diag_scratch(int T, int D, const EfMlpgWindows *w)
{
    int maxl = 0; /* set by mlpg_check on success; -O3 cannot see that */
    if (mlpg_check(T, D, w, &maxl)) {
        ef_error_clear();
        return 0;
    }
    return (size_t)D * T * (diag_kd(T, maxl) + 2);
}

/* Solves the D independent SPD banded systems A_d x_d = b_d at once, the dimension innermost so
 * that every row operation is a vector loop over d: ab[(t * (kd + 1) + j) * D + d] = A_d(t, t - j)
 * for j = 0..kd (the lower band; j > t unused), b[t * D + d]; overwritten with the Cholesky
 * factor L and the solution. The banded Cholesky of LAPACK's dpbtrf, row by row. LAPACKE_dpbsv
 * did the same one dimension at a time: for bandwidth 2 its transposition, NaN checks and the
 * level-2 BLAS calls of every row (dsyr on 2 x 2) cost more than the solve (docs/synthesis.md,
 * "MLPG cost"). Returns 0 or EF_ERR_NUMERIC naming a non-positive pivot. */
static int band_solve_multi(int T, int kd, int D, double *restrict ab, double *restrict b)
{
    const int w = kd + 1;
    for (int t = 0; t < T; t++) {
        double *row = ab + (size_t)t * w * D; /* row[j * D + d] = L(t, t - j) */
        const int jt = kd < t ? kd : t;
        for (int j = jt; j >= 1; j--) { /* L(t, t-j) = (A(t, t-j) - sum_m>j L(t, t-m) L(t-j, t-m)) / L(t-j, t-j) */
            const double *up = ab + (size_t)(t - j) * w * D; /* row t - j: up[(m - j) * D + d] = L(t-j, t-m) */
            double *restrict x = row + (size_t)j * D;
            for (int m = j + 1; m <= jt; m++) {
                const double *restrict a = row + (size_t)m * D, *restrict c = up + (size_t)(m - j) * D;
                for (int d = 0; d < D; d++) x[d] -= a[d] * c[d];
            }
            for (int d = 0; d < D; d++) x[d] *= up[d]; /* the diagonal holds 1 / L(t-j, t-j) */
        }
        double *restrict dg = row;
        for (int j = 1; j <= jt; j++) {
            const double *restrict a = row + (size_t)j * D;
            for (int d = 0; d < D; d++) dg[d] -= a[d] * a[d];
        }
        int bad = 0;
        for (int d = 0; d < D; d++) bad |= !(dg[d] > 0 && dg[d] <= DBL_MAX);
        if (bad)
            for (int d = 0; d < D; d++)
                if (!(dg[d] > 0 && dg[d] <= DBL_MAX))
                    return ef_error_set(EF_ERR_NUMERIC,
                                        "mlpg: static dimension %d: the system is not positive definite (row %d)", d, t);
        for (int d = 0; d < D; d++) dg[d] = 1.0 / sqrt(dg[d]); /* kept inverted: the divisions become products */
    }
    for (int t = 0; t < T; t++) { /* L y = b */
        const double *row = ab + (size_t)t * w * D;
        double *restrict y = b + (size_t)t * D;
        const int jt = kd < t ? kd : t;
        for (int j = 1; j <= jt; j++) {
            const double *restrict a = row + (size_t)j * D, *restrict yp = b + (size_t)(t - j) * D;
            for (int d = 0; d < D; d++) y[d] -= a[d] * yp[d];
        }
        for (int d = 0; d < D; d++) y[d] *= row[d];
    }
    for (int t = T - 1; t >= 0; t--) { /* L^T x = y */
        double *restrict x = b + (size_t)t * D;
        const int jt = kd < T - 1 - t ? kd : T - 1 - t;
        for (int j = 1; j <= jt; j++) {
            /* a: L(t+j, t) */
            const double *restrict a = ab + ((size_t)(t + j) * w + j) * D, *restrict xn = b + (size_t)(t + j) * D;
            for (int d = 0; d < D; d++) x[d] -= a[d] * xn[d];
        }
        const double *dg = ab + (size_t)t * w * D;
        for (int d = 0; d < D; d++) x[d] *= dg[d];
    }
    return 0;
}

int ef_synth_mlpg_diag_ws(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c,
                          double *scratch)
{
    int maxl = 0, rc = mlpg_check(T, D, w, &maxl);
    if (rc) return rc;
    const int kd = diag_kd(T, maxl), bw = kd + 1;
    const int od = w->n_win * D; /* augmented dimension */
    double *ab = scratch;                          /* T rows of (kd+1) bands of D */
    double *rhs = scratch + (size_t)T * bw * D;    /* T x D right-hand sides */
    memset(scratch, 0, (size_t)T * (bw + 1) * D * sizeof *scratch);
    /* indices and coefficients of one window row after clamping (duplicates merged): they
     * depend on (t, k) only, so every static dimension is updated from one computation */
    int idx[2 * EF_MLPG_MAX_HALF + 1];
    double cf[2 * EF_MLPG_MAX_HALF + 1];
    for (int t = 0; t < T; t++) {
        for (int k = 0; k < w->n_win; k++) {
            const double *p = prec + (size_t)t * od + k * D;
            const double *pm = prec_mean + (size_t)t * od + k * D;
            int bad = 0; /* one test of the frame's values (a vector loop) */
            for (int d = 0; d < D; d++) bad |= !(p[d] >= 0 && p[d] <= DBL_MAX) | !(pm[d] >= -DBL_MAX && pm[d] <= DBL_MAX);
            if (bad) return ef_error_set(EF_ERR_NUMERIC, "mlpg: non-finite or negative precision at frame %d", t);
            const int n = window_taps(w, k, t, T, idx, cf);
            for (int a = 0; a < n; a++) {
                double *restrict r = rhs + (size_t)idx[a] * D;
                for (int d = 0; d < D; d++) r[d] += cf[a] * pm[d];
                for (int b = 0; b < n; b++) {
                    const int ro = idx[a], q = idx[b];
                    if (ro < q) continue; /* lower band: row ro >= column q */
                    double *restrict x = ab + ((size_t)ro * bw + (ro - q)) * D;
                    const double cc = cf[a] * cf[b];
                    for (int d = 0; d < D; d++) x[d] += p[d] * cc;
                }
            }
        }
    }
    if ((rc = band_solve_multi(T, kd, D, ab, rhs))) return rc;
    memcpy(c, rhs, (size_t)T * D * sizeof *c);
    return 0;
}

int ef_synth_mlpg_diag(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c)
{
    const size_t n = ef_synth_mlpg_diag_scratch(T, D, w);
    if (n == 0) {
        int maxl;
        return mlpg_check(T, D, w, &maxl);
    }
    double *scratch = ef_malloc_array(n, sizeof *scratch);
    if (!scratch) return EF_ERR_NOMEM;
    int rc = ef_synth_mlpg_diag_ws(T, D, w, prec, prec_mean, c, scratch);
    free(scratch);
    return rc;
}

/* The clamped, merged sample indices and coefficients of window k at frame t. */
static int window_taps(const EfMlpgWindows *w, int k, int t, int T, int *idx, double *cf)
{
    int n = 0;
    const int L = w->half[k];
    for (int tau = -L; tau <= L; tau++) {
        const double a = w->coef[k][tau + L];
        if (a == 0.0) continue;
        const int s = clampi(t + tau, 0, T - 1);
        int m = 0;
        while (m < n && idx[m] != s) m++;
        if (m == n) {
            idx[n] = s;
            cf[n] = 0.0;
            n++;
        }
        cf[m] += a;
    }
    return n;
}

void ef_synth_mlpg_apply_windows(int T, int D, const EfMlpgWindows *w, const double *c, double *o)
{
    const int od = w->n_win * D;
    int idx[2 * EF_MLPG_MAX_HALF + 1];
    double cf[2 * EF_MLPG_MAX_HALF + 1];
    for (int t = 0; t < T; t++)
        for (int k = 0; k < w->n_win; k++) {
            const int n = window_taps(w, k, t, T, idx, cf);
            for (int d = 0; d < D; d++) {
                double s = 0;
                for (int i = 0; i < n; i++) s += cf[i] * c[(size_t)idx[i] * D + d];
                o[(size_t)t * od + k * D + d] = s;
            }
        }
}

int ef_synth_mlpg_full(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c)
{
    int maxl = 0;
    const int crc = mlpg_check(T, D, w, &maxl);
    if (crc) return crc;
    const int n = T * D, od = w->n_win * D;
    int kd = (2 * maxl + 1) * D - 1;
    if (kd > n - 1) kd = n - 1;
    int rc = 0;
    double *ab = ef_calloc((size_t)(kd + 1) * n, sizeof *ab);
    double *rhs = ef_calloc((size_t)n, sizeof *rhs);
    int idx[EF_MLPG_MAX_WIN][2 * EF_MLPG_MAX_HALF + 1];
    double cf[EF_MLPG_MAX_WIN][2 * EF_MLPG_MAX_HALF + 1];
    int nt[EF_MLPG_MAX_WIN];
    if (!ab || !rhs) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (int t = 0; t < T; t++) {
        const double *P = prec + (size_t)t * od * od;
        const double *pm = prec_mean + (size_t)t * od;
        for (int i = 0; i < od * od; i++)
            if (!isfinite(P[i])) {
                rc = ef_error_set(EF_ERR_NUMERIC, "mlpg: non-finite precision at frame %d", t);
                goto done;
            }
        for (int k = 0; k < w->n_win; k++) nt[k] = window_taps(w, k, t, T, idx[k], cf[k]);
        for (int k1 = 0; k1 < w->n_win; k1++)
            for (int i1 = 0; i1 < nt[k1]; i1++) {
                const int s1 = idx[k1][i1];
                const double c1 = cf[k1][i1];
                for (int d1 = 0; d1 < D; d1++) rhs[s1 * D + d1] += c1 * pm[k1 * D + d1];
                for (int k2 = 0; k2 < w->n_win; k2++)
                    for (int i2 = 0; i2 < nt[k2]; i2++) {
                        const int s2 = idx[k2][i2];
                        const double cc = c1 * cf[k2][i2];
                        for (int d1 = 0; d1 < D; d1++) {
                            const int row = s1 * D + d1;
                            const double *prow = P + (size_t)(k1 * D + d1) * od + k2 * D;
                            for (int d2 = 0; d2 < D; d2++) {
                                const int col = s2 * D + d2;
                                if (row < col) continue;
                                ab[(size_t)(row - col) * n + col] += cc * prow[d2];
                            }
                        }
                    }
            }
    }
    rc = ef_linalg_band_spd_solve(n, kd, ab, 1, rhs);
    if (rc) {
        ef_error_prefix("mlpg (full covariance)");
        goto done;
    }
    memcpy(c, rhs, (size_t)n * sizeof *c);
done:
    free(ab);
    free(rhs);
    return rc;
}
