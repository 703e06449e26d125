/* emofap import: bring data into a corpus.
 *   import ck CK_ROOT CORPUS          a Cohn-Kanade (CK+) tree
 *   import video FILE CORPUS --id ID  the frames of a video
 *   import frames DIR CORPUS --id ID  a folder of images
 *   import tem DIR OUT_DIR            Psychomorph .tem (FRL template) -> 68-point .pts
 *   import carma EVAL [ACT] CORPUS --id ID --rater R   CARMA ratings -> trace.<rater>.csv
 *
 * Every sequence is written into a staging folder CORPUS/seq/.import-XXXXXX/<id>/ and renamed
 * into place only when all of it was written; corpus.tsv is rewritten atomically last. On any
 * failure the staging folder (and a corpus folder this command created) is removed. */
#define _GNU_SOURCE
#include <ctype.h>
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "adapters/cv.h"
#include "adapters/oiio.h"
#include "cli/cli.h"
#include "core/alloc.h"
#include "core/ck.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/log.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/tem.h"
#include "core/trace.h"

#define PATH_SZ 4096

/* ---------------------------------------------------------------- options ---- */

typedef struct {
    const char *pos[4];
    int npos;
    const char *id, *emotion, *split, *rater;
    double fps;            /* 0 = not given */
    double test_fraction;  /* ck */
    int force;
} Opts;

/* Parses argv[1..] (argv[0] = the sub-subcommand). Returns 0 or the exit code 2. */
static int parse_opts(const char *cmd, int argc, char **argv, Opts *o, int maxpos)
{
    memset(o, 0, sizeof *o);
    o->test_fraction = 0.2;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char **dst = NULL;
        if (!strcmp(a, "--id")) dst = &o->id;
        else if (!strcmp(a, "--emotion")) dst = &o->emotion;
        else if (!strcmp(a, "--split")) dst = &o->split;
        else if (!strcmp(a, "--rater")) dst = &o->rater;
        if (dst) {
            if (i + 1 >= argc) return ef_cli_usage_error(cmd, "%s needs a value", a);
            *dst = argv[++i];
            continue;
        }
        if (!strcmp(a, "--force")) {
            o->force = 1;
        } else if (!strcmp(a, "--fps")) {
            if (i + 1 >= argc) return ef_cli_usage_error(cmd, "--fps needs a value");
            if (!ef_cli_parse_double(cmd, "--fps", argv[++i], 0.001, 1000, &o->fps)) return 2;
        } else if (!strcmp(a, "--test-fraction")) {
            if (i + 1 >= argc) return ef_cli_usage_error(cmd, "--test-fraction needs a value");
            if (!ef_cli_parse_double(cmd, "--test-fraction", argv[++i], 0, 1, &o->test_fraction)) return 2;
        } else if (a[0] == '-' && a[1] != '\0') {
            return ef_cli_usage_error(cmd, "unknown option '%s'", a);
        } else {
            if (o->npos >= maxpos) return ef_cli_usage_error(cmd, "too many arguments ('%s')", a);
            o->pos[o->npos++] = a;
        }
    }
    return 0;
}

static int valid_word(const char *s)
{
    if (!s || !*s || strlen(s) >= 32) return 0;
    for (const char *p = s; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || *p == '_')) return 0;
    return 1;
}

/* Checks --id/--emotion/--split for video and frames. */
static int check_seq_opts(const char *cmd, const Opts *o)
{
    if (!o->id) return ef_cli_usage_error(cmd, "--id ID is required");
    if (!ef_corpus_valid_id(o->id))
        return ef_cli_usage_error(cmd, "--id '%s': expected letters, digits, '_', '.', '-' (under 128 characters)", o->id);
    if (o->emotion && !valid_word(o->emotion))
        return ef_cli_usage_error(cmd, "--emotion '%s': expected a lower-case word such as happy, surprise, unknown", o->emotion);
    if (o->split && strcmp(o->split, "train") && strcmp(o->split, "test"))
        return ef_cli_usage_error(cmd, "--split '%s': expected train or test", o->split);
    return 0;
}

/* ---------------------------------------------------------------- staging ---- */

typedef struct {
    EfCorpus *corpus;
    char root[PATH_SZ];
    char stage[PATH_SZ];   /* "" until made */
    int root_existed;      /* the folder existed before this command */
    int had_tsv;           /* corpus.tsv existed before this command */
    int created;           /* this command (tried to) create the corpus */
} Stage;

