/* Tests of synth/run.h (the synthesis-from-a-trace workflow; the composite it calls is tested in
 * test_segment.c): the workflow equals the estimator it calls, a one-model set equals the
 * bidirectional chain, ef_synth_trace_file writes both files or neither. */
#include "tests/segment_util.h"

/* One model: ef_synth_run is ef_synth_estimate_ws (bit for bit) offline and the online loop
 * online; a one-model set under EF_SYNTH_AUTO is that model's bidirectional chain (to 1e-9). */
static void test_run_equals_the_estimators(void **state)
{
    (void)state;
    const char *names[1] = {"joy"};
    EfSsdbn *models[1] = {clear_model(0.7, 0.4, 80)};
    EfModelSet *ms = set_of(1, names, models);
    enum { T = 90 };
    double ea[2 * T], fap[12 * T];
    for (int t = 0; t < T; t++) {
        const double b = ramp((t - 20) / 15.0) * (1 - ramp((t - 60) / 15.0));
        ea[2 * t] = 0.7 * b + 0.02 * nrand();
        ea[2 * t + 1] = 0.4 * b + 0.02 * nrand();
    }
    EfSynthRunOpts o;
    ef_synth_run_opts_default(&o);
    o.model = 0;
    EfSynthRun r;
    assert_int_equal(ef_synth_run(NULL, ms, ea, T, &o, &r), 0);
    assert_int_equal(ef_synth_estimate(ms->models[0], ea, T, &o.synth, fap, NULL, NULL), 0);
    assert_memory_equal(r.fap, fap, sizeof fap);
    assert_int_equal(r.n_seg, 1);
    assert_int_equal(r.seg[0].model, 0);
    ef_synth_run_free(&r);
    o.online_lag = 2;
    assert_int_equal(ef_synth_run(NULL, ms, ea, T, &o, &r), 0);
    EfSynthOnline *on = ef_synth_online_new(ms->models[0], 2, 3);
    int f, n = 0;
    double v[12];
    for (int t = 0; t < T; t++)
        if (ef_synth_online_push(on, ea + 2 * t, v, &f) == 1) assert_memory_equal(r.fap + f * 12, v, sizeof v), n++;
    while (ef_synth_online_flush(on, v, &f) == 1) assert_memory_equal(r.fap + f * 12, v, sizeof v), n++;
    assert_int_equal(n, T);
    ef_synth_online_free(on);
    ef_synth_run_free(&r);
    /* auto with one model: the bidirectional chain */
    ef_synth_run_opts_default(&o);
    assert_int_equal(ef_synth_run(NULL, ms, ea, T, &o, &r), 0);
    EfSynthOpts so;
    ef_synth_opts_default(&so);
    so.topology = EF_SYNTH_TOPO_BIDIR;
    assert_int_equal(ef_synth_estimate(ms->models[0], ea, T, &so, fap, NULL, NULL), 0);
    double d = 0;
    for (int i = 0; i < 12 * T; i++) d = fmax(d, fabs(r.fap[i] - fap[i]));
    fprintf(stderr, "one-model composite vs its bidirectional chain: %.3g FAPU at most (%d segments)\n", d, r.n_seg);
    assert_true(d < 1e-6);
    assert_true(r.n_seg == 3 && r.seg[1].model == 0);
    ef_synth_run_free(&r);
    /* bad choices */
    o.model = 3;
    assert_int_equal(ef_synth_run(NULL, ms, ea, T, &o, &r), EF_ERR_RANGE);
    assert_null(r.fap);
    ef_modelset_free(ms);
}

/* ef_synth_trace_file: the .fap and the observation CSV with each frame's label; a .fap that
 * cannot be written leaves the earlier observation file as it was and no temporary. */
