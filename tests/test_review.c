/* Tests of the annotator's review mode: the GL-free model (annotator/model/review.h) headless —
 * the background estimate equals calling synth directly, a changed choice recomputes, the
 * per-FAP RMSE and r against an independent computation, renders equal the renderer's, the live
 * face equals synth's online estimator, the live trace and .fap written atomically, the export
 * (PNG frames + an mp4 whose frames are counted back) at every pane's own aspect, bad input,
 * the judge's verdict worker. The scripted GUI sessions under Xvfb are in test_review_gui.c.
 *
 * The corpus is made by the CLI in the group setup (tests/review_util.h): simulated models (`emofap simulate` +
 * `emofap train`), then `emofap import video` of single_face.mp4, `track`, `fapgen`, and the
 * sample demo trace as the rater "demo". */
#include "tests/review_util.h"

static EfReview *open_review(const char *models)
{
    EfReview *r = ef_review_new(g_seq, models, NULL, g_fps, g_T);
    if (!r) fprintf(stderr, "%s\n", ef_error_message());
    assert_non_null(r);
    return r;
}

/* the demo trace resampled onto the sequence's frames, as E, A pairs */
static double *demo_ea(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/trace.demo.csv", g_seq);
    EfTrace *t = NULL, *rs = NULL;
    assert_int_equal(ef_trace_read(path, &t), 0);
    assert_int_equal(ef_trace_resample(t, g_fps, g_T, &rs), 0);
    double *ea = malloc(sizeof(double) * 2 * g_T);
    for (int i = 0; i < g_T; i++) {
        ea[2 * i] = rs->e[i];
        ea[2 * i + 1] = rs->a[i];
    }
    ef_trace_free(t);
    ef_trace_free(rs);
    return ea;
}

/* The live test's cursor intensity at push i: 0, a 15-frame rise at 30, 1 until 89, a
 * 15-frame fall, 0 from 105. */
static double live_u(int i)
{
    if (i < 30) return 0;
    if (i < 90) return fmin(1, (i - 30) / 15.0);
    return fmax(0, 1 - (i - 90) / 15.0);
}

