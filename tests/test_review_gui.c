/* Scripted GUI sessions of the review mode under Xvfb (tests/gui/review_session.sh): the review,
 * the live video, the judge's verdict per pane. The corpus is made by the CLI in the group
 * setup (tests/review_util.h), as for test_review.c. */
#include "tests/review_util.h"

/* ------------------------------------------------------------------ GUI session */

#ifdef EF_HAVE_GUI
/* the first line of a file, without its line end ("" when absent) */
static void read_line(const char *path, char *buf, size_t n)
{
    buf[0] = '\0';
    FILE *fp = fopen(path, "r");
    if (!fp) return;
    if (!fgets(buf, (int)n, fp)) buf[0] = '\0';
    buf[strcspn(buf, "\n")] = '\0';
    fclose(fp);
}

static int read_floats(const char *path, double *v, int n)
{
    FILE *fp = fopen(path, "r");
    if (!fp) return -1;
    int k = 0;
    while (k < n && fscanf(fp, "%lf", &v[k]) == 1) k++;
    fclose(fp);
    return k;
}

/* differing pixels of two screenshots inside the rectangle (x, y, w, h) */
static long differing(const EfImage *a, const EfImage *b, const double *rect)
{
    long n = 0;
    for (int y = (int)rect[1] + 1; y < (int)(rect[1] + rect[3]) - 1; y++)
        for (int x = (int)rect[0] + 1; x < (int)(rect[0] + rect[2]) - 1; x++) {
            const uint8_t *p = ef_image_u8(a) + ((size_t)y * a->width + x) * 3, *q = ef_image_u8(b) + ((size_t)y * b->width + x) * 3;
            if (abs(p[0] - q[0]) + abs(p[1] - q[1]) + abs(p[2] - q[2]) > 12) n++;
        }
    return n;
}
#endif

