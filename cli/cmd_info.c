/* emofap info: describe a corpus — its sequences and what each one has. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/trace.h"
#include "core/leftovers.h"

#define PATH_SZ 4096

static const char k_about[] =
    "Prints one row per sequence of CORPUS (corpus.tsv and seq/<id>/):\n"
    "  id, emotion, split, frames (as corpus.tsv records them), landmarks (.pts files / frames),\n"
    "  traces (the raters of trace.<rater>.csv, '-' if none), faps (faps.fap present),\n"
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

static int count_images(const char *dir)
{
    char **names = NULL;
    int n = 0;
    if (!ef_is_dir(dir) || ef_list_dir(dir, NULL, &names, &n) != 0) return 0;
    int k = 0;
    for (int i = 0; i < n; i++) k += ef_image_is_image_name(names[i]);
    ef_free_names(names, n);
    return k;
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
    int n = ef_corpus_count(c);
    if (tsv) printf("id\temotion\tsplit\tframes\tlandmarks\ttraces\tfaps\tobs\tfps\n");
    else printf("%-20s %-9s %-5s %7s %11s  %-16s %-4s %-4s %6s\n", "id", "emotion", "split", "frames", "landmarks",
                "traces", "faps", "obs", "fps");
    long tot_frames = 0, tot_lm = 0;
    int n_test = 0, n_faps = 0, n_obs = 0, n_traced = 0;
    char emotions[64][32];
    int emo_count[64], nemo = 0;
    for (int i = 0; i < n; i++) {
        const EfCorpusSeq *s = ef_corpus_seq(c, i);
        char p[PATH_SZ], raters[256] = "";
        int nlm = 0, nimg = 0;
        if (ef_corpus_seq_path(c, s->id, "landmarks", p, sizeof p) == 0 && ef_is_dir(p)) {
            char **names = NULL;
            int nn = 0;
            if (ef_list_dir(p, ".pts", &names, &nn) == 0) nlm = nn;
            ef_free_names(names, nn);
        }
        if (ef_corpus_seq_path(c, s->id, "frames", p, sizeof p) == 0) nimg = count_images(p);
        if (ef_corpus_seq_path(c, s->id, NULL, p, sizeof p) == 0) {
            char **names = NULL;
            int nn = 0;
            if (ef_trace_list_raters(p, &names, &nn) == 0)
                for (int k = 0; k < nn; k++) {
                    size_t used = strlen(raters);
                    snprintf(raters + used, sizeof raters - used, "%s%s", used ? "," : "", names[k]);
                }
            ef_free_names(names, nn);
        }
        int faps = ef_corpus_seq_path(c, s->id, "faps.fap", p, sizeof p) == 0 && ef_is_file(p);
        int obs = ef_corpus_seq_path(c, s->id, "obs.csv", p, sizeof p) == 0 && ef_is_file(p);
        double fps = ef_corpus_seq_fps(c, s->id);
        char lm[32];
        snprintf(lm, sizeof lm, "%d/%d", nlm, s->n_frames);
        char fr[32];
        snprintf(fr, sizeof fr, "%d%s", s->n_frames, nimg != s->n_frames ? "!" : "");
        if (tsv)
            printf("%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%g\n", s->id, s->emotion, s->split, fr, lm, raters[0] ? raters : "-",
                   faps ? "yes" : "no", obs ? "yes" : "no", fps);
        else
            printf("%-20s %-9s %-5s %7s %11s  %-16s %-4s %-4s %6g\n", s->id, s->emotion, s->split, fr, lm,
                   raters[0] ? raters : "-", faps ? "yes" : "no", obs ? "yes" : "no", fps);
        tot_frames += s->n_frames;
        tot_lm += nlm;
        n_test += !strcmp(s->split, "test");
        n_faps += faps;
        n_obs += obs;
        n_traced += raters[0] != '\0';
        int e = 0;
        while (e < nemo && strcmp(emotions[e], s->emotion)) e++;
        if (e == nemo && nemo < 64) {
            snprintf(emotions[nemo], sizeof emotions[nemo], "%s", s->emotion);
            emo_count[nemo++] = 0;
        }
        if (e < nemo) emo_count[e]++;
    }
    if (!tsv) {
        printf("\n%d sequences (%d train, %d test), %ld frames, %ld with landmarks; %d with traces, %d with faps, %d with obs\n",
               n, n - n_test, n_test, tot_frames, tot_lm, n_traced, n_faps, n_obs);
        if (nemo) {
            printf("emotions:");
            for (int e = 0; e < nemo; e++) printf(" %s %d", emotions[e], emo_count[e]);
            printf("\n");
        }
    }
    ef_corpus_free(c);
    return 0;
}
