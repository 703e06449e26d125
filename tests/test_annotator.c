/* Tests of the annotator: trace recording with undo/redo, the Feeltrace disc, the autosave journal, the
 * decode-ahead player, the browser status, the landmark-correction model (lmedit), `emofap agree`, and scripted GUI sessions under
 * Xvfb driven by xdotool (tests/gui/ scripts). */
#include "testutil.h"
#include "tests/testgui.h"
#include "tests/testcorpus.h"

#include <math.h>

#include "core/stats.h"
#include "annotator/model/browse.h"
#include "annotator/model/disc.h"
#include "annotator/model/journal.h"
#include "annotator/model/lmedit.h"
#include "annotator/model/player.h"
#include "annotator/model/tracerec.h"
#include "core/corpus.h"
#include "core/datadir.h"
#include "core/fap.h"
#include "core/rng.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/trace.h"
#include "tracker/tracker.h"
#include "adapters/cv.h"

/* ------------------------------------------------------------------ trace recording */

static void test_tracerec(void **state)
{
    (void)state;
    EfTraceRec *r = ef_tracerec_new(10, 25);
    assert_non_null(r);
    assert_null(ef_tracerec_new(0, 25));
    assert_int_equal(ef_tracerec_count(r), 0);
    assert_int_equal(ef_tracerec_set(r, 11, 0, 0), EF_ERR_RANGE);
    /* take 1: frames 1..5 by interpolation from (0,0) at frame 1 to (0.8,-0.4) at frame 5 */
    assert_int_equal(ef_tracerec_checkpoint(r), 0);
    ef_tracerec_set(r, 1, 0, 0);
    ef_tracerec_set_span(r, 1, 0, 0, 5, 0.8, -0.4);
    double e, a;
    assert_int_equal(ef_tracerec_count(r), 5);
    assert_true(ef_tracerec_get(r, 3, &e, &a));
    assert_true(fabs(e - 0.4) < 1e-12 && fabs(a + 0.2) < 1e-12);
    assert_false(ef_tracerec_get(r, 6, &e, &a));
    /* clamping */
    ef_tracerec_set(r, 6, 3, -7);
    assert_true(ef_tracerec_get(r, 6, &e, &a) && e == 1.0 && a == -1.0);
    /* take 2 overwrites 3..4; undo brings take 1 back, redo take 2 */
    assert_int_equal(ef_tracerec_checkpoint(r), 0);
    ef_tracerec_set(r, 3, -0.5, 0.5);
    ef_tracerec_set(r, 4, -0.5, 0.5);
    assert_int_equal(ef_tracerec_undo(r), 0);
    assert_true(ef_tracerec_get(r, 3, &e, &a) && fabs(e - 0.4) < 1e-12);
    assert_int_equal(ef_tracerec_redo(r), 0);
    assert_true(ef_tracerec_get(r, 3, &e, &a) && e == -0.5);
    assert_int_equal(ef_tracerec_undo(r), 0);
    assert_int_equal(ef_tracerec_undo(r), 0);
    assert_int_equal(ef_tracerec_count(r), 0);
    assert_int_equal(ef_tracerec_undo(r), EF_ERR_RANGE);
    assert_int_equal(ef_tracerec_redo(r), 0);
    /* a new edit clears redo */
    assert_int_equal(ef_tracerec_checkpoint(r), 0);
    assert_false(ef_tracerec_can_redo(r));
    /* export: rows in frame order, time (f-1)/fps */
    EfTrace *t = NULL;
    assert_int_equal(ef_tracerec_to_trace(r, &t), 0);
    assert_int_equal(t->n, 6);
    assert_int_equal(t->frame[5], 6);
    assert_true(fabs(t->time[4] - 4.0 / 25) < 1e-15);
    EfTraceRec *r2 = ef_tracerec_new(4, 25);
    ef_tracerec_load(r2, t); /* frames beyond 4 dropped */
    assert_int_equal(ef_tracerec_count(r2), 4);
    ef_tracerec_clear_range(r2, 2, 3);
    assert_int_equal(ef_tracerec_count(r2), 2);
    ef_trace_free(t);
    ef_tracerec_free(r2);
    /* more than 64 undo points: the oldest are dropped, no leak */
    for (int i = 0; i < 80; i++) ef_tracerec_checkpoint(r);
    int undos = 0;
    while (ef_tracerec_undo(r) == 0) undos++;
    assert_int_equal(undos, 64);
    ef_tracerec_free(r);
    ef_tracerec_free(NULL);
}

/* ------------------------------------------------------------------ disc */

static void test_disc(void **state)
{
    (void)state;
    double e, a;
    /* screen y is down: a point above the centre is active */
    ef_disc_from_screen(100, 100, 50, 125, 75, &e, &a);
    assert_true(fabs(e - 0.5) < 1e-6 && fabs(a - 0.5) < 1e-6);
    /* outside: projected onto the rim */
    ef_disc_from_screen(100, 100, 50, 300, 100, &e, &a);
    assert_true(fabs(e - 1) < 1e-9 && fabs(a) < 1e-9);
    ef_disc_from_screen(100, 100, 50, 200, 0, &e, &a);
    assert_true(fabs(e - sqrt(0.5)) < 1e-6 && fabs(a - sqrt(0.5)) < 1e-6);
    float px, py;
    ef_disc_to_screen(100, 100, 50, -0.2, 0.4, &px, &py);
    assert_true(fabs(px - 90) < 1e-4 && fabs(py - 80) < 1e-4);
    /* Feeltrace colours: active-positive yellow, active-negative red, passive-negative blue,
     * passive-positive green */
    uint8_t r, g, b;
    ef_disc_colour(0.7, 0.7, &r, &g, &b);
    assert_true(r > 200 && g > 180 && b < 90);
    ef_disc_colour(-0.7, 0.7, &r, &g, &b);
    assert_true(r > 200 && g < 90 && b < 90);
    ef_disc_colour(-0.7, -0.7, &r, &g, &b);
    assert_true(b > 200 && r < 100);
    ef_disc_colour(0.7, -0.7, &r, &g, &b);
    assert_true(g > 180 && r < 100 && b < 120);
    ef_disc_colour(0, 0, &r, &g, &b); /* centre: near white */
    assert_true(r > 180 && g > 180 && b > 180);
    assert_string_equal(ef_disc_quadrant(0.5, 0.5), "active positive");
    assert_string_equal(ef_disc_quadrant(-0.5, -0.5), "passive negative");
    assert_string_equal(ef_disc_quadrant(0.01, 0.01), "neutral");
    int n;
    const EfDiscWord *w = ef_disc_words(&n);
    assert_true(n >= 12);
    int quad[4] = {0, 0, 0, 0};
    for (int i = 0; i < n; i++) {
        assert_true(w[i].e * w[i].e + w[i].a * w[i].a <= 1.0);
        quad[(w[i].e >= 0 ? 0 : 1) + (w[i].a >= 0 ? 0 : 2)]++;
    }
    for (int q = 0; q < 4; q++) assert_true(quad[q] >= 3);
}

/* ------------------------------------------------------------------ fixtures */

/* The number of autosaved traces in root's journal. */
static int journal_count(const char *root)
{
    EfJournalEntry *e = NULL;
    int n = -1;
    assert_int_equal(ef_journal_list(root, &e, &n), 0);
    free(e);
    return n;
}

/* A corpus in a fresh folder root (tag) with sequences ids[] of n_frames PNG frames each;
 * frame f of sequence s has the gray value 10*f + s in its first pixel and a moving bar. */
static void make_corpus(const char *tag, char root[512], const char *const *ids, int nseq, int n_frames, double fps)
{
    snprintf(root, 512, "%s", ef_test_tmpdir(tag));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    for (int s = 0; s < nseq; s++) {
        ef_test_corpus_put(c, ids[s], s % 2 ? "sadness" : "happy", s % 2 ? "test" : "train", n_frames);
        assert_int_equal(ef_corpus_make_seq_dirs(c, ids[s]), 0);
        char dir[4096], path[4200];
        ef_corpus_seq_path(c, ids[s], "frames", dir, sizeof dir);
        EfImage *img = ef_image_new(160, 120, 3, EF_PIX_U8);
        for (int f = 1; f <= n_frames; f++) {
            uint8_t *p = ef_image_u8(img);
            for (int y = 0; y < 120; y++)
                for (int x = 0; x < 160; x++) {
                    uint8_t v = (uint8_t)((x / 4 == f % 40) ? 250 : 40 + (y + f) % 60);
                    p[(y * 160 + x) * 3 + 0] = v;
                    p[(y * 160 + x) * 3 + 1] = (uint8_t)(v / 2);
                    p[(y * 160 + x) * 3 + 2] = (uint8_t)(255 - v);
                }
            p[0] = (uint8_t)(10 * f + s);
            snprintf(path, sizeof path, "%s/%06d.png", dir, f);
            assert_int_equal(ef_image_write(path, img), 0);
        }
        ef_image_free(img);
        if (fps > 0) {
            char meta[4096], text[64];
            ef_corpus_seq_path(c, ids[s], "meta.txt", meta, sizeof meta);
            snprintf(text, sizeof text, "fps=%g\n", fps);
            ef_test_write(meta, text);
        }
    }
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);
}

