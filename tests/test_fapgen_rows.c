/* The FAP -> landmark map's training rows take each sequence's neutral as fapgen does
 * (ef_fapgen_rows_add_corpus, fapgen/fapgen_corpus.h; the neutral of fapgen/neutral.h): on
 * single_face with dlib's points, every row's 12 FAPs equal the frame's FAPs in the faps.fap
 * that `fapgen --align similarity --filter none` writes (to its rounding), with the neutral
 * chosen, marked in meta.txt and given; a one-frame neutral's own frame and frames with an
 * occluded point give no row. And a measurement: the map held out (leave one of the three videos out)
 * trained against each video's frame 1 (the rows' earlier neutral) or its chosen neutral,
 * tested on FAPs measured against the chosen neutral (what fapgen gives the renderer). */
#include "testutil.h"
#include "tests/testcorpus.h"

#include <math.h>
#include <unistd.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/lmflags.h"
#include "fapgen/fapgen_corpus.h"
#include "fapgen/fapmap.h"
#include "fapgen/neutral.h"

static const char *const k_videos[3] = {"single_face", "cap12_edit", "cap13_edit2"};
static const int k_fps[3] = {30, 25, 25};

/* A corpus at root holding the videos first..last of k_videos (their dlib68 points as landmarks,
 * copied); NULL (the test skips) without the shared data. */
static EfCorpus *video_corpus(const char *root, int first, int last)
{
    const char *data = ef_test_shared_data();
    char dir[1024], cmd[4096], path[1200];
    for (int v = first; v <= last; v++) {
        snprintf(dir, sizeof dir, "%s/video/%s.dlib68", data ? data : "", k_videos[v]);
        if (!data || !ef_is_dir(dir)) {
            fprintf(stderr, "skipping: no %s\n", dir);
            return NULL;
        }
    }
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    for (int v = first; v <= last; v++) {
        ef_test_corpus_put(c, k_videos[v], "happy", "train", 0);
        assert_int_equal(ef_corpus_save(c), 0);
        assert_int_equal(ef_corpus_make_seq_dirs(c, k_videos[v]), 0);
        snprintf(cmd, sizeof cmd, "cp '%s/video/%s.dlib68'/*.pts '%s/seq/%s/landmarks/'", data, k_videos[v], root, k_videos[v]);
        assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
        snprintf(path, sizeof path, "%s/seq/%s/meta.txt", root, k_videos[v]);
        snprintf(cmd, sizeof cmd, "fps=%d\n", k_fps[v]);
        ef_test_write(path, cmd);
    }
    return c;
}

/* The rows of corpus c (one sequence, id) against fapgen's faps.fap of it, both with o: row i is
 * the i-th frame (in order) that is not a one-frame neutral and has no occluded point. Returns
 * the largest |row FAP - faps.fap FAP| and sets *neutral to fapgen's neutral frame. */