/* Opens (or creates) the corpus and makes the staging folder. */
static int stage_open(Stage *st, const char *root)
{
    memset(st, 0, sizeof *st);
    if (snprintf(st->root, sizeof st->root, "%s", root) >= (int)sizeof st->root)
        return ef_error_set(EF_ERR_RANGE, "%s: path too long", root);
    char tsv[PATH_SZ];
    int rc = ef_path_join(tsv, sizeof tsv, root, "corpus.tsv");
    if (rc) return rc;
    /* a path that exists but is not a folder is refused before anything is made, so that the
     * clean-up of a failed import (which removes a corpus folder it created) never touches it */
    struct stat sb;
    if (stat(root, &sb) == 0 && !S_ISDIR(sb.st_mode))
        return ef_error_set(EF_ERR_USAGE, "%s: exists and is not a folder", root);
    st->root_existed = lstat(root, &sb) == 0;
    st->had_tsv = ef_is_file(tsv);
    if (st->root_existed && !st->had_tsv) {
        /* refuse to turn an unrelated non-empty folder into a corpus */
        char **names = NULL, **subs = NULL;
        int nf = 0, nd = 0;
        if (ef_list_dir(root, NULL, &names, &nf) == 0 && ef_list_subdirs(root, &subs, &nd) == 0 && (nf || nd)) {
            ef_free_names(names, nf);
            ef_free_names(subs, nd);
            return ef_error_set(EF_ERR_USAGE, "%s: exists, is not empty and has no corpus.tsv: not a corpus", root);
        }
        ef_free_names(names, nf);
        ef_free_names(subs, nd);
    }
    st->created = !st->had_tsv;
    st->corpus = st->had_tsv ? ef_corpus_open(root) : ef_corpus_create(root);
    if (!st->corpus) return ef_error_code();
    char seqdir[PATH_SZ];
    if ((rc = ef_path_join(seqdir, sizeof seqdir, root, "seq")) != 0 || (rc = ef_mkdirs(seqdir)) != 0) return rc;
    if (snprintf(st->stage, sizeof st->stage, "%s/.import-XXXXXX", seqdir) >= (int)sizeof st->stage)
        return ef_error_set(EF_ERR_RANGE, "%s: path too long", seqdir);
    if (!mkdtemp(st->stage)) {
        rc = ef_error_set(EF_ERR_IO, "%s: cannot create a staging folder: %s", seqdir, strerror(errno));
        st->stage[0] = '\0';
        return rc;
    }
    return 0;
}

/* Path of a file of sequence id inside the staging folder: stage/id[/name]. */
static int stage_path(const Stage *st, const char *id, const char *name, char *out, size_t outsz)
{
    int w = name ? snprintf(out, outsz, "%s/%s/%s", st->stage, id, name) : snprintf(out, outsz, "%s/%s", st->stage, id);
    if (w < 0 || (size_t)w >= outsz) return ef_error_set(EF_ERR_RANGE, "path too long for sequence '%s'", id);
    return 0;
}

static int stage_make_seq(const Stage *st, const char *id)
{
    char p[PATH_SZ];
    int rc;
    if ((rc = stage_path(st, id, "frames", p, sizeof p)) != 0 || (rc = ef_mkdirs(p)) != 0) return rc;
    if ((rc = stage_path(st, id, "landmarks", p, sizeof p)) != 0 || (rc = ef_mkdirs(p)) != 0) return rc;
    return 0;
}

/* Moves stage/<id> to seq/<id> (replacing an old one) and records s in the corpus. */
static int stage_commit_seq(Stage *st, const EfCorpusSeq *s)
{
    char src[PATH_SZ], dst[PATH_SZ], old[PATH_SZ];
    int rc;
    if ((rc = stage_path(st, s->id, NULL, src, sizeof src)) != 0) return rc;
    if ((rc = ef_corpus_seq_path(st->corpus, s->id, NULL, dst, sizeof dst)) != 0) return rc;
    if (snprintf(old, sizeof old, "%s/.old-%s", st->stage, s->id) >= (int)sizeof old)
        return ef_error_set(EF_ERR_RANGE, "path too long for sequence '%s'", s->id);
    struct stat sb;
    int replaced = 0;
    if (lstat(dst, &sb) == 0) {
        if (rename(dst, old) != 0) return ef_error_set(EF_ERR_IO, "%s: cannot move aside: %s", dst, strerror(errno));
        replaced = 1;
    }
    if (rename(src, dst) != 0) {
        rc = ef_error_set(EF_ERR_IO, "%s: cannot move into place: %s", dst, strerror(errno));
        if (replaced) rename(old, dst);
        return rc;
    }
    return ef_corpus_put(st->corpus, s);
}

/* Removes the staging folder; on failure also what this command created. */
static void stage_close(Stage *st, int failed)
{
    int code = ef_error_code();
    char msg[1200];
    snprintf(msg, sizeof msg, "%s", ef_error_message());
    if (st->stage[0]) ef_remove_tree(st->stage);
    if (failed && st->created) {
        if (!st->root_existed) {
            ef_remove_tree(st->root);
        } else {
            char p[PATH_SZ];
            if (ef_path_join(p, sizeof p, st->root, "corpus.tsv") == 0) unlink(p);
            if (ef_path_join(p, sizeof p, st->root, "seq") == 0) rmdir(p);
        }
    }
    ef_corpus_free(st->corpus);
    st->corpus = NULL;
    if (failed) ef_error_set(code ? code : EF_ERR_INTERNAL, "%s", msg); /* keep the original message */
}

