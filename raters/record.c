/* emofap raters: the fusion record, seq/<id>/obs.fusion (raters.h). */
#define _POSIX_C_SOURCE 200809L
#include "raters/raters.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/textio.h"

#define RECORD_MAX_BYTES (1u << 20)

int ef_raters_record_text(const EfRatersResult *r, char **text, size_t *len)
{
    char *buf = NULL;
    size_t n = 0;
    *text = NULL;
    FILE *fp = open_memstream(&buf, &n);
    if (!fp) return ef_error_set(EF_ERR_NOMEM, "fusion record: no memory");
    char lag[32];
    if (r->opts.lag == EF_RATERS_LAG_FIXED) snprintf(lag, sizeof lag, "%.6g", r->opts.lag_s);
    else snprintf(lag, sizeof lag, "%s", ef_raters_lag_name(r->opts.lag));
    fprintf(fp, "emofap-fusion 1\nfuse %s\nlag %s\nlag_used %s\nmeasure %s\nraters %d\n", ef_raters_fuse_name(r->opts.fuse),
            lag, ef_raters_lag_name(r->lag_used), ef_raters_measure_name(r->opts.measure), r->k);
    for (int j = 0; j < r->k; j++)
        fprintf(fp, "rater %s %.6f %.6f %.6f\n", r->rater[j].name, r->rater[j].lag_s, r->rater[j].weight[0],
                r->rater[j].weight[1]);
    if (fclose(fp) != 0) {
        free(buf);
        return ef_error_set(EF_ERR_NOMEM, "fusion record: no memory");
    }
    *text = buf;
    *len = n;
    return 0;
}

/* The next content line as "key value...": fields in f (at most max), their count returned;
 * EF_ERR_FORMAT naming path:line and `what` when the line is missing or its key is not key. */
static int want_line(EfLines *lr, const char *path, const char *key, const char *what, char **f, int max, int *nf)
{
    char *line = ef_lines_next_content(lr);
    if (!line) return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '%s' (the file ends early)", path, lr->line + 1, what);
    *nf = ef_split(line, ' ', f, max);
    if (*nf < 1 || strcmp(f[0], key) != 0) return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '%s'", path, lr->line, what);
    return 0;
}

int ef_raters_record_parse(const char *text, size_t len, const char *path, EfRatersRecord *out)
{
    EfLines lr;
    char *buf = ef_lines_copy(&lr, text, len, path);
    if (!buf) return ef_error_code();
    memset(out, 0, sizeof *out);
    char *f[8];
    int nf = 0, rc = 0;
    long v;
    if ((rc = want_line(&lr, path, "emofap-fusion", "emofap-fusion 1", f, 8, &nf)) != 0) goto done;
    if (nf != 2 || strcmp(f[1], "1") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected version 1 ('emofap-fusion 1')", path, lr.line);
        goto done;
    }
    if ((rc = want_line(&lr, path, "fuse", "fuse mean|ewe|dba", f, 8, &nf)) != 0) goto done;
    if (nf != 2 || ef_raters_fuse_parse(f[1], &out->fuse) != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'fuse mean|ewe|dba'", path, lr.line);
        goto done;
    }
    if ((rc = want_line(&lr, path, "lag", "lag auto|none|face|raters|SECONDS", f, 8, &nf)) != 0) goto done;
    {
        EfRatersOptions o;
        ef_raters_options_default(&o);
        if (nf != 2 || strlen(f[1]) >= sizeof out->lag || ef_raters_lag_parse(f[1], &o) != 0) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'lag auto|none|face|raters|SECONDS'", path, lr.line);
            goto done;
        }
        snprintf(out->lag, sizeof out->lag, "%s", f[1]);
    }
    if ((rc = want_line(&lr, path, "lag_used", "lag_used none|fixed|face|raters", f, 8, &nf)) != 0) goto done;
    {
        int found = -1;
        for (int m = 0; nf == 2 && m < 5; m++)
            if (m != EF_RATERS_LAG_AUTO && !strcmp(f[1], ef_raters_lag_name((EfRatersLagMode)m))) found = m;
        if (found < 0) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'lag_used none|fixed|face|raters'", path, lr.line);
            goto done;
        }
        out->lag_used = (EfRatersLagMode)found;
    }
    if ((rc = want_line(&lr, path, "measure", "measure pearson|mi", f, 8, &nf)) != 0) goto done;
    if (nf != 2 || ef_raters_measure_parse(f[1], &out->measure) != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'measure pearson|mi'", path, lr.line);
        goto done;
    }
    if ((rc = want_line(&lr, path, "raters", "raters K", f, 8, &nf)) != 0) goto done;
    if (nf != 2 || !ef_parse_int(f[1], &v) || v < 1 || v > 256) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'raters K' with K in 1..256", path, lr.line);
        goto done;
    }
    out->k = (int)v;
    for (int j = 0; j < out->k; j++) {
        if ((rc = want_line(&lr, path, "rater", "rater NAME LAG_S WEIGHT_E WEIGHT_A", f, 8, &nf)) != 0) goto done;
        double x[3];
        int ok = nf == 5;
        for (int q = 0; ok && q < 3; q++) ok = ef_parse_double(f[2 + q], &x[q]) && x[q] >= 0 && (q == 0 || x[q] <= 1);
        if (!ok) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'rater NAME LAG_S WEIGHT_E WEIGHT_A' (lag >= 0, weights in 0..1)",
                              path, lr.line);
            goto done;
        }
        if (j < 64) {
            snprintf(out->name[j], sizeof out->name[j], "%.*s", EF_TRACE_RATER_MAX, f[1]);
            out->lag_s[j] = x[0];
            out->weight[j][0] = x[1];
            out->weight[j][1] = x[2];
        }
    }
    if (ef_lines_next_content(&lr)) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected the end of the file after %d rater lines", path, lr.line, out->k);
        goto done;
    }
done:
    free(buf);
    return rc;
}

EF_PARSED_READ(ef_raters_record_read, ef_raters_record_parse, EfRatersRecord, RECORD_MAX_BYTES)

void ef_raters_record_label(const EfRatersRecord *r, char *buf, size_t size)
{
    snprintf(buf, size, "fuse=%s lag=%s", ef_raters_fuse_name(r->fuse), r->lag);
}
