/* Internal to tracker/ (not a public header): the model layout shared by its .c files. */
#ifndef EF_TRACKER_ASM_INTERNAL_H
#define EF_TRACKER_ASM_INTERNAL_H

#include "adapters/cv.h"
#include "tracker/tracker.h"

#define EF_ASM_D (2 * EF_SHAPE_N)
#define EF_ASM_MAX_LEVELS 4
#define EF_ASM_MAX_PLEN 15
#define EF_ASM_MANP 27  /* the manual profiles' points: the jaw 0-16 and the brows 17-26 */
/* Profiles are sampled with step 2^level * rms_radius(shape) / EF_ASM_REF_RMS image pixels. */
#define EF_ASM_REF_RMS 56.0
/* A gradient profile is divided by (its mean |g| + eps) (ef_profile_normalise), eps in gray
 * levels per sample: the trainer's (EfTrackerTrainParams.profile_eps, default
 * EF_ASM_PROFILE_EPS), written to the model file's profile_eps line; files without the line were
 * trained with EF_ASM_PROFILE_EPS_V1 (docs/tracker.md, "Model file" and "Dark faces"). */
#define EF_ASM_PROFILE_EPS 2.0
#define EF_ASM_PROFILE_EPS_V1 2.0
/* calibration features: 1, d2, cost, validator, 5 region costs, mouth and eye sub-model d2, the
 * non-rigid motion (EfFitInfo.motion), the jaw's edge deficit (EfFitInfo.jaw_edge); models from
 * before the sub-model terms have the first EF_ASM_CAL_D_V1, from before the motion term
 * EF_ASM_CAL_D_V2, from before the jaw edge EF_ASM_CAL_D_V3 (read with 0 for the rest: such a
 * model's quality is exactly what it was).
 * ef_tracker_calibrate keeps the eye term's weight at 0 (EF_ASM_CAL_UNUSED; docs/tracker.md) */
#define EF_ASM_CAL_D 13
#define EF_ASM_CAL_D_V1 9
#define EF_ASM_CAL_D_V2 11
#define EF_ASM_CAL_D_V3 12
#define EF_ASM_CAL_UNUSED 10
#define EF_ASM_FRONT_MAXT 32 /* modes of the frontal shape model */
#define EF_ASM_VAL_D 324 /* validator features (EF_VAL_D in validator_internal.h) */

/* Part sub-models (tracker/refine_internal.h): per part a PCA of its points in the face frame and a
 * cascade of linear regressions from HOG features of the part to mode updates. Parts 0-2 are
 * the mouth and the eyes (one HOG patch each), part 3 the jaw (a small HOG patch per point);
 * models with only the first EF_RF_PARTS_V1 (before the jaw) still read. */
