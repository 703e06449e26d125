#define _POSIX_C_SOURCE 200809L
#include "core/obs.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/textio.h"

#define OBS_MAX_BYTES (256u << 20)
#define OBS_MAX_ROWS 10000000
#define OBS_MAX_FRAME 1000000000L
#define OBS_MAX_FAP 1e6

const int ef_obs_fap_ids[EF_OBS_NFAP] = {3, 19, 21, 31, 33, 35, 37, 51, 52, 53, 59, 61};

static const char *k_header = "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61";
static const char *k_header_labels =
    "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61,emotion";

int ef_obs_valid_label(const char *s)
{
    size_t n = 0;
    for (; s && s[n]; n++) {
        const char c = s[n];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-'))
            return 0;
    }
    return n >= 1 && n < EF_OBS_LABEL;
}

int ef_obs_set_labels(EfObs *o)
{
    char *l = ef_calloc(o->n ? (size_t)o->n : 1, EF_OBS_LABEL);
    if (!l) return EF_ERR_NOMEM;
    for (int t = 0; t < o->n; t++) snprintf(l + (size_t)t * EF_OBS_LABEL, EF_OBS_LABEL, "neutral");
    free(o->label);
    o->label = l;
    return 0;
}

int ef_obs_label_runs(const EfObs *o, int *first, int *last)
{
    int n = 0;
    for (int t = 0; t < o->n; t++) {
        if (n > 0 && (!o->label || !strcmp(o->label + (size_t)t * EF_OBS_LABEL, o->label + (size_t)(t - 1) * EF_OBS_LABEL))) {
            last[n - 1] = t;
            continue;
        }
        first[n] = last[n] = t;
        n++;
    }
    return n;
}

/* 1 when the first non-blank line of text is the header with the emotion column */
static int labelled_header(const char *text, size_t len)
{
    size_t i = 0;
    while (i < len && (text[i] == ' ' || text[i] == '\t' || text[i] == '\r' || text[i] == '\n')) i++;
    const size_t n = strlen(k_header_labels);
    if (len - i < n || memcmp(text + i, k_header_labels, n) != 0) return 0;
    for (i += n; i < len && text[i] != '\n'; i++)
        if (text[i] != ' ' && text[i] != '\t' && text[i] != '\r') return 0;
    return 1;
}

EfObs *ef_obs_new(int n)
{
    if (n < 0 || n > OBS_MAX_ROWS) {
        ef_error_set(EF_ERR_RANGE, "ef_obs_new: %d frames out of range 0..%d", n, OBS_MAX_ROWS);
        return NULL;
    }
    EfObs *o = ef_calloc(1, sizeof *o);
    if (!o) return NULL;
    o->n = n;
    o->frame = ef_calloc(n ? (size_t)n : 1, sizeof *o->frame);
    o->x = ef_calloc(n ? (size_t)n * EF_OBS_DIM : 1, sizeof *o->x);
    if (!o->frame || !o->x) {
        ef_obs_free(o);
        return NULL;
    }
    for (int t = 0; t < n; t++) o->frame[t] = t + 1;
    return o;
}

void ef_obs_free(EfObs *o)
{
    if (!o) return;
    free(o->frame);
    free(o->x);
    free(o->label);
    free(o);
}

/* The rows parsed so far. */
typedef struct {
    int n, cap;
    int labels; /* 1 when the table has the emotion column */
    int *frames;
    double *x;
    char *lab; /* n * EF_OBS_LABEL when labels */
} Rows;

/* Room for one more row (grows by doubling, or to a first guess of the size). */
static int rows_room(Rows *a, const EfCsv *r, const char *path, int guess)
{
    if (a->n < a->cap) return 0;
    if (a->n >= OBS_MAX_ROWS) return ef_error_set(EF_ERR_FORMAT, "%s:%d: more than %d rows", path, r->r.line, OBS_MAX_ROWS);
    int ncap = ef_grow_capacity(a->cap, a->n + 1, guess > 256 ? guess : 256);
    if (ncap > OBS_MAX_ROWS) ncap = OBS_MAX_ROWS;
    int *nfr = ef_realloc_array(a->frames, (size_t)ncap, sizeof *nfr);
    if (!nfr) return EF_ERR_NOMEM;
    a->frames = nfr;
    double *nx = ef_realloc_array(a->x, (size_t)ncap * EF_OBS_DIM, sizeof *nx);
    if (!nx) return EF_ERR_NOMEM;
    a->x = nx;
    if (a->labels) {
        char *nl = ef_realloc_array(a->lab, (size_t)ncap, EF_OBS_LABEL);
        if (!nl) return EF_ERR_NOMEM;
        a->lab = nl;
    }
    a->cap = ncap;
    return 0;
}

