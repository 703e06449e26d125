/* The simulated corpus (trainer/simulate.h). Every constant here is sourced in
 * docs/simulate.md; change them there and here together. */
#include "trainer/simulate.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "core/rng.h"
#include "core/trace.h"

/* Per-frame noise: sd of each FAP over the neutral frames 2-10 of single_face (dlib 68-point
 * track, `emofap fapgen` defaults), the jitter of a good landmark track on a still face.
 * Measured by scripts/measure_simulate.py (docs/simulate.md, "noise"). */
#define NOISE {23.1, 31.5, 26.5, 3.4, 1.9, 3.2, 8.7, 9.7, 9.6, 8.2, 11.3, 5.8}

/* Which action units each emotion moves (FACS, docs/simulate.md): happiness 6+12(+25),
 * surprise 1+2+5+27, fear 1+2+4+5+7+20+26, anger 4+5+7+23/24 (+17), disgust 9+10+15+16,
 * sadness 1+4+15+17 (+ the upper lids drooping).
 * The apex is a full, posed expression (CK+'s last frame is the peak of a posed expression;
 * issue 27, docs/simulate.md "Apex intensities"): every measured value is the PEAK of a real
 * window (the 90th percentile of each FAP toward the window's median, printed by
 * scripts/measure_simulate.py as "peak", against fapgen's chosen neutral), not the window's
 * median (the hold around the apex, 15-60 % lower). Measured full instances where the project
 * has one (single_face's smile, the webcam surprise), else the measured parts composed, with
 * the action units the data lacks sized as project choices (said so below and in the docs).
 * tests/test_simulate.c recomputes every row from the measured peaks by these rules. */
