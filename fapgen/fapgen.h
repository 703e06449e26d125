/* emofap fapgen: landmarks -> MPEG-4 FAPs (kernels: no I/O, plain arrays).
 *
 * Pipeline for one sequence (see docs/fapgen.md):
 *   1. ef_fapgen_fapu(neutral)          FAPU (ES0, IRISD0, ENS0, MNS0, MW0, each /1024) and
 *                                       the neutral face frame (origin, x axis, y axis)
 *   2. ef_fapgen_align(frame, neutral)  head-motion removal: similarity (default) or affine
 *                                       fit of the frame's stable points onto the neutral's
 *   3. ef_fapgen_measure(...)           every FAP the 68 points determine (36 of them)
 *   4. ef_fapgen_filter(...)            optional temporal filtering (off by default)
 *
 * Directions follow MPEG-4: "left" is the SUBJECT's left (image right, +x in an upright
 * face); images have y down, so "up" is -y. Displacements are measured in the neutral
 * frame's face coordinates: x axis from the subject's right eye centre to the left eye
 * centre, y axis perpendicular to it pointing down the face, so a tilted neutral face
 * still gives the right FAPs. */
#ifndef EF_FAPGEN_FAPGEN_H
#define EF_FAPGEN_FAPGEN_H

#include "core/fap.h"
#include "core/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

/* FAPU kinds (MPEG-4). */
enum {
    EF_FAPU_ES = 0,     /* eye separation: distance between the eye centres */
    EF_FAPU_IRISD = 1,  /* iris diameter: upper to lower eyelid (mean of both eyes) */
    EF_FAPU_ENS = 2,    /* eye-nose separation: eye-centre midpoint to nose bottom (33) */
    EF_FAPU_MNS = 3,    /* mouth-nose separation: nose bottom (33) to inner upper lip (62) */
    EF_FAPU_MW = 4,     /* mouth width: outer lip corners (48, 54) */
    EF_FAPU_COUNT = 5
};

typedef struct {
    double unit[EF_FAPU_COUNT]; /* pixels per FAPU (the MPEG-4 distance / 1024), all > 0 */
    double ox, oy;              /* face origin: midpoint of the eye centres (pixels) */
    double ux, uy;              /* unit x axis (towards the subject's left); y axis = (-uy, ux) */
} EfFapu;

/* Short name of a FAPU kind ("ES", "IRISD", "ENS", "MNS", "MW"), or "?". Static. */
const char *ef_fapgen_fapu_name(int kind);

/* Measures the FAPU and the face frame on the neutral shape.
 * neutral: 68 points in pixels. out: filled on success.
 * Returns 0, or EF_ERR_RANGE if the shape is not finite or a FAPU distance is degenerate
 * (e.g. eyes closed in the neutral frame: IRISD0 < 1% of ES0). */
int ef_fapgen_fapu(const EfShape *neutral, EfFapu *out);

/* Head-motion models. */
typedef enum {
    EF_FAPGEN_ALIGN_SIMILARITY = 0, /* rotation + isotropic scale + translation (default) */
    EF_FAPGEN_ALIGN_AFFINE = 1,     /* full 2-D affine */
    EF_FAPGEN_ALIGN_NONE = 2,       /* no head-motion removal (for measurements) */
    EF_FAPGEN_ALIGN_POSE3D = 3      /* 3-D head pose removed first (ef_fapgen_frontalise), then a
                                       similarity fit of the frontalised shapes; see the pose section */
} EfFapgenAlign;

/* "similarity", "affine", "none", "pose3d" -> mode. Returns 0 or EF_ERR_USAGE. */
int ef_fapgen_align_parse(const char *name, EfFapgenAlign *out);
const char *ef_fapgen_align_name(EfFapgenAlign a);

