/* emofap annotator: the review mode's GL-free model (see review.h). */
#define _POSIX_C_SOURCE 200809L
#include "annotator/review.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "adapters/cv.h"
#include "annotator/journal.h"
#include "core/alloc.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "core/pts.h"
#include "core/stats.h"
#include "core/trace.h"
#include "fapgen/fapmap.h"
#include "synth/render.h"
#include "trainer/modelset.h"

#define NF EF_REVIEW_NFAP

typedef struct {
    int model; /* index or EF_REVIEW_AUTO */
    EfSynthMethod method;
    char rater[64];
    double *ea; /* T x 2, owned by the job */
} Job;

struct EfReview {
    char seq_dir[4096];
    int T;
    double fps;
    char **frames; /* frame file names, sorted */
    int n_frame_files;
    EfImage *neutral;
    EfShape neutral_shape;
    EfFapMap *map;
    EfSynthRenderer *ren;
    EfModelSet *ms;
    char models_err[512];
    char **raters;
    int n_raters;
    double *ext; /* T x 12 or NULL */
    /* the current result */
    EfReviewResult res;
    double *est, *est_ea; /* T x 12, T x 2 */
    /* the last request (what the worker is asked to deliver) */
    int req_valid;
    Job req;
    /* worker */
    pthread_t th;
    int th_ok;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int quit;
    int has_pending, running, has_done;
    Job pending;
    Job done_job;
    double *done_fap; /* T x 12 */
    EfReviewResult done_res;
    /* live */
    EfSynthOnline *on;
    int live_model;
    double live_fap[NF];
    int live_n;
    double *live_t, *live_e, *live_a, *live_f; /* EF_REVIEW_LIVE_CAP (x 12 for live_f) */
    /* export */
    pthread_t ex_th;
    int ex_running; /* thread started and not joined */
    volatile int ex_cancel;
    int ex_done_frames, ex_total, ex_finished; /* under mu */
    char ex_msg[512];
    char ex_png[4096], ex_mp4[4096];
    int ex_with_ext;
};

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/* per-FAP RMSE and r of the estimate against the extracted FAPs */
static void metrics(const EfReview *r, const double *est, EfReviewResult *res)
{
    for (int k = 0; k < NF; k++) {
        if (r->ext && est) {
            res->rmse[k] = ef_stats_rmse(est + k, NF, r->ext + k, NF, r->T);
            res->r[k] = ef_stats_pearson(est + k, NF, r->ext + k, NF, r->T);
        } else {
            res->rmse[k] = res->r[k] = NAN;
        }
    }
}

/* The worker: one job at a time; the newest queued job replaces an older queued one. */
static void *worker(void *arg)
{
    EfReview *r = arg;
    EfSynthWork *ws = ef_synth_work_new();
    double *fap = ef_malloc_array((size_t)r->T * NF, sizeof *fap);
    pthread_mutex_lock(&r->mu);
    for (;;) {
        while (!r->quit && !r->has_pending) pthread_cond_wait(&r->cv, &r->mu);
        if (r->quit) break;
        Job job = r->pending; /* the job's ea moves to this thread */
        r->pending.ea = NULL;
        r->has_pending = 0;
        r->running = 1;
        pthread_mutex_unlock(&r->mu);

        EfReviewResult res;
        memset(&res, 0, sizeof res);
        res.asked_model = job.model;
        res.method = job.method;
        res.model = -1;
        snprintf(res.rater, sizeof res.rater, "%s", job.rater);
        double t0 = now_ms();
        int mi = job.model;
        if (!ws || !fap) {
            snprintf(res.error, sizeof res.error, "no memory");
        } else if (!r->ms || r->ms->n < 1) {
            snprintf(res.error, sizeof res.error, "no models: %.480s", r->models_err);
        } else {
            ef_error_clear();
            if (mi == EF_REVIEW_AUTO) mi = ef_synth_pick_model((const EfSsdbn *const *)r->ms->models, r->ms->n, job.ea, r->T, NULL);
            if (mi < 0) {
                snprintf(res.error, sizeof res.error, "auto: %s", ef_error_message());
            } else if (ef_synth_static_dim(r->ms->models[mi]) != NF) {
                snprintf(res.error, sizeof res.error, "%s.ssdbn: the v stream has %d FAPs, expected %d", r->ms->names[mi],
                         ef_synth_static_dim(r->ms->models[mi]), NF);
            } else {
                EfSynthOpts o;
                ef_synth_opts_default(&o);
                o.method = job.method;
                EfSynthInfo info = {0};
                res.model = mi;
                if (ef_synth_estimate_ws(ws, r->ms->models[mi], job.ea, r->T, &o, fap, NULL, &info) != 0) {
                    snprintf(res.error, sizeof res.error, "%s, %s: %s", r->ms->names[mi], ef_synth_method_name(job.method),
                             ef_error_message());
                } else {
                    res.valid = 1;
                    res.iters = info.iters;
                    res.logp = info.logp;
                }
            }
        }
        res.ms = now_ms() - t0;
        metrics(r, res.valid ? fap : NULL, &res);

        pthread_mutex_lock(&r->mu);
        r->running = 0;
        free(r->done_job.ea); /* an uncollected older result */
        r->done_job = job;
        r->done_res = res;
        if (res.valid) memcpy(r->done_fap, fap, sizeof(double) * (size_t)r->T * NF);
        r->has_done = 1;
    }
    pthread_mutex_unlock(&r->mu);
    free(fap);
    ef_synth_work_free(ws);
    return NULL;
}

