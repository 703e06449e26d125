/* emofap tracker: multi-resolution ASM search with the BTSM (or clamped-mode) shape update and
 * the pinned-point refit (detection: detect.c, tracking: track.c, quality: calibrate.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "core/stats.h"
#include "tracker/fit_internal.h"
#include "tracker/refine_internal.h"
#include "tracker/shapemodel_internal.h"
#include "tracker/validator_internal.h"

#define SIGMA2_FLOOR 0.05 /* model-frame px^2 */
#define ROBUST_K 2.0      /* robust weight 1/2 at ROBUST_K x the fit's median match cost */

/* The brow ends (17, 21, 22, 26) are searched along the brow too: their 1-D profiles run
 * across the brow, so nothing else moves them along it (the London stills' brows scattered most
 * there). BROW_ALONG steps each way; 2 and 3 were worse (docs/tracker.md, "Brow ends"). */
#define BROW_ALONG 1
static int brow_end(int i) { return i == 17 || i == 21 || i == 22 || i == 26; }
static int brow_inner_end(int i) { return i == 21 || i == 22; }

/* The profile costs of the 2m+1 normal offsets of the strip at (x, y) into cost; the best index. */
static int search_line(const EfTracker *t, EfPyr *pyr, double x, double y, double nx, double ny, double scale,
                       int level, const double *mu, const double *ic, double *cost, int *best)
{
    int plen = ef_asm_plen(t), m = t->search;
    double g[2 * (EF_ASM_MAX_PLEN + 16) + 1];
    int rc = ef_profile_strip(pyr, x, y, nx, ny, scale, level, t->half, m, g);
    if (rc < 0) return rc;
    ef_profile_costs(g, 2 * m + 1, plen, t->profile_eps, mu, ic, cost);
    *best = 0;
    for (int c = 1; c <= 2 * m; c++)
        if (cost[c] < cost[*best]) *best = c;
    return 0;
}

/* Profile search at one level: for every point, the displacement along its normal that
 * minimises the Mahalanobis distance (the brow ends: also BROW_ALONG steps along the brow; with
 * EF_ASM_OUTER_BROW_ALONG the outer ends only); targets y; returns the number of points that moved
 * by more than half the search range (0 = converged), or a negative error. */
/* The level's profile statistics of point i: the model's, or with manual the hand-annotated
 * stills' (points below EF_ASM_MANP, when the model has them). */
static void point_profiles(const EfTracker *t, int level, int i, int manual, const double **mu, const double **ic)
{
    const size_t plen = (size_t)ef_asm_plen(t);
    size_t o = (size_t)level * EF_SHAPE_N + (size_t)i;
    if (manual && t->have_manual && i < EF_ASM_MANP) {
        o = (size_t)level * EF_ASM_MANP + (size_t)i;
        *mu = t->man_pmean + o * plen, *ic = t->man_picov + o * plen * plen;
        return;
    }
    *mu = t->pmean + o * plen, *ic = t->picov + o * plen * plen;
}