/* ---------------------------------------------------------------- frames ---- */

static int has_ext(const char *name, const char *ext)
{
    size_t n = strlen(name), e = strlen(ext);
    return n > e && strcasecmp(name + n - e, ext) == 0;
}

static int is_image_name(const char *n)
{
    return has_ext(n, ".png") || has_ext(n, ".jpg") || has_ext(n, ".jpeg") || has_ext(n, ".tif") || has_ext(n, ".tiff") ||
           has_ext(n, ".bmp") || has_ext(n, ".ppm") || has_ext(n, ".pgm");
}

/* Plain copy (inside the staging folder: atomicity comes from the final rename). */
static int copy_file(const char *src, const char *dst)
{
    size_t len;
    char *data = ef_read_file(src, (size_t)1 << 30, &len);
    if (!data) return ef_error_code();
    FILE *fp = fopen(dst, "wb");
    int rc = 0;
    if (!fp) rc = ef_error_set(EF_ERR_IO, "%s: cannot create: %s", dst, strerror(errno));
    else {
        if (fwrite(data, 1, len, fp) != len) rc = ef_error_set(EF_ERR_IO, "%s: write failed", dst);
        if (fclose(fp) != 0 && !rc) rc = ef_error_set(EF_ERR_IO, "%s: write failed", dst);
    }
    free(data);
    return rc;
}

/* One frame into dst (a .png path): PNG files are decoded completely (so that a truncated or
 * corrupt file is refused here, not by the tracker later) and copied byte for byte; other
 * formats are decoded and written as PNG (gray when all three channels are equal). *width and
 * *height get the frame's size. */
