/* emofap core: the small statistics kernels every module shares (one implementation each):
 * Pearson correlation, RMSE and smoothness of strided sequences, and the sort order of
 * doubles and of ranked values (qsort comparators). Plain arrays, no I/O.
 * x and y hold n values at stride sx / sy (>= 1): x[i*sx]. */
#ifndef EF_CORE_STATS_H
#define EF_CORE_STATS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Pearson correlation (two-pass, centred sums); NAN when n < 2 or either sequence is
 * constant (its centred sum of squares <= 1e-300). */
double ef_stats_pearson(const double *x, int sx, const double *y, int sy, int n);
/* Root mean squared difference; 0 for n < 1. */
double ef_stats_rmse(const double *x, int sx, const double *y, int sy, int n);
/* Mean squared second difference (x[t+1] - 2 x[t] + x[t-1])^2 over t = 1..n-2; NAN for n < 3. */
double ef_stats_smoothness(const double *x, int sx, int n);

/* qsort comparator of doubles, ascending (NANs compare equal to everything: leave them out
 * before sorting). */
int ef_stats_cmp_double(const void *a, const void *b);
/* A value and where it came from: sorted with ef_stats_cmp_ranked (ascending value, equal
 * values in index order), an array of them is the values' ranking, stable. */
typedef struct {
    double v;
    int i;
} EfStatsRanked;
int ef_stats_cmp_ranked(const void *a, const void *b);
/* The median of v[0..n-1], which it sorts in place (ascending): the middle value, the mean of
 * the two middle ones for an even n; NAN for n < 1. */
double ef_stats_median(double *v, int n);

#ifdef __cplusplus
}
#endif
#endif