static int search_level(const EfTracker *t, EfPyr *pyr, const double *xy, int level, const unsigned char *skip,
                        int opts, double *y, double *bcost)
{
    int plen = ef_asm_plen(t), m = t->search, far = 0;
    double nx[EF_SHAPE_N], ny[EF_SHAPE_N];
    double scale = ef_profile_scale(xy), step = scale * (double)(1 << level);
    ef_profile_normals(xy, nx, ny);
    double cost[64], ck[64];
    for (int i = 0; i < EF_SHAPE_N; i++) {
        y[2 * i] = xy[2 * i];
        y[2 * i + 1] = xy[2 * i + 1];
        if (skip && skip[i]) continue;
        const double *mu, *ic;
        point_profiles(t, level, i, (opts & EF_ASM_BROW_PROFILES) && i >= 17, &mu, &ic);
        int best, bk, rc, along = 0;
        if ((rc = search_line(t, pyr, xy[2 * i], xy[2 * i + 1], nx[i], ny[i], scale, level, mu, ic, cost, &best)) < 0)
            return rc;
        int along_ok = brow_end(i) && !((opts & EF_ASM_OUTER_BROW_ALONG) && brow_inner_end(i));
        for (int k = -BROW_ALONG; along_ok && k <= BROW_ALONG; k++) { /* the tangent is (ny, -nx) */
            if (!k) continue;
            if ((rc = search_line(t, pyr, xy[2 * i] + k * step * ny[i], xy[2 * i + 1] - k * step * nx[i], nx[i], ny[i],
                                  scale, level, mu, ic, ck, &bk)) < 0)
                return rc;
            if (ck[bk] < cost[best]) {
                memcpy(cost, ck, sizeof(double) * (size_t)(2 * m + 1));
                best = bk;
                along = k;
            }
        }
        double off = best - m;
        if (best > 0 && best < 2 * m) { /* parabolic sub-sample refinement */
            double a = cost[best - 1], b = cost[best], c = cost[best + 1], den = a - 2 * b + c;
            if (den > 1e-12) off += 0.5 * (a - c) / den;
        }
        if (fabs(off) > 0.5 * m) far++;
        if (bcost) bcost[i] = cost[best] / plen;
        y[2 * i] += off * step * nx[i] + along * step * ny[i];
        y[2 * i + 1] += off * step * ny[i] - along * step * nx[i];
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
        ef_profile_normalise(g, plen, t->profile_eps, v);
        double c = ef_profile_mahal(v, t->pmean + (size_t)i * plen, t->picov + (size_t)i * plen * plen, plen);
        if (pc) pc[i] = c / plen;
        sum += c;
    }
    *out = sum / EF_SHAPE_N / plen;
    return 0;
}

/* The shape model a fit updates with: the model's own (every fit) or its frontal one (the
 * frontal polish, below). */
typedef struct {
    const double *mean, *phi, *lambda;
    int t;
    double resid_var;
} ShapeModel;

static ShapeModel own_model(const EfTracker *t) { return (ShapeModel){t->mean, t->phi, t->lambda, t->t, t->resid_var}; }
static ShapeModel front_model(const EfTracker *t)
{
    return (ShapeModel){t->front_mean, t->front_phi, t->front_lambda, t->front_t, t->front_resid};
}

/* Shape update: given image targets y and per-point noise (NULL = isotropic, estimated),
 * finds pose T and shape parameters; writes the new image shape to xy and b to b.
 * pinned != NULL uses the general BTSM posterior with residual freedom (pinned refit). */
