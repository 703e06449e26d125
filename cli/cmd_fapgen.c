/* emofap fapgen: landmarks -> the MPEG-4 FAPs (seq/<id>/faps.fap) and the trainer's
 * observations (seq/<id>/obs.csv, the FAPs joined with the sequence's trace). */
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/log.h"
#include "fapgen/fapgen.h"
#include "fapgen/fapgen_corpus.h"

static const char *k_cmd = "fapgen";

static void help(void)
{
    printf("usage: emofap fapgen CORPUS [--seq ID] [--rater R] [--neutral N | --neutral-median K] [--filter F]\n"
           "                     [--align A]\n"
           "\n"
           "For every sequence of CORPUS (or only ID) with landmarks (seq/<id>/landmarks/NNNNNN.pts):\n"
           "measures the FAPU on the neutral frame, removes head motion from every frame, measures the\n"
           "36 MPEG-4 FAPs the 68 points determine and writes seq/<id>/faps.fap (integer FAPU values,\n"
           "fps from seq/<id>/meta.txt, default 25). When the sequence has a trace\n"
           "(seq/<id>/trace.<rater>.csv), joins it with the 12 FAPs of the paper into seq/<id>/obs.csv\n"
           "(fractional FAPU values; the trace is resampled to the frames by time).\n"
           "Sequences without landmarks are skipped; without a trace, only faps.fap is written.\n"
           "\n"
           "options:\n"
           "  --seq ID        only this sequence (missing landmarks or trace is then an error)\n"
           "  --rater R       join trace.R.csv (default: the mean of every trace.*.csv found)\n"
           "  --neutral N     1-based frame number of the neutral frame (instead of the median)\n"
           "  --neutral-median K  the neutral is the median of the first K frames' (frontalised)\n"
           "                  shapes (default 5; 1 = the first frame, as before)\n"
           "  --filter F      temporal filter of the FAP tracks: median3 (default), none, median5,\n"
           "                  mean3, median3+mean3\n"
           "  --align A       head-motion model: pose3d (default: 3-D head rotation removed with a mean\n"
           "                  3-D face, FAPs 48-50 written), similarity or affine (2-D, as before);\n"
           "                  none disables it\n"
           "  -h, --help      this help\n"
           "\n"
           "Exit codes: 0 ok, 2 bad usage or bad input (message names the file), 1 internal error.\n");
}

int ef_cli_fapgen(int argc, char **argv)
{
    if (ef_cli_wants_help(argc, argv)) {
        help();
        return 0;
    }
    const char *root = NULL, *seq = NULL;
    EfFapgenOptions o;
    ef_fapgen_options_default(&o);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--seq") || !strcmp(a, "--rater") || !strcmp(a, "--neutral") || !strcmp(a, "--filter") ||
            !strcmp(a, "--align") || !strcmp(a, "--neutral-median")) {
            if (!v) return ef_cli_usage_error(k_cmd, "%s needs a value", a);
            i++;
            if (!strcmp(a, "--seq")) {
                seq = v;
            } else if (!strcmp(a, "--rater")) {
                o.rater = v;
            } else if (!strcmp(a, "--neutral")) {
                long n;
                if (!ef_cli_parse_int(k_cmd, a, v, 1, 10000000, &n)) return 2;
                o.neutral_frame = (int)n;
            } else if (!strcmp(a, "--neutral-median")) {
                long n;
                if (!ef_cli_parse_int(k_cmd, a, v, 1, EF_FAPGEN_MAX_NEUTRAL_K, &n)) return 2;
                o.neutral_k = n == 1 ? 0 : (int)n;
            } else if (!strcmp(a, "--filter")) {
                if (ef_fapgen_filter_parse(v, &o.filter)) return ef_cli_usage_error(k_cmd, "%s", ef_error_message());
            } else {
                if (ef_fapgen_align_parse(v, &o.align)) return ef_cli_usage_error(k_cmd, "--align: %s", ef_error_message());
            }
        } else if (a[0] == '-' && a[1]) {
            return ef_cli_usage_error(k_cmd, "unknown option '%s'", a);
        } else if (!root) {
            root = a;
        } else {
            return ef_cli_usage_error(k_cmd, "unexpected argument '%s'", a);
        }
    }
    if (!root) return ef_cli_usage_error(k_cmd, "missing CORPUS");
    if (o.rater && !ef_corpus_valid_id(o.rater)) return ef_cli_usage_error(k_cmd, "--rater: '%s' is not a valid rater name", o.rater);
    EfCorpus *c = ef_corpus_open(root);
    if (!c) return ef_cli_fail(k_cmd);
    int first = 0, last = ef_corpus_count(c);
    if (seq) {
        int k = ef_corpus_find(c, seq);
        if (k < 0) {
            ef_corpus_free(c);
            ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence '%s' in corpus.tsv", root, seq);
            return ef_cli_fail(k_cmd);
        }
        first = k;
        last = k + 1;
    }
    int n_fap = 0, n_obs = 0, n_skip = 0, n_fail = 0, exit_code = 0;
    ef_progress_begin("fapgen", last - first);
    for (int i = first; i < last; i++) {
        const EfCorpusSeq *s = ef_corpus_seq(c, i);
        EfFapgenSeqResult r;
        int rc = ef_fapgen_corpus_seq(c, s->id, &o, &r);
        ef_progress_step(i - first + 1);
        if (rc) {
            fprintf(stderr, "emofap %s: %s: %s\n", k_cmd, s->id, ef_error_message());
            int ec = ef_error_exit_code(rc);
            if (ec > exit_code || exit_code == 0) exit_code = ec;
            n_fail++;
            continue;
        }
        n_fap += r.wrote_fap;
        n_obs += r.wrote_obs;
        if (!r.wrote_fap) {
            n_skip++;
            if (seq) {
                fprintf(stderr, "emofap %s: %s: %s\n", k_cmd, s->id, r.note);
                exit_code = 2;
            } else {
                ef_log_warn("%s: skipped: %s", s->id, r.note);
            }
        } else if (!r.wrote_obs) {
            if (seq) {
                fprintf(stderr, "emofap %s: %s: %s: obs.csv not written (faps.fap was)\n", k_cmd, s->id, r.note);
                exit_code = 2;
            } else {
                ef_log_warn("%s: %s: obs.csv not written (faps.fap was)", s->id, r.note);
            }
        }
    }
    ef_progress_end();
    printf("fapgen: %d sequence(s): %d faps.fap, %d obs.csv written, %d skipped (no landmarks), %d failed\n",
           last - first, n_fap, n_obs, n_skip, n_fail);
    ef_corpus_free(c);
    return exit_code;
}
