#include "core/pts.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/textio.h"

#define PTS_MAX_POINTS 100000
#define PTS_MAX_BYTES (64u << 20)

int ef_pts_parse(const char *text, size_t len, const char *path, double **xy, int *n)
{
    int rc = 0;
    char *buf = ef_malloc(len + 1);
    double *v = NULL;
    EfLines r;
    char *line;
    char *f[4];
    long npts = 0;
    *xy = NULL;
    *n = 0;
    if (!buf) return EF_ERR_NOMEM;
    memcpy(buf, text, len);
    buf[len] = '\0';
    if ((rc = ef_lines_init(&r, buf, len, path)) != 0) goto done;

    /* header: "version: 1" then "n_points: N" then "{" (blank lines tolerated) */
    line = ef_lines_next_nonblank(&r);
    if (!line) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:1: empty file, expected 'version: 1'", path);
        goto done;
    }
    if (ef_split(line, ' ', f, 4) != 2 || strcmp(f[0], "version:") != 0 || strcmp(f[1], "1") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'version: 1'", path, r.line);
        goto done;
    }
    line = ef_lines_next_nonblank(&r);
    if (!line || ef_split(line, ' ', f, 4) != 2 || strcmp(f[0], "n_points:") != 0 || !ef_parse_int(f[1], &npts)) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'n_points: N'", path, r.line + (line ? 0 : 1));
        goto done;
    }
    if (npts < 1 || npts > PTS_MAX_POINTS) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: n_points %ld out of range 1..%d", path, r.line, npts, PTS_MAX_POINTS);
        goto done;
    }
    line = ef_lines_next_nonblank(&r);
    if (!line || strcmp(ef_trim(line), "{") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '{'", path, r.line + (line ? 0 : 1));
        goto done;
    }
    v = ef_malloc_array((size_t)npts * 2, sizeof *v);
    if (!v) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (long i = 0; i < npts; i++) {
        line = ef_lines_next_nonblank(&r);
        if (!line) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: file ends after %ld of %ld points", path, r.line + 1, i, npts);
            goto done;
        }
        if (strcmp(ef_trim(line), "}") == 0) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: '}' after %ld points, header says %ld", path, r.line, i, npts);
            goto done;
        }
        int nf = ef_split(line, ' ', f, 4);
        if (nf != 2 || !ef_parse_double(f[0], &v[2 * i]) || !ef_parse_double(f[1], &v[2 * i + 1])) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected two finite numbers 'x y' for point %ld", path, r.line, i + 1);
            goto done;
        }
        if (v[2 * i] < -1e7 || v[2 * i] > 1e7 || v[2 * i + 1] < -1e7 || v[2 * i + 1] > 1e7) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: coordinate out of range (|v| > 1e7) for point %ld", path, r.line, i + 1);
            goto done;
        }
    }
    line = ef_lines_next_nonblank(&r);
    if (!line || strcmp(ef_trim(line), "}") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '}' after %ld points", path, r.line + (line ? 0 : 1), npts);
        goto done;
    }
    line = ef_lines_next_nonblank(&r);
    if (line) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: unexpected text after '}'", path, r.line);
        goto done;
    }
    *xy = v;
    *n = (int)npts;
    v = NULL;
done:
    free(v);
    free(buf);
    return rc;
}

int ef_pts_read(const char *path, EfShape *s)
{
    size_t len;
    double *xy = NULL;
    int n = 0;
    char *text = ef_read_file(path, PTS_MAX_BYTES, &len);
    if (!text) return ef_error_code();
    int rc = ef_pts_parse(text, len, path, &xy, &n);
    free(text);
    if (rc != 0) return rc;
    if (n != EF_SHAPE_N) {
        free(xy);
        return ef_error_set(EF_ERR_FORMAT, "%s:2: expected %d points, got %d", path, EF_SHAPE_N, n);
    }
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s->x[i] = xy[2 * i];
        s->y[i] = xy[2 * i + 1];
    }
    free(xy);
    return 0;
}

