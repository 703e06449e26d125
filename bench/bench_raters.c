/* bench_raters: the raters module (docs/raters.md).
 *  1. speed: agreement (r, CCC, ICC(A,1), ICC(A,k), alpha on both axes) of 10 raters x 10,000
 *     frames, CPU time, beside two peers measured in the same run: the 45 pairwise Pearson
 *     correlations alone (core/stats.h) and a qsort of the 100,000 values; and the whole
 *     pipeline (lags against the face, EWE, agreement before and after; DBA) for scale.
 *  2. the simulated corpus with raters (trainer/simulate.h: 5 raters late by 0.5-5 s, the last
 *     one bad; 12 subjects x 6 emotions, 20-30 s each): the lag found against each
 *     sequence's FAP intensity vs the truth, then SS_DBN models trained on obs built four
 *     ways (mean without lags = fapgen before; mean, EWE, DBA with the lags) and scored on the
 *     held-out subjects' truth (the (E, A) the face shows, at the face's time): log-likelihood
 *     per frame under the true emotion's model, and recognition over the six models.
 * Usage: bench_raters [--quick] (fewer subjects and EM iterations). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/benchutil.h"
#include "core/error.h"
#include "core/obs.h"
#include "core/rng.h"
#include "core/stats.h"
#include "raters/raters.h"
#include "trainer/simulate.h"
#include "trainer/ssdbn.h"

#define K_SPEED 10
#define N_SPEED 10000
#define REPS 7

static volatile double g_sink;

static void bench_speed(void)
{
    double *buf = malloc(sizeof(double) * K_SPEED * N_SPEED * 3), *tmp = malloc(sizeof(double) * K_SPEED * N_SPEED);
    double *face = malloc(sizeof(double) * N_SPEED);
    EfTrace *tr[K_SPEED];
    const double *se[K_SPEED], *sa[K_SPEED];
    uint64_t s = ef_rng_seed(42);
    /* a common smooth signal (AR(1), 1 s at 25 fps) plus each rater's noise */
    double lat_e = 0, lat_a = 0;
    const double rho = exp(-1.0 / 25);
    for (int t = 0; t < N_SPEED; t++) {
        lat_e = rho * lat_e + sqrt(1 - rho * rho) * 0.5 * ef_rng_normal(&s);
        lat_a = rho * lat_a + sqrt(1 - rho * rho) * 0.4 * ef_rng_normal(&s);
        face[t] = 300 * sqrt(lat_e * lat_e + lat_a * lat_a) + 30 * ef_rng_normal(&s);
        for (int j = 0; j < K_SPEED; j++) {
            buf[(size_t)j * N_SPEED + t] = fmax(-1, fmin(1, lat_e + 0.1 * ef_rng_normal(&s)));
            buf[(size_t)(K_SPEED + j) * N_SPEED + t] = fmax(-1, fmin(1, lat_a + 0.1 * ef_rng_normal(&s)));
        }
    }
    for (int j = 0; j < K_SPEED; j++) {
        se[j] = buf + (size_t)j * N_SPEED;
        sa[j] = buf + (size_t)(K_SPEED + j) * N_SPEED;
        tr[j] = ef_trace_new(N_SPEED);
        for (int t = 0; t < N_SPEED; t++) {
            tr[j]->frame[t] = t + 1;
            tr[j]->time[t] = t / 25.0;
            /* rater j traces j * 0.4 s late */
            const int u = t - (int)lround(j * 0.4 * 25) < 0 ? 0 : t - (int)lround(j * 0.4 * 25);
            tr[j]->e[t] = se[j][u];
            tr[j]->a[t] = sa[j][u];
        }
    }
    double t_agree[REPS], t_pear[REPS], t_sort[REPS], t_pipe[REPS], t_dba[REPS];
    EfRatersAgree ag;
    for (int rep = 0; rep < REPS; rep++) {
        double t0 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
        ef_raters_agree(se, N_SPEED, K_SPEED, tmp, &ag);
        g_sink += ag.alpha;
        ef_raters_agree(sa, N_SPEED, K_SPEED, tmp, &ag);
        g_sink += ag.alpha;
        double t1 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
        for (int a = 0; a < K_SPEED; a++)
            for (int b = a + 1; b < K_SPEED; b++)
                g_sink += ef_stats_pearson(se[a], 1, se[b], 1, N_SPEED) + ef_stats_pearson(sa[a], 1, sa[b], 1, N_SPEED);
        double t2 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
        memcpy(tmp, buf, sizeof(double) * K_SPEED * N_SPEED);
        qsort(tmp, (size_t)K_SPEED * N_SPEED, sizeof *tmp, ef_stats_cmp_double);
        g_sink += tmp[0];
        double t3 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
        t_agree[rep] = t1 - t0;
        t_pear[rep] = t2 - t1;
        t_sort[rep] = t3 - t2;
        const char *names[K_SPEED] = {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j"};
        for (int f = 0; f < 2; f++) {
            EfRatersOptions o;
            ef_raters_options_default(&o);
            o.fuse = f ? EF_RATERS_FUSE_DBA : EF_RATERS_FUSE_EWE;
            EfRatersResult *r = NULL;
            double u0 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
            if (ef_raters_analyse((const EfTrace *const *)tr, names, K_SPEED, 2, 25.0, N_SPEED, face, &o, &r) != 0) {
                fprintf(stderr, "bench_raters: %s\n", ef_error_message());
                exit(1);
            }
            double u1 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
            if (f) t_dba[rep] = u1 - u0;
            else t_pipe[rep] = u1 - u0;
            ef_raters_result_free(r);
        }
    }
    const double ma = ef_stats_median(t_agree, REPS), mp = ef_stats_median(t_pear, REPS);
    const double ms = ef_stats_median(t_sort, REPS);
    printf("speed (%d raters x %d frames, both axes; CPU ms, median of %d runs)\n", K_SPEED, N_SPEED, REPS);
    printf("  agreement (r, CCC, ICC(A,1), ICC(A,k), alpha)  %8.2f ms   (budget 50 ms)\n", ma);
    printf("  peer: the 45 pairwise Pearson r alone          %8.2f ms   agreement / peer = %.2f\n", mp, ma / mp);
    printf("  peer: qsort of the %d values               %8.2f ms   agreement / peer = %.2f\n", K_SPEED * N_SPEED, ms, ma / ms);
    printf("  pipeline: lags vs face + EWE + agreement x2    %8.2f ms\n", ef_stats_median(t_pipe, REPS));
    printf("  pipeline with DBA fusion                       %8.2f ms\n", ef_stats_median(t_dba, REPS));
    for (int j = 0; j < K_SPEED; j++) ef_trace_free(tr[j]);
    free(buf);
    free(tmp);
    free(face);
}

