#include "core/pts.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/points_internal.h"
#include "core/textio.h"

#define PTS_MAX_POINTS 100000
#define PTS_MAX_BYTES (64u << 20)

/* .pts rows: blank lines between them allowed, points numbered from 1 */
static const EfPointRows k_rows = {
    .skip_blank = 1,
    .early_end = "}",
    .early_msg = "%s:%d: '}' after %ld points, header says %ld",
    .not_xy = "%s:%d: expected two finite numbers 'x y' for point %ld",
    .too_far = "%s:%d: coordinate out of range (|v| > 1e7) for point %ld",
    .first = 1,
};

int ef_pts_parse(const char *text, size_t len, const char *path, double **xy, int *n)
{
    int rc = 0;
    double *v = NULL;
    EfLines r;
    char *line;
    char *f[4];
    long npts = 0;
    *xy = NULL;
    *n = 0;
    char *buf = ef_lines_copy(&r, text, len, path);
    if (!buf) return ef_error_code();
    /* header: "version: 1" then "n_points: N" then "{" (blank lines tolerated) */
    if (!(line = ef_lines_first(&r, path, "'version: 1'"))) {
        rc = ef_error_code();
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
    if ((rc = ef_point_rows_parse(&r, path, npts, &k_rows, &v)) < 0) goto done;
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

typedef struct {
    EfPointsParseFn parse;
    double **xy;
    int *n;
} PointsOut;

static int parse_points(const char *text, size_t len, const char *path, void *out)
{
    PointsOut *o = out;
    return o->parse(text, len, path, o->xy, o->n);
}

int ef_points_read(const char *path, size_t max_bytes, EfPointsParseFn parse, double **xy, int *n)
{
    PointsOut o = {parse, xy, n};
    *xy = NULL;
    *n = 0;
    return ef_read_parsed(path, max_bytes, parse_points, &o);
}

int ef_pts_read(const char *path, EfShape *s)
{
    double *xy;
    int n;
    int rc = ef_points_read(path, PTS_MAX_BYTES, ef_pts_parse, &xy, &n);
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
