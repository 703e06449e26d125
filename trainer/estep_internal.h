/* Internal to trainer/: the E-step's work buffers and the diagonal kernel's model layout,
 * shared by estep.c and the kernel (estep_diag.h, compiled once per instruction set by
 * estep_diag_v4.c, estep_diag_v3.c and estep_diag_base.c). Not a public header. */
#ifndef EF_TRAINER_ESTEP_INTERNAL_H
#define EF_TRAINER_ESTEP_INTERNAL_H

#include <stddef.h>

#include "trainer/ssdbn_internal.h"

#define EF_SSDBN_PRUNE 1e-12 /* mixture posteriors below this add nothing to the statistics */
/* sequences up to this many frames keep their responsibilities between the forward pass and
 * the accumulation; longer ones compute them again (the work then stays at 14 doubles a frame) */
#define EF_ESTEP_KEEP_MAX 4096
/* the general path takes a sequence longer than this in blocks of ceil(sqrt(T)) frames (its
 * work then ~2 sqrt(T) frames of buffers, not T: estep.c, seq_general_blocked) */
#define EF_ESTEP_BLOCK_MIN 16384
#define EF_ESTEP_CUT_ERR 1e-304 /* the scaled pass's bound of a cut emission, exp(-700) */
#define EF_ESTEP_PAD (-1e300)   /* the constant of a padding lane of the kernel's layout */

typedef struct {
    double *p; /* 64-byte aligned */
    size_t cap;
} EfEstepBuf;

/* The work of one thread. */
typedef struct {
    EfEstepBuf ll, sll[2], alpha, beta, cn; /* general path */
    EfEstepBuf ck;                          /* its checkpoints (blocked: estep.c) */
    EfEstepBuf resp[2], gam;                /* both */
    EfEstepBuf E, off, fbw;                 /* diagonal path */
    double *tocc[2], *tsx[2], *tsxx[2];     /* the diagonal path's sums in its layout (D x lanes) */
    int used;                               /* they hold something */
} EfEstepWork;

/* The model as the diagonal kernel reads it. Two frames at a time in 8 lanes (0-3 frame t,
 * 4-7 frame t + 1); within a half, vector v = j * nb + b holds mixture j of states 4b..4b+3
 * (nb = ceil(S / 4)); padding lanes have the constant EF_ESTEP_PAD and 0 means. */
typedef struct {
    int S, nb, M[2], D[2], nv[2], unit; /* nv = M nb vectors per stream; unit: stream weights 1 */
    double w[2], cut_err;
    double *mu[2], *iv[2], *cst[2]; /* D x nv x 8 means and 1/sd, nv x 8 log weight + normaliser */
} EfDiag;

/* Buffers for a T-frame sequence on the general path (general) or the diagonal one. */
int ef_estep_reserve(EfEstepWork *w, const EfSsdbn *m, int T, int general);
/* The double index of (state s, mixture j) in half 0 of a stream's vectors (half 1: + 4). */
size_t ef_estep_lane(int nb, int s, int j);
/* Doubles of one stream's nv vectors of 8. */
size_t ef_estep_stream_doubles(const EfSsdbn *m, int k);

/* E-step of one sequence on the diagonal path (dm built from m), one build per instruction set
 * (AVX-512, AVX2 + FMA, the base x86-64 or another architecture). Returns 0, 1 (nothing added:
 * run the general path) or an error. */
int ef_estep_diag_v4(const EfSsdbn *m, const EfDiag *dm, const EfSsdbnSeq *q, EfEstepWork *w, EfSsdbnAcc *a);
int ef_estep_diag_v3(const EfSsdbn *m, const EfDiag *dm, const EfSsdbnSeq *q, EfEstepWork *w, EfSsdbnAcc *a);
int ef_estep_diag_base(const EfSsdbn *m, const EfDiag *dm, const EfSsdbnSeq *q, EfEstepWork *w, EfSsdbnAcc *a);
/* The 4-state chain's forward-backward of each build (ef_estep_fb4 picks one). */
int ef_estep_diag_v4_fb4(const EfSsdbn *m, const double *E, double offs, double cut_err, int T, double *gamma,
                         double *stay, double *logp, double *work);
int ef_estep_diag_v3_fb4(const EfSsdbn *m, const double *E, double offs, double cut_err, int T, double *gamma,
                         double *stay, double *logp, double *work);
int ef_estep_diag_base_fb4(const EfSsdbn *m, const double *E, double offs, double cut_err, int T, double *gamma,
                           double *stay, double *logp, double *work);

/* For tests and benchmarks: 0 picks the build for this CPU; 1 base, 2 AVX2 + FMA, 3 AVX-512
 * (only if ef_estep_isa_available says the CPU has it). Not thread-safe to change while an
 * E-step runs. */
extern int ef_estep_isa;

int ef_estep_isa_available(int isa);

/* For tests: the general path's block length (> 0: every sequence in blocks of that many
 * frames; -1: never in blocks; 0, the default: sequences over EF_ESTEP_BLOCK_MIN frames in
 * blocks of ceil(sqrt(T))). Not thread-safe to change while an E-step runs. */
extern int ef_estep_block_len;

#endif
