/* emofap agree: inter-rater agreement of continuous traces (Pearson, CCC, ICC(A,1)). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "annotator/agreement.h"
#include "annotator/browse.h"
#include "cli/cli.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/trace.h"

#define AGREE_MAX 16

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: emofap agree CORPUS --seq ID\n"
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
            "                    second, one axis). Do not mix the two kinds.\n"
            "\n"
            "options:\n"
            "  --seq ID          the sequence (with CORPUS)\n"
            "  -h, --help        this help\n"
            "\n"
            "Exit codes: 0 ok, 2 bad usage or bad input, 1 internal error.\n");
}

typedef struct {
    long key;
    double e, a;
} Sample;

static int cmp_sample(const void *x, const void *y)
{
    long a = ((const Sample *)x)->key, b = ((const Sample *)y)->key;
    return a < b ? -1 : a > b;
}

typedef struct {
    char name[256];
    Sample *s;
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
    int rc = 0;
    out->s = NULL;
    out->n = 0;
    if (carma) {
        size_t len = 0;
        double *sec = NULL, *val = NULL;
        int n = 0;
        char *text = ef_read_file(path, 256u << 20, &len);
        if (!text) return ef_error_code();
        rc = ef_carma_parse(text, len, path, &sec, &val, &n);
        free(text);
        if (rc) return rc;
        out->s = calloc((size_t)(n ? n : 1), sizeof *out->s);
        if (!out->s) rc = ef_error_set(EF_ERR_NOMEM, "no memory");
        for (int i = 0; !rc && i < n; i++) {
            out->s[i].key = lround(sec[i] * 1000.0);
            out->s[i].e = val[i];
        }
        out->n = rc ? 0 : n;
        free(sec);
        free(val);
    } else {
        EfTrace *t = NULL;
        rc = ef_trace_read(path, &t);
        if (rc) return rc;
        out->s = calloc((size_t)(t->n ? t->n : 1), sizeof *out->s);
        if (!out->s) rc = ef_error_set(EF_ERR_NOMEM, "no memory");
        for (int i = 0; !rc && i < t->n; i++) {
            out->s[i].key = t->frame[i];
            out->s[i].e = t->e[i];
            out->s[i].a = t->a[i];
        }
        out->n = rc ? 0 : t->n;
        ef_trace_free(t);
    }
    if (!rc) qsort(out->s, (size_t)out->n, sizeof *out->s, cmp_sample);
    return rc;
}

/* Keys present in every series: fills vals[axis][j][m]. Returns m. */
static int intersect(Series *sr, int k, double **vals_e, double **vals_a)
{
    int m = 0;
    int *pos = calloc((size_t)k, sizeof *pos);
    if (!pos) return -1;
    for (int i = 0; i < sr[0].n; i++) {
        long key = sr[0].s[i].key;
        if (i > 0 && sr[0].s[i - 1].key == key) continue; /* duplicate key: first one */
        int all = 1;
        for (int j = 1; j < k && all; j++) {
            while (pos[j] < sr[j].n && sr[j].s[pos[j]].key < key) pos[j]++;
            all = pos[j] < sr[j].n && sr[j].s[pos[j]].key == key;
        }
        if (!all) continue;
        vals_e[0][m] = sr[0].s[i].e;
        vals_a[0][m] = sr[0].s[i].a;
        for (int j = 1; j < k; j++) {
            vals_e[j][m] = sr[j].s[pos[j]].e;
            vals_a[j][m] = sr[j].s[pos[j]].a;
        }
        m++;
    }
    free(pos);
    return m;
}

static void print_value(double v)
{
    if (isnan(v)) printf(" %9s", "n/a");
    else printf(" %9.3f", v);
}

int ef_cli_agree(int argc, char **argv)
{
    if (ef_cli_wants_help(argc, argv)) {
        usage(stdout);
        return 0;
    }
    const char *seq = NULL;
    const char *pos[AGREE_MAX + 1];
    int npos = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--seq") && i + 1 < argc) seq = argv[++i];
        else if (argv[i][0] == '-' && argv[i][1]) return ef_cli_usage_error("agree", "unknown option or missing value: %s", argv[i]);
        else if (npos < AGREE_MAX) pos[npos++] = argv[i];
        else return ef_cli_usage_error("agree", "at most %d trace files", AGREE_MAX);
    }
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
        EfSeqStatus st;
        int rc = ef_browse_seq_status(c, seq, &st);
        for (int i = 0; !rc && i < st.n_raters && k < AGREE_MAX; i++) {
            char fn[128];
            snprintf(fn, sizeof fn, "trace.%s.csv", st.raters[i]);
            rc = ef_corpus_seq_path(c, seq, fn, paths[k], sizeof paths[k]);
            snprintf(names[k], sizeof names[k], "%s", st.raters[i]);
            k++;
        }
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
    int m = intersect(sr, k, ve, va);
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
    for (int j = 0; j < k; j++) free(sr[j].s);
    free(buf);
    return exit_code;
}
