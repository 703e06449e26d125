/* Tests of the neutral frame as the annotator marks it (annotator/model/seqfaps.h), shared by
 * the landmarks and the review modes: the file number of a frame's name; marking writes
 * meta.txt and recomputes faps.fap exactly as `fapgen --neutral N` computes it, marking the
 * marked frame again unmarks it (the chosen neutral again); a meta.txt that cannot be written
 * changes nothing; a mark fapgen cannot use is said in red and leaves faps.fap stale. And a
 * scripted review session under Xvfb (tests/gui/review_neutral.sh): Shift+M marks the displayed
 * frame, the review reopens on the new FAPs, the landmarks mode sees the mark, Shift+M unmarks.
 *
 * The corpus (group setup): `emofap import video` of single_face.mp4 with dlib's 68 points of
 * its frames (../shared/data/video/single_face.dlib68) as its landmarks, then `fapgen`. */
#include "testutil.h"
#include "tests/testgui.h"

#include <sys/stat.h>
#include <unistd.h>

#include "annotator/model/seqfaps.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "fapgen/fapgen_corpus.h"

static char g_root[512];   /* temporary folder */
static char g_corpus[600]; /* g_root/corp */
static char g_seq[700];    /* g_corpus/seq/sf */
static int g_ok;

/* The corpus of the file's comment in g_corpus: 0, 1 when the shared data is absent (the tests
 * skip), -1 when a command failed. */
static int make_corpus(void)
{
    char video[600], pts[600], cmd[4096];
    const char *data = ef_test_shared_data();
    snprintf(video, sizeof video, "%s/video/single_face.mp4", data ? data : "");
    snprintf(pts, sizeof pts, "%s/video/single_face.dlib68", data ? data : "");
    if (!data || !ef_is_file(video) || !ef_is_dir(pts)) {
        fprintf(stderr, "skipping: no ../shared/data/video/single_face.mp4 + single_face.dlib68\n");
        return 1;
    }
    snprintf(g_root, sizeof g_root, "%s", ef_test_tmpdir("review-neutral"));
    snprintf(g_corpus, sizeof g_corpus, "%s/corp", g_root);
    snprintf(g_seq, sizeof g_seq, "%s/seq/sf", g_corpus);
    snprintf(cmd, sizeof cmd,
             "cd '%s' && E='%s' && $E import video '%s' corp --id sf --emotion happy >/dev/null && "
             "mkdir -p corp/seq/sf/landmarks && cp '%s'/*.pts corp/seq/sf/landmarks/ && $E fapgen corp --seq sf >/dev/null",
             g_root, EF_EMOFAP_BIN, video, pts);
    const int rc = ef_test_run(cmd, NULL, 0);
    if (rc) fprintf(stderr, "setup failed: %s\n", cmd);
    return rc ? -1 : 0;
}

static int setup(void **state)
{
    (void)state;
    const int rc = make_corpus();
    g_ok = rc == 0;
    return rc < 0 ? -1 : 0;
}

static int teardown(void **state)
{
    (void)state;
    if (g_root[0] && !getenv("EF_TEST_KEEP")) ef_remove_tree(g_root);
    return 0;
}

/* faps.fap of the sequence (or path), read */
static EfFapSeq *read_fap(const char *path)
{
    char p[1024];
    if (!path) snprintf(p, sizeof p, "%s/faps.fap", g_seq);
    EfFapSeq *fs = NULL;
    if (ef_fap_read(path ? path : p, &fs) != 0) fprintf(stderr, "%s\n", ef_error_message());
    assert_non_null(fs);
    return fs;
}

/* 1 if a and b hold the same frames, masks and values */
static int same_fap(const EfFapSeq *a, const EfFapSeq *b)
{
    if (a->n_frames != b->n_frames) return 0;
    const size_t n = (size_t)a->n_frames * 68;
    return !memcmp(a->mask, b->mask, n) && !memcmp(a->value, b->value, n * sizeof *a->value);
}