static EfTrace *make_trace(int n, double fps, double e0, double de, double a0, double da)
{
    EfTrace *t = ef_trace_new(n);
    for (int i = 0; i < n; i++) {
        t->frame[i] = i + 1;
        t->time[i] = i / fps;
        t->e[i] = e0 + de * i;
        t->a[i] = a0 + da * sin(0.3 * i);
    }
    return t;
}

/* ------------------------------------------------------------------ journal */

static void test_journal(void **state)
{
    (void)state;
    char root[512];
    snprintf(root, sizeof root, "%s", ef_test_tmpdir("journal"));
    assert_true(ef_trace_valid_rater("alice_2-b"));
    assert_false(ef_trace_valid_rater("a.b"));
    assert_false(ef_trace_valid_rater(""));
    assert_false(ef_trace_valid_rater("../x"));
    assert_int_equal(journal_count(root), 0);
    EfJournalEntry *e = NULL;
    int n = -1;
    EfTrace *t = make_trace(7, 25, -0.5, 0.1, 0.2, 0.3), *u = NULL;
    assert_int_equal(ef_journal_save(root, "S005_001", "bob", t), 0);
    assert_int_equal(ef_journal_save(root, "S005_001", "alice", t), 0);
    assert_int_equal(ef_journal_save(root, "S010_002", "bob", t), 0);
    assert_int_equal(ef_journal_load(root, "S005_001", "bob", &u), 0);
    assert_int_equal(u->n, 7);
    for (int i = 0; i < 7; i++) assert_true(u->e[i] == t->e[i] && u->a[i] == t->a[i] && u->frame[i] == i + 1);
    ef_trace_free(u);
    assert_int_equal(ef_journal_load(root, "S005_001", "carol", &u), EF_ERR_NOTFOUND);
    assert_int_equal(ef_journal_list(root, &e, &n), 0);
    assert_int_equal(n, 3);
    assert_string_equal(e[0].seq, "S005_001");
    assert_string_equal(e[0].rater, "alice");
    assert_string_equal(e[2].seq, "S010_002");
    assert_true(e[0].mtime > 0);
    free(e);
    assert_int_equal(ef_journal_remove(root, "S005_001", "bob"), 0);
    assert_int_equal(ef_journal_remove(root, "S005_001", "bob"), 0); /* absent: fine */
    assert_int_equal(ef_journal_remove(root, "S010_002", "bob"), 0);
    assert_int_equal(journal_count(root), 1);
    EfJournalSession s = {"S005_001", "alice", "trace", 12}, r;
    assert_int_equal(ef_journal_write_session(root, &s), 0);
    assert_int_equal(ef_journal_read_session(root, &r), 0);
    assert_string_equal(r.seq, "S005_001");
    assert_string_equal(r.rater, "alice");
    assert_string_equal(r.mode, "trace");
    assert_int_equal(r.frame, 12);
    /* damaged text: CRLF, unknown keys, no '=', huge frame, over-long value */
    char longv[300];
    memset(longv, 'x', sizeof longv);
    char text[600];
    int k = snprintf(text, sizeof text, "junk\r\nmode=agree\r\nframe=99999999999999\nwho=me\nseq=%.*s\n", 250, longv);
    assert_int_equal(ef_journal_parse_session(text, (size_t)k, &r), 0);
    assert_string_equal(r.mode, "agree");
    assert_int_equal(r.frame, 1000000000);
    assert_int_equal((int)strlen(r.seq), (int)sizeof r.seq - 1);
    assert_string_equal(r.rater, "");
    ef_trace_free(t);
    ef_remove_tree(root);
}

/* ------------------------------------------------------------------ player */

static void test_player(void **state)
{
    (void)state;
    char root[512], frames[1024];
    const char *ids[1] = {"P1"};
    make_corpus("player", root, ids, 1, 40, 0);
    snprintf(frames, sizeof frames, "%s/seq/P1/frames", root);
    char junk[1100];
    snprintf(junk, sizeof junk, "%s/notes.txt", frames); /* non-images are ignored */
    ef_test_write(junk, "x");
    EfPlayer *p = ef_player_new(frames, 8);
    assert_non_null(p);
    assert_int_equal(ef_player_count(p), 40);
    assert_string_equal(ef_player_name(p, 0), "000001.png");
    /* forward then a jump backwards: every frame decodes to its own marker value */
    int order[] = {0, 1, 2, 3, 10, 11, 39, 38, 5, 20};
    for (size_t k = 0; k < sizeof order / sizeof order[0]; k++) {
        int i = order[k];
        ef_player_seek(p, i, i >= 20 ? -1 : 1);
        const EfImage *img = ef_player_acquire_wait(p, i, 5000);
        assert_non_null(img);
        assert_int_equal(img->width, 160);
        assert_int_equal(img->channels, 3);
        assert_int_equal(ef_image_u8(img)[0], (uint8_t)(10 * (i + 1)));
        ef_player_release(p, img);
    }
    /* decoded ahead: after waiting at 0, frames 1..7 arrive without asking for them */
    ef_player_seek(p, 0, 1);
    const EfImage *img0 = ef_player_acquire_wait(p, 0, 5000);
    assert_non_null(img0);
    const EfImage *img7 = ef_player_acquire_wait(p, 7, 5000);
    assert_non_null(img7);
    ef_player_release(p, img7);
    ef_player_release(p, img0);
    long dec = 0, failed = 0;
    double ms = 0;
    ef_player_stats(p, &dec, &ms, &failed);
    assert_true(dec >= 10);
    assert_int_equal(failed, 0);
    ef_player_free(p);
    ef_player_free(NULL);
    /* empty folder */
    char empty[1024];
    snprintf(empty, sizeof empty, "%s/empty", root);
    ef_mkdirs(empty);
    assert_null(ef_player_new(empty, 8));
    assert_int_equal(ef_error_code(), EF_ERR_NOTFOUND);
    ef_remove_tree(root);
}

/* ------------------------------------------------------------------ browser + agree CLI */

/* emofap agree on the two real CARMA raters (the numbers are test_raters' to check: here, what
 * the command prints) */
static void test_agree_carma_cli(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char a[1024], b[1024], err[2048];
    snprintf(a, sizeof a, "%s/traces/carma/2F10_08_AP.csv", data);
    snprintf(b, sizeof b, "%s/traces/carma/2F10_08_JG.csv", data);
    const char *outp = "/tmp/emofap-test-agree-carma.txt";
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s %s --lag none > %s", a, b, outp), 0);
    size_t len = 0;
    char *out = ef_read_file(outp, 1 << 20, &len);
    assert_non_null(out);
    unlink(outp);
    int n = 0;
    double p = 0;
    const char *row = strstr(out, "rating      none");
    assert_non_null(row);
    assert_int_equal(sscanf(row, "rating none %d %lf", &n, &p), 2);
    assert_int_equal(n, 42);
    assert_true(fabs(p - 0.794753) < 1e-3); /* printed with 3 decimals */
    assert_non_null(strstr(out, "rating      applied"));
    assert_non_null(strstr(out, "2F10_08_AP.csv"));
    free(out);
    /* the default: the lag between the two (relative: no face), none and applied on the same
     * 41 seconds */
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s %s > %s", a, b, outp), 0);
    out = ef_read_file(outp, 1 << 20, &len);
    assert_non_null(out);
    unlink(outp);
    assert_non_null(strstr(out, "lag against the other raters (relative)"));
    row = strstr(out, "rating      applied");
    assert_non_null(row);
    assert_int_equal(sscanf(row, "rating applied %d", &n), 1);
    assert_int_equal(n, 41);
    free(out);
}