static double rows_vs_fapgen(EfCorpus *c, const char *id, const EfFapgenOptions *o, int *neutral, int *n_rows)
{
    EfFapgenSeqResult res;
    assert_int_equal(ef_fapgen_corpus_seq(c, id, o, &res), 0);
    *neutral = res.neutral_frame;
    char lmdir[1200], path[1200];
    assert_int_equal(ef_corpus_seq_path(c, id, "landmarks", lmdir, sizeof lmdir), 0);
    assert_int_equal(ef_corpus_seq_path(c, id, "faps.fap", path, sizeof path), 0);
    EfFapSeq *fs = NULL;
    assert_int_equal(ef_fap_read(path, &fs), 0);
    EfShape *shapes = NULL;
    int *frames = NULL, n = 0;
    unsigned char *occ = NULL;
    assert_int_equal(ef_fapgen_load_landmarks(lmdir, &shapes, &frames, &n), 0);
    assert_int_equal(ef_fapgen_load_occlusion(lmdir, frames, n, &occ), 0);
    /* the neutral's frames: the one given or marked, else the chooser's */
    EfFapgenNeutral nt;
    memset(&nt, 0, sizeof nt);
    int mark = o->neutral_frame;
    if (!mark) assert_int_equal(ef_corpus_seq_neutral(c, id, &mark), 0);
    if (mark) {
        nt.n_idx = 1;
        for (int t = 0; t < n; t++)
            if (frames[t] == mark) nt.idx[0] = t;
    } else {
        assert_int_equal(ef_fapgen_neutral_choose(shapes, frames, n, occ, ef_corpus_seq_fps(c, id), o->neutral_k, &nt), 0);
    }
    assert_int_equal(frames[nt.idx[0]], res.neutral_frame);
    EfFapgenRows rows = {0};
    int ns = 0, nk = 0;
    assert_int_equal(ef_fapgen_rows_add_corpus(&rows, c, o, &ns, &nk), 0);
    assert_int_equal(ns, 1);
    double worst = 0;
    int i = 0;
    for (int t = 0; t < n; t++) {
        int skip = nt.n_idx == 1 && t == nt.idx[0];
        for (int p = 0; p < EF_SHAPE_N; p++) skip |= occ[(size_t)t * EF_SHAPE_N + p];
        if (skip) continue;
        assert_true(i < rows.n);
        double f12[12];
        ef_fap_get12(fs, frames[t] - 1, f12);
        for (int k = 0; k < 12; k++) worst = fmax(worst, fabs(rows.fap12[(size_t)i * 12 + k] - f12[k]));
        i++;
    }
    assert_int_equal(i, rows.n);
    *n_rows = rows.n;
    ef_fapgen_rows_free(&rows);
    ef_fap_free(fs);
    free(shapes);
    free(frames);
    free(occ);
    return worst;
}

EF_TEST(test_rows_take_fapgens_neutral)
{
    char root[700], path[1200];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-rows"));
    EfCorpus *c = video_corpus(root, 0, 0);
    if (!c) skip();
    EfFapgenOptions o;
    ef_fapgen_options_default(&o);
    o.align = EF_FAPGEN_ALIGN_SIMILARITY; /* the map's head-motion model */
    o.filter = EF_FAPGEN_FILTER_NONE;     /* rows are single frames */
    int neutral, n_rows;
    double d = rows_vs_fapgen(c, "single_face", &o, &neutral, &n_rows);
    fprintf(stderr, "chosen neutral (frame %d, the median of %d): %d rows, largest |row - faps.fap| %.3f\n", neutral,
            o.neutral_k, n_rows, d);
    assert_true(neutral != 1); /* else the test could not tell the earlier rows (frame 1) apart */
    assert_int_equal(n_rows, 72); /* a median neutral: every frame gives a row */
    assert_true(d <= 0.5 + 1e-6); /* faps.fap rounds to whole units */
    /* the earlier rows' neutral (frame 1: row i is frame i + 2) disagrees with fapgen's faps.fap */
    EfFapgenRows first = {0};
    int ns, nk, n1;
    o.neutral_frame = 1;
    assert_int_equal(ef_fapgen_rows_add_corpus(&first, c, &o, &ns, &nk), 0);
    o.neutral_frame = 0;
    snprintf(path, sizeof path, "%s/seq/single_face/faps.fap", root);
    EfFapSeq *fs = NULL;
    assert_int_equal(ef_fap_read(path, &fs), 0);
    assert_int_equal(first.n, 71);
    double diff = 0;
    for (int i = 0; i < first.n; i++) {
        double f12[12];
        ef_fap_get12(fs, i + 1, f12);
        for (int k = 0; k < 12; k++) diff = fmax(diff, fabs(first.fap12[(size_t)i * 12 + k] - f12[k]));
    }
    fprintf(stderr, "rows against frame 1 vs fapgen's faps.fap (the chosen neutral): up to %.1f apart\n", diff);
    assert_true(diff > 5);
    ef_fap_free(fs);
    ef_fapgen_rows_free(&first);
    /* marked in meta.txt; given (over the mark) */
    assert_int_equal(ef_corpus_seq_set_meta(c, "single_face", "neutral", "20"), 0);
    d = rows_vs_fapgen(c, "single_face", &o, &neutral, &n1);
    assert_int_equal(neutral, 20);
    assert_int_equal(n1, 71);
    assert_true(d <= 0.5 + 1e-6);
    o.neutral_frame = 9;
    d = rows_vs_fapgen(c, "single_face", &o, &neutral, &n1);
    assert_int_equal(neutral, 9);
    assert_true(d <= 0.5 + 1e-6);
    o.neutral_frame = 0;
    assert_int_equal(ef_corpus_seq_set_meta(c, "single_face", "neutral", NULL), 0);
    /* an occluded point on frame 40: no row for it */
    unsigned char fl[EF_SHAPE_N] = {0};
    fl[62] = EF_LM_OCCLUDED;
    snprintf(path, sizeof path, "%s/seq/single_face/landmarks/000040.flags", root);
    assert_int_equal(ef_lmflags_write(path, fl), 0);
    d = rows_vs_fapgen(c, "single_face", &o, &neutral, &n1);
    assert_int_equal(n1, n_rows - 1);
    /* a bad mark: the rows refuse it as fapgen does, naming meta.txt */
    assert_int_equal(ef_corpus_seq_set_meta(c, "single_face", "neutral", "999"), 0);
    EfFapgenRows bad = {0};
    assert_int_equal(ef_fapgen_rows_add_corpus(&bad, c, &o, &ns, &nk), EF_ERR_NOTFOUND);
    assert_non_null(strstr(ef_error_message(), "neutral frame 999"));
    ef_fapgen_rows_free(&bad);
    ef_corpus_free(c);
}

