/* emofap core: iBUG .pts landmark files ("version: 1", "n_points: N", "{", N lines "x y", "}"). */
#ifndef EF_CORE_PTS_H
#define EF_CORE_PTS_H

#include <stddef.h>

#include "core/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Parses .pts text (len bytes, need not be NUL-terminated) with any number of points
 * (1..100000). On success *xy is a malloc'd array of 2*n doubles (x0 y0 x1 y1 ...), caller
 * frees. Errors (EF_ERR_FORMAT) name path and line. */
int ef_pts_parse(const char *text, size_t len, const char *path, double **xy, int *n);

/* Reads a 68-point .pts file into s. Files with another point count are rejected naming it. */
int ef_pts_read(const char *path, EfShape *s);

/* Writes s as a 68-point .pts file, atomically; coordinates with 3 decimals. */
int ef_pts_write(const char *path, const EfShape *s);

/* Same for any point count (xy as in ef_pts_parse). */
int ef_pts_write_xy(const char *path, const double *xy, int n);

/* ---- the correction sidecar NNNNNN.flags beside a .pts (docs/formats.md):
 *   emofap-flags 1
 *   corrected 21 22 39     (0-based iBUG indices moved by hand; may be empty)
 *   occluded 48 49
 * written by the annotator's landmarks mode, read by it and by the tracker's adaptation. */
enum { EF_PTS_CORRECTED = 1, EF_PTS_OCCLUDED = 2 };
/* Parses sidecar text into flags (68 bytes of EF_PTS_* bits). Unknown keys are ignored; a
 * missing magic line or an index outside 0..67 is EF_ERR_FORMAT naming path:line. */
int ef_pts_flags_parse(const char *text, size_t len, const char *path, unsigned char flags[EF_SHAPE_N]);
/* Writes flags as a sidecar, atomically. */
int ef_pts_flags_write(const char *path, const unsigned char flags[EF_SHAPE_N]);
/* Reads a sidecar; an absent file reads as all 0 (returns 0). Returns 0 or the parse error. */
int ef_pts_flags_read(const char *path, unsigned char flags[EF_SHAPE_N]);
/* 1 if any point is marked corrected. */
int ef_pts_flags_any_corrected(const unsigned char flags[EF_SHAPE_N]);

#ifdef __cplusplus
}
#endif
#endif
