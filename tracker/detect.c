/* emofap tracker: face detection (dlib HOG or a cascade), the box -> shape regression, picking
 * and gating candidates (tracker.h; used by ef_tracker_detect and ef_tracker_track). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "tracker/fit_internal.h"
#include "tracker/shapemodel_internal.h"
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

/* 1 when the detector in use is dlib's HOG (boxes with their own regression, box_hog). */
static int uses_hog(const EfTracker *t)
{
#ifdef EF_HAVE_DLIB
    return !t->use_cascade && t->have_box_hog;
#else
    (void)t;
    return 0;
#endif
}

/* Face boxes (x y w h) in roi (NULL = whole image), at most MAX_CAND: dlib HOG's (hog = 1) or
 * the cascade's (hog = 0; the default cascade is loaded when none was chosen). */
static int detect_boxes(EfTracker *t, const EfImage *gray, const double *roi, int hog, double *boxes, int *n)
{
    int rc;
    *n = 0;
#ifdef EF_HAVE_DLIB
    if (hog) {
        if (!t->hog && !(t->hog = ef_dlib_hog_new())) return ef_error_code();
        return ef_dlib_hog_detect(t->hog, ef_image_u8(gray), gray->width, gray->height, roi, 0, boxes, NULL, MAX_CAND,
                                  n);
    }
#endif
    (void)hog;
    if (!t->cascade && !(t->cascade = ef_cv_cascade_load(EF_TRACKER_DEFAULT_CASCADE))) return ef_error_code();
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

/* Rolled starts (ef_tracker_set_roll_starts): a box fit that is implausible, or whose predicted
 * error is over ROLL_GATE x the validator's detection threshold, is tried again from the box's
 * start rolled by -ROLL_START_DEG and +ROLL_START_DEG about its centre; the lowest profile cost of
 * the three is kept (xy, fi). The gate keeps them to doubtful fits: on the 32 box fits of the
 * London fold-0 stills the predicted error is at most 0.063 and on the upright clips' first frames
 * about 0.09, against a gate of 0.127 (0.5 x 0.255); on single_face rotated by 25 / 30 degrees it
 * is 0.19-0.23 / 0.23-0.25 (implausible at 30). +-30 found the rotated clip at 25, 30 and 40
 * degrees (+-25 too); docs/tracker.md, "Rolled starts". A rolled fit replaces the upright one
 * only when it is plausible and costs less; a rolled fit that fails is skipped. c0: the box's
 * upright start (fit_box's), xy and fi: the upright fit, replaced by a better rolled one. */
#define ROLL_START_DEG 30.0
#define ROLL_GATE 0.5
static void rolled_starts(const EfTracker *t, EfPyr *pyr, const double *c0, double *xy, EfFitInfo *fi)
{
    if (t->no_roll_starts || (plausible(t, fi) && !(t->have_val && fi->val_score > ROLL_GATE * t->val_det))) return;
    double cx = 0, cy = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) cx += c0[2 * i] / EF_SHAPE_N, cy += c0[2 * i + 1] / EF_SHAPE_N;
    for (int sgn = -1; sgn <= 1; sgn += 2) {
        const double a = sgn * ROLL_START_DEG * (3.14159265358979323846 / 180), c = cos(a), sn = sin(a);
        double xr[EF_ASM_D];
        for (int i = 0; i < EF_SHAPE_N; i++) {
            const double dx = c0[2 * i] - cx, dy = c0[2 * i + 1] - cy;
            xr[2 * i] = cx + c * dx - sn * dy;
            xr[2 * i + 1] = cy + sn * dx + c * dy;
        }
        EfFitInfo fr;
        if (ef_asm_fit_xy(t, pyr, xr, -1, NULL, &fr, t->robust) < 0) {
            ef_error_clear(); /* an extra start that fails leaves the upright fit standing */
            continue;
        }
        /* the gate opened because the fit was doubtful: a rolled fit must be a plausible face
         * too, not only a lower cost */
        if (plausible(t, &fr) && fr.cost < fi->cost) {
            memcpy(xy, xr, sizeof xr);
            *fi = fr;
        }
    }
}

/* The fit from one detector box (from the coarsest level). With multistart, the mean shape is
 * then placed at that fit's pose (least-squares similarity) and fitted again: the box regression
 * is a median over the training faces, and a box that sits a little high or wide on this face
 * starts the search where a wrong edge is nearer than the right one. Of the two fits the one
 * with the lower profile cost (the search's own objective) is kept. */
