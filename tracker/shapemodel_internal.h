/* Internal to tracker/ (not a public header).
 * emofap tracker: shape-model kernels — similarity alignment, generalised Procrustes, PCA,
 * and the Bayesian tangent shape model (BTSM) posterior used by fitting and pinned refit.
 *
 * Shapes are plain arrays of 2n doubles, interleaved x0 y0 x1 y1 ... No I/O, no printing. */
#ifndef EF_TRACKER_SHAPEMODEL_INTERNAL_H
#define EF_TRACKER_SHAPEMODEL_INTERNAL_H

#ifdef __cplusplus
extern "C" {
#endif

/* Similarity transform p' = [a -b; b a] p + (tx, ty): scale sqrt(a^2+b^2), angle atan2(b, a). */
typedef struct {
    double a, b, tx, ty;
} EfSim;

/* Applies t to n points (src and dst may alias). */
void ef_sim_apply(const EfSim *t, const double *src, int n, double *dst);
/* Inverse transform (t must be non-degenerate). */
EfSim ef_sim_inverse(const EfSim *t);
/* Scale factor sqrt(a^2 + b^2). */
double ef_sim_scale(const EfSim *t);

/* Weighted least-squares similarity mapping src onto dst (n points; w per-point weights, NULL
 * = all 1). Returns 0, or EF_ERR_NUMERIC when src is degenerate (all points at one place)
 * or the weights sum to zero; then *t is the identity. Closed form. */
int ef_sim_fit(const double *src, const double *dst, const double *w, int n, EfSim *t);

/* Generalised Procrustes alignment of m shapes of n points (shapes: m*2n, row per shape).
 * aligned (m*2n, caller-owned) receives each shape similarity-aligned to the mean; mean (2n)
 * the mean shape, centred, scaled so that its outer-eye-corner distance (points 36, 45 when
 * n == 68; otherwise its RMS radius) equals ref_size, and rotated so that the eye-corner
 * line is horizontal (n == 68). Iterates until the mean moves less than 1e-9 (max 100).
 * Returns 0 or an error (EF_ERR_RANGE for m < 2 or n < 3; EF_ERR_NUMERIC on degenerate shapes). */
int ef_gpa(const double *shapes, int m, int n, double ref_size, double *aligned, double *mean);

/* PCA of m aligned vectors of dimension d (rows of x) around mean: eigenvectors of the
 * sample covariance (divisor m). Keeps the largest modes explaining at least var_frac of the
 * variance, at most max_modes (and at most d). phi (d x max_modes, row-major, column k =
 * mode k, unit norm), lambda (max_modes) caller-owned; *t gets the modes kept; *resid_var
 * (may be NULL) the mean of the discarded eigenvalues (the isotropic residual variance). */
int ef_pca(const double *x, int m, int d, const double *mean, double var_frac, int max_modes, double *phi,
           double *lambda, int *t, double *resid_var);

/* BTSM posterior in the model frame, for observed r = y - mean (dimension d = 2n), modes phi
 * (d x t, orthonormal columns), prior variances lambda (t), residual prior variance rv (>= 0;
 * 0 = the shape stays in the mode subspace) and per-POINT observation noise variances noise
 * (n values; tiny at pinned points). The shape prior is N(0, phi diag(lambda) phi^T + rv I).
 * Writes the posterior mean shape offset xhat (d) and mode coefficients b (t; may be NULL).
 * Uses the Woodbury identity: O(d t^2). Returns 0 or EF_ERR_NUMERIC / EF_ERR_NOMEM. */
int ef_btsm_posterior(const double *r, const double *phi, const double *lambda, int d, int t, double rv,
                      const double *noise, double *xhat, double *b);

#ifdef __cplusplus
}
#endif
#endif
