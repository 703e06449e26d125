/* emofap core: small dense linear algebra over LAPACKE. All matrices are row-major double,
 * caller-owned; functions return 0 or EF_ERR_NUMERIC / EF_ERR_NOMEM with the message set. */
#ifndef EF_CORE_LINALG_H
#define EF_CORE_LINALG_H

#ifdef __cplusplus
extern "C" {
#endif

/* Symmetric eigen-decomposition of the n x n matrix a (overwritten by the eigenvectors, one
 * per COLUMN: a[i*n+k] is component i of vector k); w gets the n eigenvalues ascending. */
int ef_linalg_sym_eig(int n, double *a, double *w);

/* Cholesky factor in place: a (n x n, symmetric positive definite) becomes lower-triangular L
 * with A = L L^T (upper part zeroed). EF_ERR_NUMERIC if not positive definite. */
int ef_linalg_cholesky(int n, double *a);

/* Solves L L^T x = b for nrhs right-hand sides (b is n x nrhs, overwritten by x), L from
 * ef_linalg_cholesky. */
int ef_linalg_cholesky_solve(int n, const double *l, int nrhs, double *b);

/* log det(A) from its Cholesky factor L. */
double ef_linalg_cholesky_logdet(int n, const double *l);

/* Solves the general square system A x = b (a n x n overwritten, b n x nrhs overwritten). */
int ef_linalg_solve(int n, double *a, int nrhs, double *b);

/* Least squares min ||A x - B|| (+ ridge * ||x||^2 when ridge > 0) for A m x n, B m x nrhs;
 * x (n x nrhs) written to out. a and b are not modified. */
int ef_linalg_lstsq(int m, int n, const double *a, int nrhs, const double *b, double ridge, double *out);

/* Symmetric positive-definite BANDED solve: ab holds the lower band in LAPACK's row-major
 * 'L' band layout used by LAPACKE_dpbsv (ab[(kd+1) x n] with ab[d*n + j] = A[j+d][j] for
 * d = 0..kd); b (n x nrhs, row-major) is overwritten by x. ab is overwritten. O(n kd^2). */
int ef_linalg_band_spd_solve(int n, int kd, double *ab, int nrhs, double *b);

#ifdef __cplusplus
}
#endif
#endif
