/* Tests for fapgen on corpora (fapgen/fapgen_corpus.c): the corpus driver, the fapgen/fapmap
 * commands, lag and fusion, the neutral choice, and real-data checks on ../shared/data. */
#include "tests/fapgen_util.h"

/* ROOT/seq/SEQ/obs.csv as fapgen wrote it, checked to hold n frames (ef_obs_free it). */
static EfObs *read_obs(const char *root, const char *seq, int n)
{
    char path[1200];
    EfObs *o = NULL;
    snprintf(path, sizeof path, "%s/seq/%s/obs.csv", root, seq);
    assert_int_equal(ef_obs_read(path, &o), 0);
    assert_int_equal(o->n, n);
    return o;
}

static void check_seq_a_outputs(const char *root, int both_raters)
{
    char path[1024];
    Expect ex[32];
    int nex;
    EfShape e;
    make_expression(&e, ex, &nex);
    EfFapSeq *fs = NULL;
    snprintf(path, sizeof path, "%s/seq/a/faps.fap", root);
    assert_int_equal(ef_fap_read(path, &fs), 0);
    assert_int_equal(fs->n_frames, 5);
    assert_true(fs->fps == 25.0);
    assert_string_equal(fs->name, "a");
    for (int t = 0; t < 5; t++)
        for (int id = 1; id <= EF_FAP_COUNT; id++) {
            assert_int_equal(fs->mask[t * EF_FAP_COUNT + id - 1], ef_fapgen_fap_def(id) != NULL);
            double want = t / 4.0 * expected_of(ex, nex, id);
            if (ef_fapgen_fap_def(id)) assert_true(fabs(fs->value[t * EF_FAP_COUNT + id - 1] - want) <= 0.5 + 0.1);
        }
    /* written again from what was read, the file is byte-identical */
    char copy[1100];
    snprintf(copy, sizeof copy, "%s/seq/a/copy.fap", root);
    assert_int_equal(ef_fap_write(copy, fs), 0);
    ef_fap_free(fs);
    size_t l1, l2len;
    char *text = ef_read_file(path, 1 << 20, &l1);
    char *text2 = ef_read_file(copy, 1 << 20, &l2len);
    assert_non_null(text);
    assert_non_null(text2);
    /* fapgen's faps.fap ends with the pair record naming obs.csv and obs.fusion with their
     * hashes (core/fapobs.h) */
    char *rec = strstr(text, "# emofap-pair obs.csv ");
    assert_non_null(rec);
    assert_int_equal(strlen(rec), strlen("# emofap-pair obs.csv ") + 17 + strlen("obs.fusion ") + 17);
    assert_non_null(strstr(rec, " obs.fusion "));
    l1 = (size_t)(rec - text);
    assert_int_equal(l1, l2len);
    assert_memory_equal(text, text2, l1);
    free(text2);
    unlink(copy);
    /* the file follows the format: header, then 68 flags and frame + values per frame */
    assert_memory_equal(text, "2.1 a 25 5\n", 11);
    const char *l2 = text + 11;
    int flags = 0;
    for (const char *p = l2; *p && *p != '\n'; p++)
        if (*p == '0' || *p == '1') flags++;
    assert_int_equal(flags, 68);
    assert_non_null(strstr(text, "\n0 "));
    free(text);
    EfObs *o = read_obs(root, "a", 5);
    for (int t = 0; t < 5; t++) {
        double time = t / 25.0;
        assert_int_equal(o->frame[t], t + 1);
        double e2 = time <= 0.16 ? 0.2 + 2 * time : 0.52;
        double we = both_raters ? 0.5 * (time + e2) : time;
        double wa = both_raters ? 0.5 * (-time + 0.1) : -time;
        assert_true(fabs(o->x[t * EF_OBS_DIM + 0] - we) < 1e-9);
        assert_true(fabs(o->x[t * EF_OBS_DIM + 1] - wa) < 1e-9);
        for (int k = 0; k < 12; k++) {
            double want = t / 4.0 * expected_of(ex, nex, ef_obs_fap_ids[k]);
            /* fractional; exact up to the 3-decimal rounding of the .pts coordinates */
            assert_true(fabs(o->x[t * EF_OBS_DIM + 2 + k] - want) < 0.1);
        }
    }
    ef_obs_free(o);
}