/* ---------------------------------------------------------------- 3-D head pose
 *
 * Head frame: x toward the subject's left (image right), y down, z away from the camera, in
 * cm; ef_fapgen_face3d() gives the 68 points of a 3-D mean face in it (MediaPipe's canonical
 * face, Apache 2.0, sample_data/face3d/). Camera model: scaled orthographic (weak perspective),
 *     p_i = s * R[0:2] * X_i + t       (p in pixels, image axes: x right, y down)
 * fitted on the stable points (ef_fapgen_stable_points) in closed form: the least-squares
 * 2 x 3 affine A of the centred points, then its nearest scaled row-orthonormal matrix
 * s Q = s (A A^T)^(-1/2) A (polar decomposition; s = the mean of A's two singular values),
 * R = [Q; q1 x q2]. A 2-D similarity move of the image (rotation, scale, translation) changes
 * R by that in-plane rotation and s, t accordingly, and nothing else.
 * Frontalisation: every point's residual r_i = p_i - (s R[0:2] X_i + t) is read as a
 * displacement in the head's x-y plane, d_i = (s R[0:2, 0:2])^-1 r_i, and the frontal shape is
 * s (X_i + d_i)_{xy} + t: the same face seen from the front at the same scale and place. */

/* The 68 x 3 mean face (static storage). */
const double (*ef_fapgen_face3d(void))[3];

typedef struct {
    double R[3][3];     /* head rotation: rows map head-frame vectors to the camera frame */
    double s;           /* pixels per cm */
    double tx, ty;      /* image position of the head-frame origin (pixels) */
    double rms;         /* RMS reprojection error of the stable points (pixels) */
} EfFapgenPose;

/* Fits the pose of a 68-point shape. Returns 0, EF_ERR_RANGE (non-finite points) or
 * EF_ERR_NUMERIC (degenerate points). */
int ef_fapgen_pose_fit(const EfShape *shape, EfFapgenPose *pose);

/* MPEG-4 head rotation of R relative to the reference rotation R0 (R R0^T), in radians:
 * angles[0] pitch (FAP 48, + = head down, the nose moves down), angles[1] yaw (FAP 49, + =
 * turned to the subject's left, the nose moves to image right), angles[2] roll (FAP 50, + =
 * tilted to the subject's right, the top of the head moves to image left). With
 * R R0^T = Rx(a) Ry(b) Rz(c) (standard right-handed rotations about the head-frame axes):
 * pitch = a, yaw = -b, roll = -c. R0 NULL = identity. */
void ef_fapgen_pose_angles(const double R[3][3], const double R0[3][3], double angles[3]);

/* Fits the pose (pose may be NULL) and writes the frontalised shape to out (may alias shape).
 * Returns 0, the errors of ef_fapgen_pose_fit, or EF_ERR_RANGE when the head is turned too far
 * to frontalise (|det R[0:2, 0:2]| < 0.2: about 78 degrees). */
int ef_fapgen_frontalise(const EfShape *shape, EfShape *out, EfFapgenPose *pose);

/* The stable points used for head-motion removal (iBUG 0-based): the four eye corners
 * (36, 39, 42, 45), the nose bridge and tip (27-30) and the middle of the nose base
 * (32, 33, 34). Points that any FAP measures (e.g. the nose wings 31/35 of FAP 61/62) are
 * deliberately excluded. *idx points to static storage; returns the count. */
int ef_fapgen_stable_points(const int **idx);

/* Least-squares fit of frame's stable points onto neutral's with the given model, applied
 * to all 68 points of frame; the result (in the neutral frame's pixel coordinates) goes
 * to out (may alias frame). With EF_FAPGEN_ALIGN_POSE3D the frame is frontalised first and
 * neutral must be a frontalised shape (ef_fapgen_frontalise; its FAPU measured on it, as
 * ef_fapgen_sequence does). Returns 0, or EF_ERR_NUMERIC for a degenerate fit. */
int ef_fapgen_align(const EfShape *frame, const EfShape *neutral, EfFapgenAlign mode, EfShape *out);

/* The same fit, also reporting the RMS residual (pixels) of the stable points, and, when
 * loo_rms is non-NULL, the leave-one-out RMS error: each stable point predicted by the fit
 * to the others (the measure used to choose similarity vs affine; see docs/fapgen.md). */
int ef_fapgen_align_residual(const EfShape *frame, const EfShape *neutral, EfFapgenAlign mode,
                             double *rms, double *loo_rms);