/*                      FAP:  3      19     21     31     33     35     37     51     52     53     59    61 */
static const EfSimProto k_protos[] = {
    /* happy (6+12+25): single_face's smile (frames 25-70), peak, all 12 FAPs */
    {"happy", 0.80, 0.45, {253.5, 386.0, -202.0, -40.0, -55.0, -63.5, -33.5, -271.0, -390.5, 260.0, 373.5, 66.5}, NOISE},
    /* surprise (1+2+5+27): the "surprise" window of cap12/cap13, peak, for the brows, lids,
     * upper lip, stretch and nose (19 21 31 33 35 37 51 53 61); the jaw and the lower lip that
     * rides on it (3 52 59) = the "jaw drop" window's peak (cap12 301-302, 353-360, cap13
     * 405-418: the jaw wide open, AU 27, judged surprised 0.995+ on the real frames) */
    {"surprise", 0.25, 0.80, {871.0, -457.0, -179.0, 114.4, 196.0, 169.4, -27.1, -102.1, -1304.0, 22.6, -540.0, -14.0}, NOISE},
    /* fear (1+2+4+5+7+20+26): the brows raised, drawn together and straightened (AU 1+2+4):
     * 31 = brows-up's (AU 1 raises the inner brow), 33 35 = brows-up's + anger's full AU 4
     * (2.5 x the scowl's), 37 = +80 (anger's squeeze); 19 = the surprise's (AU 5, the widest
     * measured); 21 = a quarter of the scowl's (AU 7 tenses the lower lid: choice); 51 = the
     * surprise window's; 3 52 59 = halfway between the two measured openings, the surprise
     * window's peak (AU 26, 390.5) and the jaw-drop window's (AU 27, 871): a posed, full fear
     * (CK+'s apex) drops the jaw further than the webcam surprise's moderate drop, but FACS'
     * fear is 25/26, not surprise's wide 27 stretch (choice); 53 = the smile's stretch (AU 20
     * pulls the corners sideways as far as a smile does) */
    {"fear", -0.60, 0.70, {630.75, -457.0, 63.75, 152.1, 15.75, 82.05, 80.0, -102.1, -916.85, 260.0, -379.05, 0.0}, NOISE},
    /* anger (4+5+7+23/24+17): the scowl's lids (AU 5, 7) and lips (pressed, chin raised);
     * its brows x 2.5 and 37 = +80 (a full AU 4, brows strongly lowered and drawn together:
     * the scowl's frames read neutral, to the judge and to a viewer; choice), the inner brow
     * lowered as far as the middle (31 = 2.5 x the scowl's 33: AU 4 acts most on the inner
     * brow, FACS; the scowl's inner brow fell less than its middle, a partial AU 4); 52 = 1.6
     * x the scowl's chin raise (AU 17 with AU 24's press at a posed apex's strength, as the
     * brows are made full: choice, docs/simulate.md); 53 = -100 (AU 23 narrows the lips:
     * choice); 3 59 61 = 0 */
    {"anger", -0.70, 0.60, {0.0, -351.5, 255.0, -186.25, -186.25, -116.25, 80.0, -74.5, 484.8, -100.0, 0.0, 0.0}, NOISE},
    /* disgust (9+10+15+16: EMFACS' 9+15+16 with AU 10): no instance in the project's data.
     * AU 9 lowers the brows' medial part (FACS): 31 33 = the scowl's inner and middle brow, the
     * outer brow (35) and the squeeze (37, AU 4's corrugator) not moved; 21 = the scowl's
     * lower-lid raise (AU 9 pushes the cheeks and lower lids up); AU 9 and 10 at full strength:
     * 61 = 2.5 x the smile's nose widening (AU 9 lifts the wings), 51 = 1.6 x the smile's
     * upper-lip raise (AU 10 raises it toward the nose); 52 = -200 (AU 16 lowers the lower lip),
     * 59 = -200 (AU 15): choices */
    {"disgust", -0.65, 0.25, {0.0, 0.0, 255.0, -51.0, -74.5, 0.0, 0.0, -433.6, -200.0, 0.0, -200.0, 166.25}, NOISE},
    /* sadness (1+4+15+17): 31 = 1.4 x brows-up's inner brow (AU 1 raising the inner brow
     * while AU 4 holds the rest down: the oblique brow, sadness' most specific sign, at a
     * posed apex's strength), 33 = the scowl's, 35 = 2 x the scowl's (AU 4 lowers the outer
     * brow); 52 = 1.5 x the scowl's chin raise (AU 17: the only real one the project has, in
     * a partial expression); 37 = +40 (AU 4), 19 = +150 (the upper lids droop), 59 = -250
     * (AU 15 at full strength): choices (docs/simulate.md) */
    {"sadness", -0.65, -0.45, {0.0, 150.0, 0.0, 212.94, -74.5, -93.0, 40.0, 0.0, 454.5, 0.0, -250.0, 0.0}, NOISE},
};
#define N_PROTOS (int)(sizeof k_protos / sizeof k_protos[0])

/* the middle half of the London smiles: FAP 59 quartiles / median = 106.3/201.3, 322.0/201.3 */
const double ef_trainer_sim_intensity[2] = {0.53, 1.60};
/* CK+: neutral first, apex at the last frame (the CK+ README, docs/simulate.md); the ranges
 * are project choices */
const double ef_trainer_sim_t0[2] = {0.10, 0.25};
const double ef_trainer_sim_t1[2] = {0.85, 1.00};

int ef_trainer_sim_prototypes(const EfSimProto **out)
{
    *out = k_protos;
    return N_PROTOS;
}

void ef_trainer_sim_seed(EfSimRng *r, uint64_t seed)
{
    r->s = 0x9E3779B97F4A7C15ull ^ (seed + 1) * 0xD1B54A32D192ED03ull;
    if (r->s == 0) r->s = 1;
}

/* xorshift64* (core/rng.h) */
double ef_trainer_sim_uniform(EfSimRng *r) { return ef_rng_u53(ef_rng_next_xorshift64star(&r->s)); }

