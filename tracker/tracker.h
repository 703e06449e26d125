/* emofap tracker: a 68-point Active Shape Model with the Bayesian tangent shape model (BTSM)
 * update — training, multi-resolution fitting, pinned-point refit, face detection and
 * sequence tracking — and the per-frame fit quality file (.fit).
 *
 * Images are 8-bit gray EfImage (channels == 1). Shapes are EfShape in image pixels. */
#ifndef EF_TRACKER_TRACKER_H
#define EF_TRACKER_TRACKER_H

#include <stdio.h>

#include "core/image.h"
#include "core/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct EfTracker EfTracker;
typedef struct EfTrackerTrainer EfTrackerTrainer;

/* Default Haar cascade (opencv-data). */
#define EF_TRACKER_DEFAULT_CASCADE "/usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml"

/* Shape-update rule used while fitting. */
typedef enum {
    EF_FIT_BTSM = 0,  /* Bayesian tangent shape model EM: b_k = lambda_k / (lambda_k + sigma^2) c_k */
    EF_FIT_CLAMP = 1, /* classic ASM: b_k = clamp(c_k, +-3 sqrt(lambda_k)) */
} EfFitMode;

/* Per-fit outcome. */
typedef struct {
    double cost;      /* mean per-point profile Mahalanobis distance / profile length, finest level */
    double shape_d2;  /* sum b_k^2 / lambda_k / t: shape implausibility (about 1 for training shapes) */
    double quality;   /* in [0, 1]: with a validator 1 / (1 + exp((nme_hat - 0.08) / 0.02)), else
                       * min(1, cost_ref / cost) (see docs/tracker.md) */
    int iterations;   /* search iterations over all levels */
    double nme_hat;   /* predicted error (NME) of the fit: the calibrated combination of the scores below
                       * when the model is calibrated, else val_score; -1 without either */
    double val_score; /* the appearance validator's score (its predicted NME; -1 without one) */
    double point_cost[EF_SHAPE_N]; /* per-point profile cost (Mahalanobis / length) at the finest
                       * level: high = the point's image evidence is poor (occluded, off-edge) */
    double point_conf[EF_SHAPE_N]; /* per-point confidence in (0, 1]: 1 / (1 + (c / (3 cost_ref))^2),
                       * c = the point's point_cost pooled with its neighbours' within half the
                       * eye distance (a weighted geometric mean, validator_internal.h
                       * ef_val_point_conf); 0.9 at a typical training cost, 0.5 at 3x it */
    int status;       /* EF_TRACK_* below */
    double cost_robust; /* sum w_i point_cost_i / sum w_i, w_i = 1 / (1 + (point_cost_i /
                       * (3 cost_ref))^2) (each point's own cost, not pooled): the failure rules'
                       * cost with robust weights on (ef_tracker_set_robust) */
    double part_d2[4]; /* the sub-models' shape implausibility (mouth, image-left eye,
                       * image-right eye, jaw): sum b_j^2 / lambda_j / t of the part's refined shape;
                       * 0 when the model has no sub-models or the refinement did not run */
    int have_global_jaw; /* 1 when the jaw sub-model moved the jaw points 0-16: */
    double global_jaw[34]; /* their x y as the global fit placed them. ef_tracker_track seeds the
                       * next frame with these, not the refined jaw: a jaw pulled onto the edge
                       * of a hand over the chin must not drag the next frame's whole fit */
    double motion;    /* non-rigid motion since the previous frame: RMS distance between this shape
                       * and the previous frame's shape similarity-aligned onto it, over this
                       * shape's outer eye-corner distance (ef_tracker_track, when the previous
                       * frame was not lost; else 0). A quality term: a wrong fit jitters */
    double jaw_edge;  /* the jaw's edge deficit (>= 0): the mean over the jaw points 0-16 of
                       * max(0, log((o + 1) / (a + 1))), a = the strongest gray-level edge at the
                       * point along the outline's normal, o = the strongest 0.03-0.10 eye
                       * distances outside it (ef_tracker_fit, every fit). A quality term: 0 on
                       * the outline, larger when the outline lies inside the face */
} EfFitInfo;