/* One FAP that the 68 points determine. */
typedef struct {
    int id;             /* MPEG-4 FAP number, 3..68 */
    const char *name;   /* MPEG-4 name, e.g. "open_jaw" */
    int fapu;           /* EF_FAPU_* */
    int npts;           /* 1 or 2 iBUG points; the FAP point is their mean */
    int pts[2];
    int axis;           /* 0: face x, 1: face y */
    int sign;           /* value = sign * displacement(axis) / FAPU */
    const char *dir;    /* MPEG-4 positive direction ("down", "up", "left", "right") */
} EfFapDef;

/* The table of determined FAPs (sorted by id); *defs points to static storage. Returns the
 * count (36). */
int ef_fapgen_fap_defs(const EfFapDef **defs);
/* Definition of FAP id, or NULL if the 68 points do not determine it. Static. */
const EfFapDef *ef_fapgen_fap_def(int id);

/* FAP values of an already-aligned frame (output of ef_fapgen_align) relative to neutral.
 * values[id-1] gets FAP id in (fractional) FAPU; mask[id-1] = 1 for every determined FAP,
 * 0 (and value 0) for the others. Both arrays have EF_FAP_COUNT entries. */
void ef_fapgen_measure(const EfShape *neutral, const EfFapu *fapu, const EfShape *aligned,
                       double values[EF_FAP_COUNT], unsigned char mask[EF_FAP_COUNT]);

/* align + measure. mask may be NULL. Returns 0 or the error of ef_fapgen_align. */
int ef_fapgen_frame(const EfShape *neutral, const EfFapu *fapu, const EfShape *frame, EfFapgenAlign mode,
                    double values[EF_FAP_COUNT], unsigned char *mask);

/* Picks the paper's 12 FAPs (3,19,21,31,33,35,37,51,52,53,59,61, the obs.csv order) out of a
 * 68-entry values array. */
void ef_fapgen_select12(const double values[EF_FAP_COUNT], double fap12[12]);
/* The 12 FAP ids in obs.csv order. Static. */
extern const int ef_fapgen_fap12_ids[12];

/* Canonical displacement coordinates (the FAP -> landmark map's space): for every point i,
 * d[2i] = x displacement and d[2i+1] = y displacement of aligned from neutral along the
 * face axes, each divided by the FAPU of the point's region (x: ES for brows and eyes,
 * ENS for the nose, MW for the mouth and jaw; y: ENS for brows and nose, IRISD for eyes,
 * MNS for mouth and jaw). */
void ef_fapgen_to_canonical(const EfShape *neutral, const EfFapu *fapu, const EfShape *aligned,
                            double d[2 * EF_SHAPE_N]);
/* Inverse of ef_fapgen_to_canonical: out = neutral + displacements d. */
void ef_fapgen_from_canonical(const EfShape *neutral, const EfFapu *fapu, const double d[2 * EF_SHAPE_N],
                              EfShape *out);
/* FAPU kind used for point i's axis (0 x, 1 y) in canonical coordinates. */
int ef_fapgen_canonical_unit(int i, int axis);

/* Temporal filters for FAP tracks. */
typedef enum {
    EF_FAPGEN_FILTER_NONE = 0,
    EF_FAPGEN_FILTER_MEDIAN3 = 1, /* running median of 3 frames */
    EF_FAPGEN_FILTER_MEDIAN5 = 2, /* running median of 5 frames */
    EF_FAPGEN_FILTER_MEAN3 = 3,   /* running mean of 3 frames (1,1,1)/3 */
    EF_FAPGEN_FILTER_MEDIAN3_MEAN3 = 4 /* median3 then mean3 (Tukey-style "3RH"-like smoother) */
} EfFapgenFilter;

/* Parses "none", "median3", "median5", "mean3", "median3+mean3". Returns 0 or EF_ERR_USAGE. */
int ef_fapgen_filter_parse(const char *name, EfFapgenFilter *out);
/* Name of a filter. Static. */
const char *ef_fapgen_filter_name(EfFapgenFilter f);

/* Filters n_frames x ncols row-major values (row stride ncols) column by column, in place.
 * Windows shrink at the ends (the first and last frames use the frames that exist). Returns
 * 0, EF_ERR_RANGE for bad sizes, or EF_ERR_NOMEM. */
int ef_fapgen_filter(EfFapgenFilter f, int n_frames, int ncols, double *values);

#ifdef __cplusplus
}
#endif
#endif
