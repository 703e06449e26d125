/* emofap annotator: the workstation window (sequence browser, trace mode, agreement view,
 * landmark correction).
 * Uses adapters/gui.h for the window; everything else is in annotator/. */
#ifndef EF_ANNOTATOR_APP_H
#define EF_ANNOTATOR_APP_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const char *corpus;      /* corpus folder to open at start, or NULL */
    const char *seq;         /* sequence to open at start (then trace mode), or NULL */
    const char *rater;       /* rater name, or NULL ($USER, else "rater1") */
    const char *mode;        /* "browse" (default), "trace", "agree" or "landmarks" */
    const char *tracker_model; /* tracker model for the landmarks mode's refit, or NULL (points move alone) */
    const char *models_dir, *fapmap; /* review mode: emotion models folder and FAP -> landmark map, or NULL */
    double autosave_seconds; /* autosave period; <= 0: 3 s */
    int width, height;       /* window size; <= 0: 1280 x 800 */
    /* Test and benchmark hooks (also read from the environment, see docs/annotator.md):
     * fixed_dt: the clock advances 1/60 s per displayed frame and playback one sequence
     * frame per displayed frame at 1x (EMOFAP_GUI_FIXED_DT=1);
     * screenshot_dir: F12 writes the window there as NNN-<mode>.png (EMOFAP_GUI_SCREENSHOT_DIR);
     * status_path: a key=value file rewritten when the state changes (EMOFAP_GUI_STATUS);
     * bench_frames > 0: play the sequence in a loop for that many displayed frames without
     * pacing, print frame-time statistics to stdout and quit. */
    int fixed_dt;
    const char *screenshot_dir;
    const char *status_path;
    int bench_frames;
} EfAnnotatorOptions;

/* Runs the window until the user quits. Returns 0, or an error code (no display, bad corpus)
 * with the message set. */
int ef_annotator_run(const EfAnnotatorOptions *opt);

#ifdef __cplusplus
}
#endif
#endif
