/* emofap fapgen: landmarks -> the MPEG-4 FAPs (seq/<id>/faps.fap) and the trainer's
 * observations (seq/<id>/obs.csv, the FAPs joined with the sequence's trace). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/trace.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "raters/raters.h"
#include "fapgen/fapgen.h"
#include "fapgen/fapgen_corpus.h"

static const char *k_cmd = "fapgen";

static const char k_about[] =
    "For every sequence of CORPUS (or only ID) with landmarks (seq/<id>/landmarks/NNNNNN.pts):\n"
    "measures the FAPU on the neutral frame, removes head motion from every frame, measures the\n"
    "36 MPEG-4 FAPs the 68 points determine and writes seq/<id>/faps.fap (integer FAPU values,\n"
    "fps from seq/<id>/meta.txt, default 25). When the sequence has a trace\n"
    "(seq/<id>/trace.<rater>.csv), joins it with the 12 FAPs of the paper into seq/<id>/obs.csv\n"
    "(fractional FAPU values). Every trace.<rater>.csv (or --rater's) is resampled to the\n"
    "frames by time, shifted by its rater's reaction lag and fused (--lag, --fuse); obs.fusion\n"
    "beside obs.csv records how, and train records it in the model. The summary names the\n"
    "raters, the fusion and each lag; a take failing a check (late start, gap, flat, ...;\n"
    "docs/raters.md) is a warning.\n"
    "Sequences without landmarks are skipped; without a trace, only faps.fap is written.\n"
    "A trace covering fewer frames than the landmarks is refused (exit 2, naming the file,\n"
    "the frames covered and expected) unless --covered-only; a trace longer than the video by\n"
    "more than a second is reported. Each sequence is locked while it is written (another\n"
    "emofap run on it: exit 2, \"locked by another emofap run\"); faps.fap, obs.csv and\n"
    "obs.fusion are committed together.";

static const char k_epilog[] =
    "Exit codes in detail: 0 also when a sequence has landmarks but no trace (faps.fap is\n"
    "written, obs.csv not, with a warning); 2 also, with --seq, for a sequence without\n"
    "landmarks. The summary's \"failed\" count is nonzero exactly when the exit code is.";

static const char k_lag_help[] =
    "each rater's reaction lag: auto (default: against the sequence's FAP\n"
    "intensity; none on a sequence shorter than 20 s), face, raters, none,\n"
    "or SECONDS for every rater (docs/raters.md)";
static const char k_fuse_help[] =
    "how the lag-corrected traces are fused: ewe (default, the\n"
    "evaluator-weighted estimator), mean, or dba (DTW barycentre)";

static int parse_filter(const char *v, void *dest) { return ef_fapgen_filter_parse(v, dest); }
static int parse_align(const char *v, void *dest) { return ef_fapgen_align_parse(v, dest); }

/* 0 if trace.<rater>.csv exists in one of sequences first..last-1; else prints the error
 * (the raters that do exist) and returns 2. */
static int check_rater(const EfCorpus *c, const char *root, int first, int last, const char *rater)
{
    char dir[4096], list[1024] = "";
    size_t used = 0;
    for (int i = first; i < last; i++) {
        char **names = NULL;
        int n = 0;
        if (ef_corpus_seq_path(c, ef_corpus_seq(c, i)->id, NULL, dir, sizeof dir) != 0 || !ef_is_dir(dir) ||
            ef_list_dir(dir, ".csv", &names, &n) != 0) {
            ef_error_clear();
            continue;
        }
        for (int k = 0; k < n; k++) {
            size_t len = strlen(names[k]);
            if (strncmp(names[k], "trace.", 6) != 0 || len <= 10) continue;
            if (len - 10 == strlen(rater) && !strncmp(names[k] + 6, rater, len - 10)) {
                ef_free_names(names, n);
                return 0;
            }
            char nm[256];
            snprintf(nm, sizeof nm, "%.*s", (int)(len - 10), names[k] + 6);
            char key[260];
            snprintf(key, sizeof key, " %s,", nm);
            char hay[1030];
            snprintf(hay, sizeof hay, " %s", list);
            if (strstr(hay, key) || used + strlen(nm) + 3 >= sizeof list) continue;
            used += (size_t)snprintf(list + used, sizeof list - used, "%s, ", nm);
        }
        ef_free_names(names, n);
    }
    if (used >= 2) list[used - 2] = '\0';
    return ef_cli_usage_error(k_cmd, "--rater %s: no selected sequence of %s has trace.%s.csv; nothing was written or removed. %s%s",
                              rater, root, rater, used ? "Raters that exist: " : "No sequence has a trace.<rater>.csv",
                              list);
}

