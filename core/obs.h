/* emofap core: observation CSV, the trainer's input.
 * Header: frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61
 * One row per frame; E and A in [-1, 1]; FAPs in FAPU (may be fractional here).
 * An optional 16th column "emotion" (header ...,fap61,emotion) names, per frame, the model
 * that drove it or "neutral" ([A-Za-z0-9_.-]{1,31}): `emofap synth --obs` writes it for the
 * segments of a curve that crosses emotions; readers that do not need it ignore it. */
#ifndef EF_CORE_OBS_H
#define EF_CORE_OBS_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

#define EF_OBS_NFAP 12          /* the 12 FAPs of Table I */
#define EF_OBS_DIM 14           /* per frame: E, A, then the 12 FAPs */

/* The MPEG-4 FAP numbers of the 12 columns, in column order: 3,19,21,31,33,35,37,51,52,53,59,61. */
extern const int ef_obs_fap_ids[EF_OBS_NFAP];

#define EF_OBS_LABEL 32          /* bytes of one emotion label, NUL included */

typedef struct {
    int n;        /* frames */
    int *frame;   /* n frame numbers (as written in the file; 1-based by convention) */
    double *x;    /* n * EF_OBS_DIM, row-major: x[t*14+0]=E, x[t*14+1]=A, x[t*14+2+k]=FAP k */
    char *label;  /* NULL (no emotion column), or n * EF_OBS_LABEL: frame t's label at
                     label + t * EF_OBS_LABEL, NUL-terminated (owned; ef_obs_set_labels) */
} EfObs;

/* New observation table of n frames (frames numbered 1..n, values 0). Caller frees. */
EfObs *ef_obs_new(int n);
void ef_obs_free(EfObs *o);

/* Gives o an emotion column (all labels "neutral"). 0 or EF_ERR_NOMEM. */
int ef_obs_set_labels(EfObs *o);
/* The stretches of equal label of o's emotion column, in order: run r is frames first[r]..last[r]
 * (0-based, inclusive; first and last caller-owned, o->n entries each). Without an emotion
 * column the whole table is one run. Returns the number of runs (0 for no frames). */
int ef_obs_label_runs(const EfObs *o, int *first, int *last);
/* 1 if s is a valid label ([A-Za-z0-9_.-]{1,31}). */
int ef_obs_valid_label(const char *s);

/* Strict parse: exact header (with or without the emotion column), 15 (16) columns per row,
 * finite numbers, increasing frame numbers, E/A in [-1,1], valid labels. Errors name
 * path:line. *out is caller-owned. */
int ef_obs_parse(const char *text, size_t len, const char *path, EfObs **out);
int ef_obs_read(const char *path, EfObs **out);
/* Atomic write; values printed with %.17g so they read back bit-identically; the emotion
 * column when o->label is set. EF_ERR_RANGE (naming path, row and column) for a value out of
 * range, frame numbers that do not increase or a bad label. */
int ef_obs_write(const char *path, const EfObs *o);
/* The checks of ef_obs_write, and its text to fp (for a caller that commits the file later,
 * core/fsutil.h ef_atomic_open). ef_obs_print returns 0 or EF_ERR_IO. */
int ef_obs_check(const char *path, const EfObs *o);
int ef_obs_print(FILE *fp, const EfObs *o);

#ifdef __cplusplus
}
#endif
#endif
