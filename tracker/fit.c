/* emofap tracker: multi-resolution ASM search with the BTSM (or clamped-mode) shape update,
 * pinned-point refit, detection and tracking. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/linalg.h"
#include "tracker/asm_internal.h"
#include "tracker/profile.h"
#include "tracker/refine.h"
#include "tracker/shapemodel.h"
#include "tracker/validator.h"
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

#define SIGMA2_FLOOR 0.05 /* model-frame px^2 */
#define ROBUST_K 2.0      /* robust weight 1/2 at ROBUST_K x the fit's median match cost */

static void shape_to_xy(const EfShape *s, double *xy)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        xy[2 * i] = s->x[i];
        xy[2 * i + 1] = s->y[i];
    }
}

static void xy_to_shape(const double *xy, EfShape *s)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s->x[i] = xy[2 * i];
        s->y[i] = xy[2 * i + 1];
    }
}

/* Profile search at one level: for every point, the displacement along its normal that
 * minimises the Mahalanobis distance; targets y; returns the number of points that moved by
 * more than half the search range (0 = converged), or a negative error. */
static int search_level(const EfTracker *t, EfPyr *pyr, const double *xy, int level, const unsigned char *skip,
                        double *y, double *bcost)
{
    int plen = ef_asm_plen(t), m = t->search, far = 0;
    double nx[EF_SHAPE_N], ny[EF_SHAPE_N];
    double scale = ef_profile_scale(xy);
    ef_profile_normals(xy, nx, ny);
    double g[2 * (EF_ASM_MAX_PLEN + 16) + 1], v[EF_ASM_MAX_PLEN], cost[64];
    for (int i = 0; i < EF_SHAPE_N; i++) {
        y[2 * i] = xy[2 * i];
        y[2 * i + 1] = xy[2 * i + 1];
        if (skip && skip[i]) continue;
        int rc = ef_profile_strip(pyr, xy[2 * i], xy[2 * i + 1], nx[i], ny[i], scale, level, t->half, m, g);
        if (rc < 0) return rc;
        const double *mu = t->pmean + ((size_t)level * EF_SHAPE_N + i) * plen;
        const double *ic = t->picov + ((size_t)level * EF_SHAPE_N + i) * plen * plen;
        int best = 0;
        for (int c = -m; c <= m; c++) {
            ef_profile_normalise(g + (c + m), plen, v);
            cost[c + m] = ef_profile_mahal(v, mu, ic, plen);
            if (cost[c + m] < cost[best]) best = c + m;
        }
        double off = best - m;
        if (best > 0 && best < 2 * m) { /* parabolic sub-sample refinement */
            double a = cost[best - 1], b = cost[best], c = cost[best + 1], den = a - 2 * b + c;
            if (den > 1e-12) off += 0.5 * (a - c) / den;
        }
        if (fabs(off) > 0.5 * m) far++;
        if (bcost) bcost[i] = cost[best] / plen;
        double step = scale * (double)(1 << level);
        y[2 * i] += off * step * nx[i];
        y[2 * i + 1] += off * step * ny[i];
    }
    return far;
}

/* Mean profile cost at the current shape, finest level; per-point costs into pc (may be NULL). */
static int shape_cost(const EfTracker *t, EfPyr *pyr, const double *xy, double *out, double *pc)
{
    int plen = ef_asm_plen(t);
    double nx[EF_SHAPE_N], ny[EF_SHAPE_N], g[EF_ASM_MAX_PLEN + 2], v[EF_ASM_MAX_PLEN];
    double scale = ef_profile_scale(xy), sum = 0;
    ef_profile_normals(xy, nx, ny);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        int rc = ef_profile_strip(pyr, xy[2 * i], xy[2 * i + 1], nx[i], ny[i], scale, 0, t->half, 0, g);
        if (rc < 0) return rc;
        ef_profile_normalise(g, plen, v);
        double c = ef_profile_mahal(v, t->pmean + (size_t)i * plen, t->picov + (size_t)i * plen * plen, plen);
        if (pc) pc[i] = c / plen;
        sum += c;
    }
    *out = sum / EF_SHAPE_N / plen;
    return 0;
}

/* Shape update: given image targets y and per-point noise (NULL = isotropic, estimated),
 * finds pose T and shape parameters; writes the new image shape to xy and b to b.
 * pinned != NULL uses the general BTSM posterior with residual freedom (pinned refit). */
