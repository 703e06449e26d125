/* emofap core: the proof of what emofap wrote in a folder, so that a command removes or
 * replaces only files it can prove it wrote and moves everything else to a dated backup.
 *
 * The proof is the manifest `.emofap-written` in the folder: one line per file the program
 * wrote there, with its size and modification time (nanoseconds) as it left it:
 *
 *     emofap-written 1
 *     4312 1767225600.123456789 frames/000001.png
 *
 * A file is "ours" when it is a regular file listed with the same size and time. A file the
 * user added, replaced or edited since (the annotator's hand corrections are written by another
 * atomic replace: a new time) is not, and neither is anything in a folder without a manifest
 * (written before manifests existed): those are kept or moved to a backup, never removed.
 * Times survive rename and `cp -a`; an edit that keeps size and nanosecond time is not seen.
 * The txn (core/txn.h) records the manifest of every folder it commits; import records one per
 * sequence. */
#ifndef EF_CORE_OWNED_H
#define EF_CORE_OWNED_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define EF_OWNED_MANIFEST ".emofap-written"

/* Writes dir/.emofap-written (atomically) listing every regular file under dir, recursively,
 * except the manifest itself. 0 or an error (EF_ERR_IO, EF_ERR_RANGE). */
int ef_owned_record(const char *dir);

typedef struct EfOwned EfOwned;

/* The manifest of dir (absent or unreadable: an empty set, nothing is provably ours). NULL only
 * out of memory. Free with ef_owned_free (accepts NULL). */
EfOwned *ef_owned_load(const char *dir);
void ef_owned_free(EfOwned *o);

/* 1 if the file at path (lstat: a regular file) is listed under rel (relative to the folder)
 * with the same size and modification time; also for the manifest itself (rel
 * ".emofap-written"). o may be NULL (then 0). */
int ef_owned_has(const EfOwned *o, const char *rel, const char *path);

/* A free dated backup name: out = "<base>-YYYYMMDD-HHMMSS" (local time), or with "-2", "-3" ...
 * when that exists. The folder is not created. 0 or EF_ERR_RANGE / EF_ERR_IO. */
int ef_backup_name(char *out, size_t outsz, const char *base);

/* Empties folder old and removes it: the files proven ours (its manifest) and lock files
 * (".lock") are removed,
 * everything else (recursively; links and other kinds as they are, never followed) is moved to
 * the same relative place under backup (created when the first entry goes there). *n_kept
 * (may be NULL) = entries moved. 0 or an error (then what was not yet moved is still in old). */
int ef_owned_dispose(const char *old, const char *backup, int *n_kept);

#ifdef __cplusplus
}
#endif
#endif