static int list_raters(EfReview *r)
{
    char **names = NULL;
    int n = 0;
    ef_free_names(r->raters, r->n_raters);
    r->raters = NULL;
    r->n_raters = 0;
    if (ef_list_dir(r->seq_dir, ".csv", &names, &n) != 0) return ef_error_code();
    int k = 0;
    for (int i = 0; i < n; i++) {
        size_t L = strlen(names[i]);
        if (L > 10 && !strncmp(names[i], "trace.", 6)) {
            memmove(names[i], names[i] + 6, L - 6 + 1);
            names[i][L - 6 - 4] = '\0';
            if (ef_journal_valid_rater(names[i])) {
                names[k++] = names[i];
                continue;
            }
        }
        free(names[i]);
    }
    r->raters = names;
    r->n_raters = k;
    return 0;
}

void ef_review_rescan(EfReview *r)
{
    if (r) list_raters(r);
}

static int load_extracted(EfReview *r)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/faps.fap", r->seq_dir);
    if (!ef_is_file(path)) return 0;
    EfFapSeq *fs = NULL;
    if (ef_fap_read(path, &fs) != 0 || fs->n_frames < 1) {
        ef_fap_free(fs);
        ef_error_clear();
        return 0; /* shown as "no extracted FAPs" */
    }
    r->ext = ef_malloc_array((size_t)r->T * NF, sizeof *r->ext);
    if (!r->ext) {
        ef_fap_free(fs);
        return EF_ERR_NOMEM;
    }
    for (int t = 0; t < r->T; t++) {
        int s = t < fs->n_frames ? t : fs->n_frames - 1;
        for (int k = 0; k < NF; k++) r->ext[(size_t)t * NF + k] = fs->value[(size_t)s * EF_FAP_COUNT + ef_obs_fap_ids[k] - 1];
    }
    ef_fap_free(fs);
    return 0;
}