static int import_frame(const char *src, const char *dst, int *width, int *height)
{
    int w, h, rc;
    if (has_ext(src, ".png")) {
        if ((rc = ef_oiio_read_size(src, &w, &h)) != 0) return rc;
        if (w < 1 || h < 1) return ef_error_set(EF_ERR_FORMAT, "%s: empty image", src);
        uint8_t *pix = ef_malloc_array((size_t)w * (size_t)h, 1);
        if (!pix) return EF_ERR_NOMEM;
        rc = ef_oiio_read_u8(src, w, h, 1, pix);
        free(pix);
        if (rc) return rc;
        *width = w;
        *height = h;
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
static int natural_cmp(const char *a, const char *b)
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
    return natural_cmp(*(char *const *)x, *(char *const *)y);
}

static int write_meta(const char *path, double fps, const char *source)
{
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    fprintf(ef_atomic_stream(f), "fps=%.17g\nsource=%s\n", fps, source);
    return ef_atomic_commit(f);
}

/* Refuses an id that is already in the corpus (or has a folder) unless force. */
static int check_new_id(const Stage *st, const char *id, int force)
{
    char p[PATH_SZ];
    int rc = ef_corpus_seq_path(st->corpus, id, NULL, p, sizeof p);
    if (rc) return rc;
    if (!force && (ef_corpus_find(st->corpus, id) >= 0 || ef_is_dir(p)))
        return ef_error_set(EF_ERR_USAGE, "%s: sequence '%s' already exists (use --force to replace it)", st->root, id);
    return 0;
}

/* ---------------------------------------------------------------- import ck ---- */

static void help_ck(void)
{
    printf("usage: emofap import ck CK_ROOT CORPUS [--test-fraction F] [--force]\n"
           "\n"
           "Imports a Cohn-Kanade (CK+) tree into CORPUS (created if absent):\n"
           "  CK_ROOT/cohn-kanade-images/S005/001/S005_001_00000001.png   frames\n"
           "  CK_ROOT/Landmarks/S005/001/S005_001_00000001_landmarks.txt  68 points per frame (optional)\n"
           "  CK_ROOT/Emotion/S005/001/S005_001_00000011_emotion.txt      emotion code (optional)\n"
           "Each sequence becomes CORPUS/seq/S005_001/ with frames/NNNNNN.png (1-based) and\n"
           "landmarks/NNNNNN.pts; its emotion is the CK+ code's name (0 neutral, 1 anger, 2 contempt,\n"
           "3 disgust, 4 fear, 5 happy, 6 sadness, 7 surprise) or 'unknown' without an emotion file.\n"
           "Sequences are split train/test by subject (S005), deterministically.\n"
           "\n"
           "options:\n"
           "  --test-fraction F  share of subjects put in the test split, 0..1 (default 0.2)\n"
           "  --force            replace sequences that already exist in CORPUS (default: refuse)\n"
           "  -h, --help         this help\n"
           "\n"
           "Nothing is written if any file is malformed (exit 2, the message names file:line).\n");
}

static int import_ck(int argc, char **argv)
{
    const char *cmd = "import ck";
    if (ef_cli_wants_help(argc, argv)) {
        help_ck();
        return 0;
    }
    Opts o;
    int rc = parse_opts(cmd, argc, argv, &o, 2);
    if (rc) return rc;
    if (o.npos != 2) return ef_cli_usage_error(cmd, "expected CK_ROOT and CORPUS");
    if (o.id || o.emotion || o.split || o.rater || o.fps)
        return ef_cli_usage_error(cmd, "--id/--emotion/--split/--rater/--fps do not apply to a CK+ tree");
    EfCkSeq *seqs = NULL;
    int nseq = 0;
    Stage st;
    memset(&st, 0, sizeof st);
    int failed = 1;
    if ((rc = ef_ck_scan(o.pos[0], &seqs, &nseq)) != 0) return ef_cli_fail(cmd);
    if (nseq == 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s/cohn-kanade-images: no sequences with images found", o.pos[0]);
        ef_ck_free_seqs(seqs, nseq);
        return ef_cli_fail(cmd);
    }
    if ((rc = stage_open(&st, o.pos[1])) != 0) goto done;
    long total = 0;
    for (int i = 0; i < nseq; i++) {
        if ((rc = check_new_id(&st, seqs[i].id, o.force)) != 0) goto done;
        total += seqs[i].n_frames;
    }
    EfCorpusSeq *rows = ef_calloc((size_t)nseq, sizeof *rows);
    if (!rows) { rc = EF_ERR_NOMEM; goto done; }
    long done_frames = 0;
    int nlm = 0;
    ef_progress_begin("import ck", total);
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
        snprintf(row->split, sizeof row->split, "%s", ef_corpus_subject_is_test(s->id, o.test_fraction) ? "test" : "train");
        if ((rc = stage_make_seq(&st, s->id)) != 0) break;
        int w0 = 0, h0 = 0;
        for (int f = 0; f < s->n_frames && rc == 0; f++) {
            char name[64], dst[PATH_SZ];
            snprintf(name, sizeof name, "frames/%06d.png", f + 1);
            if ((rc = stage_path(&st, s->id, name, dst, sizeof dst)) != 0) break;
            int fw, fh;
            if ((rc = import_frame(s->frames[f], dst, &fw, &fh)) != 0) break;
            if ((rc = check_frame_size(s->frames[f], fw, fh, s->frames[0], &w0, &h0)) != 0) break;
            if (s->landmarks[f]) {
                EfShape sh;
                if ((rc = ef_ck_landmarks_read(s->landmarks[f], &sh)) != 0) break;
                snprintf(name, sizeof name, "landmarks/%06d.pts", f + 1);
                if ((rc = stage_path(&st, s->id, name, dst, sizeof dst)) != 0) break;
                if ((rc = ef_pts_write(dst, &sh)) != 0) break;
                nlm++;
            }
            ef_progress_step(++done_frames);
        }
        if (rc == 0) {
            char meta[PATH_SZ];
            if ((rc = stage_path(&st, s->id, "meta.txt", meta, sizeof meta)) == 0)
                rc = write_meta(meta, 30.0, s->frames[0]);   /* CK+ was recorded at 30 frames/s */
        }
    }
    ef_progress_end();
    for (int i = 0; i < nseq && rc == 0; i++) rc = stage_commit_seq(&st, &rows[i]);
    if (rc == 0) rc = ef_corpus_save(st.corpus);
    if (rc == 0) {
        int ntest = 0;
        for (int i = 0; i < nseq; i++) ntest += !strcmp(rows[i].split, "test");
        printf("imported %d CK+ sequences (%ld frames, %d with landmarks; %d in test) into %s\n", nseq, total, nlm, ntest,
               o.pos[1]);
        failed = 0;
    }
    free(rows);
done:
    ef_ck_free_seqs(seqs, nseq);
    stage_close(&st, failed);
    return failed ? ef_cli_fail(cmd) : 0;
}

/* ---------------------------------------------------------------- import video ---- */

static void help_video(void)
{
    printf("usage: emofap import video FILE CORPUS --id ID [--emotion E] [--split S] [--fps F] [--force]\n"
           "\n"
           "Decodes every frame of the video FILE (anything OpenCV reads) into\n"
           "CORPUS/seq/ID/frames/NNNNNN.png (1-based) and records the frame rate in meta.txt (fps=).\n"
           "CORPUS is created if absent.\n"
           "\n"
           "options:\n"
           "  --id ID        sequence id, [A-Za-z0-9_.-]+ (required)\n"
           "  --emotion E    emotion label, a lower-case word (default unknown)\n"
           "  --split S      train or test (default train)\n"
           "  --fps F        frame rate to record instead of the container's (default: the video's,\n"
           "                 25 if it reports none)\n"
           "  --force        replace the sequence if ID exists (default: refuse)\n"
           "  -h, --help     this help\n");
}

