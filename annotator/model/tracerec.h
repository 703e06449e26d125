/* emofap annotator: the trace being recorded for one sequence and one rater — one
 * (evaluation, activation) sample per frame, with undo/redo of whole takes. No GL, no I/O.
 * Frames are 1-based; the time of frame f is (f-1)/fps. */
#ifndef EF_ANNOTATOR_TRACEREC_H
#define EF_ANNOTATOR_TRACEREC_H

#include "core/trace.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct EfTraceRec EfTraceRec;

/* New empty recording of n_frames (>= 1) at fps (> 0). NULL on error. Free with _free. */
EfTraceRec *ef_tracerec_new(int n_frames, double fps);
void ef_tracerec_free(EfTraceRec *r);

int ef_tracerec_frames(const EfTraceRec *r);
double ef_tracerec_fps(const EfTraceRec *r);
/* Number of frames that hold a sample. */
int ef_tracerec_count(const EfTraceRec *r);
/* 1 if frame has a sample; then *e, *a are set (either may be NULL). */
int ef_tracerec_get(const EfTraceRec *r, int frame, double *e, double *a);
/* Records (e, a) (clamped to [-1, 1]) for frame. EF_ERR_RANGE if frame is outside 1..n. */
int ef_tracerec_set(EfTraceRec *r, int frame, double e, double a);
/* Records frames (f0, f1] by linear interpolation from (e0, a0) at f0 to (e1, a1) at f1 — for
 * frames skipped between two displayed frames. f1 <= f0 records f1 only. */
int ef_tracerec_set_span(EfTraceRec *r, int f0, double e0, double a0, int f1, double e1, double a1);
/* Removes the samples of frames lo..hi (clamped). */
void ef_tracerec_clear_range(EfTraceRec *r, int lo, int hi);

/* Saves the current samples as an undo point (call before each take or edit); clears redo.
 * At most 64 undo points are kept (the oldest is dropped). */
int ef_tracerec_checkpoint(EfTraceRec *r);
int ef_tracerec_can_undo(const EfTraceRec *r);
int ef_tracerec_can_redo(const EfTraceRec *r);
/* Returns to the previous / next undo point; EF_ERR_RANGE if there is none. */
int ef_tracerec_undo(EfTraceRec *r);
int ef_tracerec_redo(EfTraceRec *r);

/* A counter that changes on every modification (to tell whether autosave is due). */
unsigned long ef_tracerec_version(const EfTraceRec *r);

/* The recorded frames as an EfTrace (rows in frame order, time (f-1)/fps). Caller frees. */
int ef_tracerec_to_trace(const EfTraceRec *r, EfTrace **out);
/* Replaces the samples by those of t (frames outside 1..n are ignored). */
int ef_tracerec_load(EfTraceRec *r, const EfTrace *t);

/* CARMA import: reads CARMA's CSV for evaluation and/or activation (either may be NULL: that
 * axis is 0), resamples it at the recording's fps, and replaces the samples after a checkpoint
 * (one undo step). *n_samples (may be NULL) gets the imported row count. Returns 0 or an error
 * naming the file (the recording is unchanged then). */
int ef_tracerec_import_carma(EfTraceRec *r, const char *eval_path, const char *act_path, int *n_samples);
/* CARMA export: writes the recording as two CARMA CSV files (atomic each), media_name is the
 * clip name written into them. Returns 0 or an error. */
int ef_tracerec_export_carma(const EfTraceRec *r, const char *eval_out, const char *act_out, const char *media_name);

#ifdef __cplusplus
}
#endif
#endif
