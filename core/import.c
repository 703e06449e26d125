/* Corpus staging and the imports (core/import.h), moved from cli/cmd_import.c. */
#define _GNU_SOURCE
#include "core/import.h"

#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/ck.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/log.h"
#include "core/owned.h"
#include "core/lock.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/tem.h"
#include "core/trace.h"

#define PATH_SZ 4096

/* ---------------------------------------------------------------- frames ---- */

static int has_ext(const char *name, const char *ext)
{
    size_t n = strlen(name), e = strlen(ext);
    return n > e && strcasecmp(name + n - e, ext) == 0;
}

/* Copy into the staging folder (atomicity comes from the final rename; durability from the
 * fsync of each file before it). */
static int copy_file(const char *src, const char *dst)
{
    size_t len;
    char *data = ef_read_file(src, (size_t)1 << 30, &len);
    if (!data) return ef_error_code();
    /* checked write + fsync + close + rename (core/fsutil.h): the staged frame is on the disk
     * before the sequence is renamed into the corpus */
    int rc = ef_write_file_atomic(dst, data, len);
    free(data);
    return rc;
}

/* One frame into dst (a .png path): PNG files are decoded completely (so that a truncated or
 * corrupt file is refused here, not by the tracker later) and copied byte for byte; other
 * formats are decoded and written as PNG (gray when all three channels are equal). *width and
 * *height get the frame's size. */
int ef_import_frame(const char *src, const char *dst, int *width, int *height)
{
    int rc;
    if (has_ext(src, ".png")) {
        EfImage *full = ef_image_read(src, 1); /* decoded completely */
        if (!full) return ef_error_code();
        *width = full->width;
        *height = full->height;
        ef_image_free(full);
        return copy_file(src, dst);
    }
    EfImage *img = ef_image_read(src, 3);
    if (!img) return ef_error_code();
    *width = img->width;
    *height = img->height;
    const uint8_t *p = ef_image_u8(img);
    size_t n = (size_t)img->width * img->height;
    int gray = 1;
    for (size_t i = 0; i < n && gray; i++) gray = p[3 * i] == p[3 * i + 1] && p[3 * i] == p[3 * i + 2];
    if (gray) {
        EfImage *g = ef_image_to_gray(img);
        ef_image_free(img);
        if (!g) return ef_error_code();
        img = g;
    }
    rc = ef_image_write(dst, img);
    ef_image_free(img);
    return rc;
}

/* Every frame of a sequence must have the first frame's size (the tracker and the renderer
 * assume one size per sequence). w0 and h0 are 0 before the first frame. */
static int check_frame_size(const char *src, int w, int h, const char *first, int *w0, int *h0)
{
    if (*w0 == 0) {
        *w0 = w;
        *h0 = h;
        return 0;
    }
    if (w != *w0 || h != *h0)
        return ef_error_set(EF_ERR_FORMAT, "%s: expected a %dx%d frame like the sequence's first frame %s, got %dx%d", src,
                            *w0, *h0, first, w, h);
    return 0;
}

/* strcmp, except that runs of digits compare by their value: img2.png before img10.png (file
 * names written without zero padding keep their order). Equal values with different zero
 * padding fall back to strcmp, so the order is total. */
int ef_import_natural_cmp(const char *a, const char *b)
{
    const char *p = a, *q = b;
    while (*p && *q) {
        if (isdigit((unsigned char)*p) && isdigit((unsigned char)*q)) {
            const char *ps = p, *qs = q;
            while (*ps == '0') ps++;
            while (*qs == '0') qs++;
            const char *pe = ps, *qe = qs;
            while (isdigit((unsigned char)*pe)) pe++;
            while (isdigit((unsigned char)*qe)) qe++;
            if (pe - ps != qe - qs) return pe - ps < qe - qs ? -1 : 1;
            int d = strncmp(ps, qs, (size_t)(pe - ps));
            if (d) return d;
            p = pe;
            q = qe;
            continue;
        }
        if (*p != *q) return (unsigned char)*p < (unsigned char)*q ? -1 : 1;
        p++;
        q++;
    }
    if (*p || *q) return *p ? 1 : -1;
    return strcmp(a, b);
}

static int natural_cmp_qsort(const void *x, const void *y)
{
    return ef_import_natural_cmp(*(char *const *)x, *(char *const *)y);
}

