/* emofap tracker: sequence tracking — the workflow behind `emofap track` and the annotator's
 * propagate / re-track: landmarks through a folder of frames (NNNNNN.<image ext>), from a given
 * frame and (optionally) a given start shape, forward or backward, with progress and cancel
 * callbacks; it stops before a frame the caller protects (e.g. corrected by hand) or whose fit
 * quality drops below a threshold; optional temporal smoothing; and the all-or-nothing
 * replacement of a sequence's landmarks/ folder (old one kept as landmarks.bak-<stamp>/).
 *
 * Typical use (CLI):  ef_tracker_seq_track_folder(t, frames, lm, &p, stamp, &res, bak, n);
 * Typical use (GUI, re-track after a correction at frame k):
 *     ef_tracker_seq_list_frames(frames, &names, &n);
 *     p.start = k; p.start_shape = &corrected; p.direction = +1; p.protect = corrected_flags;
 *     ef_tracker_seq_track(t, frames, names, n, &p, out, &res);   // out: n EfSeqFrame
 *     ef_tracker_seq_write(lm, names, n, out);                      // only processed frames */
#ifndef EF_TRACKER_SEQUENCE_H
#define EF_TRACKER_SEQUENCE_H

#include <stddef.h>

#include "core/corpus.h"
#include "core/shape.h"
#include "tracker/tracker.h"

