#include "core/linalg.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"

int ef_linalg_sym_eig(int n, double *a, double *w)
{
    lapack_int info = LAPACKE_dsyevd(LAPACK_ROW_MAJOR, 'V', 'U', n, a, n, w);
    if (info != 0) return ef_error_set(EF_ERR_NUMERIC, "symmetric eigen-decomposition failed (info %d)", (int)info);
    return 0;
}

int ef_linalg_cholesky(int n, double *a)
{
    lapack_int info = LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'L', n, a, n);
    if (info != 0) return ef_error_set(EF_ERR_NUMERIC, "matrix not positive definite (Cholesky info %d)", (int)info);
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) a[i * n + j] = 0.0;
    return 0;
}

int ef_linalg_cholesky_solve(int n, const double *l, int nrhs, double *b)
{
    lapack_int info = LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'L', n, nrhs, l, n, b, nrhs);
    if (info != 0) return ef_error_set(EF_ERR_NUMERIC, "Cholesky solve failed (info %d)", (int)info);
    return 0;
}

double ef_linalg_cholesky_logdet(int n, const double *l)
{
    double s = 0;
    for (int i = 0; i < n; i++) s += log(l[i * n + i]);
    return 2.0 * s;
}

int ef_linalg_solve(int n, double *a, int nrhs, double *b)
{
    lapack_int *ipiv = ef_malloc_array((size_t)n, sizeof *ipiv);
    if (!ipiv) return EF_ERR_NOMEM;
    lapack_int info = LAPACKE_dgesv(LAPACK_ROW_MAJOR, n, nrhs, a, n, ipiv, b, nrhs);
    free(ipiv);
    if (info != 0) return ef_error_set(EF_ERR_NUMERIC, "linear solve failed: singular matrix (info %d)", (int)info);
    return 0;
}

int ef_linalg_lstsq(int m, int n, const double *a, int nrhs, const double *b, double ridge, double *out)
{
    int rc = 0;
    /* Normal equations with ridge keep this simple and stable for the small, well-scaled
     * problems here; (A^T A + ridge I) x = A^T B solved by Cholesky, falling back to LU. */
    double *ata = ef_calloc((size_t)n * n, sizeof *ata);
    double *atb = ef_calloc((size_t)n * nrhs, sizeof *atb);
    double *copy = NULL;
    if (!ata || !atb) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (int r = 0; r < m; r++) {
        const double *ar = a + (size_t)r * n;
        const double *br = b + (size_t)r * nrhs;
        for (int i = 0; i < n; i++) {
            if (ar[i] == 0.0) continue;
            for (int j = 0; j < n; j++) ata[i * n + j] += ar[i] * ar[j];
            for (int k = 0; k < nrhs; k++) atb[i * nrhs + k] += ar[i] * br[k];
        }
    }
    for (int i = 0; i < n; i++) ata[i * n + i] += ridge > 0 ? ridge : 0.0;
    copy = ef_malloc_array((size_t)n * n, sizeof *copy);
    if (!copy) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    memcpy(copy, ata, (size_t)n * n * sizeof *copy);
    memcpy(out, atb, (size_t)n * nrhs * sizeof *out);
    if (ef_linalg_cholesky(n, copy) == 0) {
        rc = ef_linalg_cholesky_solve(n, copy, nrhs, out);
    } else {
        memcpy(copy, ata, (size_t)n * n * sizeof *copy);
        memcpy(out, atb, (size_t)n * nrhs * sizeof *out);
        rc = ef_linalg_solve(n, copy, nrhs, out);
    }
done:
    free(ata);
    free(atb);
    free(copy);
    return rc;
}

int ef_linalg_band_spd_solve(int n, int kd, double *ab, int nrhs, double *b)
{
    /* LAPACKE row-major band storage for 'L': ab is (kd+1) x n with ab[d*n + j] = A[j+d][j]. */
    lapack_int info = LAPACKE_dpbsv(LAPACK_ROW_MAJOR, 'L', n, kd, nrhs, ab, n, b, nrhs);
    if (info != 0) return ef_error_set(EF_ERR_NUMERIC, "banded Cholesky solve failed (info %d)", (int)info);
    return 0;
}
