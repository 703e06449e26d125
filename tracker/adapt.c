/* Person-specific adaptation (tracker/sequence.h): the 300-VW protocol "generic fit, correct a
 * few frames, adapt, re-track", local in time. Each re-tracked frame's model is the generic one
 * blended with the statistics of the corrected frames near it (profile means, mean shape); the
 * re-track runs outward from the corrected frames, from both ends between two of them, and fades
 * into the previous points beyond the first and the last; corrected frames are never rewritten. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/lmflags.h"
#include "core/pts.h"
#include "tracker/asm_internal.h"
#include "tracker/profile_internal.h"
#include "tracker/sequence.h"
#include "tracker/shapemodel_internal.h"

void ef_tracker_adapt_params_default(EfAdaptParams *p)
{
    p->prior = 2.0;
    p->profiles = 1;
    p->shape = 1;
    p->tau = 300.0;
    p->horizon = 50;
    p->both_ways = 1;
}

#define GAP_MAX 8   /* two corrected frames at most 8 horizons apart are re-tracked between them
                     * from both; a longer gap is left to its previous points in the middle (a
                     * backward run drifted 0.12 eye distances 450 frames from its seed on cap12;
                     * docs/tracker.md) */
#define VOTE_SD 0.03 /* the two runs' weights fall with exp(-(d / VOTE_SD)^2), d = their distance
                      * to the previous points over the eye distance (compose) */

/* One run of the re-track: frames from + dir, ... up to last (inclusive), seeded by the corrected
 * frame `from`; slot 0 holds the forward runs' results, 1 the backward ones'. */
typedef struct {
    int from, dir, last;
} Run;

struct EfRetrack {
    EfTracker *work;   /* the model tracked with: the generic one, its profile means and mean
                        * shape rewritten for every frame (set_frame_model) */
    double *gpmean;    /* the generic profile means (n_levels x 68 x plen) */
    double gmean[EF_ASM_D];
    double gfront[EF_ASM_D]; /* the generic frontal mean shape (have_front) */
    int n, nc;
    int *ci;           /* the corrected frames' indices, ascending (nc) */
    double *kap;       /* scratch: their weights kappa_k for one frame (nc) */
    double *cprof;     /* per corrected frame its profiles (nc x plen values per level and point) */
    double *cshape;    /* per corrected frame its shape aligned to the generic mean (nc x EF_ASM_D) */
    EfShape *seed;     /* per frame: the corrected shape (used for corrected frames only) */
    EfShape *prev;     /* per frame: its present points (has_prev) */
    unsigned char *corr, *has_prev;
    char *frames_dir;
    char **names;
    EfAdaptParams ap;
    Run *runs;
    int n_runs, cur, pos; /* the run in progress and its next frame (pos = -1: not started) */
    EfTrackState st;
    EfSeqFrame *res[2];   /* per frame: the forward / backward run's result */
    EfSeqFrame *out;      /* the composed result (final at the end) */
    int done, total, finished;
};

/* Adds the normalised profiles of shape s on gray (every level, every point) to sum. */
static int add_profiles(const EfTracker *t, const EfImage *gray, const EfShape *s, double *sum)
{
    int plen = ef_asm_plen(t), rc = 0;
    double xy[EF_ASM_D], nx[EF_SHAPE_N], ny[EF_SHAPE_N], g[EF_ASM_MAX_PLEN + 2], v[EF_ASM_MAX_PLEN];
    ef_asm_shape_to_xy(s, xy);
    double scale = ef_profile_scale(xy);
    ef_profile_normals(xy, nx, ny);
    EfPyr pyr;
    ef_pyr_init(&pyr, ef_image_u8(gray), gray->width, gray->height);
    for (int l = 0; l < t->n_levels; l++)
        for (int i = 0; i < EF_SHAPE_N; i++) {
            if ((rc = ef_profile_strip(&pyr, xy[2 * i], xy[2 * i + 1], nx[i], ny[i], scale, l, t->half, 0, g)) < 0)
                goto done;
            ef_profile_normalise(g, plen, t->profile_eps, v);
            double *sm = sum + ((size_t)l * EF_SHAPE_N + i) * plen;
            for (int a = 0; a < plen; a++) sm[a] += v[a];
        }
done:
    ef_pyr_free(&pyr);
    return rc;
}