static int update_shape(const EfTracker *t, const ShapeModel *sm, const double *y, const unsigned char *pinned,
                        double *xy, double *b, double *d2)
{
    int d = EF_ASM_D, n = EF_SHAPE_N, tm = sm->t;
    double xm[EF_ASM_D], ym[EF_ASM_D], r[EF_ASM_D], xhat[EF_ASM_D], w[EF_SHAPE_N], noise[EF_SHAPE_N];
    EfSim T;
    int rc;
    for (int i = 0; i < n; i++) w[i] = 1.0; /* pose from all points alike: the pins act through the posterior */
    for (int it = 0; it < 3; it++) {
        for (int k = 0; k < d; k++) {
            double s = 0;
            for (int j = 0; j < tm; j++) s += sm->phi[k * tm + j] * b[j];
            xm[k] = sm->mean[k] + s;
        }
        if (pinned && it > 0) {
            for (int k = 0; k < d; k++) xm[k] = sm->mean[k] + xhat[k];
        }
        if ((rc = ef_sim_fit(xm, y, w, n, &T)) < 0) return rc;
        EfSim Ti = ef_sim_inverse(&T);
        ef_sim_apply(&Ti, y, n, ym);
        for (int k = 0; k < d; k++) r[k] = ym[k] - sm->mean[k];
        /* sigma^2 from the residual outside the mode subspace (all points, pinned ones too) */
        double c[64], rr = 0, cc = 0;
        for (int j = 0; j < tm; j++) {
            double s = 0;
            for (int k = 0; k < d; k++) s += sm->phi[k * tm + j] * r[k];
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
            if ((rc = ef_btsm_posterior(r, sm->phi, sm->lambda, d, tm, sm->resid_var, noise, xhat, b)) < 0) return rc;
        } else if (t->mode == EF_FIT_CLAMP) {
            for (int j = 0; j < tm; j++) {
                double lim = 3.0 * sqrt(sm->lambda[j]);
                b[j] = c[j] > lim ? lim : c[j] < -lim ? -lim : c[j];
            }
        } else {
            for (int j = 0; j < tm; j++) b[j] = sm->lambda[j] / (sm->lambda[j] + sigma2) * c[j];
        }
    }
    /* final shape */
    for (int k = 0; k < d; k++) {
        if (pinned) {
            xm[k] = sm->mean[k] + xhat[k];
        } else {
            double s = 0;
            for (int j = 0; j < tm; j++) s += sm->phi[k * tm + j] * b[j];
            xm[k] = sm->mean[k] + s;
        }
    }
    if (!pinned && (rc = ef_sim_fit(xm, y, w, n, &T)) < 0) return rc;
    ef_sim_apply(&T, xm, n, xy);
    double s = 0;
    for (int j = 0; j < tm; j++) s += b[j] * b[j] / sm->lambda[j];
    *d2 = tm > 0 ? s / tm : 0;
    return 0;
}

/* Projects the image shape xy into the model: b = posterior coefficients (BTSM, no image). */
static int init_params(const EfTracker *t, const ShapeModel *sm, const double *xy, double *b)
{
    memset(b, 0, sizeof(double) * (size_t)sm->t);
    double tmp[EF_ASM_D], d2;
    return update_shape(t, sm, xy, NULL, tmp, b, &d2);
}

/* Robust (M-estimator) weights of the searched points from their best match costs bc:
 * w_i = 1 / (1 + (bc_i / (ROBUST_K * median bc))^2), Cauchy weights with this fit's own median
 * cost as the scale (IRLS with a robust scale estimate: the scale follows the camera, which
 * the training cost does not). */
static void robust_weights(const double *bc, double *w)
{
    double tmp[EF_SHAPE_N];
    memcpy(tmp, bc, sizeof tmp);
    qsort(tmp, EF_SHAPE_N, sizeof(double), ef_stats_cmp_double);
    double scale = ROBUST_K * tmp[EF_SHAPE_N / 2] + 1e-9;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double r = bc[i] / scale;
        w[i] = 1 / (1 + r * r);
    }
}

static int iters_for_level(int level) { return level == 0 ? 2 : 6; }
#define FRONT_ITERS 2 /* iterations of the frontal polish at the level where it starts (its cost) */

/* One search iteration at a level: profile search, the robust weights or the pins, the shape
 * update with model sm; returns the number of points that moved far (or a negative error). */