EF_TEST(test_corpus_driver)
{
    const char *root = make_test_corpus();
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    EfFapgenOptions o;
    options_2d(&o);
    EfFapgenSeqResult r;
    assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_int_equal(r.wrote_fap, 1);
    assert_int_equal(r.wrote_obs, 1);
    assert_int_equal(r.n_raters, 2);
    check_seq_a_outputs(root, 1);
    o.rater = "r1";
    assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_int_equal(r.n_raters, 1);
    check_seq_a_outputs(root, 0);
    o.rater = "nobody";
    assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_int_equal(r.wrote_obs, 0);
    assert_non_null(strstr(r.note, "trace.nobody.csv"));
    /* the obs.csv of the earlier run no longer matches the new faps.fap: removed, and said */
    {
        char op[1024];
        snprintf(op, sizeof op, "%s/seq/a/obs.csv", root);
        assert_false(ef_is_file(op));
        assert_non_null(strstr(r.note, "stale obs.csv"));
        assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
        assert_null(strstr(r.note, "stale"));   /* nothing left to remove the second time */
    }
    o.rater = NULL;
    assert_int_equal(ef_fapgen_corpus_seq(c, "b", &o, &r), 0);
    assert_int_equal(r.wrote_fap, 1);
    assert_int_equal(r.wrote_obs, 0);
    assert_int_equal(ef_fapgen_corpus_seq(c, "c", &o, &r), 0);
    assert_int_equal(r.wrote_fap, 0);
    assert_non_null(strstr(r.note, "no .pts"));
    o.neutral_frame = 9;
    assert_int_not_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_non_null(strstr(ef_error_message(), "neutral frame 9"));
    /* map rows: 4 non-neutral frames from each of a and b, c skipped */
    o.neutral_frame = 0;
    EfFapgenRows rows = {0};
    int ns, nk;
    assert_int_equal(ef_fapgen_rows_add_corpus(&rows, c, &o, &ns, &nk), 0);
    assert_int_equal(rows.n, 8);
    assert_int_equal(ns, 2);
    assert_int_equal(nk, 1);
    ef_fapgen_rows_free(&rows);
    /* a degenerate neutral face (every point at one place) is an error naming the frame */
    {
        char np[1024];
        snprintf(np, sizeof np, "%s/seq/b/landmarks/000002.pts", root);
        char *keep = ef_read_file(np, 1 << 20, NULL);
        assert_non_null(keep);
        EfShape z;
        for (int i = 0; i < EF_SHAPE_N; i++) z.x[i] = z.y[i] = 5.0;
        assert_int_equal(ef_pts_write(np, &z), 0);
        o.neutral_frame = 2;
        /* all points at one place: bad input (exit 2) naming the file */
        assert_int_equal(ef_fapgen_corpus_seq(c, "b", &o, &r), EF_ERR_FORMAT);
        assert_non_null(strstr(ef_error_message(), "landmarks/000002.pts: all 68 points coincide"));
        o.neutral_frame = 0;
        ef_test_write(np, keep);
        free(keep);
    }
    /* a broken landmark file is an error naming it */
    expect_format_error(c, &o, root, "b", "landmarks/000003.pts", "version: 1\nn_points: 68\n{\n1 2\n}\n", "000003.pts");
    ef_corpus_free(c);
}

