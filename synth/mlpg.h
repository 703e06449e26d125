/* emofap synth: maximum-likelihood parameter generation (MLPG, Tokuda et al. 2000).
 *
 * Given, for every frame t, a Gaussian over the augmented observation o_t = W_t c (the
 * static vector c_t and its delta windows), MLPG finds the static trajectory c (T x D) that
 * maximises sum_t log N(W_t c; mu_t, P_t^-1), i.e. solves the normal equations
 *
 *     (W^T P W) c = W^T P mu
 *
 * With diagonal precisions every static dimension d is its own banded system of order T and
 * half-bandwidth 2*L (L the largest window half-width), solved by banded Cholesky
 * (core/linalg.h ef_linalg_band_spd_solve, LAPACKE dpbsv) in O(T L^2).
 *
 * Windows: window k maps c to its k-th block of o_t by  o_t[k*D + d] = sum_tau coef[k][tau+L_k]
 * * c_{clamp(t+tau)}[d], tau = -L_k..L_k, where clamp() replicates the first and last frames
 * (the same edge rule the trainer's ef_ssdbn_append_deltas uses). Window 0 is the static
 * window {1}. */
#ifndef EF_SYNTH_MLPG_H
#define EF_SYNTH_MLPG_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define EF_MLPG_MAX_WIN 3
#define EF_MLPG_MAX_HALF 4

typedef struct {
    int n_win;                                        /* 1..EF_MLPG_MAX_WIN, window 0 static */
    int half[EF_MLPG_MAX_WIN];                        /* half-width L_k (0..EF_MLPG_MAX_HALF) */
    double coef[EF_MLPG_MAX_WIN][2 * EF_MLPG_MAX_HALF + 1]; /* coef[k][tau + L_k] */
} EfMlpgWindows;

/* The standard windows: static {1}, delta {-1/2, 0, 1/2}, delta-delta {1, -2, 1}, with
 * n_win windows (1, 2 or 3). */
void ef_synth_mlpg_default_windows(EfMlpgWindows *w, int n_win);

/* Solves MLPG with diagonal precisions.
 *   T, D      frames and static dimensions
 *   w         the windows (n_win blocks of D in every augmented frame)
 *   prec      T x (n_win*D): the diagonal precision of each augmented component (>= 0)
 *   prec_mean T x (n_win*D): precision times mean, component-wise
 *   c         T x D output (caller-owned; its contents are unspecified after an error)
 * Returns 0, EF_ERR_RANGE for bad sizes/windows, EF_ERR_NUMERIC if a system is not positive
 * definite (e.g. a static dimension with zero precision everywhere), EF_ERR_NOMEM. */
int ef_synth_mlpg_diag(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c);

/* ef_synth_mlpg_diag with caller-owned scratch memory of ef_synth_mlpg_diag_scratch(T, D, w)
 * doubles (0 for invalid sizes), for repeated solves without allocation. */
size_t ef_synth_mlpg_diag_scratch(int T, int D, const EfMlpgWindows *w);
int ef_synth_mlpg_diag_ws(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c,
                          double *scratch);

/* The same with a full precision matrix per frame: prec is T x od x od (od = n_win*D,
 * symmetric; component order [window k][dim d] = k*D + d), prec_mean T x od. The system is
 * banded with half-bandwidth (2L+1)*D - 1 over the T*D unknowns (frame-major), solved by
 * banded Cholesky in O(T D^3 L^2). Same returns as ef_synth_mlpg_diag. */
int ef_synth_mlpg_full(int T, int D, const EfMlpgWindows *w, const double *prec, const double *prec_mean, double *c);

/* The augmented vectors o = W c of a static trajectory (the forward map of MLPG):
 * c T x D, o T x (n_win*D), caller-owned. With the default 3 windows this equals the
 * trainer's ef_ssdbn_append_deltas. */
void ef_synth_mlpg_apply_windows(int T, int D, const EfMlpgWindows *w, const double *c, double *o);

#ifdef __cplusplus
}
#endif
#endif