static int update_shape(const EfTracker *t, const double *y, const unsigned char *pinned, double *xy, double *b,
                        double *d2)
{
    int d = EF_ASM_D, n = EF_SHAPE_N, tm = t->t;
    double xm[EF_ASM_D], ym[EF_ASM_D], r[EF_ASM_D], xhat[EF_ASM_D], w[EF_SHAPE_N], noise[EF_SHAPE_N];
    EfSim T;
    int rc;
    for (int i = 0; i < n; i++) w[i] = 1.0; /* pose from all points alike: the pins act through the posterior */
    for (int it = 0; it < 3; it++) {
        for (int k = 0; k < d; k++) {
            double s = 0;
            for (int j = 0; j < tm; j++) s += t->phi[k * tm + j] * b[j];
            xm[k] = t->mean[k] + s;
        }
        if (pinned && it > 0) {
            for (int k = 0; k < d; k++) xm[k] = t->mean[k] + xhat[k];
        }
        if ((rc = ef_sim_fit(xm, y, w, n, &T)) < 0) return rc;
        EfSim Ti = ef_sim_inverse(&T);
        ef_sim_apply(&Ti, y, n, ym);
        for (int k = 0; k < d; k++) r[k] = ym[k] - t->mean[k];
        /* sigma^2 from the residual outside the mode subspace (all points, pinned ones too) */
        double c[64], rr = 0, cc = 0;
        for (int j = 0; j < tm; j++) {
            double s = 0;
            for (int k = 0; k < d; k++) s += t->phi[k * tm + j] * r[k];
            c[j] = s;
            cc += s * s;
        }
        for (int k = 0; k < d; k++) rr += r[k] * r[k];
        int dof = d - 4 - tm;
        double sigma2 = (rr - cc) / (dof > 1 ? dof : 1);
        if (!(sigma2 > SIGMA2_FLOOR)) sigma2 = SIGMA2_FLOOR;
        if (pinned) {
            double s2 = ef_sim_scale(&Ti);
            for (int i = 0; i < n; i++) noise[i] = pinned[i] ? 1e-10 * s2 * s2 : sigma2;
            if ((rc = ef_btsm_posterior(r, t->phi, t->lambda, d, tm, t->resid_var, noise, xhat, b)) < 0) return rc;
        } else if (t->mode == EF_FIT_CLAMP) {
            for (int j = 0; j < tm; j++) {
                double lim = 3.0 * sqrt(t->lambda[j]);
                b[j] = c[j] > lim ? lim : c[j] < -lim ? -lim : c[j];
            }
        } else {
            for (int j = 0; j < tm; j++) b[j] = t->lambda[j] / (t->lambda[j] + sigma2) * c[j];
        }
    }
    /* final shape */
    for (int k = 0; k < d; k++) {
        if (pinned) {
            xm[k] = t->mean[k] + xhat[k];
        } else {
            double s = 0;
            for (int j = 0; j < tm; j++) s += t->phi[k * tm + j] * b[j];
            xm[k] = t->mean[k] + s;
        }
    }
    if (!pinned && (rc = ef_sim_fit(xm, y, w, n, &T)) < 0) return rc;
    ef_sim_apply(&T, xm, n, xy);
    double s = 0;
    for (int j = 0; j < tm; j++) s += b[j] * b[j] / t->lambda[j];
    *d2 = tm > 0 ? s / tm : 0;
    return 0;
}

/* Projects the image shape xy into the model: b = posterior coefficients (BTSM, no image). */
static int init_params(const EfTracker *t, const double *xy, double *b)
{
    memset(b, 0, sizeof(double) * (size_t)t->t);
    double tmp[EF_ASM_D], d2;
    return update_shape(t, xy, NULL, tmp, b, &d2);
}

static void shape_from_box_k(const EfTracker *t, const double ratios[3], const double box[4], EfShape *shape);

void ef_tracker_shape_from_box(const EfTracker *t, const double box[4], EfShape *shape)
{
    shape_from_box_k(t, t->box, box, shape);
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Robust (M-estimator) weights of the searched points from their best match costs bc:
 * w_i = 1 / (1 + (bc_i / (ROBUST_K * median bc))^2), Cauchy weights with this fit's own median
 * cost as the scale (IRLS with a robust scale estimate: the scale follows the camera, which
 * the training cost does not). */
static void robust_weights(const double *bc, double *w)
{
    double tmp[EF_SHAPE_N];
    memcpy(tmp, bc, sizeof tmp);
    qsort(tmp, EF_SHAPE_N, sizeof(double), cmp_d);
    double scale = ROBUST_K * tmp[EF_SHAPE_N / 2] + 1e-9;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double r = bc[i] / scale;
        w[i] = 1 / (1 + r * r);
    }
}

static int iters_for_level(int level) { return level == 0 ? 2 : 6; }

/* robust: M-estimator point weights in the search (ef_tracker_set_robust; passed, not read from
 * t, so that fitting never writes to a model other threads may share). */