enum {
    EF_TRACK_FIT = 0,        /* fitted from the given / previous shape */
    EF_TRACK_DETECTED = 1,   /* first frame: found by the face detector */
    EF_TRACK_REDETECTED = 2, /* the previous-frame fit failed; re-detected */
    EF_TRACK_LOST = 3,       /* no face found: the shape is the last good one (or zeros) */
    EF_TRACK_CORRECTED = 4,  /* corrected by hand in the annotator (its .fit says "corrected", quality 1) */
};

/* ---- training ---- */

typedef struct {
    int mirror;            /* add the mirror image of every sample (default 1) */
    double var_frac;       /* shape variance kept by PCA (default 0.98) */
    int max_modes;         /* at most this many modes (default 24) */
    const char *cascade;   /* face detector for the box -> shape regression (default EF_TRACKER_DEFAULT_CASCADE) */
    double open_mouths;    /* fraction of the still crops that get a synthetic open-mouth copy for
                            * the mouth sub-model, 0..1 (default 0: an experiment, docs/tracker.md) */
    double profile_eps;    /* the gradient profiles' contrast floor, gray levels per sample, in
                            * (0, 255] (default 2; lower: better on dark faces, docs/tracker.md
                            * "Dark faces"); stored in the model (profile_eps) */
} EfTrackerTrainParams;

/* Default parameters. */
void ef_tracker_train_params_default(EfTrackerTrainParams *p);

/* A trainer collects samples one at a time (each image is only needed during add). NULL on
 * error. Free with ef_tracker_trainer_free. params may be NULL (defaults; copied). */
EfTrackerTrainer *ef_tracker_trainer_new(const EfTrackerTrainParams *params);
void ef_tracker_trainer_free(EfTrackerTrainer *tr);
/* Adds one annotated image (gray, 8-bit) and its shape: samples the gray-level profiles at
 * every level (and of the mirrored image) and runs the face detector for the box regression.
 * Returns 0 or an error (EF_ERR_RANGE for a shape outside the image or too small). */
int ef_tracker_trainer_add(EfTrackerTrainer *tr, const EfImage *gray, const EfShape *shape);
/* The same with flags: EF_TRAIN_MANUAL says the shape was placed by hand (not a landmark
 * predictor's output): these images alone also train the model's manual jaw and brow profiles
 * (points 0-26), which ef_tracker_detect's brow pass and profile step use (docs/tracker.md
 * "Manual profiles"); a model trained without any has none and detects as before. */
#define EF_TRAIN_MANUAL 1
int ef_tracker_trainer_add_ex(EfTrackerTrainer *tr, const EfImage *gray, const EfShape *shape, int flags);
/* Adds one annotated image (and its mirror) to the mouth / eye sub-models only (e.g. video
 * frames with open mouths and blinks, which would distort the global shape model). Returns 0
 * or an error (as ef_tracker_trainer_add). */
int ef_tracker_trainer_add_part(EfTrackerTrainer *tr, const EfImage *gray, const EfShape *shape);
/* Adds a shape without an image (and its mirror when mirroring): it joins the shape model (GPA,
 * PCA) only — e.g. open-mouth and closed-eye shapes so that the model can express them.
 * Returns 0 or EF_ERR_RANGE (not finite, eye corners under 10 px apart). */
int ef_tracker_trainer_add_shape(EfTrackerTrainer *tr, const EfShape *shape);
/* Adds the .pts files of dir (sorted) as shape-only samples: every step-th one, or with
 * expressive != 0 only the expressive ones (ef_tracker_shape_expressive), every step-th of
 * those. *n_used (may be NULL) gets the count. Returns 0 or the first error (names the file). */
int ef_tracker_trainer_add_shape_dir(EfTrackerTrainer *tr, const char *dir, int step, int expressive, int *n_used);
/* 1 if the shape shows an open mouth (inner-lip opening |p66 - p62| over 0.12 of the outer
 * eye-corner distance) or a closed eye (mean lid opening of either eye under 0.06 of it). */
int ef_tracker_shape_expressive(const EfShape *s);
/* Number of samples added (mirrors not counted). */
int ef_tracker_trainer_count(const EfTrackerTrainer *tr);
/* Builds the model (GPA, PCA, profile statistics, box regression, cost calibration).
 * Needs >= 4 samples. Returns a new tracker (caller frees) or NULL with the error set. */
