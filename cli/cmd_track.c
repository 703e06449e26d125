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
    "the quality's median and the five lowest-quality frames: the ones to look at first.\n"
    "\n"
    "Existing landmarks are never overwritten by default: they may hold points corrected by\n"
    "hand in the annotator. Sequences whose landmarks/ folder already holds .pts files are\n"
    "skipped (each named in a warning, counted in the summary) and the others tracked (exit 0\n"
    "if they succeed); when every selected sequence is skipped, track exits 2 and changes\n"
    "nothing. --force re-tracks them and keeps the old .pts/.fit in\n"
    "seq/<id>/landmarks.bak-YYYYMMDDTHHMMSSZ/ (UTC time of the run; never deleted by emofap).\n"
    "\n"
    "--adapt re-tracks the frames not corrected by hand (landmarks/NNNNNN.flags) with a model\n"
    "adapted to the corrected ones (docs/tracker.md); exit 2 when a sequence has none.\n"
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

int ef_cli_track(int argc, char **argv)
{
    const char *model = NULL, *cascade = NULL;
    char def_model[4096];
    const char **ids = calloc((size_t)argc + 1, sizeof *ids), *pos[1] = {NULL};
    int rc = 2, force = 0, backend = 0, adapt = 0;
    long jobs = 1;
    double smooth = 0, prior = 5;
    EfCorpus *c = NULL;
    if (!ids) return 1;
    EfOptList seqs = {ids, 0, argc + 1}, positional = {pos, 0, 1};
    const EfOpt opts[] = {
        EF_OPTION_LIST("--seq", 0, &seqs, "ID", "track only this sequence (repeatable)"),
        EF_OPTION_INT(NULL, 'j', &jobs, "N", 1, 64, "sequences tracked in parallel, 1..64 (default 1)"),
        EF_OPTION_FLAG("--force", 0, &force, "re-track sequences that already have landmarks (the old landmarks/\n"
                                             "folder is kept as landmarks.bak-<UTC time>/; default: refuse)"),
        EF_OPTION_FLAG("--adapt", 0, &adapt, "adapt the model to the hand-corrected frames (.flags) and re-track\n"
                                             "the other frames (see above)"),
        EF_OPTION_DOUBLE("--adapt-prior", 0, &prior, "P", 0, 1e9, "with --adapt: the generic model counts as P frames against the\n"
                                                            "corrected ones (default 5; 1e9 = re-track from them unadapted)"),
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
    rc = 2;
    const char *root = pos[0];
    int n_ids = seqs.n;
    int use_dlib = backend == 1;
    if ((rc = ef_cli_check_dlib(CMD, use_dlib)) != 0) goto done;
    rc = 2;
    model = ef_cli_tracker_model(model, def_model, sizeof def_model);
    if (!use_dlib && !ef_is_file(model)) {
        rc = ef_error_set(EF_ERR_NOTFOUND, "%s: no such tracker model", model);
        rc = ef_cli_fail(CMD);
        goto done;
    }
    if (!(c = ef_corpus_open(root))) {
        rc = ef_cli_fail(CMD);
        goto done;
    }
    if (n_ids == 0) {
        for (int i = 0; i < ef_corpus_count(c) && i < argc; i++) ids[n_ids++] = ef_corpus_seq(c, i)->id;
        if (ef_corpus_count(c) > argc) { /* more sequences than argv slots */
            free(ids);
            ids = calloc((size_t)ef_corpus_count(c), sizeof *ids);
            if (!ids) {
                rc = 1;
                goto done;
            }
            n_ids = 0;
            for (int i = 0; i < ef_corpus_count(c); i++) ids[n_ids++] = ef_corpus_seq(c, i)->id;
        }
    } else {
        for (int i = 0; i < n_ids; i++)
            if (ef_corpus_find(c, ids[i]) < 0) {
                ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence '%s' in corpus.tsv", root, ids[i]);
                rc = ef_cli_fail(CMD);
                goto done;
            }
        /* a sequence named twice would be tracked twice at once into the same folder */
        int k = 0;
        for (int i = 0; i < n_ids; i++) {
            int dup = 0;
            for (int j = 0; j < k; j++) dup |= !strcmp(ids[j], ids[i]);
            if (!dup) ids[k++] = ids[i];
        }
        n_ids = k;
    }
    if (adapt) {
        rc = ef_cli_track_adapt(c, ids, n_ids, model, use_dlib, prior);
        goto done;
    }
    /* never overwrite landmarks silently: they may hold hand corrections. Sequences that have
     * them are skipped (reported); the others are tracked. Nothing left to track: exit 2. */
    int n_skipped = 0;
    if (!force) {
        int k = 0;
        char lm[4096];
        for (int i = 0; i < n_ids; i++) {
            int np = ef_corpus_seq_path(c, ids[i], "landmarks", lm, sizeof lm) < 0 ? 0 : ef_tracker_seq_count_pts(lm);
            if (np > 0) {
                ef_log_warn("%s: skipped: %s already holds %d .pts file%s (they may hold points corrected by hand; "
                            "--force re-tracks, keeping the old ones in landmarks.bak-<UTC time>/)",
                            ids[i], lm, np, np == 1 ? "" : "s");
                n_skipped++;
            } else {
                ids[k++] = ids[i];
            }
        }
        n_ids = k;
        if (n_ids == 0 && n_skipped > 0) {
            rc = ef_cli_usage_error(CMD,
                                    "every selected sequence (%d) already has landmarks; they may hold points "
                                    "corrected by hand, so nothing was changed. Re-run with --force to re-track "
                                    "(the old folder is kept as landmarks.bak-<UTC time>/), or pick other "
                                    "sequences with --seq",
                                    n_skipped);
            goto done;
        }
    }
    char stamp[32];
    time_t now = time(NULL);
    struct tm tmv;
    gmtime_r(&now, &tmv);
    strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &tmv);
    long total = 0;
    for (int i = 0; i < n_ids; i++) total += ef_corpus_seq(c, ef_corpus_find(c, ids[i]))->n_frames;
    EfCorpusTrackParams tp;
    ef_tracker_corpus_params_default(&tp);
    tp.model = model;
    tp.cascade = cascade;
    tp.use_dlib = use_dlib;
    tp.smooth = smooth;
    tp.stamp = stamp;
    tp.force = force;
    tp.jobs = (int)jobs;
    tp.progress = on_frames;
    EfCorpusTrackResult job;
    ef_progress_begin("track", total > 0 ? total : 1);
    int trc = ef_tracker_track_corpus(c, ids, n_ids, &tp, &job);
    ef_progress_end();
    if (trc < 0) {
        rc = ef_cli_fail(CMD);
        goto done;
    }
    /* per sequence: where to start correcting (the lowest quality); the hint names the sequence
     * with the worst frame */
    const char *worst_id = NULL;
    double worst_q = 2;
    for (int i = 0; i < n_ids; i++) {
        char lm[4096];
        EfSeqSummary sm;
        if (ef_corpus_seq_path(c, ids[i], "landmarks", lm, sizeof lm) < 0 || ef_tracker_seq_summary(lm, &sm) < 0) {
            ef_log_warn("%s: no summary: %s", ids[i], ef_error_message());
            ef_error_clear();
            continue;
        }
        if (sm.n_worst == 0) continue; /* (the counts were logged by the tracking) */
        printf("%s: quality median %.2f; lowest:", ids[i], sm.quality_median);
        for (int k = 0; k < sm.n_worst; k++) printf(" %s (%.2f)", sm.worst[k], sm.worst_quality[k]);
        printf("\n");
        if (sm.worst_quality[0] < worst_q) worst_q = sm.worst_quality[0], worst_id = ids[i];
    }
    if (worst_id)
        printf("look at those first, e.g. emofap gui %s --seq %s --mode landmarks (its worst-first queue)\n", root,
               worst_id);
    if (n_skipped + job.skipped_late > 0)
        printf("tracked %d sequence%s; skipped %d that already had landmarks (see the warnings; --force re-tracks)\n",
               n_ids - job.skipped_late, n_ids - job.skipped_late == 1 ? "" : "s", n_skipped + job.skipped_late);
    rc = 0;
done:
    free(ids);
    ef_corpus_free(c);
    return rc;
}