/* Prints one sequence's outcome; counts into n[] (fap, obs, skip, fail). Returns the exit code
 * it contributes (0 or ef_error_exit_code of the failure). */
static int report_seq(const char *id, int rc, const EfFapgenSeqResult *r, int one_seq, int n[4])
{
    if (rc) {
        fprintf(stderr, "emofap %s: %s: %s\n", k_cmd, id, ef_error_message());
        n[3]++;
        return ef_error_exit_code(rc);
    }
    n[0] += r->wrote_fap;
    n[1] += r->wrote_obs;
    if (r->wrote_fap) printf("fapgen: %s: neutral %s\n", id, r->neutral);
    if (r->warn[0]) ef_log_warn("%s: %s", id, r->warn);
    if (r->wrote_obs) /* on stdout, beside the summary: which raters, how fused, their lags */
        printf("fapgen: %s: obs.csv from %d rater%s, %s\n", id, r->n_raters, r->n_raters == 1 ? "" : "s", r->fusion);
    if (!r->wrote_fap && one_seq) { /* the one sequence asked for has no landmarks: an error */
        fprintf(stderr, "emofap %s: %s: %s\n", k_cmd, id, r->note);
        n[3]++;
        return 2;
    }
    if (!r->wrote_fap) {
        n[2]++;
        ef_log_warn("%s: skipped: %s", id, r->note);
    } else if (!r->wrote_obs) { /* FAPs without a trace: a success with a warning (exit 0) */
        ef_log_warn("%s: %s: obs.csv not written (faps.fap was)", id, r->note);
    }
    return 0;
}

/* --neutral N / --neutral-median K into the options; 2 (usage error said) when both are given */
static int set_neutral(EfFapgenOptions *o, long neutral, long neutral_k)
{
    if (neutral && neutral_k) /* both ranges start at 1: a nonzero value was given */
        return ef_cli_usage_error(k_cmd, "--neutral and --neutral-median are mutually exclusive: give the neutral "
                                         "frame N or the median of the first K frames, not both");
    if (neutral) o->neutral_frame = (int)neutral;
    if (neutral_k) {
        o->neutral_k = neutral_k == 1 ? 0 : (int)neutral_k;
        o->neutral_first = 1;
    }
    return 0;
}