static void test_browse_and_agree_cli(void **state)
{
    (void)state;
    char root[512], path[1024], err[2048];
    const char *ids[2] = {"S005_001", "S010_002"};
    make_corpus("browse", root, ids, 2, 12, 30);
    /* two raters on S005_001: bob = alice shifted by +0.1 in evaluation */
    EfTrace *ta = make_trace(12, 30, -0.5, 0.08, 0.1, 0.5), *tb = make_trace(12, 30, -0.4, 0.08, 0.1, 0.5);
    snprintf(path, sizeof path, "%s/seq/S005_001/trace.alice.csv", root);
    assert_int_equal(ef_trace_write(path, ta), 0);
    snprintf(path, sizeof path, "%s/seq/S005_001/trace.bob.csv", root);
    assert_int_equal(ef_trace_write(path, tb), 0);
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    EfCorpusSeqStatus st;
    assert_int_equal(ef_corpus_seq_status(c, "S005_001", &st), 0);
    assert_int_equal(st.n_raters, 2);
    assert_string_equal(st.raters[0], "alice");
    assert_string_equal(st.raters[1], "bob");
    assert_int_equal(st.n_frames_on_disk, 12);
    assert_true(fabs(st.fps - 30) < 1e-9);
    const EfCorpusSeq *s0 = ef_corpus_seq(c, ef_corpus_find(c, "S005_001"));
    assert_true(ef_browse_matches(s0, &st, ""));
    assert_true(ef_browse_matches(s0, &st, "HAPPY train"));
    assert_true(ef_browse_matches(s0, &st, "traced bob"));
    assert_false(ef_browse_matches(s0, &st, "untraced"));
    assert_false(ef_browse_matches(s0, &st, "happy test"));
    EfCorpusSeqStatus st2;
    assert_int_equal(ef_corpus_seq_status(c, "S010_002", &st2), 0);
    assert_int_equal(st2.n_raters, 0);
    assert_true(ef_browse_matches(ef_corpus_seq(c, ef_corpus_find(c, "S010_002")), &st2, "untraced"));
    ef_corpus_free(c);

    /* emofap agree CORPUS --seq: evaluation differs by a constant: Pearson 1, CCC < 1;
     * activation identical: all 1. CCC(E) by hand: s_xx = s_yy = s_xy = var, (mx-my)^2 = 0.01:
     * CCC = 2 var / (2 var + 0.01). */
    double var = 0, m = 0;
    for (int i = 0; i < 12; i++) m += ta->e[i] / 12;
    for (int i = 0; i < 12; i++) var += (ta->e[i] - m) * (ta->e[i] - m) / 12;
    double ccc = 2 * var / (2 * var + 0.01);
    const char *outp = "/tmp/emofap-test-agree2.txt";
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s --seq S005_001 > %s", root, outp), 0);
    size_t len = 0;
    char *out = ef_read_file(outp, 1 << 20, &len);
    assert_non_null(out);
    double p, cc, icc, icck, alpha;
    int nrow = 0;
    /* the table rows: axis, lags (none / applied), common frames, r, CCC, ICC(A,1), ICC(A,k), alpha */
    const char *row = strstr(out, "evaluation  none");
    assert_non_null(row);
    assert_int_equal(sscanf(row, "evaluation none %d %lf %lf %lf %lf %lf", &nrow, &p, &cc, &icc, &icck, &alpha), 6);
    assert_int_equal(nrow, 12);
    assert_true(fabs(p - 1) < 1e-3);
    assert_true(fabs(cc - ccc) < 1e-3);
    row = strstr(out, "activation  none");
    assert_non_null(row);
    assert_int_equal(sscanf(row, "activation none %d %lf %lf %lf %lf %lf", &nrow, &p, &cc, &icc, &icck, &alpha), 6);
    assert_true(fabs(p - 1) < 1e-3 && fabs(cc - 1) < 1e-3 && fabs(icc - 1) < 1e-3 && fabs(alpha - 1) < 1e-3);
    /* 12 frames: too short for a lag (auto applies none) */
    assert_non_null(strstr(out, "no lag: the sequence (0.4 s) is shorter than the 20 s"));
    assert_non_null(strstr(out, "alice"));
    assert_non_null(strstr(out, "bob"));
    free(out);
    unlink(outp);
    /* the same with the two files */
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s/seq/S005_001/trace.alice.csv %s/seq/S005_001/trace.bob.csv > /dev/null", root, root), 0);
    /* the corpus: S005_001 analysed, S010_002 (no trace) skipped; -o writes the fused trace */
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s > %s", root, outp), 0);
    out = ef_read_file(outp, 1 << 20, &len);
    assert_non_null(out);
    assert_non_null(strstr(out, "corpus: 1 sequence(s) with 2 or more raters (1 with fewer skipped"));
    free(out);
    unlink(outp);
    snprintf(path, sizeof path, "%s/fused.csv", root);
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s --seq S005_001 --fuse mean --lag none -o %s > /dev/null", root, path), 0);
    EfTrace *fu = NULL;
    assert_int_equal(ef_trace_read(path, &fu), 0);
    assert_int_equal(fu->n, 12);
    assert_true(fabs(fu->e[5] - 0.5 * (ta->e[5] + tb->e[5])) < 1e-9);
    ef_trace_free(fu);
    /* errors: one rater only, missing sequence, bad file, bad options, usage */
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s --seq S010_002", root), 2);
    assert_non_null(strstr(err, "no trace.<rater>.csv"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s --lag 9", root), 2);
    assert_non_null(strstr(err, "expected auto, none, face, raters or seconds"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s --fuse median", root), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s -o x.csv", root), 2);
    assert_non_null(strstr(err, "give --seq ID"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s --seq NOPE", root), 2);
    assert_non_null(strstr(err, "NOPE"));
    snprintf(path, sizeof path, "%s/bad.csv", root);
    ef_test_write(path, "frame,time,evaluation,activation\n1,0,0.5\n");
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s %s/seq/S005_001/trace.bob.csv", path, root), 2);
    assert_non_null(strstr(err, "bad.csv"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree %s", path), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "agree --help > /dev/null"), 0);
    assert_int_equal(ef_test_emofap(err, sizeof err, "gui --help > /dev/null"), 0);
    assert_int_equal(ef_test_emofap(err, sizeof err, "gui %s/nothing-here", root), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "gui %s --seq NOPE", root), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "gui %s --speed 3", root), 2);
    ef_trace_free(ta);
    ef_trace_free(tb);
    ef_remove_tree(root);
}


/* ------------------------------------------------------------------ landmark correction model */

static void make_shape(EfShape *s, double dx, double dy)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s->x[i] = 100 + 3 * i + dx;
        s->y[i] = 50 + (i % 7) * 4 + dy;
    }
}

static void test_lmedit(void **state)
{
    (void)state;
    EfLmEdit *e = ef_lmedit_new(6);
    assert_non_null(e);
    EfShape a, b;
    make_shape(&a, 0, 0);
    make_shape(&b, 30, -12);
    unsigned char fl[EF_SHAPE_N] = {0};
    fl[5] = EF_LM_CORRECTED;
    fl[48] = EF_LM_OCCLUDED;
    assert_int_equal(ef_lmedit_set(e, 1, &a, fl), 0);
    fl[5] = 0;
    assert_int_equal(ef_lmedit_set(e, 5, &b, fl), 0);
    assert_int_equal(ef_lmedit_set(e, 7, &b, fl), EF_ERR_RANGE);
    assert_true(ef_lmedit_corrected(e, 1) && !ef_lmedit_corrected(e, 5));
    /* interpolation: frame f = 1 + k gets a + k/4 (b - a), by hand */
    assert_int_equal(ef_lmedit_interpolate(e, 1, 5), 3);
    for (int f = 2; f <= 4; f++) {
        const EfShape *s = ef_lmedit_shape(e, f);
        double t = (f - 1) / 4.0;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            assert_true(fabs(s->x[i] - (a.x[i] + t * 30)) < 1e-12);
            assert_true(fabs(s->y[i] - (a.y[i] - t * 12)) < 1e-12);
        }
        /* occlusion both ends share is kept, corrections are not */
        assert_int_equal(ef_lmedit_flags(e, f)[48], EF_LM_OCCLUDED);
        assert_int_equal(ef_lmedit_flags(e, f)[5], 0);
    }
    assert_int_equal(ef_lmedit_interpolate(e, 1, 2), EF_ERR_RANGE);
    /* undo / redo of the interpolation, then of a move */
    int g = 0;
    assert_int_equal(ef_lmedit_undo(e, &g), 0);
    assert_int_equal(g, 2);
    assert_false(ef_lmedit_has(e, 3));
    assert_int_equal(ef_lmedit_redo(e, NULL), 0);
    assert_true(ef_lmedit_has(e, 3));
    assert_int_equal(ef_lmedit_checkpoint(e, 1, 1), 0);
    assert_int_equal(ef_lmedit_move(e, 1, 10, 7.5, 8.5), 0);
    assert_true(ef_lmedit_shape(e, 1)->x[10] == 7.5);
    assert_int_equal(ef_lmedit_undo(e, NULL), 0);
    assert_true(ef_lmedit_shape(e, 1)->x[10] == a.x[10]);
    assert_true(ef_lmedit_can_redo(e));
    /* copy previous */
    assert_int_equal(ef_lmedit_copy_prev(e, 6), 0);
    assert_true(ef_lmedit_shape(e, 6)->y[0] == b.y[0]);
    assert_int_equal(ef_lmedit_copy_prev(e, 1), EF_ERR_RANGE);
    assert_int_equal(ef_lmedit_prev_corrected(e, 4), 1);
    assert_int_equal(ef_lmedit_next_corrected(e, 1), 0);
    /* queue: brute force over the definition (still frames: badness = 1 - quality) */
    double q[6] = {0.9, 0.2, 0.7, 0.05, 0.5, 0.6};
    for (int f = 1; f <= 6; f++) ef_lmedit_set_quality(e, f, q[f - 1]);
    for (int f = 1; f <= 6; f++) ef_lmedit_set(e, f, &a, NULL);
    int order[6];
    ef_lmedit_queue(e, order);
    int want[6] = {4, 2, 5, 6, 3, 1};
    for (int k = 0; k < 6; k++) assert_int_equal(order[k], want[k]);
    /* a jump of the whole shape by 0.5 outer-eye distances on frame 3 puts it first */
    EfShape j = a;
    double iod = hypot(a.x[45] - a.x[36], a.y[45] - a.y[36]);
    for (int i = 0; i < EF_SHAPE_N; i++) j.x[i] += 0.5 * iod;
    ef_lmedit_set(e, 3, &j, NULL);
    assert_true(fabs(ef_lmedit_badness(e, 3) - 2.0) < 1e-9);
    ef_lmedit_queue(e, order);
    assert_int_equal(order[0], 3);
    /* refit pins: corrected points, the dragged one, and every point beyond 0.6 eye distances
     * from it (brute force over the definition) */
    unsigned char pin[EF_SHAPE_N], fl0[EF_SHAPE_N] = {0};
    fl0[3] = EF_LM_CORRECTED;
    int np = ef_lmedit_refit_pins(&a, fl0, 48, 0.6, pin), want_np = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        int w = i == 3 || i == 48 || hypot(a.x[i] - a.x[48], a.y[i] - a.y[48]) > 0.6 * iod;
        assert_int_equal(pin[i], w);
        want_np += w;
    }
    assert_int_equal(np, want_np);
    assert_true(np > 2 && np < EF_SHAPE_N);
    assert_int_equal(ef_lmedit_refit_pins(&a, fl0, -1, 0.6, pin), 1);
    /* files: save the edited frames, read them back into a new model (with the .fit) */
    char dir[600], path[1100];
    snprintf(dir, sizeof dir, "%s/lm", ef_test_tmpdir("lmedit"));
    const char *names[6] = {"000001", "000002", "000003", "000004", "000005", "000006"};
    ef_lmedit_flag(e, 2, 17, EF_LM_CORRECTED | EF_LM_OCCLUDED, 0);
    int nw = 0;
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 0, &nw), 0);
    assert_int_equal(nw, 6);
    EfFitInfo fi;
    memset(&fi, 0, sizeof fi);
    fi.quality = 0.125;
    snprintf(path, sizeof path, "%s/000003.fit", dir);
    assert_int_equal(ef_tracker_fit_write(path, &fi), 0);
    EfLmEdit *r = ef_lmedit_new(6);
    int nr = 0;
    assert_int_equal(ef_lmedit_load_dir(r, dir, names, 0, &nr), 0);
    assert_int_equal(nr, 6);
    assert_int_equal(ef_lmedit_n_dirty(r), 0);
    assert_true(fabs(ef_lmedit_shape(r, 3)->x[7] - j.x[7]) < 1e-3); /* .pts has 3 decimals */
    assert_int_equal(ef_lmedit_flags(r, 2)[17], EF_LM_CORRECTED | EF_LM_OCCLUDED);
    assert_int_equal(ef_lmedit_flags(r, 1)[5], EF_LM_CORRECTED);
    /* frame 3's .fit as written above; frame 1 has a corrected point: saved as "corrected" */
    assert_true(ef_lmedit_quality(r, 3) == 0.125 && ef_lmedit_quality(r, 1) == 1 && fabs(ef_lmedit_quality(r, 4) - 0.05) < 1e-6);
    EfFitInfo f1;
    assert_int_equal(ef_lmedit_fit(r, 1, &f1), 1);
    assert_int_equal(f1.status, EF_TRACK_CORRECTED);
    /* the .pts stays a plain 68-point iBUG file */
    EfShape plain;
    snprintf(path, sizeof path, "%s/000002.pts", dir);
    assert_int_equal(ef_pts_read(path, &plain), 0);
    /* sidecar errors name the file and line */
    unsigned char f2[EF_SHAPE_N];
    const char *bad = "emofap-flags 1\ncorrected 3 68\n";
    assert_int_equal(ef_lmflags_parse(bad, strlen(bad), "x.flags", f2), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "x.flags:2"));
    assert_int_equal(ef_lmflags_parse("hello\n", 6, "y.flags", f2), EF_ERR_FORMAT);
    const char *ok = "emofap-flags 1\ncorrected\noccluded 0 67\nfuture 1\n";
    assert_int_equal(ef_lmflags_parse(ok, strlen(ok), "z.flags", f2), 0);
    assert_true(f2[0] == EF_LM_OCCLUDED && f2[67] == EF_LM_OCCLUDED && f2[1] == 0);
    ef_lmedit_free(r);
    ef_lmedit_free(e);
}