int ef_import_write_meta(const char *path, double fps, const char *source)
{
    /* the source as an absolute path (a relative one names nothing once the shell has moved
     * on): resolved when it exists, else the working folder prefixed */
    char abs_src[8192], cwd[4096];
    char *real = source && source[0] ? realpath(source, NULL) : NULL;
    if (real) snprintf(abs_src, sizeof abs_src, "%s", real);
    else if (source && source[0] && source[0] != '/' && getcwd(cwd, sizeof cwd))
        snprintf(abs_src, sizeof abs_src, "%s/%s", cwd, source);
    else snprintf(abs_src, sizeof abs_src, "%s", source ? source : "");
    free(real);
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    fprintf(ef_atomic_stream(f), "fps=%.17g\nsource=%s\n", fps, abs_src);
    return ef_atomic_commit(f);
}

void ef_import_opts_default(EfImportOpts *o)
{
    memset(o, 0, sizeof *o);
    o->test_fraction = 0.2;
}

/* A one-sequence import's end: meta.txt, the corpus row, commit and finish (*st consumed
 * by the finish; left for the caller's abort on an earlier error). */
static int finish_one(EfImportStage **st, const EfImportOpts *o, int n, double fps, const char *source)
{
    char meta[PATH_SZ];
    int rc;
    if ((rc = ef_import_stage_path(*st, o->id, "meta.txt", meta, sizeof meta)) != 0 ||
        (rc = ef_import_write_meta(meta, fps, source)) != 0)
        return rc;
    EfCorpusSeq row;
    memset(&row, 0, sizeof row);
    snprintf(row.id, sizeof row.id, "%s", o->id);
    snprintf(row.emotion, sizeof row.emotion, "%s", o->emotion ? o->emotion : "unknown");
    snprintf(row.split, sizeof row.split, "%s", o->split ? o->split : "train");
    row.n_frames = n;
    if ((rc = ef_import_stage_commit_seq(*st, &row)) != 0) return rc;
    rc = ef_import_stage_finish(*st);
    *st = NULL;
    return rc;
}

/* ---------------------------------------------------------------- ck ---- */

int ef_import_ck(const char *ck_root, const char *corpus, const EfImportOpts *o, EfImportReport *rep)
{
    EfCkSeq *seqs = NULL;
    EfCorpusSeq *rows = NULL;
    EfImportStage *st = NULL;
    int nseq = 0, rc, progress = 0;
    memset(rep, 0, sizeof *rep);
    if ((rc = ef_ck_scan(ck_root, &seqs, &nseq)) != 0) return rc;
    if (nseq == 0) {
        ef_ck_free_seqs(seqs, nseq);
        return ef_error_set(EF_ERR_NOTFOUND, "%s/cohn-kanade-images: no sequences with images found", ck_root);
    }
    if (!(st = ef_import_stage_open(corpus))) {
        rc = ef_error_code();
        goto done;
    }
    long total = 0;
    for (int i = 0; i < nseq; i++) {
        if ((rc = ef_import_stage_check_new_id(st, seqs[i].id, o->force)) != 0) goto done;
        total += seqs[i].n_frames;
    }
    if (!(rows = ef_calloc((size_t)nseq, sizeof *rows))) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    long done_frames = 0;
    ef_progress_begin("import ck", total);
    progress = 1;
    for (int i = 0; i < nseq && rc == 0; i++) {
        const EfCkSeq *s = &seqs[i];
        EfCorpusSeq *row = &rows[i];
        snprintf(row->id, sizeof row->id, "%s", s->id);
        snprintf(row->emotion, sizeof row->emotion, "unknown");
        row->n_frames = s->n_frames;
        if (s->emotion_path) {
            int code;
            if ((rc = ef_ck_emotion_read(s->emotion_path, &code)) != 0) break;
            snprintf(row->emotion, sizeof row->emotion, "%s", ef_ck_emotion_name(code));
        }
        snprintf(row->split, sizeof row->split, "%s", ef_corpus_subject_is_test(s->id, o->test_fraction) ? "test" : "train");
        if ((rc = ef_import_stage_make_seq(st, s->id)) != 0) break;
        int w0 = 0, h0 = 0;
        for (int f = 0; f < s->n_frames && rc == 0; f++) {
            char name[64], dst[PATH_SZ];
            snprintf(name, sizeof name, "frames/%06d.png", f + 1);
            if ((rc = ef_import_stage_path(st, s->id, name, dst, sizeof dst)) != 0) break;
            int fw, fh;
            if ((rc = ef_import_frame(s->frames[f], dst, &fw, &fh)) != 0) break;
            if ((rc = check_frame_size(s->frames[f], fw, fh, s->frames[0], &w0, &h0)) != 0) break;
            if (s->landmarks[f]) {
                EfShape sh;
                if ((rc = ef_ck_landmarks_read(s->landmarks[f], &sh)) != 0) break;
                snprintf(name, sizeof name, "landmarks/%06d.pts", f + 1);
                if ((rc = ef_import_stage_path(st, s->id, name, dst, sizeof dst)) != 0) break;
                if ((rc = ef_pts_write(dst, &sh)) != 0) break;
                rep->n_landmarks++;
            }
            ef_progress_step(++done_frames);
        }
        if (rc == 0) {
            char meta[PATH_SZ];
            if ((rc = ef_import_stage_path(st, s->id, "meta.txt", meta, sizeof meta)) == 0)
                rc = ef_import_write_meta(meta, 30.0, s->frames[0]); /* CK+ was recorded at 30 frames/s */
        }
    }
    ef_progress_end();
    progress = 0;
    for (int i = 0; i < nseq && rc == 0; i++) rc = ef_import_stage_commit_seq(st, &rows[i]);
    if (rc) goto done;
    rc = ef_import_stage_finish(st);
    st = NULL;
    if (rc) goto done;
    rep->n_seqs = nseq;
    rep->n_frames = total;
    for (int i = 0; i < nseq; i++) rep->n_test += !strcmp(rows[i].split, "test");
done:
    if (progress) ef_progress_end();
    ef_import_stage_abort(st);
    free(rows);
    ef_ck_free_seqs(seqs, nseq);
    return rc;
}