int ef_cli_fapgen(int argc, char **argv)
{
    const char *root = NULL, *seq = NULL;
    EfFapgenOptions o;
    ef_fapgen_options_default(&o);
    long neutral = 0, neutral_k = 0;
    const EfOpt opts[] = {
        EF_OPTION_STRING("--seq", 0, &seq, "ID", "only this sequence (missing landmarks are then an error; a missing\ntrace is a warning, as for the corpus)"),
        EF_OPTION_STRING("--rater", 0, &o.rater, "R",
                         "join trace.R.csv only (default: every trace.*.csv found, fused); a rater\n"
                         "no selected sequence has is an error (exit 2, the raters that exist are\n"
                         "listed) and nothing is written or removed"),
        EF_CLI_RATERS_OPTIONS(&o.traces, k_lag_help, k_fuse_help),
        EF_OPTION_FLAG("--covered-only", 0, &o.covered_only,
                       "accept a trace shorter than the sequence: obs.csv holds the covered\n"
                       "frames only (faps.fap all of them)"),
        EF_OPTION_INT("--neutral", 0, &neutral, "N", 1, 10000000,
                      "1-based frame number of the neutral frame (default: the one marked in\n"
                      "seq/<id>/meta.txt as neutral=N, e.g. by the GUI's landmarks mode, else\n"
                      "chosen: the median of the 5 least expressive frames with the eyes open\n"
                      "and the mouth closed among the first 2 s; printed; not with\n"
                      "--neutral-median)"),
        EF_OPTION_INT("--neutral-median", 0, &neutral_k, "K", 1, EF_FAPGEN_MAX_NEUTRAL_K,
                      "the neutral is the median of the first K frames' (frontalised)\n"
                      "shapes, unchecked (the default before the choice; 1 = the first frame)"),
        EF_OPTION_CUSTOM("--filter", 0, &o.filter, "F", parse_filter,
                         "temporal filter of the FAP tracks: median3 (default), none, median5,\n"
                         "mean3, median3+mean3"),
        EF_OPTION_CUSTOM("--align", 0, &o.align, "A", parse_align,
                         "head-motion model: pose3d (default: 3-D head rotation removed with a mean\n"
                         "3-D face, FAPs 48-50 written), similarity or affine (2-D, as before);\n"
                         "none disables it"),
    };
    const char *pos[1] = {NULL};
    EfOptList positional = {pos, 0, 1};
    const EfOptSpec spec = {.cmd = k_cmd,
                            .usage = "CORPUS [--seq ID] [--rater R] [--lag L] [--fuse F] [--measure M]\n"
                                     "                     [--neutral N | --neutral-median K] [--filter F] [--align A]\n"
                                     "                     [--covered-only]",
                            .about = k_about, .opts = opts, .n_opts = (int)(sizeof opts / sizeof opts[0]),
                            .positional = &positional, .pos_names = "CORPUS", .min_pos = 1, .epilog = k_epilog};
    int prc = ef_opt_parse(&spec, argc, argv);
    if (prc != EF_OPT_CONTINUE) return prc;
    root = pos[0];
    if (set_neutral(&o, neutral, neutral_k) != 0) return 2;
    if (o.rater && !ef_trace_valid_rater(o.rater)) return ef_cli_usage_error(k_cmd, "--rater: '%s' is not a valid rater name", o.rater);
    EfCorpus *c = ef_corpus_open(root);
    if (!c) return ef_cli_fail(k_cmd);
    int first = 0, last = ef_corpus_count(c), exit_code = 0, n[4] = {0, 0, 0, 0};
    if (seq && (first = ef_corpus_lookup(c, seq)) < 0) { /* names the nearest ids */
        ef_corpus_free(c);
        return ef_cli_fail(k_cmd);
    }
    if (seq) last = first + 1;
    /* a --rater that no selected sequence has is a typo: refuse before anything is written or
     * removed, listing the raters that exist */
    if (o.rater && check_rater(c, root, first, last, o.rater) != 0) {
        ef_corpus_free(c);
        return 2;
    }
    ef_progress_begin("fapgen", last - first);
    for (int i = first; i < last; i++) {
        const EfCorpusSeq *s = ef_corpus_seq(c, i);
        EfFapgenSeqResult r;
        const int rc = ef_fapgen_corpus_seq(c, s->id, &o, &r);
        ef_progress_step(i - first + 1);
        const int ec = report_seq(s->id, rc, &r, seq != NULL, n);
        if (ec > exit_code) exit_code = ec;
    }
    ef_progress_end();
    printf("fapgen: %d sequence(s): %d faps.fap, %d obs.csv written, %d skipped (no landmarks), %d failed\n",
           last - first, n[0], n[1], n[2], n[3]);
    ef_corpus_free(c);
    return exit_code;
}
