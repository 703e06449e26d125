/* emofap train: SS_DBN training — one model per emotion of a corpus, one model from
 * observation files, or one EM iteration spread over jobs (--accumulate / --merge). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/alloc.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "core/obs.h"
#include "trainer/ssdbn.h"

#define PATH_SZ 4096

static void help(void)
{
    printf("usage: emofap train CORPUS -o MODELDIR [options]\n"
           "       emofap train --obs FILE.csv... -o MODEL.ssdbn [--emotion NAME] [options]\n"
           "       emofap train --obs FILE.csv... --model IN.ssdbn --accumulate OUT.acc [-j N]\n"
           "       emofap train --merge A.acc B.acc... -o MODEL.ssdbn\n"
           "\n"
           "Trains the two-stream SS_DBN (Section IV of Wu et al.): S left-to-right states, per state a\n"
           "GMM over (evaluation, activation) and a GMM over the 12 FAPs. The first form trains one model\n"
           "per emotion from seq/<id>/obs.csv of the corpus' sequences in --split and writes\n"
           "MODELDIR/<emotion>.ssdbn; the second trains one model from observation CSV files\n"
           "(frame,evaluation,activation,fap3,...,fap61). Initialisation: uniform segmentation, Viterbi\n"
           "re-segmentation and k-means (deterministic by --seed); then Baum-Welch EM until the relative\n"
           "log-likelihood change is below --tol.\n"
           "--accumulate writes the E-step statistics of the given files under IN.ssdbn; --merge sums\n"
           "such files (from any number of jobs) and does the M-step: one EM iteration, the same model as\n"
           "one run over all the files (as HTK's HERest -p).\n"
           "\n"
           "options:\n"
           "  -o PATH              MODELDIR (corpus form) or MODEL.ssdbn (--obs, --merge)\n"
           "  --split NAME         corpus split to train on: train, test or all (default train)\n"
           "  --emotion NAME       emotion name stored in the model (--obs form; default: none)\n"
           "  --states S           states per model (default 4, 1..64)\n"
           "  --mixtures M         Gaussian mixtures per stream (default 4, 1..64)\n"
           "  --cov-e diag|full    covariance of the (E, A) stream (default diag)\n"
           "  --cov-v diag|full    covariance of the FAP stream (default diag)\n"
           "  --deltas             FAP stream with delta and delta-delta features (36 dims) for MLPG\n"
           "  --end-anywhere       a sequence may end in any state (default: it must end in the last)\n"
           "  --iters K            at most K EM iterations (default 30; 0 = initialisation only)\n"
           "  --tol X              stop when the relative log-likelihood gain is below X (default 1e-4)\n"
           "  --var-floor X        variance floor as a fraction of the global variance (default 0.01)\n"
           "  --seed N             k-means seed (default 1)\n"
           "  -j N                 threads over sequences (default 1)\n"
           "  --model IN.ssdbn     the model the --accumulate statistics are computed under\n"
           "  --accumulate OUT.acc write E-step statistics instead of training\n"
           "  --merge              the arguments are .acc files: sum them and do the M-step\n"
           "  -h, --help           this help\n"
           "\n"
           "Bad input: a sequence with fewer frames than states is skipped with a warning; NaN/inf or a\n"
           "wrong column count is refused naming file:line; a constant feature gets the absolute\n"
           "variance floor 1e-6 with a warning; an emotion with one sequence is trained with a warning.\n"
           "Exit codes: 0 ok, 2 bad usage or input, 1 internal error.\n");
}

typedef struct {
    EfSsdbnSeq *seqs;
    double **bufs; /* per sequence: xe then xv, one allocation */
    int n, cap;
    long frames;
} SeqSet;

static void set_free(SeqSet *s)
{
    for (int i = 0; i < s->n; i++) free(s->bufs[i]);
    free(s->bufs);
    free(s->seqs);
    memset(s, 0, sizeof *s);
}

/* Reads an obs.csv into the set (features per the delta flag). A file shorter than min_frames
 * (the states, when the sequence must end in the last one) is reported here, naming it; the
 * trainer skips it. */
