/* emofap fapgen: the corpus driver (I/O): seq/<id>/landmarks/NNNNNN.pts -> faps.fap + obs.csv,
 * and the collection of training rows for the FAP -> landmark map. */
#ifndef EF_FAPGEN_FAPGEN_CORPUS_H
#define EF_FAPGEN_FAPGEN_CORPUS_H

#include "core/corpus.h"
#include "core/shape.h"
#include "fapgen/fapgen.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const char *rater;      /* trace.<rater>.csv to join; NULL = average every rater found */
    int neutral_frame;      /* 1-based frame number of the neutral frame; 0 = the first */
    EfFapgenAlign align;    /* head-motion model (default similarity) */
    EfFapgenFilter filter;  /* temporal filter (default none) */
} EfFapgenOptions;

/* Defaults: all raters averaged, first frame neutral, similarity, no filter. */
void ef_fapgen_options_default(EfFapgenOptions *o);

/* Reads every NNNNNN.pts of a landmarks folder (sorted). *shapes and *frames (1-based
 * numbers from the file names) are malloc'd arrays of *n entries, caller frees. Returns 0,
 * EF_ERR_NOTFOUND if the folder is absent or holds no .pts, EF_ERR_FORMAT for a bad name or
 * file (message names it). */
int ef_fapgen_load_landmarks(const char *dir, EfShape **shapes, int **frames, int *n);

/* FAP tracks of a whole sequence: values (n x EF_FAP_COUNT, row-major, fractional FAPU)
 * relative to shapes[neutral_index], head motion removed with `align`, then filtered.
 * values is caller-allocated. Returns 0 or an error (degenerate neutral face, ...). */
int ef_fapgen_sequence(const EfShape *shapes, int n, int neutral_index, EfFapgenAlign align, EfFapgenFilter filter,
                       double *values);

/* What ef_fapgen_corpus_seq did. */
typedef struct {
    int n_frames;         /* landmark frames used */
    int wrote_fap;        /* 1 if faps.fap was written */
    int wrote_obs;        /* 1 if obs.csv was written */
    int n_raters;         /* traces joined (averaged) */
    char note[512];       /* why something was skipped ("" if nothing) */
} EfFapgenSeqResult;

/* Processes one sequence: writes seq/<id>/faps.fap and, when a trace exists, seq/<id>/obs.csv.
 * Returns 0 (see res for what was written, or skipped: no landmarks gives wrote_fap = 0 and a
 * note; no trace gives wrote_obs = 0 and a note), or an error for bad input files. */
int ef_fapgen_corpus_seq(const EfCorpus *c, const char *id, const EfFapgenOptions *o, EfFapgenSeqResult *res);

/* Training rows for the FAP -> landmark map from every sequence of the corpus that has
 * landmarks (sequences without are skipped; *n_skipped counts them): per non-neutral frame,
 * the 12 FAPs (row of *fap12, n x 12) and the canonical displacements (row of *disp, n x 136).
 * Arrays are malloc'd, caller frees. Returns 0 or an error. */
int ef_fapgen_corpus_map_rows(const EfCorpus *c, const EfFapgenOptions *o, double **fap12, double **disp, int *n,
                              int *n_seqs, int *n_skipped);

#ifdef __cplusplus
}
#endif
#endif
