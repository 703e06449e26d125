#define _POSIX_C_SOURCE 200809L
#include "core/log.h"

#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static int g_level = -1;

static int level_from_env(void)
{
    const char *e = getenv("EMOFAP_LOG");
    if (!e) return EF_LOG_INFO;
    if (!strcmp(e, "debug")) return EF_LOG_DEBUG;
    if (!strcmp(e, "warn")) return EF_LOG_WARN;
    if (!strcmp(e, "error")) return EF_LOG_ERROR;
    if (!strcmp(e, "quiet")) return EF_LOG_QUIET;
    return EF_LOG_INFO;
}

void ef_log_set_level(EfLogLevel level) { g_level = (int)level; }

EfLogLevel ef_log_get_level(void)
{
    if (g_level < 0) g_level = level_from_env();
    return (EfLogLevel)g_level;
}

void ef_log(EfLogLevel level, const char *fmt, ...)
{
    static const char *names[] = {"debug", "info", "warning", "error"};
    if ((int)level < (int)ef_log_get_level() || level >= EF_LOG_QUIET) return;
    char buf[2048];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    pthread_mutex_lock(&g_lock);
    fprintf(stderr, "emofap: %s: %s\n", names[level], buf);
    pthread_mutex_unlock(&g_lock);
}

static struct {
    int active;
    int tty;
    char label[64];
    long total;
    double last_draw;
    double t0;
} g_bar;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void draw(long done)
{
    const int width = 30;
    double frac = g_bar.total > 0 ? (double)done / (double)g_bar.total : 0.0;
    if (frac > 1) frac = 1;
    int fill = (int)(frac * width + 0.5);
    char bar[64];
    for (int i = 0; i < width; i++) bar[i] = i < fill ? '#' : '.';
    bar[width] = '\0';
    fprintf(stderr, "\r%-20s [%s] %ld/%ld %5.1fs", g_bar.label, bar, done, g_bar.total, now_s() - g_bar.t0);
    fflush(stderr);
}

void ef_progress_begin(const char *label, long total)
{
    pthread_mutex_lock(&g_lock);
    g_bar.active = 1;
    g_bar.tty = isatty(2) && ef_log_get_level() <= EF_LOG_INFO;
    snprintf(g_bar.label, sizeof g_bar.label, "%s", label ? label : "");
    g_bar.total = total;
    g_bar.t0 = now_s();
    g_bar.last_draw = 0;
    if (g_bar.tty) draw(0);
    pthread_mutex_unlock(&g_lock);
}

void ef_progress_step(long done)
{
    pthread_mutex_lock(&g_lock);
    if (g_bar.active && g_bar.tty) {
        double t = now_s();
        if (t - g_bar.last_draw > 0.1 || done >= g_bar.total) {
            g_bar.last_draw = t;
            draw(done);
        }
    }
    pthread_mutex_unlock(&g_lock);
}

void ef_progress_end(void)
{
    pthread_mutex_lock(&g_lock);
    if (g_bar.active && g_bar.tty) {
        draw(g_bar.total);
        fputc('\n', stderr);
    }
    g_bar.active = 0;
    pthread_mutex_unlock(&g_lock);
}