/* The measurement (printed): leave one video out, ridge 1e-3, plain map. */
EF_TEST(test_held_out_map_by_neutral)
{
    char base[700], root[3][800];
    snprintf(base, sizeof base, "%s", ef_test_tmpdir("fapgen-rows-cv"));
    EfCorpus *c[3];
    for (int v = 0; v < 3; v++) {
        snprintf(root[v], sizeof root[v], "%s/c%d", base, v);
        if (!(c[v] = video_corpus(root[v], v, v))) {
            for (int u = 0; u < v; u++) ef_corpus_free(c[u]);
            skip();
        }
    }
    EfFapgenOptions o;
    ef_fapgen_options_default(&o);
    o.align = EF_FAPGEN_ALIGN_SIMILARITY;
    double sum[2] = {0, 0};
    for (int h = 0; h < 3; h++) {
        EfFapgenRows te = {0};
        int ns, nk;
        assert_int_equal(ef_fapgen_rows_add_corpus(&te, c[h], &o, &ns, &nk), 0); /* the chosen neutral */
        fprintf(stderr, "held out %-12s:", k_videos[h]);
        for (int s = 0; s < 2; s++) {
            EfFapgenRows tr = {0};
            o.neutral_frame = s == 0 ? 1 : 0;
            for (int v = 0; v < 3; v++)
                if (v != h) assert_int_equal(ef_fapgen_rows_add_corpus(&tr, c[v], &o, &ns, &nk), 0);
            o.neutral_frame = 0;
            EfFapMap *m = ef_fapmap_train(tr.n, tr.fap12, tr.disp, 1e-3);
            assert_non_null(m);
            double e, x, b, bx;
            ef_fapgen_map_error(m, &te, &e, &x);
            ef_fapgen_map_error(NULL, &te, &b, &bx);
            fprintf(stderr, "  trained against %s: %.4f (neutral face %.4f)", s == 0 ? "frame 1" : "the chosen neutral", e, b);
            sum[s] += e;
            ef_fapmap_free(m);
            ef_fapgen_rows_free(&tr);
        }
        fprintf(stderr, "\n");
        ef_fapgen_rows_free(&te);
    }
    fprintf(stderr, "mean held-out landmark error / eye-centre distance: frame 1 %.4f, chosen %.4f\n", sum[0] / 3, sum[1] / 3);
    for (int v = 0; v < 3; v++) ef_corpus_free(c[v]);
}

EF_TEST_MAIN(test_rows_take_fapgens_neutral, test_held_out_map_by_neutral)