/* Parses the rows left in r into a. Returns 0 at the end of r's text or an error. */
static int obs_rows(EfCsv *r, const char *path, Rows *a, int guess)
{
    char **f = r->f, what[64];
    int rc;
    const int ncol = EF_OBS_DIM + 1 + a->labels;
    snprintf(what, sizeof what, "%d comma-separated columns", ncol);
    while ((rc = ef_csv_next(r, ncol, what)) == 1) {
        if ((rc = rows_room(a, r, path, guess))) return rc;
        const int n = a->n;
        long fr;
        if (!ef_parse_int(f[0], &fr) || fr < 0 || fr > OBS_MAX_FRAME)
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: column 1 (frame): expected a whole number 0..%ld, got '%s'",
                                path, r->r.line, OBS_MAX_FRAME, f[0]);
        if (n > 0 && fr <= a->frames[n - 1])
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: frame %ld does not increase (previous %d)", path, r->r.line, fr,
                                a->frames[n - 1]);
        a->frames[n] = (int)fr;
        for (int k = 0; k < EF_OBS_DIM; k++) {
            double v;
            if (!ef_parse_double(f[k + 1], &v))
                return ef_error_set(EF_ERR_FORMAT, "%s:%d: column %d: expected a finite number, got '%s'", path,
                                    r->r.line, k + 2, f[k + 1]);
            if (k < 2 && (v < -1.0 || v > 1.0))
                return ef_error_set(EF_ERR_FORMAT, "%s:%d: column %d (%s): expected a value in [-1, 1], got %s", path,
                                    r->r.line, k + 2, k == 0 ? "evaluation" : "activation", f[k + 1]);
            if (k >= 2 && (v < -OBS_MAX_FAP || v > OBS_MAX_FAP))
                return ef_error_set(EF_ERR_FORMAT, "%s:%d: column %d (fap%d): |value| > %g", path, r->r.line, k + 2,
                                    ef_obs_fap_ids[k - 2], OBS_MAX_FAP);
            a->x[(size_t)n * EF_OBS_DIM + k] = v;
        }
        if (a->labels) {
            if (!ef_obs_valid_label(f[EF_OBS_DIM + 1]))
                return ef_error_set(EF_ERR_FORMAT, "%s:%d: column %d (emotion): expected a name of 1-%d letters, digits, "
                                    "'_', '.' or '-', got '%s'", path, r->r.line, EF_OBS_DIM + 2, EF_OBS_LABEL - 1,
                                    f[EF_OBS_DIM + 1]);
            snprintf(a->lab + (size_t)n * EF_OBS_LABEL, EF_OBS_LABEL, "%s", f[EF_OBS_DIM + 1]);
        }
        a->n++;
    }
    return rc;
}

/* The table of a (its arrays handed over, a emptied) into *out, after the check that r had rows. */
static int rows_finish(Rows *a, const EfCsv *r, EfObs **out)
{
    int rc = ef_csv_check_rows(r);
    if (rc) return rc;
    EfObs *o = ef_calloc(1, sizeof *o);
    if (!o) return EF_ERR_NOMEM;
    o->n = a->n;
    o->frame = a->frames;
    o->x = a->x;
    o->label = a->lab;
    a->frames = NULL;
    a->x = NULL;
    a->lab = NULL;
    *out = o;
    return 0;
}

int ef_obs_parse(const char *text, size_t len, const char *path, EfObs **out)
{
    EfCsv r;
    Rows a = {0};
    *out = NULL;
    a.labels = labelled_header(text, len);
    int rc = ef_csv_open(&r, text, len, path, a.labels ? k_header_labels : k_header);
    if (!rc) rc = obs_rows(&r, path, &a, 0);
    if (!rc) rc = rows_finish(&a, &r, out);
    free(a.frames);
    free(a.x);
    free(a.lab);
    ef_csv_close(&r);
    return rc;
}

/* ef_obs_read reads the file in blocks of whole lines (one block of text at a time, not the
 * whole file beside the table: docs/model.md, "EM memory"); the rows are the same as
 * ef_obs_parse's of the whole text, and so are the messages. */
#define OBS_BLOCK ((size_t)1 << 20)

