/* emofap score: log-likelihoods of observation files under SS_DBN models (trainer/modelset.h),
 * argmax emotion, and the confusion matrix of a corpus' split (plot/plot.h for the figure). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/alloc.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "core/obs.h"
#include "core/txn.h"
#include "plot/plot.h"
#include "trainer/modelset.h"

#define PATH_SZ 4096

static const char k_about[] =
    "       emofap score --confusion CORPUS MODELDIR [--split test] [--out DIR] [--streams e|v|ev]\n"
    "\n"
    "First form: one line per observation file with its log-likelihood log p(O) under each model\n"
    "(tab-separated, header 'file<TAB><emotion>...<TAB>best') and the emotion of the best model.\n"
    "MODELDIR is a folder of <emotion>.ssdbn files (emofap train CORPUS -o MODELDIR); a model's\n"
    "name is the emotion it records, else its file name. A file with an emotion column (emofap synth\n"
    "--obs of a curve that crosses emotions) is scored per stretch of equal label: one row\n"
    "FILE@FIRST-LAST per stretch, and a last column 'labelled' with the stretch's label.\n"
    "Second form: classifies every sequence of --split (its seq/<id>/obs.csv) and prints the\n"
    "confusion matrix (rows: true emotion, columns: recognised) with the recognition rate per\n"
    "emotion and overall; with --out DIR also writes DIR/confusion.csv and DIR/confusion.png.\n";
static const char k_epilog[] =
    "A file with fewer frames than a model's states (when that model must end in its last state)\n"
    "scores -inf under that model, with a warning; a file no model can score gets 'none'.\n"
    "Exit codes: 0 ok, 2 bad usage or input, 1 internal error.\n";

/* One row of the first form: a file, or one stretch of a file with an emotion column. */
typedef struct {
    const char *file;
    int from, to;             /* frame numbers of the stretch (as in the file); from < 0: the whole file */
    char label[EF_OBS_LABEL]; /* its emotion column's label; "" without one */
    int best;
    double ll[EF_MODELSET_MAX]; /* per model of the set */
} ScoreRow;

typedef struct {
    ScoreRow *rows;
    int n, cap, labelled;
} ScoreTable;

static int table_grow(ScoreTable *tab, int more)
{
    if (tab->n + more <= tab->cap) return 0;
    ScoreRow *r = ef_realloc_array(tab->rows, (size_t)(2 * (tab->n + more)), sizeof *r);
    if (!r) return EF_ERR_NOMEM;
    tab->rows = r;
    tab->cap = 2 * (tab->n + more);
    return 0;
}

/* The rows of one file: the whole file, or each stretch of equal label of its emotion column. */
static int score_file(const EfModelSet *ms, const char *file, int use, ScoreTable *tab)
{
    EfObs *o = NULL;
    int *first = NULL, *last = NULL, rc = ef_obs_read(file, &o);
    if (rc) return rc;
    first = ef_malloc_array((size_t)o->n + 1, sizeof(int));
    last = ef_malloc_array((size_t)o->n + 1, sizeof(int));
    if (!first || !last) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    const int nr = o->n ? ef_obs_label_runs(o, first, last) : 1;
    if (!o->n) first[0] = 0, last[0] = -1;
    if ((rc = table_grow(tab, nr)) != 0) goto done;
    tab->labelled |= o->label != NULL;
    for (int k = 0; k < nr && !rc; k++) {
        ScoreRow *r = &tab->rows[tab->n];
        memset(r, 0, sizeof *r);
        r->file = file;
        r->from = -1;
        char where[PATH_SZ + 32];
        snprintf(where, sizeof where, "%s", file);
        if (o->label) {
            r->from = o->frame[first[k]];
            r->to = o->frame[last[k]];
            snprintf(r->label, sizeof r->label, "%s", o->label + (size_t)first[k] * EF_OBS_LABEL);
            snprintf(where, sizeof where, "%s@%d-%d", file, r->from, r->to);
        }
        rc = ef_modelset_score_frames(ms, o, first[k], last[k], where, use, r->ll, &r->best);
        if (!rc) tab->n++;
    }
done:
    free(first);
    free(last);
    ef_obs_free(o);
    return rc;
}

