/* emofap info: describe a corpus — its sequences and what each one has. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/leftovers.h"

static const char k_about[] =
    "Prints one row per sequence of CORPUS (corpus.tsv and seq/<id>/):\n"
    "  id, emotion, split, frames (as corpus.tsv records them), landmarks (.pts files / frames),\n"
    "  traces (the raters of trace.<rater>.csv, '-' if none), faps (faps.fap present; 'stale':\n"
    "  the landmarks changed and fapgen could not recompute it, seq/<id>/faps.stale says why),\n"
    "  obs (obs.csv present), fps (meta.txt; 25 when absent)\n"
    "then totals per emotion and split. A frame count that differs from the frames/ folder is\n"
    "flagged with '!'.\n"
    "Leftovers of interrupted runs (staging folders of import and of the all-or-nothing\n"
    "commits, temporary files of runs that no longer run) are listed on stderr with their size;\n"
    "a run that is still writing is not listed. --clean removes them safely under the corpus\n"
    "lock: an interrupted commit is finished or rolled back; an interrupted import is rolled\n"
    "back (its sequences leave, a sequence --force had moved aside comes back), or completed\n"
    "when corpus.tsv already lists its sequences; files emofap did not write are kept in\n"
    "CORPUS/backup/<id>-<date>/, nothing else is deleted.\n";

/* The leftovers of interrupted runs in root, listed on stderr (nothing when there are none). */
static void report_leftovers(const char *root)
{
    char **left = NULL;
    int nleft = 0;
    long long bytes = 0;
    if (ef_corpus_leftovers(root, &left, &nleft, &bytes) == 0 && nleft > 0) {
        fprintf(stderr, "emofap info: %d leftover%s of interrupted runs (%lld bytes); 'emofap info %s --clean' "
                        "removes them:\n", nleft, nleft == 1 ? "" : "s", bytes, root);
        for (int k = 0; k < nleft; k++)
            fprintf(stderr, "  %s%s\n", left[k],
                    strstr(left[k], "/.import-") ? "  (an interrupted import: --clean rolls it back, or completes it "
                                                   "when corpus.tsv already lists its sequences)" : "");
    }
    ef_error_clear();
    ef_free_names(left, nleft);
}

/* The totals under the table. */
typedef struct {
    long frames, landmarks;
    int n, test, faps, obs, traced;
    char emotions[64][32];
    int emo_count[64], nemo;
} Totals;

/* One row: what sequence s has on disk (core/corpus.h ef_corpus_seq_status), added to *t. */
static void print_row(const EfCorpus *c, const EfCorpusSeq *s, int tsv, Totals *t)
{
    EfCorpusSeqStatus st;
    ef_corpus_seq_status(c, s->id, &st);
    char raters[256] = "", lm[32], fr[32];
    for (int k = 0; k < st.n_raters; k++) {
        const size_t used = strlen(raters);
        snprintf(raters + used, sizeof raters - used, "%s%s", used ? "," : "", st.raters[k]);
    }
    snprintf(lm, sizeof lm, "%d/%d", st.n_landmarks, s->n_frames);
    snprintf(fr, sizeof fr, "%d%s", s->n_frames, st.n_frames_on_disk != s->n_frames ? "!" : "");
    printf(tsv ? "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%g\n" : "%-20s %-9s %-5s %7s %11s  %-16s %-5s %-4s %6g\n", s->id,
           s->emotion, s->split, fr, lm, raters[0] ? raters : "-", !st.has_faps ? "no" : st.faps_stale ? "stale" : "yes",
           st.has_obs ? "yes" : "no",
           st.fps);
    t->n++;
    t->frames += s->n_frames;
    t->landmarks += st.n_landmarks;
    t->test += !strcmp(s->split, "test");
    t->faps += st.has_faps;
    t->obs += st.has_obs;
    t->traced += st.n_raters > 0;
    int e = 0;
    while (e < t->nemo && strcmp(t->emotions[e], s->emotion)) e++;
    if (e == t->nemo && t->nemo < 64) {
        snprintf(t->emotions[t->nemo], sizeof t->emotions[0], "%s", s->emotion);
        t->emo_count[t->nemo++] = 0;
    }
    if (e < t->nemo) t->emo_count[e]++;
}

int ef_cli_info(int argc, char **argv)
{
    const char *cmd = "info";
    int tsv = 0, clean = 0;
    const EfOpt opts[] = {
        EF_OPTION_FLAG("--tsv", 0, &tsv, "tab-separated output without the summary (for scripts)"),
        EF_OPTION_FLAG("--clean", 0, &clean, "remove the leftovers of interrupted runs (see above)"),
    };
    const char *pos[1];
    EfOptList positional = {pos, 0, 1};
    const EfOptSpec spec = {.cmd = cmd, .usage = "CORPUS [--tsv] [--clean]", .about = k_about, .opts = opts, .n_opts = 2,
                            .positional = &positional, .pos_names = "CORPUS", .min_pos = 1};
    int rc = ef_opt_parse(&spec, argc, argv);
    if (rc != EF_OPT_CONTINUE) return rc;
    const char *root = pos[0];
    if (clean) {
        int removed = 0, kept = 0;
        if (ef_corpus_clean_leftovers(root, &removed, &kept) != 0) return ef_cli_fail(cmd);
        fprintf(stderr, "emofap info: --clean: %d leftover%s removed, %d kept (recovered or moved back)\n", removed,
                removed == 1 ? "" : "s", kept);
    }
    EfCorpus *c = ef_corpus_open(root);
    if (!c) return ef_cli_fail(cmd);
    report_leftovers(root);
    if (tsv) printf("id\temotion\tsplit\tframes\tlandmarks\ttraces\tfaps\tobs\tfps\n");
    else printf("%-20s %-9s %-5s %7s %11s  %-16s %-5s %-4s %6s\n", "id", "emotion", "split", "frames", "landmarks",
                "traces", "faps", "obs", "fps");
    Totals t = {0};
    for (int i = 0; i < ef_corpus_count(c); i++) print_row(c, ef_corpus_seq(c, i), tsv, &t);
    if (!tsv) {
        printf("\n%d sequences (%d train, %d test), %ld frames, %ld with landmarks; %d with traces, %d with faps, %d with obs\n",
               t.n, t.n - t.test, t.test, t.frames, t.landmarks, t.traced, t.faps, t.obs);
        if (t.nemo) {
            printf("emotions:");
            for (int e = 0; e < t.nemo; e++) printf(" %s %d", t.emotions[e], t.emo_count[e]);
            printf("\n");
        }
    }
    ef_corpus_free(c);
    return 0;
}