EF_TEST(test_estimate_equals_synth)
{
    if (!g_ok) skip();
    EfReview *r = open_review(g_models);
    EfModelSet *ms = ef_modelset_read(g_models);
    assert_non_null(ms);
    assert_int_equal(ef_review_n_models(r), ms->n);
    assert_int_equal(ef_review_n_raters(r), 1);
    assert_string_equal(ef_review_rater(r, 0), "demo");
    double *ea = demo_ea(), *want = malloc(sizeof(double) * 12 * g_T);
    /* auto, posterior: the model of each stretch (synth/run.h, at the sequence's frame rate) */
    assert_int_equal(ef_review_request(r, EF_REVIEW_AUTO, EF_SYNTH_POSTERIOR, "demo"), 1);
    assert_int_equal(ef_review_wait(r, 30000), 0);
    const EfReviewResult *res = ef_review_result(r);
    assert_true(res->valid);
    assert_int_equal(res->serial, 1);
    assert_int_equal(res->model, EF_REVIEW_AUTO);
    EfSynthRunOpts ro;
    ef_synth_run_opts_default(&ro);
    ro.fps = g_fps;
    EfSynthRun run;
    assert_int_equal(ef_synth_run(NULL, ms, ea, g_T, &ro, &run), 0);
    assert_memory_equal(ef_review_estimated(r), run.fap, sizeof(double) * 12 * g_T);
    assert_memory_equal(ef_review_ea(r), ea, sizeof(double) * 2 * g_T);
    int ns = 0;
    const EfSynthSeg *seg = ef_review_segments(r, &ns);
    assert_int_equal(ns, run.n_seg);
    assert_memory_equal(seg, run.seg, sizeof *seg * (size_t)ns);
    int mi = -1; /* the demo trace (a smile): one emotion stretch, happy */
    for (int i = 0; i < ns; i++)
        if (seg[i].model >= 0) {
            assert_int_equal(mi, -1);
            mi = seg[i].model;
        }
    assert_string_equal(ms->names[mi], "happy");
    assert_int_equal(ef_review_label(r, g_T), mi);
    ef_synth_run_free(&run);
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    /* the same request again: no recompute */
    assert_int_equal(ef_review_request(r, EF_REVIEW_AUTO, EF_SYNTH_POSTERIOR, "demo"), 0);
    assert_int_equal(ef_review_busy(r), 0);
    /* per-FAP RMSE and r, computed here independently (two-pass formulas) */
    const double *ext = ef_review_extracted(r), *est = ef_review_estimated(r);
    assert_non_null(ext);
    for (int k = 0; k < 12; k++) {
        double se = 0, mx = 0, my = 0;
        for (int t = 0; t < g_T; t++) {
            double d = est[t * 12 + k] - ext[t * 12 + k];
            se += d * d;
            mx += est[t * 12 + k];
            my += ext[t * 12 + k];
        }
        mx /= g_T;
        my /= g_T;
        double sxy = 0, sxx = 0, syy = 0;
        for (int t = 0; t < g_T; t++) {
            double a = est[t * 12 + k] - mx, b = ext[t * 12 + k] - my;
            sxy += a * b;
            sxx += a * a;
            syy += b * b;
        }
        assert_true(fabs(res->rmse[k] - sqrt(se / g_T)) < 1e-9 * (1 + res->rmse[k]));
        if (sxx > 1e-12 && syy > 1e-12) assert_true(fabs(res->r[k] - sxy / sqrt(sxx * syy)) < 1e-9);
    }
    /* a changed choice recomputes: a named model, then the N-best method */
    int other = (mi + 1) % ms->n;
    assert_int_equal(ef_review_request(r, other, EF_SYNTH_NBEST, "demo"), 1);
    assert_int_equal(ef_review_wait(r, 30000), 0);
    res = ef_review_result(r);
    assert_true(res->valid);
    assert_int_equal(res->serial, 2);
    assert_int_equal(res->model, other);
    assert_int_equal(res->method, EF_SYNTH_NBEST);
    o.method = EF_SYNTH_NBEST;
    assert_int_equal(ef_synth_estimate(ms->models[other], ea, g_T, &o, want, NULL, NULL), 0);
    assert_memory_equal(ef_review_estimated(r), want, sizeof(double) * 12 * g_T);
    /* a queued request replaced before it starts: only the newest is delivered */
    ef_review_request(r, mi, EF_SYNTH_POSTERIOR, "demo");
    ef_review_request(r, other, EF_SYNTH_POSTERIOR, "demo");
    assert_int_equal(ef_review_wait(r, 30000), 0);
    assert_int_equal(ef_review_result(r)->model, other);
    assert_int_equal(ef_review_result(r)->method, EF_SYNTH_POSTERIOR);
    /* MLPG on a model without deltas: a failure with a message, not a crash */
    assert_int_equal(ef_review_request(r, mi, EF_SYNTH_MLPG, "demo"), 1);
    assert_int_equal(ef_review_wait(r, 30000), 0);
    assert_false(ef_review_result(r)->valid);
    assert_true(strlen(ef_review_result(r)->error) > 0);
    assert_null(ef_review_estimated(r));
    /* bad input */
    assert_true(ef_review_request(r, 99, EF_SYNTH_POSTERIOR, "demo") < 0);
    assert_true(ef_review_request(r, mi, EF_SYNTH_POSTERIOR, "nobody") < 0);
    assert_true(ef_review_request(r, mi, EF_SYNTH_POSTERIOR, "../x") < 0);
    free(ea);
    free(want);
    ef_modelset_free(ms);
    ef_review_free(r);
}

