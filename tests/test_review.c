/* Tests of the annotator's review mode: the GL-free model (annotator/model/review.h) headless —
 * the background estimate equals calling synth directly, a changed choice recomputes, the
 * per-FAP RMSE and r against an independent computation, renders equal the renderer's, the live
 * face equals synth's online estimator, the live trace and .fap written atomically, the export
 * (PNG frames + an mp4 whose frames are counted back) at every pane's own aspect, bad input —
 * and a scripted GUI session under Xvfb (tests/gui/review_session.sh).
 *
 * The corpus is made by the CLI in the group setup: simulated models (`emofap simulate` +
 * `emofap train`), then `emofap import video` of single_face.mp4, `track`, `fapgen`, and the
 * sample demo trace as the rater "demo". */
#include "testutil.h"
#include "tests/testgui.h"

#include <dirent.h>
#include <math.h>
#include <time.h>

#include "adapters/cv.h"
#include "annotator/model/review.h"
#include "annotator/model/review_judge.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/obs.h"
#include "core/pts.h"
#include "core/stats.h"
#include "core/trace.h"
#include "eval/judge.h"
#include "fapgen/fapmap.h"
#include "synth/render.h"
#include "synth/run.h"
#include "synth/synth.h"
#include "trainer/modelset.h"

static char g_root[512];   /* temporary folder */
static char g_corpus[600]; /* g_root/corp */
static char g_seq[700];    /* g_corpus/seq/sf */
static char g_models[600]; /* g_root/models */
static int g_ok;           /* the corpus could be made */
static double g_fps;
static int g_T;

static int setup(void **state)
{
    (void)state;
    char video[600], cmd[4096];
    const char *data = ef_test_shared_data();
    snprintf(video, sizeof video, "%s/video/single_face.mp4", data ? data : "");
    if (!data || !ef_is_file(video)) snprintf(video, sizeof video, "%s/sample_data/video/single_face.mp4", EF_SOURCE_DIR);
    if (!ef_is_file(video)) {
        fprintf(stderr, "skipping: no single_face.mp4 (../shared/data/video or sample_data/video)\n");
        return 0;
    }
    snprintf(g_root, sizeof g_root, "%s", ef_test_tmpdir("review"));
    snprintf(g_corpus, sizeof g_corpus, "%s/corp", g_root);
    snprintf(g_seq, sizeof g_seq, "%s/seq/sf", g_corpus);
    snprintf(g_models, sizeof g_models, "%s/models", g_root);
    snprintf(cmd, sizeof cmd,
             "cd '%s' && E='%s' && $E simulate sim --subjects 2 >/dev/null && $E train sim -o models --split all >/dev/null && "
             "$E import video '%s' corp --id sf --emotion happy >/dev/null && $E track corp --seq sf >/dev/null && "
             "cp '%s/sample_data/traces/single_face.demo.csv' corp/seq/sf/trace.demo.csv && $E fapgen corp --seq sf >/dev/null",
             g_root, EF_EMOFAP_BIN, video, EF_SOURCE_DIR);
    if (ef_test_run(cmd, NULL, 0) != 0) {
        fprintf(stderr, "setup failed: %s\n", cmd);
        return -1;
    }
    EfFapSeq *fs = NULL;
    char path[1024];
    snprintf(path, sizeof path, "%s/faps.fap", g_seq);
    if (ef_fap_read(path, &fs) != 0) return -1;
    g_T = fs->n_frames;
    g_fps = fs->fps;
    ef_fap_free(fs);
    g_ok = 1;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    if (g_root[0] && !getenv("EF_TEST_KEEP")) ef_remove_tree(g_root);
    return 0;
}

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

