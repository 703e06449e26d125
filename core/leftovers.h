/* emofap core: the leftovers of interrupted runs in a corpus (txn staging and old folders,
 * import staging folders, atomic-write temporaries): listing them and removing them safely.
 * The commit protocol whose leftovers these are is core/txn.h. */
#ifndef EF_CORE_LEFTOVERS_H
#define EF_CORE_LEFTOVERS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Leftovers of interrupted runs in a corpus: txn staging/old folders, import staging folders
 * (seq/.import-* holding the import's marker: an interrupted import), in CORPUS, CORPUS/seq and
 * CORPUS/seq/<id>, and the temporaries of core/tmpname.h there. Never the staging of a run that
 * is still writing (its lock is held, its process runs). *paths: *count paths (free with
 * ef_free_names), sorted; *bytes (may be NULL): their total size. */
int ef_corpus_leftovers(const char *corpus, char ***paths, int *count, long long *bytes);

/* Removes those leftovers safely, under the corpus lock (CORPUS/.lock; EF_ERR_BUSY while a
 * writing run holds it): txn leftovers are recovered (ef_txn_recover_in); interrupted imports
 * are rolled back, or forward when corpus.tsv holds their rows (ef_import_recover: what the
 * import did not write is kept in CORPUS/backup/<id>-<date>/); temporaries of dead runs are
 * removed. *removed (may be NULL): leftovers removed; *kept: kept. */
int ef_corpus_clean_leftovers(const char *corpus, int *removed, int *kept);

#ifdef __cplusplus
}
#endif
#endif