static void test_trace_file(void **state)
{
    (void)state;
    const char *names[2] = {"joy", "gloom"};
    EfSsdbn *models[2] = {clear_model(0.7, 0.4, 80), clear_model(-0.7, -0.4, -80)};
    EfModelSet *ms = set_of(2, names, models);
    const char *dir = ef_test_tmpdir("segment-trace");
    char tp[600], fp[600], op[600];
    snprintf(tp, sizeof tp, "%.500s/t.csv", dir);
    snprintf(fp, sizeof fp, "%.500s/o.fap", dir);
    snprintf(op, sizeof op, "%.500s/o.csv", dir);
    enum { T = 100 };
    EfTrace *tr = ef_trace_new(T);
    for (int t = 0; t < T; t++) {
        const double b = ramp((t - 10) / 10.0) * (1 - ramp((t - 35) / 10.0)), c = ramp((t - 60) / 10.0);
        tr->frame[t] = t + 1;
        tr->time[t] = t / 30.0;
        tr->e[t] = 0.7 * b - 0.7 * c;
        tr->a[t] = 0.4 * b - 0.4 * c;
    }
    assert_int_equal(ef_trace_write(tp, tr), 0);
    EfSynthRun r;
    assert_int_equal(ef_synth_trace_file(ms, tp, NULL, 0, fp, op, &r), 0);
    EfFapSeq *fs = NULL;
    EfObs *ob = NULL;
    assert_int_equal(ef_fap_read(fp, &fs), 0);
    assert_int_equal(ef_obs_read(op, &ob), 0);
    assert_true(fabs(fs->fps - 30) < 1e-9);
    assert_string_equal(fs->name, "auto");
    assert_int_equal(ob->n, T);
    assert_non_null(ob->label);
    int seen_joy = 0, seen_gloom = 0;
    for (int t = 0; t < T; t++) {
        const char *want = ef_synth_label_name(ms, ef_synth_run_label(&r, t));
        assert_string_equal(ob->label + t * EF_OBS_LABEL, want);
        seen_joy += !strcmp(want, "joy");
        seen_gloom += !strcmp(want, "gloom");
        double f12[12];
        ef_fap_get12(fs, t, f12);
        for (int k = 0; k < 12; k++) {
            assert_true(fabs(ob->x[t * EF_OBS_DIM + 2 + k] - r.fap[t * 12 + k]) < 1e-9);
            assert_true(fabs(f12[k] - ef_fap_quantize(r.fap[t * 12 + k])) < 1e-9);
        }
    }
    assert_true(seen_joy > 20 && seen_gloom > 20);
    ef_synth_run_free(&r);
    /* the .fap cannot be written: the observation file stays, no temporary is left */
    size_t l0 = 0, l1 = 0;
    char *before = ef_read_file(op, 1 << 24, &l0), bad[700];
    snprintf(bad, sizeof bad, "%.500s/no/such/x.fap", dir);
    assert_true(ef_synth_trace_file(ms, tp, NULL, 0, bad, op, NULL) < 0);
    char *after = ef_read_file(op, 1 << 24, &l1);
    assert_true(l0 == l1 && !memcmp(before, after, l0));
    int nn = 0; /* t.csv o.fap o.csv, and no hidden temporary */
    DIR *dd = opendir(dir);
    assert_non_null(dd);
    for (struct dirent *e; (e = readdir(dd)) != NULL;) nn += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(dd);
    assert_int_equal(nn, 3);
    free(before);
    free(after);
    /* a trace without rows */
    FILE *f = fopen(tp, "w");
    fputs("frame,time,evaluation,activation\n", f);
    fclose(f);
    assert_true(ef_synth_trace_file(ms, tp, NULL, 0, fp, NULL, NULL) < 0);
    ef_fap_free(fs);
    ef_obs_free(ob);
    ef_trace_free(tr);
    ef_modelset_free(ms);
    ef_remove_tree(dir);
}

/* Models that do not join (trained with other options) are the models' fault: the error names
 * their folder, not the curve. */
static void test_mixed_models_name_their_folder(void **state)
{
    (void)state;
    const char *names[2] = {"joy", "gloom"};
    EfSsdbn *models[2] = {clear_model(0.7, 0.4, 80), ef_ssdbn_new(2, 1, 2, 2, 12, 0, 0)};
    assert_non_null(models[1]);
    EfModelSet *ms = set_of(2, names, models);
    free(ms->paths[0]);
    ms->paths[0] = strdup("mixed-models/joy.ssdbn");
    char tp[600], fp[600];
    const char *dir = ef_test_tmpdir("segment-mixed");
    snprintf(tp, sizeof tp, "%.500s/t.csv", dir);
    snprintf(fp, sizeof fp, "%.500s/o.fap", dir);
    EfTrace *tr = ef_trace_new(20);
    for (int t = 0; t < 20; t++) tr->frame[t] = t + 1, tr->time[t] = t / 25.0, tr->e[t] = 0.5, tr->a[t] = 0.3;
    assert_int_equal(ef_trace_write(tp, tr), 0);
    assert_int_equal(ef_synth_trace_file(ms, tp, NULL, 0, fp, NULL, NULL), EF_ERR_USAGE);
    const char *msg = ef_error_message();
    fprintf(stderr, "mixed models: %s\n", msg);
    assert_true(!strncmp(msg, "mixed-models: ", 14));
    assert_non_null(strstr(msg, "differ in their FAP mixtures"));
    assert_null(strstr(msg, "t.csv"));
    assert_false(ef_is_file(fp));
    ef_trace_free(tr);
    ef_modelset_free(ms);
    ef_remove_tree(dir);
}

EF_TEST_MAIN(test_run_equals_the_estimators, test_trace_file, test_mixed_models_name_their_folder)
