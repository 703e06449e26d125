/* emofap core: a .fap and its observation CSV written as one result (fapgen's seq/<id>/faps.fap
 * + obs.csv, synth's -o F.fap + --obs O.csv), and the check readers make.
 *
 * The observation CSV has no room for a comment, so the .fap carries the pair record as its
 * last line, a comment (docs/formats.md):
 *
 *     # emofap-pair obs.csv 9f86d081884c7d65          FNV-1a 64 of obs.csv's bytes
 *     # emofap-pair obs.csv none                      written without observations
 *     # emofap-pair obs.csv 9f86... obs.fusion 0a1b...  fapgen: the fusion record too
 *
 * Writing: both files are staged as temporaries beside their targets (core/tmpname.h) and
 * synced; the CSV is renamed in, then the .fap. A failure at any step leaves both earlier files
 * (the old CSV is kept under a hidden link until the .fap is in). A kill between the two
 * renames leaves a new CSV beside the old .fap, whose record then names other bytes: readers
 * see it (ef_fapobs_check) instead of training on a mixed pair. Without observations, an
 * earlier CSV that the old .fap's record proves to be its partner is removed (stale output);
 * any other CSV at that path is not ours: it is moved to <csv>.backup-<date> (the warning says
 * where), never deleted. */
#ifndef EF_CORE_FAPOBS_H
#define EF_CORE_FAPOBS_H

#include "core/corpus.h"
#include "core/fap.h"
#include "core/obs.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Writes fs to fap_path and ob to obs_path as one result (above). ob may be NULL (no
 * observations). *stale (may be NULL): 1 if an earlier obs_path was removed or moved away.
 * 0 or an error (EF_ERR_USAGE for a target that is a link or not a regular file). */
int ef_fapobs_write(const char *fap_path, const EfFapSeq *fs, const char *obs_path, const EfObs *ob, int *stale);

/* ef_fapobs_write with a third file, a record of how the observations were made (fapgen's
 * seq/<id>/obs.fusion, rec_len bytes at rec): staged and renamed in before the CSV, its hash
 * in the pair record too (`# emofap-pair obs.csv HEX obs.fusion HEX`), so a kill between any
 * two renames is seen by ef_fapobs_check. Without observations (ob NULL) rec is not written
 * and an earlier rec_path is retired like the CSV (removed when the old record proves it, else
 * backed up). rec_path may be NULL (= ef_fapobs_write). */
int ef_fapobs_write_rec(const char *fap_path, const EfFapSeq *fs, const char *obs_path, const EfObs *ob,
                        const char *rec_path, const char *rec, size_t rec_len, int *stale);

/* 0 if the CSV at obs_path may be read as the partner of the .fap at fap_path: the .fap is
 * absent, carries no pair record (older files, other programs), or its record names another
 * file or obs_path's exact bytes. EF_ERR_FORMAT (exit 2) naming both files when the record
 * names other bytes or says "none" (an interrupted run, or one file replaced by hand); when the
 * record also names a companion (obs.fusion), that file beside the .fap must have its bytes. */
int ef_fapobs_check(const char *fap_path, const char *obs_path);

/* ef_fapobs_check on seq/<id>/faps.fap and seq/<id>/obs.csv of corpus c (the readers of a
 * corpus's observations call it: train, score, eval). */
int ef_corpus_obs_check(const EfCorpus *c, const char *id);

#ifdef __cplusplus
}
#endif
#endif
