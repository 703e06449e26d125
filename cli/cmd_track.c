/* emofap track: landmarks through a corpus' sequences (seq/<id>/frames -> seq/<id>/landmarks). */
#define _POSIX_C_SOURCE 200809L
#include <time.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/datadir.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "tracker/sequence.h"
#include "tracker/tracker.h"

#define CMD "track"

static const char k_about[] =
    "Tracks the 68 landmarks through every frame of the corpus' sequences (or only the --seq\n"
    "ones): each frame starts from the previous frame's shape; a failed fit (high profile cost,\n"
    "implausible shape, a sudden cost jump, points off the image) triggers re-detection near the\n"
    "last position (dlib's HOG detector, or a cascade), gated by position, size and the fit\n"
    "validator. Writes CORPUS/seq/<id>/landmarks/NNNNNN.pts and NNNNNN.fit (fit quality 0..1,\n"
    "predicted error, per-point confidence, status; see docs/tracker.md) for each frame\n"
    "NNNNNN.<ext> in seq/<id>/frames/. Frames where no face was found get the last good shape\n"
    "(or none before the first face) with status 'lost'. At the end it prints, per sequence,\n"
    "the lost frames (as stretches), then the quality's median and the five lowest-quality\n"
    "frames: the ones to look at first.\n"
    "\n"
    "Existing landmarks are never overwritten by default: they may hold points corrected by\n"
    "hand in the annotator. Sequences whose landmarks/ folder already holds .pts files are\n"
    "skipped (each named in a warning, counted in the summary) and the others tracked (exit 0\n"
    "if they succeed); when every selected sequence is skipped, track exits 2 and changes\n"
    "nothing. --force re-tracks them and keeps the old .pts/.fit in\n"
    "seq/<id>/landmarks.bak-YYYYMMDDTHHMMSSZ/ (UTC time of the run; never deleted by emofap).\n"
    "\n"
    "--adapt re-tracks the frames not corrected by hand (landmarks/NNNNNN.flags) from the\n"
    "corrected ones, with models adapted to them: between two corrected frames from both, and\n"
    "beyond the first and the last for --adapt-horizon frames, fading into the present points;\n"
    "frames farther away are left as they are (docs/tracker.md, \"Local adaptation\"). Exit 2\n"
    "when a sequence has no corrected frame.\n"
    "\n"
    "A sequence's landmarks folder is replaced all-or-nothing, only when the whole sequence\n"
    "succeeded; other files in it (notes, copies, subfolders) are kept. Each sequence is locked\n"
    "while it is tracked: a sequence another emofap run (track, fapgen, the annotator) holds\n"
    "fails with exit 2 \"locked by another emofap run\".";

/* The progress bar follows the frames of every worker. */
static int on_frames(void *user, long frames_done)
{
    (void)user;
    ef_progress_step(frames_done);
    return 0;
}

/* The sequences to work on: the --seq ones (n_ids of them in ids, each once, all in c) or, with
 * none, every sequence of c. *out (caller frees) and *n_out. Returns 0, or the exit code after
 * printing the error. */
static int select_ids(const EfCorpus *c, const char **ids, int n_ids, const char ***out, int *n_out)
{
    int *idx = NULL, n = 0;
    /* the --seq ids (each must exist: the message names the nearest; a sequence named twice
     * would be tracked twice at once into the same folder: once), or every sequence */
    if (ef_corpus_select(c, ids, n_ids, &idx, &n) != 0) return ef_cli_fail(CMD);
    const char **sel = calloc((size_t)n + 1, sizeof *sel);
    if (!sel) {
        free(idx);
        return 1;
    }
    for (int i = 0; i < n; i++) sel[i] = ef_corpus_seq(c, idx[i])->id;
    free(idx);
    *out = sel;
    *n_out = n;
    return 0;
}

/* Never overwrite landmarks silently: they may hold hand corrections. The sequences of ids that
 * have them are dropped from ids (each reported; *n_skipped counts them); when none is left,
 * exit 2 and nothing changes. Returns 0 or the exit code. */
