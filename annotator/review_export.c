/* emofap annotator: the review's exports (see review.h): the side by side of the sequence and
 * the live face's video, on a thread with its own renderer, written as temporaries, read back
 * and renamed. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "adapters/cv.h"
#include "annotator/review_internal.h"
#include "core/alloc.h"
#include "core/error.h"
#include "core/tmpname.h"
#include "core/fsutil.h"

/* ---------------------------------------------------------------- export */

static void pane_width(int w, int h, int H, int *out)
{
    int pw = (int)lround((double)w * H / h);
    *out = pw < 1 ? 1 : pw;
}

/* n_panes panes at the neutral's height and aspect, even sizes for video codecs */
static void composite_size(const EfReview *r, int n_panes, int *w, int *h)
{
    /* the original frames and the neutral come from the same video: one height for all */
    int H = r->neutral->height, pw;
    pane_width(r->neutral->width, r->neutral->height, H, &pw);
    *w = n_panes * pw;
    *h = H;
    if (*w % 2) (*w)++;
    if (*h % 2) (*h)++;
}

void ef_review_export_size(const EfReview *r, int with_extracted, int *w, int *h)
{
    composite_size(r, 2 + (with_extracted && r->ext ? 1 : 0), w, h);
}

/* copies img (any size) into the canvas at x0, scaled to height H and width pw (its own
 * aspect: pw = its width * H / its height), at most maxw columns */
static int blit(EfImage *canvas, int x0, int H, const EfImage *img, uint8_t *scratch, int pw, int maxw)
{
    const uint8_t *src = ef_image_u8(img);
    if (img->width != pw || img->height != H) {
        if (ef_cv_resize(src, img->width, img->height, 3, scratch, pw, H) != 0) return ef_error_code();
        src = scratch;
    }
    uint8_t *dst = ef_image_u8(canvas);
    for (int y = 0; y < H && y < canvas->height; y++) {
        int n = pw < maxw ? pw : maxw;
        if (x0 + n > canvas->width) n = canvas->width - x0;
        memcpy(dst + ((size_t)y * canvas->width + x0) * 3, src + (size_t)y * pw * 3, (size_t)n * 3);
    }
    return 0;
}

static void set_ex_progress(EfReview *r, int done)
{
    pthread_mutex_lock(&r->mu);
    r->ex_done_frames = done;
    pthread_mutex_unlock(&r->mu);
}

/* One export: the side by side (original | estimate | extracted) of the sequence, or the live
 * face alone (its recorded FAPs). The thread has its own renderer and owns the job. */
typedef struct {
    EfReview *r;
    double *fap; /* n x 12, owned: the synthesized pane */
    int n;
    int with_orig, with_ext;
    double fps;
    char png[4096], mp4[4096];
} ExportJob;

/* Reads path back through the project's video reader: exactly n frames of w x h, else an
 * error naming the file (a writer that silently drops frames or writes nothing is caught). */
static int verify_video(const char *path, int n, int w, int h)
{
    EfCvVideo *v = ef_cv_video_open(path);
    if (!v) return ef_error_prefix("%s: written but cannot be read back", path);
    int rc = 0, got = 0, vw = ef_cv_video_width(v), vh = ef_cv_video_height(v);
    uint8_t *buf = vw == w && vh == h ? malloc((size_t)w * h * 3) : NULL;
    if (vw != w || vh != h) rc = ef_error_set(EF_ERR_FORMAT, "%s: read back as %dx%d, written %dx%d", path, vw, vh, w, h);
    else if (!buf) rc = ef_error_set(EF_ERR_NOMEM, "export: no memory");
    else {
        int k;
        while ((k = ef_cv_video_read_rgb(v, buf)) == 1) got++;
        if (k < 0) rc = ef_error_prefix("%s: frame %d", path, got + 1);
        else if (got != n) rc = ef_error_set(EF_ERR_FORMAT, "%s: %d frames read back, %d written", path, got, n);
    }
    free(buf);
    ef_cv_video_close(v);
    return rc;
}

/* A hidden temporary beside target, unique to this process and export:
 * DIR/.BASE.export-PID-K + ext (ext "" for a folder); earlier ones of dead processes are
 * removed first (a killed export's leftovers). */
static int export_tmp_name(char *out, size_t cap, const char *target, const char *ext)
{
    const char *slash = strrchr(target, '/');
    const int dl = slash ? (int)(slash - target) : 1;
    const char *dir = slash ? target : ".", *base = slash ? slash + 1 : target;
    char d[4200], prefix[4200];
    snprintf(d, sizeof d, "%.*s", dl, dir);
    snprintf(prefix, sizeof prefix, ".%.4000s.export-", base);
    ef_remove_dead_partials(d, prefix);
    return ef_temp_name(out, cap, target, "export", ext); /* core/tmpname.h */
}