static int fit_box(const EfTracker *t, EfPyr *pyr, const double ratios[3], const double box[4], int multistart,
                   EfShape *s, EfFitInfo *fi)
{
    double xy[EF_ASM_D], xy2[EF_ASM_D], start[EF_ASM_D];
    EfFitInfo fi2;
    EfSim sim;
    int rc;
    shape_from_box_k(t, ratios, box, s);
    ef_asm_shape_to_xy(s, xy);
    memcpy(start, xy, sizeof start);
    if ((rc = ef_asm_fit_xy(t, pyr, xy, -1, NULL, fi, t->robust)) < 0) return rc;
    if (multistart && ef_sim_fit(t->mean, xy, NULL, EF_SHAPE_N, &sim) == 0) {
        ef_sim_apply(&sim, t->mean, EF_SHAPE_N, xy2);
        if ((rc = ef_asm_fit_xy(t, pyr, xy2, -1, NULL, &fi2, t->robust)) < 0) return rc;
        if (fi2.cost < fi->cost) {
            memcpy(xy, xy2, sizeof xy);
            *fi = fi2;
        }
    }
    rolled_starts(t, pyr, start, xy, fi);
    ef_asm_xy_to_shape(xy, s);
    return 0;
}

/* The brow pass of ef_tracker_detect (several starts): the picked face fitted once more from the
 * mean shape at its pose, with the along-brow search at the outer brow ends only, and its brows
 * (17-26) taken from that fit when it is the same face. The inner ends' along-brow search slides
 * them onto the glabella (five London folds: our brows long and close, inner gap 0.25 eye
 * distances against the manual points' 0.31), but without it the whole fit is worse (the jaw, a
 * few faces' eyes): so the rest of the face stays the first fit's (docs/tracker.md, "Brow pass").
 * Brows that moved more than BROW_PASS_MAX_MOVE eye distances on average found another edge (a lid
 * crease), not the brow's ends: the first fit's are kept (the moves' median is 0.016, their 90th
 * percentile 0.028 on the five folds). */
#define BROW_PASS_MAX_MOVE 0.08
static void brow_pass(const EfTracker *t, EfPyr *pyr, EfShape *s)
{
    double xy[EF_ASM_D], xb[EF_ASM_D];
    EfSim sim;
    EfFitInfo fb;
    EfShape b;
    ef_asm_shape_to_xy(s, xy);
    if (ef_sim_fit(t->mean, xy, NULL, EF_SHAPE_N, &sim) < 0) {
        ef_error_clear();
        return;
    }
    ef_sim_apply(&sim, t->mean, EF_SHAPE_N, xb);
    int opts = t->robust | EF_ASM_OUTER_BROW_ALONG | (t->no_manual ? 0 : EF_ASM_BROW_PROFILES);
    if (ef_asm_fit_xy(t, pyr, xb, -1, NULL, &fb, opts) < 0) {
        ef_error_clear(); /* the first fit stands */
        return;
    }
    ef_asm_xy_to_shape(xb, &b);
    double mv = 0, d = ef_shape_interocular_outer(s);
    for (int i = 17; i <= 26; i++) mv += hypot(b.x[i] - s->x[i], b.y[i] - s->y[i]) / 10;
    if (!ef_asm_consistent(&b, s) || !(mv < BROW_PASS_MAX_MOVE * d)) return;
    for (int i = 17; i <= 26; i++) {
        s->x[i] = b.x[i];
        s->y[i] = b.y[i];
    }
}

/* The profile step of ef_tracker_detect (several starts): the points the sub-models place (refine.c:
 * the jaw 0-16, the eyes 36-47, the mouth 48-67) moved once to their best level-0 profile match
 * within +-STEP_RANGE samples along the normal, without a shape update; the normals and the sample
 * step are those of `picked` (the picked fit, before the brow pass), the points go into s. The
 * sub-models place these points from patch features and leave each a little off its profile's
 * optimum; one short step there lowered the five London folds' jaw, eye and mouth errors on every
 * fold (docs/tracker.md, "Profile step"). The jaw is matched against the model's manual profiles
 * (when it has them, unless ef_tracker_set_manual_profiles(t, 0): "Manual profiles"). Only points a sub-model placed (none without the
 * refinement; the jaw only with the jaw part); +-2 and +-3 were worse on the jaw (other edges: a beard,
 * the neck), and the brows and the nose (the global fit's, at their optima already) got worse
 * with it. Inner lips pushed past each other meet at their middle, as after the mouth part. */
