/* emofap annotator: what has been done on each sequence of a corpus (for the browser and
 * the agreement view). No GL. */
#ifndef EF_ANNOTATOR_BROWSE_H
#define EF_ANNOTATOR_BROWSE_H

#include "core/corpus.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EF_BROWSE_MAX_RATERS 16

typedef struct {
    int n_raters;
    char raters[EF_BROWSE_MAX_RATERS][64]; /* from seq/<id>/trace.<rater>.csv, sorted */
    int n_frames_on_disk;                   /* image files in frames/ */
    int n_landmarks;                        /* .pts files in landmarks/ */
    int has_faps;                           /* faps.fap exists */
    int has_obs;                            /* obs.csv exists */
    double fps;
} EfSeqStatus;

/* Fills *st for sequence id of c by looking at its folder. Returns 0 or an error. */
int ef_browse_seq_status(const EfCorpus *c, const char *id, EfSeqStatus *st);

/* 1 if the sequence matches the filter text: every space-separated word of filter occurs
 * (case-insensitively) in its id, emotion, split or one of its raters' names; an empty
 * filter matches everything. Words "traced" / "untraced" match sequences with / without
 * traces. */
int ef_browse_matches(const EfCorpusSeq *s, const EfSeqStatus *st, const char *filter);

#ifdef __cplusplus
}
#endif
#endif
