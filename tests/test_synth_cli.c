/* Tests for the eval / synth / render commands, and synth's --obs and .fap sharing the clamp. */
#include "tests/synth_util.h"

/* ---------------------------------------------------------------- commands */

#define CLI_EMO 3
static const char *k_emos[CLI_EMO] = {"anger", "happy", "surprise"};

/* A corpus sampled from three known, well separated 12-FAP models, the models trained from
 * it with the trainer's API. Returns the temporary root; corpus in root/corpus, models in
 * root/models. */
static const char *make_cli_fixture(void)
{
    static char root[512];
    snprintf(root, sizeof root, "%s", ef_test_tmpdir("synth-cli"));
    char corpus[1024], models[1024], path[2048];
    snprintf(corpus, sizeof corpus, "%s/corpus", root);
    snprintf(models, sizeof models, "%s/models", root);
    assert_int_equal(ef_mkdirs(models), 0);
    EfCorpus *c = ef_corpus_create(corpus);
    assert_non_null(c);
    const int NS = 10, T = 36;
    for (int e = 0; e < CLI_EMO; e++) {
        EfSsdbn *truth = random_model(3, 2, 2, 12, 0, 1);
        /* separate the emotions in (E, A) and in the FAPs */
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 2; k++) {
                double mu[12], cv[12];
                memcpy(mu, ef_ssdbn_mean(truth, 0, j, k), 2 * sizeof(double));
                memcpy(cv, ef_ssdbn_cov(truth, 0, j, k), 2 * sizeof(double));
                mu[0] = 0.6 * cos(2.1 * e) * j / 2.0 + 0.05 * mu[0];
                mu[1] = 0.6 * sin(2.1 * e) * j / 2.0 + 0.05 * mu[1];
                ef_ssdbn_set_gaussian(truth, 0, j, k, mu, cv);
                memcpy(mu, ef_ssdbn_mean(truth, 1, j, k), 12 * sizeof(double));
                memcpy(cv, ef_ssdbn_cov(truth, 1, j, k), 12 * sizeof(double));
                for (int d = 0; d < 12; d++) mu[d] += (d % CLI_EMO == e ? 60.0 : -20.0) * j;
                ef_ssdbn_set_gaussian(truth, 1, j, k, mu, cv);
            }
        double *xe[16], *xv[16];
        EfSsdbnSeq seqs[16];
        int ntrain = 0;
        for (int i = 0; i < NS; i++) {
            char id[64];
            snprintf(id, sizeof id, "S%03d_%s", i, k_emos[e]);
            ef_test_corpus_put(c, id, k_emos[e], i < 7 ? "train" : "test", T);
            assert_int_equal(ef_corpus_make_seq_dirs(c, id), 0);
            xe[i] = malloc(sizeof(double) * T * 2);
            xv[i] = malloc(sizeof(double) * T * 12);
            sample_model(truth, T, xe[i], xv[i]);
            EfObs *ob = ef_obs_new(T);
            for (int t = 0; t < T; t++) {
                ob->x[t * EF_OBS_DIM] = xe[i][2 * t];
                ob->x[t * EF_OBS_DIM + 1] = xe[i][2 * t + 1];
                for (int d = 0; d < 12; d++) ob->x[t * EF_OBS_DIM + 2 + d] = xv[i][12 * t + d];
            }
            assert_int_equal(ef_corpus_seq_path(c, id, "obs.csv", path, sizeof path), 0);
            assert_int_equal(ef_obs_write(path, ob), 0);
            ef_obs_free(ob);
            if (i < 7) seqs[ntrain++] = (EfSsdbnSeq){xe[i], xv[i], T};
        }
        EfSsdbnTrainOpts o = ef_test_train_opts(3, 1, 2, 8);
        EfSsdbn *m = ef_ssdbn_train(seqs, ntrain, 2, 12, &o, NULL, NULL);
        assert_non_null(m);
        ef_ssdbn_set_emotion(m, k_emos[e]);
        snprintf(path, sizeof path, "%s/%s.ssdbn", models, k_emos[e]);
        assert_int_equal(ef_ssdbn_write(m, path), 0);
        ef_ssdbn_free(m);
        ef_ssdbn_free(truth);
        for (int i = 0; i < NS; i++) {
            free(xe[i]);
            free(xv[i]);
        }
    }
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);
    return root;
}