static int skip_existing(const EfCorpus *c, const char **ids, int *n_ids, int *n_skipped)
{
    int k = 0;
    char lm[4096];
    *n_skipped = 0;
    for (int i = 0; i < *n_ids; i++) {
        int np = ef_corpus_seq_path(c, ids[i], "landmarks", lm, sizeof lm) < 0 ? 0 : ef_tracker_seq_count_pts(lm);
        if (np > 0) {
            ef_log_warn("%s: skipped: %s already holds %d .pts file%s (they may hold points corrected by hand; "
                        "--force re-tracks, keeping the old ones in landmarks.bak-<UTC time>/)",
                        ids[i], lm, np, np == 1 ? "" : "s");
            (*n_skipped)++;
        } else {
            ids[k++] = ids[i];
        }
    }
    *n_ids = k;
    if (k == 0 && *n_skipped > 0)
        return ef_cli_usage_error(CMD,
                                  "every selected sequence (%d) already has landmarks; they may hold points "
                                  "corrected by hand, so nothing was changed. Re-run with --force to re-track "
                                  "(the old folder is kept as landmarks.bak-<UTC time>/), or pick other "
                                  "sequences with --seq",
                                  *n_skipped);
    return 0;
}

/* Per sequence, where to start correcting: the lost frames (as stretches), then the lowest
 * quality; the hint names the sequence with the most lost frames, else the one with the worst
 * frame. */
static void print_summaries(const EfCorpus *c, const char *root, const char **ids, int n_ids)
{
    const char *worst_id = NULL;
    double worst_q = 2;
    int worst_lost = 0;
    for (int i = 0; i < n_ids; i++) {
        char lm[4096];
        EfSeqSummary sm;
        if (ef_corpus_seq_path(c, ids[i], "landmarks", lm, sizeof lm) < 0 || ef_tracker_seq_summary(lm, &sm) < 0) {
            ef_log_warn("%s: no summary: %s", ids[i], ef_error_message());
            ef_error_clear();
            continue;
        }
        int nl = sm.n_status[EF_TRACK_LOST];
        if (sm.n_worst == 0 && nl == 0) continue; /* (the counts were logged by the tracking) */
        printf("%s:", ids[i]);
        if (nl > 0) {
            printf(" lost %d frame%s (no face found):", nl, nl == 1 ? "" : "s");
            for (int k = 0; k < sm.n_lost_runs; k++) {
                int one = !strcmp(sm.lost_first[k], sm.lost_last[k]);
                printf("%s %s%s%s", k ? "," : "", sm.lost_first[k], one ? "" : "-", one ? "" : sm.lost_last[k]);
            }
            printf("%s;", sm.lost_runs_more ? ", ..." : "");
        }
        if (sm.n_worst > 0) {
            printf(" quality median %.2f; lowest:", sm.quality_median);
            for (int k = 0; k < sm.n_worst; k++) printf(" %s (%.2f)", sm.worst[k], sm.worst_quality[k]);
        }
        printf("\n");
        double q0 = sm.n_worst > 0 ? sm.worst_quality[0] : 2;
        if (nl > worst_lost || (nl == worst_lost && q0 < worst_q)) worst_lost = nl, worst_q = q0, worst_id = ids[i];
    }
    if (worst_id)
        printf("look at those first, e.g. emofap gui %s --seq %s --mode landmarks (its worst-first queue)\n", root,
               worst_id);
}

/* Tracks the sequences ids of c (EfCorpusTrackParams tp without its stamp and progress), with a
 * progress bar over their frames. Returns 0 or the exit code. */
static int run_tracking(const EfCorpus *c, const char **ids, int n_ids, EfCorpusTrackParams *tp, EfCorpusTrackResult *job)
{
    char stamp[32];
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tmv);
    long total = 0;
    for (int i = 0; i < n_ids; i++) total += ef_corpus_seq(c, ef_corpus_find(c, ids[i]))->n_frames;
    tp->stamp = stamp;
    tp->progress = on_frames;
    ef_progress_begin("track", total > 0 ? total : 1);
    int trc = ef_tracker_track_corpus(c, ids, n_ids, tp, job);
    ef_progress_end();
    tp->stamp = NULL;
    return trc < 0 ? ef_cli_fail(CMD) : 0;
}