/* ------------------------------------------------------------------ the simulated corpus */

#define K_SIM 5
#define N_METHODS 4

typedef struct {
    int emo, test, n;
    double *truth; /* n x EF_OBS_DIM */
    double *obs[N_METHODS];
} Seq;

static const char *const k_method[N_METHODS] = {"mean, no lag (before)", "mean, lag auto", "ewe, lag auto (default)",
                                                "dba, lag auto"};

static EfSsdbn *train(const Seq *sq, int nseq, int emo, int method, const EfSsdbnTrainOpts *to)
{
    EfSsdbnSeq *ss = calloc((size_t)nseq, sizeof *ss);
    double **bufs = calloc((size_t)nseq, sizeof *bufs);
    int m = 0;
    for (int i = 0; i < nseq; i++) {
        if (sq[i].emo != emo || sq[i].test) continue;
        bufs[m] = malloc(sizeof(double) * (size_t)sq[i].n * EF_OBS_DIM);
        ef_ssdbn_split_obs(sq[i].obs[method], sq[i].n, 0, bufs[m], bufs[m] + (size_t)sq[i].n * 2);
        ss[m] = (EfSsdbnSeq){bufs[m], bufs[m] + (size_t)sq[i].n * 2, sq[i].n};
        m++;
    }
    EfSsdbn *model = ef_ssdbn_train(ss, m, 2, EF_OBS_NFAP, to, NULL, NULL);
    if (!model) {
        fprintf(stderr, "bench_raters: training: %s\n", ef_error_message());
        exit(1);
    }
    for (int i = 0; i < m; i++) free(bufs[i]);
    free(bufs);
    free(ss);
    return model;
}

