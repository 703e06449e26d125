/* emofap score: log-likelihoods of observation files under SS_DBN models, argmax emotion, and
 * the confusion matrix of a corpus' test split. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/plot.h"
#include "core/alloc.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "core/obs.h"
#include "trainer/ssdbn.h"

#define PATH_SZ 4096
#define MAX_MODELS 64

static void help(void)
{
    printf("usage: emofap score MODEL_OR_MODELDIR OBS.csv... [--streams e|v|ev]\n"
           "       emofap score --confusion CORPUS MODELDIR [--split test] [--out DIR] [--streams e|v|ev]\n"
           "\n"
           "First form: one line per observation file with its log-likelihood log p(O) under each model\n"
           "(tab-separated, header 'file<TAB><emotion>...<TAB>best') and the emotion of the best model.\n"
           "MODELDIR is a folder of <emotion>.ssdbn files (emofap train CORPUS -o MODELDIR).\n"
           "Second form: classifies every sequence of --split (its seq/<id>/obs.csv) and prints the\n"
           "confusion matrix (rows: true emotion, columns: recognised) with the recognition rate per\n"
           "emotion and overall; with --out DIR also writes DIR/confusion.csv and DIR/confusion.png.\n"
           "\n"
           "options:\n"
           "  --streams e|v|ev   which emission streams to score with (default ev: both, each raised\n"
           "                     to its stream weight; e: evaluation/activation only; v: FAPs only)\n"
           "  --split NAME       corpus split to classify: test, train or all (default test)\n"
           "  --out DIR          folder for confusion.csv and confusion.png (created if needed)\n"
           "  -h, --help         this help\n"
           "\n"
           "A file with fewer frames than a model's states (when that model must end in its last state)\n"
           "scores -inf under that model, with a warning; a file no model can score gets 'none'.\n"
           "Exit codes: 0 ok, 2 bad usage or input, 1 internal error.\n");
}

typedef struct {
    EfSsdbn *m[MAX_MODELS];
    char name[MAX_MODELS][64];
    int n;
} Models;

static void models_free(Models *ms)
{
    for (int i = 0; i < ms->n; i++) ef_ssdbn_free(ms->m[i]);
    ms->n = 0;
}

static void base_name(const char *path, char *out, size_t sz)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    size_t n = strlen(b) < sz ? strlen(b) : sz - 1; /* truncates on purpose (no -O3 format-truncation) */
    memcpy(out, b, n);
    out[n] = '\0';
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = '\0';
}

static int add_model(Models *ms, const char *path)
{
    if (ms->n == MAX_MODELS) return ef_error_set(EF_ERR_RANGE, "more than %d models", MAX_MODELS);
    EfSsdbn *m = NULL;
    int rc = ef_ssdbn_read(path, &m);
    if (rc) return rc;
    if (ef_ssdbn_dim(m, 0) != 2 || ef_ssdbn_dim(m, 1) != (ef_ssdbn_deltas(m) ? 36 : 12)) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s: model dims %d+%d are not those of observation files (2+12 or 2+36)",
                          path, ef_ssdbn_dim(m, 0), ef_ssdbn_dim(m, 1));
        ef_ssdbn_free(m); /* after the message, which reads its dims */
        return rc;
    }
    ms->m[ms->n] = m;
    if (ef_ssdbn_emotion(m)[0])
        snprintf(ms->name[ms->n], sizeof ms->name[0], "%s", ef_ssdbn_emotion(m));
    else
        base_name(path, ms->name[ms->n], sizeof ms->name[0]);
    for (int i = 0; i < ms->n; i++)
        if (!strcmp(ms->name[i], ms->name[ms->n])) {
            ef_ssdbn_free(m);
            return ef_error_set(EF_ERR_FORMAT, "%s: a second model for emotion '%s'", path, ms->name[i]);
        }
    ms->n++;
    return 0;
}

