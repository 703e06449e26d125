/* emofap tracker: tracking several sequences of a corpus on worker threads (see sequence.h). */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/lock.h"
#include "core/log.h"
#include "tracker/sequence.h"
#include "tracker/tracker.h"
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

void ef_tracker_corpus_params_default(EfCorpusTrackParams *p)
{
    memset(p, 0, sizeof *p);
    p->jobs = 1;
    p->stamp = "unknown-time";
}

typedef struct {
    const EfCorpus *corpus;
    const EfCorpusTrackParams *p;
    int skipped_late; /* sequences another run tracked after the check (under mu) */
    const char *const *ids;
    int n_ids;
    int next;        /* next sequence index (under mu) */
    int failed;      /* first error code */
    char msg[1024];  /* its message */
    long frames_done;
    int cancelled;
    pthread_mutex_t mu;
} Job;

static int on_frame(void *user, int frame, int done)
{
    Job *job = user;
    (void)frame, (void)done;
    pthread_mutex_lock(&job->mu);
    ++job->frames_done;
    if (job->p->progress && job->p->progress(job->p->user, job->frames_done) != 0) job->cancelled = 1;
    const int stop = job->cancelled;
    pthread_mutex_unlock(&job->mu);
    return stop;
}

typedef struct {
    EfTracker *t;
    struct EfDlib *dl;
} Worker;

static int track_seq(Job *job, Worker *w, const char *id)
{
    char frames[4096], lm[4096], bak[4300], seqdir[4096];
    int rc;
    if ((rc = ef_corpus_seq_path(job->corpus, id, "frames", frames, sizeof frames)) < 0) return rc;
    if ((rc = ef_corpus_seq_path(job->corpus, id, "landmarks", lm, sizeof lm)) < 0) return rc;
    if ((rc = ef_corpus_seq_path(job->corpus, id, ".", seqdir, sizeof seqdir)) < 0) return rc;
    /* the sequence lock (track_folder takes it again, counted): another run on this sequence
     * is EF_ERR_BUSY (exit 2); under it, landmarks another run wrote since the check are kept */
    EfLock *lock = ef_lock_dir(seqdir);
    if (!lock) return ef_error_code();
    if (!job->p->force && ef_tracker_seq_count_pts(lm) > 0) {
        ef_log_warn("%s: skipped: %s was tracked meanwhile by another run", id, lm);
        pthread_mutex_lock(&job->mu);
        job->skipped_late++;
        pthread_mutex_unlock(&job->mu);
        ef_lock_release(lock);
        return 0;
    }
    EfSeqParams p;
    ef_tracker_seq_params_default(&p);
    p.smooth = job->p->smooth;
    p.progress = on_frame;
    p.user = job;
    p.dlib = w->dl;
    EfSeqResult r;
    rc = ef_tracker_seq_track_folder(w->t, frames, lm, &p, job->p->stamp, &r, bak, sizeof bak);
    ef_lock_release(lock);
    if (rc < 0) return rc;
    ef_log_info("%s: %d frames, %d re-detections, %d lost, mean quality %.3f", id, r.n_done, r.redetected, r.lost,
                r.n_done ? r.quality_sum / r.n_done : 0.0);
    if (bak[0]) ef_log_info("%s: the previous landmarks are kept in %s", id, bak);
    return 0;
}

static void *worker(void *arg)
{
    Job *job = arg;
    Worker w;
    memset(&w, 0, sizeof w);
    int rc = 0;
#ifdef EF_HAVE_DLIB
    if (job->p->use_dlib) {
        if (!(w.dl = ef_dlib_new(NULL))) rc = ef_error_code();
    } else
#endif
    {
        if (!(w.t = ef_tracker_load(job->p->model))) rc = ef_error_code();
        else rc = ef_tracker_set_cascade(w.t, job->p->cascade);
    }
    for (;;) {
        pthread_mutex_lock(&job->mu);
        int i = job->failed ? job->n_ids : job->next++;
        if (rc < 0 && !job->failed) {
            job->failed = rc;
            snprintf(job->msg, sizeof job->msg, "%s", ef_error_message());
        }
        pthread_mutex_unlock(&job->mu);
        if (rc < 0 || i >= job->n_ids) break;
        rc = track_seq(job, &w, job->ids[i]);
        if (rc < 0) ef_error_prefix("sequence %s", job->ids[i]);
    }
    ef_tracker_free(w.t);
#ifdef EF_HAVE_DLIB
    ef_dlib_free(w.dl);
#endif
    return NULL;
}

int ef_tracker_track_corpus(const EfCorpus *c, const char *const *ids, int n_ids, const EfCorpusTrackParams *p,
                            EfCorpusTrackResult *res)
{
    memset(res, 0, sizeof *res);
    if (!c || !p || n_ids < 0 || (n_ids > 0 && !ids) || p->jobs < 1)
        return ef_error_set(EF_ERR_RANGE, "track corpus: bad arguments");
    if (!p->use_dlib && !p->model) return ef_error_set(EF_ERR_RANGE, "track corpus: no tracker model");
    Job job;
    memset(&job, 0, sizeof job);
    job.corpus = c;
    job.p = p;
    job.ids = ids;
    job.n_ids = n_ids;
    pthread_mutex_init(&job.mu, NULL);
    int jobs = p->jobs > n_ids ? (n_ids > 0 ? n_ids : 1) : p->jobs;
    pthread_t *th = calloc((size_t)jobs, sizeof *th);
    if (!th) {
        pthread_mutex_destroy(&job.mu);
        return ef_error_set(EF_ERR_NOMEM, "track corpus: out of memory");
    }
    int started = 0;
    for (int j = 0; j < jobs; j++)
        if (pthread_create(&th[j], NULL, worker, &job) == 0) started++;
    if (started == 0) worker(&job);
    for (int j = 0; j < started; j++) pthread_join(th[j], NULL);
    free(th);
    pthread_mutex_destroy(&job.mu);
    res->skipped_late = job.skipped_late;
    res->frames = job.frames_done;
    res->tracked = n_ids - job.skipped_late;
    if (job.failed) return ef_error_set(job.failed, "%s", job.msg);
    if (job.cancelled) return ef_error_set(EF_ERR_USAGE, "track corpus: cancelled");
    return 0;
}
