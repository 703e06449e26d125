/* emofap simulate: a small SIMULATED corpus (obs.csv, trace, faps.fap per sequence) for the
 * demo and for trying the training/synthesis half of the pipeline without real data.
 *
 * Each sequence is one subject's posed expression from neutral to apex, as in Cohn-Kanade:
 * a smooth onset profile p(t) in [0,1] scales the emotion's prototype FAP vector (apex values
 * in FAPU, after the action units the emotion involves) and its place on the (E, A)
 * circumplex. Subjects differ in intensity, timing and a personal bias; frames carry noise.
 * These numbers are the project's own choice, documented in docs/simulate.md — not data. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "core/obs.h"
#include "core/trace.h"

typedef struct {
    const char *name;
    double e, a;                /* apex position on the circumplex */
    double fap[EF_OBS_NFAP];    /* apex FAPs, order 3,19,21,31,33,35,37,51,52,53,59,61 */
} Prototype;

static const Prototype k_protos[] = {
    {"happy", 0.80, 0.45, {60, 40, 60, 0, 0, 0, 0, -20, -30, 180, 150, 40}},
    {"surprise", 0.25, 0.80, {300, -60, -20, 200, 220, 180, 0, -60, -200, -40, 0, 0}},
    {"fear", -0.60, 0.70, {120, -80, 20, 180, 120, 60, 60, -40, -80, 120, -40, 20}},
    {"anger", -0.70, 0.60, {0, 60, 50, -120, -80, -40, 120, 30, 60, -30, -30, 50}},
    {"disgust", -0.65, 0.25, {20, 80, 80, -80, -50, -20, 80, -120, 40, 30, -20, 120}},
    {"sadness", -0.65, -0.45, {0, 60, 0, 120, -20, -60, 40, 0, 60, -20, -90, 0}},
};
#define N_PROTOS (int)(sizeof k_protos / sizeof k_protos[0])

/* xorshift64* and Box-Muller: deterministic across platforms for a given seed. */
static uint64_t g_rng;
static double urand(void)
{
    g_rng ^= g_rng >> 12;
    g_rng ^= g_rng << 25;
    g_rng ^= g_rng >> 27;
    return (double)((g_rng * 2685821657736338717ull) >> 11) * (1.0 / 9007199254740992.0);
}
static double nrand(void)
{
    double u = urand(), v = urand();
    if (u < 1e-300) u = 1e-300;
    return sqrt(-2 * log(u)) * cos(6.283185307179586 * v);
}
static double clamp1(double v) { return v < -1 ? -1 : v > 1 ? 1 : v; }

/* smooth onset: 0 before t0, 1 after t1, smoothstep between */
static double onset(double t, double t0, double t1)
{
    if (t <= t0) return 0;
    if (t >= t1) return 1;
    double u = (t - t0) / (t1 - t0);
    return u * u * (3 - 2 * u);
}

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: emofap simulate CORPUS [--subjects N] [--frames MIN:MAX] [--seed S] [--fps F]\n"
            "                              [--test-fraction X] [--force]\n"
            "\n"
            "Writes a SIMULATED corpus: N subjects x 6 emotions (happy surprise fear anger disgust\n"
            "sadness), each a neutral-to-apex sequence with obs.csv, trace.sim.csv and faps.fap.\n"
            "Values follow documented prototypes (docs/simulate.md); use it to try training,\n"
            "scoring and synthesis without real data. No frames or landmarks are made.\n"
            "\n"
            "options:\n"
            "  --subjects N        number of simulated subjects (default 12, 1..1000)\n"
            "  --frames MIN:MAX    sequence length range in frames (default 30:50)\n"
            "  --seed S            random seed (default 1); the same seed gives the same corpus\n"
            "  --fps F             frame rate written to meta.txt (default 25)\n"
            "  --test-fraction X   share of subjects in the test split (default 0.25)\n"
            "  --force             write into an existing non-empty CORPUS folder\n");
}

static int write_sequence(const EfCorpus *c, const char *id, const Prototype *p, int n, double fps)
{
    int rc = 0;
    char path[4096];
    EfObs *obs = ef_obs_new(n);
    EfTrace *tr = ef_trace_new(n);
    EfFapSeq *fap = ef_fap_new(n, fps, id);
    if (!obs || !tr || !fap) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    double intensity = 0.6 + 0.6 * urand();
    double t0 = 0.10 + 0.15 * urand(), t1 = 0.55 + 0.25 * urand();
    double bias[EF_OBS_NFAP];
    for (int k = 0; k < EF_OBS_NFAP; k++) bias[k] = 10 * nrand();
    double ebias = 0.08 * nrand(), abias = 0.08 * nrand();
    double lag = 0.03 + 0.05 * urand(); /* raters trail the face a little */
    for (int t = 0; t < n; t++) {
        double u = n > 1 ? (double)t / (n - 1) : 1.0;
        double pf = onset(u, t0, t1) * intensity;
        double pe = onset(u - lag, t0, t1);
        double *x = obs->x + (size_t)t * EF_OBS_DIM;
        obs->frame[t] = t + 1;
        x[0] = clamp1((p->e + ebias) * pe + 0.03 * nrand());
        x[1] = clamp1((p->a + abias) * pe + 0.03 * nrand());
        for (int k = 0; k < EF_OBS_NFAP; k++) {
            x[2 + k] = (p->fap[k] + bias[k]) * pf + 6 * nrand();
            int id68 = ef_obs_fap_ids[k] - 1;
            fap->mask[(size_t)t * EF_FAP_COUNT + id68] = 1;
            fap->value[(size_t)t * EF_FAP_COUNT + id68] = (int)lround(x[2 + k]);
        }
        tr->frame[t] = t + 1;
        tr->time[t] = t / fps;
        tr->e[t] = x[0];
        tr->a[t] = x[1];
    }
    if ((rc = ef_corpus_make_seq_dirs(c, id)) != 0) goto done;
    if ((rc = ef_corpus_seq_path(c, id, "obs.csv", path, sizeof path)) != 0 || (rc = ef_obs_write(path, obs)) != 0)
        goto done;
    if ((rc = ef_corpus_seq_path(c, id, "trace.sim.csv", path, sizeof path)) != 0 ||
        (rc = ef_trace_write(path, tr)) != 0)
        goto done;
    if ((rc = ef_corpus_seq_path(c, id, "faps.fap", path, sizeof path)) != 0 || (rc = ef_fap_write(path, fap)) != 0)
        goto done;
    if ((rc = ef_corpus_seq_path(c, id, "meta.txt", path, sizeof path)) != 0) goto done;
    {
        char meta[128];
        int len = snprintf(meta, sizeof meta, "fps=%g\nsource=simulated\n", fps);
        rc = ef_write_file_atomic(path, meta, (size_t)len);
    }
done:
    ef_obs_free(obs);
    ef_trace_free(tr);
    ef_fap_free(fap);
    return rc;
}