EF_TEST(test_cli_fapgen_and_fapmap)
{
    const char *root = make_test_corpus();
    char cmd[4096], err[4096];
    /* the defaults (pose3d, median neutral, median3): FAPs 48-50 in the mask */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s > /dev/null", root), 0);
    {
        char fp[1024];
        snprintf(fp, sizeof fp, "%s/seq/a/faps.fap", root);
        EfFapSeq *f3 = NULL;
        assert_int_equal(ef_fap_read(fp, &f3), 0);
        for (int id = 48; id <= 50; id++) assert_int_equal(f3->mask[id - 1], 1);
        ef_fap_free(f3);
    }
    /* the 2-D pipeline of before, exact on the synthetic 2-D face */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --fuse mean --align similarity --filter none --neutral-median 1 > /dev/null", root), 0);
    check_seq_a_outputs(root, 1);
    char path[1024];
    snprintf(path, sizeof path, "%s/seq/b/faps.fap", root);
    assert_true(ef_is_file(path));
    snprintf(path, sizeof path, "%s/seq/b/obs.csv", root);
    assert_false(ef_is_file(path));
    snprintf(path, sizeof path, "%s/seq/b/faps.fap", root);
    char *bt = ef_read_file(path, 1 << 20, NULL);
    assert_non_null(bt);
    assert_memory_equal(bt, "2.1 b 30 5\n", 11); /* fps from seq/b/meta.txt */
    free(bt);
    snprintf(cmd, sizeof cmd, "EMOFAP_LOG=info %s fapgen %s --filter median3 > /dev/null", EF_EMOFAP_BIN, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    assert_non_null(strstr(err, "c: skipped"));
    assert_non_null(strstr(err, "b: no trace"));
    /* usage and input errors: exit 2 with a message */
    /* FAPs without a trace: a success with a warning (exit 0), as the help says */
    ef_test_emofap_expect(0, "obs.csv not written", "fapgen %s --seq b > /dev/null", root);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --seq c > /dev/null", root), 2);
    ef_test_emofap_expect(2, "zz", "fapgen %s --seq zz > /dev/null", root);
    ef_test_emofap_expect(2, "gauss", "fapgen %s --filter gauss > /dev/null", root);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --neutral 0 > /dev/null", root), 2);
    /* --neutral N and --neutral-median K name the neutral two ways: both is a usage error */
    ef_test_emofap_expect(2, "mutually exclusive", "fapgen %s --neutral 1 --neutral-median 3 > /dev/null", root);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen /nonexistent/corpus > /dev/null"), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen --help > /dev/null"), 0);
    /* the single-rater run of seq a */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --seq a --rater r1 --align similarity --filter none --neutral-median 1 > /dev/null", root), 0);
    check_seq_a_outputs(root, 0);
    /* fapmap */
    char map[1024];
    snprintf(map, sizeof map, "%s/m.fapmap", root);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapmap %s -o %s > /dev/null", root, map), 0);
    EfFapMap *m = NULL;
    assert_int_equal(ef_fapmap_read(map, &m), 0);
    assert_int_equal(ef_fapmap_train_frames(m), 10); /* a and b: 5 frames each against their median neutral */
    ef_fapmap_free(m);
    ef_test_emofap_expect(2, "-o", "fapmap %s > /dev/null", root);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapmap %s -o %s/x.fapmap --ridge -1 > /dev/null", root, root), 2);
    /* a pairs list with a bad line: exit 2 naming list:line, no output */
    snprintf(path, sizeof path, "%s/pairs.txt", root);
    ef_test_write(path, "# neutral expressive\nseq/a/landmarks/000001.pts seq/a/landmarks/000005.pts\nonly-one.pts\n");
    snprintf(map, sizeof map, "%s/y.fapmap", root);
    ef_test_emofap_refused("pairs.txt:3", map, "fapmap --pairs %s -o %s > /dev/null", path, map);
    ef_test_write(path, "# neutral expressive\nseq/a/landmarks/000001.pts seq/a/landmarks/000005.pts\n");
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapmap --pairs %s -o %s/y.fapmap > /dev/null", path, root), 0);
    assert_true(ef_is_file(map));
}

/* ---- real data ---- */

EF_TEST(test_london_smiles_give_positive_53_and_59)
{
    EF_TEST_REQUIRE_DATA(d);
    int n = 0, pos53 = 0, pos59 = 0, pos54 = 0, pos60 = 0;
    for (int id = 1; id <= 200; id++) {
        EfShape ns, ss;
        if (!london_smile(d, id, &ns, &ss)) continue;
        EfFapu u;
        double v[EF_FAP_COUNT];
        assert_int_equal(ef_fapgen_fapu(&ns, &u), 0);
        assert_int_equal(ef_fapgen_frame(&ns, &u, &ss, EF_FAPGEN_ALIGN_SIMILARITY, v, NULL), 0);
        n++;
        pos53 += v[53 - 1] > 0;
        pos59 += v[59 - 1] > 0;
        pos54 += v[54 - 1] > 0;
        pos60 += v[60 - 1] > 0;
    }
    fprintf(stderr, "London neutral -> smiling: %d pairs, FAP 53 > 0: %d, 59 > 0: %d, 54 > 0: %d, 60 > 0: %d\n", n, pos53,
            pos59, pos54, pos60);
    assert_true(n >= 100);
    assert_true(pos53 >= 0.85 * n);
    assert_true(pos59 >= 0.85 * n);
    assert_true(pos54 >= 0.8 * n);
    assert_true(pos60 >= 0.85 * n);
}