static int set_add_file(SeqSet *s, const char *path, int deltas, int min_frames)
{
    EfObs *o = NULL;
    int rc = ef_obs_read(path, &o);
    if (rc) return rc;
    if (o->n < min_frames)
        ef_log_warn("%s: %d frames, fewer than the %d states: not used for training", path, o->n, min_frames);
    if (s->n == s->cap) {
        int nc = s->cap ? 2 * s->cap : 16;
        EfSsdbnSeq *ns = ef_realloc_array(s->seqs, (size_t)nc, sizeof *ns);
        if (!ns) goto nomem;
        s->seqs = ns;
        double **nb = ef_realloc_array(s->bufs, (size_t)nc, sizeof *nb);
        if (!nb) goto nomem;
        s->bufs = nb;
        s->cap = nc;
    }
    int T = o->n, dv = deltas ? 36 : 12;
    double *buf = ef_malloc_array((size_t)(T > 0 ? T : 1) * (size_t)(2 + dv), sizeof(double));
    if (!buf) goto nomem;
    if (T > 0) ef_ssdbn_split_obs(o->x, T, deltas, buf, buf + (size_t)T * 2);
    s->bufs[s->n] = buf;
    s->seqs[s->n].xe = buf;
    s->seqs[s->n].xv = buf + (size_t)T * 2;
    s->seqs[s->n].T = T;
    s->n++;
    s->frames += T;
    ef_obs_free(o);
    return 0;
nomem:
    ef_obs_free(o);
    return ef_error_set(EF_ERR_NOMEM, "out of memory reading %s", path);
}

static int parse_cov(const char *cmd, const char *opt, const char *v, int *full)
{
    if (v && !strcmp(v, "diag")) *full = 0;
    else if (v && !strcmp(v, "full")) *full = 1;
    else return ef_cli_usage_error(cmd, "%s expects diag or full, got '%s'", opt, v ? v : "");
    return 0;
}

/* Trains one model from the set and reports. Returns NULL with the error set. */
static EfSsdbn *train_set(const SeqSet *s, const EfSsdbnTrainOpts *o, const char *label)
{
    double *L = ef_malloc_array((size_t)o->max_iters + 1, sizeof(double));
    if (!L) return NULL;
    int done = 0;
    EfSsdbn *m = ef_ssdbn_train(s->seqs, s->n, 2, o->deltas ? 36 : 12, o, L, &done);
    if (m) {
        double last = L[done];
        printf("%-12s %4d sequences %7ld frames  %2d EM iterations  log-likelihood %.6g (%.4f per frame)\n", label,
               s->n, s->frames, done, last, s->frames ? last / (double)s->frames : 0.0);
    }
    free(L);
    return m;
}

static int cmd_merge(const char *cmd, char **files, int nfiles, const char *out)
{
    EfSsdbnAcc *sum = NULL, *a = NULL;
    EfSsdbn *m = NULL;
    int code = 0;
    if (nfiles < 1) return ef_cli_usage_error(cmd, "--merge needs at least one .acc file");
    if (!out) return ef_cli_usage_error(cmd, "--merge needs -o MODEL.ssdbn");
    for (int i = 0; i < nfiles; i++) {
        if (ef_ssdbn_acc_read(files[i], &a) != 0) goto fail;
        if (!sum) {
            sum = a;
        } else {
            if (ef_ssdbn_acc_merge(sum, a) != 0) {
                ef_error_prefix("%s", files[i]);
                goto fail;
            }
            ef_ssdbn_acc_free(a);
        }
        a = NULL;
    }
    if (!(m = ef_ssdbn_acc_mstep(sum))) goto fail;
    if (ef_ssdbn_write(m, out) != 0) goto fail;
    double L;
    long fr;
    int ns;
    ef_ssdbn_acc_totals(sum, &L, &fr, &ns);
    printf("merged %d accumulators: %d sequences, %ld frames, log-likelihood %.10g under the input model -> %s\n",
           nfiles, ns, fr, L, out);
    goto done;
fail:
    code = ef_cli_fail(cmd);
done:
    ef_ssdbn_acc_free(a);
    ef_ssdbn_acc_free(sum);
    ef_ssdbn_free(m);
    return code;
}