EfTracker *ef_tracker_trainer_finish(EfTrackerTrainer *tr);

/* ---- model I/O (versioned text, "emofap-asm 1"; doubles with 17 digits: bit-identical) ---- */

/* Reads a model file. NULL with EF_ERR_IO / EF_ERR_FORMAT (path:line) on failure. Caller frees. */
EfTracker *ef_tracker_load(const char *path);
/* Parses model text (len bytes; path only for messages). Caller frees. */
EfTracker *ef_tracker_parse(const char *text, size_t len, const char *path);
/* Writes the model atomically. */
int ef_tracker_save(const EfTracker *t, const char *path);
void ef_tracker_free(EfTracker *t);

/* Chooses the face detector used by ef_tracker_detect / track: a Haar/LBP cascade file, or
 * NULL = the default: dlib's HOG frontal detector when this build has dlib and the model holds
 * its box regression (box_hog), else EF_TRACKER_DEFAULT_CASCADE. Without this call the default
 * is used (loaded on first use). */
int ef_tracker_set_cascade(EfTracker *t, const char *path);
/* "dlib-hog" or "cascade": the detector in use. Static storage. */
const char *ef_tracker_detector_name(const EfTracker *t);

/* Fit options (set on the model; defaults from _new / load). */
void ef_tracker_set_fit_mode(EfTracker *t, EfFitMode mode);
EfFitMode ef_tracker_fit_mode(const EfTracker *t);
/* The mouth / eye / jaw refinement after every fit (models trained since issue 13 have it; the
 * jaw since its follow-up): on by default; off = the global shape model alone. ef_tracker_has_refine: 1 if the model has it. */
void ef_tracker_set_refine(EfTracker *t, int on);
int ef_tracker_has_refine(const EfTracker *t);
/* The frontal polish (models trained with --shapes since issue 22 have it): a fit that the
 * turn-aware shape model finds nearly frontal is searched again at the two finest levels with a
 * shape model of the annotated (frontal) shapes alone. On by default; ef_tracker_has_polish: 1 if
 * the model has it. */
void ef_tracker_set_polish(EfTracker *t, int on);
int ef_tracker_has_polish(const EfTracker *t);
/* Robust (M-estimator) point weights in the shape update: each searched point's target is
 * weighted by w = 1 / (1 + (c / (2 median c))^2) of its profile match cost c (the rest of the
 * weight stays at the current shape: one EM step of the weighted fit per iteration), so that
 * occluded points follow the others; the failure rules then use cost_robust. Off by default
 * (docs/tracker.md has the measurements). */
void ef_tracker_set_robust(EfTracker *t, int on);
int ef_tracker_robust(const EfTracker *t);
/* Number of shape modes / the mean shape in the model frame (interleaved, 136 values). */
int ef_tracker_n_modes(const EfTracker *t);
const double *ef_tracker_mean(const EfTracker *t);
/* Model-frame outer eye-corner distance of the mean shape (reference size). */
double ef_tracker_ref_size(const EfTracker *t);

/* ---- fitting ---- */

/* Multi-resolution search from the shape in *shape (updated in place), coarsest level
 * first_level (0 = finest; -1 = the model's coarsest). info may be NULL. EF_ERR_RANGE for an
 * image smaller than 2x2 or a start shape that is not finite, beyond 1e6 px or collapsed
 * (RMS radius under 1 px, e.g. the all-zero shape).
 * The tracker is not modified: several threads may fit with one model at once
 * (but ef_tracker_detect loads the cascade once: call ef_tracker_set_cascade first then). */
int ef_tracker_fit(const EfTracker *t, const EfImage *gray, EfShape *shape, int first_level, EfFitInfo *info);

/* Refits the whole shape through user-fixed points: pinned[i] != 0 fixes point i at
 * (shape->x[i], shape->y[i]) (observation noise near zero there, so the result passes within
 * a small fraction of a pixel of every pin); the other points follow the image (gray may be
 * NULL: then they follow the shape model only). Returns 0 or an error (EF_ERR_RANGE as for
 * ef_tracker_fit). */