static int iterate(const EfTracker *t, const ShapeModel *sm, EfPyr *pyr, double *xy, int level,
                   const unsigned char *pinned, const double *pins, int opts, double *b, double *d2)
{
    double bc[EF_SHAPE_N], y[EF_ASM_D];
    int far = search_level(t, pyr, xy, level, pinned, opts, y, bc), rc, robust = opts & EF_ASM_ROBUST;
    if (far < 0) return far;
    if (robust && !pinned) { /* M-estimator weights on the match costs (robust_weights): a poorly
                              * matched point's target is pulled to the current shape, the EM step
                              * of the weighted least-squares fit */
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
    if ((rc = update_shape(t, sm, y, pinned, xy, b, d2)) < 0) return rc;
    return far;
}

double ef_asm_yaw_proxy(const double *xy)
{
    double ex = xy[2 * 45] - xy[2 * 36], ey = xy[2 * 45 + 1] - xy[2 * 36 + 1];
    double mx = 0.5 * (xy[2 * 45] + xy[2 * 36]), my = 0.5 * (xy[2 * 45 + 1] + xy[2 * 36 + 1]);
    double e2 = ex * ex + ey * ey;
    return e2 > 0 ? ((xy[2 * 30] - mx) * ex + (xy[2 * 30 + 1] - my) * ey) / e2 : 0;
}

/* opts: EF_ASM_ROBUST = M-estimator point weights in the search (ef_tracker_set_robust; passed,
 * not read from t, so that fitting never writes to a model other threads may share), and
 * EF_ASM_OUTER_BROW_ALONG (fit_internal.h). */
int ef_asm_fit_xy(const EfTracker *t, EfPyr *pyr, double *xy, int first_level, const unsigned char *pinned,
                  EfFitInfo *info, int opts)
{
    double b[64], d2 = 0;
    int rc, iters = 0;
    ShapeModel own = own_model(t);
    if (first_level < 0 || first_level >= t->n_levels) first_level = t->n_levels - 1;
    if (!pinned) {
        if ((rc = init_params(t, &own, xy, b)) < 0) return rc;
    } else {
        memset(b, 0, sizeof b);
    }
    double pins[EF_ASM_D];
    memcpy(pins, xy, sizeof pins);
    /* the frontal polish: a face the model has fitted nearly frontal by the end of level sw is
     * searched again from there with the frontal shape model (the turn-aware model's yaw freedom
     * lets the outline drift on frontal faces; docs/tracker.md, "Frontal polish") */
    int sw = -1; /* the level after which the shape model may switch */
    if (!pinned && t->have_front && !t->no_front) sw = t->front_levels - 1 < first_level ? t->front_levels - 1 : first_level;
    ShapeModel fm = front_model(t);
    const ShapeModel *sm = &own;
    for (int level = first_level; level >= 0; level--) {
        for (int pass = 0; pass < 2; pass++) {
            int cap = pass ? FRONT_ITERS : iters_for_level(level);
            for (int it = 0; it < cap; it++) {
                int far = iterate(t, sm, pyr, xy, level, pinned, pins, opts, b, &d2);
                if (far < 0) return far;
                iters++;
                if (far <= EF_SHAPE_N / 20) break;
            }
            if (pass || level != sw || sm == &fm || !(fabs(ef_asm_yaw_proxy(xy)) < t->front_yaw)) break;
            sm = &fm; /* switch, and search this level again with it */
            if ((rc = init_params(t, sm, xy, b)) < 0) return rc;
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
            if (t->rf_jaw_global > 0) /* an adapted model: the jaw part is generic (adapt.c) */
                for (int k = 0; k < 34; k++) xr[k] = t->rf_jaw_global * xy[k] + (1 - t->rf_jaw_global) * xr[k];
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
            const double w = ef_asm_robust_weight(t, info->point_cost[i]);
            sw += w;
            swc += w * info->point_cost[i];
        }
        info->cost_robust = sw > 0 ? swc / sw : info->cost;
        ef_val_point_conf(xy, info->point_cost, t->cost_ref, info->point_conf); /* pooled over a neighbourhood */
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
        info->jaw_edge = ef_val_jaw_edge(pyr->px[0], pyr->w[0], pyr->h[0], xy); /* a quality term (validator.c) */
        ef_asm_set_quality(t, info);
        info->status = EF_TRACK_FIT;
    }
    return 0;
}

/* An 8-bit gray image of at least min_size x min_size pixels. */
int ef_asm_check_gray(const EfImage *gray, int min_size)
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
    ef_asm_shape_to_xy(shape, xy);
    for (int k = 0; k < EF_ASM_D; k++)
        if (!(fabs(xy[k]) <= 1e6)) return ef_error_set(EF_ERR_RANGE, "tracker: start shape lies beyond 1e6 px");
    double rms = ef_profile_scale(xy) * EF_ASM_REF_RMS;
    if (!(rms >= 1.0))
        return ef_error_set(EF_ERR_RANGE, "tracker: start shape is degenerate (RMS radius %.3g px)", rms);
    return 0;
}

