/* Shared helpers of emofap's benchmarks (header-only): a millisecond clock. Medians, percentiles
 * and sort orders are core/stats.h's (ef_stats_median, ef_stats_cmp_double). */
#ifndef EF_BENCH_BENCHUTIL_H
#define EF_BENCH_BENCHUTIL_H

#include <time.h>

/* Milliseconds on clock (CLOCK_MONOTONIC wall time; CLOCK_PROCESS_CPUTIME_ID or
 * CLOCK_THREAD_CPUTIME_ID CPU time, robust on a shared machine). */
static inline double ef_bench_ms(clockid_t clock)
{
    struct timespec ts;
    clock_gettime(clock, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

#endif
