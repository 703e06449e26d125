/* CLI tests for `emofap import`, `emofap info` and the emofap / emofap-full split: run the built binary on trees the tests
 * write, check exit codes, messages, outputs, and that failures leave nothing behind. */
/* test paths are short temporary folders; snprintf truncation cannot happen in practice */
#if defined(__GNUC__) && !defined(__clang__) /* clang has no -Wformat-truncation */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif
#include "tests/testutil.h"

#include <math.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/tem.h"
#include "core/trace.h"

static char g_err[16384];

/* Runs "emofap <args>" with stdout to out_path (or /dev/null); returns the exit status. */
static int run(const char *args, const char *out_path)
{
    char cmd[8192];
    snprintf(cmd, sizeof cmd, "%s %s >%s", EF_EMOFAP_BIN, args, out_path ? out_path : "/dev/null");
    return ef_test_run(cmd, g_err, sizeof g_err);
}

/* `emofap ARGS` (printf-formatted) is refused: exit 2, stderr names `names` (NULL: not
 * checked), and CORPUS/seq/ID was not made. */
static void expect_refused(const char *names, const char *corpus, const char *id, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void expect_refused(const char *names, const char *corpus, const char *id, const char *fmt, ...)
{
    char args[4096], p[1200];
    EF_TEST_FORMAT_ARGS(args, fmt);
    assert_int_equal(run(args, NULL), 2);
    if (names && !strstr(g_err, names)) fail_msg("'%s': the error does not name %s: %s", args, names, g_err);
    snprintf(p, sizeof p, "%s/seq/%s", corpus, id);
    assert_false(ef_is_dir(p));
}

/* The folders of an import-frames test: a fresh dir (tag), dir/src made, dir/corpus named. */
static void frames_fixture(const char *tag, char dir[600], char src[700], char corpus[700])
{
    snprintf(dir, 600, "%s", ef_test_tmpdir(tag));
    snprintf(src, 700, "%s/src", dir);
    snprintf(corpus, 700, "%s/corpus", dir);
    assert_int_equal(ef_mkdirs(src), 0);
}

static char *slurp(const char *path)
{
    size_t len;
    char *t = ef_read_file(path, 1 << 24, &len);
    if (!t) fail_msg("cannot read %s: %s", path, ef_error_message());
    return t;
}

/* A small gray test image whose pixels encode (seed, x, y). */
static EfImage *make_frame(int seed)
{
    EfImage *img = ef_image_new(64, 48, 1, EF_PIX_U8);
    for (int y = 0; y < 48; y++)
        for (int x = 0; x < 64; x++) ef_image_u8(img)[y * 64 + x] = (uint8_t)(seed * 40 + x * 3 + y);
    return img;
}

static void make_shape(EfShape *s, int seed)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s->x[i] = 10 + i * 0.5 + seed;
        s->y[i] = 20 + (i % 7) * 1.25 + seed;
    }
}

static void write_ck_landmarks(const char *path, const EfShape *s, int bad_line)
{
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        if (i + 1 == bad_line) fprintf(fp, "   nan   2.0000000e+02\n");
        else fprintf(fp, "   %.7e   %.7e\n", s->x[i], s->y[i]);
    }
    fclose(fp);
}

/* Writes a CK+ tree: S005/001 (3 frames, landmarks, emotion 3), S005/002 (2 frames, landmarks
 * on frame 1 only, no emotion), S010/001 (2 frames, emotion 5). bad_line > 0 puts a NaN on that
 * line of S010/001's second landmarks file. */