int ef_asm_fit_image(const EfTracker *t, const EfImage *gray, EfShape *shape, int first_level, EfFitInfo *info,
                     int robust)
{
    int rc;
    if ((rc = ef_asm_check_gray(gray, 2)) < 0) return rc;
    if ((rc = check_start(shape)) < 0) return rc;
    double xy[EF_ASM_D];
    ef_asm_shape_to_xy(shape, xy);
    EfPyr pyr;
    ef_pyr_init(&pyr, ef_image_u8(gray), gray->width, gray->height);
    EfFitInfo tmp;
    rc = ef_asm_fit_xy(t, &pyr, xy, first_level, NULL, info ? info : &tmp, robust);
    ef_pyr_free(&pyr);
    if (rc == 0) ef_asm_xy_to_shape(xy, shape);
    return rc;
}

int ef_tracker_fit(const EfTracker *t, const EfImage *gray, EfShape *shape, int first_level, EfFitInfo *info)
{
    return ef_asm_fit_image(t, gray, shape, first_level, info, t->robust);
}

int ef_tracker_refit_pinned(const EfTracker *t, const EfImage *gray, EfShape *shape, const unsigned char *pinned,
                            EfFitInfo *info)
{
    int rc, np = 0;
    if ((rc = check_start(shape)) < 0) return rc;
    for (int i = 0; i < EF_SHAPE_N; i++) np += pinned[i] != 0;
    double xy[EF_ASM_D], y[EF_ASM_D], b[64], d2;
    ef_asm_shape_to_xy(shape, xy);
    if (!gray) {
        memcpy(y, xy, sizeof y);
        memset(b, 0, sizeof b);
        ShapeModel own = own_model(t);
        if ((rc = update_shape(t, &own, y, np ? pinned : NULL, xy, b, &d2)) < 0) return rc;
        if (info) {
            memset(info, 0, sizeof *info);
            info->shape_d2 = d2;
            info->quality = 1;
        }
        ef_asm_xy_to_shape(xy, shape);
        return 0;
    }
    if ((rc = ef_asm_check_gray(gray, 2)) < 0) return rc;
    EfPyr pyr;
    ef_pyr_init(&pyr, ef_image_u8(gray), gray->width, gray->height);
    EfFitInfo tmp;
    rc = ef_asm_fit_xy(t, &pyr, xy, t->n_levels > 1 ? 1 : 0, np ? pinned : NULL, info ? info : &tmp, t->robust);
    ef_pyr_free(&pyr);
    if (rc == 0) ef_asm_xy_to_shape(xy, shape);
    return rc;
}

void ef_tracker_set_fit_mode(EfTracker *t, EfFitMode mode) { t->mode = mode; }
void ef_tracker_set_refine(EfTracker *t, int on) { t->no_rf = !on; }
void ef_tracker_set_polish(EfTracker *t, int on) { t->no_front = !on; }
int ef_tracker_has_polish(const EfTracker *t) { return t->have_front; }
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

/* Points first .. first+n-1 of xy moved to their best level-0 profile match within +-range
 * samples along the normal (parabolic sub-sample refinement, within +-(range + 0.5)); no shape
 * update. The normals are those of xy before any point moves. */