static int fit_xy(const EfTracker *t, EfPyr *pyr, double *xy, int first_level, const unsigned char *pinned,
                  EfFitInfo *info, int robust)
{
    double b[64], y[EF_ASM_D], d2 = 0;
    int rc, iters = 0;
    if (first_level < 0 || first_level >= t->n_levels) first_level = t->n_levels - 1;
    if (!pinned) {
        if ((rc = init_params(t, xy, b)) < 0) return rc;
    } else {
        memset(b, 0, sizeof b);
    }
    double pins[EF_ASM_D];
    memcpy(pins, xy, sizeof pins);
    for (int level = first_level; level >= 0; level--) {
        for (int it = 0; it < iters_for_level(level); it++) {
            double bc[EF_SHAPE_N];
            int far = search_level(t, pyr, xy, level, pinned, y, bc);
            if (far < 0) return far;
            if (robust && !pinned) { /* M-estimator weights on the match costs (robust_weights): a
                                         * poorly matched point's target is pulled to the current
                                         * shape, the EM step of the weighted least-squares fit */
                double rw[EF_SHAPE_N];
                robust_weights(bc, rw);
                for (int i = 0; i < EF_SHAPE_N; i++) {
                    y[2 * i] = rw[i] * y[2 * i] + (1 - rw[i]) * xy[2 * i];
                    y[2 * i + 1] = rw[i] * y[2 * i + 1] + (1 - rw[i]) * xy[2 * i + 1];
                }
            }
            if (pinned)
                for (int i = 0; i < EF_SHAPE_N; i++)
                    if (pinned[i]) {
                        y[2 * i] = pins[2 * i];
                        y[2 * i + 1] = pins[2 * i + 1];
                    }
            if ((rc = update_shape(t, y, pinned, xy, b, &d2)) < 0) return rc;
            iters++;
            if (far <= EF_SHAPE_N / 20) break;
        }
    }
    /* the profile costs are those of the global fit (the failure thresholds and the quality
     * calibration are defined on them); then the mouth and eyes are refined */
    double cost0 = 0, pc0[EF_SHAPE_N];
    if (info && (rc = shape_cost(t, pyr, xy, &cost0, pc0)) < 0) return rc;
    double pd2[EF_RF_PARTS] = {0}, jaw0[34];
    int jaw_moved = 0;
    if (!pinned) { /* a refinement that cannot run (degenerate patch) leaves the global fit */
        double xr[EF_ASM_D];
        memcpy(xr, xy, sizeof xr);
        if (ef_rf_apply(t, pyr, xr, pd2) == 0) {
            memcpy(jaw0, xy, sizeof jaw0);
            jaw_moved = memcmp(jaw0, xr, sizeof jaw0) != 0;
            memcpy(xy, xr, sizeof xr);
        } else {
            ef_error_clear();
            memset(pd2, 0, sizeof pd2);
        }
    }
    if (info) {
        memset(info, 0, sizeof *info);
        info->cost = cost0;
        memcpy(info->point_cost, pc0, sizeof pc0);
        info->shape_d2 = d2;
        info->iterations = iters;
        memcpy(info->part_d2, pd2, sizeof pd2);
        if ((info->have_global_jaw = jaw_moved)) memcpy(info->global_jaw, jaw0, sizeof jaw0);
        info->quality = info->cost > t->cost_ref ? t->cost_ref / info->cost : 1.0;
        info->nme_hat = info->val_score = -1;
        double sw = 0, swc = 0;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            info->point_conf[i] = ef_asm_robust_weight(t, info->point_cost[i]);
            sw += info->point_conf[i];
            swc += info->point_conf[i] * info->point_cost[i];
        }
        info->cost_robust = sw > 0 ? swc / sw : info->cost;
        if (t->have_val) {
            double f[EF_VAL_D];
            if (ef_val_features(pyr, t->vref, t->vregion, xy, f) == 0) {
                info->val_score = ef_val_predict(t->vw, f);
            } else {
                ef_error_clear();
                info->val_score = 1;
            }
            info->nme_hat = info->val_score;
        }
        ef_asm_set_quality(t, info);
        info->status = EF_TRACK_FIT;
    }
    return 0;
}

/* An 8-bit gray image of at least min_size x min_size pixels. */
static int check_gray(const EfImage *gray, int min_size)
{
    if (!gray || gray->type != EF_PIX_U8 || gray->channels != 1 || !gray->data)
        return ef_error_set(EF_ERR_RANGE, "tracker: expected an 8-bit gray image");
    if (gray->width < min_size || gray->height < min_size) /* bilinear sampling reads 2 x 2 pixels */
        return ef_error_set(EF_ERR_RANGE, "tracker: image %dx%d is smaller than 2x2", gray->width, gray->height);
    return 0;
}

/* A start shape the search can work from: finite, within +-1e6 px, RMS radius >= 1 px (a
 * collapsed shape, e.g. the all-zero shape of a frame without a face, has no pose). */
static int check_start(const EfShape *shape)
{
    if (!ef_shape_is_finite(shape)) return ef_error_set(EF_ERR_RANGE, "tracker: start shape is not finite");
    double xy[EF_ASM_D];
    shape_to_xy(shape, xy);
    for (int k = 0; k < EF_ASM_D; k++)
        if (!(fabs(xy[k]) <= 1e6)) return ef_error_set(EF_ERR_RANGE, "tracker: start shape lies beyond 1e6 px");
    double rms = ef_profile_scale(xy) * EF_ASM_REF_RMS;
    if (!(rms >= 1.0))
        return ef_error_set(EF_ERR_RANGE, "tracker: start shape is degenerate (RMS radius %.3g px)", rms);
    return 0;
}

