/* emofap synth: the export of a rendered FAP sequence, written once for `emofap render`
 * (cli/cmd_render.c) and the review mode's export (annotator/model/review_export.c).
 *
 * Frame t is a row of panes, each the neutral face's size W x H,
 *
 *     [original frame t]  face(fap[t])  [face(fap_right[t])]
 *
 * above the 12 FAP curves with a cursor at t when curves are asked for (plot/plot.h): the
 * original is fitted into its pane at its own aspect ratio (a 4:3 frame beside a square face
 * is letterboxed, not stretched), the faces are the renderer's (synth/render.h). The frames
 * are written as a folder of PNGs 000001.png ... and/or a video, all or nothing:
 *   - the folder is committed through core/txn.h (staged beside it under its lock, swapped in
 *     at the end) and marked as render's (.emofap-render); an existing folder is replaced only
 *     when it is empty, or marked and `force` (its frames; any other file in it is kept);
 *   - the video (its frames padded to even sizes; an existing file is replaced only when
 *     `force`) goes to a hidden temporary beside it
 *     (.NAME.partial-PID-K.mp4), is read back through the project's video reader (every
 *     frame, the size) and renamed over the target;
 *   - a failure or a cancel leaves neither, and the targets as they were. */
#ifndef EF_SYNTH_EXPORT_H
#define EF_SYNTH_EXPORT_H

#include "core/fap.h"
#include "core/image.h"
#include "fapgen/fapmap.h"
#include "synth/render.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    /* the faces */
    const EfImage *neutral;    /* the neutral face, RGB u8: every pane is its size */
    EfSynthRenderer *renderer; /* made from neutral (its options apply); used only during the call */
    const EfFapMap *map;       /* FAP -> landmark map; NULL: the direct map */
    const double *fap;         /* n x 12 FAPs (core/obs.h order, FAPU): the face of every frame */
    const double *fap_right;   /* n x 12 or NULL: a second face right of it */
    int n;                     /* frames, >= 1 */
    /* originals left of the face (orig_dir NULL: none): frame t shows
     * orig_dir/orig_names[min(t, n_orig - 1)] */
    const char *orig_dir;
    char *const *orig_names;
    int n_orig;
    /* the FAP curves under the panes (curve_est NULL: none): curve_est red, curve_orig blue (may
     * be NULL), 4 x 3 panels 110 pixels high */
    const EfFapSeq *curve_est, *curve_orig;
    /* the outputs, at least one */
    const char *png_dir; /* a folder of PNG frames, or NULL */
    int force;           /* png_dir may be a folder an earlier export wrote, video an existing
                            file (replaced; without force: EF_ERR_USAGE "exists") */
    const char *video;   /* a .mp4 (mp4v) or .avi (MJPG) video, or NULL */
    double fps;          /* the video's frame rate, > 0 */
    const char *source;  /* what is rendered, named in errors and the folder's marker (e.g. IN.fap); may be NULL */
    /* called after every frame with the frames done; a nonzero return cancels the export
     * (EF_ERR_USAGE "export cancelled"). NULL: none. */
    int (*progress)(void *ctx, int done, int total);
    void *ctx;
} EfSynthExport;

/* The size of every exported frame: panes x W wide, H (+ the curves' height) high; with video
 * set, the video's, rounded up to even sizes (OpenCV's writer drops an odd last row or column:
 * the frames are padded with black instead). */
void ef_synth_export_size(const EfSynthExport *x, int video, int *w, int *h);

/* Renders and writes the export (see the top of this file). Returns 0 or an error: EF_ERR_USAGE
 * (no output, a cancel, a folder it may not replace), EF_ERR_BUSY (another run writes
 * png_dir), EF_ERR_RANGE (sizes), EF_ERR_IO / EF_ERR_FORMAT (an original frame, a write, a
 * video that does not read back), EF_ERR_NOMEM. */
int ef_synth_export(const EfSynthExport *x);

/* The 12 FAPs the renderer animates of every frame of fs: *fap12 = n_frames x 12 (masked-off
 * values 0; caller frees). EF_ERR_FORMAT naming name when the masks set none of the 12 in any
 * frame (nothing to animate); a warning lists those never set. */
int ef_synth_export_faps(const EfFapSeq *fs, const char *name, double **fap12);

#ifdef __cplusplus
}
#endif
#endif