/* Every landmark write carries its .fit, undo restores the queue's qualities, undoing every edit
 * leaves nothing unsaved, and the autosave mirrors the unsaved frames (issue 21). */
static void test_lmedit_fit_undo(void **state)
{
    (void)state;
    const char *names[4] = {"000001", "000002", "000003", "000004"};
    char dir[600], autodir[600], path[1100];
    snprintf(dir, sizeof dir, "%s/lm", ef_test_tmpdir("lmfit"));
    snprintf(autodir, sizeof autodir, "%s/auto", ef_test_tmpdir("lmfit"));
    EfLmEdit *e = ef_lmedit_new(4);
    EfShape a;
    make_shape(&a, 0, 0);
    for (int f = 1; f <= 4; f++) {
        ef_lmedit_set(e, f, &a, NULL);
        ef_lmedit_set_quality(e, f, 0.2 * f);
    }
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 1, NULL), 0);
    ef_lmedit_mark_saved(e);
    assert_int_equal(ef_lmedit_n_dirty(e), 0);
    int before[4], order[4];
    ef_lmedit_queue(e, before);
    /* a propagation-like step: frames 2-4 get new shapes and fits in one undo step */
    assert_int_equal(ef_lmedit_checkpoint(e, 2, 4), 0);
    EfFitInfo fi;
    memset(&fi, 0, sizeof fi);
    fi.nme_hat = 0.031;
    fi.cost = 1.5;
    for (int i = 0; i < EF_SHAPE_N; i++) fi.point_conf[i] = 0.5;
    for (int f = 2; f <= 4; f++) {
        EfShape b;
        make_shape(&b, f, 0);
        ef_lmedit_set(e, f, &b, NULL);
        fi.quality = 1 - 0.1 * f;
        ef_lmedit_set_fit(e, f, &fi);
    }
    assert_int_equal(ef_lmedit_n_dirty(e), 3);
    ef_lmedit_queue(e, order);
    assert_true(memcmp(order, before, sizeof order) != 0);
    /* the autosave holds those three frames, each with its .fit */
    assert_int_equal(ef_lmedit_autosave_dir(e, autodir, names, NULL), 0);
    EfFitInfo back;
    snprintf(path, sizeof path, "%s/000003.fit", autodir);
    assert_int_equal(ef_tracker_fit_read(path, &back), 0);
    assert_true(fabs(back.quality - 0.7) < 1e-4 && fabs(back.nme_hat - 0.031) < 1e-4 && back.status == EF_TRACK_FIT);
    snprintf(path, sizeof path, "%s/000001.pts", autodir);
    assert_false(ef_is_file(path));
    /* the corpus save writes the .fit with the .pts (before: .pts and .flags only) */
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 0, NULL), 0);
    snprintf(path, sizeof path, "%s/000004.fit", dir);
    assert_int_equal(ef_tracker_fit_read(path, &back), 0);
    assert_true(fabs(back.quality - 0.6) < 1e-4 && fabs(back.point_conf[7] - 0.5) < 1e-4);
    ef_lmedit_mark_saved(e);
    /* undo: the shapes and their qualities come back, so does the queue; the frames now differ
     * from the saved ones */
    assert_int_equal(ef_lmedit_undo(e, NULL), 0);
    for (int f = 1; f <= 4; f++) assert_true(fabs(ef_lmedit_quality(e, f) - 0.2 * f) < 1e-6);
    ef_lmedit_queue(e, order);
    assert_memory_equal(order, before, sizeof order);
    assert_int_equal(ef_lmedit_n_dirty(e), 3);
    /* redo is the saved state again: nothing unsaved, and the autosave goes */
    assert_int_equal(ef_lmedit_redo(e, NULL), 0);
    assert_int_equal(ef_lmedit_n_dirty(e), 0);
    assert_int_equal(ef_lmedit_autosave_dir(e, autodir, names, NULL), 0);
    assert_false(ef_is_dir(autodir));
    /* a drag then its undo: clean (the panel said "1 frames edited, unsaved" for ever) */
    assert_int_equal(ef_lmedit_checkpoint(e, 1, 1), 0);
    ef_lmedit_move(e, 1, 3, 1, 2);
    ef_lmedit_flag(e, 1, 3, EF_LM_CORRECTED, 0);
    assert_int_equal(ef_lmedit_n_dirty(e), 1);
    ef_lmedit_undo(e, NULL);
    assert_int_equal(ef_lmedit_n_dirty(e), 0);
    /* a corrected frame saves as "corrected" (quality 1); a copied one has no fit: its old .fit goes */
    ef_lmedit_checkpoint(e, 1, 1);
    ef_lmedit_flag(e, 1, 3, EF_LM_CORRECTED, 0);
    assert_int_equal(ef_lmedit_copy_prev(e, 2), 0);
    assert_true(ef_lmedit_quality(e, 2) < 0);
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 0, NULL), 0);
    snprintf(path, sizeof path, "%s/000001.fit", dir);
    assert_int_equal(ef_tracker_fit_read(path, &back), 0);
    assert_true(back.status == EF_TRACK_CORRECTED && back.quality == 1);
    snprintf(path, sizeof path, "%s/000002.fit", dir);
    assert_false(ef_is_file(path));
    snprintf(path, sizeof path, "%s/000002.pts", dir);
    assert_true(ef_is_file(path));
    /* reloading gives what was saved (the queue of the session) */
    EfLmEdit *r = ef_lmedit_new(4);
    assert_int_equal(ef_lmedit_load_dir(r, dir, names, 0, NULL), 0);
    for (int f = 1; f <= 4; f++) assert_true(fabs(ef_lmedit_quality(r, f) - ef_lmedit_quality(e, f)) < 1e-4);
    ef_lmedit_free(r);
    ef_lmedit_free(e);
}

/* The drag's live refit on a synthetic shape model-free path: without a model the point moves
 * alone; with one, a drag back to the start gives the start shape exactly, anchors never move
 * and the result depends on the position only (not the path). */