EfReview *ef_review_new(const char *seq_dir, const char *models_dir, const char *fapmap_path, double fps, int n_frames)
{
    if (!seq_dir || n_frames < 1 || !(fps > 0)) {
        ef_error_set(EF_ERR_USAGE, "review: a sequence folder, fps > 0 and frames >= 1 are needed");
        return NULL;
    }
    EfReview *r = calloc(1, sizeof *r);
    if (!r) {
        ef_error_set(EF_ERR_NOMEM, "review: no memory");
        return NULL;
    }
    pthread_mutex_init(&r->mu, NULL);
    pthread_cond_init(&r->cv, NULL);
    snprintf(r->seq_dir, sizeof r->seq_dir, "%s", seq_dir);
    r->T = n_frames;
    r->fps = fps;
    r->live_model = -1;
    r->res.model = -1;
    char path[4200];
    snprintf(path, sizeof path, "%s/frames", seq_dir);
    if (ef_list_dir(path, NULL, &r->frames, &r->n_frame_files) != 0) goto fail;
    if (r->n_frame_files < 1) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no frames", path);
        goto fail;
    }
    snprintf(path, sizeof path, "%s/frames/%s", seq_dir, r->frames[0]);
    if (!(r->neutral = ef_image_read(path, 3))) goto fail;
    snprintf(path, sizeof path, "%s/landmarks/000001.pts", seq_dir);
    if (!ef_is_file(path)) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: the neutral frame has no landmarks (run emofap track)", path);
        goto fail;
    }
    if (ef_pts_read(path, &r->neutral_shape) != 0) goto fail;
    if (fapmap_path && ef_fapmap_read(fapmap_path, &r->map) != 0) goto fail;
    if (!(r->ren = ef_synth_renderer_new(r->neutral, &r->neutral_shape))) {
        ef_error_prefix("%s", path);
        goto fail;
    }
    if (models_dir && *models_dir) {
        r->ms = ef_modelset_read(models_dir);
        if (!r->ms) snprintf(r->models_err, sizeof r->models_err, "%s", ef_error_message());
        ef_error_clear();
    } else {
        snprintf(r->models_err, sizeof r->models_err, "no models folder (--models, CORPUS/models)");
    }
    if (list_raters(r) != 0) goto fail;
    if (load_extracted(r) != 0) goto fail;
    r->est = ef_malloc_array((size_t)r->T * NF, sizeof *r->est);
    r->est_ea = ef_malloc_array((size_t)r->T * 2, sizeof *r->est_ea);
    r->done_fap = ef_malloc_array((size_t)r->T * NF, sizeof *r->done_fap);
    if (!r->est || !r->est_ea || !r->done_fap) goto fail;
    metrics(r, NULL, &r->res);
    if (pthread_create(&r->th, NULL, worker, r) != 0) {
        ef_error_set(EF_ERR_INTERNAL, "review: cannot start the worker thread");
        goto fail;
    }
    r->th_ok = 1;
    return r;
fail:
    if (ef_error_code() == 0) ef_error_set(EF_ERR_NOMEM, "review: no memory");
    ef_review_free(r);
    return NULL;
}

void ef_review_free(EfReview *r)
{
    if (!r) return;
    if (r->ex_running) {
        r->ex_cancel = 1;
        pthread_join(r->ex_th, NULL);
    }
    if (r->th_ok) {
        pthread_mutex_lock(&r->mu);
        r->quit = 1;
        pthread_cond_broadcast(&r->cv);
        pthread_mutex_unlock(&r->mu);
        pthread_join(r->th, NULL);
    }
    pthread_mutex_destroy(&r->mu);
    pthread_cond_destroy(&r->cv);
    free(r->pending.ea);
    free(r->done_job.ea);
    free(r->req.ea);
    free(r->done_fap);
    free(r->est);
    free(r->est_ea);
    free(r->ext);
    ef_free_names(r->frames, r->n_frame_files);
    ef_free_names(r->raters, r->n_raters);
    ef_image_free(r->neutral);
    ef_fapmap_free(r->map);
    ef_synth_renderer_free(r->ren);
    ef_modelset_free(r->ms);
    ef_synth_online_free(r->on);
    free(r->live_t);
    free(r->live_e);
    free(r->live_a);
    free(r->live_f);
    free(r);
}

