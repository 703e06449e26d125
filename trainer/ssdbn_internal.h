/* Private to trainer/: the SS_DBN model layout and shared helpers. Not a public header. */
#ifndef EF_TRAINER_SSDBN_INTERNAL_H
#define EF_TRAINER_SSDBN_INTERNAL_H

#include <stdio.h>

#include "core/textio.h"
#include "trainer/ssdbn.h"

#define EF_SSDBN_WEIGHT_FLOOR 1e-5   /* mixture weights are floored here and renormalised */
#define EF_SSDBN_LOOP_MIN 1e-6       /* self-loops are kept in [LOOP_MIN, 1 - LOOP_MIN] */
#define EF_SSDBN_ABS_VAR_FLOOR 1e-6  /* absolute variance floor (constant features) */

struct EfSsdbn {
    int S;
    int M[2], D[2], full[2];
    double w[2];
    double *aii;        /* S */
    double *logw[2];    /* S*M */
    double *mean[2];    /* S*M*D */
    double *cov[2];     /* S*M*C, C = D or D*D */
    double *prec[2];
    double *chol[2];
    double *linv[2];    /* diag: 1/sd; full: L^{-1} (lower) */
    double *lnorm[2];   /* S*M */
    double *floor[2];   /* D */
    int end_last, deltas;
    char emotion[32];
};

/* Copies every parameter of src into dst (same structure). */
void ef_ssdbn_copy_params(EfSsdbn *dst, const EfSsdbn *src);
/* Model text to a stream / from lines (used by the accumulator file too). */
int ef_ssdbn_print(const EfSsdbn *m, FILE *fp);
int ef_ssdbn_parse_lines(EfLines *r, const char *path, EfSsdbn **out);
int ef_ssdbn_parse_num(const char *s, double *out);

/* One stream's emissions: state_ll (T*S, unweighted), mix_ll (T*S*M incl. log weights, or
 * NULL), resp (T*S*M within-state mixture responsibilities, or NULL). */
void ef_ssdbn_stream_eval(const EfSsdbn *m, int k, const double *x, int T, double *state_ll, double *mix_ll,
                          double *resp);
/* Log forward/backward into alpha, beta (T*S each; beta may be NULL). Returns 0 or EF_ERR_RANGE. */
int ef_ssdbn_fb_core(const EfSsdbn *m, const double *ll, int T, double *alpha, double *beta, double *logp);
/* State posteriors from log alpha/beta, normalised per frame (exact sum 1 even when rounding
 * over 1e5 frames moves alpha+beta-logp); lnorm[t] (may be NULL) = log sum_s alpha+beta,
 * log p(O) up to rounding. gamma may alias neither alpha nor beta. */
void ef_ssdbn_gamma(int S, int T, const double *alpha, const double *beta, double *gamma, double *lnorm);

#endif