static void test_lmedit_drag(void **state)
{
    (void)state;
    EfShape a;
    make_shape(&a, 0, 0);
    unsigned char fl[EF_SHAPE_N] = {0};
    EfLmDrag d;
    EfShape out;
    assert_int_equal(ef_lmedit_drag_begin(&d, NULL, &a, fl, 48, 0.6), 0);
    ef_lmedit_drag_shape(&d, 5, 6, &out);
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (i != 48) assert_true(out.x[i] == a.x[i] && out.y[i] == a.y[i]);
    assert_true(out.x[48] == 5 && out.y[48] == 6);
    assert_int_equal(ef_lmedit_drag_begin(&d, NULL, &a, fl, 68, 0.6), EF_ERR_RANGE);
    char model[1200];
    snprintf(model, sizeof model, "%s/sample_data/" EF_DATA_TRACKER_MODEL, EF_SOURCE_DIR);
    EfTracker *t = ef_tracker_load(model);
    assert_non_null(t);
    EfShape s;
    ef_tracker_shape_from_box(t, (const double[4]){100, 80, 200, 200}, &s);
    fl[30] = EF_LM_CORRECTED;
    assert_int_equal(ef_lmedit_drag_begin(&d, t, &s, fl, 8, 0.6), 0);
    assert_true(d.model == t);
    ef_lmedit_drag_shape(&d, s.x[8], s.y[8], &out);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(out.x[i] == s.x[i] && out.y[i] == s.y[i]);
    EfShape far, near;
    ef_lmedit_drag_shape(&d, s.x[8] + 3, s.y[8] + 12, &far);
    ef_lmedit_drag_shape(&d, s.x[8] + 1, s.y[8] + 4, &near);
    ef_lmedit_drag_shape(&d, s.x[8] + 3, s.y[8] + 12, &out); /* another path to the same place */
    assert_memory_equal(&out, &far, sizeof out);
    double iod = ef_shape_interocular_outer(&s), moved = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        const double di = hypot(s.x[i] - s.x[8], s.y[i] - s.y[8]), m = hypot(far.x[i] - s.x[i], far.y[i] - s.y[i]);
        if (di > 0.6 * iod || i == 30) assert_true(m == 0); /* anchors and the corrected point */
        if (i == 7 || i == 9) moved += m / 2;
    }
    assert_true(far.x[8] == s.x[8] + 3 && far.y[8] == s.y[8] + 12);
    assert_true(moved > 1.0); /* the chin's neighbours follow */
    /* unpinning: only that point moves */
    EfShape u = far;
    assert_int_equal(ef_lmedit_refit_point(t, NULL, &u, 8), 0);
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (i != 8) assert_true(u.x[i] == far.x[i] && u.y[i] == far.y[i]);
    assert_true(hypot(u.x[8] - far.x[8], u.y[8] - far.y[8]) > 1);
    ef_tracker_free(t);
}

/* Dragging each of the 68 points of several frames of the shared videos from the tracker's
 * position onto dlib's (the reference), in 1-pixel steps as mouse events come: the points farther
 * than the anchor radius from where the point was grabbed never get worse (their mean error,
 * checked at every step and after the release), the dragged point ends on the reference, no
 * drag makes its neighbourhood worse on average by a pixel, and the neighbourhood gets better
 * over all drags. Before issue 21 the anchors were recomputed around the moving point and every
 * step refitted the previous result with the image: 155 of these 727 drags made the far points
 * worse (up to 5.4 px on average during a drag), 54 moved a neighbour > 5 px the wrong way
 * (bench/measure_refit). */
typedef struct {
    const char *video;
    int frames[6], n;
} DragClip;

static double pt_err(const EfShape *a, const EfShape *b, int i) { return hypot(a->x[i] - b->x[i], a->y[i] - b->y[i]); }

/* Tracks the video from frame 1 and fills shapes[k] at clip->frames[k] (sorted). */
static int track_clip(const char *data, EfTracker *t, const DragClip *c, EfShape *shapes, EfImage **grays)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/video/%s.mp4", data, c->video);
    EfCvVideo *v = ef_cv_video_open(path);
    if (!v) return -1;
    int w = ef_cv_video_width(v), h = ef_cv_video_height(v), k = 0;
    EfImage *rgb = ef_image_new(w, h, 3, EF_PIX_U8);
    EfTrackState st;
    ef_tracker_state_reset(&st);
    for (int f = 1; k < c->n && ef_cv_video_read_rgb(v, ef_image_u8(rgb)) > 0; f++) {
        EfImage *g = ef_image_to_gray(rgb);
        EfShape s;
        EfFitInfo fi;
        int rc = ef_tracker_track(t, g, &st, &s, &fi);
        if (rc == 0 && f == c->frames[k]) {
            shapes[k] = s;
            grays[k++] = g;
        } else {
            ef_image_free(g);
        }
        if (rc) break;
    }
    ef_image_free(rgb);
    ef_cv_video_close(v);
    return k == c->n ? 0 : -1;
}

static void test_lmedit_drag_real(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char model[1200], path[1200];
    snprintf(model, sizeof model, "%s/sample_data/" EF_DATA_TRACKER_MODEL, EF_SOURCE_DIR);
    EfTracker *t = ef_tracker_load(model);
    assert_non_null(t);
    const DragClip clips[] = {{"single_face", {1, 29, 57}, 3}, {"cap12_edit", {1, 268, 527, 528, 535}, 5},
                              {"cap13_edit2", {1, 153, 306, 459, 503, 524}, 6}};
    int n_drags = 0, n_far_drags = 0;
    double near_before = 0, near_after = 0, worst_near = -1e9;
    for (size_t c = 0; c < sizeof clips / sizeof clips[0]; c++) {
        EfShape tracked[6];
        EfImage *grays[6] = {NULL};
        assert_int_equal(track_clip(data, t, &clips[c], tracked, grays), 0);
        for (int k = 0; k < clips[c].n; k++) {
            EfShape ref;
            snprintf(path, sizeof path, "%s/video/%s.dlib68/%06d.pts", data, clips[c].video, clips[c].frames[k]);
            assert_int_equal(ef_pts_read(path, &ref), 0);
            const EfShape *s0 = &tracked[k];
            const double radius = 0.6 * ef_shape_interocular_outer(s0);
            for (int p = 0; p < EF_SHAPE_N; p++) {
                unsigned char fl[EF_SHAPE_N] = {0}, far[EF_SHAPE_N];
                int nfar = 0, nnear = 0;
                double far0 = 0, nb = 0, na = 0;
                for (int i = 0; i < EF_SHAPE_N; i++) {
                    far[i] = hypot(s0->x[i] - s0->x[p], s0->y[i] - s0->y[p]) > radius;
                    nfar += far[i];
                    if (far[i]) far0 += pt_err(s0, &ref, i);
                }
                EfLmDrag d;
                fl[p] = EF_LM_CORRECTED;
                assert_int_equal(ef_lmedit_drag_begin(&d, t, s0, fl, p, 0.6), 0);
                const double len = pt_err(s0, &ref, p);
                const int steps = len > 1 ? (int)ceil(len) : 1;
                EfShape s = *s0;
                for (int j = 1; j <= steps; j++) {
                    ef_lmedit_drag_shape(&d, s0->x[p] + (ref.x[p] - s0->x[p]) * j / steps,
                                         s0->y[p] + (ref.y[p] - s0->y[p]) * j / steps, &s);
                    double fe = 0;
                    for (int i = 0; i < EF_SHAPE_N; i++)
                        if (far[i]) fe += pt_err(&s, &ref, i);
                    assert_true(fe <= far0 + 1e-9 * nfar); /* during the drag */
                }
                assert_true(pt_err(&s, &ref, p) < 1e-9); /* released on the reference */
                for (int i = 0; i < EF_SHAPE_N; i++)
                    if (!far[i] && i != p) {
                        nb += pt_err(s0, &ref, i);
                        na += pt_err(&s, &ref, i);
                        nnear++;
                    }
                if (nnear) {
                    worst_near = fmax(worst_near, (na - nb) / nnear);
                    near_before += nb / nnear;
                    near_after += na / nnear;
                }
                n_far_drags += nfar > 0;
                n_drags++;
            }
            ef_image_free(grays[k]);
        }
    }
    fprintf(stderr, "  %d drags (%d with far points): near points' mean error %.3f -> %.3f px, worst drag %+.3f px\n", n_drags,
            n_far_drags, near_before / n_drags, near_after / n_drags, worst_near);
    assert_true(n_drags == 14 * 68 && n_far_drags > n_drags / 2);
    assert_true(near_after < near_before);
    assert_true(worst_near < 1.0);
    ef_tracker_free(t);
}

/* ------------------------------------------------------------------ GUI sessions */

static char g_last_shots[1024];

static int run_driver(const char *script, const char *corpus, const char *tag)
{
    snprintf(g_last_shots, sizeof g_last_shots, "%s/shots-%s", ef_test_tmpdir("shots"), tag);
    return ef_test_gui_driver(script, corpus, g_last_shots, "");
}

/* The agree mode on a 22 s sequence with a faps.fap whose FAP intensity follows a latent
 * expression and three raters who trace it late by 0.7, 1.9 and 3.3 s (the third noisy): the
 * mode shows each lag (status agree_lag_<rater>, within two frames) and no check fails; then a
 * take held outside the disc fails "stuck at the rim" in the trace mode
 * (tests/gui/agree_session.sh; screenshots gui-agree-lags.png, gui-take-check.png). */
