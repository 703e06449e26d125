/* emofap tracker: face detection (dlib HOG or a cascade), the box -> shape regression, picking
 * and gating candidates (tracker.h; used by ef_tracker_detect and ef_tracker_track). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "tracker/fit_internal.h"
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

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

void ef_tracker_shape_from_box(const EfTracker *t, const double box[4], EfShape *shape)
{
    shape_from_box_k(t, t->box, box, shape);
}

void ef_asm_centre_size(const EfShape *s, double *cx, double *cy, double *sz)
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
    const double cost = t->robust && fi->cost_robust > 0 ? fi->cost_robust : fi->cost; /* as track.c's rules */
    if (!(cost <= 1.5 * t->cost_fail) || !(fi->shape_d2 <= t->d2_fail)) return 0;
    return !t->have_val || fi->val_score <= t->val_det;
}

/* 1 if the shape s is ef_asm_consistent with the last good track `last` (centre within half an eye
 * distance, eye distance within a factor 1.4). */
int ef_asm_consistent(const EfShape *s, const EfShape *last)
{
    double ax, ay, as, bx, by, bs;
    ef_asm_centre_size(s, &ax, &ay, &as);
    ef_asm_centre_size(last, &bx, &by, &bs);
    if (!(as > 0 && bs > 0)) return 0;
    double r = as / bs;
    return hypot(ax - bx, ay - by) < 0.5 * bs && r < 1.4 && r > 1 / 1.4;
}

/* Detection and fit of every candidate in roi; picks (among the plausible ones) the one nearest
 * `near` (when given) or the one the validator rates best (else the detector's first). With
 * `near` and gate, a candidate inconsistent with it is taken only when the validator rates it
 * clearly good (predicted NME under half its threshold). Returns 0, EF_ERR_NOFACE, or an error. */
int ef_asm_detect_pick(EfTracker *t, const EfImage *gray, const double *roi, const EfShape *near, int gate,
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
        ef_asm_shape_to_xy(&s, xy);
        if ((rc = ef_asm_fit_xy(t, &pyr, xy, -1, NULL, &fi, t->robust)) < 0) {
            ef_pyr_free(&pyr);
            return rc;
        }
        ef_asm_xy_to_shape(xy, &s);
        if (!plausible(t, &fi)) {
            n_implausible++;
            last_fi = fi;
            continue;
        }
        double key = k; /* detector order */
        if (near) {
            double ax, ay, as, bx, by, bsz;
            ef_asm_centre_size(&s, &ax, &ay, &as);
            ef_asm_centre_size(near, &bx, &by, &bsz);
            key = hypot(ax - bx, ay - by);
            if (gate && !ef_asm_consistent(&s, near) && !(t->have_val && fi.val_score < 0.5 * t->val_det)) continue;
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
        return ef_error_set(EF_ERR_NOFACE, "no face ef_asm_consistent with the track");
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
    if ((rc = ef_asm_check_gray(gray, 0)) < 0) return rc;
    if (gray->width < 32 || gray->height < 32)
        return ef_error_set(EF_ERR_NOFACE, "no face: image %dx%d is smaller than 32x32", gray->width, gray->height);
    return ef_asm_detect_pick(t, gray, NULL, NULL, 0, shape, box, info);
}