/* ---------------------------------------------------------------- video ---- */

int ef_import_video(const EfImportVideo *v, const char *corpus, const EfImportOpts *o, EfImportReport *rep)
{
    EfImportStage *st = NULL;
    EfImage *img = NULL;
    int rc, n = 0;
    memset(rep, 0, sizeof *rep);
    if (!(st = ef_import_stage_open(corpus))) return ef_error_code();
    if ((rc = ef_import_stage_check_new_id(st, o->id, o->force)) != 0 || (rc = ef_import_stage_make_seq(st, o->id)) != 0)
        goto done;
    double fps = o->fps > 0 ? o->fps : v->fps;
    if (!(fps > 0 && fps <= 1000)) {
        ef_log_warn("%s: the video reports %g frames/s; using 25 (set --fps)", v->name, fps);
        fps = 25;
    }
    if (!(img = ef_image_new(v->width, v->height, 3, EF_PIX_U8))) {
        rc = ef_error_code();
        goto done;
    }
    ef_progress_begin("import video", v->frame_hint);
    for (;;) {
        rc = v->read_rgb(v->user, ef_image_u8(img));
        if (rc <= 0) break;
        char name[64], dst[PATH_SZ];
        snprintf(name, sizeof name, "frames/%06d.png", n + 1);
        if ((rc = ef_import_stage_path(st, o->id, name, dst, sizeof dst)) != 0) break;
        if ((rc = ef_image_write(dst, img)) != 0) break;
        ef_progress_step(++n);
    }
    ef_progress_end();
    if (rc < 0) goto done;
    if (n == 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s: no frames could be decoded", v->name);
        goto done;
    }
    /* OpenCV ends a damaged or cut stream quietly: say so when fewer frames came than the
     * container announces (the count is a hint, so this is a warning, not an error) */
    if (v->frame_hint > n)
        ef_log_warn("%s: decoded %d frames, the container announces %d: is the file cut short?", v->name, n, v->frame_hint);
    rc = finish_one(&st, o, n, fps, v->name);
    if (rc) goto done;
    *rep = (EfImportReport){.n_seqs = 1, .n_frames = n, .width = v->width, .height = v->height, .fps = fps};
done:
    ef_import_stage_abort(st);
    ef_image_free(img);
    return rc;
}

/* ---------------------------------------------------------------- frames ---- */

