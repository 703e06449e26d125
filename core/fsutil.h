/* emofap core: file-system helpers — atomic writes, directories, paths, whole-file reads.
 *
 * Atomic write: ef_atomic_open() creates a temporary file beside the target (same folder, so
 * rename is atomic); write to the FILE*; ef_atomic_commit() flushes, fsyncs, closes and
 * renames it over the target (and fsyncs the folder); ef_atomic_abort() closes and removes it.
 * A crash at any point leaves either the old file or the new one, never half of one. */
#ifndef EF_CORE_FSUTIL_H
#define EF_CORE_FSUTIL_H

#include <stddef.h>
#include <stdio.h>

#include "core/tmpname.h" /* ef_check_writable_file */

#ifdef __cplusplus
extern "C" {
#endif

typedef struct EfAtomicFile EfAtomicFile;

/* Opens a temporary file for path. Returns NULL on failure (EF_ERR_IO; EF_ERR_USAGE when path
 * is a link or not a regular file, see ef_check_writable_file). Free with commit or abort. */
EfAtomicFile *ef_atomic_open(const char *path);
/* The stream to write to (owned by the EfAtomicFile). */
FILE *ef_atomic_stream(EfAtomicFile *f);
/* Finishes the write; returns 0 or EF_ERR_IO (then nothing replaced the target). Frees f. */
int ef_atomic_commit(EfAtomicFile *f);
/* Discards the write and frees f. Accepts NULL. */
void ef_atomic_abort(EfAtomicFile *f);

/* Writes len bytes to path atomically. */
int ef_write_file_atomic(const char *path, const void *data, size_t len);

/* Staging folders (core/txn.h): nothing reads a txn's staging folder, and its commit fsyncs
 * every file in it before the swap (an abort or a kill removes it whole), so an atomic write
 * of a NEW file inside one needs neither a temporary name nor its own fsyncs: ef_atomic_open
 * then creates the file itself (O_EXCL), ef_atomic_commit checks the flush and close only and
 * ef_atomic_abort removes it. A target that exists, or a path that climbs out ("..") or names
 * the folder otherwise than as registered, takes the ordinary temporary + fsync + rename.
 * core/txn.c registers each staging folder from its creation to its commit or abort
 * (thread-safe; a folder it could not register just takes the ordinary path). */
void ef_fs_staging_add(const char *dir);
void ef_fs_staging_remove(const char *dir);
/* 1 when path lies inside a registered staging folder (the rules above). */
int ef_fs_in_staging(const char *path);

/* Reads a whole file into a NUL-terminated buffer (*len excludes the NUL; len may be NULL).
 * Refuses files over max_bytes (EF_ERR_FORMAT). Returns NULL and sets the error on failure.
 * Caller frees. */
char *ef_read_file(const char *path, size_t max_bytes, size_t *len);

/* A parser of the parse/read pattern: parse(text, len, path, out) as ef_<format>_parse. */
typedef int (*EfParseFn)(const char *text, size_t len, const char *path, void *out);
/* The read half of every format's parse/read pair: reads path (ef_read_file, at most
 * max_bytes), hands the text to parse and frees it. Returns parse's result, or the read error
 * (EF_ERR_NOTFOUND / EF_ERR_IO / EF_ERR_FORMAT for an oversized file) without calling parse. */
int ef_read_parsed(const char *path, size_t max_bytes, EfParseFn parse, void *out);
/* A format's read function, defined in one line from its parser (the read half of the
 * parse/read pair, through ef_read_parsed):
 *   EF_PARSED_READ(ef_ck_landmarks_read, ef_ck_landmarks_parse, EfShape, CK_MAX_BYTES)
 * defines int ef_ck_landmarks_read(const char *path, EfShape *out), for a parser
 * int ef_ck_landmarks_parse(const char *text, size_t len, const char *path, EfShape *out);
 * EF_PARSED_READ_NEW(ef_fap_read, ef_fap_parse, EfFapSeq, FAP_MAX_BYTES) defines
 * int ef_fap_read(const char *path, EfFapSeq **out) for a parser that hands over a new object,
 * and sets *out = NULL first (a file that cannot be read leaves no stale pointer). */
#define EF_PARSED_READ(read, parse, Type, max_bytes)                                              \
    EF_PARSED_READ_CB_(read, parse, Type *)                                                       \
    int read(const char *path, Type *out) { return ef_read_parsed(path, max_bytes, read##_parse_cb, out); }
#define EF_PARSED_READ_NEW(read, parse, Type, max_bytes)                                          \
    EF_PARSED_READ_CB_(read, parse, Type **)                                                      \
    int read(const char *path, Type **out)                                                        \
    {                                                                                             \
        *out = NULL;                                                                              \
        return ef_read_parsed(path, max_bytes, read##_parse_cb, out);                             \
    }
/* (the EfParseFn that hands ef_read_parsed's void *out to the typed parser) */
#define EF_PARSED_READ_CB_(read, parse, OutType)                                                  \
    static int read##_parse_cb(const char *text, size_t len, const char *path, void *out)         \
    {                                                                                             \
        return parse(text, len, path, (OutType)out);                                              \
    }

/* mkdir -p. Returns 0 or EF_ERR_IO. */
int ef_mkdirs(const char *path);
/* mkdir -p of root/rel (root must exist) that never goes through a link: a component of rel
 * that is a symbolic link or not a folder is EF_ERR_USAGE naming it (root itself may be one). */
int ef_mkdirs_below(const char *root, const char *rel);
/* What is at path, without following a link: 0 absent, 'd' folder, 'f' regular file, 'o'
 * anything else (a symbolic link, device, FIFO, socket). */
int ef_path_kind(const char *path);
/* 1 if path is an existing directory / regular file (links followed), else 0. */
int ef_is_dir(const char *path);
int ef_is_file(const char *path);

/* Joins a and b with one '/' into out (size outsz); EF_ERR_RANGE if it does not fit. */
int ef_path_join(char *out, size_t outsz, const char *a, const char *b);

/* 1 if name ends with suffix, ignoring ASCII case (".MP4" ends with ".mp4"). */
int ef_name_has_suffix(const char *name, const char *suffix);

/* Lists the regular-file names (not paths) in dir that end with suffix (case-insensitive;
 * NULL or "" for all), sorted by strcmp. *names is an array of *count strings; free with
 * ef_free_names(). Returns 0 or an error. */
int ef_list_dir(const char *dir, const char *suffix, char ***names, int *count);
/* Same for subdirectory names. */
int ef_list_subdirs(const char *dir, char ***names, int *count);
/* Every entry of dir but . and .. (hidden names too, any kind; links are not followed),
 * sorted: for code that changes the folder while it walks it. */
int ef_list_entries(const char *dir, char ***names, int *count);
void ef_free_names(char **names, int count);
/* qsort comparator of an array of names (char * or const char *), in strcmp's byte order:
 * ef_list_dir's order. */
int ef_names_cmp(const void *a, const void *b);

/* Removes the regular files of dir named prefix + PID + anything whose process PID no longer
 * runs (the temporaries of killed runs, e.g. ".out.mp4.partial-123.mp4"), each logged;
 * files of live processes are kept. Returns how many were removed (0 when dir is missing). */
int ef_remove_dead_partials(const char *dir, const char *prefix);

/* Removes a directory tree (used to undo a failed command's partial output). */
int ef_remove_tree(const char *path);

#ifdef __cplusplus
}
#endif
#endif