EF_TEST(test_render_and_live)
{
    if (!g_ok) skip();
    EfReview *r = open_review(g_models);
    assert_int_equal(ef_review_request(r, EF_REVIEW_AUTO, EF_SYNTH_POSTERIOR, "demo"), 1);
    assert_int_equal(ef_review_wait(r, 30000), 0);
    /* the render of frame t equals the renderer's own on the neutral frame + landmarks */
    char path[1024];
    snprintf(path, sizeof path, "%s/frames/000001.png", g_seq);
    EfImage *neutral = ef_image_read(path, 3);
    assert_non_null(neutral);
    EfShape ns;
    snprintf(path, sizeof path, "%s/landmarks/000001.pts", g_seq);
    assert_int_equal(ef_pts_read(path, &ns), 0);
    EfSynthRenderer *ren = ef_synth_renderer_new(neutral, &ns);
    assert_non_null(ren);
    EfImage *a = ef_image_clone(neutral), *b = ef_image_clone(neutral);
    int t = g_T - 5;
    assert_int_equal(ef_review_render_frame(r, 0, t, a), 0);
    assert_int_equal(ef_synth_renderer_fap(ren, NULL, ef_review_estimated(r) + (size_t)(t - 1) * 12, b, NULL), 0);
    assert_memory_equal(a->data, b->data, (size_t)a->width * a->height * 3);
    assert_int_equal(ef_review_render_frame(r, 1, t, a), 0);
    assert_int_equal(ef_synth_renderer_fap(ren, NULL, ef_review_extracted(r) + (size_t)(t - 1) * 12, b, NULL), 0);
    assert_memory_equal(a->data, b->data, (size_t)a->width * a->height * 3);
    /* live: equals synth's online estimator with lag 0, pushed the same path */
    EfModelSet *ms = ef_modelset_read(g_models);
    const int model = ef_modelset_find(ms, "happy");
    EfSynthOnline *on = ef_synth_online_new_topology(ms->models[model], 0, 3, EF_SYNTH_TOPO_AUTO);
    assert_non_null(on);
    assert_int_equal(ef_review_live_model(r), EF_REVIEW_NONE);
    assert_int_equal(ef_review_live_start(r, model, 0, 3), 0);
    assert_int_equal(ef_review_live_model(r), model);
    /* the path: neutral (0, 0) for 30 frames, a rise to the happy apex (0.8, 0.4) held for 45,
     * back to neutral in 15 and held for 45: the face changes at the apex and comes back (the
     * live estimator runs the chain made bidirectional) */
    const int N = 150;
    double apex_mag = 0, end_mag = 0;
    double live_ms = 0, live_cpu = 0;
    EfImage *at_neutral = ef_image_clone(neutral);
    for (int i = 0; i < N; i++) {
        double u = live_u(i);
        double e = 0.8 * u, ac = 0.4 * u, ea[2] = {e, ac}, f1[12], f2[12];
        int fr;
        struct timespec t0, t1, c0, c1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
        assert_int_equal(ef_review_live_push(r, e, ac, i / 60.0, 1, f1), 0);
        assert_int_equal(ef_review_render_fap(r, f1, a), 0);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
        live_cpu += (c1.tv_sec - c0.tv_sec) * 1e3 + (c1.tv_nsec - c0.tv_nsec) * 1e-6;
        live_ms += (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6;
        assert_int_equal(ef_synth_online_push(on, ea, f2, &fr), 1);
        assert_int_equal(fr, i);
        assert_memory_equal(f1, f2, sizeof f1);
        if (i == 29) memcpy(at_neutral->data, a->data, (size_t)a->width * a->height * 3);
        for (int k = 0; k < 12; k++) {
            if (i == 89) apex_mag += fabs(f1[k]);
            if (i == N - 1) end_mag += fabs(f1[k]);
        }
        if (i == 89) memcpy(ef_image_u8(b), ef_image_u8(a), (size_t)a->width * a->height * 3);
    }
    fprintf(stderr, "live face: sum |FAP| %.1f at the apex, %.1f after the cursor came back\n", apex_mag, end_mag);
    assert_true(end_mag <= 0.3 * apex_mag); /* back toward neutral with the cursor */
    memcpy(ef_image_u8(a), ef_image_u8(b), (size_t)a->width * a->height * 3);
    fprintf(stderr, "live face: online estimate + warp %.2f ms wall clock, %.2f ms thread CPU per frame (%dx%d, mean of %d)\n",
            live_ms / N, live_cpu / N, neutral->width, neutral->height, N);
    long nd = 0;
    for (size_t k = 0; k < (size_t)a->width * a->height * 3; k++) nd += abs((int)ef_image_u8(a)[k] - (int)ef_image_u8(at_neutral)[k]) > 12;
    fprintf(stderr, "live face: %ld channel values differ between the neutral and the apex cursor\n", nd);
    assert_true(nd > 100); /* the face moves with the cursor */
    assert_int_equal(ef_review_live_count(r), N);
    /* a model change: at once the FAPs of a fresh estimator of that model fed the same path
     * (the composite under auto, which the cursor's last stretch leaves neutral) */
    double f1[12], f2[12], v[12];
    for (int other = 0; other < ms->n; other++) {
        const int want_model = other == model ? EF_REVIEW_AUTO : other;
        assert_int_equal(ef_review_live_set_model(r, want_model, f1), 0);
        assert_int_equal(ef_review_live_model(r), want_model);
        EfSynthOnline *o2 = ef_synth_run_online_new(ms, want_model, 0, 3, EF_SYNTH_TOPO_AUTO);
        assert_non_null(o2);
        for (int i = 0; i < N; i++) {
            const double ea[2] = {0.8 * live_u(i), 0.4 * live_u(i)};
            int fr;
            assert_int_equal(ef_synth_online_push(o2, ea, f2, &fr), 1);
        }
        assert_memory_equal(f1, f2, sizeof f1);
        /* and it goes on from there: the next push equals the fresh estimator's next */
        assert_int_equal(ef_review_live_push(r, 0.8, 0.4, N / 60.0, 0, f1), 0);
        const double apex[2] = {0.8, 0.4};
        int fr;
        assert_int_equal(ef_synth_online_push(o2, apex, v, &fr), 1);
        assert_memory_equal(f1, v, sizeof v);
        ef_synth_online_free(o2);
        assert_int_equal(ef_review_live_start(r, model, 0, 3), 0); /* the same path again for the next model */
        for (int i = 0; i < N; i++) assert_int_equal(ef_review_live_push(r, 0.8 * live_u(i), 0.4 * live_u(i), i / 60.0, 1, f1), 0);
    }
    /* under auto, the model that drives the face: happy at the smile's apex, neutral at rest */
    assert_int_equal(ef_review_live_start(r, EF_REVIEW_AUTO, 0, 3), 0);
    for (int i = 0; i < 90; i++) assert_int_equal(ef_review_live_push(r, 0.8 * live_u(i), 0.4 * live_u(i), i / 60.0, 0, f1), 0);
    assert_string_equal(ef_review_model_name(r, ef_review_live_driver(r)), "happy");
    for (int i = 90; i < N; i++) assert_int_equal(ef_review_live_push(r, 0.8 * live_u(i), 0.4 * live_u(i), i / 60.0, 0, f1), 0);
    assert_int_equal(ef_review_live_driver(r), EF_SYNTH_NEUTRAL);
    assert_int_equal(ef_review_live_start(r, model, 0, 3), 0);
    for (int i = 0; i < N; i++) assert_int_equal(ef_review_live_push(r, 0.8 * live_u(i), 0.4 * live_u(i), i / 60.0, 1, f1), 0);
    /* save: a new trace, one row per push, time stamps kept; the .fap beside it */
    char tp[4200], fp[4200];
    assert_true(ef_review_live_save(r, "bad name", tp, sizeof tp, fp, sizeof fp) < 0);
    assert_int_equal(ef_review_live_save(r, "livetest", tp, sizeof tp, fp, sizeof fp), 0);
    EfTrace *tr = NULL;
    assert_int_equal(ef_trace_read(tp, &tr), 0);
    assert_int_equal(tr->n, N);
    for (int i = 0; i < N; i++) {
        assert_int_equal(tr->frame[i], i + 1);
        assert_true(fabs(tr->time[i] - i / 60.0) < 1e-12);
        assert_true(fabs(tr->e[i] - 0.8 * live_u(i)) < 1e-12);
    }
    ef_trace_free(tr);
    EfFapSeq *fs = NULL;
    assert_int_equal(ef_fap_read(fp, &fs), 0);
    assert_int_equal(fs->n_frames, N);
    assert_true(fabs(fs->fps - 60) < 1e-6);
    ef_fap_free(fs);
    /* the new trace is listed; saving again under that name is refused (never overwritten) */
    assert_int_equal(ef_review_n_raters(r), 2);
    assert_true(ef_review_live_save(r, "livetest", NULL, 0, NULL, 0) < 0);
    remove(tp);
    remove(fp);
    ef_synth_online_free(on);
    ef_modelset_free(ms);
    ef_image_free(at_neutral);
    ef_image_free(a);
    ef_image_free(b);
    ef_image_free(neutral);
    ef_synth_renderer_free(ren);
    ef_review_free(r);
}

EF_TEST(test_export)
{
    if (!g_ok) skip();
    EfReview *r = open_review(g_models);
    char png[1024], mp4[1024];
    snprintf(png, sizeof png, "%s/export-frames", g_root);
    snprintf(mp4, sizeof mp4, "%s/export.mp4", g_root);
    assert_true(ef_review_export_start(r, png, mp4, 1) < 0); /* no estimate yet */
    assert_int_equal(ef_review_request(r, EF_REVIEW_AUTO, EF_SYNTH_POSTERIOR, "demo"), 1);
    assert_int_equal(ef_review_wait(r, 30000), 0);
    assert_int_equal(ef_review_export_start(r, png, mp4, 1), 0);
    assert_true(ef_review_export_start(r, png, mp4, 1) < 0); /* one at a time */
    double frac = 0, last = 0;
    int fin = 0;
    char msg[512];
    for (int i = 0; i < 120000 && !fin; i++) {
        ef_review_export_poll(r, &frac, &fin, msg, sizeof msg);
        assert_true(frac >= last);
        last = frac;
        usleep(1000);
    }
    assert_true(fin);
    assert_string_equal(msg, "");
    const EfImage *n = ef_review_neutral(r);
    int W, H;
    ef_review_export_size(r, 1, &W, &H);
    assert_int_equal(W, 3 * n->width + (3 * n->width) % 2);
    assert_int_equal(H, n->height + n->height % 2);
    char **names = NULL;
    int nn = 0;
    assert_int_equal(ef_list_dir(png, ".png", &names, &nn), 0);
    assert_int_equal(nn, g_T);
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", png, names[g_T - 1]);
    EfImage *last_img = ef_image_read(path, 3);
    assert_non_null(last_img);
    assert_int_equal(last_img->width, W);
    assert_int_equal(last_img->height, H);
    /* the left third is the original last frame (PNG is lossless) */
    snprintf(path, sizeof path, "%s/frames/%06d.png", g_seq, g_T);
    EfImage *orig = ef_image_read(path, 3);
    assert_non_null(orig);
    for (int y = 0; y < orig->height; y += 7)
        assert_memory_equal(ef_image_u8(last_img) + (size_t)y * W * 3, ef_image_u8(orig) + (size_t)y * orig->width * 3,
                            (size_t)orig->width * 3);
    ef_image_free(orig);
    ef_image_free(last_img);
    ef_free_names(names, nn);
    int vw = 0, vh = 0; /* count_video_frames leaves them unset on failure */
    assert_int_equal(count_video_frames(mp4, &vw, &vh), g_T);
    assert_int_equal(vw, W);
    assert_int_equal(vh, H);
    /* no temporaries left; a second export into the same folder is refused */
    char parent[1100];
    snprintf(parent, sizeof parent, "%s", png);
    *strrchr(parent, '/') = '\0';
    assert_int_equal(ef_test_export_temporaries(parent), 0);
    assert_true(ef_review_export_start(r, png, NULL, 0) < 0);
    ef_review_free(r);
}

EF_TEST(test_bad_input)
{
    if (!g_ok) skip();
    /* no models: the review opens (original, extracted) and the estimate fails with a message */
    EfReview *r = open_review(NULL);
    assert_int_equal(ef_review_n_models(r), 0);
    assert_true(strlen(ef_review_models_error(r)) > 0);
    assert_true(ef_review_request(r, 0, EF_SYNTH_POSTERIOR, "demo") < 0);
    assert_int_equal(ef_review_request(r, EF_REVIEW_AUTO, EF_SYNTH_POSTERIOR, "demo"), 1);
    assert_int_equal(ef_review_wait(r, 30000), 0);
    assert_false(ef_review_result(r)->valid);
    assert_non_null(strstr(ef_review_result(r)->error, "no models"));
    assert_true(ef_review_live_start(r, EF_REVIEW_AUTO, 0, 3) < 0);
    assert_non_null(ef_review_extracted(r));
    ef_review_free(r);
    /* a models folder that does not exist: same */
    r = open_review("/nonexistent/models");
    assert_int_equal(ef_review_n_models(r), 0);
    ef_review_free(r);
    /* a sequence without neutral landmarks: NULL, EF_ERR_NOTFOUND naming the file */
    char dir[700], cmd[3000];
    snprintf(dir, sizeof dir, "%s/nolm", g_root);
    snprintf(cmd, sizeof cmd, "mkdir -p '%s/frames' && cp '%s/frames/000001.png' '%s/frames/'", dir, g_seq, dir);
    assert_int_equal(system(cmd), 0);
    assert_null(ef_review_new(dir, g_models, NULL, g_fps, g_T));
    assert_int_equal(ef_error_code(), EF_ERR_NOTFOUND);
    assert_non_null(strstr(ef_error_message(), "000001.pts"));
    assert_null(ef_review_new("/nonexistent/seq", g_models, NULL, g_fps, g_T));
    assert_null(ef_review_new(g_seq, g_models, NULL, 0, g_T));
    /* an unreadable trace: a clear error */
    char tp[1100];
    snprintf(tp, sizeof tp, "%s/trace.broken.csv", g_seq);
    ef_test_write(tp, "frame,time,evaluation,activation\n1,0,zero,0\n");
    r = open_review(g_models);
    assert_true(ef_review_request(r, EF_REVIEW_AUTO, EF_SYNTH_POSTERIOR, "broken") < 0);
    assert_non_null(strstr(ef_error_message(), "trace.broken.csv"));
    ef_review_free(r);
    remove(tp);
    /* emofap gui usage errors: exit 2 */
    snprintf(cmd, sizeof cmd, "%s gui '%s' --mode review 2>/dev/null", EF_EMOFAP_BIN, g_corpus);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 2);
    snprintf(cmd, sizeof cmd, "%s gui '%s' --seq sf --mode review --models /nonexistent 2>/dev/null", EF_EMOFAP_BIN, g_corpus);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 2);
}

