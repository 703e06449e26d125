/* emofap fapgen: 3-D head pose from the 68 points (scaled orthographic, closed form) and
 * frontalisation (kernels: no I/O). See fapgen/fapgen.h, docs/fapgen.md. */
#include <math.h>
#include <string.h>

#include "core/error.h"
#include "core/linalg.h"
#include "fapgen/fapgen.h"

int ef_fapgen_pose_fit(const EfShape *shape, EfFapgenPose *pose)
{
    if (!shape || !pose) return ef_error_set(EF_ERR_INTERNAL, "ef_fapgen_pose_fit: NULL argument");
    if (!ef_shape_is_finite(shape)) return ef_error_set(EF_ERR_RANGE, "pose: shape has non-finite points");
    const double(*X)[3] = ef_fapgen_face3d();
    const int *idx;
    const int n = ef_fapgen_stable_points(&idx);
    double pm[2] = {0, 0}, xm[3] = {0, 0, 0};
    for (int k = 0; k < n; k++) {
        pm[0] += shape->x[idx[k]], pm[1] += shape->y[idx[k]];
        for (int c = 0; c < 3; c++) xm[c] += X[idx[k]][c];
    }
    for (int c = 0; c < 2; c++) pm[c] /= n;
    for (int c = 0; c < 3; c++) xm[c] /= n;
    /* A^T (3 x 2) = argmin || Xc A^T - Pc || */
    double a[64 * 3], b[64 * 2], at[6];
    for (int k = 0; k < n; k++) {
        for (int c = 0; c < 3; c++) a[k * 3 + c] = X[idx[k]][c] - xm[c];
        b[k * 2] = shape->x[idx[k]] - pm[0];
        b[k * 2 + 1] = shape->y[idx[k]] - pm[1];
    }
    int rc = ef_linalg_lstsq(n, 3, a, 2, b, 0.0, at);
    if (rc) return ef_error_prefix("pose fit");
    double A[2][3];
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 3; c++) A[r][c] = at[c * 2 + r];
    /* polar decomposition: Q = (A A^T)^(-1/2) A */
    double g[4] = {0, 0, 0, 0}, w[2];
    for (int r = 0; r < 2; r++)
        for (int q = 0; q < 2; q++)
            for (int c = 0; c < 3; c++) g[r * 2 + q] += A[r][c] * A[q][c];
    if ((rc = ef_linalg_sym_eig(2, g, w))) return ef_error_prefix("pose fit");
    if (!(w[0] > 1e-12 * (w[1] > 1 ? w[1] : 1)))
        return ef_error_set(EF_ERR_NUMERIC, "pose fit: the stable points are degenerate (collinear)");
    const double s0 = sqrt(w[0]), s1 = sqrt(w[1]);
    double h[2][2]; /* (A A^T)^(-1/2) = U diag(1/sigma) U^T, eigenvectors in the columns of g */
    for (int r = 0; r < 2; r++)
        for (int q = 0; q < 2; q++) h[r][q] = g[r * 2] * g[q * 2] / s0 + g[r * 2 + 1] * g[q * 2 + 1] / s1;
    EfFapgenPose p;
    memset(&p, 0, sizeof p);
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 3; c++) p.R[r][c] = h[r][0] * A[0][c] + h[r][1] * A[1][c];
    p.R[2][0] = p.R[0][1] * p.R[1][2] - p.R[0][2] * p.R[1][1];
    p.R[2][1] = p.R[0][2] * p.R[1][0] - p.R[0][0] * p.R[1][2];
    p.R[2][2] = p.R[0][0] * p.R[1][1] - p.R[0][1] * p.R[1][0];
    p.s = 0.5 * (s0 + s1);
    p.tx = pm[0] - p.s * (p.R[0][0] * xm[0] + p.R[0][1] * xm[1] + p.R[0][2] * xm[2]);
    p.ty = pm[1] - p.s * (p.R[1][0] * xm[0] + p.R[1][1] * xm[1] + p.R[1][2] * xm[2]);
    double se = 0;
    for (int k = 0; k < n; k++) {
        const double *x = X[idx[k]];
        double ex = shape->x[idx[k]] - (p.s * (p.R[0][0] * x[0] + p.R[0][1] * x[1] + p.R[0][2] * x[2]) + p.tx);
        double ey = shape->y[idx[k]] - (p.s * (p.R[1][0] * x[0] + p.R[1][1] * x[1] + p.R[1][2] * x[2]) + p.ty);
        se += ex * ex + ey * ey;
    }
    p.rms = sqrt(se / n);
    *pose = p;
    return 0;
}

void ef_fapgen_pose_angles(const double R[3][3], const double R0[3][3], double angles[3])
{
    double M[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double v = 0;
            if (R0)
                for (int k = 0; k < 3; k++) v += R[r][k] * R0[c][k];
            else
                v = R[r][c];
            M[r][c] = v;
        }
    /* M = Rx(a) Ry(b) Rz(c): M02 = sin b, M12 = -sin a cos b, M22 = cos a cos b,
     * M01 = -cos b sin c, M00 = cos b cos c */
    const double sb = M[0][2] > 1 ? 1 : M[0][2] < -1 ? -1 : M[0][2];
    angles[0] = atan2(-M[1][2], M[2][2]);
    angles[1] = -asin(sb);
    angles[2] = -atan2(-M[0][1], M[0][0]);
}

int ef_fapgen_frontalise(const EfShape *shape, EfShape *out, EfFapgenPose *pose)
{
    if (!shape || !out) return ef_error_set(EF_ERR_INTERNAL, "ef_fapgen_frontalise: NULL argument");
    EfFapgenPose p;
    int rc = ef_fapgen_pose_fit(shape, &p);
    if (rc) return rc;
    const double det = p.R[0][0] * p.R[1][1] - p.R[0][1] * p.R[1][0];
    if (!(fabs(det) >= 0.2))
        return ef_error_set(EF_ERR_RANGE, "pose: the head is turned too far to frontalise (|det| %.3f < 0.2)", fabs(det));
    const double(*X)[3] = ef_fapgen_face3d();
    const double i00 = p.R[1][1] / det, i01 = -p.R[0][1] / det, i10 = -p.R[1][0] / det, i11 = p.R[0][0] / det;
    EfShape o;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        const double *x = X[i];
        const double rx = (shape->x[i] - p.tx) / p.s - (p.R[0][0] * x[0] + p.R[0][1] * x[1] + p.R[0][2] * x[2]);
        const double ry = (shape->y[i] - p.ty) / p.s - (p.R[1][0] * x[0] + p.R[1][1] * x[1] + p.R[1][2] * x[2]);
        const double dx = i00 * rx + i01 * ry, dy = i10 * rx + i11 * ry;
        o.x[i] = p.s * (x[0] + dx) + p.tx;
        o.y[i] = p.s * (x[1] + dy) + p.ty;
    }
    *out = o;
    if (pose) *pose = p;
    return 0;
}