static void write_ck_tree(const char *root, int bad_line)
{
    struct {
        const char *subj, *seq;
        int nframes, emotion, lm_mask;
    } seqs[] = {{"S005", "001", 3, 3, 7}, {"S005", "002", 2, -1, 1}, {"S010", "001", 2, 5, 3}};
    char p[1024];
    for (int k = 0; k < 3; k++) {
        snprintf(p, sizeof p, "%s/cohn-kanade-images/%s/%s", root, seqs[k].subj, seqs[k].seq);
        assert_int_equal(ef_mkdirs(p), 0);
        snprintf(p, sizeof p, "%s/Landmarks/%s/%s", root, seqs[k].subj, seqs[k].seq);
        assert_int_equal(ef_mkdirs(p), 0);
        for (int f = 1; f <= seqs[k].nframes; f++) {
            EfImage *img = make_frame(k * 10 + f);
            snprintf(p, sizeof p, "%s/cohn-kanade-images/%s/%s/%s_%s_%08d.png", root, seqs[k].subj, seqs[k].seq,
                     seqs[k].subj, seqs[k].seq, f);
            assert_int_equal(ef_image_write(p, img), 0);
            ef_image_free(img);
            if (seqs[k].lm_mask & (1 << (f - 1))) {
                EfShape s;
                make_shape(&s, k * 10 + f);
                snprintf(p, sizeof p, "%s/Landmarks/%s/%s/%s_%s_%08d_landmarks.txt", root, seqs[k].subj, seqs[k].seq,
                         seqs[k].subj, seqs[k].seq, f);
                write_ck_landmarks(p, &s, (k == 2 && f == 2) ? bad_line : 0);
            }
        }
        if (seqs[k].emotion >= 0) {
            snprintf(p, sizeof p, "%s/Emotion/%s/%s", root, seqs[k].subj, seqs[k].seq);
            assert_int_equal(ef_mkdirs(p), 0);
            snprintf(p, sizeof p, "%s/Emotion/%s/%s/%s_%s_%08d_emotion.txt", root, seqs[k].subj, seqs[k].seq,
                     seqs[k].subj, seqs[k].seq, seqs[k].nframes);
            FILE *fp = fopen(p, "w");
            fprintf(fp, "   %.7e\n", (double)seqs[k].emotion);
            fclose(fp);
        }
    }
}

/* Number of entries in dir whose names start with prefix (staging leftovers). */
static int count_prefixed(const char *dir, const char *prefix)
{
    char cmd[1200], out[64];
    snprintf(cmd, sizeof cmd, "ls -a '%s' 2>/dev/null | grep -c '^%s'", dir, prefix);
    FILE *fp = popen(cmd, "r");
    int n = 0;
    if (fp && fgets(out, sizeof out, fp)) n = atoi(out);
    if (fp) pclose(fp);
    return n;
}