#define EF_RF_PARTS 4
#define EF_RF_PARTS_V1 3
#define EF_RF_MAXD 612 /* features per part (the jaw: 17 points x 36) */
#define EF_RF_STAGES 2
#define EF_RF_MAXP 20 /* points per part (the mouth) */
#define EF_RF_MAXT 10 /* modes per part */
typedef struct {
    int t;                                 /* modes */
    double mean[2 * EF_RF_MAXP];           /* part shape in the face frame */
    double phi[2 * EF_RF_MAXP * EF_RF_MAXT]; /* row k, column j at [k * EF_RF_MAXT + j] */
    double lambda[EF_RF_MAXT];
    double w[EF_RF_STAGES][(EF_RF_MAXD + 1) * EF_RF_MAXT]; /* feature row i, mode j at [i * EF_RF_MAXT + j]; last row bias */
} EfRfPart;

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
    double profile_eps;    /* ef_profile_normalise's eps: EF_ASM_PROFILE_EPS, or _V1 for older files */
    double cost_ref;       /* median training profile cost (finest level) */
    double cost_fail;      /* fit failure above this cost */
    double d2_fail;        /* fit failure above this shape implausibility */
    EfFitMode mode;
    EfCvCascade *cascade;  /* lazily loaded */
    double box_hog[3];     /* the same regression for dlib HOG boxes (have_box_hog) */
    int have_box_hog;
    /* fit validator (have_val): predicted NME = vw . HOG(patch under the shape) + vw[D] */
    int have_val;
    double vref[EF_ASM_D]; /* reference shape of the patch frame */
    double vregion[3];     /* patch square in that frame: x0 y0 side */
    double vw[EF_ASM_VAL_D + 1];
    double val_fail;       /* training-set threshold between good (< 0.05) and bad (> 0.15) patches */
    double val_det;        /* a detection whose patch scores above this is not a face */
    /* quality calibration (have_cal): predicted NME = cal . ef_asm_calib_features */
    int have_cal;
    double cal[EF_ASM_CAL_D];
    /* mouth / eye refinement after the global fit (have_rf; use_rf = 0 switches it off) */
    int have_rf, no_rf;
    int rf_parts;          /* parts in the model: EF_RF_PARTS_V1 (no jaw) or EF_RF_PARTS */
    int robust;            /* robust (M-estimator) point weights in the fit (ef_tracker_set_robust) */
    double rf_jaw_global;  /* 0..1: the share of the global fit's jaw in the output jaw when the jaw
                            * sub-model runs (0 = the sub-model's; an adapted model, adapt.c) */
    double rf_ref[EF_ASM_D]; /* the face frame's reference shape (fitted on points 0-35) */
    EfRfPart rf[EF_RF_PARTS];
    /* frontal shape model (have_front): the PCA of the annotated shapes without the turned
     * copies; a fit whose yaw proxy (ef_asm_yaw_proxy) is under front_yaw is searched again with
     * it at the front_levels finest levels (fit.c, the frontal polish) */
    int have_front, no_front, front_t, front_levels; /* no_front: ef_tracker_set_polish(t, 0) */
    double front_yaw, front_resid;
    double front_mean[EF_ASM_D];
    double front_phi[EF_ASM_D * EF_ASM_FRONT_MAXT]; /* EF_ASM_D x front_t */
    double front_lambda[EF_ASM_FRONT_MAXT];
    /* detector: dlib HOG (when built and have_box_hog) unless a cascade was chosen */
    int use_cascade;
    void *hog;             /* EfDlibHog, lazily created */
    int no_multistart;     /* ef_tracker_set_multistart(t, 0): one start per detector box (detect.c) */
    int no_brow_pass;      /* ef_tracker_set_brow_pass(t, 0): the picked fit's brows (detect.c) */
    int no_profile_step;   /* ef_tracker_set_profile_step(t, 0): the picked fit's refined points (detect.c) */
    int no_jaw_prior;      /* ef_tracker_set_jaw_prior(t, 0): the profile step without the jaw prior (detect.c) */
    int no_roll_starts;    /* ef_tracker_set_roll_starts(t, 0): no rolled starts for a doubtful box fit (detect.c) */
    /* the manual profiles (have_manual; detect.c: the brow pass's brows, fit.c with
     * EF_ASM_BROW_PROFILES, and the profile step's jaw): the statistics of points 0-26 (jaw,
     * brows) over the hand-annotated training images only (EF_TRAIN_MANUAL), level l, point i at
     * [(l * EF_ASM_MANP + i) * plen]; no_manual: ef_tracker_set_manual_profiles(t, 0) */
    int have_manual, no_manual;
    double man_pmean[EF_ASM_MAX_LEVELS * EF_ASM_MANP * EF_ASM_MAX_PLEN];
    double man_picov[EF_ASM_MAX_LEVELS * EF_ASM_MANP * EF_ASM_MAX_PLEN * EF_ASM_MAX_PLEN];
};

static inline int ef_asm_plen(const EfTracker *t) { return 2 * t->half + 1; }

/* The .fit confidence of a point whose profile match cost (Mahalanobis / length) is point_cost:
 * 1 / (1 + (point_cost / (3 cost_ref))^2), a Cauchy-type weight on the training cost scale
 * (0.9 at a typical training cost, 0.5 at 3x). The fit's robust weights use the same form with
 * the fit's own median cost as the scale (fit.c, robust_weights). */
double ef_asm_robust_weight(const EfTracker *t, double point_cost);

/* The calibration features of a fit (EF_ASM_CAL_D values into f). */
void ef_asm_calib_features(const EfTracker *t, const EfFitInfo *fi, double *f);
/* Sets fi->nme_hat from the calibration (when the model has one) and fi->quality from
 * fi->nme_hat (when the model has a validator or a calibration). */
void ef_asm_set_quality(const EfTracker *t, EfFitInfo *fi);

/* The head-turn measure of a shape: the nose tip's (30) offset from the outer eye corners'
 * midpoint along the eye line, over the eye distance; the 3-D mean face turned by 5 / 10 / 13 /
 * 20 degrees gives 0.043 / 0.088 / 0.115 / 0.181 (scripts/yaw_shapes.py's geometry). */
double ef_asm_yaw_proxy(const double *xy);

/* Shapes as interleaved x y arrays (EF_ASM_D values) and back. */
static inline void ef_asm_shape_to_xy(const EfShape *s, double *xy)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        xy[2 * i] = s->x[i];
        xy[2 * i + 1] = s->y[i];
    }
}

static inline void ef_asm_xy_to_shape(const double *xy, EfShape *s)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s->x[i] = xy[2 * i];
        s->y[i] = xy[2 * i + 1];
    }
}

/* Allocates phi/lambda/pmean/picov for the sizes already set in t. */
int ef_asm_alloc(EfTracker *t);

#endif