static int import_video(int argc, char **argv)
{
    const char *cmd = "import video";
    if (ef_cli_wants_help(argc, argv)) {
        help_video();
        return 0;
    }
    Opts o;
    int rc = parse_opts(cmd, argc, argv, &o, 2);
    if (rc) return rc;
    if (o.npos != 2) return ef_cli_usage_error(cmd, "expected FILE and CORPUS");
    if ((rc = check_seq_opts(cmd, &o)) != 0) return rc;
    EfCvVideo *v = ef_cv_video_open(o.pos[0]);
    if (!v) return ef_cli_fail(cmd);
    Stage st;
    memset(&st, 0, sizeof st);
    int failed = 1, n = 0;
    uint8_t *rgb = NULL;
    EfImage *img = NULL;
    if ((rc = stage_open(&st, o.pos[1])) != 0) goto done;
    if ((rc = check_new_id(&st, o.id, o.force)) != 0) goto done;
    if ((rc = stage_make_seq(&st, o.id)) != 0) goto done;
    int w = ef_cv_video_width(v), h = ef_cv_video_height(v);
    double fps = o.fps > 0 ? o.fps : ef_cv_video_fps(v);
    if (!(fps > 0 && fps <= 1000)) {
        ef_log_warn("%s: the video reports %g frames/s; using 25 (set --fps)", o.pos[0], fps);
        fps = 25;
    }
    img = ef_image_new(w, h, 3, EF_PIX_U8);
    if (!img) { rc = ef_error_code(); goto done; }
    rgb = ef_image_u8(img);
    ef_progress_begin("import video", ef_cv_video_frame_count_hint(v));
    for (;;) {
        rc = ef_cv_video_read_rgb(v, rgb);
        if (rc < 0) break;
        if (rc == 0) break;
        char name[64], dst[PATH_SZ];
        snprintf(name, sizeof name, "frames/%06d.png", n + 1);
        if ((rc = stage_path(&st, o.id, name, dst, sizeof dst)) != 0) break;
        if ((rc = ef_image_write(dst, img)) != 0) break;
        ef_progress_step(++n);
    }
    ef_progress_end();
    if (rc < 0) goto done;
    if (n == 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s: no frames could be decoded", o.pos[0]);
        goto done;
    }
    {
        /* OpenCV ends a damaged or cut stream quietly: say so when fewer frames came than the
         * container announces (the count is a hint, so this is a warning, not an error) */
        int hint = ef_cv_video_frame_count_hint(v);
        if (hint > n) ef_log_warn("%s: decoded %d frames, the container announces %d: is the file cut short?", o.pos[0], n, hint);
    }
    char meta[PATH_SZ];
    if ((rc = stage_path(&st, o.id, "meta.txt", meta, sizeof meta)) != 0 || (rc = write_meta(meta, fps, o.pos[0])) != 0)
        goto done;
    EfCorpusSeq row;
    memset(&row, 0, sizeof row);
    snprintf(row.id, sizeof row.id, "%s", o.id);
    snprintf(row.emotion, sizeof row.emotion, "%s", o.emotion ? o.emotion : "unknown");
    snprintf(row.split, sizeof row.split, "%s", o.split ? o.split : "train");
    row.n_frames = n;
    if ((rc = stage_commit_seq(&st, &row)) != 0 || (rc = ef_corpus_save(st.corpus)) != 0) goto done;
    printf("imported %s: %d frames, %dx%d, %g frames/s into %s\n", o.id, n, w, h, fps, o.pos[1]);
    failed = 0;
done:
    ef_image_free(img);
    ef_cv_video_close(v);
    stage_close(&st, failed);
    return failed ? ef_cli_fail(cmd) : 0;
}

/* ---------------------------------------------------------------- import frames ---- */

static void help_frames(void)
{
    printf("usage: emofap import frames DIR CORPUS --id ID [--emotion E] [--split S] [--fps F] [--force]\n"
           "\n"
           "Imports the images in DIR (PNG, JPEG, TIFF, BMP, PPM/PGM) as the frames of one sequence,\n"
           "in file-name order with numbers compared by value (frame2.png before frame10.png):\n"
           "CORPUS/seq/ID/frames/NNNNNN.png (1-based). Every image is decoded and must have the first\n"
           "one's size; PNG files are copied, others converted to PNG. An .pts file beside an image\n"
           "(same base name, 68 points) is copied to landmarks/NNNNNN.pts. CORPUS is created if absent.\n"
           "\n"
           "options:\n"
           "  --id ID        sequence id, [A-Za-z0-9_.-]+ (required)\n"
           "  --emotion E    emotion label, a lower-case word (default unknown)\n"
           "  --split S      train or test (default train)\n"
           "  --fps F        frame rate written to meta.txt (default 25)\n"
           "  --force        replace the sequence if ID exists (default: refuse)\n"
           "  -h, --help     this help\n");
}