static int fit_image(const EfTracker *t, const EfImage *gray, EfShape *shape, int first_level, EfFitInfo *info,
                     int robust)
{
    int rc;
    if ((rc = check_gray(gray, 2)) < 0) return rc;
    if ((rc = check_start(shape)) < 0) return rc;
    double xy[EF_ASM_D];
    shape_to_xy(shape, xy);
    EfPyr pyr;
    ef_pyr_init(&pyr, ef_image_u8(gray), gray->width, gray->height);
    EfFitInfo tmp;
    rc = fit_xy(t, &pyr, xy, first_level, NULL, info ? info : &tmp, robust);
    ef_pyr_free(&pyr);
    if (rc == 0) xy_to_shape(xy, shape);
    return rc;
}

int ef_tracker_fit(const EfTracker *t, const EfImage *gray, EfShape *shape, int first_level, EfFitInfo *info)
{
    return fit_image(t, gray, shape, first_level, info, t->robust);
}

int ef_tracker_refit_pinned(const EfTracker *t, const EfImage *gray, EfShape *shape, const unsigned char *pinned,
                            EfFitInfo *info)
{
    int rc, np = 0;
    if ((rc = check_start(shape)) < 0) return rc;
    for (int i = 0; i < EF_SHAPE_N; i++) np += pinned[i] != 0;
    double xy[EF_ASM_D], y[EF_ASM_D], b[64], d2;
    shape_to_xy(shape, xy);
    if (!gray) {
        memcpy(y, xy, sizeof y);
        memset(b, 0, sizeof b);
        if ((rc = update_shape(t, y, np ? pinned : NULL, xy, b, &d2)) < 0) return rc;
        if (info) {
            memset(info, 0, sizeof *info);
            info->shape_d2 = d2;
            info->quality = 1;
        }
        xy_to_shape(xy, shape);
        return 0;
    }
    if ((rc = check_gray(gray, 2)) < 0) return rc;
    EfPyr pyr;
    ef_pyr_init(&pyr, ef_image_u8(gray), gray->width, gray->height);
    EfFitInfo tmp;
    rc = fit_xy(t, &pyr, xy, t->n_levels > 1 ? 1 : 0, np ? pinned : NULL, info ? info : &tmp, t->robust);
    ef_pyr_free(&pyr);
    if (rc == 0) xy_to_shape(xy, shape);
    return rc;
}


int ef_tracker_set_cascade(EfTracker *t, const char *path)
{
    if (!path) { /* the default detector: dlib HOG when available, else the default cascade */
#ifdef EF_HAVE_DLIB
        if (t->have_box_hog) {
            t->use_cascade = 0;
            return 0;
        }
#endif
        path = EF_TRACKER_DEFAULT_CASCADE;
    }
    EfCvCascade *c = ef_cv_cascade_load(path);
    if (!c) return ef_error_code();
    ef_cv_cascade_free(t->cascade);
    t->cascade = c;
    t->use_cascade = 1;
    return 0;
}

const char *ef_tracker_detector_name(const EfTracker *t)
{
#ifdef EF_HAVE_DLIB
    if (!t->use_cascade && t->have_box_hog) return "dlib-hog";
#endif
    (void)t;
    return "cascade";
}

_Static_assert(sizeof(((EfFitInfo *)0)->part_d2) == EF_RF_PARTS * sizeof(double), "EfFitInfo.part_d2 size");
_Static_assert(EF_ASM_CAL_D == 12, "ef_asm_calib_features writes 12 values");

void ef_asm_calib_features(const EfTracker *t, const EfFitInfo *fi, double *f)
{
    static const int reg[][2] = {{0, 17}, {17, 27}, {27, 36}, {36, 48}, {48, 68}};
    f[0] = 1;
    f[1] = fi->shape_d2;
    f[2] = fi->cost / t->cost_ref;
    f[3] = fi->val_score > 0 ? fi->val_score : 0;
    for (int r = 0; r < 5; r++) {
        double sum = 0;
        for (int i = reg[r][0]; i < reg[r][1]; i++) sum += fi->point_cost[i];
        f[4 + r] = sum / (reg[r][1] - reg[r][0]) / t->cost_ref;
    }
    /* the sub-models' shape implausibility after the refinement (the mouth, the mean of the two
     * eyes): the error signal of the refined points, which the profile costs above (global fit,
     * before the refinement) do not see */
    f[9] = fi->part_d2[0];
    f[10] = 0.5 * (fi->part_d2[1] + fi->part_d2[2]);
    f[11] = fi->motion;
}

void ef_asm_set_quality(const EfTracker *t, EfFitInfo *fi)
{
    if (t->have_cal) {
        double cf[EF_ASM_CAL_D], e = 0;
        ef_asm_calib_features(t, fi, cf);
        for (int k = 0; k < EF_ASM_CAL_D; k++) e += t->cal[k] * cf[k];
        fi->nme_hat = e;
    }
    if (fi->nme_hat >= 0 || t->have_cal) fi->quality = ef_val_quality(fi->nme_hat);
}