EF_TEST(test_import_ck_tree)
{
    char dir[600], ck[700], corpus[700], args[2048], p[1024], out[700];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-ck"));
    snprintf(ck, sizeof ck, "%s/ck", dir);
    snprintf(corpus, sizeof corpus, "%s/corpus", dir);
    snprintf(out, sizeof out, "%s/out.txt", dir);
    write_ck_tree(ck, 0);
    snprintf(args, sizeof args, "import ck %s %s --test-fraction 0.5", ck, corpus);
    assert_int_equal(run(args, out), 0);

    EfCorpus *c = ef_corpus_open(corpus);
    assert_non_null(c);
    assert_int_equal(ef_corpus_count(c), 3);
    const EfCorpusSeq *a = ef_corpus_seq(c, ef_corpus_find(c, "S005_001"));
    const EfCorpusSeq *b = ef_corpus_seq(c, ef_corpus_find(c, "S005_002"));
    const EfCorpusSeq *d = ef_corpus_seq(c, ef_corpus_find(c, "S010_001"));
    assert_non_null(a);
    assert_non_null(b);
    assert_non_null(d);
    assert_string_equal(a->emotion, "disgust");
    assert_string_equal(b->emotion, "unknown");   /* no emotion file */
    assert_string_equal(d->emotion, "happy");
    assert_int_equal(a->n_frames, 3);
    assert_int_equal(b->n_frames, 2);
    assert_string_equal(a->split, b->split);      /* same subject, same split */
    /* the split is the documented hash rule */
    assert_string_equal(d->split, ef_corpus_subject_is_test("S010_001", 0.5) ? "test" : "train");
    assert_string_equal(a->split, ef_corpus_subject_is_test("S005", 0.5) ? "test" : "train");

    /* frames are the same pixels, renumbered 1-based */
    for (int f = 1; f <= 3; f++) {
        snprintf(p, sizeof p, "%s/seq/S005_001/frames/%06d.png", corpus, f);
        EfImage *got = ef_image_read(p, 1), *want = make_frame(f);
        assert_non_null(got);
        assert_int_equal(got->width, 64);
        assert_memory_equal(ef_image_u8(got), ef_image_u8(want), 64 * 48);
        ef_image_free(got);
        ef_image_free(want);
        EfShape s, w;
        snprintf(p, sizeof p, "%s/seq/S005_001/landmarks/%06d.pts", corpus, f);
        assert_int_equal(ef_pts_read(p, &s), 0);
        make_shape(&w, f);
        for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fabs(s.x[i] - w.x[i]) < 1e-3 && fabs(s.y[i] - w.y[i]) < 1e-3);
    }
    snprintf(p, sizeof p, "%s/seq/S005_002/landmarks/000002.pts", corpus);
    assert_false(ef_is_file(p));                   /* frame 2 had no landmarks */
    snprintf(p, sizeof p, "%s/seq", corpus);
    assert_int_equal(count_prefixed(p, ".import"), 0);
    ef_corpus_free(c);

    /* info describes it */
    snprintf(args, sizeof args, "info %s", corpus);
    assert_int_equal(run(args, out), 0);
    char *txt = slurp(out);
    assert_non_null(strstr(txt, "S005_002"));
    assert_non_null(strstr(txt, "1/2"));           /* landmarks 1 of 2 frames */
    assert_non_null(strstr(txt, "3/3"));
    assert_non_null(strstr(txt, "3 sequences"));
    assert_non_null(strstr(txt, "unknown 1"));
    free(txt);

    /* importing again: refused without --force, corpus unchanged; accepted with it */
    char *before = NULL;
    snprintf(p, sizeof p, "%s/corpus.tsv", corpus);
    before = slurp(p);
    snprintf(args, sizeof args, "import ck %s %s", ck, corpus);
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "already exists"));
    snprintf(args, sizeof args, "import ck %s %s --test-fraction 0.5 --force", ck, corpus);
    assert_int_equal(run(args, NULL), 0);
    char *after = slurp(p);
    assert_string_equal(before, after);
    free(before);
    free(after);
    ef_remove_tree(dir);
}

EF_TEST(test_import_ck_failure_leaves_nothing)
{
    char dir[600], ck[700], corpus[700], args[2048], p[1024];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-ckbad"));
    snprintf(ck, sizeof ck, "%s/ck", dir);
    snprintf(corpus, sizeof corpus, "%s/corpus", dir);
    write_ck_tree(ck, 30);   /* S010/001 frame 2: NaN on line 30 */
    snprintf(args, sizeof args, "import ck %s %s", ck, corpus);
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "S010_001_00000002_landmarks.txt:30:"));
    assert_non_null(strstr(g_err, "expected two finite numbers"));
    assert_false(ef_is_dir(corpus));               /* a new corpus: removed entirely */

    /* into an existing corpus: corpus.tsv and seq/ are as before */
    EfCorpus *c = ef_corpus_create(corpus);
    EfCorpusSeq keep = {"old_seq", "happy", "train", 5};
    assert_int_equal(ef_corpus_put(c, &keep), 0);
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);
    snprintf(p, sizeof p, "%s/corpus.tsv", corpus);
    char *before = slurp(p);
    assert_int_equal(run(args, NULL), 2);
    char *after = slurp(p);
    assert_string_equal(before, after);
    free(before);
    free(after);
    snprintf(p, sizeof p, "%s/seq", corpus);
    char **names = NULL;
    int n = 0;
    assert_int_equal(ef_list_subdirs(p, &names, &n), 0);
    assert_int_equal(n, 0);                        /* no S005_001 etc. */
    ef_free_names(names, n);
    assert_int_equal(count_prefixed(p, ".import"), 0);

    /* a bad emotion file names file:line */
    write_ck_tree(ck, 0);
    ef_test_writef("   9.0000000e+00\n", "%s/Emotion/S005/001/S005_001_00000003_emotion.txt", ck);
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "S005_001_00000003_emotion.txt:1:"));
    /* not a CK+ tree */
    snprintf(args, sizeof args, "import ck %s %s", dir, corpus);
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "cohn-kanade-images"));
    ef_remove_tree(dir);
}

