/* emofap tracker: one tracking step (ef_tracker_track): failure rules, re-detection, the robust
 * fallback before a frame is lost, the motion term of the quality (tracker.h). */
#include <math.h>
#include <string.h>

#include "core/error.h"
#include "tracker/fit_internal.h"
#include "tracker/shapemodel_internal.h"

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

void ef_tracker_state_reset(EfTrackState *st) { memset(st, 0, sizeof *st); }

/* Number of points of s outside the image (beyond a 1-pixel margin). */
static int n_outside(const EfShape *s, int w, int h)
{
    int n = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) n += s->x[i] < 1 || s->y[i] < 1 || s->x[i] > w - 2 || s->y[i] > h - 2;
    return n;
}

/* RMS distance between cur and prev similarity-aligned onto it (least squares), over cur's outer
 * eye-corner distance: the motion a pose change cannot explain. */
static double nonrigid_motion(const EfShape *prev, const EfShape *cur)
{
    double a[EF_ASM_D], b[EF_ASM_D], iod = ef_shape_interocular_outer(cur);
    EfSim m;
    ef_asm_shape_to_xy(prev, a);
    ef_asm_shape_to_xy(cur, b);
    if (ef_sim_fit(a, b, NULL, EF_SHAPE_N, &m) < 0 || !(iod > 0)) {
        ef_error_clear();
        return 0;
    }
    ef_sim_apply(&m, a, EF_SHAPE_N, a);
    double ss = 0;
    for (int k = 0; k < EF_ASM_D; k++) ss += (a[k] - b[k]) * (a[k] - b[k]);
    return sqrt(ss / EF_SHAPE_N) / iod;
}

#define RETRY_EVERY 5   /* while lost: a whole-frame detection every this many frames */
#define RELAX_AFTER 25  /* while lost this long: accept any plausible face (gating off) */

/* The next fit's start: the last good shape, with the global fit's jaw (points 0-16, the first
 * 34 values of the x y layout) while the shape is still the one the tracker put there. */
static void start_shape(const EfTrackState *st, EfShape *s)
{
    *s = st->shape;
    double xy[EF_ASM_D];
    ef_asm_shape_to_xy(s, xy);
    if (!st->have_seed_jaw || memcmp(xy, st->out_jaw, sizeof st->out_jaw)) return;
    memcpy(xy, st->seed_jaw, sizeof st->seed_jaw);
    ef_asm_xy_to_shape(xy, s);
}

/* A fit from the last good shape with robust point weights (ef_tracker_set_robust), accepted when
 * it passes the failure rules on its robust cost, stays on the image, stays ef_asm_consistent with
 * the track and its patch is a face by the validator's detection threshold: the hypothesis that
 * part of the face is covered. Tried (1) before a frame is declared lost (the plain fit failed and
 * no re-detection was accepted): a hand over the mouth or chin fails the plain fit (its profile
 * costs) but not this one; (2) for a face tracked until the last frame whose plain fit failed or
 * jumped, against the re-detection or the plain fit (occluder_fit). On clean video it runs only
 * there (robust weights on every frame lose cap12 and stopped the re-detections at a head turn:
 * docs/tracker.md). Returns 1 if accepted. */
static int robust_fallback(const EfTracker *t, const EfImage *gray, const EfTrackState *st, EfShape *s, EfFitInfo *fi)
{
    if (!t->have_val) return 0; /* without the validator nothing tells an occluded face from background */
    EfShape r;
    start_shape(st, &r);
    EfFitInfo ri;
    int rc = ef_asm_fit_image(t, gray, &r, t->n_levels > 1 ? 1 : 0, &ri, 1);
    int ok = rc == 0 && !fit_failed_r(t, &ri, 1);
    if (rc < 0) ef_error_clear();
    ok = ok && n_outside(&r, gray->width, gray->height) < 4 && ef_asm_consistent(&r, &st->shape) && ri.val_score >= 0 &&
         ri.val_score < t->val_det;
    if (!ok) return 0;
    *s = r;
    *fi = ri;
    fi->status = st->lost ? EF_TRACK_REDETECTED : EF_TRACK_FIT;
    return 1;
}