static void *export_worker(void *arg)
{
    ExportJob *job = arg;
    EfReview *r = job->r;
    int rc = 0, W, H;
    composite_size(r, job->with_orig + 1 + job->with_ext, &W, &H);
    const int Hn = r->neutral->height;
    int pw;
    pane_width(r->neutral->width, r->neutral->height, Hn, &pw);
    char tmpdir[4200], tmpmp4[4200], path[8400];
    tmpdir[0] = tmpmp4[0] = '\0';
    EfSynthRenderer *ren = ef_synth_renderer_new(r->neutral, &r->neutral_shape);
    EfImage *canvas = ef_image_new(W, H, 3, EF_PIX_U8);
    EfImage *syn = ef_image_clone(r->neutral);
    uint8_t *scratch = malloc((size_t)pw * Hn * 3);
    EfCvVideoWriter *vw = NULL;
    if (!ren || !canvas || !syn || !scratch) {
        rc = ef_error_code() ? ef_error_code() : ef_error_set(EF_ERR_NOMEM, "export: no memory");
        goto done;
    }
    memset(canvas->data, 0, (size_t)W * H * 3);
    if (job->png[0]) {
        if ((rc = export_tmp_name(tmpdir, sizeof tmpdir, job->png, "")) != 0) goto done;
        if (mkdir(tmpdir, 0777) != 0) { /* a fresh name: never a folder of the user's */
            rc = ef_error_set(EF_ERR_IO, "%s: cannot create: %s", tmpdir, strerror(errno));
            tmpdir[0] = '\0';
            goto done;
        }
    }
    if (job->mp4[0]) {
        /* the temporary keeps the extension: OpenCV picks the container from it */
        const char *dot = strrchr(job->mp4, '.');
        const char *slash = strrchr(job->mp4, '/');
        if (!dot || (slash && dot < slash)) dot = job->mp4 + strlen(job->mp4);
        if ((rc = export_tmp_name(tmpmp4, sizeof tmpmp4, job->mp4, dot)) != 0) goto done;
        if (!(vw = ef_cv_video_writer_open(tmpmp4, W, H, job->fps))) {
            rc = ef_error_code();
            tmpmp4[0] = '\0';
            goto done;
        }
    }
    for (int t = 0; t < job->n; t++) {
        if (atomic_load(&r->ex_cancel)) {
            rc = ef_error_set(EF_ERR_USAGE, "export cancelled");
            goto done;
        }
        int x = 0;
        if (job->with_orig) {
            int fi = t < r->n_frame_files ? t : r->n_frame_files - 1;
            snprintf(path, sizeof path, "%s/frames/%s", r->seq_dir, r->frames[fi]);
            EfImage *orig = ef_image_read(path, 3);
            if (!orig) {
                rc = ef_error_code();
                goto done;
            }
            int opw;
            pane_width(orig->width, orig->height, Hn, &opw);
            uint8_t *osc = opw == pw ? scratch : malloc((size_t)opw * Hn * 3);
            rc = osc ? blit(canvas, 0, Hn, orig, osc, opw, pw) : ef_error_set(EF_ERR_NOMEM, "export: no memory");
            if (osc != scratch) free(osc);
            ef_image_free(orig);
            if (rc) goto done;
            x = pw;
        }
        if ((rc = ef_synth_renderer_fap(ren, r->map, job->fap + (size_t)t * NF, syn, NULL)) != 0) goto done;
        if ((rc = blit(canvas, x, Hn, syn, scratch, pw, pw)) != 0) goto done;
        if (job->with_ext) {
            if ((rc = ef_synth_renderer_fap(ren, r->map, r->ext + (size_t)t * NF, syn, NULL)) != 0) goto done;
            if ((rc = blit(canvas, x + pw, Hn, syn, scratch, pw, pw)) != 0) goto done;
        }
        if (job->png[0]) {
            snprintf(path, sizeof path, "%s/%06d.png", tmpdir, t + 1);
            if ((rc = ef_image_write(path, canvas)) != 0) goto done;
        }
        if (vw && (rc = ef_cv_video_writer_write_rgb(vw, ef_image_u8(canvas))) != 0) goto done;
        set_ex_progress(r, t + 1);
    }
    if (vw) {
        rc = ef_cv_video_writer_close(vw);
        vw = NULL;
        if (rc || (rc = verify_video(tmpmp4, job->n, W, H)) != 0) goto done;
        if (rename(tmpmp4, job->mp4) != 0) {
            rc = ef_error_set(EF_ERR_IO, "%s: cannot rename to %s: %s", tmpmp4, job->mp4, strerror(errno));
            goto done;
        }
        tmpmp4[0] = '\0';
    }
    if (job->png[0] && rename(tmpdir, job->png) != 0) { /* refused over a non-empty folder */
        rc = ef_error_set(EF_ERR_IO, "%s: cannot rename to %s: %s", tmpdir, job->png, strerror(errno));
        if (job->mp4[0]) remove(job->mp4); /* all or nothing */
        goto done;
    }
done:
    if (vw) ef_cv_video_writer_close(vw);
    if (rc) {
        if (tmpmp4[0]) remove(tmpmp4);
        if (tmpdir[0]) ef_remove_tree(tmpdir); /* only the folder this export made */
    }
    pthread_mutex_lock(&r->mu);
    if (rc) snprintf(r->ex_msg, sizeof r->ex_msg, "%s", ef_error_message());
    else r->ex_msg[0] = '\0';
    r->ex_finished = 1;
    pthread_mutex_unlock(&r->mu);
    free(scratch);
    ef_image_free(syn);
    ef_image_free(canvas);
    ef_synth_renderer_free(ren);
    free(job->fap);
    free(job);
    return NULL;
}