static double agree_latent(double t)
{
    double k = 0;
    for (int i = 0; i < 8; i++) {
        const double c = 1.5 + 2.6 * i + 0.5 * sin(i * 2.1), w = 0.5 + 0.2 * (i % 3), u = (t - c) / w;
        k += (0.4 + 0.15 * (i % 4)) * exp(-0.5 * u * u);
    }
    return k;
}

static void test_gui_agree_session(void **state)
{
    (void)state;
    if (!ef_test_gui_available()) skip();
    char root[512], path[1024];
    const char *ids[1] = {"S1"};
    const int n = 550;
    make_corpus("gui-agree", root, ids, 1, n, 25);
    EfFapSeq *fs = ef_fap_new(n, 25, "S1");
    for (int t = 0; t < n; t++) {
        double v[12] = {0};
        v[0] = 300 * agree_latent(t / 25.0); /* FAP 3, the jaw */
        ef_fap_set12(fs, t, v);
    }
    snprintf(path, sizeof path, "%s/seq/S1/faps.fap", root);
    assert_int_equal(ef_fap_write(path, fs), 0);
    ef_fap_free(fs);
    const double lags[3] = {0.7, 1.9, 3.3};
    uint64_t rs = 9;
    for (int j = 0; j < 3; j++) {
        EfTrace *t = ef_trace_new(n);
        for (int f = 0; f < n; f++) {
            const double k = agree_latent(f / 25.0 - lags[j]), noise = j == 2 ? 0.1 * ef_rng_normal(&rs) : 0.01 * ef_rng_normal(&rs);
            t->frame[f] = f + 1;
            t->time[f] = f / 25.0;
            t->e[f] = fmin(0.9, fmax(-0.9, 0.8 * k + noise));
            t->a[f] = fmin(0.4, fmax(-0.4, 0.4 * k + 0.3 * noise));
        }
        snprintf(path, sizeof path, "%s/seq/S1/trace.r%d.csv", root, j + 1);
        assert_int_equal(ef_trace_write(path, t), 0);
        ef_trace_free(t);
    }
    snprintf(g_last_shots, sizeof g_last_shots, "%s/shots-agree", ef_test_tmpdir("shots"));
    assert_int_equal(ef_test_gui_driver("agree_session.sh", root, g_last_shots, "SEQ=S1"), 0);
    snprintf(path, sizeof path, "%s/gui-agree-lags.txt", ef_test_output_dir());
    size_t len = 0;
    char *txt = ef_read_file(path, 1 << 16, &len);
    assert_non_null(txt);
    for (int j = 0; j < 3; j++) {
        char key[32];
        snprintf(key, sizeof key, "agree_lag_r%d=", j + 1);
        const char *p = strstr(txt, key);
        assert_non_null(p);
        const double v = atof(p + strlen(key));
        if (fabs(v - lags[j]) > 2.0 / 25 + 1e-9) fail_msg("r%d: lag %.3f s in the GUI, true %.3f s", j + 1, v, lags[j]);
    }
    free(txt);
    ef_remove_tree(root);
}

static void test_gui_trace_session(void **state)
{
    (void)state;
    if (!ef_test_gui_available()) skip();
    char root[512], path[1024];
    const char *ids[2] = {"S1", "S2"};
    const int n = 40;
    make_corpus("gui-trace", root, ids, 2, n, 30);
    /* a second rater for the agreement view */
    EfTrace *tb = make_trace(n, 30, -0.7, 0.025, -0.5, 0.3);
    snprintf(path, sizeof path, "%s/seq/S1/trace.bob.csv", root);
    assert_int_equal(ef_trace_write(path, tb), 0);
    ef_trace_free(tb);
    assert_int_equal(run_driver("trace_session.sh", root, "trace"), 0);
    /* one row per frame, following the path (-0.8,-0.6) -> (0.8,0.6) in time. The driver
     * logged, for each mouse move, the frame it had seen and the pixel it sent: the value
     * recorded for frame f must lie between the moves made just before and just after the
     * driver saw frame f (a load-independent bound). */
    int lf[4096];
    int nl = 0;
    for (; nl < 3; nl++) lf[nl] = 1; /* before the loop: the mouse was put at path(1) */
    {
        char logp[1200];
        snprintf(logp, sizeof logp, "%s.status.path", g_last_shots);
        FILE *fp = fopen(logp, "r");
        assert_non_null(fp);
        int f, px, py;
        while (nl < 4096 && fscanf(fp, "%d %d %d", &f, &px, &py) == 3) {
            lf[nl++] = f; /* the driver sent path(f) */
        }
        fclose(fp);
    }
    assert_true(nl >= 6);
    EfTrace *t = NULL;
    snprintf(path, sizeof path, "%s/seq/S1/trace.alice.csv", root);
    assert_int_equal(ef_trace_read(path, &t), 0);
    assert_int_equal(t->n, n);
    int bad = 0;
    for (int i = 0; i < n; i++) {
        assert_int_equal(t->frame[i], i + 1);
        assert_true(fabs(t->time[i] - i / 30.0) < 1e-9);
        /* on the path's line a = 0.75 e (a few pixels of rounding) */
        assert_true(fabs(t->a[i] - 0.75 * t->e[i]) < 0.03);
        assert_true(t->e[i] >= -0.82 && t->e[i] <= 0.82);
        if (i > 0) assert_true(t->e[i] >= t->e[i - 1] - 0.02); /* monotone along the path */
        /* the driver's iteration j is the first that saw frame >= f */
        int f = i + 1, j = 0;
        while (j < nl && lf[j] < f) j++;
        int lo = j - 3 < 0 ? 0 : j - 3, hi = j < nl ? j : nl - 1;
        double want_lo = -0.8 + 1.6 * (lf[lo] - 1) / (n - 1.0), want_hi = -0.8 + 1.6 * (lf[hi] - 1) / (n - 1.0);
        if (f == 1) want_lo = -0.8;
        if (t->e[i] < want_lo - 0.03 || t->e[i] > want_hi + 0.03) bad++;
        if (getenv("EF_TEST_VERBOSE"))
            fprintf(stderr, "frame %d e %.3f in [%.3f, %.3f]\n", f, t->e[i], want_lo, want_hi);
    }
    assert_int_equal(bad, 0);
    assert_true(t->e[0] < -0.7);
    assert_true(t->e[n - 1] > 0.5);
    ef_trace_free(t);
    assert_int_equal(journal_count(root), 0); /* no autosave left after a clean save and quit */
    snprintf(path, sizeof path, "%s/gui-traced.png", ef_test_output_dir());
    EfImage *img = ef_image_read(path, 3);
    assert_non_null(img);
    assert_int_equal(img->width, 1280);
    assert_int_equal(img->height, 800);
    ef_image_free(img);
    ef_remove_tree(root);
}

static void test_gui_crash_restore(void **state)
{
    (void)state;
    if (!ef_test_gui_available()) skip();
    char root[512], path[1024];
    const char *ids[2] = {"S1", "S2"};
    make_corpus("gui-crash", root, ids, 2, 60, 30);
    assert_int_equal(run_driver("crash_restore.sh", root, "crash"), 0);
    /* the work of the killed session (frames 1..>=30 at (0.5, 0.5)) survived, then the
     * second take overwrote the first frames with (-0.5, 0.5) and "save all" wrote it */
    EfTrace *t = NULL;
    snprintf(path, sizeof path, "%s/seq/S2/trace.carol.csv", root);
    assert_int_equal(ef_trace_read(path, &t), 0);
    assert_true(t->n >= 36);
    assert_int_equal(t->frame[0], 1);
    assert_true(fabs(t->e[0] + 0.5) < 0.03 && fabs(t->a[0] - 0.5) < 0.03);
    assert_true(fabs(t->e[29] - 0.5) < 0.03 && fabs(t->a[29] - 0.5) < 0.03);
    /* frames 50..55 re-traced at (-0.5, -0.5) (undone, then redone); 1..k and k+1..>=30
     * contiguous, nothing between the first take's end and 50 */
    int have50 = 0;
    for (int i = 0; i < t->n; i++) {
        if (t->frame[i] >= 50 && t->frame[i] <= 55) {
            assert_true(fabs(t->e[i] + 0.5) < 0.03 && fabs(t->a[i] + 0.5) < 0.03);
            have50++;
        }
        if (i > 0 && t->frame[i] < 50) assert_int_equal(t->frame[i], t->frame[i - 1] + 1);
    }
    assert_int_equal(have50, 6);
    ef_trace_free(t);
    assert_int_equal(journal_count(root), 0);
    ef_remove_tree(root);
}


static int read_pts_file(const char *path, EfShape *s)
{
    return ef_pts_read(path, s);
}

/* The clip of the landmark tests: a fresh corpus root (tag) holding sequence sf, imported from
 * the shared data's video/single_face.mp4 (with --emotion emotion unless NULL) and tracked.
 * Returns the shared data folder, or NULL when the clip is absent (the reason printed). */
