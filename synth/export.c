/* emofap synth: the export of a rendered FAP sequence (see export.h). */
#define _POSIX_C_SOURCE 200809L
#include "synth/export.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "adapters/cv.h"
#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/tmpname.h"
#include "core/log.h"
#include "core/obs.h"
#include "core/txn.h"
#include "plot/plot.h"

#define NF EF_OBS_NFAP

/* The marker an exported folder holds, and what an export owns there (the frames and the
 * marker; anything else an earlier folder holds is carried over by the txn). */
static const char k_marker[] = ".emofap-render";
static const char *const k_owned[] = {"[0-9][0-9][0-9][0-9][0-9][0-9]*.png", ".emofap-render", NULL};
/* the curves under the panes: 4 x 3 panels of this height */
enum { CURVE_ROW_H = 110 };

static int n_panes(const EfSynthExport *x) { return (x->orig_dir ? 1 : 0) + 1 + (x->fap_right ? 1 : 0); }

void ef_synth_export_size(const EfSynthExport *x, int video, int *w, int *h)
{
    *w = n_panes(x) * x->neutral->width;
    *h = x->neutral->height + (x->curve_est ? 3 * CURVE_ROW_H : 0);
    if (video) {
        *w += *w % 2;
        *h += *h % 2;
    }
}

int ef_synth_export_faps(const EfFapSeq *fs, const char *name, double **fap12)
{
    *fap12 = NULL;
    int used = 0, n_used = 0;
    char missing[128] = "";
    for (int k = 0; k < NF; k++) {
        int on = 0;
        for (int t = 0; t < fs->n_frames && !on; t++) on = fs->mask[(size_t)t * EF_FAP_COUNT + ef_obs_fap_ids[k] - 1];
        if (on) n_used++;
        else {
            const size_t l = strlen(missing);
            snprintf(missing + l, sizeof missing - l, "%s%d", l ? ", " : "", ef_obs_fap_ids[k]);
        }
        used |= on;
    }
    if (!used)
        return ef_error_set(EF_ERR_FORMAT, "%s: the masks set none of the 12 FAPs the renderer animates "
                                           "(3 19 21 31 33 35 37 51 52 53 59 61)", name);
    if (n_used < NF) ef_log_warn("%s: FAP(s) %s masked off in every frame: rendered as 0", name, missing);
    double *f = ef_malloc_array((size_t)fs->n_frames * NF, sizeof *f);
    if (!f) return ef_error_set(EF_ERR_NOMEM, "%s: no memory for %d frames", name, fs->n_frames);
    for (int t = 0; t < fs->n_frames; t++) ef_fap_get12(fs, t, f + (size_t)t * NF);
    *fap12 = f;
    return 0;
}

/* ---------------------------------------------------------------- the video's temporary */

/* A hidden temporary beside target, unique to this process and call, keeping the extension
 * (OpenCV picks the container from it): DIR/.BASE.partial-PID-K.EXT. The temporaries of dead
 * processes are removed first (a killed export's leftovers). */
static int video_tmp_name(char *out, size_t cap, const char *target)
{
    const char *slash = strrchr(target, '/'), *base = slash ? slash + 1 : target;
    const char *dot = strrchr(base, '.');
    char dir[4096], prefix[4200];
    if (!slash) snprintf(dir, sizeof dir, ".");
    else snprintf(dir, sizeof dir, "%.*s", slash == target ? 1 : (int)(slash - target), target);
    snprintf(prefix, sizeof prefix, ".%.4000s.partial-", base);
    ef_remove_dead_partials(dir, prefix);
    return ef_temp_name(out, cap, target, "partial", dot ? dot : ""); /* core/tmpname.h */
}

/* Reads path back through the project's video reader: exactly n frames of w x h, else an
 * error naming target (a writer that silently drops frames or writes nothing is caught). */
static int verify_video(const char *path, const char *target, int n, int w, int h)
{
    EfCvVideo *v = ef_cv_video_open(path);
    if (!v) return ef_error_prefix("%s: written but cannot be read back", target);
    int rc = 0, got = 0, vw = ef_cv_video_width(v), vh = ef_cv_video_height(v);
    uint8_t *buf = vw == w && vh == h ? malloc((size_t)w * h * 3) : NULL;
    if (vw != w || vh != h) rc = ef_error_set(EF_ERR_FORMAT, "%s: read back as %dx%d, written %dx%d", target, vw, vh, w, h);
    else if (!buf) rc = ef_error_set(EF_ERR_NOMEM, "%s: no memory to read the video back", target);
    else {
        int k;
        while ((k = ef_cv_video_read_rgb(v, buf)) == 1) got++;
        if (k < 0) rc = ef_error_prefix("%s: frame %d", target, got + 1);
        else if (got != n) rc = ef_error_set(EF_ERR_FORMAT, "%s: %d frames read back, %d written", target, got, n);
    }
    free(buf);
    ef_cv_video_close(v);
    return rc;
}