int ef_pts_write_xy(const char *path, const double *xy, int n)
{
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    FILE *fp = ef_atomic_stream(f);
    fprintf(fp, "version: 1\nn_points: %d\n{\n", n);
    for (int i = 0; i < n; i++) fprintf(fp, "%.3f %.3f\n", xy[2 * i], xy[2 * i + 1]);
    fprintf(fp, "}\n");
    return ef_atomic_commit(f);
}

int ef_pts_write(const char *path, const EfShape *s)
{
    double xy[2 * EF_SHAPE_N];
    for (int i = 0; i < EF_SHAPE_N; i++) {
        xy[2 * i] = s->x[i];
        xy[2 * i + 1] = s->y[i];
    }
    return ef_pts_write_xy(path, xy, EF_SHAPE_N);
}

/* ---- the correction sidecar NNNNNN.flags (docs/formats.md) ---- */

static int parse_list(const char *line, const char *path, int lineno, unsigned char *flags, unsigned char bit)
{
    const char *p = line;
    while (*p) {
        while (*p == ' ' || *p == '\t') p++;
        if (!*p || *p == '\n' || *p == '\r') break;
        char *end;
        long v = strtol(p, &end, 10);
        if (end == p || v < 0 || v >= EF_SHAPE_N)
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected point indices 0..67", path, lineno);
        flags[v] |= bit;
        p = end;
    }
    return 0;
}

int ef_pts_flags_parse(const char *text, size_t len, const char *path, unsigned char flags[EF_SHAPE_N])
{
    memset(flags, 0, EF_SHAPE_N);
    char line[1024];
    size_t pos = 0;
    int lineno = 0, have_magic = 0;
    while (pos < len) {
        size_t k = 0;
        while (pos < len && text[pos] != '\n') {
            if (k + 1 < sizeof line) line[k++] = text[pos];
            else return ef_error_set(EF_ERR_FORMAT, "%s:%d: line too long", path, lineno + 1);
            pos++;
        }
        pos++;
        line[k] = '\0';
        lineno++;
        if (k && line[k - 1] == '\r') line[--k] = '\0';
        if (!have_magic) {
            if (strcmp(line, "emofap-flags 1") != 0) return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'emofap-flags 1'", path, lineno);
            have_magic = 1;
            continue;
        }
        int rc = 0;
        if (!strncmp(line, "corrected", 9) && (line[9] == ' ' || !line[9])) rc = parse_list(line + 9, path, lineno, flags, EF_PTS_CORRECTED);
        else if (!strncmp(line, "occluded", 8) && (line[8] == ' ' || !line[8])) rc = parse_list(line + 8, path, lineno, flags, EF_PTS_OCCLUDED);
        if (rc) return rc;
    }
    if (!have_magic) return ef_error_set(EF_ERR_FORMAT, "%s:1: empty flags file", path);
    return 0;
}

int ef_pts_flags_write(const char *path, const unsigned char flags[EF_SHAPE_N])
{
    char text[1024];
    size_t L = (size_t)snprintf(text, sizeof text, "emofap-flags 1\ncorrected");
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (flags[i] & EF_PTS_CORRECTED) L += (size_t)snprintf(text + L, sizeof text - L, " %d", i);
    L += (size_t)snprintf(text + L, sizeof text - L, "\noccluded");
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (flags[i] & EF_PTS_OCCLUDED) L += (size_t)snprintf(text + L, sizeof text - L, " %d", i);
    L += (size_t)snprintf(text + L, sizeof text - L, "\n");
    return ef_write_file_atomic(path, text, L);
}

int ef_pts_flags_read(const char *path, unsigned char flags[EF_SHAPE_N])
{
    memset(flags, 0, EF_SHAPE_N);
    if (!ef_is_file(path)) return 0;
    size_t len = 0;
    char *text = ef_read_file(path, 1 << 16, &len);
    if (!text) return ef_error_code();
    int rc = ef_pts_flags_parse(text, len, path, flags);
    free(text);
    return rc;
}

int ef_pts_flags_any_corrected(const unsigned char flags[EF_SHAPE_N])
{
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (flags[i] & EF_PTS_CORRECTED) return 1;
    return 0;
}