static char *slurp(const char *path)
{
    return ef_read_file(path, 1 << 24, NULL);
}

EF_TEST(test_cli_synth_eval_render)
{
    g_rng = 0x25badcaa2cbf5845ull; /* its draws of the one-file order (synth_util.h) */
    const char *root = make_cli_fixture();
    char cmd[4096], err[8192], path[1024], out[1024];

    /* ---- eval with a report */
    ef_test_format(cmd, sizeof cmd, "%s eval %s/corpus %s/models --report %s/report >%s/eval.txt", EF_EMOFAP_BIN, root, root,
             root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    ef_test_format(path, sizeof path, "%s/eval.txt", root);
    char *txt = slurp(path);
    assert_non_null(txt);
    assert_non_null(strstr(txt, "eval: 9 sequence(s) of split 'test'"));
    const char *rec = strstr(txt, "synthesized ");
    assert_non_null(rec);
    double rate = atof(rec + strlen("synthesized "));
    assert_true(rate >= 66.0); /* the emotions are separated in E and in V */
    free(txt);
    const char *files[] = {"index.html", "metrics.tsv", "confusion.png", "curves_happy.png"};
    for (int i = 0; i < 4; i++) {
        ef_test_format(path, sizeof path, "%s/report/%s", root, files[i]);
        assert_true(ef_is_file(path));
    }
    /* the RMSE in metrics.tsv beats the zero predictor computed here from obs.csv */
    ef_test_format(path, sizeof path, "%s/report/metrics.tsv", root);
    txt = slurp(path);
    assert_non_null(txt);
    char id[128], emo[32];
    int T;
    double rmse;
    const char *line2 = strchr(txt, '\n') + 1;
    assert_int_equal(sscanf(line2, "%127s %31s %d %lf", id, emo, &T, &rmse), 4);
    free(txt);
    ef_test_format(path, sizeof path, "%s/corpus/seq/%s/obs.csv", root, id);
    EfObs *ob = NULL;
    assert_int_equal(ef_obs_read(path, &ob), 0);
    double z = 0;
    for (int t = 0; t < ob->n; t++)
        for (int d = 0; d < 12; d++) z += pow(ob->x[t * EF_OBS_DIM + 2 + d], 2);
    z = sqrt(z / (ob->n * 12.0));
    assert_true(rmse < 0.5 * z);
    /* a second run into the same (now non-empty) report folder is refused */
    ef_test_emofap_expect(2, "not empty", "eval %s/corpus %s/models --report %s/report >/dev/null", root, root, root);

    /* ---- synth from that sequence's trace, --emotion auto */
    EfTrace *tr = ef_trace_new(ob->n);
    for (int t = 0; t < ob->n; t++) {
        tr->frame[t] = t + 1;
        tr->time[t] = t / 25.0;
        tr->e[t] = ob->x[t * EF_OBS_DIM];
        tr->a[t] = ob->x[t * EF_OBS_DIM + 1];
    }
    ef_test_format(path, sizeof path, "%s/trace.csv", root);
    assert_int_equal(ef_trace_write(path, tr), 0);
    ef_test_format(out, sizeof out, "%s/out.fap", root);
    ef_test_format(cmd, sizeof cmd, "%s synth %s/models --emotion auto --trace %s -o %s --obs %s/out.csv >%s/synth.txt",
             EF_EMOFAP_BIN, root, path, out, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    EfFapSeq *fs = NULL;
    assert_int_equal(ef_fap_read(out, &fs), 0);
    assert_int_equal(fs->n_frames, ob->n);
    assert_true(fabs(fs->fps - 25.0) < 1e-6);
    /* the models and the curve, for the in-process estimate below */
    EfModelSet *ms = ef_modelset_read(strcat(strcpy(path, root), "/models"));
    assert_non_null(ms);
    const int mi = ef_modelset_find(ms, emo);
    assert_true(mi >= 0);
    double *ea = malloc(sizeof(double) * ob->n * 2), *est = malloc(sizeof(double) * ob->n * 12);
    for (int t = 0; t < ob->n; t++) {
        ea[2 * t] = tr->e[t];
        ea[2 * t + 1] = tr->a[t];
    }
    ef_test_format(path, sizeof path, "%s/synth.txt", root);
    txt = slurp(path);
    char want[64];
    snprintf(want, sizeof want, " %s\n", emo);
    assert_non_null(strstr(txt, "emotion auto,"));
    assert_non_null(strstr(txt, want)); /* auto found the true emotion's stretch (synth/run.h: tested in test_segment) */
    free(txt);
    /* --emotion E: the estimate in-process under that model, rounded as the file stores it */
    ef_fap_free(fs);
    fs = NULL;
    ef_test_format(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s --force >%s/synth.txt", EF_EMOFAP_BIN,
         root, emo, root, out, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    assert_int_equal(ef_fap_read(out, &fs), 0);
    assert_int_equal(ef_synth_estimate(ms->models[mi], ea, ob->n, NULL, est, NULL, NULL), 0);
    for (int t = 0; t < ob->n; t++)
        for (int k = 0; k < 12; k++) {
            const int id12 = ef_obs_fap_ids[k];
            assert_int_equal(fs->mask[t * EF_FAP_COUNT + id12 - 1], 1);
            assert_int_equal(fs->value[t * EF_FAP_COUNT + id12 - 1], (int)nearbyint(est[t * 12 + k]));
        }
    assert_int_equal(fs->mask[0], 0); /* FAP 1 (viseme) is not written */
    /* online mode runs and writes the same number of frames */
    ef_test_format(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s/online.fap --online 4 >/dev/null",
             EF_EMOFAP_BIN, root, emo, root, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    EfFapSeq *fo = NULL;
    ef_test_format(path, sizeof path, "%s/online.fap", root);
    assert_int_equal(ef_fap_read(path, &fo), 0);
    assert_int_equal(fo->n_frames, ob->n);
    ef_fap_free(fo);
    /* an existing -o or --obs is replaced only with --force (issue 21: synth -o overwrote
     * silently); the refused run leaves the file byte for byte as it was */
    {
        ef_test_emofap_keeps(out, 2, "exists (--force replaces it)",
                             "synth %s/models --emotion %s --trace %s/trace.csv -o %s --online 4", root, emo, root, out);
        ef_test_format(path, sizeof path, "%s/synth.txt", root); /* an existing --obs, a new -o */
        ef_test_emofap_expect(2, "--obs:", "synth %s/models --emotion %s --trace %s/trace.csv -o %s/new.fap --obs %s",
                              root, emo, root, root, path);
        ef_test_format(path, sizeof path, "%s/new.fap", root);
        assert_false(ef_is_file(path));
        ef_test_format(cmd, sizeof cmd, "%s synth %s/models --emotion %s --trace %s/trace.csv -o %s --online 4 --force >/dev/null",
             EF_EMOFAP_BIN, root, emo, root, out);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    }
    /* a trace with a gap in its frame column (frames 6..15 cleared, as the annotator leaves
     * them): one FAP frame per frame of the span, at the trace's true rate, the gap
     * interpolated with a warning (it used to write n - 10 frames at 25 (n - 11) / (n - 1) fps) */
    assert_true(ob->n > 20);
    {
        EfTrace *gap = ef_trace_new(ob->n - 10);
        for (int t = 0, k = 0; t < ob->n; t++)
            if (t < 5 || t >= 15) {
                gap->frame[k] = tr->frame[t];
                gap->time[k] = tr->time[t];
                gap->e[k] = tr->e[t];
                gap->a[k++] = tr->a[t];
            }
        ef_test_format(path, sizeof path, "%s/gap.csv", root);
        assert_int_equal(ef_trace_write(path, gap), 0);
        ef_trace_free(gap);
        ef_test_emofap_expect(0, "10 frame(s) missing between frames 1 and",
                              "synth %s/models --emotion %s --trace %s -o %s/gap.fap --obs %s/gap.obs.csv >/dev/null", root,
                              emo, path, root, root);
        ef_test_format(path, sizeof path, "%s/gap.fap", root);
        assert_int_equal(ef_fap_read(path, &fo), 0);
        assert_int_equal(fo->n_frames, ob->n);
        assert_true(fabs(fo->fps - 25.0) < 1e-6);
        ef_fap_free(fo);
        EfObs *go = NULL;
        ef_test_format(path, sizeof path, "%s/gap.obs.csv", root);
        assert_int_equal(ef_obs_read(path, &go), 0);
        assert_int_equal(go->n, ob->n);
        for (int t = 0; t < go->n; t++) assert_int_equal(go->frame[t], t + 1);
        ef_obs_free(go);
    }

    /* ---- errors: exit 2, the message names what is wrong, no output */
    ef_test_format(path, sizeof path, "%s/x.fap", root);
    ef_test_emofap_refused("fear", path, "synth %s/models --emotion fear --trace %s/trace.csv -o %s", root, root, path);
    ef_test_format(path, sizeof path, "%s/bad.csv", root);
    ef_test_write(path, "frame,time,evaluation,activation\n1,0,0.1,0.2\n2,0.04,zero,0.2\n");
    ef_test_emofap_expect(2, "bad.csv:3", "synth %s/models --emotion %s --trace %s -o %s/x.fap", root, emo, path, root);
    ef_test_emofap_expect(2, "delta", "synth %s/models --emotion %s --trace %s/trace.csv -o %s/x.fap --method mlpg",
                          root, emo, root, root);
    ef_test_emofap_expect(2, "viterbi", "synth %s/models --emotion %s --trace %s/trace.csv -o %s/x.fap --method viterbi",
                          root, emo, root, root);
    ef_test_emofap_expect(2, "--method",
                          "synth %s/models --emotion %s --trace %s/trace.csv -o %s/x.fap --online 2 --method nbest", root,
                          emo, root, root);
    ef_test_format(cmd, sizeof cmd, "%s synth --help >/dev/null", EF_EMOFAP_BIN);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    ef_test_emofap_expect(2, "nomodels", "eval %s/corpus %s/nomodels", root, root);

    /* ---- render the synthesized FAPs on a real face */
    const char *data = ef_test_shared_data();
    if (data) {
        char face[1024], pts[1024], q[1024];
        snprintf(face, sizeof face, "%s/faces/frl-london/smiling/001_08.jpg", data);
        snprintf(pts, sizeof pts, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data);
        /* the first 6 frames only (PNG writing is slow) */
        EfFapSeq *short_fs = ef_fap_new(6, fs->fps, "short");
        memcpy(short_fs->mask, fs->mask, 6 * EF_FAP_COUNT);
        memcpy(short_fs->value, fs->value, 6 * EF_FAP_COUNT * sizeof(int));
        ef_test_format(out, sizeof out, "%s/short.fap", root);
        assert_int_equal(ef_fap_write(out, short_fs), 0);
        ef_fap_free(short_fs);
        ef_test_format(cmd, sizeof cmd, "%s render --face %s --landmarks %s --fap %s -o %s/frames --map none >/dev/null",
                 EF_EMOFAP_BIN, face, pts, out, root);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
        char **names = NULL;
        int n = 0;
        ef_test_format(path, sizeof path, "%s/frames", root);
        assert_int_equal(ef_list_dir(path, ".png", &names, &n), 0);
        assert_int_equal(n, 6);
        ef_free_names(names, n);
        ef_test_format(cmd, sizeof cmd,
                 "%s render --face %s --landmarks %s --fap %s -o %s/sbs.mp4 --side-by-side %s/frames --original-fap %s "
                 ">/dev/null",
                 EF_EMOFAP_BIN, face, pts, out, root, root, out);
        assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
        ef_test_format(path, sizeof path, "%s/sbs.mp4", root);
        assert_true(ef_is_file(path));
        /* the video decodes: 6 frames of original | synthesized over the curves */
        EfCvVideo *vid = ef_cv_video_open(path);
        assert_non_null(vid);
        assert_int_equal(ef_cv_video_width(vid), 2 * 675);
        assert_true(ef_cv_video_height(vid) > 675);
        uint8_t *rgb = malloc((size_t)ef_cv_video_width(vid) * ef_cv_video_height(vid) * 3);
        int nfr = 0;
        while (ef_cv_video_read_rgb(vid, rgb) == 1) nfr++;
        assert_int_equal(nfr, 6);
        free(rgb);
        ef_cv_video_close(vid);
        /* onto the existing video: refused without --force, the video byte for byte as it was
         * (issue 21: it was replaced silently); --force replaces it */
        {
            ef_test_emofap_keeps(path, 2, "exists (--force replaces it)", "render --face %s --landmarks %s --fap %s -o %s",
                                 face, pts, out, path);
            ef_test_format(cmd, sizeof cmd, "%s render --face %s --landmarks %s --fap %s -o %s --force >/dev/null", EF_EMOFAP_BIN, face,
                 pts, out, path);
            assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
        }
        /* into the existing non-empty folder: refused, nothing touched */
        ef_test_emofap_expect(2, "not empty", "render --face %s --landmarks %s --fap %s -o %s/frames",
                              face, pts, out, root);
        /* a landmark file with the wrong point count */
        ef_test_format(path, sizeof path, "%s/bad.pts", root);
        ef_test_write(path, "version: 1\nn_points: 2\n{\n1 2\n3 4\n}\n");
        ef_test_format(q, sizeof q, "%s/y.mp4", root);
        ef_test_emofap_refused("bad.pts", q, "render --face %s --landmarks %s --fap %s -o %s", face, path, out, q);
        /* a video extension OpenCV is not asked to write: refused (it used to become a folder) */
        ef_test_format(q, sizeof q, "%s/z.mkv", root);
        ef_test_emofap_refused("z.mkv", q, "render --face %s --landmarks %s --fap %s -o %s", face, pts, out, q);
        /* an image's name for the folder of frames (-o out.png): refused, suggesting a folder name */
        ef_test_format(q, sizeof q, "%s/out.png", root);
        ef_test_emofap_refused("give a folder name", q, "render --face %s --landmarks %s --fap %s -o %s --force", face,
                               pts, out, q);
        /* a FAP file whose masks set none of the 12 FAPs: nothing to animate */
        EfFapSeq *nf = ef_fap_new(3, 25, "none");
        for (int t = 0; t < 3; t++) nf->mask[(size_t)t * EF_FAP_COUNT + 5] = 1; /* FAP 6 only */
        ef_test_format(path, sizeof path, "%s/nofap.fap", root);
        assert_int_equal(ef_fap_write(path, nf), 0);
        ef_fap_free(nf);
        ef_test_format(q, sizeof q, "%s/w", root);
        ef_test_emofap_refused("nofap.fap", q, "render --face %s --landmarks %s --fap %s -o %s", face, pts, path, q);
    }
    ef_modelset_free(ms);
    ef_trace_free(tr);
    ef_fap_free(fs);
    ef_obs_free(ob);
    free(ea);
    free(est);
    ef_remove_tree(root);
}

/* One FAP clamp rule for both outputs of `emofap synth` (issue 15): a model whose FAP means lie
 * beyond +-100000 FAPU drives the estimate past the clamp; the --obs CSV and the .fap must hold
 * the same clamped values there (+-100000 exactly), and agree to the .fap's rounding elsewhere.
 * The unclamped estimate, computed here in-process, shows that the clamp was needed. */
EF_TEST(test_synth_obs_and_fap_share_the_clamp)
{
    g_rng = 0x403ec78f4e7e1d8eull; /* its draws of the one-file order (synth_util.h) */
    const char *root = ef_test_tmpdir("synth-clamp");
    char models[600], path[1024], fap_path[700], obs_path[700], cmd[4096], err[4096];
    snprintf(models, sizeof models, "%.500s/models", root);
    assert_int_equal(ef_mkdirs(models), 0);
    EfSsdbn *m = random_model(3, 2, 2, 12, 0, 0);
    assert_int_equal(ef_ssdbn_set_emotion(m, "happy"), 0);
    /* FAP 0 far above the clamp, FAP 1 far below, FAP 2 crossing it from state to state */
    for (int j = 0; j < 3; j++)
        for (int k = 0; k < 2; k++) {
            double mu[12], cv[12];
            memcpy(mu, ef_ssdbn_mean(m, 1, j, k), sizeof mu);
            memcpy(cv, ef_ssdbn_cov(m, 1, j, k), sizeof cv);
            mu[0] = 250000 + 1000 * j;
            mu[1] = -400000 - 1000 * k;
            mu[2] = 60000 + 45000 * j;
            ef_ssdbn_set_gaussian(m, 1, j, k, mu, cv);
        }
    snprintf(path, sizeof path, "%s/happy.ssdbn", models);
    assert_int_equal(ef_ssdbn_write(m, path), 0);
    const int T = 40;
    EfTrace *tr = ef_trace_new(T);
    double *ea = malloc(sizeof(double) * T * 2), *est = malloc(sizeof(double) * T * 12);
    for (int t = 0; t < T; t++) {
        tr->frame[t] = t + 1;
        tr->time[t] = t / 25.0;
        tr->e[t] = ea[2 * t] = 0.6 * t / (T - 1.0) - 0.2;
        tr->a[t] = ea[2 * t + 1] = 0.3 * sin(0.2 * t);
    }
    snprintf(path, sizeof path, "%.500s/trace.csv", root);
    assert_int_equal(ef_trace_write(path, tr), 0);
    snprintf(fap_path, sizeof fap_path, "%.500s/out.fap", root);
    snprintf(obs_path, sizeof obs_path, "%.500s/out.csv", root);
    ef_test_format(cmd, sizeof cmd, "%s synth %s --emotion happy --trace %s -o %s --obs %s >/dev/null", EF_EMOFAP_BIN, models, path,
         fap_path, obs_path);
    if (ef_test_run(cmd, err, sizeof err) != 0) fail_msg("%s", err);
    /* the estimate without any clamp: beyond +-100000 for FAPs 0 and 1 in every frame */
    assert_int_equal(ef_synth_estimate(m, ea, T, NULL, est, NULL, NULL), 0);
    int above = 0, below = 0, inside = 0;
    for (int t = 0; t < T; t++) {
        above += est[t * 12] > 100000;
        below += est[t * 12 + 1] < -100000;
        inside += fabs(est[t * 12 + 2]) < 100000;
    }
    assert_int_equal(above, T);
    assert_int_equal(below, T);
    EfFapSeq *fs = NULL;
    EfObs *ob = NULL;
    assert_int_equal(ef_fap_read(fap_path, &fs), 0);
    assert_int_equal(ef_obs_read(obs_path, &ob), 0);
    assert_int_equal(fs->n_frames, T);
    assert_int_equal(ob->n, T);
    int clamped = 0;
    for (int t = 0; t < T; t++)
        for (int k = 0; k < 12; k++) {
            const double e = est[t * 12 + k];
            const double want = e > 100000 ? 100000 : e < -100000 ? -100000 : e; /* the rule, independently */
            const double o = ob->x[(size_t)t * EF_OBS_DIM + 2 + k];
            const int f = fs->value[(size_t)t * EF_FAP_COUNT + ef_obs_fap_ids[k] - 1];
            if (fabs(e) > 100000) {
                clamped++;
                if (o != want || f != (int)want) fail_msg("frame %d FAP %d: estimate %.3f, obs %.3f, fap %d", t, k, e, o, f);
            } else {
                assert_true(fabs(o - e) <= 1e-6 * (1 + fabs(e))); /* the CSV keeps the fraction */
                assert_true(fabs(f - o) <= 0.5);
            }
        }
    fprintf(stderr, "synth clamp: %d of %d values beyond +-100000 FAPU, clamped alike in .fap and --obs (%d of FAP 2 inside)\n",
            clamped, T * 12, inside);
    assert_true(clamped >= 2 * T);
    /* a .fap that cannot be written: the earlier --obs file stays as it was (before, the new
     * one had replaced it and was then removed: the old one lost), no temporary is left */
    ef_test_emofap_keeps(obs_path, -1, NULL, "synth %s --emotion happy --trace %s -o %.500s/no/such/dir/x.fap --obs %s",
                         models, path, root, obs_path);
    DIR *d = opendir(root);
    assert_non_null(d);
    for (struct dirent *e; (e = readdir(d)) != NULL;)
        if (strstr(e->d_name, ".synth-") || strstr(e->d_name, ".tmp-")) fail_msg("leftover %s", e->d_name);
    closedir(d);
    ef_fap_free(fs);
    ef_obs_free(ob);
    ef_trace_free(tr);
    ef_ssdbn_free(m);
    free(ea);
    free(est);
    ef_remove_tree(root);
}

/* synth --emotion NAME needs NAME's model only: another emotion's broken file is a warning
 * naming it (file:line), and the result is that of the folder without it; --emotion auto needs
 * every model and refuses the folder, naming the file. */
EF_TEST(test_synth_one_emotion_skips_a_broken_model)
{
    const char *root = ef_test_tmpdir("synth-broken");
    char models[600], alone[600], path[1024], cmd[4096], err[4096];
    snprintf(models, sizeof models, "%.500s/models", root);
    snprintf(alone, sizeof alone, "%.500s/alone", root);
    assert_int_equal(ef_mkdirs(models), 0);
    assert_int_equal(ef_mkdirs(alone), 0);
    EfSsdbn *m = random_model(3, 2, 2, 12, 0, 0);
    assert_int_equal(ef_ssdbn_set_emotion(m, "happy"), 0);
    snprintf(path, sizeof path, "%s/happy.ssdbn", models);
    assert_int_equal(ef_ssdbn_write(m, path), 0);
    snprintf(path, sizeof path, "%s/happy.ssdbn", alone);
    assert_int_equal(ef_ssdbn_write(m, path), 0);
    ef_ssdbn_free(m);
    snprintf(path, sizeof path, "%s/anger.ssdbn", models);
    ef_test_write(path, "emofap-ssdbn 1\nemotion anger\nstates 4\nend_last 2\n");
    EfTrace *tr = ef_trace_new(30);
    for (int t = 0; t < 30; t++) tr->frame[t] = t + 1, tr->time[t] = t / 25.0, tr->e[t] = 0.5, tr->a[t] = 0.02 * t;
    snprintf(path, sizeof path, "%.500s/trace.csv", root);
    assert_int_equal(ef_trace_write(path, tr), 0);
    ef_trace_free(tr);
    ef_test_format(cmd, sizeof cmd, "%s synth %s --emotion happy --trace %s -o %.500s/a.fap >/dev/null", EF_EMOFAP_BIN, models, path, root);
    if (ef_test_run(cmd, err, sizeof err) != 0) fail_msg("%s", err);
    assert_non_null(strstr(err, "anger.ssdbn:4"));
    assert_non_null(strstr(err, "left out of the set"));
    ef_test_format(cmd, sizeof cmd, "%s synth %s --emotion happy --trace %s -o %.500s/b.fap >/dev/null", EF_EMOFAP_BIN, alone, path, root);
    if (ef_test_run(cmd, err, sizeof err) != 0) fail_msg("%s", err);
    size_t na = 0, nb = 0;
    char pa[700], pb[700];
    snprintf(pa, sizeof pa, "%.500s/a.fap", root);
    snprintf(pb, sizeof pb, "%.500s/b.fap", root);
    char *a = ef_read_file(pa, 1 << 24, &na), *b = ef_read_file(pb, 1 << 24, &nb);
    assert_non_null(a);
    assert_non_null(b);
    assert_true(na == nb && memcmp(a, b, na) == 0);
    free(a);
    free(b);
    /* the broken emotion itself, and auto: exit 2 naming the file */
    assert_int_equal(ef_test_emofap(err, sizeof err, "synth %s --emotion anger --trace %s -o %.500s/c.fap", models, path, root), 2);
    assert_non_null(strstr(err, "no model 'anger'"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "synth %s --emotion auto --trace %s -o %.500s/c.fap", models, path, root), 2);
    assert_non_null(strstr(err, "anger.ssdbn:4"));
    snprintf(pa, sizeof pa, "%.500s/c.fap", root);
    assert_false(ef_is_file(pa));
    ef_remove_tree(root);
}

EF_TEST_MAIN(test_cli_synth_eval_render, test_synth_obs_and_fap_share_the_clamp,
             test_synth_one_emotion_skips_a_broken_model)