/* A deep copy of the model's arrays; the detector is the default one (loaded lazily). */
static EfTracker *clone_model(const EfTracker *t)
{
    EfTracker *c = ef_calloc(1, sizeof *c);
    if (!c) return NULL;
    *c = *t;
    c->phi = c->lambda = c->pmean = c->picov = NULL;
    c->cascade = NULL;
    c->hog = NULL;
    c->use_cascade = 0;
    if (ef_asm_alloc(c) < 0) {
        ef_tracker_free(c);
        ef_error_set(EF_ERR_NOMEM, "out of memory (adapted model)");
        return NULL;
    }
    int plen = ef_asm_plen(t);
    memcpy(c->phi, t->phi, (size_t)EF_ASM_D * (t->t > 0 ? t->t : 1) * sizeof(double));
    memcpy(c->lambda, t->lambda, (size_t)(t->t > 0 ? t->t : 1) * sizeof(double));
    memcpy(c->pmean, t->pmean, (size_t)t->n_levels * EF_SHAPE_N * plen * sizeof(double));
    memcpy(c->picov, t->picov, (size_t)t->n_levels * EF_SHAPE_N * plen * plen * sizeof(double));
    return c;
}

static size_t prof_len(const EfTracker *t) { return (size_t)t->n_levels * EF_SHAPE_N * ef_asm_plen(t); }

/* The corrected frames around frame f: the last before it and the first after it (-1: none). */
static void around(const EfRetrack *r, int f, int *before, int *after)
{
    int lo = 0, hi = r->nc; /* first index with ci >= f */
    while (lo < hi) {
        int mid = (lo + hi) / 2;
        if (r->ci[mid] < f) lo = mid + 1;
        else hi = mid;
    }
    *before = lo > 0 ? r->ci[lo - 1] : -1;
    *after = lo < r->nc ? r->ci[lo] : -1;
    if (*after == f) *after = lo + 1 < r->nc ? r->ci[lo + 1] : -1;
}

/* h(t) of sequence.h: 1 between two corrected frames at most GAP_MAX H apart; elsewhere (before
 * the first, after the last, inside a longer gap) 1 - d / (H + 1) at distance d from the nearest
 * corrected frame (H = 0: 1 everywhere). */
static double reach(const EfRetrack *r, int f)
{
    int a, b, H = r->ap.horizon;
    around(r, f, &a, &b);
    if (H <= 0 || r->corr[f] || (a >= 0 && b >= 0 && b - a <= GAP_MAX * H)) return 1;
    int d = a < 0 ? b - f : b < 0 ? f - a : (f - a < b - f ? f - a : b - f);
    double h = 1 - (double)d / (H + 1);
    return h > 0 ? h : 0;
}

/* out = (1 - w) gen + w sum_k kap_k stats_k / ksum (len values; stats: nc rows of len). */
static void blend(const EfRetrack *r, double w, double ksum, const double *gen, const double *stats, size_t len,
                  double *out)
{
    for (size_t j = 0; j < len; j++) out[j] = (1 - w) * gen[j];
    for (int k = 0; k < r->nc; k++) {
        if (r->kap[k] == 0) continue;
        double a = w * r->kap[k] / ksum;
        const double *p = stats + (size_t)k * len;
        for (size_t j = 0; j < len; j++) out[j] += a * p[j];
    }
}

/* The working model for frame f: the generic profile means and mean shape blended with the
 * corrected frames' (weights kappa_k, w; sequence.h). Corrections whose kappa is under 1e-6 of
 * the largest are skipped (they cannot change a digit that matters). */
