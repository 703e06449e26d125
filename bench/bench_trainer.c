/* bench_trainer: cost of one SS_DBN EM iteration (E-step over all sequences + M-step).
 *   bench_trainer [REPEATS [--small]]   (--small: only the 180 x 40 cases)
 * Cases: 180 sequences x 40 frames (the paper's corpus size; budget <= 5 ms per iteration on
 * one core) and 10^6 frames (25000 x 40), S = 4, M = 4 per stream, diagonal covariances (and
 * the 180 x 40 case with full covariances), one thread and two. Synthetic data sampled from a
 * random model with the real dimensions (2 + 12). Prints ms per iteration and frames/s; then
 * initialisation time and EM peak memory at 1e4..1e6 frames, and for one 1e6-frame sequence
 * (diagonal and full covariances). */
#define _POSIX_C_SOURCE 200809L
#define EF_PI 3.14159265358979323846
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "bench/benchutil.h"
#include "core/error.h"
#include "core/rng.h"
#include "trainer/ssdbn.h"

static uint64_t g_rng = 0x2545F4914F6CDD1Dull; /* Marsaglia xorshift64, core/rng.h */
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }
static double nrand(void)
{
    const double u = urand(), v = urand();
    return ef_rng_box_muller(u, v);
}
static double now_ms(void) { return ef_bench_ms(CLOCK_MONOTONIC); }
/* CPU time of the whole process (all threads): robust to other processes sharing the cores. */
static double cpu_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* Data: per state a mean drifting with the state, noise around it; o: the default training
 * options with full (1) or diagonal (0) covariances. */
static void make_data(int n, int T, int full, double **xe, double **xv, EfSsdbnSeq **seqs, EfSsdbnTrainOpts *o)
{
    ef_ssdbn_train_opts_default(o);
    o->cov_e_full = o->cov_v_full = full;
    *xe = malloc(sizeof(double) * (size_t)n * T * 2);
    *xv = malloc(sizeof(double) * (size_t)n * T * 12);
    *seqs = malloc(sizeof(EfSsdbnSeq) * (size_t)n);
    for (int i = 0; i < n; i++) {
        double *e = *xe + (size_t)i * T * 2, *v = *xv + (size_t)i * T * 12;
        double scale = 0.5 + urand();
        for (int t = 0; t < T; t++) {
            double ph = (double)t / T;
            e[t * 2] = 0.6 * ph + 0.1 * nrand();
            e[t * 2 + 1] = 0.8 * sin(EF_PI * ph) + 0.1 * nrand();
            for (int d = 0; d < 12; d++) v[t * 12 + d] = scale * 100 * sin(EF_PI * ph) * (d % 3 - 1) + 10 * nrand();
        }
        (*seqs)[i].xe = e;
        (*seqs)[i].xv = v;
        (*seqs)[i].T = T;
    }
}

static int g_case = 0, g_only = 0;

static void bench_case(const char *name, int n, int T, int full, int threads, int iters)
{
    if (g_only && ++g_case != g_only) return;
    double *xe, *xv;
    EfSsdbnSeq *seqs;
    EfSsdbnTrainOpts o;
    make_data(n, T, full, &xe, &xv, &seqs, &o);
    EfSsdbn *m = ef_ssdbn_init(seqs, n, 2, 12, &o);
    if (!m) {
        fprintf(stderr, "init failed: %s\n", ef_error_message());
        exit(1);
    }
    double best = INFINITY, total = 0, cbest = INFINITY;
    for (int it = 0; it < iters; it++) {
        double t0 = now_ms(), c0 = cpu_ms();
        EfSsdbnAcc *a = ef_ssdbn_acc_new(m);
        if (!a || ef_ssdbn_acc_add_seqs(a, seqs, n, threads) != 0) {
            fprintf(stderr, "E-step failed: %s\n", ef_error_message());
            exit(1);
        }
        EfSsdbn *nm = ef_ssdbn_acc_mstep(a);
        double dt = now_ms() - t0, dc = cpu_ms() - c0;
        if (dc < cbest) cbest = dc;
        ef_ssdbn_acc_free(a);
        ef_ssdbn_free(m);
        m = nm;
        total += dt;
        if (dt < best) best = dt;
    }
    long frames = (long)n * T;
    printf("%-24s %5d x %2d  %s  -j %d : wall %9.3f ms/iter (mean %9.3f), cpu %9.3f ms/iter, %6.2f Mframes/s wall\n",
           name, n, T, full ? "full" : "diag", threads, best, total / iters, cbest, frames / (best * 1e3));
    ef_ssdbn_free(m);
    free(xe);
    free(xv);
    free(seqs);
}

/* Initialisation and EM memory at n sequences x T frames (full: full covariances, the E-step's
 * general path), in a child process (its own peak resident size): CPU seconds of
 * ef_ssdbn_init, of one EM iteration, and the peak against the observations' own size (14
 * doubles a frame); returns that ratio (0: failed). */
