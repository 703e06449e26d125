#include "synth/mlpg.h"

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

int ef_synth_mlpg_diag_ws(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c,
                          double *scratch)
{
    int maxl = 0, rc = mlpg_check(T, D, w, &maxl);
    if (rc) return rc;
    const int kd = diag_kd(T, maxl);
    const int od = w->n_win * D; /* augmented dimension */
    const size_t bsz = (size_t)(kd + 1) * T;
    double *ab = scratch;                     /* D bands of (kd+1) x T */
    double *rhs = scratch + (size_t)D * bsz;  /* D right-hand sides of T */
    memset(scratch, 0, (size_t)D * (bsz + T) * sizeof *scratch);
    /* indices and coefficients of one window row after clamping (duplicates merged): they
     * depend on (t, k) only, so every static dimension is updated from one computation */
    int idx[2 * EF_MLPG_MAX_HALF + 1];
    double cf[2 * EF_MLPG_MAX_HALF + 1];
    for (int t = 0; t < T; t++) {
        for (int k = 0; k < w->n_win; k++) {
            const double *p = prec + (size_t)t * od + k * D;
            const double *pm = prec_mean + (size_t)t * od + k * D;
            for (int d = 0; d < D; d++)
                if (!(p[d] >= 0) || !isfinite(p[d]) || !isfinite(pm[d]))
                    return ef_error_set(EF_ERR_NUMERIC, "mlpg: non-finite or negative precision at frame %d", t);
            const int n = window_taps(w, k, t, T, idx, cf);
            for (int a = 0; a < n; a++) {
                for (int d = 0; d < D; d++) rhs[(size_t)d * T + idx[a]] += cf[a] * pm[d];
                for (int b = 0; b < n; b++) {
                    const int r = idx[a], q = idx[b];
                    if (r < q) continue; /* lower band: row r >= column q */
                    const size_t pos = (size_t)(r - q) * T + q;
                    const double cc = cf[a] * cf[b];
                    for (int d = 0; d < D; d++) ab[(size_t)d * bsz + pos] += p[d] * cc;
                }
            }
        }
    }
    for (int d = 0; d < D; d++) {
        rc = ef_linalg_band_spd_solve(T, kd, ab + (size_t)d * bsz, 1, rhs + (size_t)d * T);
        if (rc) return ef_error_prefix("mlpg: static dimension %d", d);
        for (int t = 0; t < T; t++) c[(size_t)t * D + d] = rhs[(size_t)d * T + t];
    }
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
    if (T < 1 || D < 1 || !w || w->n_win < 1 || w->n_win > EF_MLPG_MAX_WIN)
        return ef_error_set(EF_ERR_RANGE, "mlpg: bad sizes (T %d, D %d)", T, D);
    int maxl = 0;
    for (int k = 0; k < w->n_win; k++) {
        if (w->half[k] < 0 || w->half[k] > EF_MLPG_MAX_HALF)
            return ef_error_set(EF_ERR_RANGE, "mlpg: window %d half-width %d out of range", k, w->half[k]);
        if (w->half[k] > maxl) maxl = w->half[k];
    }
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