static void test_estimate_equals_synth(void **state)
{
    (void)state;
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

static void test_render_and_live(void **state)
{
    (void)state;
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

static int count_video_frames(const char *path, int *w, int *h)
{
    EfCvVideo *v = ef_cv_video_open(path);
    if (!v) return -1;
    *w = ef_cv_video_width(v);
    *h = ef_cv_video_height(v);
    uint8_t *buf = malloc((size_t)*w * *h * 3);
    int n = 0;
    while (ef_cv_video_read_rgb(v, buf) == 1) n++;
    free(buf);
    ef_cv_video_close(v);
    return n;
}

static void test_export(void **state)
{
    (void)state;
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

static void test_bad_input(void **state)
{
    (void)state;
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

/* ------------------------------------------------------------------ the judge's verdicts */

/* The judge's verdict of frame (1-based) of the sequence with its landmarks, run directly. */
static int judge_seq_frame(EfJudge *j, int frame, float *probs)
{
    char img[900], pts[900];
    snprintf(img, sizeof img, "%s/frames/%06d.png", g_seq, frame);
    snprintf(pts, sizeof pts, "%s/landmarks/%06d.pts", g_seq, frame);
    EfShape s;
    assert_int_equal(ef_pts_read(pts, &s), 0);
    EfImage *im = ef_image_read(img, 3);
    assert_non_null(im);
    assert_int_equal(ef_judge_face(j, im, &s, NULL, probs), 0);
    ef_image_free(im);
    return ef_judge_top(probs);
}

/* The verdict worker (review_judge.h): posts judged on its thread give the judge's own
 * probabilities; a newer post replaces a pending one; a face it cannot crop says why; clear. */
static void test_review_judge_worker(void **state)
{
    (void)state;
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

static void test_gui_review(void **state)
{
    (void)state;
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

/* ------------------------------------------------------------------ added for issue 12 */

/* pixels of two RGB frames (n bytes) whose largest channel difference exceeds 40 */
static long changed_pixels(const uint8_t *a, const uint8_t *b, size_t n)
{
    long c = 0;
    for (size_t k = 0; k + 2 < n; k += 3) {
        int d = 0;
        for (int j = 0; j < 3; j++) d = d > abs((int)a[k + j] - (int)b[k + j]) ? d : abs((int)a[k + j] - (int)b[k + j]);
        c += d > 40;
    }
    return c;
}

static double psnr(const uint8_t *a, const uint8_t *b, size_t n)
{
    double se = 0;
    for (size_t k = 0; k < n; k++) se += ((double)a[k] - b[k]) * ((double)a[k] - b[k]);
    return se > 0 ? 10 * log10(255.0 * 255.0 * n / se) : 99;
}

/* Reads the mp4 back through the project's video reader (adapters/cv.h) and compares every
 * frame with the renderer's own render of the .fap's row on the neutral face (an independent
 * path: the .fap as written, read by core/fap.h, rendered by a fresh renderer). Returns the
 * number of frames; *changes / *stills: consecutive rows whose renders differ in >= 50 pixels
 * / whose FAPs are equal, with the video's frames checked: they differ in at least half as many
 * pixels as the renders do / in almost none (the codec's noise). */
static int check_live_video(const char *mp4, const char *fap_path, int *changes, int *stills)
{
    EfFapSeq *fs = NULL;
    assert_int_equal(ef_fap_read(fap_path, &fs), 0);
    char path[1024];
    snprintf(path, sizeof path, "%s/frames/000001.png", g_seq);
    EfImage *neutral = ef_image_read(path, 3), *want = ef_image_clone(neutral);
    EfShape ns;
    snprintf(path, sizeof path, "%s/landmarks/000001.pts", g_seq);
    assert_int_equal(ef_pts_read(path, &ns), 0);
    EfSynthRenderer *ren = ef_synth_renderer_new(neutral, &ns);
    assert_non_null(ren);
    EfCvVideo *v = ef_cv_video_open(mp4);
    assert_non_null(v);
    const int W = ef_cv_video_width(v), H = ef_cv_video_height(v);
    assert_int_equal(W, neutral->width + neutral->width % 2);
    assert_int_equal(H, neutral->height + neutral->height % 2);
    const size_t row = (size_t)neutral->width * 3, n = row * neutral->height;
    uint8_t *buf = malloc((size_t)W * H * 3), *cur = malloc(n), *prev = malloc(n), *wprev = malloc(n);
    double prevf[12] = {0}, minpsnr = 99, min_ratio = 1e9;
    long max_still = 0;
    int nf = 0;
    *changes = *stills = 0;
    while (ef_cv_video_read_rgb(v, buf) == 1) {
        assert_true(nf < fs->n_frames);
        for (int y = 0; y < neutral->height; y++) memcpy(cur + y * row, buf + (size_t)y * W * 3, row);
        double f[12];
        ef_fap_get12(fs, nf, f);
        assert_int_equal(ef_synth_renderer_fap(ren, NULL, f, want, NULL), 0);
        double p = psnr(cur, ef_image_u8(want), n);
        if (p < minpsnr) minpsnr = p;
        assert_true(p > 28); /* the frame shows this row's FAPs (mp4v is lossy) */
        if (nf > 0) {
            long dr = changed_pixels(ef_image_u8(want), wprev, n), dv = changed_pixels(cur, prev, n);
            if (dr >= 50) {
                (*changes)++;
                min_ratio = fmin(min_ratio, (double)dv / dr);
                assert_true(dv >= dr / 2);
            } else if (!memcmp(f, prevf, sizeof f)) {
                (*stills)++;
                if (dv > max_still) max_still = dv;
                assert_true(dv < 50);
            }
        }
        memcpy(prev, cur, n);
        memcpy(wprev, ef_image_u8(want), n);
        memcpy(prevf, f, sizeof f);
        nf++;
    }
    fprintf(stderr, "live video %s: %d frames %dx%d, PSNR against the renderer >= %.1f dB; %d face changes (video/render changed "
            "pixels >= %.2f), %d still rows (<= %ld changed pixels)\n", mp4, nf, W, H, minpsnr, *changes, min_ratio, *stills, max_still);
    free(wprev);
    free(buf);
    free(cur);
    free(prev);
    ef_cv_video_close(v);
    ef_synth_renderer_free(ren);
    ef_image_free(neutral);
    ef_image_free(want);
    ef_fap_free(fs);
    return nf;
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
static void test_live_video(void **state)
{
    (void)state;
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
static void test_render_ahead(void **state)
{
    (void)state;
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

/* The GUI session's live recording (test_gui_review ran the driver): its video has one frame
 * per row of the recorded trace, each showing that row's FAPs; frames differ where the face
 * moved. */
static void test_gui_live_video(void **state)
{
    (void)state;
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

static void test_simplify_series(void **state)
{
    (void)state;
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

/* The review mode shows the judge's verdict of the displayed frame on every pane: the
 * original frame (with its landmarks), the synthesized and the extracted face; each equals the
 * judge run here on the same images (the original's file; the review's renders of that frame,
 * ef_review_render_frame, cut by the points of its FAPs); the live pane gets one too. */
static void test_gui_review_judge(void **state)
{
    (void)state;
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_estimate_equals_synth),
        cmocka_unit_test(test_review_judge_worker),
        cmocka_unit_test(test_gui_review_judge),
        cmocka_unit_test(test_render_and_live),
        cmocka_unit_test(test_export),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_gui_review),
        cmocka_unit_test(test_live_video),
        cmocka_unit_test(test_render_ahead),
        cmocka_unit_test(test_gui_live_video),
        cmocka_unit_test(test_simplify_series),
    };
    if (getenv("EF_TEST_FILTER")) cmocka_set_test_filter(getenv("EF_TEST_FILTER"));
    return cmocka_run_group_tests(tests, setup, teardown);
}
