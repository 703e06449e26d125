/* emofap track --adapt: person-specific re-track of the sequences (tracker/sequence.h's
 * ef_tracker_seq_adapt_folder); kept apart from cmd_track.c (300-line budget). */
#include "cli/cli.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/lock.h"
#include "core/log.h"
#include "tracker/sequence.h"
#include "tracker/tracker.h"

#define CMD "track"

/* --adapt: one sequence after the other; EF_ERR_RANGE (no corrected frame) exits 2. */
int ef_cli_track_adapt(const EfCorpus *c, const char **ids, int n_ids, const char *model, int use_dlib,
                       double prior, int horizon)
{
    char frames[4096], lm[4096], seqdir[4096];
    int rc = 0, nc = 0;
    EfTracker *t = NULL;
    EfSeqResult r;
    EfAdaptParams ap;
    ef_tracker_adapt_params_default(&ap);
    if (prior >= 0) ap.prior = prior;
    if (horizon >= 0) ap.horizon = horizon;
    if (use_dlib) return ef_cli_usage_error(CMD, "--adapt adapts the ASM model: not with --backend dlib");
    if (!(t = ef_tracker_load(model))) return ef_cli_fail(CMD);
    for (int i = 0; i < n_ids && rc == 0; i++) {
        EfLock *lock = NULL;
        if ((rc = ef_corpus_seq_path(c, ids[i], "frames", frames, sizeof frames)) < 0 ||
            (rc = ef_corpus_seq_path(c, ids[i], "landmarks", lm, sizeof lm)) < 0 ||
            (rc = ef_corpus_seq_path(c, ids[i], ".", seqdir, sizeof seqdir)) < 0 ||
            (!(lock = ef_lock_dir(seqdir)) && (rc = ef_error_code()) < 0) || /* busy: exit 2 */
            (rc = ef_tracker_seq_adapt_folder(t, frames, lm, &ap, NULL, &nc, &r)) < 0) {
            if (rc == EF_ERR_RANGE && nc == 0) rc = ef_cli_usage_error(CMD, "sequence %s: %s; correct some frames in "
                                                       "the annotator's landmarks mode first", ids[i], ef_error_message());
            else rc = (ef_error_prefix("sequence %s", ids[i]), ef_cli_fail(CMD));
        } else ef_log_info("%s: adapted to %d corrected frames, re-tracked %d frames (%d re-detections, %d lost)", ids[i],
                           nc, r.n_done, r.redetected, r.lost);
        ef_lock_release(lock);
    }
    ef_tracker_free(t);
    return rc;
}

