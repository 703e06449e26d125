/* emofap tracker: similarity alignment, GPA, PCA, BTSM posterior (see shapemodel_internal.h). */
#include "tracker/shapemodel_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/linalg.h"
#include "core/shape.h"

void ef_sim_apply(const EfSim *t, const double *src, int n, double *dst)
{
    for (int i = 0; i < n; i++) {
        double x = src[2 * i], y = src[2 * i + 1];
        dst[2 * i] = t->a * x - t->b * y + t->tx;
        dst[2 * i + 1] = t->b * x + t->a * y + t->ty;
    }
}

EfSim ef_sim_inverse(const EfSim *t)
{
    double s2 = t->a * t->a + t->b * t->b;
    EfSim r;
    r.a = t->a / s2;
    r.b = -t->b / s2;
    r.tx = -(r.a * t->tx - r.b * t->ty);
    r.ty = -(r.b * t->tx + r.a * t->ty);
    return r;
}

double ef_sim_scale(const EfSim *t) { return sqrt(t->a * t->a + t->b * t->b); }

int ef_sim_fit(const double *src, const double *dst, const double *w, int n, EfSim *t)
{
    double sw = 0, sx = 0, sy = 0, dx = 0, dy = 0;
    t->a = 1;
    t->b = 0;
    t->tx = t->ty = 0;
    for (int i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        sw += wi;
        sx += wi * src[2 * i];
        sy += wi * src[2 * i + 1];
        dx += wi * dst[2 * i];
        dy += wi * dst[2 * i + 1];
    }
    if (!(sw > 0)) return ef_error_set(EF_ERR_NUMERIC, "similarity fit: weights sum to %g", sw);
    sx /= sw;
    sy /= sw;
    dx /= sw;
    dy /= sw;
    double num_a = 0, num_b = 0, den = 0;
    for (int i = 0; i < n; i++) {
        double wi = w ? w[i] : 1.0;
        double px = src[2 * i] - sx, py = src[2 * i + 1] - sy;
        double qx = dst[2 * i] - dx, qy = dst[2 * i + 1] - dy;
        num_a += wi * (px * qx + py * qy);
        num_b += wi * (px * qy - py * qx);
        den += wi * (px * px + py * py);
    }
    if (!(den > 1e-300)) return ef_error_set(EF_ERR_NUMERIC, "similarity fit: degenerate source shape");
    t->a = num_a / den;
    t->b = num_b / den;
    t->tx = dx - (t->a * sx - t->b * sy);
    t->ty = dy - (t->b * sx + t->a * sy);
    return 0;
}

/* Centres v, scales it to size ref (eye-corner distance for 68 points, else RMS radius) and,
 * for 68 points, rotates the eye-corner line horizontal. */
static int normalise_mean(double *v, int n, double ref)
{
    double cx, cy;
    ef_points_centroid(v, n, &cx, &cy);
    for (int i = 0; i < n; i++) {
        v[2 * i] -= cx;
        v[2 * i + 1] -= cy;
    }
    double a = 1, b = 0, size;
    if (n == 68) {
        double ex = v[2 * 45] - v[2 * 36], ey = v[2 * 45 + 1] - v[2 * 36 + 1];
        size = hypot(ex, ey);
        if (!(size > 0)) return ef_error_set(EF_ERR_NUMERIC, "GPA: mean shape has coincident eye corners");
        a = ex / size;
        b = -ey / size; /* rotation by -angle */
    } else {
        double ss = 0;
        for (int i = 0; i < 2 * n; i++) ss += v[i] * v[i];
        size = sqrt(ss / n);
        if (!(size > 0)) return ef_error_set(EF_ERR_NUMERIC, "GPA: degenerate mean shape");
    }
    double k = ref / size;
    for (int i = 0; i < n; i++) {
        double x = v[2 * i], y = v[2 * i + 1];
        v[2 * i] = k * (a * x - b * y);
        v[2 * i + 1] = k * (b * x + a * y);
    }
    return 0;
}

int ef_gpa(const double *shapes, int m, int n, double ref_size, double *aligned, double *mean)
{
    if (m < 2 || n < 3) return ef_error_set(EF_ERR_RANGE, "GPA needs at least 2 shapes of 3 points (got %d of %d)", m, n);
    int d = 2 * n, rc = 0;
    double *prev = ef_malloc_array((size_t)d, sizeof(double));
    if (!prev) return EF_ERR_NOMEM;
    memcpy(mean, shapes, (size_t)d * sizeof(double));
    if ((rc = normalise_mean(mean, n, ref_size)) < 0) goto done;
    for (int it = 0; it < 100; it++) {
        for (int s = 0; s < m; s++) {
            EfSim t;
            if ((rc = ef_sim_fit(shapes + (size_t)s * d, mean, NULL, n, &t)) < 0) {
                ef_error_prefix("GPA: shape %d", s);
                goto done;
            }
            ef_sim_apply(&t, shapes + (size_t)s * d, n, aligned + (size_t)s * d);
        }
        memcpy(prev, mean, (size_t)d * sizeof(double));
        memset(mean, 0, (size_t)d * sizeof(double));
        for (int s = 0; s < m; s++)
            for (int k = 0; k < d; k++) mean[k] += aligned[(size_t)s * d + k];
        for (int k = 0; k < d; k++) mean[k] /= m;
        if ((rc = normalise_mean(mean, n, ref_size)) < 0) goto done;
        double delta = 0;
        for (int k = 0; k < d; k++) delta = fmax(delta, fabs(mean[k] - prev[k]));
        if (delta < 1e-9 * ref_size) break;
    }
    /* final alignment to the final mean */
    for (int s = 0; s < m; s++) {
        EfSim t;
        if ((rc = ef_sim_fit(shapes + (size_t)s * d, mean, NULL, n, &t)) < 0) goto done;
        ef_sim_apply(&t, shapes + (size_t)s * d, n, aligned + (size_t)s * d);
    }
done:
    free(prev);
    return rc;
}