static int load_models(Models *ms, const char *path)
{
    if (!ef_is_dir(path)) return add_model(ms, path);
    char **names = NULL;
    int n = 0;
    int rc = ef_list_dir(path, ".ssdbn", &names, &n);
    if (rc) return rc;
    char p[PATH_SZ];
    for (int i = 0; i < n && !rc; i++) {
        if ((rc = ef_path_join(p, sizeof p, path, names[i]))) break;
        rc = add_model(ms, p);
    }
    ef_free_names(names, n);
    if (!rc && ms->n == 0) rc = ef_error_set(EF_ERR_NOTFOUND, "%s: no .ssdbn model files in this folder", path);
    return rc;
}

/* Log-likelihood of obs under every model; best = argmax (-1 if none is finite). */
static int score_obs(const Models *ms, const EfObs *o, const char *path, int use, double *ll, int *best)
{
    int T = o->n, rc = 0;
    double *buf = ef_malloc_array((size_t)(T > 0 ? T : 1) * (2 + 36), sizeof(double));
    if (!buf) return EF_ERR_NOMEM;
    *best = -1;
    for (int i = 0; i < ms->n; i++) {
        const EfSsdbn *m = ms->m[i];
        int S = ef_ssdbn_n_states(m);
        ll[i] = -INFINITY;
        if (T < 1 || (ef_ssdbn_end_last(m) && T < S)) {
            ef_log_warn("%s: %d frames, fewer than the %d states of model '%s': log-likelihood -inf", path, T, S,
                        ms->name[i]);
            continue;
        }
        ef_ssdbn_split_obs(o->x, T, ef_ssdbn_deltas(m), buf, buf + (size_t)T * 2);
        double lp;
        if (ef_ssdbn_loglik(m, buf, buf + (size_t)T * 2, T, use, &lp) != 0) {
            if (ef_error_code() == EF_ERR_NOMEM) {
                rc = EF_ERR_NOMEM;
                break;
            }
            ef_log_warn("%s: %s (model '%s')", path, ef_error_message(), ms->name[i]);
            ef_error_clear();
            continue;
        }
        ll[i] = lp;
        if (*best < 0 || lp > ll[*best]) *best = i;
    }
    free(buf);
    return rc;
}

static int parse_streams(const char *cmd, const char *v, int *use)
{
    if (v && !strcmp(v, "e")) *use = EF_SSDBN_USE_E;
    else if (v && !strcmp(v, "v")) *use = EF_SSDBN_USE_V;
    else if (v && !strcmp(v, "ev")) *use = EF_SSDBN_USE_EV;
    else return ef_cli_usage_error(cmd, "--streams expects e, v or ev, got '%s'", v ? v : "");
    return 0;
}

/* Scores every file before printing anything, so that a bad file (named in the error) leaves
 * no partial table on stdout. */
static int cmd_files(const char *cmd, const char *models, char **files, int nfiles, int use)
{
    Models ms = {0};
    EfObs *o = NULL;
    int code = 0;
    double *ll = NULL; /* nfiles x ms.n */
    int *best = NULL;  /* nfiles */
    if (load_models(&ms, models) != 0) goto fail;
    ll = ef_malloc_array((size_t)nfiles * ms.n, sizeof(double));
    best = ef_malloc_array((size_t)nfiles, sizeof(int));
    if (!ll || !best) goto fail;
    for (int f = 0; f < nfiles; f++) {
        if (ef_obs_read(files[f], &o) != 0) goto fail;
        if (score_obs(&ms, o, files[f], use, ll + (size_t)f * ms.n, &best[f]) != 0) goto fail;
        ef_obs_free(o);
        o = NULL;
    }
    printf("file");
    for (int i = 0; i < ms.n; i++) printf("\t%s", ms.name[i]);
    printf("\tbest\n");
    for (int f = 0; f < nfiles; f++) {
        const double *l = ll + (size_t)f * ms.n;
        printf("%s", files[f]);
        for (int i = 0; i < ms.n; i++) {
            if (isfinite(l[i]))
                printf("\t%.6f", l[i]);
            else
                printf("\t-inf");
        }
        printf("\t%s\n", best[f] >= 0 ? ms.name[best[f]] : "none");
    }
    goto done;
fail:
    code = ef_cli_fail(cmd);
done:
    free(ll);
    free(best);
    ef_obs_free(o);
    models_free(&ms);
    return code;
}

