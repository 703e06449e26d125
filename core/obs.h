/* emofap core: observation CSV, the trainer's input.
 * Header: frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61
 * One row per frame; E and A in [-1, 1]; FAPs in FAPU (may be fractional here). */
#ifndef EF_CORE_OBS_H
#define EF_CORE_OBS_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define EF_OBS_NFAP 12          /* the 12 FAPs of Table I */
#define EF_OBS_DIM 14           /* per frame: E, A, then the 12 FAPs */

/* The MPEG-4 FAP numbers of the 12 columns, in column order: 3,19,21,31,33,35,37,51,52,53,59,61. */
extern const int ef_obs_fap_ids[EF_OBS_NFAP];

typedef struct {
    int n;        /* frames */
    int *frame;   /* n frame numbers (as written in the file; 1-based by convention) */
    double *x;    /* n * EF_OBS_DIM, row-major: x[t*14+0]=E, x[t*14+1]=A, x[t*14+2+k]=FAP k */
} EfObs;

/* New observation table of n frames (frames numbered 1..n, values 0). Caller frees. */
EfObs *ef_obs_new(int n);
void ef_obs_free(EfObs *o);

/* Strict parse: exact header, 15 columns per row, finite numbers, increasing frame numbers,
 * E/A in [-1,1]. Errors name path:line. *out is caller-owned. */
int ef_obs_parse(const char *text, size_t len, const char *path, EfObs **out);
int ef_obs_read(const char *path, EfObs **out);
/* Atomic write; values printed with %.17g so they read back bit-identically. */
int ef_obs_write(const char *path, const EfObs *o);

#ifdef __cplusplus
}
#endif
#endif