/* faps.fap as `emofap fapgen --neutral frame` writes it (frame 0: the default neutral) */
static EfFapSeq *fapgen_with(EfCorpus *c, int frame)
{
    EfFapgenOptions o;
    EfFapgenSeqResult res;
    ef_fapgen_options_default(&o);
    o.neutral_frame = frame;
    assert_int_equal(ef_fapgen_corpus_seq(c, "sf", &o, &res), 0);
    if (frame) assert_int_equal(res.neutral_frame, frame);
    return read_fap(NULL);
}

EF_TEST(test_frame_number)
{
    assert_int_equal(ef_seqfaps_frame_number("000012.png", 3), 12);
    assert_int_equal(ef_seqfaps_frame_number("frames/000012.png", 3), 12);
    assert_int_equal(ef_seqfaps_frame_number("000007", 3), 7);
    assert_int_equal(ef_seqfaps_frame_number("img_7.png", 3), 3);
    assert_int_equal(ef_seqfaps_frame_number("12a.png", 3), 3);
    assert_int_equal(ef_seqfaps_frame_number("000000.png", 3), 3);
    assert_int_equal(ef_seqfaps_frame_number("", 3), 3);
    assert_int_equal(ef_seqfaps_frame_number(NULL, 3), 3);
}

/* Marking frame K recomputes faps.fap against K (the same file fapgen --neutral K writes);
 * K again unmarks it and faps.fap is the default neutral's again. */
EF_TEST(test_toggle_neutral)
{
    if (!g_ok) skip();
    EfCorpus *c = ef_corpus_open(g_corpus);
    assert_non_null(c);
    const int K = 9;
    EfFapSeq *given = fapgen_with(c, K), *chosen = fapgen_with(c, 0); /* faps.fap: the chosen neutral's */
    assert_false(same_fap(chosen, given)); /* the test can tell the two apart */
    EfSeqFaps nf;
    char msg[1024], val[64];
    assert_int_equal(ef_seqfaps_load(&nf, c, "sf"), 0);
    assert_int_equal(nf.mark, 0);
    assert_int_equal(ef_seqfaps_toggle_neutral(&nf, c, "sf", K, msg, sizeof msg), 0);
    fprintf(stderr, "marked: %s\n", msg);
    assert_int_equal(nf.mark, K);
    assert_int_equal(nf.used, K);
    assert_int_equal(nf.failed, 0);
    assert_non_null(strstr(msg, "this frame is the neutral face"));
    assert_non_null(strstr(msg, "marked in meta.txt"));
    assert_int_equal(ef_corpus_seq_meta(c, "sf", "neutral", val, sizeof val, NULL, 0, NULL), 1);
    assert_int_equal(atoi(val), K);
    EfFapSeq *now = read_fap(NULL);
    assert_true(same_fap(now, given));
    ef_fap_free(now);
    EfSeqFaps again; /* a mode opening the sequence later reads the mark */
    assert_int_equal(ef_seqfaps_load(&again, c, "sf"), 0);
    assert_int_equal(again.mark, K);
    assert_int_equal(ef_seqfaps_toggle_neutral(&nf, c, "sf", K, msg, sizeof msg), 0);
    fprintf(stderr, "unmarked: %s\n", msg);
    assert_int_equal(nf.mark, 0);
    assert_true(nf.used >= 1 && nf.used != K);
    assert_non_null(strstr(msg, "neutral mark removed"));
    assert_int_equal(ef_corpus_seq_meta(c, "sf", "neutral", val, sizeof val, NULL, 0, NULL), 0);
    now = read_fap(NULL);
    assert_true(same_fap(now, chosen));
    ef_fap_free(now);
    ef_fap_free(chosen);
    ef_fap_free(given);
    ef_corpus_free(c);
}

/* A frame without landmarks marked: fapgen refuses it, said in red (failed, "NOT
 * recomputed"), faps.fap kept and marked stale; marking it again removes the mark and the
 * FAPs are recomputed. No frame number, or a meta.txt that cannot be replaced: nothing changes. */