EF_TEST(test_gui_review)
{
    if (!g_ok) skip();
    if (!ef_test_gui_available()) skip();
#ifdef EF_HAVE_GUI
    const char *out = ef_test_output_dir();
    char shots[1024], env[1200], path[1400];
    snprintf(shots, sizeof shots, "%s/shots-review", g_root);
    snprintf(env, sizeof env, "SEQ=sf RATER=demo MODELS='%s'", g_models);
    assert_int_equal(ef_test_gui_driver("review_session.sh", g_corpus, shots, env), 0);
    /* both panes shown; the left pane's aspect equals the video's */
    double left[4], img[2], syn[4], frames;
    snprintf(path, sizeof path, "%s/review-left.txt", out);
    assert_int_equal(read_floats(path, left, 4), 4);
    snprintf(path, sizeof path, "%s/review-img.txt", out);
    assert_int_equal(read_floats(path, img, 2), 2);
    fprintf(stderr, "left pane %.1f x %.1f (aspect %.4f), video %g x %g (aspect %.4f)\n", left[2], left[3], left[2] / left[3], img[0],
            img[1], img[0] / img[1]);
    assert_true(left[2] > 100 && left[3] > 100);
    assert_true(fabs(left[2] / left[3] - img[0] / img[1]) < 0.01);
    snprintf(path, sizeof path, "%s/gui-review.png", out);
    EfImage *s0 = ef_image_read(path, 3);
    assert_non_null(s0);
    /* the left pane shows the video (not the background), the right pane the synthesized face */
    const uint8_t *px = ef_image_u8(s0) + ((size_t)(left[1] + left[3] / 2) * s0->width + (size_t)(left[0] + left[2] / 2)) * 3;
    assert_true(px[0] + px[1] + px[2] > 60);
    ef_image_free(s0);
    /* live: two cursor positions give different synthesized faces */
    snprintf(path, sizeof path, "%s/review-syn.txt", out);
    assert_int_equal(read_floats(path, syn, 4), 4);
    snprintf(path, sizeof path, "%s/gui-live-a.png", out);
    EfImage *la = ef_image_read(path, 3);
    snprintf(path, sizeof path, "%s/gui-live-b.png", out);
    EfImage *lb = ef_image_read(path, 3);
    assert_non_null(la);
    assert_non_null(lb);
    long nd = differing(la, lb, syn);
    fprintf(stderr, "live face: %ld pixels of the synthesized pane differ between the two cursor positions\n", nd);
    assert_true(nd > 200);
    ef_image_free(la);
    ef_image_free(lb);
    /* a model change with the live face on (M: auto -> the first model) at the same cursor: the
     * face changes, within one displayed frame of the key, and the title names the model */
    char before[200] = "", after[200] = "", hb[32] = "", ha[32] = "";
    double sw[2];
    snprintf(path, sizeof path, "%s/review-live-switch.txt", out);
    assert_int_equal(read_floats(path, sw, 2), 2);
    snprintf(path, sizeof path, "%s/review-live-title-before.txt", out);
    read_line(path, before, sizeof before);
    snprintf(path, sizeof path, "%s/review-live-title-after.txt", out);
    read_line(path, after, sizeof after);
    snprintf(path, sizeof path, "%s/review-live-hash-before.txt", out);
    read_line(path, hb, sizeof hb);
    snprintf(path, sizeof path, "%s/review-live-hash-after.txt", out);
    read_line(path, ha, sizeof ha);
    snprintf(path, sizeof path, "%s/gui-live-c.png", out);
    la = ef_image_read(path, 3);
    snprintf(path, sizeof path, "%s/gui-live-d.png", out);
    lb = ef_image_read(path, 3);
    assert_non_null(la);
    assert_non_null(lb);
    nd = differing(la, lb, syn);
    fprintf(stderr, "live model change: '%s' -> '%s', the face uploaded %g displayed frame(s) after the change, %ld pixels "
                    "of the pane differ\n", before, after, sw[1] - sw[0], nd);
    assert_true(sw[1] - sw[0] <= 1);
    assert_string_not_equal(hb, ha);
    assert_true(nd > 200);
    assert_non_null(strstr(before, "Live: auto -> happy"));
    EfModelSet *gms = ef_modelset_read(g_models);
    char want[160];
    snprintf(want, sizeof want, "Live: %s (online)", gms->names[0]);
    assert_string_equal(after, want);
    ef_modelset_free(gms);
    ef_image_free(la);
    ef_image_free(lb);
    /* the recorded trace: one row per displayed frame while recording, 1/60 s apart (fixed dt) */
    snprintf(path, sizeof path, "%s/review-live-frames.txt", out);
    assert_int_equal(read_floats(path, &frames, 1), 1);
    snprintf(path, sizeof path, "%s/trace.demo-live.csv", g_seq);
    EfTrace *t = NULL;
    assert_int_equal(ef_trace_read(path, &t), 0);
    fprintf(stderr, "live trace: %d rows, %g displayed frames\n", t->n, frames);
    assert_int_equal(t->n, (int)frames);
    assert_true(t->n >= 10);
    for (int i = 0; i < t->n; i++) {
        assert_int_equal(t->frame[i], i + 1);
        assert_true(fabs(t->time[i] - i / 60.0) < 1e-6);
        assert_true(hypot(t->e[i], t->a[i]) <= 1 + 1e-9);
    }
    assert_true(t->e[t->n - 1] > t->e[0] + 0.5); /* the scripted path goes left to right */
    ef_trace_free(t);
    snprintf(path, sizeof path, "%s/live.demo-live.fap", g_seq);
    assert_true(ef_is_file(path)); /* checked against its video by test_gui_live_video */
    /* export: a playable mp4 with every frame */
    char msg[600] = "", mp4[4200] = "";
    snprintf(path, sizeof path, "%s/review-export-msg.txt", out);
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    if (!fgets(msg, sizeof msg, fp)) msg[0] = '\0';
    fclose(fp);
    assert_true(msg[0] == '\0' || msg[0] == '\n');
    snprintf(path, sizeof path, "%s/review-export-path.txt", out);
    fp = fopen(path, "r");
    assert_non_null(fp);
    assert_non_null(fgets(mp4, sizeof mp4, fp));
    fclose(fp);
    mp4[strcspn(mp4, "\n")] = '\0';
    int vw = 0, vh = 0; /* count_video_frames leaves them unset on failure */
    int nf = count_video_frames(mp4, &vw, &vh);
    fprintf(stderr, "export: %s: %d frames %dx%d\n", mp4, nf, vw, vh);
    assert_int_equal(nf, g_T);
    assert_int_equal(vh, (int)img[1] + (int)img[1] % 2);
#endif
}

/* The GUI session's live recording (test_gui_review ran the driver): its video has one frame
 * per row of the recorded trace, each showing that row's FAPs; frames differ where the face
 * moved. */
EF_TEST(test_gui_live_video)
{
    if (!g_ok) skip();
#ifndef EF_HAVE_GUI
    skip();
#else
    const char *out = ef_test_output_dir();
    char path[1400], msg[600] = "", mp4[4200] = "";
    snprintf(path, sizeof path, "%s/review-live-export-path.txt", out);
    FILE *fp = fopen(path, "r");
    if (!fp) {
        fprintf(stderr, "skipping: the GUI session did not run (%s)\n", path);
        skip();
    }
    assert_non_null(fgets(mp4, sizeof mp4, fp));
    fclose(fp);
    mp4[strcspn(mp4, "\n")] = '\0';
    snprintf(path, sizeof path, "%s/review-live-export-msg.txt", out);
    fp = fopen(path, "r");
    assert_non_null(fp);
    if (!fgets(msg, sizeof msg, fp)) msg[0] = '\0';
    fclose(fp);
    assert_true(msg[0] == '\0' || msg[0] == '\n');
    char want[1400];
    snprintf(want, sizeof want, "%s/live.demo-live.mp4", g_seq);
    assert_string_equal(mp4, want);
    EfTrace *t = NULL;
    snprintf(path, sizeof path, "%s/trace.demo-live.csv", g_seq);
    assert_int_equal(ef_trace_read(path, &t), 0);
    int changes, stills;
    snprintf(path, sizeof path, "%s/live.demo-live.fap", g_seq);
    assert_int_equal(check_live_video(mp4, path, &changes, &stills), t->n);
    fprintf(stderr, "GUI live video: %d frames = %d recorded rows\n", t->n, t->n);
    ef_trace_free(t);
    remove(path);
    snprintf(path, sizeof path, "%s/trace.demo-live.csv", g_seq);
    remove(path);
#endif
}

