/* Internal to tracker/ (not a public header).
 * emofap tracker: part sub-models — a local post-fit refinement of the mouth
 * (points 48-67) and of each eye (36-41, 42-47), which the global shape model and its 1-D
 * profiles cannot open or close, and of the jaw (0-16), which the profiles place worst.
 *
 * The face frame is the similarity from a reference shape to the global fit's points 0-35
 * (jaw, brows, nose), computed once before any part moves. In that frame each part has its own
 * PCA over the training shapes (open and closed mouths, open and closed eyes, jaws) and a
 * cascade of EF_RF_STAGES linear regressions (the supervised descent method, Xiong & De la
 * Torre 2013): b += W_s^T [HOG(part); 1], with the HOG kernel of the validator (ef_val_hog) on
 * a square patch centred on the part (mouth, eyes) or on a small patch around each point (jaw).
 * Training crops are the training images resampled in the face frame (EF_RF_CROP^2 samples,
 * one model unit apart), so that the cascade can be trained after the global model, from the
 * stored crops only. */
#ifndef EF_TRACKER_REFINE_INTERNAL_H
#define EF_TRACKER_REFINE_INTERNAL_H

#include <stdint.h>

#include "tracker/asm_internal.h"
#include "tracker/profile_internal.h"
#include "tracker/shapemodel_internal.h"

#define EF_RF_CROP 200     /* crop side, model units (= samples) */
#define EF_RF_CROP_X0 -100 /* crop origin in the face frame */
#define EF_RF_CROP_Y0 -90

/* First point and point count of part p (0 mouth, 1 image-left eye, 2 image-right eye). */
void ef_rf_part_range(int p, int *first, int *n);

/* Feature dimension of part p's patch HOG. */
int ef_rf_part_dim(int p);

/* The face frame of shape xy (136 values): similarity from ref to xy over points 0-35. */
int ef_rf_frame(const double *ref, const double *xy, EfSim *T);

/* Refines the mouth, eye and jaw points of xy (image px) in place with t's sub-models. No-op when
 * the model has none. part_d2 (may be NULL; EF_RF_PARTS values) gets each part's shape implausibility after the
 * cascade, sum b_j^2 / lambda_j / t over its modes (0 without sub-models). Returns 0 or an
 * error (degenerate shape). */
int ef_rf_apply(const EfTracker *t, EfPyr *pyr, double *xy, double *part_d2);

/* Training set: crops of the training images in the face frame and their true shapes. */
typedef struct {
    int n, cap;
    uint8_t *crop;  /* n x EF_RF_CROP^2 */
    double *truth;  /* n x 136: the true shape in the face frame */
    uint8_t *video; /* n flags: added with from_video (trains the mouth and eyes, not the jaw) */
    double ref[EF_ASM_D];
    int have_ref;
    uint64_t rng;
} EfRfSet;

/* Adds one annotated image (8-bit gray px, w x h, true shape xy in px); the first call sets
 * the reference to ref (136 values: e.g. the validator's). from_video: a video frame with a
 * reference predictor's points (ef_tracker_trainer_add_part), used for the mouth and eyes only:
 * the jaw sub-model learns from annotated stills, so that they do not learn the
 * predictor's outline or the video's person. Returns 0 or an error. */
int ef_rf_set_add(EfRfSet *s, const double *ref, const uint8_t *px, int w, int h, const double *xy, int from_video);

/* Adds synthetic closed-eye copies of crop k (the upper lids warped down onto the lower
 * ones). Returns 0 or EF_ERR_NOMEM. */
int ef_rf_set_add_blink(EfRfSet *s, int k);

/* Adds a synthetic open-mouth copy of crop k (lower lip and chin moved down, a dark cavity,
 * sometimes upper teeth), flagged like a video frame (the mouth and eyes learn from it, the jaw
 * does not). No copy when the mouth is not frontal. Returns 0 or EF_ERR_NOMEM. */
int ef_rf_set_add_open_mouth(EfRfSet *s, int k);

void ef_rf_set_free(EfRfSet *s);

/* Trains t's sub-models from the set (needs >= 50 crops; fewer: no refinement, returns 0; the
 * jaw needs >= 50 crops of stills, else only the mouth and eyes are trained).
 * Sets t->have_rf. Returns 0 or an error. */
int ef_rf_train(EfRfSet *s, EfTracker *t);

#endif
