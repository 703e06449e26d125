/* The point rows the text landmark formats share (core/points_internal.h): .pts (pts.c) and
 * Psychomorph .tem (tem.c) read their x y rows through one parser with their own messages. */
#include "core/points_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/textio.h"

int ef_point_rows_parse(EfLines *r, const char *path, long npts, const EfPointRows *f, double **xy)
{
    double *v = ef_malloc_array((size_t)npts * 2, sizeof *v);
    if (!v) return EF_ERR_NOMEM;
    int rc = 0;
    for (long i = 0; i < npts && rc == 0; i++) {
        char *line = f->skip_blank ? ef_lines_next_nonblank(r) : ef_lines_next(r), *w[4];
        double *p = v + 2 * i;
        if (!line)
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: file ends after %ld of %ld points", path, r->line + 1, i, npts);
        else if (f->early_end && strcmp(ef_trim(line), f->early_end) == 0)
            rc = ef_error_set(EF_ERR_FORMAT, f->early_msg, path, r->line, i, npts);
        else if (ef_split(line, ' ', w, 4) != 2 || !ef_parse_double(w[0], &p[0]) || !ef_parse_double(w[1], &p[1]))
            rc = ef_error_set(EF_ERR_FORMAT, f->not_xy, path, r->line, i + f->first, npts);
        else if (fabs(p[0]) > 1e7 || fabs(p[1]) > 1e7)
            rc = ef_error_set(EF_ERR_FORMAT, f->too_far, path, r->line, i + f->first, npts);
    }
    if (rc) {
        free(v);
        return rc;
    }
    *xy = v;
    return 0;
}