EF_TEST(test_import_video_and_info)
{
    EF_TEST_REQUIRE_DATA(data);
    char dir[600], corpus[700], args[2048], out[700], p[1024];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-video"));
    snprintf(corpus, sizeof corpus, "%s/corpus", dir);
    snprintf(out, sizeof out, "%s/out.txt", dir);
    snprintf(args, sizeof args, "import video %s/video/single_face.mp4 %s --id smile01 --emotion happy", data, corpus);
    assert_int_equal(run(args, NULL), 0);
    snprintf(args, sizeof args, "info %s --tsv", corpus);
    assert_int_equal(run(args, out), 0);
    char *txt = slurp(out);
    assert_non_null(strstr(txt, "\nsmile01\thappy\ttrain\t72\t0/72\t-\tno\tno\t30\n"));
    free(txt);
    snprintf(p, sizeof p, "%s/seq/smile01/frames/000072.png", corpus);
    assert_true(ef_is_file(p));
    snprintf(p, sizeof p, "%s/seq/smile01/frames/000073.png", corpus);
    assert_false(ef_is_file(p));
    snprintf(p, sizeof p, "%s/seq/smile01/frames/000001.png", corpus);
    EfImage *img = ef_image_read(p, 3);
    assert_non_null(img);
    assert_int_equal(img->width, 640);
    assert_int_equal(img->height, 360);
    ef_image_free(img);

    /* meta.txt keeps the source as an absolute path, also when it was given relative (issue 21) */
    {
        char cmd[4096], want[4200], *real = realpath(data, NULL);
        assert_non_null(real);
        snprintf(cmd, sizeof cmd, "cd '%s/video' && '%s' import video single_face.mp4 '%s/rel' --id rel01 >/dev/null 2>&1",
                 data, EF_EMOFAP_BIN, dir);
        assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
        snprintf(p, sizeof p, "%s/rel/seq/rel01/meta.txt", dir);
        txt = slurp(p);
        snprintf(want, sizeof want, "\nsource=%s/video/single_face.mp4\n", real);
        if (!strstr(txt, want)) fail_msg("meta.txt: %s (expected %s)", txt, want);
        free(txt);
        free(real);
    }
    /* a CARMA trace onto it: 72 frames at the video's 30 fps */
    snprintf(args, sizeof args, "import carma %s/traces/carma/2F10_08_AP.csv %s/traces/carma/2F10_08_JG.csv %s --id smile01 --rater AP",
             data, data, corpus);
    assert_int_equal(run(args, NULL), 0);
    EfTrace *t = NULL;
    snprintf(p, sizeof p, "%s/seq/smile01/trace.AP.csv", corpus);
    assert_int_equal(ef_trace_read(p, &t), 0);
    assert_int_equal(t->n, 72);
    assert_true(fabs(t->time[71] - 71.0 / 30.0) < 1e-12);
    assert_true(fabs(t->e[0] - 0.078010475) < 1e-9);   /* the first rating, held before second 1 */
    ef_trace_free(t);
    snprintf(args, sizeof args, "info %s", corpus);
    assert_int_equal(run(args, out), 0);
    txt = slurp(out);
    assert_non_null(strstr(txt, " AP "));
    free(txt);
    assert_int_equal(run(args + 0, NULL), 0);

    /* existing id: refused; a missing video: exit 2 naming it, no sequence folder */
    snprintf(args, sizeof args, "import video %s/video/single_face.mp4 %s --id smile01", data, corpus);
    assert_int_equal(run(args, NULL), 2);
    expect_refused("nope.mp4", corpus, "other", "import video %s/nope.mp4 %s --id other", dir, corpus);
    /* a file that is not a video */
    snprintf(p, sizeof p, "%s/fake.mp4", dir);
    ef_test_write(p, "this is not a video\n");
    snprintf(args, sizeof args, "import video %s %s/c2 --id other", p, dir);
    assert_int_equal(run(args, NULL), 2);
    snprintf(p, sizeof p, "%s/c2", dir);
    assert_false(ef_is_dir(p));
    ef_remove_tree(dir);
}