int ef_review_n_frames(const EfReview *r) { return r->T; }
double ef_review_fps(const EfReview *r) { return r->fps; }
const EfImage *ef_review_neutral(const EfReview *r) { return r->neutral; }
int ef_review_n_models(const EfReview *r) { return r->ms ? r->ms->n : 0; }
const char *ef_review_model_name(const EfReview *r, int i)
{
    return r->ms && i >= 0 && i < r->ms->n ? r->ms->names[i] : "";
}
const char *ef_review_models_error(const EfReview *r) { return r->ms ? "" : r->models_err; }
int ef_review_n_raters(const EfReview *r) { return r->n_raters; }
const char *ef_review_rater(const EfReview *r, int i) { return i >= 0 && i < r->n_raters ? r->raters[i] : ""; }
const double *ef_review_extracted(const EfReview *r) { return r->ext; }
const EfReviewResult *ef_review_result(const EfReview *r) { return &r->res; }
const double *ef_review_estimated(const EfReview *r) { return r->res.valid ? r->est : NULL; }
const double *ef_review_ea(const EfReview *r) { return r->res.valid ? r->est_ea : NULL; }

int ef_review_request(EfReview *r, int model, EfSynthMethod method, const char *rater)
{
    if (model != EF_REVIEW_AUTO && (model < 0 || model >= ef_review_n_models(r)))
        return ef_error_set(EF_ERR_RANGE, "review: no model %d (%d loaded)", model, ef_review_n_models(r));
    if (!rater || !ef_journal_valid_rater(rater)) return ef_error_set(EF_ERR_USAGE, "review: bad rater name '%s'", rater ? rater : "");
    if (r->req_valid && r->req.model == model && r->req.method == method && !strcmp(r->req.rater, rater)) return 0;
    char path[4200];
    snprintf(path, sizeof path, "%s/trace.%s.csv", r->seq_dir, rater);
    EfTrace *tr = NULL, *rs = NULL;
    if (ef_trace_read(path, &tr) != 0) return ef_error_code();
    int rc = 0;
    if (tr->n < 1) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s: the trace has no rows", path);
        goto done;
    }
    if ((rc = ef_trace_resample(tr, r->fps, r->T, &rs)) != 0) goto done;
    double *ea = ef_malloc_array((size_t)r->T * 2, sizeof *ea), *ea2 = ef_malloc_array((size_t)r->T * 2, sizeof *ea2);
    if (!ea || !ea2) {
        free(ea);
        free(ea2);
        rc = ef_error_set(EF_ERR_NOMEM, "review: no memory");
        goto done;
    }
    for (int t = 0; t < r->T; t++) {
        ea[2 * t] = ea2[2 * t] = rs->e[t];
        ea[2 * t + 1] = ea2[2 * t + 1] = rs->a[t];
    }
    free(r->req.ea);
    r->req.model = model;
    r->req.method = method;
    snprintf(r->req.rater, sizeof r->req.rater, "%s", rater);
    r->req.ea = ea2;
    r->req_valid = 1;
    pthread_mutex_lock(&r->mu);
    free(r->pending.ea);
    r->pending = r->req;
    r->pending.ea = ea;
    r->has_pending = 1;
    pthread_cond_signal(&r->cv);
    pthread_mutex_unlock(&r->mu);
    rc = 1;
done:
    ef_trace_free(tr);
    ef_trace_free(rs);
    return rc;
}

int ef_review_poll(EfReview *r)
{
    pthread_mutex_lock(&r->mu);
    int got = r->has_done;
    if (got) {
        unsigned long serial = r->res.serial + 1;
        r->res = r->done_res;
        r->res.serial = serial;
        if (r->res.valid) {
            memcpy(r->est, r->done_fap, sizeof(double) * (size_t)r->T * NF);
            memcpy(r->est_ea, r->done_job.ea, sizeof(double) * (size_t)r->T * 2);
        }
        free(r->done_job.ea);
        r->done_job.ea = NULL;
        r->has_done = 0;
    }
    pthread_mutex_unlock(&r->mu);
    return got;
}

int ef_review_busy(const EfReview *r)
{
    EfReview *w = (EfReview *)r;
    pthread_mutex_lock(&w->mu);
    int b = w->has_pending || w->running || w->has_done;
    pthread_mutex_unlock(&w->mu);
    return b;
}

int ef_review_wait(EfReview *r, int timeout_ms)
{
    double t0 = now_ms();
    while (ef_review_busy(r)) {
        ef_review_poll(r);
        if (!ef_review_busy(r)) break;
        if (now_ms() - t0 > timeout_ms) return ef_error_set(EF_ERR_RANGE, "review: the estimation did not finish in %d ms", timeout_ms);
        struct timespec ts = {0, 2000000};
        nanosleep(&ts, NULL);
    }
    ef_review_poll(r);
    return 0;
}