int ef_obs_read(const char *path, EfObs **out)
{
    *out = NULL;
    FILE *fp = fopen(path, "rb");
    if (!fp) return ef_error_set(errno == ENOENT ? EF_ERR_NOTFOUND : EF_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
    char *buf = ef_malloc(OBS_BLOCK + 1);
    Rows a = {0};
    EfCsv r;
    int rc = 0, opened = 0, guess = 0;
    size_t have = 0, total = 0;
    struct stat st;
    const long size = fstat(fileno(fp), &st) == 0 && S_ISREG(st.st_mode) ? (long)st.st_size : 0;
    if (!buf) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (;;) {
        const size_t got = fread(buf + have, 1, OBS_BLOCK - have, fp);
        if (ferror(fp)) {
            rc = ef_error_set(EF_ERR_IO, "%s: read error", path);
            goto done;
        }
        have += got;
        total += got;
        if (total > OBS_MAX_BYTES) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s: file larger than %u bytes", path, OBS_MAX_BYTES);
            goto done;
        }
        const int last = got == 0 || feof(fp);
        size_t end = have; /* whole lines only, unless this is the end of the file */
        if (!last) {
            while (end > 0 && buf[end - 1] != '\n') end--;
            if (end == 0) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: a line longer than %zu bytes", path,
                                  opened ? r.r.line + 1 : 1, OBS_BLOCK);
                goto done;
            }
        }
        const char keep = buf[end];
        buf[end] = '\0';
        if (!opened) {
            a.labels = labelled_header(buf, end);
            rc = ef_csv_open_buf(&r, buf, end, path, a.labels ? k_header_labels : k_header);
            opened = 1;
            if (!rc && size > 0 && end > 0) /* a first guess of the rows from this block's lines */
                for (size_t i = 0; i < end; i++) guess += buf[i] == '\n';
            if (!rc && size > (long)end && end > 0) guess = (int)((double)guess * ((double)size / (double)end) * 1.02) + 16;
        } else
            rc = ef_csv_continue(&r, buf, end);
        if (!rc) rc = obs_rows(&r, path, &a, guess);
        if (rc) goto done;
        buf[end] = keep;
        memmove(buf, buf + end, have - end);
        have -= end;
        if (last) break;
    }
    rc = rows_finish(&a, &r, out);
done:
    free(a.frames);
    free(a.x);
    free(a.lab);
    free(buf);
    fclose(fp);
    return rc;
}

int ef_obs_check(const char *path, const EfObs *o)
{
    if (!o || o->n < 1) return ef_error_set(EF_ERR_RANGE, "%s: an observation table needs at least one frame", path);
    for (int t = 0; t < o->n; t++) {
        if (o->frame[t] < 0 || (t > 0 && o->frame[t] <= o->frame[t - 1]))
            return ef_error_set(EF_ERR_RANGE, "%s: frame numbers must be >= 0 and increasing (row %d)", path, t + 1);
        for (int k = 0; k < EF_OBS_DIM; k++) {
            double v = o->x[(size_t)t * EF_OBS_DIM + k];
            if (!(v >= -OBS_MAX_FAP && v <= OBS_MAX_FAP) || (k < 2 && (v < -1.0 || v > 1.0)))
                return ef_error_set(EF_ERR_RANGE, "%s: row %d column %d: value %g out of range", path, t + 1, k + 2, v);
        }
        if (o->label && !ef_obs_valid_label(o->label + (size_t)t * EF_OBS_LABEL))
            return ef_error_set(EF_ERR_RANGE, "%s: row %d column %d: bad emotion label '%.*s'", path, t + 1, EF_OBS_DIM + 2,
                                EF_OBS_LABEL, o->label + (size_t)t * EF_OBS_LABEL);
    }
    return 0;
}

int ef_obs_print(FILE *fp, const EfObs *o)
{
    fprintf(fp, "%s\n", o->label ? k_header_labels : k_header);
    for (int t = 0; t < o->n; t++) {
        fprintf(fp, "%d", o->frame[t]);
        for (int k = 0; k < EF_OBS_DIM; k++) fprintf(fp, ",%.17g", o->x[(size_t)t * EF_OBS_DIM + k]);
        if (o->label) fprintf(fp, ",%s", o->label + (size_t)t * EF_OBS_LABEL);
        fputc('\n', fp);
    }
    return ferror(fp) ? ef_error_set(EF_ERR_IO, "cannot write the observation table") : 0;
}

int ef_obs_write(const char *path, const EfObs *o)
{
    int rc = ef_obs_check(path, o);
    if (rc) return rc;
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    if ((rc = ef_obs_print(ef_atomic_stream(f), o)) != 0) {
        ef_atomic_abort(f);
        return ef_error_prefix("%s", path);
    }
    return ef_atomic_commit(f);
}