static void set_frame_model(EfRetrack *r, int f)
{
    EfTracker *t = r->work;
    double ksum = 0, kmax = 0;
    for (int k = 0; k < r->nc; k++) {
        r->kap[k] = r->ap.tau > 0 ? exp(-abs(f - r->ci[k]) / r->ap.tau) : 1;
        kmax = r->kap[k] > kmax ? r->kap[k] : kmax;
    }
    for (int k = 0; k < r->nc; k++) {
        if (r->kap[k] < 1e-6 * kmax) r->kap[k] = 0;
        ksum += r->kap[k];
    }
    double w = reach(r, f) * r->nc / (r->nc + r->ap.prior);
    if (r->ap.profiles) blend(r, w, ksum, r->gpmean, r->cprof, prof_len(t), t->pmean);
    if (r->ap.shape) {
        blend(r, w, ksum, r->gmean, r->cshape, EF_ASM_D, t->mean);
        if (t->have_front) /* the frontal polish's mean moves as the mean does */
            for (int k = 0; k < EF_ASM_D; k++) t->front_mean[k] = r->gfront[k] + t->mean[k] - r->gmean[k];
    }
    /* the jaw sub-model is generic (London stills): it would pull the adapted jaw back to its own
     * (single_face: adapted NME 0.0280 with it, 0.0187 without; docs/tracker.md) */
    t->rf_jaw_global = 2 * w < 1 ? 2 * w : 1;
}

void ef_tracker_retrack_free(EfRetrack *r)
{
    if (!r) return;
    ef_tracker_free(r->work);
    free(r->gpmean);
    free(r->ci);
    free(r->kap);
    free(r->cprof);
    free(r->cshape);
    free(r->seed);
    free(r->prev);
    free(r->corr);
    free(r->has_prev);
    free(r->frames_dir);
    ef_free_names(r->names, r->names ? r->n : 0);
    free(r->runs);
    free(r->res[0]);
    free(r->res[1]);
    free(r->out);
    free(r);
}

/* The runs (sequence.h): backward from the first corrected frame, between each two corrected
 * frames forward (and backward with both_ways), forward from the last; within the horizon. */
static void plan_runs(EfRetrack *r)
{
    int n = r->n, H = r->ap.horizon, c0 = r->ci[0], cl = r->ci[r->nc - 1];
    r->n_runs = 0;
    r->total = 0;
    if (c0 > 0) r->runs[r->n_runs++] = (Run){c0, -1, H > 0 && c0 - H > 0 ? c0 - H : 0};
    for (int k = 0; k + 1 < r->nc; k++) {
        int a = r->ci[k], b = r->ci[k + 1], len = H > 0 && b - a > GAP_MAX * H ? H : b - a - 1;
        if (b - a < 2) continue;
        r->runs[r->n_runs++] = (Run){a, 1, a + len < b - 1 ? a + len : b - 1};
        if (r->ap.both_ways) r->runs[r->n_runs++] = (Run){b, -1, b - len > a + 1 ? b - len : a + 1};
    }
    if (cl < n - 1) r->runs[r->n_runs++] = (Run){cl, 1, H > 0 && cl + H < n - 1 ? cl + H : n - 1};
    for (int k = 0; k < r->n_runs; k++) r->total += abs(r->runs[k].last - r->runs[k].from);
}