int ef_pca(const double *x, int m, int d, const double *mean, double var_frac, int max_modes, double *phi,
           double *lambda, int *t, double *resid_var)
{
    if (m < 1 || d < 1 || max_modes < 1) return ef_error_set(EF_ERR_RANGE, "PCA: empty input");
    int rc = 0;
    double *c = ef_calloc((size_t)d * d, sizeof(double));
    double *w = ef_malloc_array((size_t)d, sizeof(double));
    double *r = ef_malloc_array((size_t)d, sizeof(double));
    if (!c || !w || !r) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (int s = 0; s < m; s++) {
        for (int k = 0; k < d; k++) r[k] = x[(size_t)s * d + k] - mean[k];
        for (int i = 0; i < d; i++)
            for (int j = i; j < d; j++) c[i * d + j] += r[i] * r[j];
    }
    for (int i = 0; i < d; i++)
        for (int j = i; j < d; j++) {
            c[i * d + j] /= m;
            c[j * d + i] = c[i * d + j];
        }
    if ((rc = ef_linalg_sym_eig(d, c, w)) < 0) goto done;
    double total = 0;
    for (int i = 0; i < d; i++) total += fmax(w[i], 0);
    int kmax = max_modes < d ? max_modes : d, k = 0;
    double acc = 0;
    while (k < kmax) {
        double l = fmax(w[d - 1 - k], 0);
        if (k > 0 && acc >= var_frac * total) break;
        if (!(l > 1e-12 * (total > 0 ? total : 1))) break;
        acc += l;
        k++;
    }
    if (k == 0) {
        rc = ef_error_set(EF_ERR_NUMERIC, "PCA: the training shapes do not vary");
        goto done;
    }
    for (int j = 0; j < k; j++) {
        int col = d - 1 - j;
        lambda[j] = w[col];
        for (int i = 0; i < d; i++) phi[i * max_modes + j] = c[i * d + col];
    }
    for (int j = k; j < max_modes; j++) {
        lambda[j] = 0;
        for (int i = 0; i < d; i++) phi[i * max_modes + j] = 0;
    }
    *t = k;
    if (resid_var) {
        double rest = 0;
        for (int i = 0; i < d - k; i++) rest += fmax(w[i], 0);
        *resid_var = d > k ? rest / (d - k) : 0;
    }
done:
    free(c);
    free(w);
    free(r);
    return rc;
}

int ef_btsm_posterior(const double *r, const double *phi, const double *lambda, int d, int t, double rv,
                      const double *noise, double *xhat, double *b)
{
    /* z = (Phi L Phi^T + E)^-1 r, E = diag(rv + noise_point);  Woodbury:
     * z = E^-1 r - E^-1 Phi M^-1 Phi^T E^-1 r,  M = L^-1 + Phi^T E^-1 Phi.
     * xhat = Phi L Phi^T z + rv z,  b = L Phi^T z. */
    int rc = 0;
    double *einv = ef_malloc_array((size_t)d, sizeof(double));
    double *m = ef_calloc((size_t)t * t + 2 * (size_t)t + 1, sizeof(double));
    double *z = ef_malloc_array((size_t)d, sizeof(double));
    if (!einv || !m || !z) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    double *u = m + (size_t)t * t, *bb = u + t;
    for (int i = 0; i < d; i++) {
        double e = rv + noise[i / 2];
        if (!(e > 0)) {
            rc = ef_error_set(EF_ERR_NUMERIC, "BTSM: non-positive noise variance at point %d", i / 2);
            goto done;
        }
        einv[i] = 1.0 / e;
    }
    for (int j = 0; j < t; j++) {
        if (!(lambda[j] > 0)) {
            rc = ef_error_set(EF_ERR_NUMERIC, "BTSM: mode %d has variance %g", j, lambda[j]);
            goto done;
        }
        for (int k = j; k < t; k++) {
            double s = 0;
            for (int i = 0; i < d; i++) s += phi[i * t + j] * einv[i] * phi[i * t + k];
            m[j * t + k] = m[k * t + j] = s;
        }
        m[j * t + j] += 1.0 / lambda[j];
        double s = 0;
        for (int i = 0; i < d; i++) s += phi[i * t + j] * einv[i] * r[i];
        u[j] = s;
    }
    if (t > 0) {
        if ((rc = ef_linalg_cholesky(t, m)) < 0) goto done;
        if ((rc = ef_linalg_cholesky_solve(t, m, 1, u)) < 0) goto done;
    }
    for (int i = 0; i < d; i++) {
        double s = 0;
        for (int j = 0; j < t; j++) s += phi[i * t + j] * u[j];
        z[i] = einv[i] * (r[i] - s);
    }
    for (int j = 0; j < t; j++) {
        double s = 0;
        for (int i = 0; i < d; i++) s += phi[i * t + j] * z[i];
        bb[j] = lambda[j] * s;
        if (b) b[j] = bb[j];
    }
    for (int i = 0; i < d; i++) {
        double s = 0;
        for (int j = 0; j < t; j++) s += phi[i * t + j] * bb[j];
        xhat[i] = s + rv * z[i];
    }
done:
    free(einv);
    free(m);
    free(z);
    return rc;
}