EF_TEST(test_import_frames)
{
    char dir[600], src[700], corpus[700], args[2048], p[1024];
    frames_fixture("cli-frames", dir, src, corpus);
    const char *names[] = {"a.png", "b.jpg", "c.png"};
    for (int k = 0; k < 3; k++) {
        EfImage *img = make_frame(k);
        snprintf(p, sizeof p, "%s/%s", src, names[k]);
        assert_int_equal(ef_image_write(p, img), 0);
        ef_image_free(img);
    }
    EfShape s;
    make_shape(&s, 7);
    snprintf(p, sizeof p, "%s/c.pts", src);
    assert_int_equal(ef_pts_write(p, &s), 0);
    ef_test_writef("not an image", "%s/notes.txt", src);
    snprintf(args, sizeof args, "import frames %s %s --id seq_a --emotion surprise --split test --fps 12.5", src, corpus);
    assert_int_equal(run(args, NULL), 0);
    EfCorpus *c = ef_corpus_open(corpus);
    assert_non_null(c);
    const EfCorpusSeq *q = ef_corpus_seq(c, 0);
    assert_string_equal(q->id, "seq_a");
    assert_string_equal(q->emotion, "surprise");
    assert_string_equal(q->split, "test");
    assert_int_equal(q->n_frames, 3);
    assert_true(ef_corpus_seq_fps(c, "seq_a") == 12.5);
    ef_corpus_free(c);
    snprintf(p, sizeof p, "%s/seq/seq_a/frames/000002.png", corpus);   /* the JPEG, converted */
    EfImage *img = ef_image_read(p, 1);
    assert_non_null(img);
    assert_int_equal(img->width, 64);
    ef_image_free(img);
    snprintf(p, sizeof p, "%s/seq/seq_a/landmarks/000003.pts", corpus);
    EfShape r;
    assert_int_equal(ef_pts_read(p, &r), 0);
    assert_true(fabs(r.x[5] - s.x[5]) < 1e-3);

    /* a broken .pts beside an image: exit 2 naming it, no new sequence */
    ef_test_writef("version: 1\nn_points: 68\n{\n1 2\n}\n", "%s/a.pts", src);
    expect_refused("a.pts:", corpus, "seq_b", "import frames %s %s --id seq_b", src, corpus);
    /* usage errors: exit 2, the message names what is wrong, nothing made */
    static const struct {
        const char *opts, *names;
    } bad[] = {{"", "--id"}, {"--id 'bad/id'", "bad/id"}, {"--id x --emotion Happy", "Happy"},
               {"--id x --split dev", "dev"}, {"--id x --fps abc", "abc"}};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++)
        expect_refused(bad[k].names, corpus, "x", "import frames %s %s %s", src, corpus, bad[k].opts);
    ef_remove_tree(dir);
}

