/* emofap annotator: the landmark-correction model (GL-free) — the 68 points of every frame of a
 * sequence, which points were corrected by hand and which are occluded, undo/redo, the
 * worst-first queue, copy / interpolate, and the landmarks folder I/O with its sidecar.
 *
 * Files, beside the frames' names (frame NNNNNN.png -> landmarks/NNNNNN.*):
 *   NNNNNN.pts    iBUG .pts, 68 points (unchanged format: other tools read it as before)
 *   NNNNNN.flags  sidecar, written only for frames edited here (see docs/formats.md):
 *                   emofap-flags 1
 *                   corrected 21 22 39      (0-based iBUG indices, may be empty)
 *                   occluded 48 49
 *   NNNNNN.fit    the fit record (tracker/tracker.h): the tracker's, or written here with the
 *                 frame: the propagated / adapted / detected fit's, "corrected" (quality 1)
 *                 for a frame with a point corrected by hand, none (removed) for a copied
 *                 or interpolated frame
 * Frames are 1-based. Every frame's state (shape, flags, fit record) is in the undo steps. */
#ifndef EF_ANNOTATOR_LMEDIT_H
#define EF_ANNOTATOR_LMEDIT_H

#include <stddef.h>

#include "core/lmflags.h"
#include "core/shape.h"
#include "tracker/tracker.h"

