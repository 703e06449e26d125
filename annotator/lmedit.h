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
 *   NNNNNN.fit    the tracker's fit quality (read only; tracker/tracker.h)
 * Frames are 1-based. */
#ifndef EF_ANNOTATOR_LMEDIT_H
#define EF_ANNOTATOR_LMEDIT_H

#include <stddef.h>

#include "core/lmflags.h"
#include "core/shape.h"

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
/* The tracker's fit quality of frame f in [0, 1], or -1 when unknown. */
double ef_lmedit_quality(const EfLmEdit *e, int f);
void ef_lmedit_set_quality(EfLmEdit *e, int f, double q);

/* Replaces frame f's shape and flags (flags may be NULL: unchanged) and marks it edited. Call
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

/* A counter that changes on every modification. */
unsigned long ef_lmedit_version(const EfLmEdit *e);
/* 1 if frame f was edited since loading / the last ef_lmedit_mark_saved. */
int ef_lmedit_dirty(const EfLmEdit *e, int f);
int ef_lmedit_n_dirty(const EfLmEdit *e);
void ef_lmedit_mark_saved(EfLmEdit *e);
/* 1 if frame f has a point corrected by hand. */
int ef_lmedit_corrected(const EfLmEdit *e, int f);

/* Frame f gets the shape of frame f - 1 (flags cleared); one undo step. EF_ERR_RANGE if f - 1
 * has no shape. */
int ef_lmedit_copy_prev(EfLmEdit *e, int f);
/* Frames strictly between lo and hi get the linear interpolation of the shapes of lo and hi
 * (point by point; flags cleared except occlusion that both ends share); one undo step.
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

/* Sidecar text I/O: core/lmflags.h (ef_lmflags_parse / _write / _read_for). */

/* Reads names[i].pts / .flags / .fit of a folder for frame i + 1 (names: the frames' file
 * names without extension). Absent files are skipped; with mark_dirty the frames read count
 * as edited (restoring an autosave). *n_read (may be NULL) gets the .pts count. Returns 0 or
 * the first parse error (path:line). */
int ef_lmedit_load_dir(EfLmEdit *e, const char *dir, const char *const *names, int mark_dirty, int *n_read);
/* Writes the edited frames (every frame with a shape when all != 0) as names[i].pts and
 * names[i].flags, each atomically, creating dir. *n_written may be NULL. Returns 0 or an error
 * (files already written stay; the model is unchanged). */
int ef_lmedit_save_dir(const EfLmEdit *e, const char *dir, const char *const *names, int all, int *n_written);

#ifdef __cplusplus
}
#endif
#endif
