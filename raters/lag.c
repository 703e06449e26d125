/* emofap raters: reaction lag (raters.h): the dependence of a shifted trace on a reference,
 * by Pearson correlation or mutual information, and the lags of a set of raters. */
#include "raters/raters.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/stats.h"

#define LAG_MI_BINS 8    /* bins per variable for the lag's mutual information */
#define LAG_MAX_ROUNDS 8 /* coordinate-ascent rounds of the relative lags */

/* q[i] = the equal-frequency bin (0..bins-1) of x[i] among the finite values of x (by rank;
 * equal values share the bin of the first of them), -1 where x[i] is not finite. */
static int quantise(const double *x, int n, int bins, int *q)
{
    EfStatsRanked *r = ef_malloc_array((size_t)(n > 0 ? n : 1), sizeof *r);
    if (!r) return EF_ERR_NOMEM;
    int m = 0;
    for (int i = 0; i < n; i++) {
        q[i] = -1;
        if (isfinite(x[i])) r[m++] = (EfStatsRanked){x[i], i};
    }
    qsort(r, (size_t)m, sizeof *r, ef_stats_cmp_ranked);
    int bin = 0;
    for (int j = 0; j < m; j++) {
        if (j == 0 || r[j].v != r[j - 1].v) bin = (int)((long)j * bins / m);
        q[r[j].i] = bin;
    }
    free(r);
    return 0;
}

/* MI (nats) of the pairs (qx[i + s], qy[i]) with both >= 0, for i in [lo, hi). */
static double mi_of_bins(const int *qx, const int *qy, int lo, int hi, int s, int bins, int min_pairs)
{
    int joint[64 * 64];
    int mx[64], my[64];
    memset(joint, 0, sizeof(int) * (size_t)bins * bins);
    memset(mx, 0, sizeof(int) * (size_t)bins);
    memset(my, 0, sizeof(int) * (size_t)bins);
    int cnt = 0;
    for (int i = lo; i < hi; i++) {
        const int a = qx[i + s], b = qy[i];
        if (a < 0 || b < 0) continue;
        joint[a * bins + b]++;
        mx[a]++;
        my[b]++;
        cnt++;
    }
    if (cnt < min_pairs || cnt < 2) return NAN;
    double mi = 0;
    for (int a = 0; a < bins; a++)
        for (int b = 0; b < bins; b++) {
            const int c = joint[a * bins + b];
            if (c) mi += (double)c / cnt * log((double)c * cnt / ((double)mx[a] * my[b]));
        }
    return mi;
}

double ef_raters_mutual_info(const double *x, const double *y, int n, int bins)
{
    if (bins < 2 || bins > 64 || n < 1) return NAN;
    double *bx = ef_malloc_array((size_t)n, sizeof *bx), *by = ef_malloc_array((size_t)n, sizeof *by);
    int *qx = ef_malloc_array((size_t)n, sizeof *qx), *qy = ef_malloc_array((size_t)n, sizeof *qy);
    double mi = NAN;
    if (!bx || !by || !qx || !qy) goto done;
    /* only the pairs with both values finite are quantised */
    for (int i = 0; i < n; i++) {
        const int ok = isfinite(x[i]) && isfinite(y[i]);
        bx[i] = ok ? x[i] : NAN;
        by[i] = ok ? y[i] : NAN;
    }
    if (quantise(bx, n, bins, qx) || quantise(by, n, bins, qy)) goto done;
    mi = mi_of_bins(qx, qy, 0, n, 0, bins, 2 * bins);
done:
    free(bx);
    free(by);
    free(qx);
    free(qy);
    return mi;
}

/* The mean of the finite values of x (0 if none): the series are centred on it before the
 * one-pass sums, which then lose nothing to cancellation. */
static double finite_mean(const double *x, int n)
{
    double s = 0;
    int m = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(x[i])) {
            s += x[i];
            m++;
        }
    return m ? s / m : 0.0;
}

static void pearson_curve(const double *x, const double *ref, int n, int smin, int smax, int min_overlap,
                          double *score)
{
    const double cx = finite_mean(x, n), cr = finite_mean(ref, n);
    for (int s = smin; s <= smax; s++) {
        const int lo = s < 0 ? -s : 0, hi = s > 0 ? n - s : n;
        double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        int m = 0;
        for (int t = lo; t < hi; t++) {
            const double a = x[t + s], b = ref[t];
            if (!isfinite(a) || !isfinite(b)) continue;
            const double u = a - cx, v = b - cr;
            sx += u;
            sy += v;
            sxx += u * u;
            syy += v * v;
            sxy += u * v;
            m++;
        }
        double r = NAN;
        if (m >= min_overlap && m >= 2) {
            const double vx = sxx - sx * sx / m, vy = syy - sy * sy / m;
            if (vx > 1e-300 && vy > 1e-300) r = (sxy - sx * sy / m) / sqrt(vx * vy);
        }
        score[s - smin] = r;
    }
}