static double scaling_case(int n, int T, int full, double *init_s)
{
    fflush(stdout);
    int fd[2];
    if (pipe(fd) != 0) exit(1);
    pid_t pid = fork();
    if (pid == 0) {
        close(fd[0]);
        double *xe, *xv;
        EfSsdbnSeq *seqs;
        EfSsdbnTrainOpts o;
        make_data(n, T, full, &xe, &xv, &seqs, &o);
        double c0 = cpu_ms();
        EfSsdbn *m = ef_ssdbn_init(seqs, n, 2, 12, &o);
        double c1 = cpu_ms();
        o.max_iters = 1;
        if (!m || ef_ssdbn_em(m, seqs, n, &o, NULL, NULL) != 0) _exit(1);
        double c2 = cpu_ms();
        struct rusage ru;
        getrusage(RUSAGE_SELF, &ru);
        double r[4] = {(c1 - c0) / 1e3, (c2 - c1) / 2e3, ru.ru_maxrss / 1024.0, (double)n * T * 14 * 8 / 1048576.0};
        if (write(fd[1], r, sizeof r) != (ssize_t)sizeof r) _exit(1);
        _exit(0);
    }
    close(fd[1]);
    double r[4] = {0};
    const ssize_t got = read(fd[0], r, sizeof r);
    close(fd[0]);
    int st = 0;
    waitpid(pid, &st, 0);
    const double frames = (double)n * T;
    if (got != (ssize_t)sizeof r || !WIFEXITED(st) || WEXITSTATUS(st) != 0) {
        printf("  %8.0f frames: failed\n", frames);
        return 0;
    }
    *init_s = r[0];
    printf("  %8.0f frames%s: init %7.3f s CPU (%5.2f us/frame), EM iteration %7.3f s, peak %6.1f MiB = %4.2f x the "
           "observations (%.1f MiB)\n",
           frames, n == 1 ? (full ? " in one sequence, full cov" : " in one sequence") : "", r[0], r[0] / frames * 1e6,
           r[1], r[2], r[2] / r[3], r[3]);
    return r[2] / r[3];
}

int main(int argc, char **argv)
{
    int rep = argc > 1 ? atoi(argv[1]) : 20;
    int small_only = argc > 2 && !strcmp(argv[2], "--small");
    if (rep < 1) rep = 1;
    const char *only = getenv("BENCH_TRAINER_ONLY"); /* run only the N-th case (1-based), for profiling */
    if (only) g_only = atoi(only);
    printf("SS_DBN EM iteration (E-step + M-step), S=4, M=4+4, dims 2+12; best of the repeats\n");
    bench_case("paper corpus", 180, 40, 0, 1, rep);
    bench_case("paper corpus", 180, 40, 0, 2, rep);
    bench_case("paper corpus, full cov", 180, 40, 1, 1, rep);
    bench_case("paper corpus, full cov", 180, 40, 1, 2, rep);
    if (small_only) return 0;
    int big = rep / 5 > 2 ? rep / 5 : 2;
    bench_case("1e6 frames", 25000, 40, 0, 1, big);
    bench_case("1e6 frames", 25000, 40, 0, 2, big);
    printf("budget: <= 5 ms per iteration for the 180 x 40 diag case on one core\n");
    /* initialisation linear in frames, <= 1 s at 1e6; EM memory <= 2x the observations */
    printf("initialisation and memory (S=4, M=4+4, diag; each size in its own process; peak = max resident):\n");
    double i4 = 0, i6 = 0, i5 = 0, i1 = 0, ratio[3];
    scaling_case(250, 40, 0, &i4);
    scaling_case(2500, 40, 0, &i5);
    ratio[0] = scaling_case(25000, 40, 0, &i6);
    if (i4 > 0 && i6 > 0)
        printf("  init at 1e6 frames: %.3f s (budget 1 s: %s); per frame x%.2f of 1e4 frames' (linear: <= 1)\n", i6,
               i6 <= 1.0 ? "met" : "MISSED", (i6 / 1e6) / (i4 / 1e4));
    /* the worst case of one sequence: the E-step's buffers for all its frames at once (the
     * general path, full covariances, takes it in blocks: trainer/estep.c) */
    ratio[1] = scaling_case(1, 1000000, 0, &i1);
    ratio[2] = scaling_case(1, 1000000, 1, &i1);
    double worst = 0;
    for (int i = 0; i < 3; i++) worst = ratio[i] > worst ? ratio[i] : worst;
    printf("  EM peak memory, worst of the 1e6-frame cases: %.2f x the observations (budget 2 x: %s)\n", worst,
           worst > 0 && worst <= 2.0 ? "met" : "MISSED");
    return 0;
}