EfRetrack *ef_tracker_retrack_new(const EfTracker *t, const char *frames_dir, char *const *names, int n,
                                  const EfShape *shapes, const unsigned char *corrected, const EfShape *prev,
                                  const unsigned char *has_prev, const EfAdaptParams *ap)
{
    EfAdaptParams def;
    if (!ap) {
        ef_tracker_adapt_params_default(&def);
        ap = &def;
    }
    int nc = 0, rc = 0;
    for (int i = 0; i < n; i++) nc += corrected[i] != 0;
    if (nc == 0) {
        ef_error_set(EF_ERR_RANGE, "no corrected frames to adapt to");
        return NULL;
    }
    if (!(ap->prior >= 0) || !(ap->tau >= 0) || ap->horizon < 0) {
        ef_error_set(EF_ERR_RANGE, "adaptation: prior %g and tau %g must be >= 0, horizon %d >= 0", ap->prior, ap->tau,
                     ap->horizon);
        return NULL;
    }
    EfRetrack *r = ef_calloc(1, sizeof *r);
    if (!r) {
        ef_error_set(EF_ERR_NOMEM, "out of memory (re-track)");
        return NULL;
    }
    size_t pl = prof_len(t);
    r->n = n;
    r->nc = nc;
    r->ap = *ap;
    r->work = clone_model(t);
    r->gpmean = ef_malloc_array(pl, sizeof(double));
    r->ci = ef_malloc_array((size_t)nc, sizeof(int));
    r->kap = ef_malloc_array((size_t)nc, sizeof(double));
    r->cprof = ef_calloc((size_t)nc * pl, sizeof(double));
    r->cshape = ef_calloc((size_t)nc * EF_ASM_D, sizeof(double));
    r->seed = ef_malloc_array((size_t)n, sizeof(EfShape));
    r->prev = ef_malloc_array((size_t)n, sizeof(EfShape));
    r->corr = ef_calloc((size_t)n, 1);
    r->has_prev = ef_calloc((size_t)n, 1);
    r->frames_dir = ef_strdup(frames_dir);
    r->names = ef_calloc((size_t)n, sizeof(char *));
    r->runs = ef_malloc_array((size_t)2 * nc + 2, sizeof(Run));
    r->res[0] = ef_calloc((size_t)n, sizeof(EfSeqFrame));
    r->res[1] = ef_calloc((size_t)n, sizeof(EfSeqFrame));
    r->out = ef_calloc((size_t)n, sizeof(EfSeqFrame));
    if (!r->work || !r->gpmean || !r->ci || !r->kap || !r->cprof || !r->cshape || !r->seed || !r->prev || !r->corr ||
        !r->has_prev || !r->frames_dir || !r->names || !r->runs || !r->res[0] || !r->res[1] || !r->out) {
        rc = ef_error_set(EF_ERR_NOMEM, "out of memory (re-track of %d frames)", n);
        goto done;
    }
    for (int i = 0; i < n; i++)
        if (!(r->names[i] = ef_strdup(names[i]))) {
            rc = ef_error_set(EF_ERR_NOMEM, "out of memory (re-track of %d frames)", n);
            goto done;
        }
    memcpy(r->gpmean, t->pmean, pl * sizeof(double));
    memcpy(r->gmean, t->mean, sizeof r->gmean);
    memcpy(r->gfront, t->front_mean, sizeof r->gfront);
    memcpy(r->seed, shapes, (size_t)n * sizeof(EfShape));
    if (prev && has_prev)
        for (int i = 0; i < n; i++) {
            r->has_prev[i] = has_prev[i] != 0;
            if (r->has_prev[i]) r->prev[i] = prev[i];
        }
    for (int i = 0, k = 0; i < n; i++) {
        if (!(r->corr[i] = corrected[i] != 0)) continue;
        r->ci[k] = i;
        double xy[EF_ASM_D];
        ef_asm_shape_to_xy(&shapes[i], xy);
        EfSim sim; /* the corrected shape in the model frame */
        if ((rc = ef_sim_fit(xy, t->mean, NULL, EF_SHAPE_N, &sim)) < 0) {
            ef_error_prefix("frame %s: degenerate corrected shape", names[i]);
            goto done;
        }
        ef_sim_apply(&sim, xy, EF_SHAPE_N, r->cshape + (size_t)k * EF_ASM_D);
        if (ap->profiles) {
            char path[8400];
            snprintf(path, sizeof path, "%s/%s", frames_dir, names[i]);
            EfImage *g = ef_image_read(path, 1);
            if (!g) {
                rc = ef_error_code();
                goto done;
            }
            rc = g->width < 2 || g->height < 2 ? ef_error_set(EF_ERR_RANGE, "%s: image too small", path)
                                                : add_profiles(t, g, &shapes[i], r->cprof + (size_t)k * pl);
            ef_image_free(g);
            if (rc < 0) goto done;
        }
        k++;
    }
    plan_runs(r);
    r->pos = -1;
done:
    if (rc < 0) {
        ef_tracker_retrack_free(r);
        return NULL;
    }
    return r;
}

/* One frame's result from the tracker. */
static void keep(EfSeqFrame *o, const EfShape *s, const EfFitInfo *fi)
{
    o->shape = *s;
    o->info = *fi;
    o->done = 1;
    o->has_shape = 1;
}