int ef_asm_point_step(const EfTracker *t, EfPyr *pyr, double *xy, int first, int n, int range, int manual)
{
    double nx[EF_SHAPE_N], ny[EF_SHAPE_N], cost[64];
    double scale = ef_profile_scale(xy);
    int m = t->search, best;
    if (range > m - 1) range = m - 1; /* the parabola needs a neighbour on each side */
    ef_profile_normals(xy, nx, ny);
    for (int i = first; i < first + n; i++) {
        const double *mu, *ic;
        point_profiles(t, 0, i, manual, &mu, &ic);
        int rc = search_line(t, pyr, xy[2 * i], xy[2 * i + 1], nx[i], ny[i], scale, 0, mu, ic, cost, &best);
        if (rc < 0) return rc;
        int b = m - range;
        for (int c = m - range; c <= m + range; c++)
            if (cost[c] < cost[b]) b = c;
        double off = b - m, den = cost[b - 1] - 2 * cost[b] + cost[b + 1];
        if (den > 1e-12) off += 0.5 * (cost[b - 1] - cost[b + 1]) / den;
        if (off > range + 0.5) off = range + 0.5;
        if (off < -range - 0.5) off = -range - 0.5;
        xy[2 * i] += off * scale * nx[i];
        xy[2 * i + 1] += off * scale * ny[i];
    }
    return 0;
}

/* Jaw prior (ef_tracker_detect's profile step; docs/tracker.md, "Jaw prior"). */

double ef_asm_mahal_clamp(const double cov[3], double *ux, double *uy, double kmax)
{
    double det = cov[0] * cov[2] - cov[1] * cov[1];
    if (!(det > 0)) return 0; /* no spread known: nothing to say about the point */
    double m = sqrt(fmax(0, (cov[2] * *ux * *ux - 2 * cov[1] * *ux * *uy + cov[0] * *uy * *uy) / det));
    if (m > kmax) {
        *ux *= kmax / m;
        *uy *= kmax / m;
    }
    return m;
}

/* The inner face: the points that place the jaw's frame (every point the jaw part does not move
 * but the brows, which a fringe can take: docs/tracker.md, "The stills on every fold"). */
#define JAW_FRAME_FIRST 27
#define JAW_FRAME_N (EF_SHAPE_N - JAW_FRAME_FIRST)

void ef_asm_jaw_spread(const double *mean, const double *phi, const double *lambda, int t, double rv, double cov[17][3])
{
    /* to first order the aligned jaw of mean + d is mean_J + d_J - G_J theta, where theta (scale,
     * rotation, shift about the inner face's centroid c) is the least-squares similarity of d on
     * the inner face, theta = (G_I^T G_I)^-1 G_I^T d_I; G_I^T G_I = diag(S, S, n, n) about c */
    double cx = 0, cy = 0, S = 0;
    for (int i = JAW_FRAME_FIRST; i < EF_SHAPE_N; i++) cx += mean[2 * i] / JAW_FRAME_N, cy += mean[2 * i + 1] / JAW_FRAME_N;
    for (int i = JAW_FRAME_FIRST; i < EF_SHAPE_N; i++) {
        double x = mean[2 * i] - cx, y = mean[2 * i + 1] - cy;
        S += x * x + y * y;
    }
    for (int j = 0; j < 17; j++) { /* rv I: I + G_j diag(1/S, 1/S, 1/n, 1/n) G_j^T is isotropic */
        double x = mean[2 * j] - cx, y = mean[2 * j + 1] - cy, r = rv * (1 + (x * x + y * y) / S + 1.0 / JAW_FRAME_N);
        cov[j][0] = r;
        cov[j][1] = 0;
        cov[j][2] = r;
    }
    for (int k = 0; k < t; k++) {
        double th[4] = {0};
        for (int i = JAW_FRAME_FIRST; i < EF_SHAPE_N; i++) {
            double x = mean[2 * i] - cx, y = mean[2 * i + 1] - cy;
            double dx = phi[(size_t)(2 * i) * t + k], dy = phi[(size_t)(2 * i + 1) * t + k];
            th[0] += (x * dx + y * dy) / S;
            th[1] += (-y * dx + x * dy) / S;
            th[2] += dx / JAW_FRAME_N;
            th[3] += dy / JAW_FRAME_N;
        }
        for (int j = 0; j < 17; j++) {
            double x = mean[2 * j] - cx, y = mean[2 * j + 1] - cy;
            double ex = phi[(size_t)(2 * j) * t + k] - (th[0] * x - th[1] * y + th[2]);
            double ey = phi[(size_t)(2 * j + 1) * t + k] - (th[1] * x + th[0] * y + th[3]);
            cov[j][0] += lambda[k] * ex * ex;
            cov[j][1] += lambda[k] * ex * ey;
            cov[j][2] += lambda[k] * ey * ey;
        }
    }
}