int ef_tracker_calibrate(EfTracker *t, const EfFitInfo *fits, const double *nme, int n)
{
    enum { D = EF_ASM_CAL_D };
    if (n < 30) return ef_error_set(EF_ERR_RANGE, "calibration needs at least 30 fits, got %d", n);
    double A[D * D], b[D], f[D];
    memset(A, 0, sizeof A);
    memset(b, 0, sizeof b);
    for (int s = 0; s < n; s++) {
        ef_asm_calib_features(t, &fits[s], f);
        double y = nme[s] < 0.3 ? nme[s] : 0.3;
        for (int i = 0; i < D; i++) {
            b[i] += f[i] * y;
            for (int j = 0; j < D; j++) A[i * D + j] += f[i] * f[j];
        }
    }
    for (int i = 1; i < D; i++) A[i * D + i] += 1e-3 * A[i * D + i] + 1e-9; /* ridge, not on the bias */
    A[0] += 1e-9;
    /* the eye sub-model's d2 stays out (weight 0): its rank correlation with the error flips sign
     * between the shared clips (cap12 +0.67, single_face -0.40); leaving one clip out, the
     * Spearman without it is 0.671 / 0.512 / 0.591 (cap12 / cap13 / single_face) against
     * 0.734 / 0.487 / 0.286 with it (docs/tracker.md, "Fit validator and quality") */
    for (int j = 0; j < D; j++) A[EF_ASM_CAL_UNUSED * D + j] = A[j * D + EF_ASM_CAL_UNUSED] = 0;
    A[EF_ASM_CAL_UNUSED * D + EF_ASM_CAL_UNUSED] = 1;
    b[EF_ASM_CAL_UNUSED] = 0;
    int rc;
    if ((rc = ef_linalg_cholesky(D, A)) < 0) return rc;
    if ((rc = ef_linalg_cholesky_solve(D, A, 1, b)) < 0) return rc;
    memcpy(t->cal, b, sizeof b);
    t->have_cal = 1;
    return 0;
}

/* The cost the failure rules use: with robust weights, the confidence-weighted mean (an
 * occluded part does not fail the whole face), else the plain mean. */
static double fail_cost_r(const EfFitInfo *info, int robust)
{
    return robust && info->cost_robust > 0 ? info->cost_robust : info->cost;
}

static double fail_cost(const EfTracker *t, const EfFitInfo *info) { return fail_cost_r(info, t->robust); }

static int fit_failed_r(const EfTracker *t, const EfFitInfo *info, int robust)
{
    return !(fail_cost_r(info, robust) <= t->cost_fail) || !(info->shape_d2 <= t->d2_fail);
}

int ef_tracker_fit_failed(const EfTracker *t, const EfFitInfo *info) { return fit_failed_r(t, info, t->robust); }

#define MAX_CAND 6

/* Face boxes (x y w h) in roi (NULL = whole image) from the chosen detector; *hog = 1 when they
 * are dlib HOG boxes (their own box regression). */
static int detect_boxes(EfTracker *t, const EfImage *gray, const double *roi, double *boxes, int *n, int *hog)
{
    int rc;
    *n = 0;
    *hog = 0;
#ifdef EF_HAVE_DLIB
    if (!t->use_cascade && t->have_box_hog) {
        if (!t->hog && !(t->hog = ef_dlib_hog_new())) return ef_error_code();
        *hog = 1;
        return ef_dlib_hog_detect(t->hog, ef_image_u8(gray), gray->width, gray->height, roi, 0, boxes, NULL, MAX_CAND,
                                  n);
    }
#endif
    if (!t->cascade && (rc = ef_tracker_set_cascade(t, EF_TRACKER_DEFAULT_CASCADE)) < 0) return rc;
    EfRect r[MAX_CAND];
    int x0 = 0, y0 = 0, w = gray->width, h = gray->height;
    if (roi) { /* the cascade on a sub-image: clip the region */
        x0 = roi[0] > 0 ? (int)roi[0] : 0;
        y0 = roi[1] > 0 ? (int)roi[1] : 0;
        int x1 = roi[0] + roi[2] < w ? (int)(roi[0] + roi[2]) : w, y1 = roi[1] + roi[3] < h ? (int)(roi[1] + roi[3]) : h;
        if (x1 - x0 < 32 || y1 - y0 < 32) return 0;
        w = x1 - x0;
        h = y1 - y0;
    }
    if (x0 == 0 && y0 == 0 && w == gray->width) {
        rc = ef_cv_cascade_detect(t->cascade, ef_image_u8(gray), w, h, 0, r, MAX_CAND, n);
    } else {
        uint8_t *sub = ef_malloc_array((size_t)w * h, 1);
        if (!sub) return EF_ERR_NOMEM;
        for (int y = 0; y < h; y++) memcpy(sub + (size_t)y * w, ef_image_u8(gray) + (size_t)(y0 + y) * gray->width + x0, (size_t)w);
        rc = ef_cv_cascade_detect(t->cascade, sub, w, h, 0, r, MAX_CAND, n);
        free(sub);
    }
    if (rc < 0) return rc;
    for (int k = 0; k < *n; k++) {
        boxes[4 * k] = r[k].x + x0;
        boxes[4 * k + 1] = r[k].y + y0;
        boxes[4 * k + 2] = r[k].w;
        boxes[4 * k + 3] = r[k].h;
    }
    return 0;
}

