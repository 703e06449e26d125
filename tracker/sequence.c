/* Sequence tracking (tracker/sequence.h): the frame loop, smoothing, stop rules, and the
 * all-or-nothing landmarks folder swap. */
#define _POSIX_C_SOURCE 200809L
#include "tracker/sequence.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/lock.h"
#include "core/pts.h"
#include "core/stats.h"
#include "core/txn.h"
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

void ef_tracker_seq_params_default(EfSeqParams *p)
{
    memset(p, 0, sizeof *p);
    p->direction = 1;
}

int ef_tracker_seq_list_frames(const char *frames_dir, char ***names, int *n)
{
    *names = NULL;
    *n = 0;
    if (!ef_is_dir(frames_dir)) return ef_error_set(EF_ERR_NOTFOUND, "%s: no such folder", frames_dir);
    const int rc = ef_image_list_dir(frames_dir, names, n);
    if (rc < 0) return rc;
    if (*n == 0) return ef_error_set(EF_ERR_NOTFOUND, "%s: no image frames (.png, .jpg, ...)", frames_dir);
    return 0;
}

int ef_tracker_seq_count_pts(const char *dir)
{
    char **names = NULL;
    int n = 0;
    if (!ef_is_dir(dir) || ef_list_dir(dir, ".pts", &names, &n) != 0) {
        ef_error_clear();
        return 0;
    }
    ef_free_names(names, n);
    return n;
}

int ef_tracker_seq_summary(const char *dir, EfSeqSummary *out)
{
    memset(out, 0, sizeof *out);
    out->quality_median = -1;
    char **names = NULL;
    int n = 0, rc = 0, nq = 0, lost_prev = 0;
    if (!ef_is_dir(dir)) return 0;
    if ((rc = ef_list_dir(dir, ".fit", &names, &n)) < 0) return rc;
    EfStatsRanked *r = n ? malloc(sizeof *r * (size_t)n) : NULL;
    if (n && !r) {
        rc = ef_error_set(EF_ERR_NOMEM, "out of memory (summary of %s)", dir);
        goto done;
    }
    for (int i = 0; i < n; i++) {
        char path[4200];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        EfFitInfo fi;
        if ((rc = ef_tracker_fit_read(path, &fi)) < 0) goto done;
        out->frames++;
        if (fi.status >= 0 && fi.status <= EF_TRACK_LOST) out->n_status[fi.status]++;
        if (fi.status != EF_TRACK_LOST) {
            r[nq++] = (EfStatsRanked){fi.quality, i};
            lost_prev = 0;
            continue;
        }
        int k = out->n_lost_runs - 1; /* a lost frame: extends the stretch of the previous one, or starts one */
        if (!lost_prev && (k = out->n_lost_runs++) >= EF_SEQ_SUMMARY_LOST) out->lost_runs_more = 1;
        if (k < EF_SEQ_SUMMARY_LOST) {
            int len = (int)strlen(names[i]) - 4;
            if (!lost_prev) snprintf(out->lost_first[k], sizeof out->lost_first[k], "%.*s", len, names[i]);
            snprintf(out->lost_last[k], sizeof out->lost_last[k], "%.*s", len, names[i]);
        }
        lost_prev = 1;
    }
    if (out->n_lost_runs > EF_SEQ_SUMMARY_LOST) out->n_lost_runs = EF_SEQ_SUMMARY_LOST;
    if (nq) {
        /* lowest quality first; a tie keeps the earlier frame */
        qsort(r, (size_t)nq, sizeof *r, ef_stats_cmp_ranked);
        out->quality_median = nq % 2 ? r[nq / 2].v : 0.5 * (r[nq / 2 - 1].v + r[nq / 2].v);
    }
    for (out->n_worst = 0; out->n_worst < nq && out->n_worst < EF_SEQ_SUMMARY_WORST; out->n_worst++) {
        const char *name = names[r[out->n_worst].i];
        snprintf(out->worst[out->n_worst], sizeof out->worst[0], "%.*s", (int)(strlen(name) - 4), name);
        out->worst_quality[out->n_worst] = r[out->n_worst].v;
    }
done:
    free(r);
    ef_free_names(names, n);
    return rc;
}

