/* emofap agree: inter-rater agreement of continuous traces (Pearson, CCC, ICC(A,1)); the
 * raters are aligned by core's ef_trace_align (the one alignment the GUI uses too). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "annotator/agreement.h"
#include "cli/cli.h"
#include "cli/opt.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/trace.h"

#define AGREE_MAX 16

static const char k_about[] =
    "       emofap agree A.csv B.csv [C.csv ...]\n"
    "\n"
    "Agreement between raters of one sequence, per axis: Pearson correlation and Lin's\n"
    "concordance correlation coefficient (CCC) as the mean over rater pairs, and ICC(A,1)\n"
    "(two-way, absolute agreement, single rater) over all raters. Only the samples every\n"
    "rater has are compared.\n"
    "\n"
    "  CORPUS --seq ID   every CORPUS/seq/ID/trace.<rater>.csv (aligned by frame)\n"
    "  A.csv B.csv ...   emofap trace CSVs (frame,time,evaluation,activation; aligned by\n"
    "                    frame) or CARMA CSV exports (one rating per second; aligned by\n"
    "                    second, one axis). Do not mix the two kinds.\n";

typedef struct {
    long *key;
    double *e, *a;
    int n;
} Series;

static int is_carma(const char *path, int *carma)
{
    size_t len = 0;
    char *text = ef_read_file(path, 256u << 20, &len);
    if (!text) return ef_error_code();
    *carma = strncmp(text, "Filename,", 9) == 0;
    free(text);
    return 0;
}

static int load_series(const char *path, int carma, Series *out)
{
    int rc = 0, n = 0;
    memset(out, 0, sizeof *out);
    double *sec = NULL, *val = NULL;
    EfTrace *t = NULL;
    if (carma) {
        size_t len = 0;
        char *text = ef_read_file(path, 256u << 20, &len);
        if (!text) return ef_error_code();
        rc = ef_carma_parse(text, len, path, &sec, &val, &n);
        free(text);
    } else if ((rc = ef_trace_read(path, &t)) == 0) {
        n = t->n;
    }
    if (rc) return rc;
    out->key = calloc((size_t)(n ? n : 1), sizeof *out->key);
    out->e = calloc((size_t)(n ? n : 1), sizeof *out->e);
    out->a = calloc((size_t)(n ? n : 1), sizeof *out->a);
    if (!out->key || !out->e || !out->a) rc = ef_error_set(EF_ERR_NOMEM, "no memory");
    for (int i = 0; !rc && i < n; i++) {
        out->key[i] = carma ? lround(sec[i] * 1000.0) : t->frame[i];
        out->e[i] = carma ? val[i] : t->e[i];
        out->a[i] = carma ? 0.0 : t->a[i];
    }
    out->n = rc ? 0 : n;
    free(sec);
    free(val);
    ef_trace_free(t);
    return rc;
}

static void print_value(double v)
{
    if (isnan(v)) printf(" %9s", "n/a");
    else printf(" %9.3f", v);
}

int ef_cli_agree(int argc, char **argv)
{
    const char *seq = NULL;
    const char *pos[AGREE_MAX];
    EfOptList positional = {pos, 0, AGREE_MAX};
    const EfOpt opts[] = {EF_OPTION_STRING("--seq", 0, &seq, "ID", "the sequence (with CORPUS)")};
    const EfOptSpec spec = {.cmd = "agree", .usage = "CORPUS --seq ID", .about = k_about, .opts = opts, .n_opts = 1,
                            .positional = &positional, .pos_names = "CORPUS", .min_pos = 1,
                            .epilog = "Exit codes: 0 ok, 2 bad usage or bad input, 1 internal error.\n"};
    int prc = ef_opt_parse(&spec, argc, argv);
    if (prc != EF_OPT_CONTINUE) return prc;
    const int npos = positional.n;
    char paths[AGREE_MAX][4096];
    char names[AGREE_MAX][256];
    int k = 0, exit_code = 0, carma = 0;
    Series sr[AGREE_MAX];
    double *buf = NULL;
    memset(sr, 0, sizeof sr);
    if (seq) {
        if (npos != 1) return ef_cli_usage_error("agree", "--seq needs exactly one CORPUS folder");
        EfCorpus *c = ef_corpus_open(pos[0]);
        if (!c) return ef_cli_fail("agree");
        if (ef_corpus_find(c, seq) < 0) {
            ef_corpus_free(c);
            ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence '%s' in corpus.tsv", pos[0], seq);
            return ef_cli_fail("agree");
        }
        char dir[4096], **raters = NULL;
        int nr = 0;
        int rc = ef_corpus_seq_path(c, seq, NULL, dir, sizeof dir);
        if (!rc) rc = ef_trace_list_raters(dir, &raters, &nr);
        for (int i = 0; !rc && i < nr && k < AGREE_MAX; i++) {
            char fn[128];
            rc = ef_trace_file_name(raters[i], fn, sizeof fn);
            if (!rc) rc = ef_corpus_seq_path(c, seq, fn, paths[k], sizeof paths[k]);
            snprintf(names[k], sizeof names[k], "%s", raters[i]);
            k++;
        }
        ef_free_names(raters, nr);
        ef_corpus_free(c);
        if (rc) return ef_cli_fail("agree");
        if (k < 2) {
            fprintf(stderr, "emofap agree: %s/seq/%s has %d rater trace(s) (trace.<rater>.csv); agreement needs 2 or more\n", pos[0], seq, k);
            return 2;
        }
    } else {
        if (npos < 2) return ef_cli_usage_error("agree", "give CORPUS --seq ID, or two or more trace files");
        for (int i = 0; i < npos; i++) {
            snprintf(paths[k], sizeof paths[k], "%s", pos[i]);
            const char *b = strrchr(pos[i], '/');
            snprintf(names[k], sizeof names[k], "%s", b ? b + 1 : pos[i]);
            k++;
        }
    }
    for (int j = 0; j < k; j++) {
        int cj = 0;
        if (is_carma(paths[j], &cj)) {
            exit_code = ef_cli_fail("agree");
            goto done;
        }
        if (j == 0) carma = cj;
        else if (cj != carma) {
            exit_code = ef_cli_usage_error("agree", "%s is %s but %s is not: do not mix CARMA and trace CSVs", paths[j],
                                           cj ? "a CARMA file" : "a trace CSV", paths[0]);
            goto done;
        }
        if (load_series(paths[j], carma, &sr[j])) {
            exit_code = ef_cli_fail("agree");
            goto done;
        }
    }
    int maxn = sr[0].n;
    buf = calloc((size_t)(2 * k) * (size_t)(maxn ? maxn : 1), sizeof *buf);
    if (!buf) {
        ef_error_set(EF_ERR_NOMEM, "no memory");
        exit_code = ef_cli_fail("agree");
        goto done;
    }
    double *ve[AGREE_MAX], *va[AGREE_MAX];
    for (int j = 0; j < k; j++) {
        ve[j] = buf + (size_t)j * maxn;
        va[j] = buf + (size_t)(k + j) * maxn;
    }
    const long *keys[AGREE_MAX];
    const double *se[AGREE_MAX], *sa[AGREE_MAX];
    int ns[AGREE_MAX];
    for (int j = 0; j < k; j++) keys[j] = sr[j].key, se[j] = sr[j].e, sa[j] = sr[j].a, ns[j] = sr[j].n;
    int m = ef_trace_align(k, keys, se, sa, ns, ve, va);
    if (m < 2) {
        fprintf(stderr, "emofap agree: the %d traces share %d %s; agreement needs at least 2\n", k, m < 0 ? 0 : m,
                carma ? "seconds" : "frames");
        exit_code = 2;
        goto done;
    }
    printf("%d raters, %d common %s%s\n", k, m, carma ? "seconds" : "frames", carma ? " (CARMA: one rating axis)" : "");
    for (int j = 0; j < k; j++) printf("  rater %d: %s (%d samples)\n", j + 1, names[j], sr[j].n);
    printf("%-12s %9s %9s %9s\n", "axis", "Pearson", "CCC", "ICC(A,1)");
    int naxes = carma ? 1 : 2;
    for (int ax = 0; ax < naxes; ax++) {
        EfAgreeStats s;
        double **v = ax ? va : ve;
        if (ef_agree_stats((const double *const *)v, m, k, NULL, &s)) {
            exit_code = ef_cli_fail("agree");
            goto done;
        }
        printf("%-12s", carma ? "rating" : ax ? "activation" : "evaluation");
        print_value(s.pearson);
        print_value(s.ccc);
        print_value(s.icc);
        printf("\n");
    }
    if (k > 2) {
        printf("pairs (Pearson / CCC per axis):\n");
        for (int a = 0; a < k; a++)
            for (int b = a + 1; b < k; b++) {
                printf("  %s - %s:", names[a], names[b]);
                for (int ax = 0; ax < naxes; ax++) {
                    double **v = ax ? va : ve;
                    printf("  %s %.3f / %.3f", carma ? "rating" : ax ? "A" : "E", ef_agree_pearson(v[a], v[b], m), ef_agree_ccc(v[a], v[b], m));
                }
                printf("\n");
            }
    }
    printf("Pearson and CCC are means over rater pairs; n/a = a constant trace (undefined).\n");
done:
    for (int j = 0; j < k; j++) free(sr[j].key), free(sr[j].e), free(sr[j].a);
    free(buf);
    return exit_code;
}