/* The verdict worker (review_judge.h): posts judged on its thread give the judge's own
 * probabilities; a newer post replaces a pending one; a face it cannot crop says why; clear. */
EF_TEST(test_review_judge_worker)
{
    if (!g_ok) skip();
    EfJudge *j = ef_judge_load(NULL);
    assert_non_null(j);
    EfReviewJudge *rj = ef_review_judge_new(NULL);
    assert_non_null(rj);
    char img[900], pts[900];
    EfShape s;
    float want[EF_JUDGE_NCLASS];
    for (int frame = 1; frame <= g_T; frame += g_T - 1) { /* the first and the last frame */
        const int top = judge_seq_frame(j, frame, want);
        snprintf(img, sizeof img, "%s/frames/%06d.png", g_seq, frame);
        snprintf(pts, sizeof pts, "%s/landmarks/%06d.pts", g_seq, frame);
        assert_int_equal(ef_pts_read(pts, &s), 0);
        EfImage *im = ef_image_read(img, 3);
        assert_non_null(im);
        assert_int_equal(ef_review_judge_post(rj, 1, frame, im, &s), 0);
        ef_image_free(im); /* the crop was cut: the image may go */
        assert_int_equal(ef_review_judge_wait(rj, 10000), 0);
        EfReviewVerdict v;
        assert_int_equal(ef_review_judge_poll(rj, 1, &v), 1);
        assert_int_equal(ef_review_judge_poll(rj, 1, &v), 0); /* unchanged since */
        assert_true(v.valid);
        assert_int_equal(v.tag, frame);
        assert_int_equal(v.label, top);
        for (int c = 0; c < EF_JUDGE_NCLASS; c++) assert_true(fabsf(v.probs[c] - want[c]) < 1e-6f);
        fprintf(stderr, "review judge: frame %d: %s %.3f\n", frame, ef_judge_class_name(v.label), v.p);
    }
    EfReviewVerdict v;
    assert_int_equal(ef_review_judge_poll(rj, 0, &v), 0); /* another pane: nothing */
    assert_false(v.valid);
    /* points far outside the image: no crop, the verdict says why */
    EfImage *small = ef_image_new(32, 32, 3, EF_PIX_U8);
    for (int i = 0; i < EF_SHAPE_N; i++) s.x[i] = NAN;
    assert_int_equal(ef_review_judge_post(rj, 2, 7, small, &s), 0);
    assert_int_equal(ef_review_judge_poll(rj, 2, &v), 1);
    assert_false(v.valid);
    assert_true(v.error[0] != '\0');
    ef_image_free(small);
    ef_review_judge_clear(rj, 1);
    assert_int_equal(ef_review_judge_poll(rj, 1, &v), 1);
    assert_false(v.valid);
    assert_int_equal(ef_review_judge_post(rj, EF_REVIEW_JUDGE_PANES, 0, small, &s), EF_ERR_USAGE);
    assert_true(ef_review_judge_count(rj) >= 2);
    ef_review_judge_free(rj);
    ef_judge_free(j);
}