int ef_tracker_dlib_fit(struct EfDlib *dl, const EfImage *g, EfShape *s, EfFitInfo *fi)
{
    memset(fi, 0, sizeof *fi);
    fi->nme_hat = fi->val_score = -1;
#ifdef EF_HAVE_DLIB
    const int r = g->width < 32 || g->height < 32
                      ? ef_error_set(EF_ERR_NOFACE, "no face: image %dx%d is smaller than 32x32", g->width, g->height)
                      : ef_dlib_detect(dl, ef_image_u8(g), g->width, g->height, s, NULL);
    if (r) return r;
    for (int i = 0; i < EF_SHAPE_N; i++) fi->point_conf[i] = 1;
    fi->quality = 1;
    fi->status = EF_TRACK_DETECTED;
    return 0;
#else
    (void)dl, (void)g, (void)s;
    return ef_error_set(EF_ERR_USAGE, "this build has no dlib backend");
#endif
}

/* One frame with the chosen backend (dlib: a detection on every frame; without a face the
 * frame is lost and keeps the last shape). */
static int step(EfTracker *t, const EfSeqParams *p, const EfImage *g, EfTrackState *st, EfShape *s, EfFitInfo *fi)
{
    if (!p->dlib) return ef_tracker_track(t, g, st, s, fi);
    const int r = ef_tracker_dlib_fit(p->dlib, g, s, fi);
    if (r == 0) {
        st->shape = *s;
        st->have = 1;
    } else if (r == EF_ERR_NOFACE) {
        fi->status = EF_TRACK_LOST;
        *s = st->shape;
        ef_error_clear();
        return 0;
    }
    return r;
}

int ef_tracker_seq_track(EfTracker *t, const char *frames_dir, char *const *names, int n, const EfSeqParams *p,
                         EfSeqFrame *out, EfSeqResult *res)
{
    EfSeqParams def;
    EfSeqResult r;
    if (!p) {
        ef_tracker_seq_params_default(&def);
        p = &def;
    }
    memset(&r, 0, sizeof r);
    r.stop_frame = -1;
    if (res) *res = r;
    for (int i = 0; i < n; i++) {
        out[i].done = 0;
        out[i].has_shape = 0;
    }
    if (p->direction != 1 && p->direction != -1)
        return ef_error_set(EF_ERR_RANGE, "direction must be +1 or -1 (got %d)", p->direction);
    if (p->start < 0 || p->start >= n) return ef_error_set(EF_ERR_RANGE, "start frame %d outside 0..%d", p->start, n - 1);
    if (p->smooth < 0 || p->smooth > 0.95) return ef_error_set(EF_ERR_RANGE, "smoothing %g outside [0, 0.95]", p->smooth);
    if (!t && !p->dlib) return ef_error_set(EF_ERR_USAGE, "no tracker given");
    EfTrackState st;
    ef_tracker_state_reset(&st);
    EfShape prev; /* the last written points */
    int have_out = 0, i = p->start, w0 = 0, h0 = 0, first = 0;
    if (p->start_shape) {
        st.shape = *p->start_shape;
        st.have = 1;
        prev = *p->start_shape;
        have_out = 1;
        i += p->direction;
    }
    for (; i >= 0 && i < n; i += p->direction) {
        if (p->count > 0 && r.n_done >= p->count) break;
        if (p->protect && p->protect[i]) {
            r.stop = EF_SEQ_PROTECTED;
            r.stop_frame = i;
            break;
        }
        char path[8400];
        snprintf(path, sizeof path, "%s/%s", frames_dir, names[i]);
        EfImage *g = ef_image_read(path, 1);
        if (!g) {
            if (res) *res = r;
            return ef_error_code();
        }
        if (!w0) w0 = g->width, h0 = g->height, first = i;
        if (g->width != w0 || g->height != h0) { /* the shape carried over would be on another scale */
            const int gw = g->width, gh = g->height;
            ef_image_free(g);
            if (res) *res = r;
            return ef_error_set(EF_ERR_FORMAT, "%s: a %dx%d frame in a sequence of %dx%d frames (%s); a sequence has "
                                "one frame size: re-import it or resize its frames", path, gw, gh, w0, h0, names[first]);
        }
        EfShape s;
        EfFitInfo fi;
        EfTrackState st0 = st;
        int rc = step(t, p, g, &st, &s, &fi);
        ef_image_free(g);
        if (rc < 0) {
            if (res) *res = r;
            return ef_error_prefix("%s", path);
        }
        if (p->min_quality > 0 && fi.quality < p->min_quality) {
            st = st0;
            r.stop = EF_SEQ_QUALITY;
            r.stop_frame = i;
            break;
        }
        EfSeqFrame *o = &out[i];
        o->info = fi;
        o->done = 1;
        r.n_done++;
        if (fi.status == EF_TRACK_LOST) r.lost++;
        if (fi.status == EF_TRACK_REDETECTED) r.redetected++;
        r.quality_sum += fi.quality;
        if (fi.status == EF_TRACK_LOST && !st.have && !have_out) {
            o->has_shape = 0; /* no face yet: only the .fit, so the annotator sees it needs work */
        } else {
            if (p->smooth > 0 && have_out && fi.status == EF_TRACK_FIT) {
                for (int k = 0; k < EF_SHAPE_N; k++) {
                    prev.x[k] = p->smooth * prev.x[k] + (1 - p->smooth) * s.x[k];
                    prev.y[k] = p->smooth * prev.y[k] + (1 - p->smooth) * s.y[k];
                }
            } else if (fi.status != EF_TRACK_LOST || !have_out) {
                prev = s;
            }
            have_out = 1;
            o->shape = prev;
            o->has_shape = 1;
        }
        if (p->progress && p->progress(p->user, i, r.n_done)) {
            r.stop = EF_SEQ_CANCELLED;
            break;
        }
    }
    if (res) *res = r;
    return 0;
}

