/* emofap core: error codes and the per-thread last error message.
 *
 * Every fallible function returns 0 or a negative EF_ERR_* code (constructors return
 * NULL) and leaves a human-readable message, with file:line context where it has one,
 * in a per-thread buffer:
 *
 *     return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 68 points, got %d", path, line, n);
 */
#ifndef EF_CORE_ERROR_H
#define EF_CORE_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

enum {
    EF_OK = 0,
    EF_ERR_USAGE = -1,    /* bad command-line usage or bad argument value      -> exit 2 */
    EF_ERR_FORMAT = -2,   /* malformed input file (message names file:line)    -> exit 2 */
    EF_ERR_IO = -3,       /* cannot open/read/write a file                      -> exit 2 */
    EF_ERR_NOTFOUND = -4, /* a named sequence, model, file or face is absent   -> exit 2 */
    EF_ERR_RANGE = -5,    /* a value out of its allowed range                   -> exit 2 */
    EF_ERR_NOMEM = -6,    /* allocation failed                                  -> exit 1 */
    EF_ERR_INTERNAL = -7, /* a bug or a library failure                         -> exit 1 */
    EF_ERR_NUMERIC = -8,  /* numerical failure (not positive definite, NaN)     -> exit 1 */
    EF_ERR_NOFACE = -9,   /* no face found in an image                          -> exit 2 */
    EF_ERR_BUSY = -10,    /* another run holds the lock (message names it)      -> exit 2 */
};

/* Sets the calling thread's last error to code and a printf-style message; returns code so
 * that `return ef_error_set(...)` reads naturally. Messages longer than 4 KiB lose their middle
 * (marked "..."), not their end, so a long path never hides the reason after it. */
int ef_error_set(int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Prefixes the current message with "prefix: " (for adding context on the way up);
 * returns the current code. */
int ef_error_prefix(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* The calling thread's last message ("" if none). Owned by the library; valid until the
 * next ef_error_* call on this thread. */
const char *ef_error_message(void);

/* The calling thread's last code (0 if none). */
int ef_error_code(void);

/* Clears the calling thread's last error. */
void ef_error_clear(void);

/* A short fixed name for a code ("format error", ...). Static storage. */
const char *ef_error_name(int code);

/* Process exit code for an error code: 0 for EF_OK, 2 for usage/input errors, 1 for
 * internal failures. */
int ef_error_exit_code(int code);

#ifdef __cplusplus
}
#endif
#endif
