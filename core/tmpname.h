/* emofap core: the one way temporary names are built (atomic writes, image and figure writes,
 * video and export temporaries, paired commits), and the check of a write's target.
 *
 *     ef_temp_name(out, sizeof out, "dir/out.mp4", "partial", ".mp4")
 *         -> "dir/.out.mp4.partial-<pid>-<n>.mp4"
 *
 * The name is hidden (a leading '.'), in the target's own folder (so a rename is atomic), and
 * unique per process and call (<pid>-<n>, n from a process-wide counter). A base name too
 * long to fit NAME_MAX with the suffix is shortened (a temporary only needs to be unique), so a
 * target whose own name fits is never refused for its temporary's. `emofap info` lists hidden
 * files with ".tmp-", ".partial-" or ".export-" in their name as leftovers of killed runs, and
 * ef_remove_dead_partials() removes those of dead processes: give one of those tags. In
 * ef_base (adapters use it). */
#ifndef EF_CORE_TMPNAME_H
#define EF_CORE_TMPNAME_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* out = "<folder of path>/.<base of path>.<tag>-<pid>-<n><ext>" (ext may be "" or NULL, e.g.
 * "-XXXXXX" for mkstemp). Returns 0, or EF_ERR_RANGE when path names no file (ends in '/'), its
 * base is longer than NAME_MAX, or the result does not fit outsz / PATH_MAX (message names
 * path). */
int ef_temp_name(char *out, size_t outsz, const char *path, const char *tag, const char *ext);

/* 0 if path may be replaced by a regular file: it is absent or a regular file. A symbolic link
 * (never written through, never replaced), a folder, device, FIFO or socket: EF_ERR_USAGE
 * (exit 2) naming path and what it is. Every atomic write checks this first. */
int ef_check_writable_file(const char *path);

#ifdef __cplusplus
}
#endif
#endif
