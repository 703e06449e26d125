#include "cli/cli.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/datadir.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/textio.h"

int ef_cli_fail(const char *cmd)
{
    int code = ef_error_code();
    if (code == 0) code = EF_ERR_INTERNAL;
    const char *msg = ef_error_message();
    fprintf(stderr, "emofap %s: %s\n", cmd, msg[0] ? msg : ef_error_name(code));
    return ef_error_exit_code(code);
}

int ef_cli_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "emofap %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\nTry 'emofap %s --help'.\n", cmd);
    va_end(ap);
    return 2;
}

int ef_cli_wants_help(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--")) break;
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) return 1;
    }
    return 0;
}

int ef_cli_parse_int(const char *cmd, const char *opt, const char *s, long lo, long hi, long *out)
{
    long v;
    if (!s || !ef_parse_int(s, &v) || v < lo || v > hi) {
        ef_cli_usage_error(cmd, "%s expects a whole number from %ld to %ld, got '%s'", opt, lo, hi, s ? s : "");
        return 0;
    }
    *out = v;
    return 1;
}

int ef_cli_parse_double(const char *cmd, const char *opt, const char *s, double lo, double hi, double *out)
{
    double v;
    if (!s || !ef_parse_double(s, &v) || v < lo || v > hi) {
        ef_cli_usage_error(cmd, "%s expects a number from %g to %g, got '%s'", opt, lo, hi, s ? s : "");
        return 0;
    }
    *out = v;
    return 1;
}

const char *ef_cli_sample_data_dir(void) { return ef_data_dir(); }