static int wait_export(EfReview *r, char *msg, size_t sz)
{
    double frac = 0;
    int fin = 0;
    for (int i = 0; i < 120000 && !fin; i++) {
        ef_review_export_poll(r, &frac, &fin, msg, sz);
        if (!fin) usleep(1000);
    }
    return fin;
}

/* The live face exported as a video: one frame per recorded row, each the renderer's face of
 * that row's FAPs, frames that differ where the FAPs moved and not where they held; written
 * atomically (no temporary left, never over an existing file). */
EF_TEST(test_live_video)
{
    if (!g_ok) skip();
    EfReview *r = open_review(g_models);
    char mp4[1024], msg[512];
    snprintf(mp4, sizeof mp4, "%s/live.vidtest.mp4", g_seq);
    assert_true(ef_review_live_export_start(r, mp4) < 0); /* nothing recorded */
    assert_int_equal(ef_review_live_start(r, 0, 0, 3), 0);
    for (int i = 0; i < 120; i++) {
        double u = live_u(i), f[12];
        assert_int_equal(ef_review_live_push(r, 0.8 * u, 0.4 * u, i / 30.0, 1, f), 0);
        assert_memory_equal(ef_review_live_fap(r, i), f, sizeof f);
    }
    assert_null(ef_review_live_fap(r, 120));
    char tp[4200], fp[4200];
    assert_int_equal(ef_review_live_save(r, "vidtest", tp, sizeof tp, fp, sizeof fp), 0);
    assert_int_equal(ef_review_live_export_start(r, mp4), 0);
    assert_true(ef_review_live_export_start(r, mp4) < 0); /* one export at a time */
    assert_true(wait_export(r, msg, sizeof msg));
    assert_string_equal(msg, "");
    assert_int_equal(ef_test_export_temporaries(g_seq), 0);
    int changes, stills;
    assert_int_equal(check_live_video(mp4, fp, &changes, &stills), 120);
    assert_true(changes >= 1); /* the face moved with the cursor ... */
    assert_true(stills >= 20); /* ... and held while the FAPs held (30 neutral rows at the start) */
    EfCvVideo *v = ef_cv_video_open(mp4);
    assert_true(fabs(ef_cv_video_fps(v) - 30) < 0.01); /* the recording's rate, from its time stamps */
    ef_cv_video_close(v);
    int w, h;
    ef_review_live_video_size(r, &w, &h);
    assert_int_equal(w, ef_review_neutral(r)->width + ef_review_neutral(r)->width % 2);
    /* an existing file is never replaced */
    assert_true(ef_review_live_export_start(r, mp4) < 0);
    /* ef_review_free finishes a running live video rather than dropping it */
    remove(mp4);
    assert_int_equal(ef_review_live_export_start(r, mp4), 0);
    ef_review_free(r);
    r = NULL;
    assert_int_equal(check_live_video(mp4, fp, &changes, &stills), 120);
    remove(mp4);
    remove(tp);
    remove(fp);
}

