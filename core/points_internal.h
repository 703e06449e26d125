/* Internal to core/ (not a public header): the point rows that the text landmark formats share
 * (pts.c, tem.c; the parser is points.c). Not installed, not for other modules. */
#ifndef EF_CORE_POINTS_INTERNAL_H
#define EF_CORE_POINTS_INTERNAL_H

#include "core/textio.h"

/* How a format reads and words its npts rows "x y" (two finite numbers, each within +-1e7).
 * The messages are printf formats each format words its own way; not_xy and too_far take
 * (const char *path, int line, long point, long npts) with point numbered from `first`,
 * early_msg (path, line, rows read, npts); a format need not use the last arguments. */
typedef struct {
    int skip_blank;        /* blank lines between the rows are passed over (.pts) */
    const char *early_end; /* a line refused before the last row ("}" in .pts), or NULL */
    const char *early_msg; /* the message for it */
    const char *not_xy;    /* a row that is not two finite numbers */
    const char *too_far;   /* a coordinate beyond +-1e7 */
    long first;            /* the number of the first point in not_xy and too_far */
} EfPointRows;

/* Reads the npts rows that follow in r into a new array *xy (2 * npts doubles, x0 y0 x1 y1 ...;
 * the caller frees). Errors: EF_ERR_FORMAT naming path and line (the text ends first too:
 * "file ends after I of N points"), EF_ERR_NOMEM; *xy is then left as it was. */
int ef_point_rows_parse(EfLines *r, const char *path, long npts, const EfPointRows *f, double **xy);

#endif