#ifdef __cplusplus
extern "C" {
#endif

struct EfDlib; /* adapters/dlib.h (optional backend) */

/* Progress: called after each processed frame with its index and the number processed so far.
 * Return nonzero to cancel (the run stops after that frame). */
typedef int (*EfSeqProgressFn)(void *user, int frame, int done);

typedef struct {
    int start;                   /* index (into names) of the first frame (default 0) */
    int direction;               /* +1 forward (default) or -1 backward */
    int count;                   /* process at most this many frames (0 = to the end) */
    const EfShape *start_shape;  /* NULL (default): frame `start` is tracked from a detection.
                                  * Otherwise the shape of frame `start` (e.g. corrected by hand):
                                  * it seeds the tracker, frame `start` itself is not processed
                                  * nor written, and tracking begins at start + direction. */
    double smooth;               /* 0 <= A <= 0.95: out = A*previous out + (1-A)*fit for frames
                                  * tracked from the previous one; reset at (re-)detections (0) */
    double min_quality;          /* stop before writing a frame whose quality is below (0 = never) */
    const unsigned char *protect; /* NULL or n flags: protect[i] != 0 stops the run before frame i */
    EfSeqProgressFn progress;    /* NULL = none */
    void *user;                  /* passed to progress */
    struct EfDlib *dlib;         /* non-NULL: dlib detect + predict on every frame instead of the
                                  * ASM tracker (the tracker argument may then be NULL) */
} EfSeqParams;

/* Defaults (above). */
void ef_tracker_seq_params_default(EfSeqParams *p);

/* dlib's face detection + 68-point prediction on the 8-bit gray image g, as a fit: *s the
 * points, *fi a detection's record (status EF_TRACK_DETECTED, quality 1, every point's
 * confidence 1, no NME estimate or validator score: -1). The one conversion `emofap detect
 * --backend dlib` and sequence tracking with p->dlib use. Returns 0, EF_ERR_NOFACE when dlib
 * finds no face (also for an image under 32 x 32), EF_ERR_USAGE in a build without dlib. */
int ef_tracker_dlib_fit(struct EfDlib *dl, const EfImage *g, EfShape *s, EfFitInfo *fi);

/* The result for one frame. */
typedef struct {
    EfShape shape;  /* the written points (smoothed; the last good shape when lost) */
    EfFitInfo info; /* fit quality and status */
    int done;       /* 1 if the frame was processed (then its .fit is written) */
    int has_shape;  /* 1 if it has points (0: lost before any face; only a .fit) */
} EfSeqFrame;

enum {
    EF_SEQ_END = 0,       /* reached the end of the range */
    EF_SEQ_PROTECTED = 1, /* stopped before a protected frame (stop_frame) */
    EF_SEQ_QUALITY = 2,   /* stopped before a frame whose quality < min_quality (stop_frame) */
    EF_SEQ_CANCELLED = 3, /* the progress callback asked to stop */
};

typedef struct {
    int n_done;         /* frames processed */
    int lost, redetected;
    double quality_sum; /* sum of the processed frames' quality */
    int stop;           /* EF_SEQ_* */
    int stop_frame;     /* the frame index the run stopped before (-1 at the end / cancelled) */
} EfSeqResult;

/* Sorted names of the image frames (ef_image_is_image_name: core/image.h's one list, any case) in
 * frames_dir. *names (caller frees with ef_free_names) and *n. EF_ERR_NOTFOUND when the folder
 * is absent or holds no image frames. */
int ef_tracker_seq_list_frames(const char *frames_dir, char ***names, int *n);

/* Tracks frames frames_dir/names[i] as set by p (NULL = defaults) and fills out[i] (n entries,
 * caller-owned; entries not processed get done = 0). res may be NULL. t may be NULL only with
 * p->dlib. Returns 0 (also when stopped or cancelled: see res->stop), EF_ERR_RANGE for a bad
 * start/direction, or the error of an unreadable frame (message names its path). Not
 * thread-safe on one EfTracker (detection): one tracker per thread. */
int ef_tracker_seq_track(EfTracker *t, const char *frames_dir, char *const *names, int n, const EfSeqParams *p,
                         EfSeqFrame *out, EfSeqResult *res);

/* Writes lm_dir/<stem>.pts (when has_shape) and <stem>.fit for every processed frame (done),
 * each file atomically; other files are not touched. Returns 0 or the first write error. */
int ef_tracker_seq_write(const char *lm_dir, char *const *names, int n, const EfSeqFrame *fr);

/* Number of .pts files in dir (0 when absent or unreadable). */
int ef_tracker_seq_count_pts(const char *dir);

/* The whole-sequence workflow of `emofap track`: under the sequence lock (the parent of lm_dir,
 * seq/<id>/.lock: EF_ERR_BUSY when another run holds it), tracks every frame of frames_dir
 * (p->start / count / direction honoured; p NULL = defaults), then, only if that succeeded and
 * was not cancelled, replaces lm_dir all-or-nothing (core/txn.h: staged in a unique folder,
 * swapped in; its .pts/.fit replaced, any other entry carried over, never deleted). When the
 * old lm_dir holds .pts files, they (and its .fit) are also kept in lm_dir.bak-<stamp>[-K]
 * (its name copied to bak, "" if none; bak may be NULL). On any failure, kill or cancel lm_dir
 * is unchanged. res may be NULL. Returns 0 (check res->stop for a cancel) or an error. */
int ef_tracker_seq_track_folder(EfTracker *t, const char *frames_dir, const char *lm_dir, const EfSeqParams *p,
                                const char *stamp, EfSeqResult *res, char *bak, size_t bak_size);

/* ---- person-specific adaptation (the 300-VW protocol: generic fit, correct a few frames,
 * adapt, re-track; tracker/adapt.c) ----
 *
 * Local, not one global model: every re-tracked frame t gets its own adapted model, built from
 * the corrected frames near it in time, and frames far from every correction are left as they
 * were, so corrections clustered in one stretch cannot spoil another (docs/tracker.md, "Local
 * adaptation"). For frame t, with the corrected frames t_k (n_c of them) and H = horizon:
 *     kappa_k = exp(-|t - t_k| / tau)            (tau = 0: every kappa_k = 1)
 *     h(t)    = 1 between two corrected frames at most 8 H apart; elsewhere (before the first,
 *               after the last, inside a longer gap) max(0, 1 - d / (H + 1)) at distance d from
 *               the nearest corrected frame  (H = 0: h = 1 everywhere)
 *     w(t)    = h(t) n_c / (n_c + prior)
 *     mu'(t)  = (1 - w) mu + w sum_k kappa_k p_k / sum_k kappa_k    (profile means, every level)
 *     m'(t)   = (1 - w) m  + w sum_k kappa_k s_k / sum_k kappa_k    (mean shape)
 * with p_k the profiles sampled at corrected shape k and s_k that shape similarity-aligned to m;
 * covariances, modes and thresholds stay the generic model's, and the jaw sub-model (generic,
 * London stills) gives way to the adapted global fit's jaw in proportion min(1, 2 w).
 * The re-track runs outward from the corrected frames as far as h > 0; between two corrected
 * frames at most 8 H apart from both (both_ways), the two runs blended with weights in
 * proportion to the share of the gap still ahead of each, times exp(-(d / 0.03)^2) of each
 * run's distance d to the previous points (mean point distance over the eye distance), so that
 * a run that drifted away is outvoted. The result is h x re-tracked + (1 - h) x previous points;
 * frames with h = 0, and lost re-tracked frames that have previous points, are not touched. */

typedef struct {
    double prior; /* weight of the generic model, in frames (default 2) */
    int profiles; /* adapt the per-point gray-level profile means (default 1) */
    int shape;    /* adapt the mean shape (default 1) */
    double tau;   /* time scale of a corrected frame's weight, in frames (default 300; 0 = all alike) */
    int horizon;  /* H: how far the re-track reaches from the corrected frames (h above; default
                   * 50; 0 = every frame, the issue 11 behaviour with prior 5, tau 0, both_ways 0) */
    int both_ways; /* frames between two corrected ones tracked from both and blended (default 1) */
} EfAdaptParams;

/* Defaults (above). */
void ef_tracker_adapt_params_default(EfAdaptParams *p);

/* A re-track in progress, stepped by the caller (the CLI runs it to the end, the GUI a chunk per
 * displayed frame with a progress bar). */
typedef struct EfRetrack EfRetrack;

/* Prepares the re-track of the n frames frames_dir/names[i] around the frames corrected[i] != 0,
 * whose shapes[i] seed it (the corrected frames' images are read here, to sample their profiles).
 * prev (may be NULL) holds each frame's present points where has_prev[i] != 0: the re-track
 * blends into them at its ends and leaves the frames beyond the horizon to them. Everything is
 * copied (the arguments may be freed after the call). ap NULL = defaults. Returns a new object
 * (free with ef_tracker_retrack_free) or NULL (EF_ERR_RANGE "no corrected frames" when none is
 * corrected or the parameters are out of range; a frame's read error, naming it). */
EfRetrack *ef_tracker_retrack_new(const EfTracker *t, const char *frames_dir, char *const *names, int n,
                                  const EfShape *shapes, const unsigned char *corrected, const EfShape *prev,
                                  const unsigned char *has_prev, const EfAdaptParams *ap);
/* Tracks up to max_frames more frames (max_frames <= 0: all that remain). Returns 1 while frames
 * remain, 0 when the re-track is complete (the result is then final), or an error (the frame's
 * read error, naming its path). */
int ef_tracker_retrack_step(EfRetrack *r, int max_frames);
/* Frames tracked so far and in all (a frame between two corrected ones counts twice with
 * both_ways). */
void ef_tracker_retrack_progress(const EfRetrack *r, int *done, int *total);
/* The result (n entries, owned by r; final once ef_tracker_retrack_step returned 0): done = 1 for
 * every frame to write — never a corrected frame, nor one beyond the horizon — with its points
 * and .fit info; res (may be NULL) gets the counts (n_done, lost, redetected, quality_sum). */
const EfSeqFrame *ef_tracker_retrack_frames(const EfRetrack *r, EfSeqResult *res);
void ef_tracker_retrack_free(EfRetrack *r);

/* The folder workflow of `emofap track --adapt`: the corrected frames are those whose
 * lm_dir/NNNNNN.flags (core/lmflags.h) marks any point corrected (their .pts is read); adapts t to
 * them, re-tracks the other frames in memory (ef_tracker_retrack_*, the frames' present .pts as
 * prev; p's progress callback, if any, after each frame, nonzero cancels), then writes the
 * re-tracked frames' .pts and .fit (each file atomically; nothing is written when tracking failed
 * or was cancelled; the corrected frames' files and those beyond the horizon are never touched).
 * *n_corrected (may be NULL) gets their count. Returns 0 or an error (EF_ERR_RANGE "no frame has
 * corrected points" when there is none). */
int ef_tracker_seq_adapt_folder(const EfTracker *t, const char *frames_dir, const char *lm_dir, const EfAdaptParams *ap,
                                const EfSeqParams *p, int *n_corrected, EfSeqResult *res);

/* ---------------------------------------------------------------- what a tracked folder holds
 *
 * The summary `emofap track` prints per sequence: counts by status and the frames most in need
 * of a look, from the NNNNNN.fit files of a landmarks folder: the lost frames first (no face was
 * found: their points are only the last good shape), as stretches of consecutive frames, then
 * the lowest-quality frames among the others. */
#define EF_SEQ_SUMMARY_WORST 5
#define EF_SEQ_SUMMARY_LOST 8
typedef struct {
    int frames;                     /* .fit files read */
    int n_status[EF_TRACK_LOST + 1]; /* by EF_TRACK_* status (fit, detected, redetected, lost) */
    double quality_median;          /* over the frames that are not lost (-1: none) */
    int n_lost_runs;                /* stretches of lost frames (consecutive in the sorted names)
                                     * listed, the first EF_SEQ_SUMMARY_LOST at most; */
    int lost_runs_more;             /* 1 if there were more (n_status[EF_TRACK_LOST] counts them all) */
    char lost_first[EF_SEQ_SUMMARY_LOST][64], lost_last[EF_SEQ_SUMMARY_LOST][64]; /* names (no .fit) */
    int n_worst;                    /* <= EF_SEQ_SUMMARY_WORST */
    char worst[EF_SEQ_SUMMARY_WORST][64]; /* the lowest-quality frames' names (without .fit), worst first */
    double worst_quality[EF_SEQ_SUMMARY_WORST];
} EfSeqSummary;
/* Reads every .fit of dir. Returns 0, or the first parse error (path:line); a folder without
 * .fit files gives frames = 0. */
int ef_tracker_seq_summary(const char *dir, EfSeqSummary *out);

/* ---------------------------------------------------------------- a corpus on threads
 *
 * `emofap track CORPUS [-j N]`: every listed sequence through ef_tracker_seq_track_folder
 * (frames/ -> landmarks/, all-or-nothing, the old folder kept as landmarks.bak-<stamp> with
 * force), on jobs worker threads, each with its own tracker. Each sequence is locked while it
 * is tracked (core/lock.h: another run holding it fails the call with EF_ERR_BUSY); without
 * force a sequence whose landmarks another run wrote since the caller's check is skipped and
 * counted. The first error stops the other workers after their current sequence. */
typedef struct {
    const char *model;   /* ASM model file (unused with use_dlib) */
    const char *cascade; /* face detector cascade; NULL = the default (dlib HOG when built) */
    int use_dlib;        /* dlib's detector + predictor on every frame instead of the ASM */
    double smooth;       /* EfSeqParams.smooth */
    int force;           /* re-track sequences that have landmarks (backup kept) */
    int jobs;            /* worker threads, >= 1 (default 1; at most one per sequence) */
    const char *stamp;   /* the backup folder's suffix (the caller's UTC time of the run) */
    /* frames done so far over all workers (called under a lock); nonzero cancels: the
     * sequences in progress keep their old landmarks. May be NULL. */
    int (*progress)(void *user, long frames_done);
    void *user;
} EfCorpusTrackParams;
typedef struct {
    int tracked;      /* sequences tracked */
    int skipped_late; /* skipped: another run tracked them after the caller's check */
    long frames;      /* frames tracked */
} EfCorpusTrackResult;
void ef_tracker_corpus_params_default(EfCorpusTrackParams *p);
/* ids: n_ids sequence ids of c (caller-owned). Returns 0 or the first error (EF_ERR_BUSY for a
 * sequence another run holds; EF_ERR_USAGE "cancelled" when progress asked to stop). */
int ef_tracker_track_corpus(const EfCorpus *c, const char *const *ids, int n_ids, const EfCorpusTrackParams *p,
                            EfCorpusTrackResult *res);

#ifdef __cplusplus
}
#endif
#endif
