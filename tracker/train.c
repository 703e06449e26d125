/* emofap tracker: training (GPA, PCA, mirrored gradient-profile statistics, box regression). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/linalg.h"
#include "tracker/asm_internal.h"
#include "tracker/profile.h"
#include "tracker/shapemodel.h"

#define TR_LEVELS 3
#define TR_HALF 6
#define TR_SEARCH 3
#define TR_REF_SIZE 80.0

struct EfTrackerTrainer {
    EfTrackerTrainParams p;
    int n_added;
    int n, cap;           /* shapes (with mirrors) */
    double *shapes;       /* n x 136 */
    double *sum, *sum2;   /* TR_LEVELS x 68 x plen, x plen^2 */
    long count;           /* profile samples per point */
    int nb, capb;         /* box samples */
    double *boxes;        /* nb x 7: x y w h rms cx cy */
    EfCvCascade *cascade;
};

void ef_tracker_train_params_default(EfTrackerTrainParams *p)
{
    p->mirror = 1;
    p->var_frac = 0.98;
    p->max_modes = 24;
    p->cascade = EF_TRACKER_DEFAULT_CASCADE;
}

EfTrackerTrainer *ef_tracker_trainer_new(const EfTrackerTrainParams *params)
{
    EfTrackerTrainer *tr = ef_calloc(1, sizeof *tr);
    if (!tr) return NULL;
    if (params) tr->p = *params;
    else ef_tracker_train_params_default(&tr->p);
    if (tr->p.max_modes < 1 || tr->p.max_modes > 60) tr->p.max_modes = 24;
    if (!(tr->p.var_frac > 0 && tr->p.var_frac <= 1)) tr->p.var_frac = 0.98;
    int plen = 2 * TR_HALF + 1;
    tr->sum = ef_calloc((size_t)TR_LEVELS * EF_SHAPE_N * plen, sizeof(double));
    tr->sum2 = ef_calloc((size_t)TR_LEVELS * EF_SHAPE_N * plen * plen, sizeof(double));
    if (!tr->sum || !tr->sum2) goto fail;
    if (tr->p.cascade && tr->p.cascade[0]) {
        tr->cascade = ef_cv_cascade_load(tr->p.cascade);
        if (!tr->cascade) goto fail;
    }
    return tr;
fail:
    ef_tracker_trainer_free(tr);
    return NULL;
}

void ef_tracker_trainer_free(EfTrackerTrainer *tr)
{
    if (!tr) return;
    free(tr->shapes);
    free(tr->sum);
    free(tr->sum2);
    free(tr->boxes);
    ef_cv_cascade_free(tr->cascade);
    free(tr);
}

int ef_tracker_trainer_count(const EfTrackerTrainer *tr) { return tr->n_added; }

static int push_shape(EfTrackerTrainer *tr, const double *xy)
{
    if (tr->n == tr->cap) {
        int nc = tr->cap ? tr->cap * 2 : 256;
        double *p = ef_realloc_array(tr->shapes, (size_t)nc * EF_ASM_D, sizeof(double));
        if (!p) return EF_ERR_NOMEM;
        tr->shapes = p;
        tr->cap = nc;
    }
    memcpy(tr->shapes + (size_t)tr->n * EF_ASM_D, xy, EF_ASM_D * sizeof(double));
    tr->n++;
    return 0;
}

static int add_profiles(EfTrackerTrainer *tr, const uint8_t *px, int w, int h, const double *xy)
{
    int plen = 2 * TR_HALF + 1, rc = 0;
    double nx[EF_SHAPE_N], ny[EF_SHAPE_N], g[EF_ASM_MAX_PLEN + 2], v[EF_ASM_MAX_PLEN];
    double scale = ef_profile_scale(xy);
    ef_profile_normals(xy, nx, ny);
    EfPyr pyr;
    ef_pyr_init(&pyr, px, w, h);
    for (int l = 0; l < TR_LEVELS; l++)
        for (int i = 0; i < EF_SHAPE_N; i++) {
            if ((rc = ef_profile_strip(&pyr, xy[2 * i], xy[2 * i + 1], nx[i], ny[i], scale, l, TR_HALF, 0, g)) < 0)
                goto done;
            ef_profile_normalise(g, plen, v);
            double *s = tr->sum + ((size_t)l * EF_SHAPE_N + i) * plen;
            double *s2 = tr->sum2 + ((size_t)l * EF_SHAPE_N + i) * plen * plen;
            for (int a = 0; a < plen; a++) {
                s[a] += v[a];
                for (int b = 0; b < plen; b++) s2[a * plen + b] += v[a] * v[b];
            }
        }
    tr->count++;
done:
    ef_pyr_free(&pyr);
    return rc;
}