static int write_confusion_csv(const char *path, const Models *ms, const long *conf, const long *rows)
{
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    FILE *fp = ef_atomic_stream(f);
    int n = ms->n;
    fprintf(fp, "true\\recognised");
    for (int j = 0; j < n; j++) fprintf(fp, ",%s", ms->name[j]);
    fprintf(fp, ",none,sequences,rate\n");
    for (int i = 0; i < n; i++) {
        fprintf(fp, "%s", ms->name[i]);
        for (int j = 0; j <= n; j++) fprintf(fp, ",%ld", conf[i * (n + 1) + j]);
        fprintf(fp, ",%ld,", rows[i]);
        if (rows[i])
            fprintf(fp, "%.6f\n", (double)conf[i * (n + 1) + i] / rows[i]);
        else
            fprintf(fp, "\n");
    }
    return ef_atomic_commit(f);
}

static int cmd_confusion(const char *cmd, const char *root, const char *modeldir, const char *split,
                         const char *outdir, int use)
{
    Models ms = {0};
    EfCorpus *c = NULL;
    EfObs *o = NULL;
    long *conf = NULL, *rows = NULL;
    double *rate = NULL;
    int code = 0, created = 0, skipped_emotion = 0, missing = 0;
    char path[PATH_SZ];
    double ll[MAX_MODELS];
    const char **labels = NULL;
    if (load_models(&ms, modeldir) != 0) goto fail;
    if (!(c = ef_corpus_open(root))) goto fail;
    int n = ms.n;
    conf = ef_calloc((size_t)n * (n + 1), sizeof(long));
    rows = ef_calloc((size_t)n, sizeof(long));
    rate = ef_calloc((size_t)n * n, sizeof(double));
    labels = ef_calloc((size_t)n, sizeof(char *));
    if (!conf || !rows || !rate || !labels) goto fail;
    int count = ef_corpus_count(c), used = 0;
    ef_progress_begin("score", count);
    for (int s = 0; s < count; s++) {
        const EfCorpusSeq *q = ef_corpus_seq(c, s);
        ef_progress_step(s + 1);
        if (strcmp(split, "all") && strcmp(q->split, split)) continue;
        int truth = -1;
        for (int i = 0; i < n; i++)
            if (!strcmp(ms.name[i], q->emotion)) truth = i;
        if (truth < 0) {
            skipped_emotion++;
            continue;
        }
        if (ef_corpus_seq_path(c, q->id, "obs.csv", path, sizeof path) != 0) goto fail_progress;
        if (!ef_is_file(path)) {
            missing++;
            continue;
        }
        int best;
        if (ef_obs_read(path, &o) != 0) goto fail_progress;
        if (score_obs(&ms, o, path, use, ll, &best) != 0) goto fail_progress;
        ef_obs_free(o);
        o = NULL;
        conf[truth * (n + 1) + (best >= 0 ? best : n)]++;
        rows[truth]++;
        used++;
    }
    ef_progress_end();
    if (skipped_emotion) ef_log_warn("%d sequence(s) of split '%s' have an emotion without a model: not scored", skipped_emotion, split);
    if (missing) ef_log_warn("%d sequence(s) of split '%s' have no obs.csv: not scored", missing, split);
    if (used == 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence of split '%s' with obs.csv and an emotion among the models", root,
                     split);
        goto fail;
    }
    /* stdout: counts, then rates */
    int w = 9;
    for (int i = 0; i < n; i++)
        if ((int)strlen(ms.name[i]) + 1 > w) w = (int)strlen(ms.name[i]) + 1;
    printf("confusion matrix (%d sequences of split '%s'; rows: true emotion, columns: recognised)\n", used, split);
    printf("%-*s", w, "");
    for (int j = 0; j < n; j++) printf("%*s", w, ms.name[j]);
    printf("%*s%*s\n", w, "none", w, "rate");
    long correct = 0;
    for (int i = 0; i < n; i++) {
        printf("%-*s", w, ms.name[i]);
        for (int j = 0; j <= n; j++) printf("%*ld", w, conf[i * (n + 1) + j]);
        correct += conf[i * (n + 1) + i];
        if (rows[i])
            printf("%*.1f%%\n", w - 1, 100.0 * conf[i * (n + 1) + i] / rows[i]);
        else
            printf("%*s\n", w, "-");
        for (int j = 0; j < n; j++) rate[i * n + j] = rows[i] ? (double)conf[i * (n + 1) + j] / rows[i] : 0.0;
        labels[i] = ms.name[i];
    }
    printf("overall recognition rate: %.1f%% (%ld of %d)\n", 100.0 * correct / used, correct, used);
    if (outdir) {
        if (!ef_is_dir(outdir)) {
            if (ef_mkdirs(outdir) != 0) goto fail;
            created = 1;
        }
        if (ef_path_join(path, sizeof path, outdir, "confusion.csv") != 0) goto fail_out;
        if (write_confusion_csv(path, &ms, conf, rows) != 0) goto fail_out;
        if (ef_path_join(path, sizeof path, outdir, "confusion.png") != 0) goto fail_out;
        char title[128];
        snprintf(title, sizeof title, "SS_DBN recognition, split %s: %.1f%% overall", split, 100.0 * correct / used);
        if (ef_plot_matrix_png(path, title, n, labels, labels, rate, 0.0, 1.0, "%.2f", "true emotion",
                               "recognised") != 0)
            goto fail_out;
        printf("wrote %s/confusion.csv and %s/confusion.png\n", outdir, outdir);
    }
    goto done;