static void shape_from_box_k(const EfTracker *t, const double ratios[3], const double box[4], EfShape *shape)
{
    double rms = ef_profile_scale(t->mean) * EF_ASM_REF_RMS;
    double k = ratios[0] * box[2] / rms;
    double cx = box[0] + ratios[1] * box[2], cy = box[1] + ratios[2] * box[3];
    for (int i = 0; i < EF_SHAPE_N; i++) {
        shape->x[i] = cx + k * t->mean[2 * i];
        shape->y[i] = cy + k * t->mean[2 * i + 1];
    }
}

/* RMS distance between cur and prev similarity-aligned onto it (least squares), over cur's outer
 * eye-corner distance: the motion a pose change cannot explain. */
static double nonrigid_motion(const EfShape *prev, const EfShape *cur)
{
    double a[EF_ASM_D], b[EF_ASM_D], iod = ef_shape_interocular_outer(cur);
    EfSim m;
    shape_to_xy(prev, a);
    shape_to_xy(cur, b);
    if (ef_sim_fit(a, b, NULL, EF_SHAPE_N, &m) < 0 || !(iod > 0)) {
        ef_error_clear();
        return 0;
    }
    ef_sim_apply(&m, a, EF_SHAPE_N, a);
    double ss = 0;
    for (int k = 0; k < EF_ASM_D; k++) ss += (a[k] - b[k]) * (a[k] - b[k]);
    return sqrt(ss / EF_SHAPE_N) / iod;
}

static void centre_size(const EfShape *s, double *cx, double *cy, double *sz)
{
    double x = 0, y = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        x += s->x[i] / EF_SHAPE_N;
        y += s->y[i] / EF_SHAPE_N;
    }
    *cx = x;
    *cy = y;
    *sz = ef_shape_interocular_outer(s);
}

/* 1 if a detection fit is acceptable as a face: plausible cost and shape (1.5x the tracking
 * cost threshold: a fresh fit from a box ends a little less tight) and, with a validator,
 * a predicted error under its threshold. */
static int plausible(const EfTracker *t, const EfFitInfo *fi)
{
    if (!(fi->cost <= 1.5 * t->cost_fail) || !(fi->shape_d2 <= t->d2_fail)) return 0;
    return !t->have_val || fi->val_score <= t->val_det;
}

/* 1 if the shape s is consistent with the last good track `last` (centre within half an eye
 * distance, eye distance within a factor 1.4). */
static int consistent(const EfShape *s, const EfShape *last)
{
    double ax, ay, as, bx, by, bs;
    centre_size(s, &ax, &ay, &as);
    centre_size(last, &bx, &by, &bs);
    if (!(as > 0 && bs > 0)) return 0;
    double r = as / bs;
    return hypot(ax - bx, ay - by) < 0.5 * bs && r < 1.4 && r > 1 / 1.4;
}

/* Detection and fit of every candidate in roi; picks (among the plausible ones) the one nearest
 * `near` (when given) or the one the validator rates best (else the detector's first). With
 * `near` and gate, a candidate inconsistent with it is taken only when the validator rates it
 * clearly good (predicted NME under half its threshold). Returns 0, EF_ERR_NOFACE, or an error. */
static int detect_pick(EfTracker *t, const EfImage *gray, const double *roi, const EfShape *near, int gate,
                       EfShape *shape, double box[4], EfFitInfo *info)
{
    double boxes[4 * MAX_CAND];
    int n = 0, hog = 0, rc, best = -1;
    if ((rc = detect_boxes(t, gray, roi, boxes, &n, &hog)) < 0) return rc;
    if (n == 0) return ef_error_set(EF_ERR_NOFACE, "no face found");
    EfPyr pyr;
    ef_pyr_init(&pyr, ef_image_u8(gray), gray->width, gray->height);
    double best_key = 1e300;
    EfFitInfo bfi, last_fi = {0};
    EfShape bs;
    int n_implausible = 0;
    for (int k = 0; k < n; k++) {
        double xy[EF_ASM_D];
        EfShape s;
        EfFitInfo fi;
        shape_from_box_k(t, hog ? t->box_hog : t->box, boxes + 4 * k, &s);
        shape_to_xy(&s, xy);
        if ((rc = fit_xy(t, &pyr, xy, -1, NULL, &fi, t->robust)) < 0) {
            ef_pyr_free(&pyr);
            return rc;
        }
        xy_to_shape(xy, &s);
        if (!plausible(t, &fi)) {
            n_implausible++;
            last_fi = fi;
            continue;
        }
        double key = k; /* detector order */
        if (near) {
            double ax, ay, as, bx, by, bsz;
            centre_size(&s, &ax, &ay, &as);
            centre_size(near, &bx, &by, &bsz);
            key = hypot(ax - bx, ay - by);
            if (gate && !consistent(&s, near) && !(t->have_val && fi.val_score < 0.5 * t->val_det)) continue;
        } else if (t->have_val) {
            key = fi.val_score;
        }
        if (key < best_key) {
            best_key = key;
            best = k;
            bfi = fi;
            bs = s;
        }
    }
    ef_pyr_free(&pyr);
    if (best < 0) {
        if (n_implausible == n)
            return ef_error_set(EF_ERR_NOFACE, "no face: the detector's candidate fits implausibly (cost %.2f, shape %.2f)",
                                last_fi.cost, last_fi.shape_d2);
        return ef_error_set(EF_ERR_NOFACE, "no face consistent with the track");
    }
    *shape = bs;
    if (box) memcpy(box, boxes + 4 * best, 4 * sizeof(double));
    bfi.status = EF_TRACK_DETECTED;
    if (info) *info = bfi;
    return 0;
}