/* Frame order with unpadded numbers, a truncated PNG, frames of different sizes. */
EF_TEST(test_import_frames_order_and_bad_images)
{
    char dir[600], src[700], corpus[700], args[2048], p[1024];
    frames_fixture("cli-frames-order", dir, src, corpus);
    /* frame1 frame2 frame10 frame11 (as `ffmpeg -i v %d.png`-style tools name them): strcmp
     * order would put frame10 second */
    const int nums[4] = {10, 2, 11, 1};
    for (int k = 0; k < 4; k++) {
        EfImage *img = make_frame(nums[k]);
        snprintf(p, sizeof p, "%s/frame%d.png", src, nums[k]);
        assert_int_equal(ef_image_write(p, img), 0);
        ef_image_free(img);
        EfShape s;
        make_shape(&s, nums[k]);
        snprintf(p, sizeof p, "%s/frame%d.pts", src, nums[k]);
        assert_int_equal(ef_pts_write(p, &s), 0);
    }
    snprintf(args, sizeof args, "import frames %s %s --id ord", src, corpus);
    assert_int_equal(run(args, NULL), 0);
    const int want[4] = {1, 2, 10, 11};
    for (int f = 0; f < 4; f++) {
        snprintf(p, sizeof p, "%s/seq/ord/frames/%06d.png", corpus, f + 1);
        EfImage *img = ef_image_read(p, 1);
        assert_non_null(img);
        assert_int_equal(ef_image_u8(img)[0], (uint8_t)(want[f] * 40)); /* make_frame's pixel (0,0) */
        ef_image_free(img);
        snprintf(p, sizeof p, "%s/seq/ord/landmarks/%06d.pts", corpus, f + 1);
        EfShape r, s;
        assert_int_equal(ef_pts_read(p, &r), 0);
        make_shape(&s, want[f]);
        assert_true(fabs(r.x[0] - s.x[0]) < 1e-3);
    }
    /* a PNG cut in its pixel data: the header reads, the pixels do not; exit 2, nothing added */
    snprintf(p, sizeof p, "%s/frame2.png", src);
    size_t len;
    char *png = ef_read_file(p, 1 << 20, &len);
    assert_non_null(png);
    assert_int_equal(ef_write_file_atomic(p, png, len * 2 / 3), 0);
    expect_refused("frame2.png", corpus, "cut", "import frames %s %s --id cut", src, corpus);
    snprintf(p, sizeof p, "%s/frame2.png", src);
    assert_int_equal(ef_write_file_atomic(p, png, len), 0);
    free(png);
    /* a frame of another size: exit 2 naming it and both sizes */
    EfImage *big = ef_image_new(80, 48, 1, EF_PIX_U8);
    snprintf(p, sizeof p, "%s/frame11.png", src);
    assert_int_equal(ef_image_write(p, big), 0);
    ef_image_free(big);
    expect_refused("frame11.png", corpus, "sizes", "import frames %s %s --id sizes", src, corpus);
    assert_non_null(strstr(g_err, "64x48"));
    assert_non_null(strstr(g_err, "80x48"));
    EfCorpus *c = ef_corpus_open(corpus);
    assert_non_null(c);
    assert_int_equal(ef_corpus_count(c), 1);
    ef_corpus_free(c);
    ef_remove_tree(dir);
}

EF_TEST(test_import_tem)
{
    EF_TEST_REQUIRE_DATA(data);
    char dir[600], src[700], outdir[700], args[2048], p[1024], q[1024];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-tem"));
    snprintf(src, sizeof src, "%s/tem", dir);
    snprintf(outdir, sizeof outdir, "%s/pts", dir);
    assert_int_equal(ef_mkdirs(src), 0);
    /* copies of two London .tem files (in the temporary folder only) */
    const char *ids[] = {"001_03", "002_03"};
    for (int k = 0; k < 2; k++) {
        snprintf(p, sizeof p, "%s/faces/frl-london/neutral/%s.tem", data, ids[k]);
        char *t = slurp(p);
        ef_test_writef(t, "%s/%s.tem", src, ids[k]);
        free(t);
    }
    snprintf(args, sizeof args, "import tem %s %s", src, outdir);
    assert_int_equal(run(args, NULL), 0);
    EfShape s;
    snprintf(p, sizeof p, "%s/001_03.pts", outdir);
    assert_int_equal(ef_pts_read(p, &s), 0);
    assert_true(s.x[45] > s.x[36] && s.y[8] > s.y[30]);
    /* every point is the library's conversion of the source (to the 3 decimals .pts holds) */
    for (int k = 0; k < 2; k++) {
        EfShape want, got;
        snprintf(q, sizeof q, "%s/%s.tem", src, ids[k]);
        assert_int_equal(ef_tem_read_ibug68(q, &want), 0);
        snprintf(p, sizeof p, "%s/%s.pts", outdir, ids[k]);
        assert_int_equal(ef_pts_read(p, &got), 0);
        for (int i = 0; i < EF_SHAPE_N; i++)
            assert_true(fabs(got.x[i] - want.x[i]) <= 5e-4 + 1e-9 && fabs(got.y[i] - want.y[i]) <= 5e-4 + 1e-9);
    }
    /* refuses to overwrite without --force */
    assert_int_equal(run(args, NULL), 2);
    snprintf(args, sizeof args, "import tem %s %s --force", src, outdir);
    assert_int_equal(run(args, NULL), 0);
    /* a broken .tem: exit 2 with file:line, nothing written */
    snprintf(p, sizeof p, "%s/003_bad.tem", src);
    {
        FILE *fp = fopen(p, "w");
        fprintf(fp, "189\n");
        for (int i = 0; i < 189; i++) fprintf(fp, i == 1 ? "3\tnan\n" : "%d\t%d\n", 100 + i, 200 + i);
        fclose(fp);
    }
    char out2[800];
    snprintf(out2, sizeof out2, "%s/pts2", dir);
    snprintf(args, sizeof args, "import tem %s %s", src, out2);
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "003_bad.tem:3:"));
    assert_false(ef_is_dir(out2));
    /* a .tem that is not the 189-point template */
    ef_test_write(p, "2\n1 2\n3 4\n");
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "189"));
    assert_false(ef_is_dir(out2));
    ef_remove_tree(dir);
}