/* Starts the export thread on a copy of n x 12 FAPs. */
static int export_launch(EfReview *r, const double *fap, int n, double fps, int with_orig, int with_ext, const char *png_dir,
                         const char *mp4_path, int live)
{
    if (r->ex_running) return ef_error_set(EF_ERR_USAGE, "export: one is running");
    if (!png_dir && !mp4_path) return ef_error_set(EF_ERR_USAGE, "export: nothing to write");
    if (png_dir && (ef_is_dir(png_dir) || ef_is_file(png_dir))) return ef_error_set(EF_ERR_USAGE, "export: %s exists", png_dir);
    if (mp4_path && (ef_is_dir(mp4_path) || ef_is_file(mp4_path))) return ef_error_set(EF_ERR_USAGE, "export: %s exists", mp4_path);
    ExportJob *job = calloc(1, sizeof *job);
    double *copy = ef_malloc_array((size_t)n * NF, sizeof *copy);
    if (!job || !copy) {
        free(job);
        free(copy);
        return ef_error_set(EF_ERR_NOMEM, "export: no memory");
    }
    memcpy(copy, fap, sizeof(double) * (size_t)n * NF);
    *job = (ExportJob){.r = r, .fap = copy, .n = n, .with_orig = with_orig, .with_ext = with_ext, .fps = fps};
    snprintf(job->png, sizeof job->png, "%s", png_dir ? png_dir : "");
    snprintf(job->mp4, sizeof job->mp4, "%s", mp4_path ? mp4_path : "");
    atomic_store(&r->ex_cancel, 0);
    r->ex_done_frames = 0;
    r->ex_total = n;
    r->ex_finished = 0;
    r->ex_msg[0] = '\0';
    r->ex_live = live;
    if (pthread_create(&r->ex_th, NULL, export_worker, job) != 0) {
        free(copy);
        free(job);
        return ef_error_set(EF_ERR_INTERNAL, "export: cannot start a thread");
    }
    r->ex_running = 1;
    return 0;
}

int ef_review_export_start(EfReview *r, const char *png_dir, const char *mp4_path, int with_extracted)
{
    if (!r->res.valid) return ef_error_set(EF_ERR_USAGE, "export: no estimate yet");
    return export_launch(r, r->est, r->T, r->fps, 1, with_extracted && r->ext, png_dir, mp4_path, 0);
}

int ef_review_live_export_start(EfReview *r, const char *mp4_path)
{
    if (!mp4_path) return ef_error_set(EF_ERR_USAGE, "live video: no path");
    if (r->live_n < 1) return ef_error_set(EF_ERR_USAGE, "live video: nothing recorded");
    return export_launch(r, r->live_f, r->live_n, ef_review_live_fps_(r), 0, 0, NULL, mp4_path, 1);
}

void ef_review_live_video_size(const EfReview *r, int *w, int *h) { composite_size(r, 1, w, h); }

int ef_review_export_poll(EfReview *r, double *frac, int *finished, char *msg, size_t msg_sz)
{
    *finished = 0;
    if (!r->ex_running) {
        *frac = 0;
        return 0;
    }
    pthread_mutex_lock(&r->mu);
    *frac = r->ex_total > 0 ? (double)r->ex_done_frames / r->ex_total : 0;
    int fin = r->ex_finished;
    if (fin && msg) snprintf(msg, msg_sz, "%s", r->ex_msg);
    pthread_mutex_unlock(&r->mu);
    if (!fin) return 1;
    pthread_join(r->ex_th, NULL);
    r->ex_running = 0;
    *finished = 1;
    return 0;
}

void ef_review_export_cancel(EfReview *r)
{
    if (r->ex_running) atomic_store(&r->ex_cancel, 1);
}
