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

int ef_synth_mlpg_diag(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c)
{
    if (T < 1 || D < 1 || !w || w->n_win < 1 || w->n_win > EF_MLPG_MAX_WIN)
        return ef_error_set(EF_ERR_RANGE, "mlpg: bad sizes (T %d, D %d)", T, D);
    int maxl = 0;
    for (int k = 0; k < w->n_win; k++) {
        if (w->half[k] < 0 || w->half[k] > EF_MLPG_MAX_HALF)
            return ef_error_set(EF_ERR_RANGE, "mlpg: window %d half-width %d out of range", k, w->half[k]);
        if (w->half[k] > maxl) maxl = w->half[k];
    }
    const int kd = T > 1 ? (2 * maxl < T - 1 ? 2 * maxl : T - 1) : 0;
    const int od = w->n_win * D; /* augmented dimension */
    int rc = 0;
    double *ab = ef_malloc_array((size_t)(kd + 1) * T, sizeof *ab);
    double *rhs = ef_malloc_array((size_t)T, sizeof *rhs);
    /* indices and coefficients of one window row after clamping (duplicates merged) */
    int idx[2 * EF_MLPG_MAX_HALF + 1];
    double cf[2 * EF_MLPG_MAX_HALF + 1];
    if (!ab || !rhs) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (int d = 0; d < D; d++) {
        memset(ab, 0, (size_t)(kd + 1) * T * sizeof *ab);
        memset(rhs, 0, (size_t)T * sizeof *rhs);
        for (int t = 0; t < T; t++) {
            for (int k = 0; k < w->n_win; k++) {
                const double p = prec[(size_t)t * od + k * D + d];
                const double pm = prec_mean[(size_t)t * od + k * D + d];
                if (!(p >= 0) || !isfinite(p) || !isfinite(pm)) {
                    rc = ef_error_set(EF_ERR_NUMERIC, "mlpg: non-finite or negative precision at frame %d", t);
                    goto done;
                }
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
                for (int i = 0; i < n; i++) {
                    rhs[idx[i]] += cf[i] * pm;
                    for (int j = 0; j < n; j++) {
                        const int r = idx[i], q = idx[j];
                        if (r < q) continue; /* lower band: row r >= column q */
                        ab[(size_t)(r - q) * T + q] += p * cf[i] * cf[j];
                    }
                }
            }
        }
        rc = ef_linalg_band_spd_solve(T, kd, ab, 1, rhs);
        if (rc) {
            ef_error_prefix("mlpg: static dimension %d", d);
            goto done;
        }
        for (int t = 0; t < T; t++) c[(size_t)t * D + d] = rhs[t];
    }
done:
    free(ab);
    free(rhs);
    return rc;
}
