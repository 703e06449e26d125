#define _POSIX_C_SOURCE 200809L
#include "core/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define EF_ERROR_MAX 1024

static _Thread_local char g_message[EF_ERROR_MAX];
static _Thread_local int g_code;

int ef_error_set(int code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(g_message, sizeof g_message, fmt, ap);
    va_end(ap);
    g_code = code;
    return code;
}

int ef_error_prefix(const char *fmt, ...)
{
    char prefix[EF_ERROR_MAX];
    char old[EF_ERROR_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(prefix, sizeof prefix, fmt, ap);
    va_end(ap);
    memcpy(old, g_message, sizeof old);
    size_t np = strlen(prefix);
    if (np > EF_ERROR_MAX - 3) np = EF_ERROR_MAX - 3;
    memcpy(g_message, prefix, np);
    g_message[np] = ':';
    g_message[np + 1] = ' ';
    size_t room = EF_ERROR_MAX - np - 3;
    size_t nold = strnlen(old, room);
    memcpy(g_message + np + 2, old, nold);
    g_message[np + 2 + nold] = '\0';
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
    case EF_ERR_NOFACE: return 2;
    default: return 1;
    }
}