int ef_tracker_detect(EfTracker *t, const EfImage *gray, EfShape *shape, double box[4], EfFitInfo *info)
{
    int rc;
    if ((rc = check_gray(gray, 0)) < 0) return rc;
    if (gray->width < 32 || gray->height < 32)
        return ef_error_set(EF_ERR_NOFACE, "no face: image %dx%d is smaller than 32x32", gray->width, gray->height);
    return detect_pick(t, gray, NULL, NULL, 0, shape, box, info);
}

void ef_tracker_state_reset(EfTrackState *st) { memset(st, 0, sizeof *st); }

/* Number of points of s outside the image (beyond a 1-pixel margin). */
static int n_outside(const EfShape *s, int w, int h)
{
    int n = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) n += s->x[i] < 1 || s->y[i] < 1 || s->x[i] > w - 2 || s->y[i] > h - 2;
    return n;
}

#define RETRY_EVERY 5   /* while lost: a whole-frame detection every this many frames */
#define RELAX_AFTER 25  /* while lost this long: accept any plausible face (gating off) */

/* The next fit's start: the last good shape, with the global fit's jaw (points 0-16, the first
 * 34 values of the x y layout) while the shape is still the one the tracker put there. */
static void start_shape(const EfTrackState *st, EfShape *s)
{
    *s = st->shape;
    double xy[EF_ASM_D];
    shape_to_xy(s, xy);
    if (!st->have_seed_jaw || memcmp(xy, st->out_jaw, sizeof st->out_jaw)) return;
    memcpy(xy, st->seed_jaw, sizeof st->seed_jaw);
    xy_to_shape(xy, s);
}

/* Before a frame is declared lost (the plain fit failed and no re-detection was accepted): a
 * fit from the last good shape with robust point weights (ef_tracker_set_robust), accepted when
 * it passes the failure rules on its robust cost, stays on the image, stays consistent with the
 * track and its patch is a face by the validator's detection threshold. A hand over the mouth
 * or chin fails the plain fit (its profile costs) but not this one; on clean video nothing
 * changes, since it only runs where a frame would otherwise be lost (robust weights on every
 * frame stopped the re-detections at a head turn: docs/tracker.md). Returns 1 if accepted. */
static int robust_fallback(const EfTracker *t, const EfImage *gray, const EfTrackState *st, EfShape *s, EfFitInfo *fi)
{
    if (!t->have_val) return 0; /* without the validator nothing tells an occluded face from background */
    EfShape r;
    start_shape(st, &r);
    EfFitInfo ri;
    int rc = fit_image(t, gray, &r, t->n_levels > 1 ? 1 : 0, &ri, 1);
    int ok = rc == 0 && !fit_failed_r(t, &ri, 1);
    if (rc < 0) ef_error_clear();
    ok = ok && n_outside(&r, gray->width, gray->height) < 4 && consistent(&r, &st->shape) && ri.val_score >= 0 &&
         ri.val_score < t->val_det;
    if (!ok) return 0;
    *s = r;
    *fi = ri;
    fi->status = st->lost ? EF_TRACK_REDETECTED : EF_TRACK_FIT;
    return 1;
}

