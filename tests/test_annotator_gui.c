/* Scripted GUI sessions of the annotator under Xvfb driven by xdotool (tests/gui/ scripts):
 * agree, trace, crash restore, landmarks and adapt; and gui --bench's peer. */
#include "tests/annotator_util.h"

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

EF_TEST(test_gui_agree_session)
{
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

EF_TEST(test_gui_trace_session)
{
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

EF_TEST(test_gui_crash_restore)
{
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

/* gui --bench N (annotator/app.c): N frames measured, the part of their wall time spent in
 * ef_gui_end_frame (at most the whole frame's), and the peer, an empty ImGui frame after each,
 * with the ratio of the two wall p95s as printed; the benchmark leaves no autosave journal. */
EF_TEST(test_gui_bench_peer)
{
    if (!ef_test_gui_available()) skip();
    char root[512], cmd[4096], line[512];
    const char *ids[1] = {"B1"};
    make_corpus("gui-bench", root, ids, 1, 20, 30);
    /* Under ASan this run checks sanitizer errors but not leaks: the GUI's leak checks are the
     * session scripts' (tests/gui/lib.sh lsan_artefact_only tells llvmpipe's fast-unwind artefact,
     * an unsymbolized calloc stack, from a leak), and this test only reads the printed figures. */
    snprintf(cmd, sizeof cmd,
             "ASAN_OPTIONS=\"${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0\" timeout 300 xvfb-run -a -s '-screen 0 1280x800x24' "
             "'%s' gui '%s' --seq B1 --rater bench --bench 30 2>/dev/null",
             EF_EMOFAP_BIN, root);
    FILE *fp = popen(cmd, "r");
    assert_non_null(fp);
    int frames = 0, got_end = 0, got_peer = 0;
    double mean = -1, p95 = -1, end_mean = -1, end_p95 = -1, e_mean = -1, e_med = -1, e_p95 = -1, e_cpu = -1, ratio = -1;
    while (fgets(line, sizeof line, fp)) {
        fputs(line, stderr);
        double med, mx, fps;
        if (sscanf(line, "frames %d  mean %lf ms  median %lf ms  p95 %lf ms  max %lf ms  => %lf fps", &frames, &mean, &med,
                   &p95, &mx, &fps) == 6)
            continue;
        if (sscanf(line, "of the wall time, ef_gui_end_frame (GL drawing + swap): mean %lf ms  p95 %lf ms", &end_mean,
                   &end_p95) == 2)
            got_end = 1;
        const char *q = strstr(line, "same window): wall mean ");
        if (!strncmp(line, "peer, an empty ImGui frame", 26) && q &&
            sscanf(q, "same window): wall mean %lf ms  median %lf ms  p95 %lf ms, main-thread CPU p95 %lf ms; this mode's "
                      "wall p95 = %lf x",
                   &e_mean, &e_med, &e_p95, &e_cpu, &ratio) == 5)
            got_peer = 1;
    }
    assert_int_equal(pclose(fp), 0);
    assert_int_equal(frames, 30);
    assert_true(got_end && got_peer);
    assert_true(end_mean > 0 && end_mean <= mean + 0.01 && end_p95 <= p95 + 0.01);
    assert_true(e_mean > 0 && e_med > 0 && e_p95 >= e_med && e_cpu > 0);
    assert_true(fabs(ratio - p95 / e_p95) <= 0.01 + 0.01 * ratio); /* the printed figures round to 0.01 */
    assert_int_equal(journal_count(root), 0);
}

/* Landmark correction on a real tracked clip (single_face.mp4): the dragged point moves by the
 * dragged amount in image pixels, its contour neighbours follow (pinned refit), far points
 * stay; undo restores; occlusion is saved in the sidecar; the queue starts at the frame with
 * the lowest .fit quality; kill -9 after the autosave loses nothing. */
EF_TEST(test_gui_landmarks)
{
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
    ef_test_writef("emofap-flags 1\ncorrected 8\noccluded\n", "%s/seq/sf/landmarks/000006.flags", root);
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
EF_TEST(test_gui_landmarks_adapt)
{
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

/* e.g. EF_TEST_FILTER=test_gui_landmarks runs only it; ctest runs the landmarks and the agree
 * sessions as tests of their own (test_annotator_landmarks, test_annotator_agree) and skips
 * them here with EF_TEST_SKIP=test_gui_landmarks,test_gui_agree_session */
EF_TEST_MAIN(test_gui_trace_session, test_gui_agree_session, test_gui_crash_restore, test_gui_landmarks,
             test_gui_landmarks_adapt, test_gui_bench_peer)