int ef_raters_lag_curve(const double *x, const double *ref, int n, int smin, int smax, int min_overlap,
                        EfRatersMeasure m, double *score)
{
    if (n < 1 || smin > smax || smax >= n || -smin >= n)
        return ef_error_set(EF_ERR_RANGE, "lag curve: shifts %d..%d outside a series of %d samples", smin, smax, n);
    if (m == EF_RATERS_MEASURE_PEARSON) {
        pearson_curve(x, ref, n, smin, smax, min_overlap, score);
        return 0;
    }
    int *qx = ef_malloc_array((size_t)n, sizeof *qx), *qr = ef_malloc_array((size_t)n, sizeof *qr);
    int rc = 0;
    if (!qx || !qr) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    if ((rc = quantise(x, n, LAG_MI_BINS, qx)) != 0 || (rc = quantise(ref, n, LAG_MI_BINS, qr)) != 0) goto done;
    for (int s = smin; s <= smax; s++) {
        const int lo = s < 0 ? -s : 0, hi = s > 0 ? n - s : n;
        score[s - smin] = mi_of_bins(qx, qr, lo, hi, s, LAG_MI_BINS, min_overlap > 2 * LAG_MI_BINS ? min_overlap : 2 * LAG_MI_BINS);
    }
done:
    free(qx);
    free(qr);
    return rc;
}

/* The best shift of a curve over smin..smax: the largest finite score, ties to the smallest
 * |s|. *best gets the score (NAN if none is finite). */
static int argmax_shift(const double *score, int smin, int smax, double *best)
{
    int bs = 0;
    double b = NAN;
    for (int s = smin; s <= smax; s++) {
        const double v = score[s - smin];
        if (!isfinite(v)) continue;
        if (isnan(b) || v > b || (v == b && abs(s) < abs(bs))) {
            b = v;
            bs = s;
        }
    }
    *best = b;
    return bs;
}

/* The peak at integer shift s refined to a fraction of a sample: the vertex of the parabola
 * through the scores at s - 1, s, s + 1 (s itself when a neighbour is missing or the three do
 * not make a peak). */
static double refine_peak(const double *score, int smin, int smax, int s)
{
    if (s <= smin || s >= smax) return s;
    const double a = score[s - 1 - smin], b = score[s - smin], c = score[s + 1 - smin];
    if (!isfinite(a) || !isfinite(c)) return s;
    const double den = a - 2 * b + c;
    if (!(den < 0)) return s;
    double d = 0.5 * (a - c) / den;
    if (d > 0.5) d = 0.5;
    if (d < -0.5) d = -0.5;
    return s + d;
}

/* Lags against the face. */
static int lags_face(const double *const *e, const double *const *a, int k, int n, const double *face, int smax,
                     int min_overlap, EfRatersMeasure m, double *lag, double *score, double *r, double *curve)
{
    for (int j = 0; j < k; j++) {
        for (int t = 0; t < n; t++) {
            const double x = e[j][t], y = a && a[j] ? a[j][t] : 0.0;
            r[t] = sqrt(x * x + y * y);
        }
        int rc = ef_raters_lag_curve(r, face, n, 0, smax, min_overlap, m, curve);
        if (rc) return rc;
        double b;
        const int s = argmax_shift(curve, 0, smax, &b);
        lag[j] = b > 0 ? refine_peak(curve, 0, smax, s) : 0.0;
        if (lag[j] < 0) lag[j] = 0;
        if (score) score[j] = b > 0 ? b : NAN;
    }
    return 0;
}

/* ref[t] = the w-weighted mean of the finite x_i[t + lag_i] over the raters i != j (NAN if
 * none). */
static void others_mean(const double *const *x, int k, int n, int j, const int *lag, const double *w, double *ref)
{
    for (int t = 0; t < n; t++) {
        double s = 0, c = 0;
        for (int i = 0; i < k; i++) {
            if (i == j) continue;
            const int u = t + lag[i];
            if (u < 0 || u >= n || !isfinite(x[i][u])) continue;
            s += w[i] * x[i][u];
            c += w[i];
        }
        ref[t] = c > 0 ? s / c : NAN;
    }
}

/* The score curve of rater j against the others' mean (the other raters at their lags ilag),
 * both axes' curves averaged (one where the other is undefined), into curve. */