int ef_tracker_refit_pinned(const EfTracker *t, const EfImage *gray, EfShape *shape, const unsigned char *pinned,
                            EfFitInfo *info);

/* Initial shape for a detector face box (x, y, w, h in pixels), from the learned box regression. */
void ef_tracker_shape_from_box(const EfTracker *t, const double box[4], EfShape *shape);

/* Detects faces, fits each candidate and keeps the plausible one the validator rates best (the
 * detector's first without a validator). Returns 0, or EF_ERR_NOFACE ("no face") when
 * the detector finds nothing or every candidate fits implausibly (also for images smaller than
 * 32 x 32). box (4 values, may be NULL) gets the detector box. */
int ef_tracker_detect(EfTracker *t, const EfImage *gray, EfShape *shape, double box[4], EfFitInfo *info);
/* Several starts per face in ef_tracker_detect (on by default): with dlib HOG as the detector
 * the cascade's boxes are fitted too, every box's fit is re-seeded once from its own pose, and of
 * the fits of one face the lowest profile cost is kept (docs/tracker.md, "Several starts").
 * Off: one fit per box of the detector in use, as before session 11. ef_tracker_track's
 * detections (a track's first frame, re-detections) always use one start. */
void ef_tracker_set_multistart(EfTracker *t, int on);
/* The brow pass of ef_tracker_detect's several starts (on by default; session 12): the picked
 * face's brows from a second fit whose along-brow search moves the outer brow ends only
 * (docs/tracker.md, "Brow pass"); the EfFitInfo (costs, confidences) stays the picked fit's.
 * Off: the brows of the picked fit, as in session 11. */
void ef_tracker_set_brow_pass(EfTracker *t, int on);
/* The profile step of ef_tracker_detect's several starts (on by default; session 13): the picked
 * face's sub-model points (jaw 0-16, eyes 36-47, mouth 48-67) moved once to their best level-0
 * profile match within +-1 sample, no shape update (the sub-models leave them a little off their
 * profile optima; docs/tracker.md, "Profile step"); the EfFitInfo stays the picked fit's. Off: the
 * picked fit's points, as in session 12. */
void ef_tracker_set_profile_step(EfTracker *t, int on);
/* The jaw prior in the profile step (on by default; session 16): before the jaw's step, a jaw point
 * farther than 3 standard deviations from where the frontal shape model puts it given the inner face
 * is brought back inside and matched there (docs/tracker.md, "Jaw prior"). Off: session 14's step. */
void ef_tracker_set_jaw_prior(EfTracker *t, int on);
/* Rolled starts (on by default; session 17): a detector box is upright, and from it a head tilted
 * by 25 degrees or more is fitted upright and wrong (single_face rotated by 30: every frame lost
 * or at NME 0.20). When a box's fit is implausible or the validator doubts it (predicted error
 * over half its detection threshold: never on the London stills or the upright clips' detections),
 * the box's start is also tried rolled by -30 and +30 degrees and the lowest profile cost kept, in
 * ef_tracker_detect and in ef_tracker_track's detections alike (docs/tracker.md, "Rolled
 * starts"). Off: the upright start alone, as in session 16. */
void ef_tracker_set_roll_starts(EfTracker *t, int on);
/* The manual profiles in ef_tracker_detect (on by default; session 14; models trained with
 * EF_TRAIN_MANUAL images): the brow pass searches the brows, the profile step the jaw, with the
 * profiles of the hand-annotated training images only (docs/tracker.md, "Manual profiles"). Off,
 * or a model without them: the global profiles, as in session 13. Tracking never uses them. */
void ef_tracker_set_manual_profiles(EfTracker *t, int on);
/* 1 if the model has manual profiles (its file's "manual" section). */
int ef_tracker_has_manual_profiles(const EfTracker *t);

/* Tracking state carried from frame to frame (zero it, or call ef_tracker_state_reset, before
 * the first frame of a sequence). */