static int import_frames(int argc, char **argv)
{
    const char *cmd = "import frames";
    if (ef_cli_wants_help(argc, argv)) {
        help_frames();
        return 0;
    }
    Opts o;
    int rc = parse_opts(cmd, argc, argv, &o, 2);
    if (rc) return rc;
    if (o.npos != 2) return ef_cli_usage_error(cmd, "expected DIR and CORPUS");
    if ((rc = check_seq_opts(cmd, &o)) != 0) return rc;
    if (!ef_is_dir(o.pos[0])) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no such folder", o.pos[0]);
        return ef_cli_fail(cmd);
    }
    char **names = NULL;
    int nn = 0, n = 0, nlm = 0, failed = 1;
    Stage st;
    memset(&st, 0, sizeof st);
    if ((rc = ef_list_dir(o.pos[0], NULL, &names, &nn)) != 0) return ef_cli_fail(cmd);
    int nimg = 0;
    for (int i = 0; i < nn; i++) nimg += is_image_name(names[i]);
    if (nimg == 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no images (.png .jpg .jpeg .tif .tiff .bmp .ppm .pgm)", o.pos[0]);
        goto done;
    }
    if ((rc = stage_open(&st, o.pos[1])) != 0) goto done;
    if ((rc = check_new_id(&st, o.id, o.force)) != 0) goto done;
    if ((rc = stage_make_seq(&st, o.id)) != 0) goto done;
    /* frame order: numbers in names by value (frame2.png before frame10.png) */
    qsort(names, (size_t)nn, sizeof *names, natural_cmp_qsort);
    int w0 = 0, h0 = 0;
    char first[256] = "";
    ef_progress_begin("import frames", nimg);
    for (int i = 0; i < nn && rc == 0; i++) {
        if (!is_image_name(names[i])) continue;
        char src[PATH_SZ], dst[PATH_SZ], name[64];
        if ((rc = ef_path_join(src, sizeof src, o.pos[0], names[i])) != 0) break;
        snprintf(name, sizeof name, "frames/%06d.png", n + 1);
        if ((rc = stage_path(&st, o.id, name, dst, sizeof dst)) != 0) break;
        int fw, fh;
        if ((rc = import_frame(src, dst, &fw, &fh)) != 0) break;
        if ((rc = check_frame_size(src, fw, fh, first, &w0, &h0)) != 0) break;
        if (n == 0) snprintf(first, sizeof first, "%s", names[i]);
        /* landmarks beside the image */
        char pts[PATH_SZ];
        const char *dot = strrchr(src, '.');
        if (snprintf(pts, sizeof pts, "%.*s.pts", (int)(dot - src), src) < (int)sizeof pts && ef_is_file(pts)) {
            EfShape sh;
            if ((rc = ef_pts_read(pts, &sh)) != 0) break;
            snprintf(name, sizeof name, "landmarks/%06d.pts", n + 1);
            if ((rc = stage_path(&st, o.id, name, dst, sizeof dst)) != 0 || (rc = ef_pts_write(dst, &sh)) != 0) break;
            nlm++;
        }
        ef_progress_step(++n);
    }
    ef_progress_end();
    if (rc) goto done;
    char meta[PATH_SZ];
    if ((rc = stage_path(&st, o.id, "meta.txt", meta, sizeof meta)) != 0 ||
        (rc = write_meta(meta, o.fps > 0 ? o.fps : 25.0, o.pos[0])) != 0)
        goto done;
    EfCorpusSeq row;
    memset(&row, 0, sizeof row);
    snprintf(row.id, sizeof row.id, "%s", o.id);
    snprintf(row.emotion, sizeof row.emotion, "%s", o.emotion ? o.emotion : "unknown");
    snprintf(row.split, sizeof row.split, "%s", o.split ? o.split : "train");
    row.n_frames = n;
    if ((rc = stage_commit_seq(&st, &row)) != 0 || (rc = ef_corpus_save(st.corpus)) != 0) goto done;
    printf("imported %s: %d frames (%d with landmarks) into %s\n", o.id, n, nlm, o.pos[1]);
    failed = 0;
done:
    ef_free_names(names, nn);
    stage_close(&st, failed);
    return failed ? ef_cli_fail(cmd) : 0;
}

/* ---------------------------------------------------------------- import tem ---- */

static void help_tem(void)
{
    printf("usage: emofap import tem DIR OUT_DIR [--force]\n"
           "\n"
           "Converts every Psychomorph/WebMorph .tem file in DIR (the 189-point FRL template) to a\n"
           "68-point iBUG .pts file with the same base name in OUT_DIR (created if absent). The\n"
           "point-by-point conversion is documented in docs/formats.md. All files are read and\n"
           "checked before any is written.\n"
           "\n"
           "options:\n"
           "  --force        overwrite .pts files that exist in OUT_DIR (default: refuse)\n"
           "  -h, --help     this help\n");
}