EF_TEST(test_video_smile_onset)
{
    EF_TEST_REQUIRE_DATA(d);
    EfShape *s;
    int *fr, n = load_single_face(d, &s, &fr);
    assert_int_equal(n, 72);
    double *v = malloc(sizeof(double) * n * EF_FAP_COUNT);
    assert_int_equal(ef_fapgen_sequence(s, n, 0, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    /* the last 10 frames are the smile apex: corners out and up on both sides */
    double m53 = 0, m54 = 0, m59 = 0, m60 = 0, first10 = 0;
    for (int t = n - 10; t < n; t++) {
        m53 += v[t * EF_FAP_COUNT + 52] / 10;
        m54 += v[t * EF_FAP_COUNT + 53] / 10;
        m59 += v[t * EF_FAP_COUNT + 58] / 10;
        m60 += v[t * EF_FAP_COUNT + 59] / 10;
    }
    for (int t = 0; t < 10; t++) first10 += fabs(v[t * EF_FAP_COUNT + 58]) / 10;
    fprintf(stderr, "single_face apex: FAP53 %.1f 54 %.1f 59 %.1f 60 %.1f; first 10 frames |59| %.1f\n", m53, m54, m59, m60,
            first10);
    assert_true(m53 > 20 && m54 > 20 && m59 > 100 && m60 > 100);
    assert_true(first10 < m59 / 4);
    free(v);
    free(s);
    free(fr);
}

/* Independent linear interpolation with held ends (the expected trace value at time x). */
static double lerp_held(const EfTrace *t, const double *v, double x)
{
    if (x <= t->time[0]) return v[0];
    for (int i = 1; i < t->n; i++)
        if (x <= t->time[i]) {
            double w = (x - t->time[i - 1]) / (t->time[i] - t->time[i - 1]);
            return v[i - 1] + w * (v[i] - v[i - 1]);
        }
    return v[t->n - 1];
}

/* fapgen --lag/--fuse on a 30 s sequence whose face follows a latent expression (an
 * expression every 3 s, of varying size) and three raters who trace it late by 0.6, 1.8 and
 * 3.2 s (the third noisy): each lag is found against the sequence's own FAP intensity within
 * one frame, the bad rater weighs least, obs.csv's E is the lag-corrected EWE, obs.fusion
 * records it; --lag none --fuse mean gives the plain mean of the raw traces. */
static double latent_k(double t)
{
    double k = 0;
    for (int i = 0; i < 10; i++) {
        const double c = 1.5 + 3.0 * i + 0.7 * sin(i * 1.7), w = 0.5 + 0.25 * (i % 3), u = (t - c) / w;
        k += (0.5 + 0.5 * ((i * 7) % 5) / 4.0) * exp(-0.5 * u * u);
    }
    return k;
}

EF_TEST(test_corpus_lag_and_fusion)
{
    static char root[700];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-lag"));
    const int n = 750; /* 30 s at 25 fps */
    EfCorpus *c = ef_test_corpus_one(root, "L", n);
    char path[1024];
    EfShape nf, ex;
    Expect exs[32];
    int nex;
    ef_test_make_face(&nf);
    make_expression(&ex, exs, &nex);
    for (int f = 1; f <= n; f++) {
        const double k = latent_k((f - 1) / 25.0);
        EfShape s;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            s.x[i] = nf.x[i] + k * (ex.x[i] - nf.x[i]);
            s.y[i] = nf.y[i] + k * (ex.y[i] - nf.y[i]);
        }
        snprintf(path, sizeof path, "%s/seq/L/landmarks/%06d.pts", root, f);
        assert_int_equal(ef_pts_write(path, &s), 0);
    }
    const double lags[3] = {0.6, 1.8, 3.2};
    const char *names[3] = {"ann", "ben", "cat"};
    uint64_t rs = 5;
    EfTrace *tr[3];
    for (int j = 0; j < 3; j++) {
        tr[j] = ef_trace_new(n);
        for (int f = 0; f < n; f++) {
            const double k = latent_k(f / 25.0 - lags[j]);
            const double noise = j == 2 ? 0.25 * ef_rng_normal(&rs) : 0.02 * ef_rng_normal(&rs);
            tr[j]->frame[f] = f + 1;
            tr[j]->time[f] = f / 25.0;
            tr[j]->e[f] = fmin(1, fmax(-1, 0.8 * k + noise));
            tr[j]->a[f] = fmin(1, fmax(-1, 0.4 * k + 0.5 * noise));
        }
        snprintf(path, sizeof path, "%s/seq/L/trace.%s.csv", root, names[j]);
        assert_int_equal(ef_trace_write(path, tr[j]), 0);
    }
    EfFapgenOptions o;
    options_2d(&o);
    o.traces.fuse = EF_RATERS_FUSE_EWE; /* the default */
    EfFapgenSeqResult r;
    assert_int_equal(ef_fapgen_corpus_seq(c, "L", &o, &r), 0);
    assert_int_equal(r.wrote_obs, 1);
    assert_int_equal(r.n_raters, 3);
    assert_non_null(strstr(r.fusion, "fuse=ewe lag=auto (face)"));
    EfRatersRecord rec;
    snprintf(path, sizeof path, "%s/seq/L/obs.fusion", root);
    assert_int_equal(ef_raters_record_read(path, &rec), 0);
    assert_int_equal(rec.lag_used, EF_RATERS_LAG_FACE);
    assert_int_equal(rec.k, 3);
    for (int j = 0; j < 3; j++) {
        assert_string_equal(rec.name[j], names[j]);
        if (fabs(rec.lag_s[j] - lags[j]) > 1.0 / 25 + 1e-6) fail_msg("%s: lag %.3f s, true %.3f s", names[j], rec.lag_s[j], lags[j]);
    }
    assert_true(rec.weight[2][0] < rec.weight[0][0] && rec.weight[2][0] < rec.weight[1][0]);
    /* obs.csv's E: the raters' E at t + their lag, EWE-weighted (the three are defined at every
     * frame but the last 3.2 s of cat's, where the others carry it) */
    EfObs *obs = NULL;
    snprintf(path, sizeof path, "%s/seq/L/obs.csv", root);
    assert_int_equal(ef_obs_read(path, &obs), 0);
    assert_int_equal(obs->n, n);
    for (int t = 100; t < 600; t += 37) {
        double s = 0, sw = 0;
        for (int j = 0; j < 3; j++) {
            const double x = t / 25.0 + rec.lag_s[j], u = x * 25.0;
            const int i = (int)floor(u);
            const double v = tr[j]->e[i] + (u - i) * (tr[j]->e[i + 1] - tr[j]->e[i]);
            s += rec.weight[j][0] * v;
            sw += rec.weight[j][0];
        }
        assert_true(fabs(obs->x[t * EF_OBS_DIM] - s / sw) < 1e-5); /* the record has 6 decimals */
    }
    ef_obs_free(obs);
    /* --lag none --fuse mean: the plain mean as traced */
    o.traces.fuse = EF_RATERS_FUSE_MEAN;
    o.traces.lag = EF_RATERS_LAG_NONE;
    assert_int_equal(ef_fapgen_corpus_seq(c, "L", &o, &r), 0);
    assert_non_null(strstr(r.fusion, "fuse=mean lag=none (none)"));
    assert_int_equal(ef_obs_read(path, &obs), 0);
    for (int t = 0; t < n; t += 41) {
        const double want = (tr[0]->e[t] + tr[1]->e[t] + tr[2]->e[t]) / 3;
        assert_true(fabs(obs->x[t * EF_OBS_DIM] - want) < 1e-9);
    }
    ef_obs_free(obs);
    /* a trace gone: obs.csv and obs.fusion removed together */
    o.rater = "nobody";
    assert_int_equal(ef_fapgen_corpus_seq(c, "L", &o, &r), 0);
    assert_false(ef_is_file(path));
    snprintf(path, sizeof path, "%s/seq/L/obs.fusion", root);
    assert_false(ef_is_file(path));
    for (int j = 0; j < 3; j++) ef_trace_free(tr[j]);
    ef_corpus_free(c);
    ef_remove_tree(root);
}

/* End to end on real data: the single_face dlib track (30 fps) as a corpus sequence, and the
 * two CARMA raters' 1 Hz ratings (another clip, used here only as two real traces at another
 * rate) as trace.AP.csv and trace.JG.csv: emofap fapgen --fuse mean writes 72 obs rows whose E
 * is the mean of the two raters interpolated at each frame's time (2.4 s: no lag). */
EF_TEST(test_real_corpus_end_to_end)
{
    EF_TEST_REQUIRE_DATA(d);
    char root[700], path[1200], target[1200], err[4096];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-real"));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    ef_test_corpus_put(c, "single_face", "happy", "test", 72);
    assert_int_equal(ef_corpus_save(c), 0);
    snprintf(path, sizeof path, "%s/seq/single_face", root);
    assert_int_equal(ef_mkdirs(path), 0);
    snprintf(path, sizeof path, "%s/seq/single_face/landmarks", root);
    snprintf(target, sizeof target, "%s/video/single_face.dlib68", d);
    assert_int_equal(symlink(target, path), 0);
    ef_test_writef("fps=30\n", "%s/seq/single_face/meta.txt", root);
    const char *raters[2] = {"AP", "JG"};
    EfTrace *tr[2];
    for (int k = 0; k < 2; k++) {
        snprintf(target, sizeof target, "%s/traces/carma/2F10_08_%s.csv", d, raters[k]);
        assert_int_equal(ef_carma_import(target, NULL, 1.0, &tr[k]), 0);
        snprintf(path, sizeof path, "%s/seq/single_face/trace.%s.csv", root, raters[k]);
        assert_int_equal(ef_trace_write(path, tr[k]), 0);
    }
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --filter median3 --fuse mean > /dev/null", root), 0);
    EfObs *o = read_obs(root, "single_face", 72);
    for (int t = 0; t < 72; t++) {
        double x = t / 30.0;
        double want = 0.5 * (lerp_held(tr[0], tr[0]->e, x) + lerp_held(tr[1], tr[1]->e, x));
        assert_int_equal(o->frame[t], t + 1);
        assert_true(fabs(o->x[t * EF_OBS_DIM] - want) < 1e-9);
        assert_true(fabs(o->x[t * EF_OBS_DIM + 1]) < 1e-12);
    }
    /* the smile is in the FAPs: FAP 53 and 59 (columns 9, 10) high over the last 10 frames */
    double m53 = 0, m59 = 0;
    for (int t = 62; t < 72; t++) {
        m53 += o->x[t * EF_OBS_DIM + 2 + 9] / 10;
        m59 += o->x[t * EF_OBS_DIM + 2 + 10] / 10;
    }
    assert_true(m53 > 100 && m59 > 100);
    EfFapSeq *fs = NULL;
    snprintf(path, sizeof path, "%s/seq/single_face/faps.fap", root);
    assert_int_equal(ef_fap_read(path, &fs), 0);
    assert_int_equal(fs->n_frames, 72);
    assert_true(fs->fps == 30.0);
    assert_int_equal(fs->value[71 * EF_FAP_COUNT + 52], (int)lround(o->x[71 * EF_OBS_DIM + 2 + 9])); /* .fap = rounded obs */
    ef_fap_free(fs);
    ef_obs_free(o);
    ef_trace_free(tr[0]);
    ef_trace_free(tr[1]);
    ef_corpus_free(c);
}

/* ---- the neutral frame (issue 21 item 2; fapgen/neutral.h) ---- */

/* Frame f (1-based) of a 60-frame clip at 25 fps: eyes closed in frames 1-8 (downcast), mouth
 * open in 9-12, then the neutral face with a smile growing from frame 13 on (closed mouth),
 * each frame in its own 2-D pose. */
static void neutral_clip_frame(int f, EfShape *out)
{
    EfShape s;
    ef_test_make_face(&s);
    if (f <= 8) {
        const int up[4] = {37, 38, 43, 44}, lo[4] = {41, 40, 47, 46};
        for (int j = 0; j < 4; j++) {
            const double m = 0.5 * (s.y[up[j]] + s.y[lo[j]]) + 4;
            s.y[up[j]] = m - 0.4;
            s.y[lo[j]] = m + 0.4;
        }
    } else if (f <= 12) {
        for (int i = 55; i <= 59; i++) s.y[i] += 15;
        for (int i = 65; i <= 67; i++) s.y[i] += 15;
    } else {
        const double k = (f - 13) / 47.0; /* the smile: corners out and up */
        s.x[48] -= 8 * k, s.y[48] -= 6 * k, s.x[60] -= 6 * k, s.y[60] -= 5 * k;
        s.x[54] += 8 * k, s.y[54] -= 6 * k, s.x[64] += 6 * k, s.y[64] -= 5 * k;
    }
    transform(&s, 0.01 * (f % 7) - 0.03, 2.0 + 0.01 * (f % 5), 0, 320 + f % 3, 240 - f % 4, out);
}

EF_TEST(test_neutral_choice)
{
    /* the features against a direct computation on the test face: eye width 30, lids 12 apart
     * (aspect ratio 0.4); inner lips 3 apart, mouth 50 wide (0.06) */
    EfShape face;
    ef_test_make_face(&face);
    double eye, mouth;
    ef_fapgen_neutral_features(&face, &eye, &mouth);
    assert_true(fabs(eye - 12.0 / 30.0) < 1e-12 && fabs(mouth - 3.0 / 50.0) < 1e-12);
    enum { N = 60 };
    EfShape sh[N];
    int fr[N];
    for (int t = 0; t < N; t++) {
        neutral_clip_frame(t + 1, &sh[t]);
        fr[t] = t + 1;
    }
    EfFapgenNeutral nt;
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, N, NULL, 25.0, 5, &nt), 0);
    fprintf(stderr, "neutral: %s\n", nt.text);
    /* not a closed-eye or open-mouth frame, and the least smile: the first open frames */
    assert_int_equal(nt.n_idx, 5);
    for (int j = 0; j < 5; j++) assert_true(nt.idx[j] >= 12 && nt.idx[j] <= 17);
    assert_int_equal(nt.n_eyes, 8);
    assert_int_equal(nt.n_mouth, 4);
    assert_non_null(strstr(nt.text, "eyes open, mouth closed"));
    /* the eyelid FAPs against it: 0 on the open frames; against the first frames' median (the
     * earlier default) they are off by the whole lid height on every open frame */
    double *v = malloc(sizeof *v * N * EF_FAP_COUNT);
    assert_non_null(v);
    assert_int_equal(ef_fapgen_sequence_neutral(sh, N, nt.idx, nt.n_idx, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    for (int t = 12; t < N; t++) assert_true(fabs(v[t * EF_FAP_COUNT + 18]) < 1 && fabs(v[t * EF_FAP_COUNT + 19]) < 1);
    assert_int_equal(ef_fapgen_sequence_ex(sh, N, 0, 5, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    assert_true(fabs(v[20 * EF_FAP_COUNT + 18]) > 100);
    free(v);
    /* occluded mouth points in frames 13-20: those are not candidates */
    unsigned char *occ = calloc((size_t)N * EF_SHAPE_N, 1);
    assert_non_null(occ);
    for (int t = 12; t < 20; t++) occ[(size_t)t * EF_SHAPE_N + 62] = 1;
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, N, occ, 25.0, 1, &nt), 0);
    assert_true(nt.idx[0] >= 20 && nt.n_occluded == 8);
    free(occ);
    /* none among the first 50: the stretch after them; none at all: refused, saying why */
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, 12, NULL, 25.0, 5, &nt), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "no frame qualifies"));
    assert_non_null(strstr(ef_error_message(), "eyes not open in 8, mouth open in 4"));
    assert_non_null(strstr(ef_error_message(), "--neutral N"));
    EfShape late[N];
    for (int t = 0; t < N; t++) late[t] = sh[t < 52 ? t % 8 : t]; /* eyes closed up to frame 52 */
    assert_int_equal(ef_fapgen_neutral_choose(late, fr, N, NULL, 25.0, 3, &nt), 0);
    assert_true(nt.idx[0] >= 52);
    assert_non_null(strstr(nt.text, "none of the first 50 qualifies"));
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, N, NULL, 25.0, 0, &nt), EF_ERR_RANGE);

    /* the corpus: chosen by default (said in the result), the frame marked in meta.txt, a bad
     * mark named by file:line, a failed run leaves faps.fap marked stale (info shows it) */
    char root[700], path[1200], err[4096];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-neutral"));
    EfCorpus *c = ef_test_corpus_one(root, "n", N);
    for (int t = 0; t < N; t++) {
        snprintf(path, sizeof path, "%s/seq/n/landmarks/%06d.pts", root, t + 1);
        assert_int_equal(ef_pts_write(path, &sh[t]), 0);
    }
    ef_test_writef("fps=25\nsource=/x/y.mp4\n", "%s/seq/n/meta.txt", root);
    EfFapgenOptions o;
    EfFapgenSeqResult r;
    ef_fapgen_options_default(&o);
    o.align = EF_FAPGEN_ALIGN_SIMILARITY;
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    assert_true(r.neutral_frame >= 13 && r.neutral_frame <= 18);
    assert_non_null(strstr(r.neutral, "least expression"));
    assert_int_equal(ef_corpus_seq_set_meta(c, "n", "neutral", "30"), 0);
    assert_true(ef_corpus_seq_fps(c, "n") == 25.0); /* the other lines kept */
    char val[64];
    assert_int_equal(ef_corpus_seq_meta(c, "n", "source", val, sizeof val, NULL, 0, NULL), 1);
    assert_string_equal(val, "/x/y.mp4");
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    assert_int_equal(r.neutral_frame, 30);
    assert_string_equal(r.neutral, "frame 30 (marked in meta.txt)");
    o.neutral_frame = 14; /* --neutral N wins over the mark */
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    assert_int_equal(r.neutral_frame, 14);
    o.neutral_frame = 0;
    assert_int_equal(ef_corpus_seq_set_meta(c, "n", "neutral", "x1"), 0);
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "meta.txt:3: neutral=x1"));
    snprintf(path, sizeof path, "%s/seq/n/%s", root, EF_CORPUS_FAPS_STALE);
    assert_true(ef_is_file(path));
    assert_int_equal(ef_test_emofap(err, sizeof err, "info %s > %s/info.txt", root, root), 0);
    snprintf(path, sizeof path, "%s/info.txt", root);
    char *info = ef_read_file(path, 1 << 20, NULL);
    assert_non_null(info);
    assert_non_null(strstr(info, "  stale "));
    free(info);
    assert_int_equal(ef_corpus_seq_set_meta(c, "n", "neutral", NULL), 0); /* unmarked: chosen again */
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    snprintf(path, sizeof path, "%s/seq/n/%s", root, EF_CORPUS_FAPS_STALE);
    assert_false(ef_is_file(path));
    o.neutral_frame = 999; /* a bad --neutral on inputs faps.fap reflects: an error, not stale */
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), EF_ERR_NOTFOUND);
    assert_false(ef_is_file(path));
    o.neutral_frame = 0;
    /* the command says which neutral, and refuses a clip with no possible neutral (exit 2) */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --align similarity > %s/out.txt", root, root), 0);
    snprintf(path, sizeof path, "%s/out.txt", root);
    info = ef_read_file(path, 1 << 20, NULL);
    assert_non_null(info);
    assert_non_null(strstr(info, "fapgen: n: neutral frame "));
    free(info);
    for (int t = 12; t < N; t++) {
        snprintf(path, sizeof path, "%s/seq/n/landmarks/%06d.pts", root, t + 1);
        assert_int_equal(ef_pts_write(path, &sh[t % 8]), 0);
    }
    ef_test_emofap_expect(2, "no frame qualifies as the neutral face", "fapgen %s > /dev/null", root);
    ef_corpus_free(c);
}

EF_TEST_MAIN(test_corpus_lag_and_fusion, test_real_corpus_end_to_end, test_corpus_driver,
             test_cli_fapgen_and_fapmap, test_london_smiles_give_positive_53_and_59,
             test_video_smile_onset, test_neutral_choice)