/* ---------------------------------------------------------------- rendering */

int ef_review_render_fap(EfReview *r, const double fap12[NF], EfImage *out)
{
    return ef_synth_renderer_fap(r->ren, r->map, fap12, out, NULL);
}

int ef_review_render_frame(EfReview *r, int extracted, int frame, EfImage *out)
{
    const double *src = extracted ? r->ext : ef_review_estimated(r);
    if (!src) return ef_error_set(EF_ERR_NOTFOUND, "review: no %s FAPs", extracted ? "extracted" : "estimated");
    if (frame < 1) frame = 1;
    if (frame > r->T) frame = r->T;
    return ef_review_render_fap(r, src + (size_t)(frame - 1) * NF, out);
}

/* ---------------------------------------------------------------- live */

int ef_review_live_start(EfReview *r, int model, int lag, int local_iters)
{
    if (model == EF_REVIEW_AUTO) model = r->res.model >= 0 ? r->res.model : 0;
    if (model < 0 || model >= ef_review_n_models(r))
        return ef_error_set(EF_ERR_NOTFOUND, "live face: no model loaded (%s)", r->models_err[0] ? r->models_err : "none");
    if (!r->live_t) {
        r->live_t = ef_malloc_array(EF_REVIEW_LIVE_CAP, sizeof(double));
        r->live_e = ef_malloc_array(EF_REVIEW_LIVE_CAP, sizeof(double));
        r->live_a = ef_malloc_array(EF_REVIEW_LIVE_CAP, sizeof(double));
        r->live_f = ef_malloc_array((size_t)EF_REVIEW_LIVE_CAP * NF, sizeof(double));
        if (!r->live_t || !r->live_e || !r->live_a || !r->live_f) return ef_error_set(EF_ERR_NOMEM, "live face: no memory");
    }
    EfSynthOnline *on = ef_synth_online_new_topology(r->ms->models[model], lag, local_iters, EF_SYNTH_TOPO_AUTO);
    if (!on) return ef_error_code();
    if (ef_synth_online_dim(on) != NF) {
        ef_synth_online_free(on);
        return ef_error_set(EF_ERR_FORMAT, "%s.ssdbn: not a 12-FAP model", r->ms->names[model]);
    }
    ef_synth_online_free(r->on);
    r->on = on;
    r->live_model = model;
    r->live_n = 0;
    memset(r->live_fap, 0, sizeof r->live_fap);
    return 0;
}

int ef_review_live_push(EfReview *r, double e, double a, double t, int record, double fap12[NF])
{
    if (!r->on) return ef_error_set(EF_ERR_USAGE, "live face: not started");
    double ea[2] = {e, a}, v[NF];
    int f;
    int rc = ef_synth_online_push(r->on, ea, v, &f);
    if (rc < 0) return rc;
    if (rc == 1) memcpy(r->live_fap, v, sizeof v);
    memcpy(fap12, r->live_fap, sizeof r->live_fap);
    if (record && r->live_n < EF_REVIEW_LIVE_CAP) {
        int i = r->live_n++;
        r->live_t[i] = t;
        r->live_e[i] = e;
        r->live_a[i] = a;
        memcpy(r->live_f + (size_t)i * NF, r->live_fap, sizeof r->live_fap);
    }
    return 0;
}

int ef_review_live_count(const EfReview *r) { return r->live_n; }
int ef_review_live_model(const EfReview *r) { return r->live_model; }

void ef_review_live_row(const EfReview *r, int i, double *t, double *e, double *a)
{
    int ok = i >= 0 && i < r->live_n;
    if (t) *t = ok ? r->live_t[i] : 0;
    if (e) *e = ok ? r->live_e[i] : 0;
    if (a) *a = ok ? r->live_a[i] : 0;
}