fail_progress:
    ef_progress_end();
    goto fail;
fail_out:
    if (created) ef_remove_tree(outdir);
fail:
    fflush(stdout);
    code = ef_cli_fail(cmd);
done:
    ef_obs_free(o);
    free(conf);
    free(rows);
    free(rate);
    free(labels);
    ef_corpus_free(c);
    models_free(&ms);
    return code;
}

int ef_cli_score(int argc, char **argv)
{
    const char *cmd = "score";
    if (ef_cli_wants_help(argc, argv)) {
        help();
        return 0;
    }
    int use = EF_SSDBN_USE_EV, confusion = 0, code = 2;
    const char *split = "test", *outdir = NULL;
    char **pos = ef_calloc((size_t)argc, sizeof(char *));
    int npos = 0;
    if (!pos) return ef_cli_fail(cmd);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--streams")) {
            if (parse_streams(cmd, v, &use)) goto out;
            i++;
        } else if (!strcmp(a, "--confusion")) {
            confusion = 1;
        } else if (!strcmp(a, "--split")) {
            if (!v) {
                code = ef_cli_usage_error(cmd, "--split needs a value");
                goto out;
            }
            split = v;
            i++;
        } else if (!strcmp(a, "--out")) {
            if (!v) {
                code = ef_cli_usage_error(cmd, "--out needs a folder");
                goto out;
            }
            outdir = v;
            i++;
        } else if (a[0] == '-' && a[1]) {
            code = ef_cli_usage_error(cmd, "unknown option '%s'", a);
            goto out;
        } else
            pos[npos++] = argv[i];
    }
    if (confusion) {
        if (npos != 2) {
            code = ef_cli_usage_error(cmd, "--confusion expects CORPUS MODELDIR, got %d arguments", npos);
            goto out;
        }
        if (strcmp(split, "train") && strcmp(split, "test") && strcmp(split, "all")) {
            code = ef_cli_usage_error(cmd, "--split expects train, test or all, got '%s'", split);
            goto out;
        }
        code = cmd_confusion(cmd, pos[0], pos[1], split, outdir, use);
        goto out;
    }
    if (outdir) {
        code = ef_cli_usage_error(cmd, "--out is only for --confusion");
        goto out;
    }
    if (npos < 2) {
        code = ef_cli_usage_error(cmd, "expected MODEL_OR_MODELDIR and at least one OBS.csv");
        goto out;
    }
    code = cmd_files(cmd, pos[0], pos + 1, npos - 1, use);
out:
    free(pos);
    return code;
}
