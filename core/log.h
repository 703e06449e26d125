/* emofap core: leveled logging to stderr, and a progress bar for long work. */
#ifndef EF_CORE_LOG_H
#define EF_CORE_LOG_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { EF_LOG_DEBUG = 0, EF_LOG_INFO = 1, EF_LOG_WARN = 2, EF_LOG_ERROR = 3, EF_LOG_QUIET = 4 } EfLogLevel;

/* Messages below level are dropped. Default EF_LOG_INFO; the EMOFAP_LOG environment
 * variable (debug|info|warn|error|quiet) overrides the default at first use. */
void ef_log_set_level(EfLogLevel level);
EfLogLevel ef_log_get_level(void);

/* Writes "emofap: <level>: message\n" to stderr (thread-safe, one line at a time). */
void ef_log(EfLogLevel level, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

#define ef_log_debug(...) ef_log(EF_LOG_DEBUG, __VA_ARGS__)
#define ef_log_info(...) ef_log(EF_LOG_INFO, __VA_ARGS__)
#define ef_log_warn(...) ef_log(EF_LOG_WARN, __VA_ARGS__)
#define ef_log_error(...) ef_log(EF_LOG_ERROR, __VA_ARGS__)

/* Progress bar on stderr, drawn only when stderr is a terminal and the level is <= INFO.
 * ef_progress_begin(label, total); ef_progress_step(done) as often as you like (it redraws
 * at most ~10 times a second); ef_progress_end() finishes the line. Not reentrant: one bar
 * at a time per process; safe to call from several threads (steps are serialised). */
void ef_progress_begin(const char *label, long total);
void ef_progress_step(long done);
void ef_progress_end(void);

#ifdef __cplusplus
}
#endif
#endif