/* Mean point distance between two shapes over b's outer eye-corner distance. */
static double shape_dist(const EfShape *a, const EfShape *b)
{
    double s = 0, iod = ef_shape_interocular_outer(b);
    for (int i = 0; i < EF_SHAPE_N; i++) s += hypot(a->x[i] - b->x[i], a->y[i] - b->y[i]);
    return iod > 0 ? s / EF_SHAPE_N / iod : 1e9;
}

/* The final result of frame f from the runs' results (sequence.h). Between two corrected frames
 * the forward and backward runs are blended with weights al (the forward run's: its share of the
 * gap still to go) and 1 - al, each times exp(-(d / VOTE_SD)^2) of its distance d to the
 * previous points when there are any: where the runs disagree, the one that drifted away from
 * the previous track is outvoted (a backward run on cap12 drifted 0.12 eye distances 450 frames
 * from its seed; docs/tracker.md). Where h < 1 the result is blended into the previous points. */
static void compose(EfRetrack *r, int f)
{
    EfSeqFrame *o = &r->out[f], *a = &r->res[0][f], *b = &r->res[1][f];
    o->done = o->has_shape = 0;
    if (r->corr[f] || (!a->done && !b->done)) return;
    int prev_c, next_c;
    around(r, f, &prev_c, &next_c);
    int la = !a->done || a->info.status == EF_TRACK_LOST, lb = !b->done || b->info.status == EF_TRACK_LOST;
    if (!la && !lb && prev_c >= 0 && next_c >= 0) {
        double al = (double)(next_c - f) / (next_c - prev_c), bl = 1 - al;
        if (r->has_prev[f]) {
            double da = shape_dist(&a->shape, &r->prev[f]) / VOTE_SD, db = shape_dist(&b->shape, &r->prev[f]) / VOTE_SD;
            double va = al * exp(-da * da), vb = bl * exp(-db * db);
            if (va + vb > 1e-300) al = va, bl = vb; /* (both very far: the distance blend) */
        }
        al /= al + bl;
        *o = al >= 0.5 ? *a : *b;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            o->shape.x[i] = al * a->shape.x[i] + (1 - al) * b->shape.x[i];
            o->shape.y[i] = al * a->shape.y[i] + (1 - al) * b->shape.y[i];
        }
    } else {
        *o = a->done && (!la || lb || !b->done) ? *a : *b;
    }
    double h = reach(r, f);
    if (r->has_prev[f] && (h < 1 || o->info.status == EF_TRACK_LOST)) {
        if (o->info.status == EF_TRACK_LOST || h <= 0) { /* nothing better than what is there */
            o->done = 0;
            return;
        }
        for (int i = 0; i < EF_SHAPE_N; i++) {
            o->shape.x[i] = h * o->shape.x[i] + (1 - h) * r->prev[f].x[i];
            o->shape.y[i] = h * o->shape.y[i] + (1 - h) * r->prev[f].y[i];
        }
    }
}

int ef_tracker_retrack_step(EfRetrack *r, int max_frames)
{
    int k = 0;
    while (r->cur < r->n_runs && (max_frames <= 0 || k < max_frames)) {
        const Run *run = &r->runs[r->cur];
        if (r->pos < 0) { /* a new run: seeded by its corrected frame */
            ef_tracker_state_reset(&r->st);
            r->st.shape = r->seed[run->from];
            r->st.have = 1;
            r->pos = run->from + run->dir;
        }
        int f = r->pos;
        char path[8400];
        snprintf(path, sizeof path, "%s/%s", r->frames_dir, r->names[f]);
        EfImage *g = ef_image_read(path, 1);
        if (!g) return ef_error_code();
        EfShape s;
        EfFitInfo fi;
        set_frame_model(r, f);
        int rc = ef_tracker_track(r->work, g, &r->st, &s, &fi);
        ef_image_free(g);
        if (rc < 0) return ef_error_prefix("%s", path);
        keep(&r->res[run->dir > 0 ? 0 : 1][f], &s, &fi);
        r->done++;
        k++;
        if (f == run->last) {
            r->cur++;
            r->pos = -1;
        } else {
            r->pos += run->dir;
        }
    }
    if (r->cur < r->n_runs) return 1;
    if (!r->finished) {
        for (int f = 0; f < r->n; f++) compose(r, f);
        r->finished = 1;
    }
    return 0;
}