int ef_review_live_save(EfReview *r, const char *rater, char *trace_out, size_t trace_sz, char *fap_out, size_t fap_sz)
{
    if (!rater || !ef_journal_valid_rater(rater))
        return ef_error_set(EF_ERR_USAGE, "live trace: rater name '%s': use letters, digits, '_' and '-'", rater ? rater : "");
    const int n = r->live_n;
    if (n < 1) return ef_error_set(EF_ERR_USAGE, "live trace: nothing recorded");
    char tp[4200], fp[4200];
    snprintf(tp, sizeof tp, "%s/trace.%s.csv", r->seq_dir, rater);
    snprintf(fp, sizeof fp, "%s/live.%s.fap", r->seq_dir, rater);
    if (ef_is_file(tp)) return ef_error_set(EF_ERR_USAGE, "%s exists: choose another name for the live trace", tp);
    int rc = 0;
    EfTrace *tr = ef_trace_new(n);
    double span = r->live_t[n - 1] - r->live_t[0];
    double fps = n > 1 && span > 0 ? (n - 1) / span : r->fps;
    EfFapSeq *fs = ef_fap_new(n, fps, "live");
    if (!tr || !fs) {
        rc = ef_error_set(EF_ERR_NOMEM, "live trace: no memory");
        goto done;
    }
    for (int i = 0; i < n; i++) {
        tr->frame[i] = i + 1;
        tr->time[i] = r->live_t[i] - r->live_t[0];
        tr->e[i] = r->live_e[i];
        tr->a[i] = r->live_a[i];
        for (int k = 0; k < NF; k++) {
            double v = nearbyint(r->live_f[(size_t)i * NF + k]);
            if (v > 100000) v = 100000;
            if (v < -100000) v = -100000;
            fs->mask[(size_t)i * EF_FAP_COUNT + ef_obs_fap_ids[k] - 1] = 1;
            fs->value[(size_t)i * EF_FAP_COUNT + ef_obs_fap_ids[k] - 1] = (int)v;
        }
    }
    if ((rc = ef_fap_write(fp, fs)) != 0) goto done;
    if ((rc = ef_trace_write(tp, tr)) != 0) {
        remove(fp);
        goto done;
    }
    if (trace_out) snprintf(trace_out, trace_sz, "%s", tp);
    if (fap_out) snprintf(fap_out, fap_sz, "%s", fp);
    list_raters(r);
done:
    ef_trace_free(tr);
    ef_fap_free(fs);
    return rc;
}

/* ---------------------------------------------------------------- export */

static void pane_width(int w, int h, int H, int *out)
{
    int pw = (int)lround((double)w * H / h);
    *out = pw < 1 ? 1 : pw;
}

void ef_review_export_size(const EfReview *r, int with_extracted, int *w, int *h)
{
    /* the original frames and the neutral come from the same video: one height for all */
    int H = r->neutral->height, pw;
    pane_width(r->neutral->width, r->neutral->height, H, &pw);
    int n = 2 + (with_extracted && r->ext ? 1 : 0);
    *w = n * pw;
    *h = H;
    if (*w % 2) (*w)++; /* even sizes for video codecs */
    if (*h % 2) (*h)++;
}

/* copies img (any size) into the canvas at x0, scaled to height H and width pw (its own
 * aspect: pw = its width * H / its height), at most maxw columns */
static int blit(EfImage *canvas, int x0, int H, const EfImage *img, uint8_t *scratch, int pw, int maxw)
{
    const uint8_t *src = ef_image_u8(img);
    if (img->width != pw || img->height != H) {
        if (ef_cv_resize(src, img->width, img->height, 3, scratch, pw, H) != 0) return ef_error_code();
        src = scratch;
    }
    uint8_t *dst = ef_image_u8(canvas);
    for (int y = 0; y < H && y < canvas->height; y++) {
        int n = pw < maxw ? pw : maxw;
        if (x0 + n > canvas->width) n = canvas->width - x0;
        memcpy(dst + ((size_t)y * canvas->width + x0) * 3, src + (size_t)y * pw * 3, (size_t)n * 3);
    }
    return 0;
}

static void set_ex_progress(EfReview *r, int done)
{
    pthread_mutex_lock(&r->mu);
    r->ex_done_frames = done;
    pthread_mutex_unlock(&r->mu);
}