static const char *tracked_clip(const char *tag, const char *emotion, char root[512])
{
    char video[1024], cmd[4096];
    const char *data = ef_test_shared_data();
    if (!data) return NULL;
    snprintf(video, sizeof video, "%s/video/single_face.mp4", data);
    if (!ef_is_file(video)) {
        fprintf(stderr, "skipping: %s not found\n", video);
        return NULL;
    }
    snprintf(root, 512, "%s", ef_test_tmpdir(tag));
    ef_remove_tree(root);
    snprintf(cmd, sizeof cmd, "%s import video '%s' '%s' --id sf%s%s >/dev/null 2>&1 && %s track '%s' --seq sf >/dev/null 2>&1",
             EF_EMOFAP_BIN, video, root, emotion ? " --emotion " : "", emotion ? emotion : "", EF_EMOFAP_BIN, root);
    assert_int_equal(system(cmd), 0);
    return data;
}

/* Landmark correction on a real tracked clip (single_face.mp4): the dragged point moves by the
 * dragged amount in image pixels, its contour neighbours follow (pinned refit), far points
 * stay; undo restores; occlusion is saved in the sidecar; the queue starts at the frame with
 * the lowest .fit quality; kill -9 after the autosave loses nothing. */
static void test_gui_landmarks(void **state)
{
    (void)state;
    if (!ef_test_gui_available()) skip();
    char root[512], path[1300];
    const char *data = tracked_clip("gui-lm", "happy", root);
    if (!data) skip();
    /* the queue's first frame: the lowest .fit quality (frame 5 made the worst) */
    EfFitInfo fi;
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000005.fit", root);
    assert_int_equal(ef_tracker_fit_read(path, &fi), 0);
    fi.quality = 0.01;
    assert_int_equal(ef_tracker_fit_write(path, &fi), 0);
    /* frame 3's .fit gets a mark: the propagation's save must replace it */
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000003.fit", root);
    assert_int_equal(ef_tracker_fit_read(path, &fi), 0);
    fi.quality = 0.123;
    assert_int_equal(ef_tracker_fit_write(path, &fi), 0);
    /* frame 6 corrected by hand (point 8 moved 5 px, flagged): propagation must stop before it */
    EfShape orig6, final6;
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000006.pts", root);
    assert_int_equal(ef_pts_read(path, &orig6), 0);
    orig6.x[8] += 5;
    assert_int_equal(ef_pts_write(path, &orig6), 0);
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000006.flags", root);
    ef_test_write(path, "emofap-flags 1\ncorrected 8\noccluded\n");
    EfShape orig1, orig2, orig3, final3, moved, undone, autosaved, final2;
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000003.pts", root);
    assert_int_equal(ef_pts_read(path, &orig3), 0);
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000001.pts", root);
    assert_int_equal(read_pts_file(path, &orig1), 0);
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000002.pts", root);
    assert_int_equal(read_pts_file(path, &orig2), 0);
    setenv("SEQ", "sf", 1);
    setenv("PT", "48", 1);
    setenv("DX", "-24", 1);
    setenv("DY", "16", 1);
    setenv("WORST", "5", 1);
    assert_int_equal(run_driver("landmarks_session.sh", root, "lm"), 0);
    char st[1100];
    snprintf(st, sizeof st, "%s.status", g_last_shots);
    double scale = 0;
    {
        /* lm_view's scale from the status file */
        FILE *fp = fopen(st, "r");
        assert_non_null(fp);
        char line[256];
        while (fgets(line, sizeof line, fp))
            if (!strncmp(line, "lm_view=", 8)) {
                double ox, oy;
                assert_int_equal(sscanf(line + 8, "%lf %lf %lf", &ox, &oy, &scale), 3);
            }
        fclose(fp);
    }
    assert_true(scale > 0.5);
    snprintf(path, sizeof path, "%s.moved.pts", st);
    assert_int_equal(read_pts_file(path, &moved), 0);
    double ddx = moved.x[48] - orig1.x[48], ddy = moved.y[48] - orig1.y[48];
    fprintf(stderr, "dragged point 48 by (%.2f, %.2f) px, expected (%.2f, %.2f)\n", ddx, ddy, -24 / scale, 16 / scale);
    assert_true(fabs(ddx - (-24 / scale)) < 0.6 && fabs(ddy - 16 / scale) < 0.6);
    double d48 = hypot(ddx, ddy), d_near = 0, d_far = 0;
    const int near[3] = {49, 59, 60}, far[4] = {17, 26, 0, 16};
    for (int k = 0; k < 3; k++) d_near += hypot(moved.x[near[k]] - orig1.x[near[k]], moved.y[near[k]] - orig1.y[near[k]]) / 3;
    for (int k = 0; k < 4; k++) {
        double d = hypot(moved.x[far[k]] - orig1.x[far[k]], moved.y[far[k]] - orig1.y[far[k]]);
        if (d > d_far) d_far = d;
    }
    fprintf(stderr, "neighbours moved %.2f px on average, far points at most %.2f px\n", d_near, d_far);
    /* (the neighbours' share depends on the tracked start shape: 0.15 of the drag before the jaw
     * sub-model's and the uncrossed lips' follow-up, 0.145 after; the far points stay at 0) */
    assert_true(d_near > 0.12 * d48);
    assert_true(d_far < 0.5 * d_near);
    snprintf(path, sizeof path, "%s.undone.pts", st);
    assert_int_equal(read_pts_file(path, &undone), 0);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fabs(undone.x[i] - orig1.x[i]) < 2e-3 && fabs(undone.y[i] - orig1.y[i]) < 2e-3);
    /* occlusion of point 30 in frame 1's sidecar; the dragged (then undone) point not pinned */
    unsigned char fl[EF_SHAPE_N];
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000001.flags", root);
    size_t len = 0;
    char *text = ef_read_file(path, 1 << 16, &len);
    assert_non_null(text);
    assert_int_equal(ef_lmflags_parse(text, len, path, fl), 0);
    free(text);
    assert_int_equal(fl[30], EF_LM_OCCLUDED);
    assert_int_equal(fl[48], 0);
    /* frame 2: the autosaved drag survived kill -9 and was saved after the restart */
    snprintf(path, sizeof path, "%s.autosaved.pts", st);
    assert_int_equal(read_pts_file(path, &autosaved), 0);
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000002.pts", root);
    assert_int_equal(read_pts_file(path, &final2), 0);
    assert_true(fabs(final2.x[48] - autosaved.x[48]) < 2e-3 && fabs(final2.y[48] - autosaved.y[48]) < 2e-3);
    assert_true(fabs(final2.x[48] - orig2.x[48] - (-24 / scale)) < 0.6);
    /* propagation re-tracked frames 3-5 from the corrected frame 2 and left frame 6 alone */
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000006.pts", root);
    assert_int_equal(ef_pts_read(path, &final6), 0);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fabs(final6.x[i] - orig6.x[i]) < 2e-3 && fabs(final6.y[i] - orig6.y[i]) < 2e-3);
    snprintf(path, sizeof path, "%s/seq/sf/landmarks/000003.pts", root);
    assert_int_equal(ef_pts_read(path, &final3), 0);
    double d3 = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) d3 += hypot(final3.x[i] - orig3.x[i], final3.y[i] - orig3.y[i]);
    fprintf(stderr, "propagation moved frame 3's points by %.2f px on average\n", d3 / EF_SHAPE_N);
    assert_true(d3 > 0);
    /* each written frame has its .fit: the propagated fits (frames 4-5), "corrected" for the
     * hand-corrected frames 2 and 3 (the last drag: undo and redo of the propagation went back
     * to frame 3; before, the tracker's old .fit stayed beside the new .pts) */
    for (int f = 4; f <= 5; f++) {
        snprintf(path, sizeof path, "%s/seq/sf/landmarks/%06d.fit", root, f);
        assert_int_equal(ef_tracker_fit_read(path, &fi), 0);
        fprintf(stderr, "frame %d: .fit status %d quality %.3f\n", f, fi.status, fi.quality);
        assert_true(fi.status == EF_TRACK_FIT && fi.quality > 0.3 && fabs(fi.quality - 0.123) > 1e-3 && fi.quality != 0.01);
    }
    for (int f = 2; f <= 3; f++) {
        snprintf(path, sizeof path, "%s/seq/sf/landmarks/%06d.fit", root, f);
        assert_int_equal(ef_tracker_fit_read(path, &fi), 0);
        assert_true(fi.status == EF_TRACK_CORRECTED && fi.quality == 1);
    }
    /* "save all and quit" saved the last drag (a session without a trace) */
    EfShape before_all, saved_all;
    snprintf(path, sizeof path, "%s.before-all.pts", st);
    assert_int_equal(read_pts_file(path, &before_all), 0);
    snprintf(path, sizeof path, "%s.saved-all.pts", st);
    assert_int_equal(read_pts_file(path, &saved_all), 0);
    assert_true(fabs(saved_all.x[48] - before_all.x[48] - (-24 / scale)) < 0.6);
    /* the FAPs were recomputed after the save */
    snprintf(path, sizeof path, "%s/seq/sf/faps.fap", root);
    assert_true(ef_is_file(path));
    snprintf(path, sizeof path, "%s/.emofap/landmarks/sf", root);
    assert_false(ef_is_dir(path)); /* no autosave left after the save */
    ef_remove_tree(root);
}

/* Adapt + re-track (A) in the landmarks mode: dlib's points of 5 frames as the corrections; the
 * other 67 frames are re-tracked with the adapted models (lower error vs dlib than the generic
 * track), the corrected frames are left as they were, and the GUI's result is the one
 * `emofap track --adapt` writes for the same corpus (one library workflow: tracker/sequence.h). */
