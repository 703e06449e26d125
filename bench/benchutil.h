/* Shared helpers of emofap's benchmarks (header-only): a millisecond clock and a qsort
 * comparison for medians and percentiles. */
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

/* qsort comparison of doubles, ascending, as core/stats.h's ef_stats_cmp_double (which the
 * benches use); still here for bench_tracker*.c, until they switch to it. */
static inline int ef_bench_cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

#endif