/* export thread: its own renderer and a copy of the estimate (taken at start) */
typedef struct {
    EfReview *r;
    double *est; /* T x 12 */
} ExportArg;

static void *export_worker(void *arg)
{
    ExportArg *xa = arg;
    EfReview *r = xa->r;
    int rc = 0, W, H;
    ef_review_export_size(r, r->ex_with_ext, &W, &H);
    const int Hn = r->neutral->height;
    int pw;
    pane_width(r->neutral->width, r->neutral->height, Hn, &pw);
    char tmpdir[4200], tmpmp4[4200], path[8400];
    snprintf(tmpdir, sizeof tmpdir, "%s.tmp", r->ex_png);
    tmpmp4[0] = '\0';
    EfSynthRenderer *ren = ef_synth_renderer_new(r->neutral, &r->neutral_shape);
    EfImage *canvas = ef_image_new(W, H, 3, EF_PIX_U8);
    EfImage *syn = ef_image_clone(r->neutral);
    uint8_t *scratch = malloc((size_t)pw * Hn * 3);
    EfCvVideoWriter *vw = NULL;
    if (!ren || !canvas || !syn || !scratch) {
        rc = ef_error_code() ? ef_error_code() : ef_error_set(EF_ERR_NOMEM, "export: no memory");
        goto done;
    }
    memset(canvas->data, 0, (size_t)W * H * 3);
    if (r->ex_png[0]) {
        ef_remove_tree(tmpdir);
        if ((rc = ef_mkdirs(tmpdir)) != 0) goto done;
    }
    if (r->ex_mp4[0]) {
        /* the temporary keeps the extension: OpenCV picks the container from it */
        const char *dot = strrchr(r->ex_mp4, '.');
        const char *slash = strrchr(r->ex_mp4, '/');
        if (!dot || (slash && dot < slash)) dot = r->ex_mp4 + strlen(r->ex_mp4);
        snprintf(tmpmp4, sizeof tmpmp4, "%.*s.tmp%s", (int)(dot - r->ex_mp4), r->ex_mp4, dot);
        if (!(vw = ef_cv_video_writer_open(tmpmp4, W, H, r->fps))) {
            rc = ef_error_code();
            tmpmp4[0] = '\0';
            goto done;
        }
    }
    for (int t = 0; t < r->T; t++) {
        if (r->ex_cancel) {
            rc = ef_error_set(EF_ERR_USAGE, "export cancelled");
            goto done;
        }
        int fi = t < r->n_frame_files ? t : r->n_frame_files - 1;
        snprintf(path, sizeof path, "%s/frames/%s", r->seq_dir, r->frames[fi]);
        EfImage *orig = ef_image_read(path, 3);
        if (!orig) {
            rc = ef_error_code();
            goto done;
        }
        int opw;
        pane_width(orig->width, orig->height, Hn, &opw);
        uint8_t *osc = opw == pw ? scratch : malloc((size_t)opw * Hn * 3);
        rc = osc ? blit(canvas, 0, Hn, orig, osc, opw, pw) : ef_error_set(EF_ERR_NOMEM, "export: no memory");
        if (osc != scratch) free(osc);
        ef_image_free(orig);
        if (rc) goto done;
        if ((rc = ef_synth_renderer_fap(ren, r->map, xa->est + (size_t)t * NF, syn, NULL)) != 0) goto done;
        if ((rc = blit(canvas, pw, Hn, syn, scratch, pw, pw)) != 0) goto done;
        if (r->ex_with_ext && r->ext) {
            if ((rc = ef_synth_renderer_fap(ren, r->map, r->ext + (size_t)t * NF, syn, NULL)) != 0) goto done;
            if ((rc = blit(canvas, 2 * pw, Hn, syn, scratch, pw, pw)) != 0) goto done;
        }
        if (r->ex_png[0]) {
            snprintf(path, sizeof path, "%s/%06d.png", tmpdir, t + 1);
            if ((rc = ef_image_write(path, canvas)) != 0) goto done;
        }
        if (vw && (rc = ef_cv_video_writer_write_rgb(vw, ef_image_u8(canvas))) != 0) goto done;
        set_ex_progress(r, t + 1);
    }
    if (vw) {
        rc = ef_cv_video_writer_close(vw);
        vw = NULL;
        if (rc) goto done;
        if (rename(tmpmp4, r->ex_mp4) != 0) {
            rc = ef_error_set(EF_ERR_IO, "%s: cannot rename to %s: %s", tmpmp4, r->ex_mp4, strerror(errno));
            goto done;
        }
        tmpmp4[0] = '\0';
    }
    if (r->ex_png[0] && rename(tmpdir, r->ex_png) != 0) {
        rc = ef_error_set(EF_ERR_IO, "%s: cannot rename to %s: %s", tmpdir, r->ex_png, strerror(errno));
        goto done;
    }
done:
    if (vw) ef_cv_video_writer_close(vw);
    if (rc) {
        if (tmpmp4[0]) remove(tmpmp4);
        if (r->ex_png[0]) ef_remove_tree(tmpdir);
    }
    pthread_mutex_lock(&r->mu);
    if (rc) snprintf(r->ex_msg, sizeof r->ex_msg, "%s", ef_error_message());
    else r->ex_msg[0] = '\0';
    r->ex_finished = 1;
    pthread_mutex_unlock(&r->mu);
    free(scratch);
    ef_image_free(syn);
    ef_image_free(canvas);
    ef_synth_renderer_free(ren);
    free(xa->est);
    free(xa);
    return NULL;
}