#ifdef __cplusplus
extern "C" {
#endif


typedef struct EfLmEdit EfLmEdit;

/* A model for n_frames frames, no shapes yet. NULL on no memory. Free with ef_lmedit_free. */
EfLmEdit *ef_lmedit_new(int n_frames);
void ef_lmedit_free(EfLmEdit *e);
int ef_lmedit_frames(const EfLmEdit *e);

/* 1 if frame f has a shape. */
int ef_lmedit_has(const EfLmEdit *e, int f);
/* The shape / flags (68 bytes of EF_LM_*) of frame f, NULL if out of range. Owned by e. */
const EfShape *ef_lmedit_shape(const EfLmEdit *e, int f);
const unsigned char *ef_lmedit_flags(const EfLmEdit *e, int f);
/* The fit quality of frame f in [0, 1] (its fit record as saved: 1 for a corrected frame), or
 * -1 when unknown. */
double ef_lmedit_quality(const EfLmEdit *e, int f);
/* A fit record with quality q alone (q < 0: none). */
void ef_lmedit_set_quality(EfLmEdit *e, int f, double q);
/* Sets frame f's fit record (info NULL: none), e.g. after a propagated / adapted / detected fit;
 * a change of the frame like any other (call ef_lmedit_checkpoint first for an undo step). */
void ef_lmedit_set_fit(EfLmEdit *e, int f, const EfFitInfo *info);
/* 1 and *info = frame f's fit record as its .fit is saved (quality, cost, shape_d2, error,
 * status, point confidences; "corrected" with quality 1 for a frame with a point corrected by
 * hand), or 0 when it has none. */
int ef_lmedit_fit(const EfLmEdit *e, int f, EfFitInfo *info);

/* Replaces frame f's shape and flags (flags may be NULL: unchanged; the fit record stays) and marks it edited. Call
 * ef_lmedit_checkpoint first for an undo step. Returns 0 or EF_ERR_RANGE. */
int ef_lmedit_set(EfLmEdit *e, int f, const EfShape *s, const unsigned char *flags);
/* Moves point i of frame f (no checkpoint, no flag change). */
int ef_lmedit_move(EfLmEdit *e, int f, int i, double x, double y);
/* Sets / clears flag bits of point i of frame f. */
int ef_lmedit_flag(EfLmEdit *e, int f, int i, unsigned char set, unsigned char clear);

/* One undo step covering frames lo..hi (their state now). Returns 0 or an error. */
int ef_lmedit_checkpoint(EfLmEdit *e, int lo, int hi);
int ef_lmedit_can_undo(const EfLmEdit *e);
int ef_lmedit_can_redo(const EfLmEdit *e);
/* Restores the state before the last step / re-applies it. *frame (may be NULL) gets the first
 * frame it touched. EF_ERR_RANGE when there is nothing to undo / redo. */
int ef_lmedit_undo(EfLmEdit *e, int *frame);
int ef_lmedit_redo(EfLmEdit *e, int *frame);

/* A counter that changes on every modification (undo and redo too). */
unsigned long ef_lmedit_version(const EfLmEdit *e);
/* 1 if frame f differs from its state on disk (loaded or last saved): undoing every edit of a
 * frame makes it clean again. */
int ef_lmedit_dirty(const EfLmEdit *e, int f);
int ef_lmedit_n_dirty(const EfLmEdit *e);
void ef_lmedit_mark_saved(EfLmEdit *e);
/* 1 if frame f has a point corrected by hand. */
int ef_lmedit_corrected(const EfLmEdit *e, int f);

/* Frame f gets the shape of frame f - 1 (flags cleared, no fit record); one undo step. EF_ERR_RANGE if f - 1
 * has no shape. */
int ef_lmedit_copy_prev(EfLmEdit *e, int f);
/* Frames strictly between lo and hi get the linear interpolation of the shapes of lo and hi
 * (point by point; flags cleared except occlusion that both ends share; no fit record); one undo step.
 * Returns the number of frames written or EF_ERR_RANGE (lo, hi without shapes or hi <= lo+1). */
int ef_lmedit_interpolate(EfLmEdit *e, int lo, int hi);
/* The nearest frames before / after f (exclusive) that have a point corrected by hand, or 0. */
int ef_lmedit_prev_corrected(const EfLmEdit *e, int f);
int ef_lmedit_next_corrected(const EfLmEdit *e, int f);

/* Badness of frame f for the worst-first queue: max(1 - quality, jump / 0.25) where jump is
 * the mean point displacement from frame f - 1 divided by the outer eye-corner distance
 * (0 for the first frame); unknown quality counts as 0.5; no shape: 2. */
double ef_lmedit_badness(const EfLmEdit *e, int f);
/* The frames ordered worst first (ties: lower frame first) into order[n_frames]. */
void ef_lmedit_queue(const EfLmEdit *e, int *order);

/* The pins of a pinned refit while point `dragged` (-1: none) is moved: every point flagged
 * EF_LM_CORRECTED, and the points farther than anchor_iod outer-eye distances (36-45) from
 * the dragged point (anchors: held where they are, so that a drag reshapes its neighbourhood
 * instead of moving the whole face). Fills pin[68] with 0/1; returns the number of pins. */
int ef_lmedit_refit_pins(const EfShape *s, const unsigned char *flags, int dragged, double anchor_iod, unsigned char *pin);

/* The live refit of a drag (docs/annotator.md, "Drag a point"). At the grab, the pins are fixed
 * for the whole drag (ef_lmedit_refit_pins on the shape at the grab: the corrected points, the
 * dragged one, and the anchors beyond anchor_iod outer-eye distances of it). While the point
 * moves, every other free point moves by the drag's effect on the shape model's pinned refit:
 * refit(grab shape with the point moved) - refit(grab shape), both without the image. So a
 * drag back to where it started restores the shape exactly, the result depends on the
 * position only (not on the path or the number of mouse events), the anchors never move, and
 * the free points keep what the tracker's fit gave them (its sub-models, the image) apart from
 * the change the drag implies. t NULL (or a shape the model cannot fit): the point moves alone. */
typedef struct {
    EfShape base, fit0;            /* the shape at the grab; its refit through the pins */
    unsigned char pin[EF_SHAPE_N]; /* fixed at the grab */
    int point;
    const EfTracker *model;        /* NULL: the point moves alone */
} EfLmDrag;
/* Starts a drag of `point` of shape s (flags: the frame's). Returns 0 or EF_ERR_RANGE. */
int ef_lmedit_drag_begin(EfLmDrag *d, const EfTracker *t, const EfShape *s, const unsigned char *flags, int point,
                         double anchor_iod);
/* The frame's shape with the dragged point at (x, y), into out. */
void ef_lmedit_drag_shape(const EfLmDrag *d, double x, double y, EfShape *out);

/* Unpinning point `point`: it moves to where the shape model and the image (gray may be NULL)
 * put it given the 67 other points, which do not move. Returns 0 or the refit's error. */
int ef_lmedit_refit_point(const EfTracker *t, const EfImage *gray, EfShape *s, int point);
/* The whole shape refitted to the image through the corrected points of flags (pinned exactly;
 * ef_tracker_refit_pinned), or, with none, fitted from s as tracking does (ef_tracker_fit from level 1).
 * info (may be NULL) gets the fit; *n_pins (may be NULL) the number of corrected points. */
int ef_lmedit_refit_frame(const EfTracker *t, const EfImage *gray, EfShape *s, const unsigned char *flags, EfFitInfo *info,
                          int *n_pins);

/* Sidecar text I/O: core/lmflags.h (ef_lmflags_parse / _write / _read_for). */

/* Reads names[i].pts / .flags / .fit of a folder for frame i + 1 (names: the frames' file
 * names without extension). Absent files are skipped (a .pts without a .fit: no fit record; an
 * unreadable .fit: none either); with mark_dirty the frames read count as edited (restoring an
 * autosave). A .pts or .flags that cannot be read spoils its frame only: the other frames are
 * read, and (without mark_dirty) the frame is marked unreadable, so that ef_lmedit_save_dir
 * into dir refuses to replace it. *n_read (may be NULL) gets the .pts count read. Returns 0 or
 * the first error (path:line, saying whether more files failed). */
int ef_lmedit_load_dir(EfLmEdit *e, const char *dir, const char *const *names, int mark_dirty, int *n_read);
/* 1 if frame f's landmarks file could not be read by ef_lmedit_load_dir (not replaced by a save). */
int ef_lmedit_unreadable(const EfLmEdit *e, int f);
/* Writes the edited frames (every frame with a shape when all != 0) as names[i].pts,
 * names[i].flags and names[i].fit (see the top; a frame without a fit record has its .fit
 * removed), each atomically, creating dir; an edited frame undone back to no shape has its
 * files removed. *n_written may be NULL. Returns 0 or an error (files already written stay;
 * the model is unchanged); EF_ERR_USAGE, before writing anything, when a frame to write is
 * one whose file in dir could not be read (ef_lmedit_unreadable). */
int ef_lmedit_save_dir(const EfLmEdit *e, const char *dir, const char *const *names, int all, int *n_written);
/* The autosave folder mirrors the unsaved frames: writes them as ef_lmedit_save_dir does and
 * removes the files of every other frame; with nothing unsaved, removes dir. */
int ef_lmedit_autosave_dir(const EfLmEdit *e, const char *dir, const char *const *names, int *n_written);

#ifdef __cplusplus
}
#endif
#endif