/* The review mode shows the judge's verdict of the displayed frame on every pane: the
 * original frame (with its landmarks), the synthesized and the extracted face; each equals the
 * judge run here on the same images (the original's file; the review's renders of that frame,
 * ef_review_render_frame, cut by the points of its FAPs); the live pane gets one too. */
EF_TEST(test_gui_review_judge)
{
    if (!g_ok) skip();
    if (!ef_test_gui_available()) skip();
#ifdef EF_HAVE_GUI
    const int frame = 50;
    const char *out = ef_test_output_dir();
    char shots[1024], env[1200], path[1400];
    snprintf(shots, sizeof shots, "%s/shots-review-judge", g_root);
    snprintf(env, sizeof env, "SEQ=sf RATER=demo FRAME=%d MODELS='%s'", frame, g_models);
    assert_int_equal(ef_test_gui_driver("review_judge.sh", g_corpus, shots, env), 0);
    snprintf(path, sizeof path, "%s/review-judge.txt", out);
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    char pane[4][16], label[4][32];
    double p[4];
    long tag[4];
    for (int i = 0; i < 4; i++) assert_int_equal(fscanf(fp, "%15s %31s %lf %ld", pane[i], label[i], &p[i], &tag[i]), 4);
    fclose(fp);
    /* the same, computed here */
    EfJudge *j = ef_judge_load(NULL);
    assert_non_null(j);
    float want[3][EF_JUDGE_NCLASS];
    judge_seq_frame(j, frame, want[0]);
    char map_path[900];
    snprintf(map_path, sizeof map_path, "%s/sample_data/models/default.fapmap", EF_SOURCE_DIR);
    EfReview *r = ef_review_new(g_seq, g_models, map_path, g_fps, g_T);
    assert_non_null(r);
    assert_int_equal(ef_review_request(r, EF_REVIEW_AUTO, EF_SYNTH_POSTERIOR, "demo"), 1);
    assert_int_equal(ef_review_wait(r, 30000), 0);
    EfImage *im = ef_image_clone(ef_review_neutral(r));
    for (int s = 0; s < 2; s++) {
        const double *src = s ? ef_review_extracted(r) : ef_review_estimated(r);
        assert_non_null(src);
        EfShape sh;
        assert_int_equal(ef_review_render_frame(r, s, frame, im), 0);
        assert_int_equal(ef_review_fap_shape(r, src + (size_t)(frame - 1) * EF_REVIEW_NFAP, &sh), 0);
        assert_int_equal(ef_judge_face(j, im, &sh, NULL, want[1 + s]), 0);
    }
    for (int i = 0; i < 3; i++) {
        const int top = ef_judge_top(want[i]);
        fprintf(stderr, "review judge, %s pane of frame %ld: %s %.4f (here: %s %.4f)\n", pane[i], tag[i], label[i], p[i],
                ef_judge_class_name(top), want[i][top]);
        assert_int_equal(tag[i], frame);
        assert_string_equal(label[i], ef_judge_class_name(top));
        assert_true(fabs(p[i] - want[i][top]) < 2e-4);
    }
    assert_string_equal(pane[3], "live");
    assert_true(ef_judge_class_of(label[3]) >= 0 && p[3] > 0 && tag[3] >= 1);
    ef_image_free(im);
    ef_review_free(r);
    ef_judge_free(j);
#endif
}

/* Marking the neutral reopens the review: with a recorded live path not yet saved it is refused
 * and the path kept (the session checks it, then saves the path and quits; exit 0). Runs last:
 * it saves a trace into the shared corpus. */
EF_TEST(test_gui_review_neutral_keeps_live_path)
{
    if (!g_ok) skip();
    if (!ef_test_gui_available()) skip();
#ifdef EF_HAVE_GUI
    char shots[1024], env[1200];
    snprintf(shots, sizeof shots, "%s/shots-review-neutral-unsaved", g_root);
    snprintf(env, sizeof env, "SEQ=sf MODELS='%s'", g_models);
    assert_int_equal(ef_test_gui_driver("review_neutral_unsaved.sh", g_corpus, shots, env), 0);
#endif
}

EF_TEST_GROUP_MAIN(setup, teardown, test_gui_review_judge, test_gui_review, test_gui_live_video,
                   test_gui_review_neutral_keeps_live_path)