static int cmd_accumulate(const char *cmd, char **files, int nfiles, const char *model, const char *out, int threads)
{
    EfSsdbn *m = NULL;
    EfSsdbnAcc *a = NULL;
    SeqSet s = {0};
    int code = 0;
    if (!model) return ef_cli_usage_error(cmd, "--accumulate needs --model IN.ssdbn");
    if (nfiles < 1) return ef_cli_usage_error(cmd, "--accumulate needs --obs FILE.csv...");
    if (ef_ssdbn_read(model, &m) != 0) goto fail;
    if (ef_ssdbn_dim(m, 0) != 2 || ef_ssdbn_dim(m, 1) != (ef_ssdbn_deltas(m) ? 36 : 12)) {
        ef_error_set(EF_ERR_FORMAT, "%s: model dims %d+%d do not match observation files (2+%d)", model,
                     ef_ssdbn_dim(m, 0), ef_ssdbn_dim(m, 1), ef_ssdbn_deltas(m) ? 36 : 12);
        goto fail;
    }
    for (int i = 0; i < nfiles; i++)
        if (set_add_file(&s, files[i], ef_ssdbn_deltas(m), ef_ssdbn_end_last(m) ? ef_ssdbn_n_states(m) : 1) != 0) goto fail;
    if (!(a = ef_ssdbn_acc_new(m))) goto fail;
    if (ef_ssdbn_acc_add_seqs(a, s.seqs, s.n, threads) != 0) goto fail;
    int ns;
    ef_ssdbn_acc_totals(a, NULL, NULL, &ns);
    if (ns < s.n)
        ef_log_warn("%d of %d sequences could not be aligned to the model (fewer frames than states) and add nothing",
                    s.n - ns, s.n);
    if (ef_ssdbn_acc_write(a, out) != 0) goto fail;
    printf("accumulated %d sequences (%ld frames) -> %s\n", ns, s.frames, out);
    goto done;
fail:
    code = ef_cli_fail(cmd);
done:
    set_free(&s);
    ef_ssdbn_acc_free(a);
    ef_ssdbn_free(m);
    return code;
}

static int cmd_corpus(const char *cmd, const char *root, const char *split, const char *outdir,
                      const EfSsdbnTrainOpts *o)
{
    EfCorpus *c = NULL;
    int code = 0, created = 0, nemo = 0, trained = 0;
    char emos[64][32];
    EfSsdbn *models[64] = {0}; /* owned; written only once every emotion has trained */
    int wrote[64] = {0};       /* 1: this run wrote MODELDIR/<emos[e]>.ssdbn */
    char path[PATH_SZ];
    SeqSet s = {0};
    EfSsdbn *m = NULL;
    if (!(c = ef_corpus_open(root))) return ef_cli_fail(cmd);
    int n = ef_corpus_count(c);
    for (int i = 0; i < n; i++) {
        const EfCorpusSeq *q = ef_corpus_seq(c, i);
        if (strcmp(split, "all") != 0 && strcmp(q->split, split) != 0) continue;
        if (!strcmp(q->emotion, "unknown")) continue;
        int k = 0;
        while (k < nemo && strcmp(emos[k], q->emotion)) k++;
        if (k == nemo) {
            if (nemo == 64) {
                ef_error_set(EF_ERR_RANGE, "%s: more than 64 emotions", root);
                goto fail;
            }
            snprintf(emos[nemo++], sizeof emos[0], "%s", q->emotion);
        }
    }
    if (nemo == 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence with a known emotion in split '%s' (%d sequences in the corpus)",
                     root, split, n);
        goto fail;
    }
    /* sort the emotion names for a stable order */
    for (int a = 0; a < nemo; a++)
        for (int b = a + 1; b < nemo; b++)
            if (strcmp(emos[b], emos[a]) < 0) {
                char t[32];
                memcpy(t, emos[a], 32);
                memcpy(emos[a], emos[b], 32);
                memcpy(emos[b], t, 32);
            }
    /* read every observation file first: a bad file fails before any training */
    for (int i = 0; i < n; i++) {
        const EfCorpusSeq *q = ef_corpus_seq(c, i);
        if (!strcmp(q->emotion, "unknown") || (strcmp(split, "all") && strcmp(q->split, split))) continue;
        if (ef_corpus_seq_path(c, q->id, "obs.csv", path, sizeof path) != 0) goto fail;
        if (!ef_is_file(path)) continue;
        EfObs *ob = NULL;
        if (ef_obs_read(path, &ob) != 0) goto fail;
        ef_obs_free(ob);
    }
    ef_progress_begin("train", nemo);
    for (int e = 0; e < nemo; e++) {
        int missing = 0;
        for (int i = 0; i < n; i++) {
            const EfCorpusSeq *q = ef_corpus_seq(c, i);
            if (strcmp(q->emotion, emos[e]) || (strcmp(split, "all") && strcmp(q->split, split))) continue;
            if (ef_corpus_seq_path(c, q->id, "obs.csv", path, sizeof path) != 0) goto fail_progress;
            if (!ef_is_file(path)) {
                missing++;
                continue;
            }
            if (set_add_file(&s, path, o->deltas, o->n_states) != 0) goto fail_progress;
        }
        if (missing)
            ef_log_warn("%s: %d sequence(s) of emotion '%s' have no obs.csv (run emofap fapgen): skipped", root, missing,
                        emos[e]);
        if (s.n == 0) {
            ef_log_warn("emotion '%s': no observation file in split '%s': no model", emos[e], split);
            continue;
        }
        if (s.n == 1)
            ef_log_warn("emotion '%s' has a single training sequence: the model will fit that sequence only", emos[e]);
        if (!(m = train_set(&s, o, emos[e]))) {
            ef_error_prefix("emotion '%s'", emos[e]);
            goto fail_progress;
        }
        if (ef_ssdbn_set_emotion(m, emos[e]) != 0) goto fail_progress;
        models[e] = m;
        m = NULL;
        trained++;
        set_free(&s);
        ef_progress_step(e + 1);
    }
    ef_progress_end();
    if (trained == 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no emotion of split '%s' has observation files (seq/<id>/obs.csv)", root,
                     split);
        goto fail;
    }
    /* models are written only now, so a failed training leaves an existing MODELDIR as it was */
    if (!ef_is_dir(outdir)) {
        if (ef_mkdirs(outdir) != 0) goto fail;
        created = 1;
    }
    for (int e = 0; e < nemo; e++) {
        if (!models[e]) continue;
        snprintf(path, sizeof path, "%s/%s.ssdbn", outdir, emos[e]);
        if (ef_ssdbn_write(models[e], path) != 0) goto fail;
        wrote[e] = 1;
    }
    printf("wrote %d models to %s\n", trained, outdir);
    goto done;