/* A failed import cleans up only what it created: a file (or FIFO) named as CORPUS or OUT_DIR
 * is refused and left as it was (the clean-up used to remove it: '/dev/null' as OUT_DIR was
 * deleted). */
EF_TEST(test_import_never_removes_an_existing_path)
{
    char dir[600], src[700], tem[700], file[700], fifo[700], args[2048], p[1024];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-keep"));
    snprintf(src, sizeof src, "%s/src", dir);
    snprintf(tem, sizeof tem, "%s/tem", dir);
    snprintf(file, sizeof file, "%s/plain.txt", dir);
    snprintf(fifo, sizeof fifo, "%s/pipe", dir);
    assert_int_equal(ef_mkdirs(src), 0);
    assert_int_equal(ef_mkdirs(tem), 0);
    EfImage *img = make_frame(1);
    snprintf(p, sizeof p, "%s/a.png", src);
    assert_int_equal(ef_image_write(p, img), 0);
    ef_image_free(img);
    FILE *fp;
    snprintf(p, sizeof p, "%s/x.tem", tem);
    fp = fopen(p, "w");
    assert_non_null(fp);
    fprintf(fp, "189\n");
    for (int i = 0; i < 189; i++) fprintf(fp, "%d\t%d\n", 100 + i, 300 - i);
    fclose(fp);
    ef_test_write(file, "keep me\n");
    assert_int_equal(mkfifo(fifo, 0600), 0);
    const char *targets[2] = {file, fifo};
    for (int k = 0; k < 2; k++) {
        snprintf(args, sizeof args, "import frames %s %s --id a", src, targets[k]);
        assert_int_equal(run(args, NULL), 2);
        assert_non_null(strstr(g_err, "not a folder"));
        snprintf(args, sizeof args, "import tem %s %s", tem, targets[k]);
        assert_int_equal(run(args, NULL), 2);
        assert_non_null(strstr(g_err, "not a folder"));
    }
    char *t = slurp(file);
    assert_string_equal(t, "keep me\n");
    free(t);
    struct stat st;
    assert_int_equal(stat(fifo, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    ef_remove_tree(dir);
}

EF_TEST(test_help_and_usage)
{
    char dir[600], out[700], args[1024];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-help"));
    snprintf(out, sizeof out, "%s/out.txt", dir);
    const char *helps[] = {"import --help", "import ck --help", "import video --help", "import frames --help",
                           "import tem --help", "import carma --help", "info --help"};
    for (size_t k = 0; k < sizeof helps / sizeof helps[0]; k++) {
        assert_int_equal(run(helps[k], out), 0);
        char *t = slurp(out);
        if (!strstr(t, "usage: emofap")) fail_msg("'%s' printed no usage", helps[k]);
        free(t);
    }
    assert_int_equal(run("import", NULL), 2);
    assert_int_equal(run("import nonsense", NULL), 2);
    assert_int_equal(run("import ck onlyone", NULL), 2);
    assert_int_equal(run("import ck a b --bogus", NULL), 2);
    assert_non_null(strstr(g_err, "--bogus"));
    assert_int_equal(run("info", NULL), 2);
    snprintf(args, sizeof args, "info %s", dir);
    assert_int_equal(run(args, NULL), 2);          /* not a corpus */
    assert_non_null(strstr(g_err, "corpus.tsv"));
    /* a malformed corpus.tsv: exit 2 with file:line */
    char p[800];
    ef_test_writef("id\temotion\tsplit\tn_frames\nS1\thappy\ttrain\tmany\n", "%s/corpus.tsv", dir);
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "corpus.tsv:2:"));
    /* import into a non-empty folder that is not a corpus is refused, and the folder untouched */
    char nc[800], src[800];
    snprintf(nc, sizeof nc, "%s/notcorpus", dir);
    snprintf(src, sizeof src, "%s/frames", dir);
    assert_int_equal(ef_mkdirs(nc), 0);
    assert_int_equal(ef_mkdirs(src), 0);
    ef_test_writef("keep me", "%s/mine.txt", nc);
    snprintf(p, sizeof p, "%s/f.png", src);
    EfImage *img = make_frame(1);
    assert_int_equal(ef_image_write(p, img), 0);
    ef_image_free(img);
    snprintf(args, sizeof args, "import frames %s %s --id x", src, nc);
    assert_int_equal(run(args, NULL), 2);
    assert_non_null(strstr(g_err, "not a corpus"));
    char **names = NULL;
    int n = 0;
    assert_int_equal(ef_list_dir(nc, NULL, &names, &n), 0);
    assert_int_equal(n, 1);
    ef_free_names(names, n);
    snprintf(p, sizeof p, "%s/seq", nc);
    assert_false(ef_is_dir(p));
    ef_remove_tree(dir);
}

