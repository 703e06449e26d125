/* emofap core: the landmark correction sidecar NNNNNN.flags, written beside NNNNNN.pts by the
 * annotator's landmarks mode and read by the tracker (corrected frames are never
 * overwritten; adaptation) and fapgen (occluded points are not measured). Format
 * (docs/formats.md):
 *     emofap-flags 1
 *     corrected 21 22 48
 *     occluded 48 49
 * 0-based iBUG indices; unknown keys are ignored (later versions); a frame without a
 * .flags file has no corrected or occluded point. */
#ifndef EF_CORE_LMFLAGS_H
#define EF_CORE_LMFLAGS_H

#include <stddef.h>

#include "core/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Per-point bits of a flags[68] array. */
enum { EF_LM_CORRECTED = 1, EF_LM_OCCLUDED = 2 };

/* Parses sidecar text into flags[68] (zeroed first). EF_ERR_FORMAT naming path:line for a
 * missing magic line, an index outside 0..67 or an over-long line. */
int ef_lmflags_parse(const char *text, size_t len, const char *path, unsigned char flags[EF_SHAPE_N]);
/* Writes flags[68] to path atomically. */
int ef_lmflags_write(const char *path, const unsigned char flags[EF_SHAPE_N]);
/* Reads the sidecar beside a .pts file (NNNNNN.pts -> NNNNNN.flags) into flags[68]; no
 * sidecar = all zero and *present = 0 (present may be NULL). Returns 0 or the parse error. */
int ef_lmflags_read_for(const char *pts_path, unsigned char flags[EF_SHAPE_N], int *present);

#ifdef __cplusplus
}
#endif
#endif