/* ---------------------------------------------------------------- one export */

/* What one export holds while it runs. */
typedef struct {
    const EfSynthExport *x;
    int W, H, CW, CH, np;
    EfImage *panes[3]; /* [original] face [right face], each W x H */
    EfImage *canvas;   /* CW x CH when there is more than the face; else NULL */
    EfImage *vframe;   /* the video's VW x VH frame when that is larger than CW x CH (padding) */
    int VW, VH;
    EfPlotFapCurves *curves;
    EfTxn *txn;         /* the folder's commit */
    EfCvVideoWriter *vw;
    char tmp[4200];     /* the video's temporary ("" when none) */
} Export;

static int open_outputs(Export *e)
{
    const EfSynthExport *x = e->x;
    if (x->png_dir) {
        /* under the txn's lock (a second export into the folder: EF_ERR_BUSY), so that the
         * check and the commit see the same folder */
        if (!(e->txn = ef_txn_begin(x->png_dir, k_owned))) return ef_error_code();
        if (ef_is_dir(x->png_dir)) {
            const int rc = ef_txn_check_marked(x->png_dir, k_marker, x->force, "emofap render");
            if (rc) return rc;
        }
    }
    if (x->video) {
        /* like the folder: an existing video is replaced only when asked (render --force) */
        if (ef_is_dir(x->video)) return ef_error_set(EF_ERR_USAGE, "%s is a folder, not a video file", x->video);
        if (ef_is_file(x->video) && !x->force)
            return ef_error_set(EF_ERR_USAGE, "%s exists (--force replaces it)", x->video);
        const int rc = video_tmp_name(e->tmp, sizeof e->tmp, x->video);
        if (rc) return rc;
        if (!(e->vw = ef_cv_video_writer_open(e->tmp, e->VW, e->VH, x->fps))) {
            e->tmp[0] = '\0'; /* the adapter names the temporary file: name the user's */
            return ef_error_set(EF_ERR_IO, "%s: cannot write the video (is the folder writable? OpenCV has no %s encoder?)",
                                x->video, ef_name_has_suffix(x->video, ".avi") ? "MJPG" : "mp4v");
        }
    }
    return 0;
}

/* The original of frame t, fitted into its pane at its own aspect ratio. */
static int load_original(Export *e, int t)
{
    const EfSynthExport *x = e->x;
    char p[4096];
    const int oi = t < x->n_orig ? t : x->n_orig - 1;
    if (ef_path_join(p, sizeof p, x->orig_dir, x->orig_names[oi]) != 0) return ef_error_code();
    EfImage *orig = ef_image_read(p, 3);
    if (!orig) return ef_error_code();
    const int rc = ef_cv_resize_fit(ef_image_u8(orig), orig->width, orig->height, 3, ef_image_u8(e->panes[0]), e->W,
                                    e->H, 24);
    ef_image_free(orig);
    return rc;
}

/* Renders frame t into the panes and returns what to write (the canvas, or the face alone). */
static const EfImage *draw_frame(Export *e, int t, int *rc)
{
    const EfSynthExport *x = e->x;
    const int face = x->orig_dir ? 1 : 0;
    *rc = 0;
    if (x->orig_dir && (*rc = load_original(e, t)) != 0) return NULL;
    if ((*rc = ef_synth_renderer_fap(x->renderer, x->map, x->fap + (size_t)t * NF, e->panes[face], NULL)) != 0 ||
        (x->fap_right &&
         (*rc = ef_synth_renderer_fap(x->renderer, x->map, x->fap_right + (size_t)t * NF, e->panes[face + 1], NULL)) != 0)) {
        *rc = ef_error_prefix("%s: frame %d", x->source ? x->source : "export", t);
        return NULL;
    }
    if (!e->canvas) return e->panes[face];
    if ((*rc = ef_plot_compose_panes(e->canvas, (const EfImage *const *)e->panes, e->np, e->curves, t)) != 0) return NULL;
    return e->canvas;
}

