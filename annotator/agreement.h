/* emofap annotator: inter-rater agreement statistics (a pure kernel: plain arrays, no I/O).
 *
 * Pearson correlation, Lin's concordance correlation coefficient (CCC, population moments as
 * in Lin 1989) and ICC(A,1) (McGraw & Wong 1996: two-way model, absolute agreement, single
 * rater; = Shrout & Fleiss ICC(2,1)). Undefined values (zero variance, fewer than 2 samples)
 * are returned as NAN. */
#ifndef EF_ANNOTATOR_AGREEMENT_H
#define EF_ANNOTATOR_AGREEMENT_H

#ifdef __cplusplus
extern "C" {
#endif

/* Pearson correlation: ef_stats_pearson (core/stats.h), one implementation for every module. */
/* Lin's CCC = 2 s_xy / (s_x^2 + s_y^2 + (mean_x - mean_y)^2), moments with 1/n.
 * NAN if n < 1 or the denominator is 0 (both constant and equal). */
double ef_agree_ccc(const double *x, const double *y, int n);
/* ICC(A,1) of an n x k matrix (row-major: data[i*k + j] = rater j on target i), n >= 2,
 * k >= 2: (MSR - MSE) / (MSR + (k-1) MSE + k/n (MSC - MSE)). NAN if undefined. */
double ef_agree_icc_a1(const double *data, int n, int k);

/* Agreement of k raters on one axis: the mean over rater pairs of Pearson and CCC, and the
 * ICC(A,1) over all k. series[j] is rater j's n values (aligned on the same samples). */
typedef struct {
    double pearson, ccc, icc;
    int n, k;
} EfAgreeStats;
/* Fills *out. tmp is caller scratch of n*k doubles (NULL: allocated internally). Returns 0
 * or EF_ERR_RANGE (k < 2, n < 2) / EF_ERR_NOMEM. */
int ef_agree_stats(const double *const *series, int n, int k, double *tmp, EfAgreeStats *out);

#ifdef __cplusplus
}
#endif
#endif