/* The render-ahead gives the same pixels as rendering on the owner thread, for both series,
 * after the estimate changes too; the live double buffer shows the requested FAPs and does
 * not re-warp unchanged ones. */
EF_TEST(test_render_ahead)
{
    if (!g_ok) skip();
    EfReview *r = open_review(g_models);
    EfRenderAhead *a = ef_review_ahead(r);
    const EfImage *n = ef_review_neutral(r);
    EfImage *want = ef_image_clone(n);
    const size_t bytes = (size_t)n->width * n->height * 3;
    assert_null(ef_render_ahead_get(a, 0, 1)); /* no estimate yet */
    for (int pass = 0; pass < 2; pass++) {
        assert_int_equal(ef_review_request(r, pass ? 1 : 0, EF_SYNTH_POSTERIOR, "demo"), 1);
        assert_int_equal(ef_review_wait(r, 30000), 0);
        assert_true(ef_review_result(r)->valid);
        ef_render_ahead_want(a, 0, 1);
        ef_render_ahead_want(a, 1, 1);
        ef_render_ahead_seek(a, 1);
        for (int i = 0; i < 60000 && ef_render_ahead_busy(a); i++) usleep(1000);
        assert_false(ef_render_ahead_busy(a));
        for (int s = 0; s < 2; s++)
            for (int f = 1; f <= g_T; f += 7) {
                const EfImage *img = ef_render_ahead_get(a, s, f);
                assert_non_null(img); /* 72 frames fit the budget: all rendered */
                assert_int_equal(ef_review_render_frame(r, s, f, want), 0);
                assert_memory_equal(ef_image_u8(img), ef_image_u8(want), bytes);
                assert_null(ef_render_ahead_get(a, s, f)); /* one pinned image at a time */
                ef_render_ahead_release(a);
            }
    }
    EfRenderAheadStats st0, st1;
    ef_render_ahead_stats(a, &st0);
    assert_int_equal(st0.slots, g_T);
    assert_int_equal(st0.renders, 3 * g_T); /* the extracted series once, the estimate per version */
    /* live: the requested FAPs, rendered once however often they are asked for */
    double f[12] = {200, 0, 0, 50, 50, 50, 0, -150, -150, 100, 100, 0}, got[12];
    for (int k = 0; k < 5; k++) {
        ef_render_ahead_live(a, f);
        for (int i = 0; i < 60000 && ef_render_ahead_busy(a); i++) usleep(1000);
    }
    const EfImage *img = ef_render_ahead_live_take(a, got);
    assert_non_null(img);
    assert_memory_equal(got, f, sizeof f);
    assert_int_equal(ef_review_render_fap(r, f, want), 0);
    assert_memory_equal(ef_image_u8(img), ef_image_u8(want), bytes);
    ef_render_ahead_release(a);
    assert_null(ef_render_ahead_live_take(a, NULL)); /* nothing new */
    ef_render_ahead_stats(a, &st1);
    assert_int_equal(st1.renders - st0.renders, 1);
    assert_int_equal(st1.live_skipped - st0.live_skipped, 4);
    /* a new request while the shown buffer is pinned goes to the other buffer */
    img = NULL;
    ef_render_ahead_live(a, f);
    f[0] = -100;
    ef_render_ahead_live(a, f);
    for (int i = 0; i < 60000 && ef_render_ahead_busy(a); i++) usleep(1000);
    img = ef_render_ahead_live_take(a, got);
    assert_non_null(img);
    assert_true(got[0] == -100);
    assert_int_equal(ef_review_render_fap(r, f, want), 0);
    assert_memory_equal(ef_image_u8(img), ef_image_u8(want), bytes);
    ef_render_ahead_release(a);
    ef_image_free(want);
    ef_review_free(r);
}