fail_progress:
    ef_progress_end();
fail:
    code = ef_cli_fail(cmd);
    /* leave no partial output: remove what this run wrote */
    if (created)
        ef_remove_tree(outdir);
    else
        for (int e = 0; e < nemo; e++)
            if (wrote[e]) {
                snprintf(path, sizeof path, "%s/%s.ssdbn", outdir, emos[e]);
                remove(path);
            }
done:
    for (int e = 0; e < nemo; e++) ef_ssdbn_free(models[e]);
    ef_ssdbn_free(m);
    set_free(&s);
    ef_corpus_free(c);
    return code;
}

int ef_cli_train(int argc, char **argv)
{
    const char *cmd = "train";
    if (ef_cli_wants_help(argc, argv)) {
        help();
        return 0;
    }
    EfSsdbnTrainOpts o;
    ef_ssdbn_train_opts_default(&o);
    const char *out = NULL, *split = "train", *emotion = NULL, *model = NULL, *acc_out = NULL;
    int obs_mode = 0, merge = 0;
    char **pos = ef_calloc((size_t)argc, sizeof(char *));
    int npos = 0;
    if (!pos) return ef_cli_fail(cmd);
    int code = 2;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        long l;
        double d;
        if (!strcmp(a, "-o")) {
            if (!v) goto missing;
            out = v;
            i++;
        } else if (!strcmp(a, "--split")) {
            if (!v) goto missing;
            split = v;
            i++;
        } else if (!strcmp(a, "--emotion")) {
            if (!v) goto missing;
            emotion = v;
            i++;
        } else if (!strcmp(a, "--states")) {
            if (!ef_cli_parse_int(cmd, a, v, 1, EF_SSDBN_MAX_STATES, &l)) goto out;
            o.n_states = (int)l;
            i++;
        } else if (!strcmp(a, "--mixtures")) {
            if (!ef_cli_parse_int(cmd, a, v, 1, EF_SSDBN_MAX_MIX, &l)) goto out;
            o.n_mix_e = o.n_mix_v = (int)l;
            i++;
        } else if (!strcmp(a, "--cov-e")) {
            if (parse_cov(cmd, a, v, &o.cov_e_full)) goto out;
            i++;
        } else if (!strcmp(a, "--cov-v")) {
            if (parse_cov(cmd, a, v, &o.cov_v_full)) goto out;
            i++;
        } else if (!strcmp(a, "--deltas")) {
            o.deltas = 1;
        } else if (!strcmp(a, "--end-anywhere")) {
            o.end_last = 0;
        } else if (!strcmp(a, "--iters")) {
            if (!ef_cli_parse_int(cmd, a, v, 0, 10000, &l)) goto out;
            o.max_iters = (int)l;
            i++;
        } else if (!strcmp(a, "--tol")) {
            if (!ef_cli_parse_double(cmd, a, v, 0, 1, &d)) goto out;
            o.tol = d;
            i++;
        } else if (!strcmp(a, "--var-floor")) {
            if (!ef_cli_parse_double(cmd, a, v, 0, 1, &d)) goto out;
            o.var_floor = d;
            i++;
        } else if (!strcmp(a, "--seed")) {
            if (!ef_cli_parse_int(cmd, a, v, 0, 2147483647L, &l)) goto out;
            o.seed = (unsigned long)l;
            i++;
        } else if (!strcmp(a, "-j")) {
            if (!ef_cli_parse_int(cmd, a, v, 1, 256, &l)) goto out;
            o.threads = (int)l;
            i++;
        } else if (!strcmp(a, "--obs")) {
            obs_mode = 1;
        } else if (!strcmp(a, "--merge")) {
            merge = 1;
        } else if (!strcmp(a, "--model")) {
            if (!v) goto missing;
            model = v;
            i++;
        } else if (!strcmp(a, "--accumulate")) {
            if (!v) goto missing;
            acc_out = v;
            i++;
        } else if (a[0] == '-' && a[1]) {
            code = ef_cli_usage_error(cmd, "unknown option '%s'", a);
            goto out;
        } else
            pos[npos++] = argv[i];
        continue;
    missing:
        code = ef_cli_usage_error(cmd, "%s needs a value", a);
        goto out;
    }
    if (merge + obs_mode > 1) {
        code = ef_cli_usage_error(cmd, "--merge and --obs exclude each other");
        goto out;
    }
    if (merge) {
        code = cmd_merge(cmd, pos, npos, out);
        goto out;
    }
    if (acc_out) {
        if (!obs_mode) {
            code = ef_cli_usage_error(cmd, "--accumulate needs --obs FILE.csv...");
            goto out;
        }
        code = cmd_accumulate(cmd, pos, npos, model, acc_out, o.threads);
        goto out;
    }
    if (model) {
        code = ef_cli_usage_error(cmd, "--model is only for --accumulate");
        goto out;
    }
    if (!out) {
        code = ef_cli_usage_error(cmd, "missing -o %s", obs_mode ? "MODEL.ssdbn" : "MODELDIR");
        goto out;
    }
    if (obs_mode) {
        if (npos < 1) {
            code = ef_cli_usage_error(cmd, "--obs needs at least one observation file");
            goto out;
        }
        SeqSet s = {0};
        EfSsdbn *m = NULL;
        for (int i = 0; i < npos; i++)
            if (set_add_file(&s, pos[i], o.deltas, o.n_states) != 0) goto obs_fail;
        if (s.n == 1) ef_log_warn("a single training sequence: the model will fit that sequence only");
        if (!(m = train_set(&s, &o, emotion ? emotion : "model"))) goto obs_fail;
        if (emotion && ef_ssdbn_set_emotion(m, emotion) != 0) goto obs_fail;
        if (ef_ssdbn_write(m, out) != 0) goto obs_fail;
        code = 0;
        set_free(&s);
        ef_ssdbn_free(m);
        goto out;
    obs_fail:
        code = ef_cli_fail(cmd);
        set_free(&s);
        ef_ssdbn_free(m);
        goto out;
    }
    if (npos != 1) {
        if (npos)
            code = ef_cli_usage_error(cmd, "expected one CORPUS, got %d arguments", npos);
        else
            code = ef_cli_usage_error(cmd, "missing CORPUS (or --obs FILE.csv...)");
        goto out;
    }
    if (strcmp(split, "train") && strcmp(split, "test") && strcmp(split, "all")) {
        code = ef_cli_usage_error(cmd, "--split expects train, test or all, got '%s'", split);
        goto out;
    }
    if (emotion) {
        code = ef_cli_usage_error(cmd, "--emotion is only for --obs (a corpus gives one model per emotion)");
        goto out;
    }
    code = cmd_corpus(cmd, pos[0], split, out, &o);
out:
    free(pos);
    return code;
}
