/* emofap core: continuous (Evaluation, Activation) traces.
 * emofap CSV: header "frame,time,evaluation,activation"; one row per displayed frame;
 * frame 1-based, time in seconds from the start of the sequence, values in [-1, 1].
 * One file per rater: seq/<id>/trace.<rater>.csv.
 * CARMA CSV (one dimension per file, -100..100 at 1 Hz by default): imported and exported. */
#ifndef EF_CORE_TRACE_H
#define EF_CORE_TRACE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int n;
    int *frame;       /* n, 1-based */
    double *time;     /* n, seconds, non-decreasing */
    double *e;        /* n, evaluation in [-1,1] */
    double *a;        /* n, activation in [-1,1] */
} EfTrace;

EfTrace *ef_trace_new(int n);           /* zeroed; caller frees */
void ef_trace_free(EfTrace *t);
int ef_trace_parse(const char *text, size_t len, const char *path, EfTrace **out);
int ef_trace_read(const char *path, EfTrace **out);
int ef_trace_write(const char *path, const EfTrace *t);   /* atomic, %.17g */

/* Resamples t at the given frame rate onto frames 1..n_frames (time (f-1)/fps) by linear
 * interpolation in time, holding the ends. Caller frees *out. */
int ef_trace_resample(const EfTrace *t, double fps, int n_frames, EfTrace **out);

/* t on every frame from its first to its last: a frame missing from t (a gap in the frame
 * column, e.g. a range cleared in the annotator) gets time, evaluation and activation
 * interpolated linearly in the frame number between the rows beside it; the rows of t are
 * kept as they are. *n_added (may be NULL) = the frames added. EF_ERR_RANGE when the span
 * exceeds the row limit. Caller frees *out. */
int ef_trace_fill_gaps(const EfTrace *t, EfTrace **out, int *n_added);

/* CARMA export: columns Filename,Lower Label,Upper Label,Minimum Value,Midpoint Value,
 * Maximum Value,Number of Steps,Second,Rating. One dimension: values are mapped from
 * [min,max] to [-1,1]. ef_carma_parse fills *seconds and *values (n each, caller frees). */
int ef_carma_parse(const char *text, size_t len, const char *path, double **seconds, double **values, int *n);
/* Imports two CARMA files (evaluation, activation; either may be NULL = 0) into a trace
 * sampled at fps over their duration. */
int ef_carma_import(const char *eval_path, const char *act_path, double fps, EfTrace **out);
/* Exports one axis (axis 0 = evaluation, 1 = activation) of t as CARMA CSV at 1 Hz (mean of
 * each second), scaled to -100..100. */
int ef_carma_export(const char *path, const EfTrace *t, int axis, const char *media_name);

/* ---- the rater-name rule and the trace.<rater>.csv name (one place for every module) ---- */
#define EF_TRACE_RATER_MAX 63 /* characters */
/* 1 if name is a valid rater name: 1..63 of [A-Za-z0-9_-] (no '.', so the file name
 * trace.<rater>.csv parses back unambiguously). */
int ef_trace_valid_rater(const char *name);
/* Writes "trace.<rater>.csv" into out. 0, EF_ERR_USAGE (invalid rater, named) or EF_ERR_RANGE. */
int ef_trace_file_name(const char *rater, char *out, size_t outsz);
/* 1 and the rater in rater (size ratersz >= 64) if file_name is trace.<valid rater>.csv, else 0. */
int ef_trace_rater_of(const char *file_name, char *rater, size_t ratersz);
/* 0 unless a trace.<rater>.csv entry of folder dir is not a regular file (a FIFO, device,
 * folder, or a link to one or to nothing): then EF_ERR_USAGE naming it. A reader that treated
 * such an entry as "no trace" would drop the observations of a sequence that has one. */
int ef_trace_check_files(const char *dir);
/* The raters of the trace.<rater>.csv files in folder dir (a sequence folder), sorted by
 * name; names that break the rule are skipped. *raters caller-frees with ef_free_names. A
 * missing folder gives 0 raters. */
int ef_trace_list_raters(const char *dir, char ***raters, int *n);

/* ---- rater alignment (one implementation for the CLI and the GUI) ----
 * The samples every one of k series has. Series j has n[j] samples: keys[j][i] (the frame
 * number, or milliseconds for CARMA seconds), values e[j][i] and a[j][i] (a[j] may be NULL).
 * Keys need not be sorted; a key repeated within a series counts once (its first sample).
 * out_e[j] and out_a[j] (caller-owned, room for n[0] values each; out_a may be NULL) get the
 * aligned values in increasing key order. Returns the number of common keys (>= 0), or
 * EF_ERR_NOMEM / EF_ERR_RANGE (k < 1). */
int ef_trace_align(int k, const long *const *keys, const double *const *e, const double *const *a, const int *n,
                   double *const *out_e, double *const *out_a);

#ifdef __cplusplus
}
#endif
#endif