/* Box-Muller (one of the pair) */
double ef_trainer_sim_normal(EfSimRng *r)
{
    const double u = ef_trainer_sim_uniform(r), v = ef_trainer_sim_uniform(r);
    return ef_rng_box_muller(u, v);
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

static double urange(EfSimRng *r, const double lohi[2]) { return lohi[0] + (lohi[1] - lohi[0]) * ef_trainer_sim_uniform(r); }

int ef_trainer_sim_sequence(EfSimRng *r, const EfSimProto *p, int n, double *obs)
{
    if (n < 1) return ef_error_set(EF_ERR_RANGE, "simulate: a sequence needs at least 1 frame, got %d", n);
    double intensity = urange(r, ef_trainer_sim_intensity);
    double t0 = urange(r, ef_trainer_sim_t0), t1 = urange(r, ef_trainer_sim_t1);
    double bias[EF_OBS_NFAP];
    for (int k = 0; k < EF_OBS_NFAP; k++) bias[k] = 10 * ef_trainer_sim_normal(r);
    double ebias = 0.08 * ef_trainer_sim_normal(r), abias = 0.08 * ef_trainer_sim_normal(r);
    double lag = 0.03 + 0.05 * ef_trainer_sim_uniform(r); /* raters trail the face a little */
    for (int t = 0; t < n; t++) {
        double u = n > 1 ? (double)t / (n - 1) : 1.0;
        double pf = onset(u, t0, t1) * intensity;
        double pe = onset(u - lag, t0, t1);
        double *x = obs + (size_t)t * EF_OBS_DIM;
        x[0] = clamp1((p->e + ebias) * pe + 0.03 * ef_trainer_sim_normal(r));
        x[1] = clamp1((p->a + abias) * pe + 0.03 * ef_trainer_sim_normal(r));
        for (int k = 0; k < EF_OBS_NFAP; k++)
            x[2 + k] = (p->fap[k] + bias[k]) * pf + p->noise[k] * ef_trainer_sim_normal(r);
    }
    return 0;
}

const double ef_trainer_sim_lag[2] = {0.5, 5.0};

void ef_trainer_sim_raters(EfSimRng *r, int k, EfSimRater *out)
{
    for (int j = 0; j < k; j++) { /* stratified: rater j's lag in the j-th k-th of the range */
        const double w = (ef_trainer_sim_lag[1] - ef_trainer_sim_lag[0]) / k;
        out[j].lag_s = ef_trainer_sim_lag[0] + w * (j + ef_trainer_sim_uniform(r));
        out[j].gain = 0.6 + 0.4 * ef_trainer_sim_uniform(r);
        out[j].jitter = 0.04;
        out[j].drift = 0.04;
    }
    if (k >= 3) {
        out[k - 1].gain = 0.25;
        out[k - 1].jitter = 0.15;
        out[k - 1].drift = 0.35;
    }
}

/* The latent expression of a rater sequence at time t (seconds): onset from t0 over rise,
 * times the apex bumps. */
typedef struct {
    double t0, rise, c[4], w[4], h[4];
} SimLatent;

static double latent_at(const SimLatent *L, double t)
{
    double m = 1;
    for (int i = 0; i < 4; i++) {
        const double u = (t - L->c[i]) / L->w[i];
        m += L->h[i] * exp(-0.5 * u * u);
    }
    return onset(t, L->t0, L->t0 + L->rise) * m;
}

int ef_trainer_sim_sequence_raters(EfSimRng *r, const EfSimProto *p, int n, double fps, const EfSimRater *raters,
                                   int k, double *obs, double *const *e, double *const *a)
{
    if (n < 2 || k < 1 || !(fps > 0))
        return ef_error_set(EF_ERR_RANGE, "simulate: %d frames at %g fps, %d raters", n, fps, k);
    const double dur = (n - 1) / fps;
    SimLatent L;
    L.t0 = 2 + 4 * ef_trainer_sim_uniform(r);
    L.rise = 1 + 2 * ef_trainer_sim_uniform(r);
    const double apex = L.t0 + L.rise;
    for (int i = 0; i < 4; i++) {
        L.c[i] = apex + (dur - apex) * (i + ef_trainer_sim_uniform(r)) / 4;
        L.w[i] = 0.5 + ef_trainer_sim_uniform(r);
        L.h[i] = ef_trainer_sim_uniform(r) < 0.5 ? -0.2 : 0.2;
    }
    const double intensity = urange(r, ef_trainer_sim_intensity);
    double bias[EF_OBS_NFAP];
    for (int q = 0; q < EF_OBS_NFAP; q++) bias[q] = 10 * ef_trainer_sim_normal(r);
    const double ebias = 0.08 * ef_trainer_sim_normal(r), abias = 0.08 * ef_trainer_sim_normal(r);
    for (int t = 0; t < n; t++) {
        const double o = latent_at(&L, t / fps);
        double *x = obs + (size_t)t * EF_OBS_DIM;
        x[0] = clamp1((p->e + ebias) * o);
        x[1] = clamp1((p->a + abias) * o);
        for (int q = 0; q < EF_OBS_NFAP; q++)
            x[2 + q] = (p->fap[q] + bias[q]) * intensity * o + p->noise[q] * ef_trainer_sim_normal(r);
    }
    const double rho = exp(-1.0 / (2.0 * fps)), sq = sqrt(1 - rho * rho);
    for (int j = 0; j < k; j++) {
        const EfSimRater *q = &raters[j];
        double de = 0, da = 0;
        for (int t = 0; t < n; t++) {
            const double o = latent_at(&L, t / fps - q->lag_s);
            de = rho * de + sq * q->drift * ef_trainer_sim_normal(r);
            da = rho * da + sq * q->drift * ef_trainer_sim_normal(r);
            double x = q->gain * (p->e + ebias) * o + de + q->jitter * ef_trainer_sim_normal(r);
            double y = q->gain * (p->a + abias) * o + da + q->jitter * ef_trainer_sim_normal(r);
            const double rad = sqrt(x * x + y * y);
            if (rad > 1) { /* the disc's rim, as the annotator's cursor stops there */
                x /= rad;
                y /= rad;
            }
            e[j][t] = x;
            a[j][t] = y;
        }
    }
    return 0;
}

void ef_trainer_sim_defaults(EfSimParams *p)
{
    p->subjects = 12;
    p->frames_min = 30;
    p->frames_max = 50;
    p->fps = 25;
    p->test_fraction = 0.25;
    p->seed = 1;
    p->raters = 0;
}

/* One sequence of prototype p: simulated (with k raters when raters != NULL), then its
 * obs.csv, traces (trace.sim.csv = obs.csv's (E, A); or trace.r<j>.csv), faps.fap, meta.txt. */
static int write_sequence(const EfCorpus *c, const char *id, EfSimRng *r, const EfSimProto *p, int n, double fps,
                          const EfSimRater *raters, int k)
{
    int rc = 0;
    char path[4096];
    const int ntr = raters ? k : 1;
    EfObs *obs = ef_obs_new(n);
    EfTrace *tr[16] = {NULL};
    double *e[16], *a[16];
    EfFapSeq *fap = ef_fap_new(n, fps, id);
    int ok = obs && fap;
    for (int j = 0; j < ntr; j++) ok = ok && (tr[j] = ef_trace_new(n)) != NULL;
    if (!ok) {
        rc = ef_error_set(EF_ERR_NOMEM, "simulate: out of memory (%d frames)", n);
        goto done;
    }
    for (int j = 0; j < ntr; j++) {
        e[j] = tr[j]->e;
        a[j] = tr[j]->a;
    }
    if (raters) rc = ef_trainer_sim_sequence_raters(r, p, n, fps, raters, k, obs->x, e, a);
    else rc = ef_trainer_sim_sequence(r, p, n, obs->x);
    if (rc) goto done;
    for (int t = 0; t < n; t++) {
        const double *x = obs->x + (size_t)t * EF_OBS_DIM;
        obs->frame[t] = t + 1;
        ef_fap_set12(fap, t, x + 2);
        for (int j = 0; j < ntr; j++) {
            tr[j]->frame[t] = t + 1;
            tr[j]->time[t] = t / fps;
        }
        if (!raters) {
            tr[0]->e[t] = x[0];
            tr[0]->a[t] = x[1];
        }
    }
    if ((rc = ef_corpus_make_seq_dirs(c, id)) != 0) goto done;
    if ((rc = ef_corpus_seq_path(c, id, "obs.csv", path, sizeof path)) != 0 || (rc = ef_obs_write(path, obs)) != 0)
        goto done;
    for (int j = 0; j < ntr; j++) {
        char name[32];
        if (raters) snprintf(name, sizeof name, "trace.r%d.csv", j + 1);
        else snprintf(name, sizeof name, "trace.sim.csv");
        if ((rc = ef_corpus_seq_path(c, id, name, path, sizeof path)) != 0 || (rc = ef_trace_write(path, tr[j])) != 0)
            goto done;
    }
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
    for (int j = 0; j < ntr; j++) ef_trace_free(tr[j]);
    ef_fap_free(fap);
    return rc;
}

/* CORPUS/raters.txt: the simulated raters, one per line (name, lag s, gain, jitter, drift). */
static int write_raters(const char *root, const EfSimRater *raters, int k)
{
    char text[2048], path[4096];
    size_t u = (size_t)snprintf(text, sizeof text, "# simulated raters: name lag_s gain jitter drift (trainer/simulate.h)\n");
    for (int j = 0; j < k && u < sizeof text; j++)
        u += (size_t)snprintf(text + u, sizeof text - u, "r%d %.6f %.6f %.6f %.6f\n", j + 1, raters[j].lag_s, raters[j].gain,
                              raters[j].jitter, raters[j].drift);
    int rc = ef_path_join(path, sizeof path, root, "raters.txt");
    return rc ? rc : ef_write_file_atomic(path, text, u < sizeof text ? u : sizeof text - 1);
}

int ef_trainer_sim_corpus(const char *root, const EfSimParams *p, int *n_seq, int *n_test)
{
    if (p->subjects < 1 || p->subjects > 1000 || p->frames_min < 2 || p->frames_max < p->frames_min ||
        p->frames_max > 100000 || !(p->fps > 0) || p->test_fraction < 0 || p->test_fraction > 1 || p->raters < 0 ||
        p->raters > 16)
        return ef_error_set(EF_ERR_RANGE, "simulate: parameters out of range");
    int created_root = !ef_is_dir(root);
    EfCorpus *c = ef_corpus_create(root);
    if (!c) return ef_error_code() ? ef_error_code() : EF_ERR_INTERNAL;
    EfSimRng rng;
    ef_trainer_sim_seed(&rng, (uint64_t)p->seed);
    int rc = 0;
    EfSimRater raters[16];
    if (p->raters > 0) {
        ef_trainer_sim_raters(&rng, p->raters, raters);
        if ((rc = write_raters(root, raters, p->raters)) != 0) goto out;
    }
    long total = (long)p->subjects * N_PROTOS, done_n = 0;
    ef_progress_begin("simulate", total);
    for (int s = 0; s < p->subjects && rc == 0; s++) {
        for (int e = 0; e < N_PROTOS && rc == 0; e++) {
            EfCorpusSeq q;
            memset(&q, 0, sizeof q);
            snprintf(q.id, sizeof q.id, "P%03d_%s", s + 1, k_protos[e].name);
            snprintf(q.emotion, sizeof q.emotion, "%s", k_protos[e].name);
            snprintf(q.split, sizeof q.split, "train");
            long span = (long)p->frames_max - p->frames_min + 1;
            q.n_frames = (int)(p->frames_min + (long)(ef_trainer_sim_uniform(&rng) * (double)span));
            if (q.n_frames > p->frames_max) q.n_frames = p->frames_max;
            rc = write_sequence(c, q.id, &rng, &k_protos[e], q.n_frames, p->fps, p->raters > 0 ? raters : NULL, p->raters);
            if (rc == 0) rc = ef_corpus_put(c, &q);
            ef_progress_step(++done_n);
        }
    }
    ef_progress_end();
    if (rc == 0) {
        ef_corpus_split_by_subject(c, p->test_fraction);
        rc = ef_corpus_save(c);
    }
out:
    if (rc == 0) {
        int nt = 0;
        for (int i = 0; i < ef_corpus_count(c); i++) nt += !strcmp(ef_corpus_seq(c, i)->split, "test");
        if (n_seq) *n_seq = ef_corpus_count(c);
        if (n_test) *n_test = nt;
    } else if (created_root) {
        ef_remove_tree(root);
    }
    ef_corpus_free(c);
    return rc;
}