static void bench_corpus(int quick)
{
    const EfSimProto *protos;
    const int np = ef_trainer_sim_prototypes(&protos);
    const int subjects = quick ? 6 : 12;
    EfSimRng rng;
    ef_trainer_sim_seed(&rng, 7);
    EfSimRater raters[K_SIM];
    ef_trainer_sim_raters(&rng, K_SIM, raters);
    const double fps = 25;
    const int nseq = subjects * np;
    Seq *sq = calloc((size_t)nseq, sizeof *sq);
    double lag_se = 0, lag_max = 0, bad_se = 0;
    int lag_n = 0, lag_in1 = 0, bad_n = 0;
    double rmse[N_METHODS] = {0};
    long frames = 0;
    double cpu0 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
    for (int i = 0; i < nseq; i++) {
        Seq *q = &sq[i];
        const int subj = i / np;
        q->emo = i % np;
        q->test = subj % 4 == 3; /* a quarter of the subjects held out */
        q->n = 500 + (int)(250 * ef_trainer_sim_uniform(&rng));
        q->truth = malloc(sizeof(double) * (size_t)q->n * EF_OBS_DIM);
        EfTrace *tr[K_SIM];
        double *e[K_SIM], *a[K_SIM];
        for (int j = 0; j < K_SIM; j++) {
            tr[j] = ef_trace_new(q->n);
            e[j] = tr[j]->e;
            a[j] = tr[j]->a;
            for (int t = 0; t < q->n; t++) {
                tr[j]->frame[t] = t + 1;
                tr[j]->time[t] = t / fps;
            }
        }
        ef_trainer_sim_sequence_raters(&rng, &protos[q->emo], q->n, fps, raters, K_SIM, q->truth, e, a);
        double *fap = malloc(sizeof(double) * (size_t)q->n * EF_OBS_NFAP), *face = malloc(sizeof(double) * (size_t)q->n);
        for (int t = 0; t < q->n; t++) memcpy(fap + (size_t)t * EF_OBS_NFAP, q->truth + (size_t)t * EF_OBS_DIM + 2, sizeof(double) * EF_OBS_NFAP);
        ef_raters_face_intensity(fap, q->n, face);
        const char *names[K_SIM] = {"r1", "r2", "r3", "r4", "r5"};
        for (int mth = 0; mth < N_METHODS; mth++) {
            EfRatersOptions o;
            ef_raters_options_default(&o);
            o.lag = mth == 0 ? EF_RATERS_LAG_NONE : EF_RATERS_LAG_AUTO;
            o.fuse = mth <= 1 ? EF_RATERS_FUSE_MEAN : mth == 2 ? EF_RATERS_FUSE_EWE : EF_RATERS_FUSE_DBA;
            EfRatersResult *r = NULL;
            if (ef_raters_analyse((const EfTrace *const *)tr, names, K_SIM, 2, fps, q->n, face, &o, &r) != 0) {
                fprintf(stderr, "bench_raters: %s\n", ef_error_message());
                exit(1);
            }
            q->obs[mth] = malloc(sizeof(double) * (size_t)q->n * EF_OBS_DIM);
            memcpy(q->obs[mth], q->truth, sizeof(double) * (size_t)q->n * EF_OBS_DIM);
            for (int t = 0; t < q->n; t++) {
                q->obs[mth][(size_t)t * EF_OBS_DIM] = r->fused_e[t];
                q->obs[mth][(size_t)t * EF_OBS_DIM + 1] = r->fused_a[t];
                const double d = r->fused_e[t] - q->truth[(size_t)t * EF_OBS_DIM];
                rmse[mth] += d * d;
            }
            if (mth == 2)
                for (int j = 0; j < K_SIM; j++) {
                    const double err = fabs(r->rater[j].lag_s - raters[j].lag_s) * fps;
                    if (j == K_SIM - 1) {
                        bad_se += err * err;
                        bad_n++;
                        continue;
                    }
                    lag_se += err * err;
                    lag_max = fmax(lag_max, err);
                    lag_in1 += err <= 1.0 + 1e-9;
                    lag_n++;
                }
            ef_raters_result_free(r);
        }
        frames += q->n;
        for (int j = 0; j < K_SIM; j++) ef_trace_free(tr[j]);
        free(fap);
        free(face);
    }
    const double cpu1 = ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID);
    printf("\nsimulated corpus: %d sequences (%d subjects x %d emotions, %ld frames at 25 fps), %d raters:", nseq, subjects,
           np, frames, K_SIM);
    for (int j = 0; j < K_SIM; j++) printf(" %.2f s%s", raters[j].lag_s, j == K_SIM - 1 ? " (bad)" : "");
    printf("\n  lag against the FAP intensity, good raters: RMS error %.2f frames, largest %.2f, %d of %d within one "
           "frame; the bad rater RMS %.1f frames\n",
           sqrt(lag_se / lag_n), lag_max, lag_in1, lag_n, sqrt(bad_se / bad_n));
    printf("  fusion of all sequences, 4 ways: %.0f ms CPU\n", cpu1 - cpu0);
    EfSsdbnTrainOpts to;
    ef_ssdbn_train_opts_default(&to);
    if (quick) to.max_iters = 8;
    printf("  %-26s %12s %14s %14s %12s\n", "obs (E, A) from", "E RMSE", "held-out ll", "vs before", "recognition");
    double ll0 = 0;
    for (int mth = 0; mth < N_METHODS; mth++) {
        EfSsdbn *models[16];
        for (int e = 0; e < np; e++) models[e] = train(sq, nseq, e, mth, &to);
        double ll = 0;
        long nf = 0;
        int right = 0, ntest = 0;
        for (int i = 0; i < nseq; i++) {
            if (!sq[i].test) continue;
            const Seq *q = &sq[i];
            double *xe = malloc(sizeof(double) * (size_t)q->n * EF_OBS_DIM), *xv = xe + (size_t)q->n * 2;
            ef_ssdbn_split_obs(q->truth, q->n, 0, xe, xv);
            int best = -1;
            double bl = -INFINITY, own = 0;
            for (int e = 0; e < np; e++) {
                double lp;
                if (ef_ssdbn_loglik(models[e], xe, xv, q->n, EF_SSDBN_USE_EV, &lp) != 0) lp = -INFINITY;
                if (e == q->emo) own = lp;
                if (lp > bl) {
                    bl = lp;
                    best = e;
                }
            }
            ll += own;
            nf += q->n;
            right += best == q->emo;
            ntest++;
            free(xe);
        }
        ll /= nf;
        if (mth == 0) ll0 = ll;
        printf("  %-26s %12.4f %14.3f %+14.3f %7d / %d\n", k_method[mth], sqrt(rmse[mth] / frames), ll, ll - ll0, right, ntest);
        for (int e = 0; e < np; e++) ef_ssdbn_free(models[e]);
    }
    printf("  (held-out ll: log-likelihood per frame of the held-out subjects' truth under the true emotion's model;\n"
           "   recognition: the six models' argmax on the same truth; E RMSE: the fused evaluation vs the truth)\n");
    for (int i = 0; i < nseq; i++) {
        free(sq[i].truth);
        for (int m = 0; m < N_METHODS; m++) free(sq[i].obs[m]);
    }
    free(sq);
}

int main(int argc, char **argv)
{
    const int quick = argc > 1 && !strcmp(argv[1], "--quick");
    bench_speed();
    bench_corpus(quick);
    return 0;
}