#define STEP_RANGE 1
/* The jaw prior before the jaw's step (docs/tracker.md, "Jaw prior"): a jaw point farther than
 * JAW_PRIOR_K standard deviations from where the shape model puts it given the inner face (27-67)
 * found another line (the neck under a double chin, the hair or the ear beside the face): it is
 * brought back to that bound and takes the best profile match within +-JAW_PRIOR_RANGE samples
 * among the positions inside it. Five London folds: the jaw 1.017x -> 0.997x dlib (038 0.180 ->
 * 0.146, 123 0.101 -> 0.062); 2.5 and 3.5 sd gave 1.005x / 1.001x, a range of +-2..8 0.997-1.000x
 * (chosen on those folds, the only annotated stills). A bearded jaw's points stay inside the bound
 * (their error runs along the contour, within the model's spread there). */
#define JAW_PRIOR_K 3.0
#define JAW_PRIOR_RANGE 4
static void profile_step(const EfTracker *t, EfPyr *pyr, const EfShape *picked, EfShape *s)
{
    double xy[EF_ASM_D], xj[EF_ASM_D];
    if (!t->have_rf || t->no_rf) return; /* the global fit's points are at their optima already */
    ef_asm_shape_to_xy(picked, xy);
    memcpy(xj, xy, sizeof xj); /* the jaw stepped on its own copy: every step at picked's scale */
    if (t->rf_parts > 3 && !t->no_jaw_prior &&
        ef_asm_jaw_prior(t, pyr, xj, JAW_PRIOR_K, JAW_PRIOR_RANGE, !t->no_manual, NULL) < 0)
        ef_error_clear(); /* xj untouched: the step alone */
    if ((t->rf_parts > 3 && ef_asm_point_step(t, pyr, xj, 0, 17, STEP_RANGE, !t->no_manual) < 0) || /* the jaw part: refine.c's part 3 */
        ef_asm_point_step(t, pyr, xy, 36, 32, STEP_RANGE, 0) < 0) {
        ef_error_clear(); /* the picked fit's points stand */
        return;
    }
    /* the face's "down": perpendicular to the outer eye corners' line */
    double ex = xy[2 * 45] - xy[2 * 36], ey = xy[2 * 45 + 1] - xy[2 * 36 + 1], el = hypot(ex, ey);
    if (el > 0) {
        const double dx = -ey / el, dy = ex / el;
        static const int pair[3][2] = {{61, 67}, {62, 66}, {63, 65}};
        for (int k = 0; k < 3; k++) {
            double *u = &xy[2 * pair[k][0]], *l = &xy[2 * pair[k][1]];
            if ((l[0] - u[0]) * dx + (l[1] - u[1]) * dy < 0) {
                u[0] = l[0] = 0.5 * (u[0] + l[0]);
                u[1] = l[1] = 0.5 * (u[1] + l[1]);
            }
        }
    }
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (i < 17 || i >= 36) {
            s->x[i] = i < 17 ? xj[2 * i] : xy[2 * i];
            s->y[i] = i < 17 ? xj[2 * i + 1] : xy[2 * i + 1];
        }
}

/* Detection and fit of every candidate in roi; picks (among the plausible ones) the one nearest
 * `near` (when given) or the one the validator rates best (else the detector's first). With
 * `near` and gate, a candidate inconsistent with it is taken only when the validator rates it
 * clearly good (predicted NME under half its threshold). With multi (ef_tracker_detect, unless
 * ef_tracker_set_multistart(t, 0); never with `near`) the cascade's boxes are fitted beside dlib
 * HOG's and every fit is re-seeded (fit_box); fits of one face (ef_asm_consistent) are compared by
 * their profile cost, different faces by the validator as before (docs/tracker.md, "Several
 * starts"), and the picked face's brows come from brow_pass. Returns 0, EF_ERR_NOFACE, or an error. */