static void print_table(const EfModelSet *ms, const ScoreTable *tab)
{
    printf("file");
    for (int i = 0; i < ms->n; i++) printf("\t%s", ms->names[i]);
    printf("\tbest%s\n", tab->labelled ? "\tlabelled" : "");
    for (int k = 0; k < tab->n; k++) {
        const ScoreRow *r = &tab->rows[k];
        const double *l = r->ll;
        if (r->from >= 0) printf("%s@%d-%d", r->file, r->from, r->to);
        else printf("%s", r->file);
        for (int i = 0; i < ms->n; i++) {
            if (isfinite(l[i])) printf("\t%.6f", l[i]);
            else printf("\t-inf");
        }
        printf("\t%s", r->best >= 0 ? ms->names[r->best] : "none");
        if (tab->labelled) printf("\t%s", r->label[0] ? r->label : "-");
        printf("\n");
    }
}

/* Scores every file before printing anything, so that a bad file (named in the error) leaves
 * no partial table on stdout. */
static int cmd_files(const char *cmd, const char *models, const char **files, int nfiles, int use)
{
    EfModelSet *ms = ef_modelset_read(models);
    ScoreTable tab = {0};
    int code = 0;
    if (!ms) goto fail;
    for (int f = 0; f < nfiles; f++)
        if (score_file(ms, files[f], use, &tab) != 0) goto fail;
    print_table(ms, &tab);
    goto done;
fail:
    code = ef_cli_fail(cmd);
done:
    free(tab.rows);
    ef_modelset_free(ms);
    return code;
}

static int write_confusion_csv(const char *path, const EfModelSet *ms, const EfModelSetConfusion *m)
{
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    FILE *fp = ef_atomic_stream(f);
    const int n = ms->n;
    fprintf(fp, "true\\recognised");
    for (int j = 0; j < n; j++) fprintf(fp, ",%s", ms->names[j]);
    fprintf(fp, ",none,sequences,rate\n");
    for (int i = 0; i < n; i++) {
        fprintf(fp, "%s", ms->names[i]);
        for (int j = 0; j <= n; j++) fprintf(fp, ",%ld", m->conf[i * (n + 1) + j]);
        fprintf(fp, ",%ld,", m->rows[i]);
        if (m->rows[i]) fprintf(fp, "%.6f\n", (double)m->conf[i * (n + 1) + i] / m->rows[i]);
        else fprintf(fp, "\n");
    }
    return ef_atomic_commit(f);
}

/* The table on stdout; returns the sequences recognised correctly. */
static long print_confusion(const EfModelSet *ms, const EfModelSetConfusion *m, const char *split)
{
    const int n = ms->n;
    int w = 9;
    for (int i = 0; i < n; i++)
        if ((int)strlen(ms->names[i]) + 1 > w) w = (int)strlen(ms->names[i]) + 1;
    printf("confusion matrix (%d sequences of split '%s'; rows: true emotion, columns: recognised)\n", m->used, split);
    printf("%-*s", w, "");
    for (int j = 0; j < n; j++) printf("%*s", w, ms->names[j]);
    printf("%*s%*s\n", w, "none", w, "rate");
    long correct = 0;
    for (int i = 0; i < n; i++) {
        printf("%-*s", w, ms->names[i]);
        for (int j = 0; j <= n; j++) printf("%*ld", w, m->conf[i * (n + 1) + j]);
        correct += m->conf[i * (n + 1) + i];
        if (m->rows[i]) printf("%*.1f%%\n", w - 1, 100.0 * m->conf[i * (n + 1) + i] / m->rows[i]);
        else printf("%*s\n", w, "-");
    }
    printf("overall recognition rate: %.1f%% (%ld of %d)\n", 100.0 * correct / m->used, correct, m->used);
    return correct;
}

/* outdir/confusion.csv and confusion.png, both or neither, all-or-nothing (core/txn.h);
 * other files in outdir are kept. */
static int write_confusion(const char *outdir, const EfModelSet *ms, const EfModelSetConfusion *m, const char *split,
                           long correct)
{
    static const char *const owned[] = {"confusion.csv", "confusion.png", NULL};
    const int n = ms->n;
    double *rate = ef_calloc((size_t)n * n, sizeof *rate);
    EfTxn *txn = rate ? ef_txn_begin(outdir, owned) : NULL;
    if (!txn) {
        free(rate);
        return ef_error_code();
    }
    for (int i = 0; i < n; i++)
        for (int j = 0; j < n; j++) rate[i * n + j] = m->rows[i] ? (double)m->conf[i * (n + 1) + j] / m->rows[i] : 0.0;
    char title[128], path[PATH_SZ];
    snprintf(title, sizeof title, "SS_DBN recognition, split %s: %.1f%% overall", split, 100.0 * correct / m->used);
    int rc = ef_txn_path(txn, "confusion.csv", path, sizeof path);
    if (!rc) rc = write_confusion_csv(path, ms, m);
    if (!rc) rc = ef_txn_path(txn, "confusion.png", path, sizeof path);
    if (!rc)
        rc = ef_plot_matrix_png(path, title, n, (const char *const *)ms->names, (const char *const *)ms->names, rate, 0.0,
                                1.0, "%.2f", "true emotion", "recognised");
    free(rate);
    if (rc) {
        ef_txn_abort(txn); /* DIR as it was */
        return rc;
    }
    return ef_txn_commit(txn);
}