int ef_import_frames(const char *dir, const char *corpus, const EfImportOpts *o, EfImportReport *rep)
{
    char **names = NULL;
    int nn = 0, n = 0, nlm = 0, rc, progress = 0;
    EfImportStage *st = NULL;
    memset(rep, 0, sizeof *rep);
    if (!ef_is_dir(dir)) return ef_error_set(EF_ERR_NOTFOUND, "%s: no such folder", dir);
    if ((rc = ef_list_dir(dir, NULL, &names, &nn)) != 0) return rc;
    int nimg = 0;
    for (int i = 0; i < nn; i++) nimg += ef_image_is_image_name(names[i]);
    if (nimg == 0) {
        char exts[160] = "";
        for (int k = 0; ef_image_extensions[k]; k++)
            snprintf(exts + strlen(exts), sizeof exts - strlen(exts), "%s%s", k ? " " : "", ef_image_extensions[k]);
        rc = ef_error_set(EF_ERR_NOTFOUND, "%s: no images (%s)", dir, exts);
        goto done;
    }
    if (!(st = ef_import_stage_open(corpus))) {
        rc = ef_error_code();
        goto done;
    }
    if ((rc = ef_import_stage_check_new_id(st, o->id, o->force)) != 0 || (rc = ef_import_stage_make_seq(st, o->id)) != 0)
        goto done;
    qsort(names, (size_t)nn, sizeof *names, natural_cmp_qsort); /* frame2.png before frame10.png */
    int w0 = 0, h0 = 0;
    char first[256] = "";
    ef_progress_begin("import frames", nimg);
    progress = 1;
    for (int i = 0; i < nn && rc == 0; i++) {
        if (!ef_image_is_image_name(names[i])) continue;
        char src[PATH_SZ], dst[PATH_SZ], name[64];
        if ((rc = ef_path_join(src, sizeof src, dir, names[i])) != 0) break;
        snprintf(name, sizeof name, "frames/%06d.png", n + 1);
        if ((rc = ef_import_stage_path(st, o->id, name, dst, sizeof dst)) != 0) break;
        int fw, fh;
        if ((rc = ef_import_frame(src, dst, &fw, &fh)) != 0) break;
        if ((rc = check_frame_size(src, fw, fh, first, &w0, &h0)) != 0) break;
        if (n == 0) snprintf(first, sizeof first, "%s", names[i]);
        char pts[PATH_SZ]; /* landmarks beside the image */
        const char *dot = strrchr(src, '.');
        if (snprintf(pts, sizeof pts, "%.*s.pts", (int)(dot - src), src) < (int)sizeof pts && ef_is_file(pts)) {
            EfShape sh;
            if ((rc = ef_pts_read(pts, &sh)) != 0) break;
            snprintf(name, sizeof name, "landmarks/%06d.pts", n + 1);
            if ((rc = ef_import_stage_path(st, o->id, name, dst, sizeof dst)) != 0 || (rc = ef_pts_write(dst, &sh)) != 0) break;
            nlm++;
        }
        ef_progress_step(++n);
    }
    ef_progress_end();
    progress = 0;
    if (rc) goto done;
    rc = finish_one(&st, o, n, o->fps > 0 ? o->fps : 25.0, dir);
    if (rc) goto done;
    *rep = (EfImportReport){.n_seqs = 1, .n_frames = n, .n_landmarks = nlm, .width = w0, .height = h0};
done:
    if (progress) ef_progress_end();
    ef_import_stage_abort(st);
    ef_free_names(names, nn);
    return rc;
}

/* A file about to be replaced by --force that the import cannot prove it wrote (a trace, a
 * .pts someone made): copied to <path>.backup-<date> first, and said. */
static int keep_backup_of(const char *path)
{
    char base[PATH_SZ], bak[PATH_SZ];
    if (snprintf(base, sizeof base, "%s.backup", path) >= (int)sizeof base) return ef_error_set(EF_ERR_RANGE, "%s: path too long", path);
    int rc = ef_backup_name(bak, sizeof bak, base);
    if (rc) return rc;
    if (link(path, bak) != 0) return ef_error_set(EF_ERR_IO, "%s: cannot keep a backup as %s: %s", path, bak, strerror(errno));
    ef_log_warn("%s: replaced (--force); the previous file is kept as %s", path, bak);
    return 0;
}

/* ---------------------------------------------------------------- tem ---- */