static int import_tem(int argc, char **argv)
{
    const char *cmd = "import tem";
    if (ef_cli_wants_help(argc, argv)) {
        help_tem();
        return 0;
    }
    Opts o;
    int rc = parse_opts(cmd, argc, argv, &o, 2);
    if (rc) return rc;
    if (o.npos != 2) return ef_cli_usage_error(cmd, "expected DIR and OUT_DIR");
    if (o.id || o.emotion || o.split || o.rater || o.fps) return ef_cli_usage_error(cmd, "only --force applies here");
    char **names = NULL;
    int nn = 0, nw = 0, failed = 1, made_out = 0;
    EfShape *shapes = NULL;
    if (!ef_is_dir(o.pos[0])) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no such folder", o.pos[0]);
        return ef_cli_fail(cmd);
    }
    if ((rc = ef_list_dir(o.pos[0], ".tem", &names, &nn)) != 0) return ef_cli_fail(cmd);
    if (nn == 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no .tem files", o.pos[0]);
        goto done;
    }
    shapes = ef_calloc((size_t)nn, sizeof *shapes);
    if (!shapes) goto done;
    for (int i = 0; i < nn; i++) {
        char src[PATH_SZ], dst[PATH_SZ];
        if ((rc = ef_path_join(src, sizeof src, o.pos[0], names[i])) != 0) goto done;
        if ((rc = ef_tem_read_ibug68(src, &shapes[i])) != 0) goto done;
        names[i][strlen(names[i]) - 4] = '\0';
        if (snprintf(dst, sizeof dst, "%s/%s.pts", o.pos[1], names[i]) >= (int)sizeof dst) {
            ef_error_set(EF_ERR_RANGE, "%s: path too long", o.pos[1]);
            goto done;
        }
        if (!o.force && ef_is_file(dst)) {
            ef_error_set(EF_ERR_USAGE, "%s: exists (use --force to overwrite)", dst);
            goto done;
        }
    }
    {
        /* only a folder this command creates is removed on failure: never an existing path
         * (a file or device named as OUT_DIR is refused here) */
        struct stat sb;
        if (stat(o.pos[1], &sb) == 0 && !S_ISDIR(sb.st_mode)) {
            ef_error_set(EF_ERR_USAGE, "%s: exists and is not a folder", o.pos[1]);
            goto done;
        }
        made_out = lstat(o.pos[1], &sb) != 0;
    }
    if ((rc = ef_mkdirs(o.pos[1])) != 0) goto done;
    for (nw = 0; nw < nn; nw++) {
        char dst[PATH_SZ];
        snprintf(dst, sizeof dst, "%s/%s.pts", o.pos[1], names[nw]);
        if ((rc = ef_pts_write(dst, &shapes[nw])) != 0) goto done;
    }
    printf("converted %d .tem files to 68-point .pts in %s\n", nn, o.pos[1]);
    failed = 0;
done:
    if (failed) {
        int code = ef_error_code();
        char msg[1200];
        snprintf(msg, sizeof msg, "%s", ef_error_message());
        if (made_out) ef_remove_tree(o.pos[1]);
        /* files written before the failure were new or --force'd; remove the new ones */
        else if (!o.force)
            for (int i = 0; i < nw; i++) {
                char dst[PATH_SZ];
                snprintf(dst, sizeof dst, "%s/%s.pts", o.pos[1], names[i]);
                unlink(dst);
            }
        ef_error_set(code ? code : EF_ERR_INTERNAL, "%s", msg);
    }
    free(shapes);
    ef_free_names(names, nn);
    return failed ? ef_cli_fail(cmd) : 0;
}

/* ---------------------------------------------------------------- import carma ---- */

static void help_carma(void)
{
    printf("usage: emofap import carma EVAL.csv [ACT.csv] CORPUS --id ID --rater R [--fps F] [--force]\n"
           "\n"
           "Imports continuous ratings exported by CARMA (columns Filename, Lower Label, Upper Label,\n"
           "Minimum Value, Midpoint Value, Maximum Value, Number of Steps, Second, Rating) as the\n"
           "trace CORPUS/seq/ID/trace.R.csv: EVAL.csv gives evaluation, ACT.csv activation (give '-'\n"
           "for an axis you do not have; it is then 0). Ratings are mapped from their scale to\n"
           "[-1, 1], interpolated linearly in time and sampled once per frame of the sequence\n"
           "(holding the first/last rating beyond the rated span).\n"
           "\n"
           "options:\n"
           "  --id ID        the sequence (must exist in CORPUS)\n"
           "  --rater R      rater name, [A-Za-z0-9_-]+ (required)\n"
           "  --fps F        frame rate (default: the sequence's meta.txt fps, else 25)\n"
           "  --force        replace an existing trace of this rater (default: refuse)\n"
           "  -h, --help     this help\n");
}