static int add_box(EfTrackerTrainer *tr, const uint8_t *px, int w, int h, const double *xy)
{
    if (!tr->cascade) return 0;
    EfRect r[8];
    int n = 0, rc = ef_cv_cascade_detect(tr->cascade, px, w, h, 0, r, 8, &n);
    if (rc < 0) return rc;
    double cx = 0, cy = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        cx += xy[2 * i];
        cy += xy[2 * i + 1];
    }
    cx /= EF_SHAPE_N;
    cy /= EF_SHAPE_N;
    double rms = ef_profile_scale(xy) * EF_ASM_REF_RMS;
    for (int k = 0; k < n; k++) {
        /* the box that contains the shape centroid and has a plausible size */
        if (cx < r[k].x || cx > r[k].x + r[k].w || cy < r[k].y || cy > r[k].y + r[k].h) continue;
        double ratio = rms / r[k].w;
        if (ratio < 0.15 || ratio > 0.8) continue;
        if (tr->nb == tr->capb) {
            int nc = tr->capb ? tr->capb * 2 : 128;
            double *p = ef_realloc_array(tr->boxes, (size_t)nc * 7, sizeof(double));
            if (!p) return EF_ERR_NOMEM;
            tr->boxes = p;
            tr->capb = nc;
        }
        double *b = tr->boxes + (size_t)tr->nb * 7;
        b[0] = r[k].x;
        b[1] = r[k].y;
        b[2] = r[k].w;
        b[3] = r[k].h;
        b[4] = rms;
        b[5] = cx;
        b[6] = cy;
        tr->nb++;
        break;
    }
    return 0;
}

int ef_tracker_trainer_add(EfTrackerTrainer *tr, const EfImage *gray, const EfShape *shape)
{
    if (!gray || gray->type != EF_PIX_U8 || gray->channels != 1)
        return ef_error_set(EF_ERR_RANGE, "train-tracker: expected an 8-bit gray image");
    int w = gray->width, h = gray->height, rc = 0;
    double xy[EF_ASM_D], mxy[EF_ASM_D];
    if (w < 32 || h < 32) return ef_error_set(EF_ERR_RANGE, "train-tracker: image %dx%d is smaller than 32x32", w, h);
    if (!ef_shape_is_finite(shape)) return ef_error_set(EF_ERR_RANGE, "train-tracker: shape is not finite");
    double x0, y0, x1, y1;
    ef_shape_bbox(shape, &x0, &y0, &x1, &y1);
    if (x0 < -0.05 * w || y0 < -0.05 * h || x1 > 1.05 * w || y1 > 1.05 * h)
        return ef_error_set(EF_ERR_RANGE, "train-tracker: shape lies outside the %dx%d image", w, h);
    if (ef_shape_interocular_outer(shape) < 10)
        return ef_error_set(EF_ERR_RANGE, "train-tracker: face too small (eye corners %.1f px apart)",
                            ef_shape_interocular_outer(shape));
    for (int i = 0; i < EF_SHAPE_N; i++) {
        xy[2 * i] = shape->x[i];
        xy[2 * i + 1] = shape->y[i];
    }
    const uint8_t *px = ef_image_u8(gray);
    uint8_t *flip = NULL;
    if ((rc = push_shape(tr, xy)) < 0) goto done;
    if ((rc = add_profiles(tr, px, w, h, xy)) < 0) goto done;
    if ((rc = add_box(tr, px, w, h, xy)) < 0) goto done;
    if (tr->p.mirror) {
        EfShape ms;
        ef_shape_mirror_shape(shape, (w - 1) / 2.0, &ms);
        for (int i = 0; i < EF_SHAPE_N; i++) {
            mxy[2 * i] = ms.x[i];
            mxy[2 * i + 1] = ms.y[i];
        }
        flip = ef_malloc_array((size_t)w * h, 1);
        if (!flip) {
            rc = EF_ERR_NOMEM;
            goto done;
        }
        for (int yy = 0; yy < h; yy++)
            for (int xx = 0; xx < w; xx++) flip[(size_t)yy * w + xx] = px[(size_t)yy * w + (w - 1 - xx)];
        if ((rc = push_shape(tr, mxy)) < 0) goto done;
        if ((rc = add_profiles(tr, flip, w, h, mxy)) < 0) goto done;
    }
    tr->n_added++;
done:
    free(flip);
    return rc;
}