int ef_tracker_seq_write(const char *lm_dir, char *const *names, int n, const EfSeqFrame *fr)
{
    int rc;
    for (int i = 0; i < n; i++) {
        if (!fr[i].done) continue;
        char path[8400], name[1024];
        snprintf(name, sizeof name, "%s", names[i]);
        char *d = strrchr(name, '.');
        if (d) *d = '\0';
        if (fr[i].has_shape) {
            snprintf(path, sizeof path, "%s/%s.pts", lm_dir, name);
            if ((rc = ef_pts_write(path, &fr[i].shape)) < 0) return rc;
        }
        snprintf(path, sizeof path, "%s/%s.fit", lm_dir, name);
        if ((rc = ef_tracker_fit_write(path, &fr[i].info)) < 0) return rc;
    }
    return 0;
}

/* A free backup name lm.bak-<stamp>[-K] for the landmarks folder lm. */
static int backup_name(const char *lm, const char *stamp, char *out, size_t n)
{
    struct stat sb;
    for (int k = 1; k < 1000; k++) {
        if (k == 1) snprintf(out, n, "%s.bak-%s", lm, stamp);
        else snprintf(out, n, "%s.bak-%s-%d", lm, stamp, k);
        if (lstat(out, &sb) != 0) return 0;
    }
    return ef_error_set(EF_ERR_IO, "%s.bak-%s: no free backup name", lm, stamp);
}

/* What track writes in a landmarks folder (the txn's owned patterns). */
static const char *const k_owned[] = {"*.pts", "*.fit", NULL};
/* What describes a frame's .pts beside it (the annotator's hand-correction flags, the fit). */
static const char *const k_sidecars[] = {".flags", ".fit", NULL};

/* Keeps the .pts/.fit files of lm in the new folder bak (hard links, a copy where links fail):
 * the txn merge removes them from lm, bak keeps them. Other entries stay in lm (carried over). */
static int keep_backup(const char *lm, const char *bak)
{
    char **names = NULL, src[8400], dst[8400];
    int n = 0, rc;
    if ((rc = ef_list_dir(lm, NULL, &names, &n)) < 0) return rc;
    if (mkdir(bak, 0777) != 0) {
        rc = ef_error_set(EF_ERR_IO, "%s: cannot create the backup folder", bak);
        goto done;
    }
    for (int i = 0; i < n; i++) {
        size_t l = strlen(names[i]);
        if (!(l > 4 && (!strcmp(names[i] + l - 4, ".pts") || !strcmp(names[i] + l - 4, ".fit")))) continue;
        snprintf(src, sizeof src, "%s/%s", lm, names[i]);
        snprintf(dst, sizeof dst, "%s/%s", bak, names[i]);
        if (!ef_is_file(src) || link(src, dst) == 0) continue;
        size_t len = 0;
        char *data = ef_read_file(src, (size_t)1 << 26, &len);
        rc = data ? ef_write_file_atomic(dst, data, len) : ef_error_code();
        free(data);
        if (rc < 0) goto done;
    }
    rc = 0;
done:
    ef_free_names(names, n);
    return rc;
}