static void test_gui_landmarks_adapt(void **state)
{
    (void)state;
    if (!ef_test_gui_available()) skip();
    char root[512], path[1300];
    const char *data = tracked_clip("gui-lm-adapt", NULL, root);
    if (!data) skip();
    enum { NF = 72 };
    static EfShape ref[NF], before[NF];
    unsigned char corr[NF] = {0}, fl[EF_SHAPE_N];
    memset(fl, EF_LM_CORRECTED, sizeof fl);
    for (int k = 0; k < 5; k++) corr[(2 * k + 1) * NF / 10] = 1;
    for (int f = 0; f < NF; f++) {
        snprintf(path, sizeof path, "%s/video/single_face.dlib68/%06d.pts", data, f + 1);
        assert_int_equal(ef_pts_read(path, &ref[f]), 0);
        snprintf(path, sizeof path, "%s/seq/sf/landmarks/%06d.pts", root, f + 1);
        if (corr[f]) assert_int_equal(ef_pts_write(path, &ref[f]), 0);
        assert_int_equal(ef_pts_read(path, &before[f]), 0);
        snprintf(path, sizeof path, "%s/seq/sf/landmarks/%06d.flags", root, f + 1);
        if (corr[f]) assert_int_equal(ef_lmflags_write(path, fl), 0);
    }
    char cli_root[600], cmd[2400];
    snprintf(cli_root, sizeof cli_root, "%s-cli", root);
    ef_remove_tree(cli_root);
    snprintf(cmd, sizeof cmd, "cp -r '%s' '%s'", root, cli_root);
    assert_int_equal(system(cmd), 0);
    assert_int_equal(ef_test_emofap(NULL, 0, "track %s --seq sf --adapt", cli_root), 0);
    setenv("SEQ", "sf", 1);
    setenv("NOTHER", "67", 1);
    assert_int_equal(run_driver("adapt_session.sh", root, "lm-adapt"), 0);
    double e0 = 0, e1 = 0;
    for (int f = 0; f < NF; f++) {
        EfShape s;
        snprintf(path, sizeof path, "%s/seq/sf/landmarks/%06d.pts", root, f + 1);
        assert_int_equal(ef_pts_read(path, &s), 0);
        if (corr[f]) {
            for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fabs(s.x[i] - before[f].x[i]) < 2e-3 && fabs(s.y[i] - before[f].y[i]) < 2e-3);
            continue;
        }
        e0 += ef_shape_nme(&before[f], &ref[f]) / (NF - 5);
        e1 += ef_shape_nme(&s, &ref[f]) / (NF - 5);
        EfShape c; /* the same frame by the CLI (the GUI saves 3 decimals) */
        snprintf(path, sizeof path, "%s/seq/sf/landmarks/%06d.pts", cli_root, f + 1);
        assert_int_equal(ef_pts_read(path, &c), 0);
        for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fabs(s.x[i] - c.x[i]) < 2e-3 && fabs(s.y[i] - c.y[i]) < 2e-3);
    }
    fprintf(stderr, "GUI adapt + re-track: NME of the 67 other frames %.4f -> %.4f (the CLI's result)\n", e0, e1);
    assert_true(e1 < e0);
    ef_remove_tree(root);
    ef_remove_tree(cli_root);
}

/* ------------------------------------------------------------------ the GUI's sequence lock */
#ifdef EF_HAVE_GUI
#include <sys/wait.h>

#include "annotator/shell_internal.h"
#include "core/lock.h"

/* The annotator's session (annotator/session.c, GL-free) takes the per-sequence lock that track
 * and fapgen take, headless: while the shell has S1 open, `track`/`fapgen` on S1 exit 2
 * "locked" and S2 is free; after close_seq they are not refused; and a sequence another
 * process holds is not opened (the message names the holder). */
static void test_shell_sequence_lock(void **state)
{
    (void)state;
    char root[512], err[8192], seqdir[1024];
    const char *ids[2] = {"S1", "S2"};
    make_corpus("shell-lock", root, ids, 2, 4, 25);
    EfShell *sh = calloc(1, sizeof *sh);
    assert_non_null(sh);
    snprintf(sh->rater, sizeof sh->rater, "alice");
    sh->seq_idx = sh->sel = -1;
    assert_int_equal(ef_shell_open_corpus(sh, root), 0);
    assert_int_equal(ef_shell_open_seq(sh, 0), 0);
    assert_non_null(sh->player);
    assert_string_equal(sh->seq_id, "S1");
    assert_non_null(sh->seq_lock);
    /* the CLI on the open sequence: refused at once, exit 2, the holder named */
    assert_int_equal(ef_test_emofap(err, sizeof err, "track %s --seq S1 >/dev/null", root), 2);
    if (!strstr(err, "locked by another emofap run")) fail_msg("track: %s", err);
    char want[64];
    snprintf(want, sizeof want, "pid %ld", (long)getpid());
    assert_non_null(strstr(err, want));
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --seq S1 >/dev/null", root), 2);
    if (!strstr(err, "locked by another emofap run")) fail_msg("fapgen: %s", err);
    /* the other sequence is not locked (fapgen fails there for want of landmarks, not a lock) */
    ef_test_emofap(err, sizeof err, "fapgen %s --seq S2 >/dev/null", root);
    assert_null(strstr(err, "locked"));
    /* closed: the lock is released */
    ef_shell_close_seq(sh);
    assert_null(sh->seq_lock);
    ef_test_emofap(err, sizeof err, "fapgen %s --seq S1 >/dev/null", root);
    assert_null(strstr(err, "locked"));
    /* another process holds S1 (as a running track would): the GUI does not open it */
    snprintf(seqdir, sizeof seqdir, "%s/seq/S1", root);
    int go[2], ready[2];
    assert_int_equal(pipe(go), 0);
    assert_int_equal(pipe(ready), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        close(go[1]);
        close(ready[0]);
        EfLock *l = ef_lock_dir(seqdir);
        char c = l ? 'y' : 'n', x;
        if (write(ready[1], &c, 1) != 1) _exit(3);
        if (read(go[0], &x, 1) < 0) _exit(4); /* until the parent closes the pipe */
        ef_lock_release(l);
        _exit(0);
    }
    close(go[0]);
    close(ready[1]);
    char c = 0;
    assert_int_equal(read(ready[0], &c, 1), 1);
    assert_int_equal(c, 'y');
    assert_int_equal(ef_shell_open_seq(sh, 0), EF_ERR_BUSY);
    assert_null(sh->player);
    assert_null(sh->seq_lock);
    snprintf(want, sizeof want, "pid %ld", (long)pid);
    if (!strstr(sh->message, "locked by another emofap run") || !strstr(sh->message, want)) fail_msg("%s", sh->message);
    /* S2 opens meanwhile */
    assert_int_equal(ef_shell_open_seq(sh, 1), 0);
    ef_shell_close_seq(sh);
    close(go[1]);
    int st = 0;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    close(ready[0]);
    /* released by the other process: S1 opens */
    assert_int_equal(ef_shell_open_seq(sh, 0), 0);
    ef_shell_close_seq(sh);
    ef_corpus_free(sh->corpus);
    free(sh->status);
    free(sh->restore);
    free(sh);
    ef_remove_tree(root);
}
#endif

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tracerec),
        cmocka_unit_test(test_disc),
        cmocka_unit_test(test_journal),
        cmocka_unit_test(test_player),
        cmocka_unit_test(test_agree_carma_cli),
        cmocka_unit_test(test_browse_and_agree_cli),
        cmocka_unit_test(test_lmedit),
        cmocka_unit_test(test_lmedit_fit_undo),
        cmocka_unit_test(test_lmedit_drag),
        cmocka_unit_test(test_lmedit_drag_real),
        cmocka_unit_test(test_gui_trace_session),
        cmocka_unit_test(test_gui_agree_session),
        cmocka_unit_test(test_gui_crash_restore),
        cmocka_unit_test(test_gui_landmarks),
        cmocka_unit_test(test_gui_landmarks_adapt),
#ifdef EF_HAVE_GUI
        cmocka_unit_test(test_shell_sequence_lock),
#endif
    };
    /* e.g. EF_TEST_FILTER=test_gui_landmarks runs only it; EF_TEST_SKIP=a,b skips the tests
     * named (ctest runs the landmarks and the agree sessions as tests of their own,
     * test_annotator_landmarks and test_annotator_agree) */
    if (getenv("EF_TEST_FILTER")) cmocka_set_test_filter(getenv("EF_TEST_FILTER"));
    struct CMUnitTest run[sizeof tests / sizeof tests[0]];
    size_t n = 0;
    const char *skip = getenv("EF_TEST_SKIP");
    for (size_t i = 0; i < sizeof tests / sizeof tests[0]; i++) {
        const size_t len = strlen(tests[i].name);
        const char *p = skip;
        int skipped = 0;
        while (p && *p && !skipped) { /* a comma-separated list of whole names */
            const char *e = strchr(p, ',');
            const size_t l = e ? (size_t)(e - p) : strlen(p);
            skipped = l == len && !strncmp(p, tests[i].name, len);
            p = e ? e + 1 : NULL;
        }
        if (!skipped) run[n++] = tests[i];
    }
    return _cmocka_run_group_tests("test_annotator", run, n, NULL, NULL);
}
