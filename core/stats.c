#include "core/stats.h"

#include <math.h>
#include <stddef.h>
#include <stdlib.h>

double ef_stats_rmse(const double *x, int sx, const double *y, int sy, int n)
{
    if (n < 1) return 0;
    double s = 0;
    for (int i = 0; i < n; i++) {
        const double d = x[(size_t)i * sx] - y[(size_t)i * sy];
        s += d * d;
    }
    return sqrt(s / n);
}

double ef_stats_pearson(const double *x, int sx, const double *y, int sy, int n)
{
    if (n < 2) return NAN;
    double mx = 0, my = 0;
    for (int i = 0; i < n; i++) {
        mx += x[(size_t)i * sx];
        my += y[(size_t)i * sy];
    }
    mx /= n;
    my /= n;
    double sxy = 0, sxx = 0, syy = 0;
    for (int i = 0; i < n; i++) {
        const double a = x[(size_t)i * sx] - mx, b = y[(size_t)i * sy] - my;
        sxy += a * b;
        sxx += a * a;
        syy += b * b;
    }
    if (!(sxx > 1e-300) || !(syy > 1e-300)) return NAN;
    return sxy / sqrt(sxx * syy);
}

double ef_stats_smoothness(const double *x, int sx, int n)
{
    if (n < 3) return NAN;
    double s = 0;
    for (int t = 1; t < n - 1; t++) {
        const double d = x[(size_t)(t + 1) * sx] - 2 * x[(size_t)t * sx] + x[(size_t)(t - 1) * sx];
        s += d * d;
    }
    return s / (n - 2);
}

int ef_stats_cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double ef_stats_median(double *v, int n)
{
    if (n < 1) return NAN;
    qsort(v, (size_t)n, sizeof *v, ef_stats_cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int ef_stats_cmp_ranked(const void *a, const void *b)
{
    const EfStatsRanked *x = a, *y = b;
    if (x->v < y->v) return -1;
    if (x->v > y->v) return 1;
    return (x->i > y->i) - (x->i < y->i);
}
