/* bench_synth: ML FAP estimation, 250 frames (10 s at 25 fps), 10 EM iterations, every
 * method, on a model of the default size (4 states, 4 + 4 mixtures, diagonal, 12 FAPs; 36
 * with deltas for mlpg); and the online estimator's cost per frame. Prints the median of
 * repeated runs and ratios against the E-only estimate (Eq. 6 as printed) measured in the
 * same run; one MLPG solve against LAPACKE_dpbsv per dimension (its peer) in the same run;
 * nbest N = 50 against itself with the merge unpruned (trainer/nbest.c), with the share of
 * tokens the bound keeps.
 * Budget (issue 25): every method <= 1 ms. Times are process CPU time (one thread), so other
 * load on the machine inflates them less than wall time would.
 * A curve that crosses emotions (synth/segment.h), 6 models: the segment choice against the
 * whole-curve pick (ef_synth_pick_model: 6 forward passes) in the same run (budget: segments
 * <= 1 ms), the synthesis through the composite against one model's, the online composite.
 *   usage: bench_synth [repeats [only]]   (default 50; only = index 0..5 of one method, 6 the
 *   whole-curve pick, 7 the segment choice, 8 / 9 the posterior of one model / through the
 *   composite, to run under valgrind --tool=callgrind, whose instruction counts do not depend
 *   on the load) */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench/benchutil.h"
#include "core/error.h"
#include "core/linalg.h"
#include "core/rng.h"
#include "core/stats.h"
#include "synth/segment.h"
#include "synth/mlpg.h"
#include "synth/synth.h"
#include "trainer/ssdbn.h"
#include "trainer/ssdbn_internal.h" /* ef_ssdbn_nbest_prune: the full merge as the peer */

static uint64_t g_rng = 0x9E3779B97F4A7C15ULL; /* Marsaglia xorshift64, core/rng.h */
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }

static double now_ms(void) { return ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID); } /* CPU time: robust on a shared machine */

static EfSsdbn *make_model(int S, int M, int Dv, int deltas)
{
    EfSsdbn *m = ef_ssdbn_new(S, M, M, 2, Dv, 0, 0);
    if (!m) return NULL;
    if (deltas) ef_ssdbn_set_deltas(m, 1);
    double w[64], mu[64], cov[64];
    for (int j = 0; j < S; j++) {
        if (j < S - 1) ef_ssdbn_set_self_loop(m, j, 0.9 + 0.08 * urand());
        for (int s = 0; s < 2; s++) {
            const int D = s ? Dv : 2;
            for (int k = 0; k < M; k++) w[k] = 0.5 + urand();
            ef_ssdbn_set_weights(m, s, j, w);
            for (int k = 0; k < M; k++) {
                for (int d = 0; d < D; d++) {
                    mu[d] = s ? 100 * (urand() - 0.5) : (urand() - 0.5);
                    cov[d] = s ? 50 + 100 * urand() : 0.02 + 0.05 * urand();
                }
                ef_ssdbn_set_gaussian(m, s, j, k, mu, cov);
            }
        }
    }
    return m;
}

/* The median CPU time per pushed frame of on over the T frames of ea (reps runs, times is
 * scratch), in microseconds; -1 when on is NULL or a push fails. */
static double online_us(EfSynthOnline *on, const double *ea, int T, double *times, int reps)
{
    double v[64];
    int f;
    if (!on) return -1;
    for (int i = 0; i < reps; i++) {
        ef_synth_online_reset(on);
        double t0 = now_ms();
        for (int t = 0; t < T; t++)
            if (ef_synth_online_push(on, ea + 2 * t, v, &f) < 0) return -1;
        times[i] = (now_ms() - t0) / T;
    }
    qsort(times, reps, sizeof *times, ef_stats_cmp_double);
    return times[reps / 2] * 1e3;
}

/* One MLPG solve (T frames, D static dimensions, static + delta + delta-delta windows, diagonal
 * precisions) by ef_synth_mlpg_diag_ws against the peer: the same normal equations built one
 * dimension at a time in LAPACK's band layout and solved by LAPACKE_dpbsv
 * (ef_linalg_band_spd_solve), as synth/mlpg.c did before; the two solutions are compared. */