typedef struct {
    EfShape shape;   /* the last good shape */
    int have;        /* 1 once a face was found */
    double cost_avg; /* running mean of recent fit costs (0 = none yet) */
    int lost;        /* consecutive frames lost since the last good one */
    /* the jaw the next frame starts from (internal; see EfFitInfo.global_jaw): used only while
     * shape's jaw is still out_jaw, so a caller may replace shape (e.g. with a corrected frame) */
    int have_seed_jaw;
    double seed_jaw[34], out_jaw[34];
} EfTrackState;

void ef_tracker_state_reset(EfTrackState *st);

/* One tracking step: fits from the previous shape (when st->have) starting at level 1; the fit
 * fails when its cost or shape implausibility exceeds the model's thresholds or the validator
 * scores its patch above the detection threshold (val_det: what a detection would be refused
 * for), or its cost jumps above 1.6x the running mean (a cut or a fast move); then the face is re-detected and the
 * better of the two fits is kept. A fit from the last shape with robust point weights (the
 * "part of the face is covered" fit; accepted only if it passes the failure rules on its robust
 * cost and the validator calls it a face) is tried when a face tracked until the last frame
 * failed or jumped, and kept over the re-detection or the plain fit when its cost_robust is the
 * lower; and, after a failed fit, before the frame is declared lost. *shape gets the result
 * and info->status tells what happened (EF_TRACK_*; when lost, *shape is the last good shape; frames under 32x32 are lost). Returns 0 (also when lost) or a
 * negative error for real failures. Not thread-safe on one EfTracker when it detects (the
 * detector is shared): use one EfTracker per thread. */
int ef_tracker_track(EfTracker *t, const EfImage *gray, EfTrackState *st, EfShape *shape, EfFitInfo *info);

/* Calibrates the quality on tracked fits with known error: least squares (ridge) of nme[i]
 * (the fits' real NME, e.g. against reference points) on the fits' 13 features (1, shape_d2,
 * cost, validator score, the five regions' profile costs, the mouth and eye sub-models' d2,
 * motion, jaw_edge); the eye sub-model's d2 always gets weight 0 (docs/tracker.md). Afterwards nme_hat
 * and quality use it. Needs n >= 30. Returns 0 or an error. */
int ef_tracker_calibrate(EfTracker *t, const EfFitInfo *fits, const double *nme, int n);

/* ef_tracker_calibrate with a weight per fit (weight[i] > 0 and finite, else EF_ERR_RANGE;
 * NULL: all 1): weighted least squares, the ridge relative to the weighted diagonal. */
int ef_tracker_calibrate_weighted(EfTracker *t, const EfFitInfo *fits, const double *nme, const double *weight, int n);

/* Tracks each video videos[k] with t from its first frame and calibrates the quality on the
 * tracked frames that have reference points ref_dirs[k]/NNNNNN.pts (1-based frame numbers;
 * e.g. dlib's): see ef_tracker_calibrate; each video weighs the same (its frames' weights are
 * 1 / its frame count, ef_tracker_calibrate_weighted). *n_used (may be NULL) gets the number of frames.
 * Returns 0 or an error (the message names the video). */
int ef_tracker_calibrate_videos(EfTracker *t, const char *const *videos, const char *const *ref_dirs, int nv,
                                int *n_used);

/* 1 if info marks the fit as a failure under the model's thresholds. */
int ef_tracker_fit_failed(const EfTracker *t, const EfFitInfo *info);

/* ---- per-frame fit quality: NNNNNN.fit beside NNNNNN.pts ----
 * Text: "emofap-fit 1", then "quality Q", "cost C", "shape_d2 D", "status NAME" (fit | detected
 * | redetected | lost), one per line; then (optional, written when known) "error E" (nme_hat,
 * the predicted NME) and "points c0 ... c67" (point_conf). Readers ignore unknown keys; a
 * missing "points" line reads as all 1, a missing "error" as -1. */
int ef_tracker_fit_write(const char *path, const EfFitInfo *info);
/* Parses .fit text; unknown keys are ignored; errors name path:line. */
int ef_tracker_fit_parse(const char *text, size_t len, const char *path, EfFitInfo *info);
int ef_tracker_fit_read(const char *path, EfFitInfo *info);
/* "fit", "detected", "redetected", "lost". */
const char *ef_tracker_status_name(int status);

#ifdef __cplusplus
}
#endif
#endif