int ef_cli_track(int argc, char **argv)
{
    const char *model = NULL, *cascade = NULL;
    char def_model[4096];
    const char **args = calloc((size_t)argc + 1, sizeof *args), *pos[1] = {NULL}, **ids = NULL;
    int rc = 2, force = 0, backend = 0, adapt = 0, n_ids = 0, n_skipped = 0;
    long jobs = 1, horizon = -1;
    double smooth = 0, prior = -1;
    EfCorpus *c = NULL;
    if (!args) return 1;
    EfOptList seqs = {args, 0, argc + 1}, positional = {pos, 0, 1};
    const EfOpt opts[] = {
        EF_OPTION_LIST("--seq", 0, &seqs, "ID", "track only this sequence (repeatable)"),
        EF_OPTION_INT(NULL, 'j', &jobs, "N", 1, 64, "sequences tracked in parallel, 1..64 (default 1)"),
        EF_OPTION_FLAG("--force", 0, &force, "re-track sequences that already have landmarks (the old landmarks/\n"
                                             "folder is kept as landmarks.bak-<UTC time>/; default: refuse)"),
        EF_OPTION_FLAG("--adapt", 0, &adapt, "adapt the model to the hand-corrected frames (.flags) and re-track\n"
                                             "the other frames (see above)"),
        EF_OPTION_DOUBLE("--adapt-prior", 0, &prior, "P", 0, 1e9, "with --adapt: the generic model counts as P frames against the\n"
                                                            "corrected ones (default 2; 1e9 = re-track from them unadapted)"),
        EF_OPTION_INT("--adapt-horizon", 0, &horizon, "N", 0, 1000000, "with --adapt: frames re-tracked before the first and after the\n"
                                                                   "last corrected frame, fading into the present points (default\n"
                                                                   "50; 0 = to the ends; the frames beyond are left as they are)"),
        EF_OPTION_STRING("--model", 0, &model, "M", "tracker model (default SAMPLE_DATA/" EF_DATA_TRACKER_MODEL ")"),
        EF_OPTION_DOUBLE("--smooth", 0, &smooth, "A", 0, 0.95,
                         "temporal smoothing of the written points, 0 <= A <= 0.95: out = A*previous\n"
                         "out + (1-A)*fit, reset at re-detections (default 0 = off)"),
        EF_OPTION_CHOICE("--backend", 0, &backend, "B", ef_cli_backends,
                         "asm (default) or dlib (detect + predict every frame)" EF_CLI_NO_DLIB_NOTE),
        EF_OPTION_STRING("--cascade", 0, &cascade, "XML",
                         "use this Haar/LBP cascade as the face detector (default: dlib's HOG\n"
                         "detector when built with dlib, else " EF_TRACKER_DEFAULT_CASCADE ")"),
    };
    const EfOptSpec spec = {.cmd = CMD, .usage = "CORPUS [--seq ID]... [-j N] [--model M] [--force] [options]",
                            .about = k_about, .opts = opts, .n_opts = (int)(sizeof opts / sizeof opts[0]),
                            .positional = &positional, .pos_names = "CORPUS", .min_pos = 1};
    if ((rc = ef_opt_parse(&spec, argc, argv)) != EF_OPT_CONTINUE) goto done;
    const char *root = pos[0];
    int use_dlib = backend == 1;
    if ((rc = ef_cli_check_dlib(CMD, use_dlib)) != 0) goto done;
    model = ef_cli_tracker_model(model, def_model, sizeof def_model);
    if (!use_dlib && !ef_is_file(model)) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no such tracker model", model);
        rc = ef_cli_fail(CMD);
        goto done;
    }
    if (!(c = ef_corpus_open(root))) {
        rc = ef_cli_fail(CMD);
        goto done;
    }
    if ((rc = select_ids(c, args, seqs.n, &ids, &n_ids)) != 0) goto done;
    if (adapt) {
        rc = ef_cli_track_adapt(c, ids, n_ids, model, use_dlib, prior, (int)horizon);
        goto done;
    }
    if (!force && (rc = skip_existing(c, ids, &n_ids, &n_skipped)) != 0) goto done;
    EfCorpusTrackParams tp;
    ef_tracker_corpus_params_default(&tp);
    tp.model = model;
    tp.cascade = cascade;
    tp.use_dlib = use_dlib;
    tp.smooth = smooth;
    tp.force = force;
    tp.jobs = (int)jobs;
    EfCorpusTrackResult job;
    if ((rc = run_tracking(c, ids, n_ids, &tp, &job)) != 0) goto done;
    print_summaries(c, root, ids, n_ids);
    if (n_skipped + job.skipped_late > 0)
        printf("tracked %d sequence%s; skipped %d that already had landmarks (see the warnings; --force re-tracks)\n",
               n_ids - job.skipped_late, n_ids - job.skipped_late == 1 ? "" : "s", n_skipped + job.skipped_late);
    rc = 0;
done:
    free(ids);
    free(args);
    ef_corpus_free(c);
    return rc;
}