int ef_asm_detect_pick(EfTracker *t, const EfImage *gray, const double *roi, const EfShape *near, int gate, int multi,
                       EfShape *shape, double box[4], EfFitInfo *info)
{
    double boxes[4 * 2 * MAX_CAND];
    int n = 0, n_hog = 0, rc, best = -1;
    multi = multi && !near;
    int hog = uses_hog(t);
    if ((rc = detect_boxes(t, gray, roi, hog, boxes, &n)) < 0) return rc;
    if (hog) n_hog = n;
    if (hog && multi) { /* the second detector: a missing cascade file only loses the second opinion */
        int n2 = 0;
        if (detect_boxes(t, gray, roi, 0, boxes + 4 * n, &n2) < 0) ef_error_clear();
        else n += n2;
    }
    if (n == 0) return ef_error_set(EF_ERR_NOFACE, "no face found");
    EfPyr pyr;
    ef_pyr_init(&pyr, ef_image_u8(gray), gray->width, gray->height);
    EfFitInfo *fis = ef_malloc_array((size_t)n, sizeof *fis), last_fi;
    EfShape *ss = ef_malloc_array((size_t)n, sizeof *ss);
    double *keys = ef_malloc_array((size_t)n, sizeof *keys);
    if (!fis || !ss || !keys) {
        ef_pyr_free(&pyr);
        free(fis);
        free(ss);
        free(keys);
        return EF_ERR_NOMEM;
    }
    memset(&last_fi, 0, sizeof last_fi);
    int n_implausible = 0;
    for (int k = 0; k < n; k++) {
        EfShape *s = &ss[k];
        keys[k] = HUGE_VAL; /* not a candidate */
        if ((rc = fit_box(t, &pyr, k < n_hog ? t->box_hog : t->box, boxes + 4 * k, multi, s, &fis[k])) < 0) break;
        if (!plausible(t, &fis[k])) {
            n_implausible++;
            last_fi = fis[k];
            continue;
        }
        double key = k; /* detector order */
        if (near) {
            double ax, ay, as, bx, by, bsz;
            ef_asm_centre_size(s, &ax, &ay, &as);
            ef_asm_centre_size(near, &bx, &by, &bsz);
            key = hypot(ax - bx, ay - by);
            if (gate && !ef_asm_consistent(s, near) && !(t->have_val && fis[k].val_score < 0.5 * t->val_det)) continue;
        } else if (t->have_val) {
            key = fis[k].val_score;
        }
        keys[k] = key;
    }
    if (rc >= 0) {
        double best_key = HUGE_VAL;
        for (int k = 0; k < n; k++) {
            if (keys[k] == HUGE_VAL) continue;
            int beaten = 0; /* by a lower-cost fit of the same face (several starts) */
            for (int j = 0; multi && j < n && !beaten; j++)
                beaten = j != k && keys[j] != HUGE_VAL && fis[j].cost < fis[k].cost && ef_asm_consistent(&ss[j], &ss[k]);
            if (!beaten && keys[k] < best_key) {
                best_key = keys[k];
                best = k;
            }
        }
        if (best < 0) {
            rc = n_implausible == n ? ef_error_set(EF_ERR_NOFACE,
                                                   "no face: the detector's candidate fits implausibly (cost %.2f, shape %.2f)",
                                                   last_fi.cost, last_fi.shape_d2)
                                    : ef_error_set(EF_ERR_NOFACE, "no face consistent with the track");
        } else {
            *shape = ss[best];
            EfShape picked = *shape; /* the two passes start from the picked fit, each blind to the other */
            if (multi && !t->no_brow_pass) brow_pass(t, &pyr, shape);
            if (multi && !t->no_profile_step) profile_step(t, &pyr, &picked, shape);
            if (box) memcpy(box, boxes + 4 * best, 4 * sizeof(double));
            fis[best].status = EF_TRACK_DETECTED;
            if (info) *info = fis[best];
            rc = 0;
        }
    }
    ef_pyr_free(&pyr);
    free(fis);
    free(ss);
    free(keys);
    return rc;
}

void ef_tracker_set_multistart(EfTracker *t, int on) { t->no_multistart = !on; }
void ef_tracker_set_brow_pass(EfTracker *t, int on) { t->no_brow_pass = !on; }
void ef_tracker_set_manual_profiles(EfTracker *t, int on) { t->no_manual = !on; }
int ef_tracker_has_manual_profiles(const EfTracker *t) { return t->have_manual; }
void ef_tracker_set_profile_step(EfTracker *t, int on) { t->no_profile_step = !on; }
void ef_tracker_set_jaw_prior(EfTracker *t, int on) { t->no_jaw_prior = !on; }
void ef_tracker_set_roll_starts(EfTracker *t, int on) { t->no_roll_starts = !on; }

int ef_tracker_detect(EfTracker *t, const EfImage *gray, EfShape *shape, double box[4], EfFitInfo *info)
{
    int rc;
    if ((rc = ef_asm_check_gray(gray, 0)) < 0) return rc;
    if (gray->width < 32 || gray->height < 32)
        return ef_error_set(EF_ERR_NOFACE, "no face: image %dx%d is smaller than 32x32", gray->width, gray->height);
    return ef_asm_detect_pick(t, gray, NULL, NULL, 0, !t->no_multistart, shape, box, info);
}