static void on_progress(void *ctx, int done, int total)
{
    (void)ctx;
    (void)total;
    ef_progress_step(done);
}

static int cmd_confusion(const char *cmd, const char *root, const char *modeldir, const char *split,
                         const char *outdir, int use)
{
    EfModelSet *ms = ef_modelset_read(modeldir);
    EfCorpus *c = ms ? ef_corpus_open(root) : NULL;
    EfModelSetConfusion m = {0};
    int code = 0;
    if (!c) goto fail;
    ef_progress_begin("score", ef_corpus_count(c));
    const int rc = ef_modelset_confusion(ms, c, split, use, on_progress, NULL, &m);
    ef_progress_end();
    if (rc && rc != EF_ERR_NOTFOUND) goto fail; /* a file's error: the counts are partial */
    if (m.no_model)
        ef_log_warn("%d sequence(s) of split '%s' have an emotion without a model: not scored", m.no_model, split);
    if (m.no_obs) ef_log_warn("%d sequence(s) of split '%s' have no obs.csv: not scored", m.no_obs, split);
    if (rc) goto fail;
    const long correct = print_confusion(ms, &m, split);
    if (outdir) {
        if (write_confusion(outdir, ms, &m, split, correct) != 0) goto fail;
        printf("wrote %s/confusion.csv and %s/confusion.png\n", outdir, outdir);
    }
    goto done;
fail:
    fflush(stdout);
    code = ef_cli_fail(cmd);
done:
    ef_modelset_confusion_free(&m);
    ef_corpus_free(c);
    ef_modelset_free(ms);
    return code;
}

int ef_cli_score(int argc, char **argv)
{
    const char *cmd = "score", *outdir = NULL;
    static const char *const streams[] = {"e", "v", "ev", NULL};
    static const char *const splits[] = {"train", "test", "all", NULL};
    int stream = 2, split = 1, confusion = 0;
    const EfOpt opts[] = {
        EF_OPTION_CHOICE("--streams", 0, &stream, "e|v|ev", streams,
                         "which emission streams to score with (default ev: both, each raised\n"
                         "to its stream weight; e: evaluation/activation only; v: FAPs only)"),
        EF_OPTION_FLAG("--confusion", 0, &confusion, "the second form: CORPUS MODELDIR"),
        EF_OPTION_CHOICE("--split", 0, &split, "NAME", splits, "corpus split to classify: test, train or all (default test)"),
        EF_OPTION_STRING("--out", 0, &outdir, "DIR", "folder for confusion.csv and confusion.png (created if needed)"),
    };
    const char **pos = ef_calloc((size_t)argc + 1, sizeof *pos);
    if (!pos) return ef_cli_fail(cmd);
    EfOptList positional = {pos, 0, argc};
    const EfOptSpec spec = {.cmd = cmd, .usage = "MODEL_OR_MODELDIR OBS.csv... [--streams e|v|ev]", .about = k_about,
                            .opts = opts, .n_opts = (int)(sizeof opts / sizeof opts[0]), .positional = &positional,
                            .pos_names = "MODEL_OR_MODELDIR OBS.csv", .min_pos = 0, .epilog = k_epilog};
    int code = ef_opt_parse(&spec, argc, argv);
    const int use = stream == 0 ? EF_SSDBN_USE_E : stream == 1 ? EF_SSDBN_USE_V : EF_SSDBN_USE_EV;
    const int npos = positional.n;
    if (code != EF_OPT_CONTINUE) {
    } else if (confusion) {
        code = npos != 2 ? ef_cli_usage_error(cmd, "--confusion expects CORPUS MODELDIR, got %d arguments", npos)
                         : cmd_confusion(cmd, pos[0], pos[1], splits[split], outdir, use);
    } else if (outdir) {
        code = ef_cli_usage_error(cmd, "--out is only for --confusion");
    } else if (npos < 2) {
        code = ef_cli_usage_error(cmd, "expected MODEL_OR_MODELDIR and at least one OBS.csv");
    } else {
        code = cmd_files(cmd, pos[0], pos + 1, npos - 1, use);
    }
    free(pos);
    return code;
}