/* The curves' polyline simplification: every input point within tol (vertically) of the output
 * polyline, checked point by point against the kept segments; a step series keeps only its
 * corners; a noisy series keeps what it needs. */
static void check_simplified(const float *in, int n, const float *outp, int m, float tol)
{
    assert_true(m >= 2 && m <= n);
    assert_true(outp[0] == in[0] && outp[1] == in[1]);
    assert_true(outp[2 * m - 2] == in[2 * n - 2] && outp[2 * m - 1] == in[2 * n - 1]);
    for (int j = 0; j < n; j++) {
        const float x = in[2 * j], y = in[2 * j + 1];
        double best = 1e30;
        for (int k = 0; k + 1 < m; k++) {
            const float x0 = outp[2 * k], x1 = outp[2 * k + 2];
            if (x < x0 || x > x1) continue;
            double yy = x1 > x0 ? outp[2 * k + 1] + (outp[2 * k + 3] - outp[2 * k + 1]) * (x - x0) / (x1 - x0) : y;
            if (x1 == x0) yy = fmin(fmax(y, fmin(outp[2 * k + 1], outp[2 * k + 3])), fmax(outp[2 * k + 1], outp[2 * k + 3]));
            best = fmin(best, fabs(yy - y));
        }
        if (best > tol + 1e-3) fprintf(stderr, "point %d (%g, %g): %g from the simplified polyline (%d -> %d points)\n", j, x, y, best, n, m);
        assert_true(best <= tol + 1e-3);
    }
}