int ef_cli_simulate(int argc, char **argv)
{
    const char *cmd = "simulate";
    const char *root = NULL;
    long subjects = 12, seed = 1, fmin = 30, fmax = 50;
    double fps = 25, test_fraction = 0.25;
    int force = 0;
    if (ef_cli_wants_help(argc, argv)) {
        usage(stdout);
        return 0;
    }
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--subjects")) {
            if (!ef_cli_parse_int(cmd, a, v, 1, 1000, &subjects)) return 2;
            i++;
        } else if (!strcmp(a, "--seed")) {
            if (!ef_cli_parse_int(cmd, a, v, 0, 2147483647L, &seed)) return 2;
            i++;
        } else if (!strcmp(a, "--fps")) {
            if (!ef_cli_parse_double(cmd, a, v, 1, 240, &fps)) return 2;
            i++;
        } else if (!strcmp(a, "--test-fraction")) {
            if (!ef_cli_parse_double(cmd, a, v, 0, 1, &test_fraction)) return 2;
            i++;
        } else if (!strcmp(a, "--frames")) {
            if (!v || sscanf(v, "%ld:%ld", &fmin, &fmax) != 2 || fmin < 2 || fmax < fmin || fmax > 100000)
                return ef_cli_usage_error(cmd, "--frames expects MIN:MAX with 2 <= MIN <= MAX, got '%s'", v ? v : "");
            i++;
        } else if (!strcmp(a, "--force")) {
            force = 1;
        } else if (a[0] == '-') {
            return ef_cli_usage_error(cmd, "unknown option '%s'", a);
        } else if (!root) {
            root = a;
        } else {
            return ef_cli_usage_error(cmd, "unexpected argument '%s'", a);
        }
    }
    if (!root) return ef_cli_usage_error(cmd, "missing CORPUS folder");
    if (ef_is_dir(root) && !force) {
        char **names = NULL;
        int n = 0, nd = 0;
        char **dirs = NULL;
        ef_list_dir(root, NULL, &names, &n);
        ef_list_subdirs(root, &dirs, &nd);
        ef_free_names(names, n);
        ef_free_names(dirs, nd);
        if (n + nd > 0) return ef_cli_usage_error(cmd, "%s exists and is not empty (use --force to add to it)", root);
    }
    int created_root = !ef_is_dir(root);
    EfCorpus *c = ef_corpus_create(root);
    if (!c) return ef_cli_fail(cmd);
    g_rng = 0x9E3779B97F4A7C15ull ^ (uint64_t)(seed + 1) * 0xD1B54A32D192ED03ull;
    int rc = 0;
    long total = subjects * N_PROTOS, done_n = 0;
    ef_progress_begin("simulate", total);
    for (long s = 0; s < subjects && rc == 0; s++) {
        for (int e = 0; e < N_PROTOS && rc == 0; e++) {
            EfCorpusSeq q;
            memset(&q, 0, sizeof q);
            snprintf(q.id, sizeof q.id, "P%03ld_%s", s + 1, k_protos[e].name);
            snprintf(q.emotion, sizeof q.emotion, "%s", k_protos[e].name);
            snprintf(q.split, sizeof q.split, "train");
            q.n_frames = (int)(fmin + (long)(urand() * (double)(fmax - fmin + 1)));
            if (q.n_frames > fmax) q.n_frames = (int)fmax;
            rc = write_sequence(c, q.id, &k_protos[e], q.n_frames, fps);
            if (rc == 0) rc = ef_corpus_put(c, &q);
            ef_progress_step(++done_n);
        }
    }
    ef_progress_end();
    if (rc == 0) {
        ef_corpus_split_by_subject(c, test_fraction);
        rc = ef_corpus_save(c);
    }
    if (rc != 0) {
        int code = ef_cli_fail(cmd);
        if (created_root) ef_remove_tree(root);
        ef_corpus_free(c);
        return code;
    }
    int ntest = 0;
    for (int i = 0; i < ef_corpus_count(c); i++) ntest += !strcmp(ef_corpus_seq(c, i)->split, "test");
    printf("simulated %d sequences (%ld subjects x %d emotions; %d in the test split) in %s\n", ef_corpus_count(c),
           subjects, N_PROTOS, ntest, root);
    ef_corpus_free(c);
    return 0;
}