int ef_import_tem(const char *dir, const char *out_dir, int force, int *n_out)
{
    char **names = NULL;
    int nn = 0, nw = 0, rc = 0, made_out = 0;
    EfShape *shapes = NULL;
    *n_out = 0;
    if (!ef_is_dir(dir)) return ef_error_set(EF_ERR_NOTFOUND, "%s: no such folder", dir);
    if ((rc = ef_list_dir(dir, ".tem", &names, &nn)) != 0) return rc;
    if (nn == 0) {
        rc = ef_error_set(EF_ERR_NOTFOUND, "%s: no .tem files", dir);
        goto done;
    }
    if (!(shapes = ef_calloc((size_t)nn, sizeof *shapes))) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (int i = 0; i < nn; i++) {
        char src[PATH_SZ], dst[PATH_SZ];
        if ((rc = ef_path_join(src, sizeof src, dir, names[i])) != 0) goto done;
        if ((rc = ef_tem_read_ibug68(src, &shapes[i])) != 0) goto done;
        names[i][strlen(names[i]) - 4] = '\0';
        if (snprintf(dst, sizeof dst, "%s/%s.pts", out_dir, names[i]) >= (int)sizeof dst) {
            rc = ef_error_set(EF_ERR_RANGE, "%s: path too long", out_dir);
            goto done;
        }
        if (!force && ef_is_file(dst)) {
            rc = ef_error_set(EF_ERR_USAGE, "%s: exists (use --force to overwrite)", dst);
            goto done;
        }
    }
    /* only a folder this call creates is removed on failure: never an existing path (a file
     * or device named as out_dir is refused here) */
    struct stat sb;
    if (stat(out_dir, &sb) == 0 && !S_ISDIR(sb.st_mode)) {
        rc = ef_error_set(EF_ERR_USAGE, "%s: exists and is not a folder", out_dir);
        goto done;
    }
    made_out = lstat(out_dir, &sb) != 0;
    if ((rc = ef_mkdirs(out_dir)) != 0) goto done;
    for (nw = 0; nw < nn; nw++) {
        char dst[PATH_SZ];
        snprintf(dst, sizeof dst, "%s/%s.pts", out_dir, names[nw]);
        if (ef_path_kind(dst) == 'f' && (rc = keep_backup_of(dst)) != 0) goto done; /* --force: the old one kept */
        if ((rc = ef_pts_write(dst, &shapes[nw])) != 0) goto done;
    }
    *n_out = nn;
done:
    if (rc) {
        const int code = ef_error_code();
        char msg[1200];
        snprintf(msg, sizeof msg, "%s", ef_error_message());
        if (made_out) ef_remove_tree(out_dir);
        else if (!force) /* files written before the failure were new (or --force'd): remove the new ones */
            for (int i = 0; i < nw; i++) {
                char dst[PATH_SZ];
                snprintf(dst, sizeof dst, "%s/%s.pts", out_dir, names[i]);
                unlink(dst);
            }
        ef_error_set(code ? code : rc, "%s", msg);
    }
    free(shapes);
    ef_free_names(names, nn);
    return rc;
}

/* ---------------------------------------------------------------- carma ---- */


int ef_import_carma(const char *eval_path, const char *act_path, const char *corpus, const char *id,
                    const char *rater, double fps, int force, EfImportReport *rep)
{
    EfTrace *t = NULL, *r = NULL;
    EfLock *lock = NULL;
    int rc;
    memset(rep, 0, sizeof *rep);
    char name[128];
    if ((rc = ef_trace_file_name(rater, name, sizeof name)) != 0) return rc;
    EfCorpus *c = ef_corpus_open(corpus);
    if (!c) return ef_error_code();
    const int i = ef_corpus_lookup(c, id);
    if (i < 0) {
        rc = i;
        goto done;
    }
    if ((rc = ef_corpus_seq_path(c, id, name, rep->path, sizeof rep->path)) != 0) goto done;
    {   /* the sequence lock: no other writer on it, and never through a linked seq/ or seq/<id> */
        char sd[PATH_SZ];
        if ((rc = ef_corpus_seq_path(c, id, NULL, sd, sizeof sd)) != 0) goto done;
        if (!(lock = ef_lock_dir(sd))) {
            rc = ef_error_code();
            goto done;
        }
    }
    if (!force && ef_is_file(rep->path)) {
        rc = ef_error_set(EF_ERR_USAGE, "%s: exists (use --force to replace it)", rep->path);
        goto done;
    }
    if (fps <= 0) fps = ef_corpus_seq_fps(c, id);
    const int nf = ef_corpus_seq(c, i)->n_frames;
    if (nf < 1) {
        rc = ef_error_set(EF_ERR_RANGE, "%s: sequence '%s' has no frames", corpus, id);
        goto done;
    }
    if ((rc = ef_carma_import(eval_path, act_path, fps, &t)) != 0 || (rc = ef_trace_resample(t, fps, nf, &r)) != 0)
        goto done;
    if (ef_path_kind(rep->path) == 'f' && (rc = keep_backup_of(rep->path)) != 0) goto done; /* --force: the old trace kept */
    if ((rc = ef_trace_write(rep->path, r)) != 0) goto done;
    rep->n_seqs = 1;
    rep->n_frames = nf;
    rep->fps = fps;
    rep->rated_seconds = t->time[t->n - 1];
done:
    ef_lock_release(lock);
    ef_trace_free(t);
    ef_trace_free(r);
    ef_corpus_free(c);
    return rc;
}