int ef_asm_alloc(EfTracker *t)
{
    int plen = ef_asm_plen(t);
    t->phi = ef_calloc((size_t)EF_ASM_D * (t->t > 0 ? t->t : 1), sizeof(double));
    t->lambda = ef_calloc((size_t)(t->t > 0 ? t->t : 1), sizeof(double));
    t->pmean = ef_calloc((size_t)t->n_levels * EF_SHAPE_N * plen, sizeof(double));
    t->picov = ef_calloc((size_t)t->n_levels * EF_SHAPE_N * plen * plen, sizeof(double));
    if (!t->phi || !t->lambda || !t->pmean || !t->picov) return EF_ERR_NOMEM;
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

EfTracker *ef_tracker_trainer_finish(EfTrackerTrainer *tr)
{
    if (tr->n_added < 4) {
        ef_error_set(EF_ERR_RANGE, "train-tracker: need at least 4 annotated images, got %d", tr->n_added);
        return NULL;
    }
    int m = tr->n, plen = 2 * TR_HALF + 1, tmax = tr->p.max_modes, rc = 0;
    EfTracker *t = ef_calloc(1, sizeof *t);
    double *aligned = ef_malloc_array((size_t)m * EF_ASM_D, sizeof(double));
    double *phi = ef_malloc_array((size_t)EF_ASM_D * tmax, sizeof(double));
    double *lam = ef_malloc_array((size_t)tmax, sizeof(double));
    double *cov = ef_malloc_array((size_t)plen * plen, sizeof(double));
    double *tmpv = ef_malloc_array((size_t)(tr->nb > 0 ? tr->nb : 1), sizeof(double));
    if (!t || !aligned || !phi || !lam || !cov || !tmpv) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    t->n_levels = TR_LEVELS;
    t->half = TR_HALF;
    t->search = TR_SEARCH;
    t->ref_size = TR_REF_SIZE;
    t->mode = EF_FIT_BTSM;
    if ((rc = ef_gpa(tr->shapes, m, EF_SHAPE_N, TR_REF_SIZE, aligned, t->mean)) < 0) goto done;
    if ((rc = ef_pca(aligned, m, EF_ASM_D, t->mean, tr->p.var_frac, tmax, phi, lam, &t->t, &t->resid_var)) < 0)
        goto done;
    if ((rc = ef_asm_alloc(t)) < 0) goto done;
    for (int k = 0; k < EF_ASM_D; k++)
        for (int j = 0; j < t->t; j++) t->phi[k * t->t + j] = phi[k * tmax + j];
    memcpy(t->lambda, lam, (size_t)t->t * sizeof(double));
    /* profile statistics: mean and regularised inverse covariance; expected_cost is the mean
     * training cost at the true points, sum_i tr(S_i (S_i + r I)^-1) / plen / 68 */
    double expected_cost = 0;
    for (int l = 0; l < TR_LEVELS; l++)
        for (int i = 0; i < EF_SHAPE_N; i++) {
            const double *s = tr->sum + ((size_t)l * EF_SHAPE_N + i) * plen;
            const double *s2 = tr->sum2 + ((size_t)l * EF_SHAPE_N + i) * plen * plen;
            double *mu = t->pmean + ((size_t)l * EF_SHAPE_N + i) * plen;
            double *ic = t->picov + ((size_t)l * EF_SHAPE_N + i) * plen * plen;
            double nn = (double)tr->count, tr_c = 0;
            for (int a = 0; a < plen; a++) mu[a] = s[a] / nn;
            for (int a = 0; a < plen; a++)
                for (int b = 0; b < plen; b++) cov[a * plen + b] = s2[a * plen + b] / nn - mu[a] * mu[b];
            for (int a = 0; a < plen; a++) tr_c += cov[a * plen + a];
            double reg = 0.05 * tr_c / plen + 1e-6;
            for (int a = 0; a < plen; a++) cov[a * plen + a] += reg;
            if ((rc = ef_linalg_cholesky(plen, cov)) < 0) goto done;
            for (int a = 0; a < plen * plen; a++) ic[a] = (a / plen == a % plen) ? 1.0 : 0.0;
            if ((rc = ef_linalg_cholesky_solve(plen, cov, plen, ic)) < 0) goto done;
            double tr_ic = 0;
            for (int a = 0; a < plen; a++) tr_ic += ic[a * plen + a];
            if (l == 0) expected_cost += (plen - reg * tr_ic) / plen / EF_SHAPE_N;
            for (int a = 0; a < plen; a++) /* symmetrise */
                for (int b = a + 1; b < plen; b++) ic[a * plen + b] = ic[b * plen + a] =
                    0.5 * (ic[a * plen + b] + ic[b * plen + a]);
        }
    /* box regression (medians of the ratios) */
    if (tr->nb >= 3) {
        for (int k = 0; k < tr->nb; k++) tmpv[k] = tr->boxes[k * 7 + 4] / tr->boxes[k * 7 + 2];
        t->box[0] = median(tmpv, tr->nb);
        for (int k = 0; k < tr->nb; k++) tmpv[k] = (tr->boxes[k * 7 + 5] - tr->boxes[k * 7]) / tr->boxes[k * 7 + 2];
        t->box[1] = median(tmpv, tr->nb);
        for (int k = 0; k < tr->nb; k++) tmpv[k] = (tr->boxes[k * 7 + 6] - tr->boxes[k * 7 + 1]) / tr->boxes[k * 7 + 3];
        t->box[2] = median(tmpv, tr->nb);
    } else { /* no detections: a generic frontal-face box */
        t->box[0] = 0.33;
        t->box[1] = 0.5;
        t->box[2] = 0.58;
    }
    /* cost calibration (thresholds measured in docs/tracker.md) */
    t->cost_ref = expected_cost;
    t->cost_fail = 2.5 * expected_cost;
    t->d2_fail = 6.0;
done:
    free(aligned);
    free(phi);
    free(lam);
    free(cov);
    free(tmpv);
    if (rc < 0) {
        ef_tracker_free(t);
        return NULL;
    }
    return t;
}

void ef_tracker_free(EfTracker *t)
{
    if (!t) return;
    free(t->phi);
    free(t->lambda);
    free(t->pmean);
    free(t->picov);
    ef_cv_cascade_free(t->cascade);
    free(t);
}