static int write_frames(Export *e)
{
    const EfSynthExport *x = e->x;
    for (int t = 0; t < x->n; t++) {
        int rc;
        const EfImage *shown = draw_frame(e, t, &rc);
        if (!shown) return rc;
        if (e->txn) {
            char name[32], p[4400];
            snprintf(name, sizeof name, "%06d.png", t + 1);
            if ((rc = ef_txn_path(e->txn, name, p, sizeof p)) != 0 || (rc = ef_image_write(p, shown)) != 0) return rc;
        }
        if (e->vw && e->vframe) /* padded to even sizes; the padding stays black */
            for (int y = 0; y < e->CH; y++)
                memcpy(ef_image_u8(e->vframe) + (size_t)y * e->VW * 3, ef_image_u8(shown) + (size_t)y * e->CW * 3,
                       (size_t)e->CW * 3);
        if (e->vw && (rc = ef_cv_video_writer_write_rgb(e->vw, ef_image_u8(e->vframe ? e->vframe : shown))) != 0) return rc;
        if (x->progress && x->progress(x->ctx, t + 1, x->n)) return ef_error_set(EF_ERR_USAGE, "export cancelled");
    }
    return 0;
}

/* The video first (closed, read back, renamed), then the folder; a folder that does not
 * commit takes the new video with it. */
static int commit(Export *e)
{
    const EfSynthExport *x = e->x;
    int rc;
    if (e->vw) {
        rc = ef_cv_video_writer_close(e->vw);
        e->vw = NULL;
        if (rc || (rc = verify_video(e->tmp, x->video, x->n, e->VW, e->VH)) != 0) return rc;
        if (rename(e->tmp, x->video) != 0)
            return ef_error_set(EF_ERR_IO, "%s: cannot rename the finished video into place: %s", x->video, strerror(errno));
        e->tmp[0] = '\0';
    }
    if (e->txn) {
        char p[4400], note[512];
        snprintf(note, sizeof note, "emofap render: %d frames %dx%d from %.200s\n", x->n, e->CW, e->CH,
                 x->source ? x->source : "?");
        /* a marker that cannot be written leaves e->txn to the caller's abort (the staging goes) */
        if ((rc = ef_txn_path(e->txn, k_marker, p, sizeof p)) == 0 && (rc = ef_write_file_atomic(p, note, strlen(note))) == 0) {
            rc = ef_txn_commit(e->txn); /* syncs, swaps; on failure before the swap the folder is unchanged */
            e->txn = NULL;
        }
        if (rc) {
            if (x->video) remove(x->video); /* all or nothing */
            return rc;
        }
    }
    return 0;
}

static int check_spec(const EfSynthExport *x)
{
    if (!x->png_dir && !x->video) return ef_error_set(EF_ERR_USAGE, "export: nothing to write");
    if (!x->neutral || !x->renderer || !x->fap || x->n < 1 || x->neutral->channels != 3 || x->neutral->type != EF_PIX_U8)
        return ef_error_set(EF_ERR_RANGE, "export: needs an RGB neutral face, its renderer and at least one frame");
    if (x->orig_dir && x->n_orig < 1) return ef_error_set(EF_ERR_NOTFOUND, "%s: no original frames", x->orig_dir);
    if (x->video && !(x->fps > 0)) return ef_error_set(EF_ERR_RANGE, "%s: bad frame rate %g", x->video, x->fps);
    return 0;
}

int ef_synth_export(const EfSynthExport *x)
{
    int rc = check_spec(x);
    if (rc) return rc;
    Export e = {.x = x, .W = x->neutral->width, .H = x->neutral->height, .np = n_panes(x)};
    ef_synth_export_size(x, 0, &e.CW, &e.CH);
    ef_synth_export_size(x, 1, &e.VW, &e.VH);
    for (int i = 0; i < e.np; i++)
        if (!(e.panes[i] = ef_image_clone(x->neutral))) {
            rc = ef_error_code();
            goto done;
        }
    if (e.np > 1 || x->curve_est) {
        if (!(e.canvas = ef_image_new(e.CW, e.CH, 3, EF_PIX_U8))) {
            rc = ef_error_code();
            goto done;
        }
    }
    if (x->video && (e.VW != e.CW || e.VH != e.CH) && !(e.vframe = ef_image_new(e.VW, e.VH, 3, EF_PIX_U8))) {
        rc = ef_error_code();
        goto done;
    }
    if (x->curve_est && !(e.curves = ef_plot_fap_curves_new(e.CW, e.CH - e.H, 4, 3, x->curve_est, x->curve_orig))) {
        rc = ef_error_code();
        goto done;
    }
    if ((rc = open_outputs(&e)) != 0 || (rc = write_frames(&e)) != 0) goto done;
    rc = commit(&e);
done:
    if (e.vw) ef_cv_video_writer_close(e.vw);
    if (e.tmp[0]) remove(e.tmp);
    ef_txn_abort(e.txn); /* leaves the folder as it was */
    ef_plot_fap_curves_free(e.curves);
    ef_image_free(e.canvas);
    ef_image_free(e.vframe);
    for (int i = 0; i < 3; i++) ef_image_free(e.panes[i]);
    return rc;
}