static int mlpg_peer(int T, int D, int reps, double *times)
{
    EfMlpgWindows w;
    ef_synth_mlpg_default_windows(&w, 3);
    const int od = 3 * D, kd = 2;
    double *prec = malloc(sizeof(double) * T * od), *pm = malloc(sizeof(double) * T * od);
    double *c = malloc(sizeof(double) * T * D), *c2 = malloc(sizeof(double) * T * D);
    const size_t ns = ef_synth_mlpg_diag_scratch(T, D, &w);
    double *scratch = malloc(sizeof(double) * (ns ? ns : 1));
    double *ab = malloc(sizeof(double) * (kd + 1) * T), *b = malloc(sizeof(double) * T);
    if (!prec || !pm || !c || !c2 || !scratch || !ab || !b) return 1;
    for (int i = 0; i < T * od; i++) {
        prec[i] = 0.01 + urand();
        pm[i] = prec[i] * 100 * (urand() - 0.5);
    }
    double med[2];
    for (int which = 0; which < 2; which++) {
        for (int i = 0; i < reps; i++) {
            const double t0 = now_ms();
            if (which == 0) {
                if (ef_synth_mlpg_diag_ws(T, D, &w, prec, pm, c, scratch)) return 1;
            } else
                for (int d = 0; d < D; d++) {
                    memset(ab, 0, sizeof(double) * (kd + 1) * T);
                    memset(b, 0, sizeof(double) * T);
                    for (int t = 0; t < T; t++)
                        for (int k = 0; k < 3; k++) {
                            const double p = prec[(size_t)t * od + k * D + d], q = pm[(size_t)t * od + k * D + d];
                            int idx[3];
                            double cf[3];
                            int n = 0;
                            for (int tau = -w.half[k]; tau <= w.half[k]; tau++) {
                                const double a = w.coef[k][tau + w.half[k]];
                                if (a == 0.0) continue;
                                const int s = t + tau < 0 ? 0 : (t + tau > T - 1 ? T - 1 : t + tau);
                                int m = 0;
                                while (m < n && idx[m] != s) m++;
                                if (m == n) {
                                    idx[n] = s;
                                    cf[n++] = 0.0;
                                }
                                cf[m] += a;
                            }
                            for (int a = 0; a < n; a++) {
                                b[idx[a]] += cf[a] * q;
                                for (int e = 0; e < n; e++)
                                    if (idx[a] >= idx[e]) ab[(size_t)(idx[a] - idx[e]) * T + idx[e]] += p * cf[a] * cf[e];
                            }
                        }
                    if (ef_linalg_band_spd_solve(T, kd, ab, 1, b)) return 1;
                    for (int t = 0; t < T; t++) c2[(size_t)t * D + d] = b[t];
                }
            times[i] = now_ms() - t0;
        }
        qsort(times, reps, sizeof *times, ef_stats_cmp_double);
        med[which] = times[reps / 2];
    }
    double dmax = 0;
    for (int i = 0; i < T * D; i++) dmax = fmax(dmax, fabs(c[i] - c2[i]) / (1 + fabs(c2[i])));
    printf("  one MLPG solve (%d x %d, 3 windows): %.1f us; peer LAPACKE_dpbsv per dimension %.1f us: x%.1f faster"
           " (solutions %.1e apart)\n", T, D, med[0] * 1e3, med[1] * 1e3, med[1] / med[0], dmax);
    free(prec);
    free(pm);
    free(c);
    free(c2);
    free(scratch);
    free(ab);
    free(b);
    return 0;
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 50;
    const int only = argc > 2 ? atoi(argv[2]) : -1;
    if (reps < 1) reps = 1;
    const int T = 250, S = 4, M = 4, D = 12;
    EfSsdbn *m = make_model(S, M, D, 0), *md = make_model(S, M, 3 * D, 1);
    double *ea = malloc(sizeof(double) * T * 2), *fap = malloc(sizeof(double) * T * D);
    double *times = malloc(sizeof(double) * reps);
    if (!m || !md || !ea || !fap || !times) return 1;
    for (int t = 0; t < T; t++) {
        ea[2 * t] = sin(t * 0.03) * 0.8;
        ea[2 * t + 1] = cos(t * 0.05) * 0.6;
    }
    struct {
        const char *name;
        EfSynthMethod meth;
        int iters, nbest;
        const EfSsdbn *model;
        int fresh; /* 1: ef_synth_estimate (allocates per call) instead of the workspace */
        EfSynthTopology topo;
    } runs[] = {
        {"e-only (Eq. 6 as printed, 0 iterations)", EF_SYNTH_POSTERIOR, 0, 1, m, 0, EF_SYNTH_TOPO_AUTO},
        {"posterior, 10 iterations", EF_SYNTH_POSTERIOR, 10, 1, m, 0, EF_SYNTH_TOPO_AUTO},
        {"posterior, chain (paper), 10 iterations", EF_SYNTH_POSTERIOR, 10, 1, m, 0, EF_SYNTH_TOPO_CHAIN},
        {"nbest N=10, 10 iterations", EF_SYNTH_NBEST, 10, 10, m, 0, EF_SYNTH_TOPO_AUTO},
        {"nbest N=50, 10 iterations", EF_SYNTH_NBEST, 10, 50, m, 0, EF_SYNTH_TOPO_AUTO},
        {"mlpg (36-dim deltas), 10 iterations", EF_SYNTH_MLPG, 10, 1, md, 0, EF_SYNTH_TOPO_AUTO},
    };
    const int nruns = (int)(sizeof runs / sizeof runs[0]);
    double base = 0;
    EfSynthWork *work = ef_synth_work_new(); /* reused across calls, as eval and the GUI do */
    if (!work) return 1;
    printf("bench_synth: T=%d frames, S=%d states, M=%d+%d mixtures, %d FAPs, diagonal; median of %d runs\n", T, S, M, M,
           D, reps);
    for (int r = 0; r < nruns; r++) {
        if (only >= 0 && r != only) continue;
        EfSynthOpts o;
        ef_synth_opts_default(&o);
        o.method = runs[r].meth;
        o.topology = runs[r].topo;
        o.max_iters = runs[r].iters;
        o.n_best = runs[r].nbest;
        o.tol = 0; /* always all iterations */
        for (int i = 0; i < reps; i++) {
            double t0 = now_ms();
            const int rc = runs[r].fresh ? ef_synth_estimate(runs[r].model, ea, T, &o, fap, NULL, NULL)
                                         : ef_synth_estimate_ws(work, runs[r].model, ea, T, &o, fap, NULL, NULL);
            if (rc != 0) {
                fprintf(stderr, "bench_synth: %s\n", ef_error_message());
                return 1;
            }
            times[i] = now_ms() - t0;
        }
        qsort(times, reps, sizeof *times, ef_stats_cmp_double);
        double med = times[reps / 2];
        if (r == 0 || base == 0) base = med;
        printf("  %-42s %8.3f ms   x%.1f of e-only%s\n", runs[r].name, med, med / base,
               r == 0 ? "" : (med <= 1.0 ? "   (budget 1 ms, issue 25: met)" : "   (budget 1 ms, issue 25: MISSED)"));
        if (runs[r].meth == EF_SYNTH_NBEST && runs[r].nbest == 50) {
            /* the peer: the same synthesis with the N-best merge unpruned (trainer/nbest.c) */
            long tok[2];
            double full = 0;
            for (int pr = 1; pr >= 0; pr--) {
                ef_ssdbn_nbest_prune = pr;
                const long t0k = ef_ssdbn_nbest_tokens;
                if (ef_synth_estimate_ws(work, runs[r].model, ea, T, &o, fap, NULL, NULL)) return 1;
                tok[pr] = ef_ssdbn_nbest_tokens - t0k;
            }
            for (int i = 0; i < reps; i++) {
                double t0 = now_ms();
                if (ef_synth_estimate_ws(work, runs[r].model, ea, T, &o, fap, NULL, NULL)) return 1;
                times[i] = now_ms() - t0;
            }
            ef_ssdbn_nbest_prune = 1;
            qsort(times, reps, sizeof *times, ef_stats_cmp_double);
            full = times[reps / 2];
            printf("  %-42s %8.3f ms   pruned: x%.2f of it, %.1f %% of its tokens\n", "  the same, full merge (the peer)", full,
                   full > 0 ? med / full : 0, tok[0] > 0 ? 100.0 * tok[1] / tok[0] : 0);
        }
    }
    /* a curve that crosses emotions: 6 models */
    {
        enum { NM = 6 };
        EfSsdbn *ms[NM];
        for (int i = 0; i < NM; i++)
            if (!(ms[i] = make_model(S, M, D, 0))) return 1;
        EfSynthSet *set = ef_synth_set_new((const EfSsdbn *const *)ms, NULL, NM);
        EfSynthSeg *seg = malloc(sizeof *seg * T);
        if (!set || !seg) {
            fprintf(stderr, "bench_synth: %s\n", ef_error_message());
            return 1;
        }
        int ns = 0;
        if (ef_synth_segment(work, set, ea, T, 0, seg, &ns) != 0) return 1; /* the segments the composite's synthesis uses */
        double med[4] = {0};
        const char *names[4] = {"whole-curve pick (6 forward passes)", "segment choice (composite Viterbi)",
                                "posterior, 10 iterations, one model", "posterior through the composite"};
        for (int r = 0; r < 4; r++) {
            if (only >= 0 && only != 6 + r) continue;
            EfSynthOpts o;
            ef_synth_opts_default(&o);
            o.method = EF_SYNTH_POSTERIOR; /* as named (the default is the E-only estimate since session 8) */
            o.max_iters = 10;
            o.tol = 0;
            for (int i = 0; i < reps; i++) {
                double t0 = now_ms();
                int rc = r == 0   ? ef_synth_pick_model((const EfSsdbn *const *)ms, NM, ea, T, NULL) < 0
                         : r == 1 ? ef_synth_segment(work, set, ea, T, 0, seg, &ns)
                         : r == 2 ? ef_synth_estimate_ws(work, ms[0], ea, T, &o, fap, NULL, NULL)
                                  : ef_synth_estimate_set(work, set, ea, T, &o, seg, ns, fap, NULL, NULL);
                if (rc) {
                    fprintf(stderr, "bench_synth: %s: %s\n", names[r], ef_error_message());
                    return 1;
                }
                times[i] = now_ms() - t0;
            }
            qsort(times, reps, sizeof *times, ef_stats_cmp_double);
            med[r] = times[reps / 2];
            if (r == 1) {
                printf("  6 models: %-38s %8.3f ms   x%.2f of the whole-curve pick (%d segments)%s\n", names[r], med[r],
                       med[0] > 0 ? med[r] / med[0] : 0, ns, med[r] <= 1.0 ? "   (budget 1 ms: met)" : "   (budget 1 ms: MISSED)");
            } else if (r == 3) {
                printf("  6 models: %-38s %8.3f ms   x%.2f of one model's\n", names[r], med[r], med[2] > 0 ? med[r] / med[2] : 0);
            } else {
                printf("  6 models: %-38s %8.3f ms\n", names[r], med[r]);
            }
        }
        if (only < 0) {
            EfSynthOnline *on = ef_synth_online_new_set(set, 0, 3);
            const double us = online_us(on, ea, T, times, reps);
            if (us < 0) return 1;
            printf("  6 models: online composite, lag 0, local EM 3: %7.2f us per frame\n", us);
            ef_synth_online_free(on);
        }
        ef_synth_set_free(set);
        free(seg);
        for (int i = 0; i < NM; i++) ef_ssdbn_free(ms[i]);
    }
    if (only >= 0) goto out;
    if (mlpg_peer(T, D, reps, times)) return 1;
    /* online: cost per pushed frame */
    int lags[] = {0, 5, 25};
    for (int li = 0; li < 3; li++) {
        for (int local = 0; local <= 3; local += 3) {
            EfSynthOnline *on = ef_synth_online_new(m, lags[li], local);
            const double us = online_us(on, ea, T, times, reps);
            if (us < 0) return 1;
            printf("  online lag %2d, local EM %d: %7.2f us per frame\n", lags[li], local, us);
            ef_synth_online_free(on);
        }
    }
out:
    ef_synth_work_free(work);
    ef_ssdbn_free(m);
    ef_ssdbn_free(md);
    free(ea);
    free(fap);
    free(times);
    return 0;
}
