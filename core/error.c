#define _POSIX_C_SOURCE 200809L
#include "core/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EF_ERROR_MAX 4096
/* a message that does not fit keeps its first HEAD bytes and its end, joined by " ... " */
#define EF_ERROR_HEAD 1024

static _Thread_local char g_message[EF_ERROR_MAX];
static _Thread_local int g_code;

/* Stores text (len bytes) as the message, cutting its middle when it does not fit. */
static void store(const char *text, size_t len)
{
    if (len < EF_ERROR_MAX) {
        memmove(g_message, text, len);
        g_message[len] = '\0';
        return;
    }
    static const char mark[] = " ... ";
    size_t tail = EF_ERROR_MAX - 1 - EF_ERROR_HEAD - (sizeof mark - 1);
    memmove(g_message, text, EF_ERROR_HEAD);
    memcpy(g_message + EF_ERROR_HEAD, mark, sizeof mark - 1);
    memmove(g_message + EF_ERROR_HEAD + sizeof mark - 1, text + len - tail, tail);
    g_message[EF_ERROR_MAX - 1] = '\0';
}

/* Formats into a heap buffer (the whole text, whatever its length); NULL on failure. */
static char *format(size_t *len, const char *fmt, va_list ap)
{
    va_list ap2;
    va_copy(ap2, ap);
    int n = vsnprintf(NULL, 0, fmt, ap2);
    va_end(ap2);
    if (n < 0) return NULL;
    char *buf = malloc((size_t)n + 1);
    if (!buf) return NULL;
    vsnprintf(buf, (size_t)n + 1, fmt, ap);
    *len = (size_t)n;
    return buf;
}

int ef_error_set(int code, const char *fmt, ...)
{
    va_list ap;
    size_t len = 0;
    va_start(ap, fmt);
    char *text = format(&len, fmt, ap);
    va_end(ap);
    if (text) {
        store(text, len);
        free(text);
    } else {
        va_start(ap, fmt);
        vsnprintf(g_message, sizeof g_message, fmt, ap);
        va_end(ap);
    }
    g_code = code;
    return code;
}

int ef_error_prefix(const char *fmt, ...)
{
    va_list ap;
    size_t np = 0;
    va_start(ap, fmt);
    char *prefix = format(&np, fmt, ap);
    va_end(ap);
    if (!prefix) return g_code;
    size_t nold = strlen(g_message);
    char *all = malloc(np + 2 + nold + 1);
    if (all) {
        memcpy(all, prefix, np);
        all[np] = ':';
        all[np + 1] = ' ';
        memcpy(all + np + 2, g_message, nold + 1);
        store(all, np + 2 + nold);
        free(all);
    }
    free(prefix);
    return g_code;
}

const char *ef_error_message(void) { return g_message; }

int ef_error_code(void) { return g_code; }

void ef_error_clear(void)
{
    g_message[0] = '\0';
    g_code = 0;
}

const char *ef_error_name(int code)
{
    switch (code) {
    case EF_OK: return "ok";
    case EF_ERR_USAGE: return "usage error";
    case EF_ERR_FORMAT: return "format error";
    case EF_ERR_IO: return "i/o error";
    case EF_ERR_NOTFOUND: return "not found";
    case EF_ERR_RANGE: return "value out of range";
    case EF_ERR_NOMEM: return "out of memory";
    case EF_ERR_INTERNAL: return "internal error";
    case EF_ERR_NUMERIC: return "numerical failure";
    case EF_ERR_NOFACE: return "no face";
    case EF_ERR_BUSY: return "locked by another run";
    default: return "unknown error";
    }
}

int ef_error_exit_code(int code)
{
    switch (code) {
    case EF_OK: return 0;
    case EF_ERR_USAGE:
    case EF_ERR_FORMAT:
    case EF_ERR_IO:
    case EF_ERR_NOTFOUND:
    case EF_ERR_RANGE:
    case EF_ERR_NOFACE:
    case EF_ERR_BUSY: return 2;
    default: return 1;
    }
}