int ef_tracker_track(EfTracker *t, const EfImage *gray, EfTrackState *st, EfShape *shape, EfFitInfo *info)
{
    int rc, tracked_ok = 0, hard_fail = 1, fallback = 0;
    EfFitInfo fi, di;
    EfShape s, ds;
    if ((rc = check_gray(gray, 0)) < 0) return rc;
    int big = gray->width >= 32 && gray->height >= 32; /* smaller: detect says "no face" */
    memset(&fi, 0, sizeof fi);
    if (st->have && big) {
        start_shape(st, &s);
        if ((rc = ef_tracker_fit(t, gray, &s, t->n_levels > 1 ? 1 : 0, &fi)) < 0) return rc;
        hard_fail = ef_tracker_fit_failed(t, &fi);
        /* a face leaving the frame: the profiles clamp at the border and the shape would squeeze
         * into the visible part; treat a fit with points outside as failed */
        int out = n_outside(&s, gray->width, gray->height) >= 4;
        hard_fail |= out;
        double fc = fail_cost(t, &fi);
        int jump = st->cost_avg > 0 && fc > 1.6 * st->cost_avg && fc > 1.2 * t->cost_ref;
        tracked_ok = !hard_fail;
        if (!hard_fail && !jump) {
            if (st->lost) fi.status = EF_TRACK_REDETECTED;
            goto accept;
        }
    }
    if (big) {
        if (!st->have) {
            rc = detect_pick(t, gray, NULL, NULL, 0, &ds, NULL, &di);
        } else if (st->lost == 0 || st->lost % RETRY_EVERY == 0 || !tracked_ok) {
            /* near the last position first (cheap), then the whole frame */
            double cx, cy, sz;
            centre_size(&st->shape, &cx, &cy, &sz);
            double roi[4] = {cx - 2.5 * sz, cy - 2.5 * sz, 5 * sz, 5 * sz};
            int gate = st->lost < RELAX_AFTER;
            rc = detect_pick(t, gray, roi, &st->shape, gate, &ds, NULL, &di);
            if (rc == EF_ERR_NOFACE && (st->lost == 0 || st->lost % RETRY_EVERY == 0))
                rc = detect_pick(t, gray, NULL, &st->shape, gate, &ds, NULL, &di);
        } else {
            rc = ef_error_set(EF_ERR_NOFACE, "no face (between retries)");
        }
        if (rc < 0 && rc != EF_ERR_NOFACE) return rc;
        if (rc == 0 && n_outside(&ds, gray->width, gray->height) >= 4) rc = EF_ERR_NOFACE;
        if (rc == 0 && (!tracked_ok || (t->have_val ? di.val_score < fi.val_score : di.cost < fi.cost))) {
            s = ds;
            fi = di;
            fi.status = st->have ? EF_TRACK_REDETECTED : EF_TRACK_DETECTED;
            st->cost_avg = 0;
            goto accept;
        }
    }
    ef_error_clear();
    if (tracked_ok) goto accept;
    if (st->have && big && !t->robust && robust_fallback(t, gray, st, &s, &fi)) {
        fallback = 1;
        goto accept;
    }
    /* lost: keep the last good shape (the gating still uses it) */
    if (st->have) *shape = st->shape;
    else memset(shape, 0, sizeof *shape);
    memset(&fi, 0, sizeof fi);
    fi.nme_hat = fi.val_score = -1;
    for (int i = 0; i < EF_SHAPE_N; i++) fi.point_conf[i] = 0; /* no face: no point is trusted */
    fi.status = EF_TRACK_LOST;
    st->lost++;
    st->cost_avg = 0;
    if (info) *info = fi;
    return 0;
accept:
    /* the quality's motion term (EfFitInfo.motion): only from a frame that was not lost */
    fi.motion = st->have && st->lost == 0 ? nonrigid_motion(&st->shape, &s) : 0;
    ef_asm_set_quality(t, &fi);
    st->shape = s;
    if ((st->have_seed_jaw = fi.have_global_jaw)) { /* the next frame starts from the global fit's jaw (see EfFitInfo) */
        double xy[EF_ASM_D];
        shape_to_xy(&s, xy);
        memcpy(st->seed_jaw, fi.global_jaw, sizeof st->seed_jaw);
        memcpy(st->out_jaw, xy, sizeof st->out_jaw);
    }
    st->have = 1;
    st->lost = 0;
    if (!fallback) /* (an occluded frame's cost would blunt the cut rule for tens of frames) */
        st->cost_avg = st->cost_avg > 0 ? 0.95 * st->cost_avg + 0.05 * fail_cost(t, &fi) : fail_cost(t, &fi);
    *shape = s;
    if (info) *info = fi;
    return 0;
}

void ef_tracker_set_fit_mode(EfTracker *t, EfFitMode mode) { t->mode = mode; }
void ef_tracker_set_refine(EfTracker *t, int on) { t->no_rf = !on; }
void ef_tracker_set_robust(EfTracker *t, int on) { t->robust = on != 0; }
int ef_tracker_robust(const EfTracker *t) { return t->robust; }

double ef_asm_robust_weight(const EfTracker *t, double point_cost)
{
    double r = point_cost / (3.0 * t->cost_ref);
    return 1 / (1 + r * r);
}
int ef_tracker_has_refine(const EfTracker *t) { return t->have_rf; }
EfFitMode ef_tracker_fit_mode(const EfTracker *t) { return t->mode; }
int ef_tracker_n_modes(const EfTracker *t) { return t->t; }
const double *ef_tracker_mean(const EfTracker *t) { return t->mean; }
double ef_tracker_ref_size(const EfTracker *t) { return t->ref_size; }