EF_TEST(test_toggle_errors)
{
    if (!g_ok) skip();
    EfCorpus *c = ef_corpus_open(g_corpus);
    assert_non_null(c);
    EfSeqFaps nf;
    char msg[1024], path[1200];
    assert_int_equal(ef_seqfaps_load(&nf, c, "sf"), 0);
    EfFapSeq *before = read_fap(NULL);
    assert_true(ef_seqfaps_toggle_neutral(&nf, c, "sf", 500, msg, sizeof msg) != 0);
    fprintf(stderr, "no landmarks: %s\n", msg);
    assert_int_equal(nf.failed, 1);
    assert_int_equal(nf.mark, 500);
    assert_non_null(strstr(msg, "FAPs NOT recomputed (faps.fap is stale)"));
    assert_non_null(strstr(msg, "neutral frame 500"));
    snprintf(path, sizeof path, "%s/%s", g_seq, EF_CORPUS_FAPS_STALE);
    assert_true(ef_is_file(path));
    EfFapSeq *kept = read_fap(NULL);
    assert_true(same_fap(kept, before));
    ef_fap_free(kept);
    assert_int_equal(ef_seqfaps_toggle_neutral(&nf, c, "sf", 500, msg, sizeof msg), 0);
    assert_int_equal(nf.failed, 0);
    assert_int_equal(nf.mark, 0);
    assert_false(ef_is_file(path));
    /* meta.txt cannot be replaced (a folder in its place; works as root too): not marked,
     * faps.fap untouched */
    assert_int_equal(ef_seqfaps_toggle_neutral(&nf, c, "sf", 0, msg, sizeof msg), EF_ERR_USAGE);
    char meta[800], aside[820];
    snprintf(meta, sizeof meta, "%s/meta.txt", g_seq);
    snprintf(aside, sizeof aside, "%s.aside", meta);
    assert_int_equal(rename(meta, aside), 0);
    assert_int_equal(mkdir(meta, 0755), 0);
    assert_true(ef_seqfaps_toggle_neutral(&nf, c, "sf", 9, msg, sizeof msg) != 0);
    fprintf(stderr, "meta.txt a folder: %s\n", msg);
    assert_non_null(strstr(msg, "cannot mark the neutral frame"));
    assert_int_equal(nf.mark, 0);
    assert_int_equal(rmdir(meta), 0);
    assert_int_equal(rename(aside, meta), 0);
    char val[64];
    assert_int_equal(ef_corpus_seq_meta(c, "sf", "neutral", val, sizeof val, NULL, 0, NULL), 0);
    EfFapSeq *after = read_fap(NULL);
    assert_true(same_fap(after, before));
    ef_fap_free(after);
    ef_fap_free(before);
    ef_corpus_free(c);
}

/* The review session (review_neutral.sh): the faps.fap written by its Shift+M on frame 12 is
 * fapgen --neutral 12's. */
EF_TEST(test_gui_review_neutral)
{
    if (!g_ok) skip();
    if (!ef_test_gui_available()) skip();
#ifdef EF_HAVE_GUI
    const int frame = 12;
    char shots[1024], env[200], path[1400];
    snprintf(shots, sizeof shots, "%s/shots-review-neutral", g_root);
    snprintf(env, sizeof env, "SEQ=sf FRAME=%d", frame);
    assert_int_equal(ef_test_gui_driver("review_neutral.sh", g_corpus, shots, env), 0);
    snprintf(path, sizeof path, "%s/review-neutral.fap", ef_test_output_dir());
    EfFapSeq *gui = read_fap(path);
    EfCorpus *c = ef_corpus_open(g_corpus);
    assert_non_null(c);
    EfFapSeq *cli = fapgen_with(c, frame);
    assert_true(same_fap(gui, cli));
    ef_fap_free(gui);
    ef_fap_free(cli);
    ef_fap_free(fapgen_with(c, 0)); /* faps.fap back to the default neutral */
    ef_corpus_free(c);
#endif
}

EF_TEST_GROUP_MAIN(setup, teardown, test_frame_number, test_toggle_neutral, test_toggle_errors,
                   test_gui_review_neutral)