static int curve_vs_others(const double *const *e, const double *const *a, int k, int n, int j, const int *ilag,
                           const double *w, int smax, int min_overlap, EfRatersMeasure m, double *ref, double *curve,
                           double *curve2)
{
    others_mean(e, k, n, j, ilag, w, ref);
    int rc = ef_raters_lag_curve(e[j], ref, n, -smax, smax, min_overlap, m, curve);
    if (rc || !a || !a[j]) return rc;
    others_mean(a, k, n, j, ilag, w, ref);
    if ((rc = ef_raters_lag_curve(a[j], ref, n, -smax, smax, min_overlap, m, curve2)) != 0) return rc;
    for (int s = 0; s < 2 * smax + 1; s++) {
        const double u = curve[s], v = curve2[s];
        curve[s] = isfinite(u) && isfinite(v) ? 0.5 * (u + v) : isfinite(u) ? u : v;
    }
    return 0;
}

/* Relative lags: coordinate ascent against the other raters' mean (whole samples), each
 * rater in that mean weighted by its best score in the previous round (equal at first; EWE's
 * rule: a rater who follows the others little counts little), then each rater's peak refined
 * against the final reference, the earliest rater set to 0. */
static int lags_raters(const double *const *e, const double *const *a, int k, int n, int smax, int min_overlap,
                       EfRatersMeasure m, double *lag, double *score, double *ref, double *curve, double *curve2)
{
    int ilag[256], rc = 0;
    double w[256], wn[256];
    for (int j = 0; j < k; j++) {
        ilag[j] = 0;
        w[j] = 1;
    }
    for (int round = 0; round < LAG_MAX_ROUNDS; round++) {
        int changed = 0;
        for (int j = 0; j < k; j++) {
            if ((rc = curve_vs_others(e, a, k, n, j, ilag, w, smax, min_overlap, m, ref, curve, curve2)) != 0) return rc;
            double b;
            int s = argmax_shift(curve, -smax, smax, &b);
            if (!(b > 0)) s = 0;
            wn[j] = b > 0 ? b : 0;
            if (s != ilag[j]) {
                ilag[j] = s;
                changed = 1;
            }
        }
        double sw = 0;
        for (int j = 0; j < k; j++) sw += wn[j];
        for (int j = 0; j < k && sw > 0; j++) {
            changed |= fabs(wn[j] - w[j]) > 1e-3 * sw;
            w[j] = wn[j];
        }
        if (!changed) break;
    }
    /* each rater's fraction d_j against the others at their whole lags; the fractions f that
     * give those differences (d_j = f_j - mean of the others' f, sum f = 0) are
     * f = (k-1)/k (d - mean d): refining every rater by its own d would count a difference
     * twice (two raters 0.5 apart would end 1.0 apart) */
    double dsum = 0;
    for (int j = 0; j < k; j++) {
        if ((rc = curve_vs_others(e, a, k, n, j, ilag, w, smax, min_overlap, m, ref, curve, curve2)) != 0) return rc;
        double b;
        const int s = argmax_shift(curve, -smax, smax, &b);
        lag[j] = b > 0 && s == ilag[j] ? refine_peak(curve, -smax, smax, s) - s : 0.0;
        dsum += lag[j];
        if (score) score[j] = b > 0 ? b : NAN;
    }
    for (int j = 0; j < k; j++) lag[j] = ilag[j] + (k - 1.0) / k * (lag[j] - dsum / k);
    double lo = lag[0];
    for (int j = 1; j < k; j++)
        if (lag[j] < lo) lo = lag[j];
    for (int j = 0; j < k; j++) lag[j] -= lo;
    return 0;
}

int ef_raters_lags(const double *const *e, const double *const *a, int k, int n, const double *face, int smax,
                   int min_overlap, EfRatersMeasure m, double *lag, double *score)
{
    if (k < 1 || k > 256 || n < 1 || smax < 0 || smax >= n)
        return ef_error_set(EF_ERR_RANGE, "lags: %d raters, %d samples, search up to %d samples", k, n, smax);
    if (!face && k < 2) return ef_error_set(EF_ERR_RANGE, "lags: without the face, a lag needs 2 or more raters");
    int rc = 0;
    double *r = ef_malloc_array((size_t)n, sizeof *r);
    double *curve = ef_malloc_array((size_t)(2 * smax + 1), sizeof *curve);
    double *curve2 = ef_malloc_array((size_t)(2 * smax + 1), sizeof *curve2);
    if (!r || !curve || !curve2) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    if (face) rc = lags_face(e, a, k, n, face, smax, min_overlap, m, lag, score, r, curve);
    else rc = lags_raters(e, a, k, n, smax, min_overlap, m, lag, score, r, curve, curve2);
done:
    free(r);
    free(curve);
    free(curve2);
    return rc;
}