void ef_tracker_retrack_progress(const EfRetrack *r, int *done, int *total)
{
    if (done) *done = r->done;
    if (total) *total = r->total;
}

const EfSeqFrame *ef_tracker_retrack_frames(const EfRetrack *r, EfSeqResult *res)
{
    if (res) {
        memset(res, 0, sizeof *res);
        res->stop_frame = -1;
        for (int f = 0; f < r->n; f++) {
            if (!r->out[f].done) continue;
            res->n_done++;
            res->lost += r->out[f].info.status == EF_TRACK_LOST;
            res->redetected += r->out[f].info.status == EF_TRACK_REDETECTED;
            res->quality_sum += r->out[f].info.quality;
        }
    }
    return r->out;
}

int ef_tracker_seq_adapt_folder(const EfTracker *t, const char *frames_dir, const char *lm_dir, const EfAdaptParams *ap,
                                const EfSeqParams *p, int *n_corrected, EfSeqResult *res)
{
    char **names = NULL;
    int n = 0, nc = 0, rc;
    EfShape *shapes = NULL, *prev = NULL;
    unsigned char *corr = NULL, *has_prev = NULL;
    EfRetrack *rt = NULL;
    EfSeqResult r;
    memset(&r, 0, sizeof r);
    r.stop_frame = -1;
    if (n_corrected) *n_corrected = 0;
    if ((rc = ef_tracker_seq_list_frames(frames_dir, &names, &n)) < 0) goto done;
    shapes = ef_calloc((size_t)n, sizeof *shapes);
    prev = ef_calloc((size_t)n, sizeof *prev);
    corr = ef_calloc((size_t)n, 1);
    has_prev = ef_calloc((size_t)n, 1);
    if (!shapes || !prev || !corr || !has_prev) {
        rc = ef_error_set(EF_ERR_NOMEM, "out of memory (%d frames)", n);
        goto done;
    }
    for (int i = 0; i < n; i++) {
        char stem[1024], path[8400];
        unsigned char fl[EF_SHAPE_N];
        snprintf(stem, sizeof stem, "%s", names[i]);
        char *d = strrchr(stem, '.');
        if (d) *d = '\0';
        int any = 0;
        snprintf(path, sizeof path, "%s/%s.pts", lm_dir, stem);
        if (!ef_is_file(path)) continue;
        if ((rc = ef_pts_read(path, &prev[i])) < 0) goto done;
        has_prev[i] = 1;
        if ((rc = ef_lmflags_read_for(path, fl, NULL)) < 0) goto done;
        for (int k = 0; k < EF_SHAPE_N; k++) any |= (fl[k] & EF_LM_CORRECTED) != 0;
        if (!any) continue;
        shapes[i] = prev[i];
        corr[i] = 1;
        nc++;
    }
    if (n_corrected) *n_corrected = nc;
    if (nc == 0) {
        rc = ef_error_set(EF_ERR_RANGE, "%s: no frame has corrected points (no .flags with a 'corrected' point)", lm_dir);
        goto done;
    }
    if (!(rt = ef_tracker_retrack_new(t, frames_dir, names, n, shapes, corr, prev, has_prev, ap))) {
        rc = ef_error_code();
        goto done;
    }
    /* everything is tracked in memory first: nothing is written unless the run completed */
    int more, done_n;
    while ((more = ef_tracker_retrack_step(rt, 1)) > 0) {
        ef_tracker_retrack_progress(rt, &done_n, NULL);
        if (p && p->progress && p->progress(p->user, done_n - 1, done_n)) {
            r.stop = EF_SEQ_CANCELLED;
            goto done;
        }
    }
    if ((rc = more) < 0) goto done;
    const EfSeqFrame *fr = ef_tracker_retrack_frames(rt, &r);
    if ((rc = ef_mkdirs(lm_dir)) < 0) goto done;
    rc = ef_tracker_seq_write(lm_dir, names, n, fr);
done:
    if (res) *res = r;
    ef_tracker_retrack_free(rt);
    free(has_prev);
    free(corr);
    free(prev);
    free(shapes);
    ef_free_names(names, n);
    return rc;
}