/* The start-up split (cli/main.c): the emofap binary needs no imaging, video or GUI library
 * (its DT_NEEDED list), runs the light commands itself, hands the others to emofap-full with
 * the same arguments, and says so clearly when emofap-full is missing. */
EF_TEST(test_light_binary)
{
    char cmd[2048], out[700], dir[600];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("cli-light"));
    snprintf(out, sizeof out, "%s/needed.txt", dir);
    snprintf(cmd, sizeof cmd, "readelf -d %s > %s", EF_EMOFAP_BIN, out);
    if (system(cmd) != 0) skip(); /* no binutils */
    char *t = slurp(out);
    const char *heavy[] = {"opencv", "OpenImageIO", "dlib", "glfw", "libGL", "OpenGL", "imgui", "stdc++", "avcodec"};
    for (size_t i = 0; i < sizeof heavy / sizeof heavy[0]; i++)
        if (strstr(t, heavy[i])) fail_msg("emofap needs %s:\n%s", heavy[i], t);
    assert_non_null(strstr(t, "NEEDED")); /* the list was read */
    free(t);
    /* an image command runs in emofap-full (its usage), a light one in emofap */
    snprintf(out, sizeof out, "%s/out.txt", dir);
    assert_int_equal(run("track --help", out), 0);
    t = slurp(out);
    assert_non_null(strstr(t, "usage: emofap track"));
    free(t);
    assert_int_equal(run("help detect", out), 0);
    t = slurp(out);
    assert_non_null(strstr(t, "usage: emofap detect"));
    free(t);
    assert_int_equal(run("render --bogus", NULL), 2); /* exit codes pass through the exec */
    assert_non_null(strstr(g_err, "--bogus"));
    /* a copy of emofap alone in a folder: light commands run, image commands name what is missing */
    char copy[800];
    snprintf(copy, sizeof copy, "%s/emofap", dir);
    snprintf(cmd, sizeof cmd, "cp %s %s", EF_EMOFAP_BIN, copy);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "%s train --help >/dev/null", copy);
    assert_int_equal(ef_test_run(cmd, g_err, sizeof g_err), 0);
    snprintf(cmd, sizeof cmd, "%s track --help", copy);
    assert_int_equal(ef_test_run(cmd, g_err, sizeof g_err), 1);
    if (!strstr(g_err, "emofap-full") || !strstr(g_err, "libexec/emofap/emofap-full"))
        fail_msg("the message does not name emofap-full: %s", g_err);
    ef_remove_tree(dir);
}

EF_TEST_MAIN(test_import_ck_tree, test_import_ck_failure_leaves_nothing, test_import_video_and_info,
             test_import_frames, test_import_frames_order_and_bad_images, test_import_tem,
             test_import_never_removes_an_existing_path, test_help_and_usage, test_light_binary)