EF_TEST(test_simplify_series)
{
    enum { N = 2000 };
    static float in[2 * N], out[2 * N];
    /* a step function: 5 levels of 400 points, on a 1 px grid */
    for (int i = 0; i < N; i++) {
        in[2 * i] = (float)i;
        in[2 * i + 1] = (float)(10 * (i / 400));
    }
    memcpy(out, in, sizeof in);
    int m = ef_review_simplify_series(out, N, 0.25f);
    check_simplified(in, N, out, m, 0.25f);
    assert_int_equal(m, 2 + 2 * 4); /* the two ends and both corners of each of the 4 steps */
    /* noise of +-1 px: most points must stay at tol 0.25, a smooth sine loses most of them */
    unsigned seed = 7;
    for (int i = 0; i < N; i++) {
        seed = seed * 1103515245u + 12345u;
        in[2 * i] = 0.37f * i;
        in[2 * i + 1] = 50 + 40 * sinf(i * 0.01f) + ((int)((seed >> 16) % 2001) - 1000) / 1000.0f;
    }
    memcpy(out, in, sizeof in);
    m = ef_review_simplify_series(out, N, 0.25f);
    check_simplified(in, N, out, m, 0.25f);
    fprintf(stderr, "simplify: noisy series %d -> %d points\n", N, m);
    assert_true(m > N / 4);
    for (int i = 0; i < N; i++) in[2 * i + 1] = 50 + 40 * sinf(i * 0.01f);
    memcpy(out, in, sizeof in);
    m = ef_review_simplify_series(out, N, 0.25f);
    check_simplified(in, N, out, m, 0.25f);
    fprintf(stderr, "simplify: smooth series %d -> %d points\n", N, m);
    assert_true(m < N / 10);
    /* several points per pixel column (a long sequence) and a vertical step at one x */
    for (int i = 0; i < N; i++) {
        in[2 * i] = (float)(i / 10);
        in[2 * i + 1] = (float)((i % 10) * 3);
    }
    memcpy(out, in, sizeof in);
    m = ef_review_simplify_series(out, N, 0.25f);
    check_simplified(in, N, out, m, 0.25f);
    /* degenerate sizes */
    assert_int_equal(ef_review_simplify_series(out, 2, 0.25f), 2);
    assert_int_equal(ef_review_simplify_series(out, 0, 0.25f), 0);
}

EF_TEST_GROUP_MAIN(setup, teardown, test_estimate_equals_synth, test_review_judge_worker,
                   test_render_and_live, test_export, test_bad_input, test_live_video,
                   test_render_ahead, test_simplify_series)