/* The parent folder of path (seq/<id> for its landmarks/), for the sequence lock. */
static void parent_dir(const char *path, char *out, size_t n)
{
    snprintf(out, n, "%s", path);
    char *sl = strrchr(out, '/');
    if (!sl) snprintf(out, n, ".");
    else if (sl == out) out[1] = '\0';
    else *sl = '\0';
}

int ef_tracker_seq_track_folder(EfTracker *t, const char *frames_dir, const char *lm, const EfSeqParams *p,
                                const char *stamp, EfSeqResult *res, char *bak_out, size_t bak_size)
{
    char seqdir[4200], bak[4300];
    char **names = NULL;
    int n = 0, rc;
    EfSeqFrame *fr = NULL;
    EfSeqResult r;
    EfLock *lock = NULL;
    EfTxn *txn = NULL;
    memset(&r, 0, sizeof r);
    r.stop_frame = -1;
    bak[0] = '\0';
    if (bak_out && bak_size) bak_out[0] = '\0';
    if ((rc = ef_tracker_seq_list_frames(frames_dir, &names, &n)) < 0) goto done;
    if (!(fr = malloc((size_t)n * sizeof *fr))) {
        rc = ef_error_set(EF_ERR_NOMEM, "out of memory (%d frames)", n);
        goto done;
    }
    /* the sequence lock (seq/<id>/.lock): another track, fapgen or the annotator on this
     * sequence makes this EF_ERR_BUSY ("locked by another emofap run") */
    parent_dir(lm, seqdir, sizeof seqdir);
    if (ef_is_dir(seqdir) && !(lock = ef_lock_dir(seqdir))) {
        rc = ef_error_code();
        goto done;
    }
    if ((rc = ef_tracker_seq_track(t, frames_dir, names, n, p, fr, &r)) < 0) goto done;
    if (r.stop == EF_SEQ_CANCELLED) goto done; /* rc = 0, lm untouched */
    /* all-or-nothing (core/txn.h): the new landmarks are staged in a unique folder and swapped
     * in; old .pts/.fit are replaced, anything else in lm (notes, hand-made copies, subfolders)
     * is carried over, never deleted */
    if (!(txn = ef_txn_begin(lm, k_owned))) {
        rc = ef_error_code();
        goto done;
    }
    if ((rc = ef_tracker_seq_write(ef_txn_dir(txn), names, n, fr)) < 0) goto done;
    /* old landmarks with points (possibly corrected by hand) are also kept as lm.bak-<stamp> */
    if (ef_tracker_seq_count_pts(lm) > 0) {
        if ((rc = backup_name(lm, stamp ? stamp : "unknown", bak, sizeof bak)) < 0) goto done;
        if ((rc = keep_backup(lm, bak)) < 0) {
            ef_remove_tree(bak);
            bak[0] = '\0';
            goto done;
        }
    }
    /* an old frame's .flags/.fit leave with its .pts (into bak): they describe the old points,
     * not the new tracker output (core/txn.h, ef_txn_sidecars) */
    if ((rc = ef_txn_sidecars(txn, ".pts", k_sidecars)) < 0 || (bak[0] && (rc = ef_txn_backup_dir(txn, bak)) < 0))
        goto done;
    rc = ef_txn_commit(txn);
    txn = NULL;
    if (rc < 0) goto done; /* lm as it was (or committed, said by the message); bak is a copy */
    if (bak_out && bak_size) snprintf(bak_out, bak_size, "%s", bak);
    rc = 0;
done:
    ef_txn_abort(txn);
    ef_lock_release(lock);
    if (res) *res = r;
    free(fr);
    ef_free_names(names, n);
    return rc;
}