int ef_review_export_start(EfReview *r, const char *png_dir, const char *mp4_path, int with_extracted)
{
    if (r->ex_running) return ef_error_set(EF_ERR_USAGE, "export: one is running");
    if (!r->res.valid) return ef_error_set(EF_ERR_USAGE, "export: no estimate yet");
    if (!png_dir && !mp4_path) return ef_error_set(EF_ERR_USAGE, "export: nothing to write");
    if (png_dir && (ef_is_dir(png_dir) || ef_is_file(png_dir))) return ef_error_set(EF_ERR_USAGE, "export: %s exists", png_dir);
    ExportArg *xa = calloc(1, sizeof *xa);
    double *est = ef_malloc_array((size_t)r->T * NF, sizeof *est);
    if (!xa || !est) {
        free(xa);
        free(est);
        return ef_error_set(EF_ERR_NOMEM, "export: no memory");
    }
    memcpy(est, r->est, sizeof(double) * (size_t)r->T * NF);
    xa->r = r;
    xa->est = est;
    snprintf(r->ex_png, sizeof r->ex_png, "%s", png_dir ? png_dir : "");
    snprintf(r->ex_mp4, sizeof r->ex_mp4, "%s", mp4_path ? mp4_path : "");
    r->ex_with_ext = with_extracted && r->ext;
    r->ex_cancel = 0;
    r->ex_done_frames = 0;
    r->ex_total = r->T;
    r->ex_finished = 0;
    r->ex_msg[0] = '\0';
    if (pthread_create(&r->ex_th, NULL, export_worker, xa) != 0) {
        free(est);
        free(xa);
        return ef_error_set(EF_ERR_INTERNAL, "export: cannot start a thread");
    }
    r->ex_running = 1;
    return 0;
}

int ef_review_export_poll(EfReview *r, double *frac, int *finished, char *msg, size_t msg_sz)
{
    *finished = 0;
    if (!r->ex_running) {
        *frac = 0;
        return 0;
    }
    pthread_mutex_lock(&r->mu);
    *frac = r->ex_total > 0 ? (double)r->ex_done_frames / r->ex_total : 0;
    int fin = r->ex_finished;
    if (fin && msg) snprintf(msg, msg_sz, "%s", r->ex_msg);
    pthread_mutex_unlock(&r->mu);
    if (!fin) return 1;
    pthread_join(r->ex_th, NULL);
    r->ex_running = 0;
    *finished = 1;
    return 0;
}

void ef_review_export_cancel(EfReview *r)
{
    if (r->ex_running) r->ex_cancel = 1;
}