/* robust_fallback's fit, computed at most once per frame (ok: -1 not yet, 0 refused, 1 accepted).
 * A face tracked until the last frame whose plain fit failed or jumped takes it over the
 * re-detection or the plain fit when its confidence-weighted cost (EfFitInfo.cost_robust, the
 * cost with the points that match badly discounted) is the lower: a fit that places the visible
 * points well and leaves the covered ones explains a half-covered face better than one that
 * squeezes the whole face into the visible half (docs/tracker.md, "A hand over the face"). */
typedef struct {
    int ok;
    EfShape s;
    EfFitInfo fi;
} Occluded;

static int occluder_fit(const EfTracker *t, const EfImage *gray, const EfTrackState *st, Occluded *oc)
{
    if (oc->ok < 0) oc->ok = st->have && !t->robust && robust_fallback(t, gray, st, &oc->s, &oc->fi);
    return oc->ok;
}

int ef_tracker_track(EfTracker *t, const EfImage *gray, EfTrackState *st, EfShape *shape, EfFitInfo *info)
{
    int rc, tracked_ok = 0, hard_fail = 1, fallback = 0;
    EfFitInfo fi, di;
    EfShape s, ds;
    Occluded oc = {.ok = -1};
    if ((rc = ef_asm_check_gray(gray, 0)) < 0) return rc;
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
        /* a patch the validator would refuse as a detection is no face to track either (after a
         * cut the fit from the last shape can sit on background at a plausible cost) */
        hard_fail |= t->have_val && !(fi.val_score <= t->val_det);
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
            rc = ef_asm_detect_pick(t, gray, NULL, NULL, 0, 0, &ds, NULL, &di); /* one start: see ef_tracker_set_multistart */
        } else if (st->lost == 0 || st->lost % RETRY_EVERY == 0 || !tracked_ok) {
            /* near the last position first (cheap), then the whole frame */
            double cx, cy, sz;
            ef_asm_centre_size(&st->shape, &cx, &cy, &sz);
            double roi[4] = {cx - 2.5 * sz, cy - 2.5 * sz, 5 * sz, 5 * sz};
            int gate = st->lost < RELAX_AFTER;
            rc = ef_asm_detect_pick(t, gray, roi, &st->shape, gate, 0, &ds, NULL, &di);
            if (rc == EF_ERR_NOFACE && (st->lost == 0 || st->lost % RETRY_EVERY == 0))
                rc = ef_asm_detect_pick(t, gray, NULL, &st->shape, gate, 0, &ds, NULL, &di);
        } else {
            rc = ef_error_set(EF_ERR_NOFACE, "no face (between retries)");
        }
        if (rc < 0 && rc != EF_ERR_NOFACE) return rc;
        if (rc == 0 && n_outside(&ds, gray->width, gray->height) >= 4) rc = EF_ERR_NOFACE;
        if (rc == 0 && (!tracked_ok || (t->have_val ? di.val_score < fi.val_score : di.cost < fi.cost))) {
            if (st->lost == 0 && occluder_fit(t, gray, st, &oc) && oc.fi.cost_robust < di.cost_robust) goto occluded;
            s = ds;
            fi = di;
            fi.status = st->have ? EF_TRACK_REDETECTED : EF_TRACK_DETECTED;
            st->cost_avg = 0;
            goto accept;
        }
    }
    ef_error_clear();
    if (tracked_ok) {
        if (st->lost == 0 && occluder_fit(t, gray, st, &oc) && oc.fi.cost_robust < fi.cost_robust) goto occluded;
        goto accept;
    }
    if (big && occluder_fit(t, gray, st, &oc)) goto occluded; /* before "lost" */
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
occluded: /* robust_fallback's fit (occluder_fit) */
    s = oc.s;
    fi = oc.fi;
    fallback = 1;
accept:
    /* the quality's motion term (EfFitInfo.motion): only from a frame that was not lost */
    fi.motion = st->have && st->lost == 0 ? nonrigid_motion(&st->shape, &s) : 0;
    ef_asm_set_quality(t, &fi);
    st->shape = s;
    if ((st->have_seed_jaw = fi.have_global_jaw)) { /* the next frame starts from the global fit's jaw (see EfFitInfo) */
        double xy[EF_ASM_D];
        ef_asm_shape_to_xy(&s, xy);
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