static int valid_rater(const char *r)
{
    if (!r || !*r || strlen(r) > 64) return 0;
    for (const char *p = r; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '_' || *p == '-'))
            return 0;
    return 1;
}

static int import_carma(int argc, char **argv)
{
    const char *cmd = "import carma";
    if (ef_cli_wants_help(argc, argv)) {
        help_carma();
        return 0;
    }
    Opts o;
    int rc = parse_opts(cmd, argc, argv, &o, 3);
    if (rc) return rc;
    if (o.npos < 2) return ef_cli_usage_error(cmd, "expected EVAL.csv [ACT.csv] CORPUS");
    if (!o.id) return ef_cli_usage_error(cmd, "--id ID is required");
    if (!valid_rater(o.rater)) return ef_cli_usage_error(cmd, "--rater R is required ([A-Za-z0-9_-]+)");
    const char *ev = o.pos[0];
    const char *ac = o.npos == 3 ? o.pos[1] : NULL;
    const char *root = o.pos[o.npos - 1];
    if (!strcmp(ev, "-")) ev = NULL;
    if (ac && !strcmp(ac, "-")) ac = NULL;
    if (!ev && !ac) return ef_cli_usage_error(cmd, "give at least one of EVAL.csv and ACT.csv");
    EfCorpus *c = ef_corpus_open(root);
    if (!c) return ef_cli_fail(cmd);
    EfTrace *t = NULL, *r = NULL;
    int failed = 1;
    int i = ef_corpus_find(c, o.id);
    if (i < 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence '%s'", root, o.id);
        goto done;
    }
    char name[128], path[PATH_SZ];
    snprintf(name, sizeof name, "trace.%s.csv", o.rater);
    if (ef_corpus_seq_path(c, o.id, name, path, sizeof path) != 0) goto done;
    if (!o.force && ef_is_file(path)) {
        ef_error_set(EF_ERR_USAGE, "%s: exists (use --force to replace it)", path);
        goto done;
    }
    double fps = o.fps > 0 ? o.fps : ef_corpus_seq_fps(c, o.id);
    int nf = ef_corpus_seq(c, i)->n_frames;
    if (nf < 1) {
        ef_error_set(EF_ERR_RANGE, "%s: sequence '%s' has no frames", root, o.id);
        goto done;
    }
    if (ef_carma_import(ev, ac, fps, &t) != 0) goto done;
    if (ef_trace_resample(t, fps, nf, &r) != 0) goto done;
    if (ef_trace_write(path, r) != 0) goto done;
    printf("wrote %s: %d frames at %g frames/s (ratings over %.1f s)\n", path, nf, fps, t->time[t->n - 1]);
    failed = 0;
done:
    ef_trace_free(t);
    ef_trace_free(r);
    ef_corpus_free(c);
    return failed ? ef_cli_fail(cmd) : 0;
}

/* ---------------------------------------------------------------- dispatch ---- */

static void help_import(FILE *fp)
{
    fprintf(fp,
            "usage: emofap import <kind> ...   (emofap import <kind> --help for each)\n"
            "\n"
            "  ck CK_ROOT CORPUS                        a Cohn-Kanade (CK+) tree\n"
            "  video FILE CORPUS --id ID [--emotion E]  the frames of a video\n"
            "  frames DIR CORPUS --id ID [--emotion E]  a folder of images (and .pts beside them)\n"
            "  tem DIR OUT_DIR                          Psychomorph .tem (189-point FRL) -> 68-point .pts\n"
            "  carma EVAL [ACT] CORPUS --id ID --rater R  CARMA ratings -> trace.R.csv\n"
            "\n"
            "A failed import leaves no partial output. Exit codes: 0 ok, 2 bad usage or input, 1 internal.\n");
}

int ef_cli_import(int argc, char **argv)
{
    if (argc < 2) {
        help_import(stderr);
        return 2;
    }
    const char *k = argv[1];
    if (!strcmp(k, "-h") || !strcmp(k, "--help")) {
        help_import(stdout);
        return 0;
    }
    if (!strcmp(k, "ck")) return import_ck(argc - 1, argv + 1);
    if (!strcmp(k, "video")) return import_video(argc - 1, argv + 1);
    if (!strcmp(k, "frames")) return import_frames(argc - 1, argv + 1);
    if (!strcmp(k, "tem")) return import_tem(argc - 1, argv + 1);
    if (!strcmp(k, "carma")) return import_carma(argc - 1, argv + 1);
    return ef_cli_usage_error("import", "'%s' is not a kind of import (ck, video, frames, tem, carma)", k);
}