int ef_asm_jaw_prior(const EfTracker *t, EfPyr *pyr, double *xy, double kmax, int range, int manual, int *n_moved)
{
    const double *mean = t->mean, *phi = t->phi, *lambda = t->lambda;
    int tm = t->t, plen = ef_asm_plen(t), rc;
    double rv = t->resid_var;
    if (t->have_front) { /* the annotated shapes without the head-turned copies: stills are frontal */
        mean = t->front_mean;
        phi = t->front_phi;
        lambda = t->front_lambda;
        tm = t->front_t;
        rv = t->front_resid;
    }
    if (n_moved) *n_moved = 0;
    double cov[17][3];
    ef_asm_jaw_spread(mean, phi, lambda, tm, rv, cov);
    EfSim T;
    if ((rc = ef_sim_fit(xy + 2 * JAW_FRAME_FIRST, mean + 2 * JAW_FRAME_FIRST, NULL, JAW_FRAME_N, &T)) < 0) return rc;
    EfSim Ti = ef_sim_inverse(&T);
    double nx[EF_SHAPE_N], ny[EF_SHAPE_N], scale = ef_profile_scale(xy), out[34];
    ef_profile_normals(xy, nx, ny);
    if (range > 15) range = 15; /* ef_profile_strip's buffer */
    memcpy(out, xy, sizeof out);
    for (int j = 0; j < 17; j++) {
        double z[2], p[2];
        ef_sim_apply(&T, xy + 2 * j, 1, z);
        double ux = z[0] - mean[2 * j], uy = z[1] - mean[2 * j + 1];
        if (!(ef_asm_mahal_clamp(cov[j], &ux, &uy, kmax) > kmax)) continue;
        z[0] = mean[2 * j] + ux;
        z[1] = mean[2 * j + 1] + uy;
        ef_sim_apply(&Ti, z, 1, p); /* the bound's point on the way to the mean */
        out[2 * j] = p[0];
        out[2 * j + 1] = p[1];
        if (n_moved) (*n_moved)++;
        if (range <= 0) continue;
        /* the best level-0 profile match along the normal among the positions within the bound */
        const double *mu, *ic;
        point_profiles(t, 0, j, manual, &mu, &ic);
        double g[2 * (EF_ASM_MAX_PLEN + 16) + 1], v[EF_ASM_MAX_PLEN], best = HUGE_VAL;
        if ((rc = ef_profile_strip(pyr, p[0], p[1], nx[j], ny[j], scale, 0, t->half, range, g)) < 0) return rc;
        for (int c = -range; c <= range; c++) {
            double q[2] = {p[0] + c * scale * nx[j], p[1] + c * scale * ny[j]}, zq[2];
            ef_sim_apply(&T, q, 1, zq);
            double qx = zq[0] - mean[2 * j], qy = zq[1] - mean[2 * j + 1];
            if (c && ef_asm_mahal_clamp(cov[j], &qx, &qy, kmax) > kmax) continue;
            ef_profile_normalise(g + (c + range), plen, t->profile_eps, v);
            double cost = ef_profile_mahal(v, mu, ic, plen);
            if (cost < best) {
                best = cost;
                out[2 * j] = q[0];
                out[2 * j + 1] = q[1];
            }
        }
    }
    memcpy(xy, out, sizeof out);
    return 0;
}
