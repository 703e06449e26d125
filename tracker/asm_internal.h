/* emofap tracker: model layout shared by the tracker's .c files (not a public header). */
#ifndef EF_TRACKER_ASM_INTERNAL_H
#define EF_TRACKER_ASM_INTERNAL_H

#include "adapters/cv.h"
#include "tracker/tracker.h"

#define EF_ASM_D (2 * EF_SHAPE_N)
#define EF_ASM_MAX_LEVELS 4
#define EF_ASM_MAX_PLEN 15
/* Profiles are sampled with step 2^level * rms_radius(shape) / EF_ASM_REF_RMS image pixels. */
#define EF_ASM_REF_RMS 56.0

struct EfTracker {
    int n_levels;          /* resolution levels (0 = finest) */
    int half;              /* profile half length k: 2k+1 gradient values */
    int search;            /* search range +-m samples */
    double ref_size;       /* outer eye-corner distance of the mean (model frame) */
    double mean[EF_ASM_D]; /* mean shape, model frame */
    int t;                 /* modes */
    double *phi;           /* EF_ASM_D x t */
    double *lambda;        /* t */
    double resid_var;      /* mean discarded eigenvalue */
    double *pmean;         /* n_levels x 68 x plen */
    double *picov;         /* n_levels x 68 x plen x plen: inverse covariance */
    double box[3];         /* rms = box[0]*w; cx = x + box[1]*w; cy = y + box[2]*h */
    double cost_ref;       /* median training profile cost (finest level) */
    double cost_fail;      /* fit failure above this cost */
    double d2_fail;        /* fit failure above this shape implausibility */
    EfFitMode mode;
    EfCvCascade *cascade;  /* lazily loaded */
};

static inline int ef_asm_plen(const EfTracker *t) { return 2 * t->half + 1; }

/* Allocates phi/lambda/pmean/picov for the sizes already set in t. */
int ef_asm_alloc(EfTracker *t);

#endif
