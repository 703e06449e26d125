/* Tests for fapgen's FAP -> landmark map (fapgen/fapmap*): a linear truth recovered, its file's
 * round trip and errors, real video, aligned models on real data, the default map. */
#include "tests/fapgen_util.h"

/* ---- the FAP -> landmark map ---- */

static uint64_t g_rng = 88172645463325252ull; /* Marsaglia xorshift64, core/rng.h */
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }

/* A ground-truth linear map consistent with the FAP definitions: FAP k moves its own point
 * along its own axis by exactly 1 FAPU (signed), plus random amounts of "free" coordinates
 * (points no 12-FAP uses and not stable). */
static void make_truth_map(double *B /* 12 x 136 */)
{
    memset(B, 0, sizeof(double) * 12 * EF_FAPMAP_NOUT);
    int used[EF_SHAPE_N] = {0};
    const int *st;
    int ns = ef_fapgen_stable_points(&st);
    for (int s = 0; s < ns; s++) used[st[s]] = 1;
    for (int k = 0; k < 12; k++) {
        const EfFapDef *d = ef_fapgen_fap_def(ef_fapgen_fap12_ids[k]);
        for (int p = 0; p < d->npts; p++) used[d->pts[p]] = 1;
    }
    for (int k = 0; k < 12; k++) {
        const EfFapDef *d = ef_fapgen_fap_def(ef_fapgen_fap12_ids[k]);
        for (int p = 0; p < d->npts; p++) B[k * EF_FAPMAP_NOUT + 2 * d->pts[p] + d->axis] = d->sign;
        for (int i = 0; i < EF_SHAPE_N; i++)
            if (!used[i] && urand() < 0.3) {
                B[k * EF_FAPMAP_NOUT + 2 * i] = 2 * urand() - 1;
                B[k * EF_FAPMAP_NOUT + 2 * i + 1] = 2 * urand() - 1;
            }
    }
}

EF_TEST(test_fapmap_recovers_a_linear_truth)
{
    enum { N = 60 };
    static double B[12 * EF_FAPMAP_NOUT];
    make_truth_map(B);
    EfShape f, n;
    ef_test_make_face(&f);
    transform(&f, 0.1, 2.2, 0, 320, 240, &n);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&n, &u), 0);
    static double F[N * 12], D[N * EF_FAPMAP_NOUT];
    static EfShape frames[N];
    for (int t = 0; t < N; t++) {
        double fap[12], d[EF_FAPMAP_NOUT] = {0};
        for (int k = 0; k < 12; k++) fap[k] = 400 * (urand() - 0.5);
        for (int k = 0; k < 12; k++)
            for (int j = 0; j < EF_FAPMAP_NOUT; j++) d[j] += fap[k] * B[k * EF_FAPMAP_NOUT + j];
        EfShape e;
        ef_fapgen_from_canonical(&n, &u, d, &e);
        /* then a random head pose */
        EfShape c = e;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            c.x[i] -= 320;
            c.y[i] -= 240;
        }
        transform(&c, 0.3 * (urand() - 0.5), 0.8 + 0.4 * urand(), 0, 320 + 30 * urand(), 240 - 20 * urand(), &frames[t]);
        /* fapgen sees the posed frame; the FAPs it measures are the generating ones */
        EfShape al;
        double v[EF_FAP_COUNT];
        assert_int_equal(ef_fapgen_align(&frames[t], &n, EF_FAPGEN_ALIGN_SIMILARITY, &al), 0);
        ef_fapgen_measure(&n, &u, &al, v, NULL);
        ef_fapgen_select12(v, F + t * 12);
        for (int k = 0; k < 12; k++) assert_true(fabs(F[t * 12 + k] - fap[k]) < 1e-6);
        ef_fapgen_to_canonical(&n, &u, &al, D + t * EF_FAPMAP_NOUT);
    }
    EfFapMap *m = ef_fapmap_train(N, F, D, 0.0);
    assert_non_null(m);
    for (int k = 0; k < 12; k++)
        for (int j = 0; j < EF_FAPMAP_NOUT; j++) assert_true(fabs(ef_fapmap_coef(m, k, j) - B[k * EF_FAPMAP_NOUT + j]) < 1e-8);
    /* the options off are the plain training, bit for bit; mirror + regions give a map whose
     * right side is its left side mirrored (midline points never sideways) and whose points
     * move only with their region's FAPs, although the truth here is neither */
    {
        const EfFapmapTrainOpts off = {0, 0}, on = {1, 1};
        EfFapMap *p = ef_fapmap_train_opts(N, F, D, 0.0, &off), *q = ef_fapmap_train_opts(N, F, D, 1e-3, &on);
        assert_non_null(p);
        assert_non_null(q);
        int zeros = 0;
        for (int k = 0; k < 12; k++)
            for (int j = 0; j < EF_FAPMAP_NOUT; j++) {
                assert_true(ef_fapmap_coef(p, k, j) == ef_fapmap_coef(m, k, j));
                const int pt = j / 2, mp = ef_shape_mirror(pt), ax = j % 2;
                const double c = ef_fapmap_coef(q, k, j), cm = ef_fapmap_coef(q, k, 2 * mp + ax);
                if (mp == pt && ax == 0) assert_true(c == 0.0);
                else assert_true(fabs(c - (ax ? cm : -cm)) < 1e-12);
                if (!ef_fapmap_allowed(k, j)) assert_true(c == 0.0), zeros++;
                else if (mp != pt || ax) assert_true(c != 0.0);
            }
        assert_true(zeros > 12 * EF_FAPMAP_NOUT / 2);
        ef_fapmap_free(p);
        ef_fapmap_free(q);
    }
    assert_true(ef_fapmap_train_rmse(m) < 1e-8);
    /* apply on another face (scaled, rotated): the FAP points move by exactly fap * FAPU */
    EfShape other, out;
    transform(&f, -0.2, 1.3, 0, 100, 80, &other);
    double fap[12] = {200, 100, 50, 120, 80, 60, 30, 40, -70, 90, 110, 20};
    assert_int_equal(ef_fapmap_apply(m, &other, fap, &out), 0);
    EfFapu uo;
    assert_int_equal(ef_fapgen_fapu(&other, &uo), 0);
    double v[EF_FAP_COUNT], f12[12];
    ef_fapgen_measure(&other, &uo, &out, v, NULL);
    ef_fapgen_select12(v, f12);
    for (int k = 0; k < 12; k++) assert_true(fabs(f12[k] - fap[k]) < 1e-6);
    /* zero FAPs: the neutral face itself */
    double zero[12] = {0};
    assert_int_equal(ef_fapmap_apply(m, &other, zero, &out), 0);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(out.x[i] == other.x[i] && out.y[i] == other.y[i]);
    /* ridge shrinks the coefficients */
    EfFapMap *r = ef_fapmap_train(N, F, D, 10.0);
    assert_non_null(r);
    assert_true(fabs(ef_fapmap_coef(r, 0, 2 * 8 + 1)) < 0.5);
    ef_fapmap_free(r);
    ef_fapmap_free(m);
    assert_null(ef_fapmap_train(0, F, D, 0.0));
    assert_null(ef_fapmap_train(N, F, D, -1.0));
}

EF_TEST(test_fapmap_file_round_trip_and_errors)
{
    enum { N = 30 };
    static double F[N * 12], D[N * EF_FAPMAP_NOUT];
    for (int i = 0; i < N * 12; i++) F[i] = 300 * (urand() - 0.5);
    for (int i = 0; i < N * EF_FAPMAP_NOUT; i++) D[i] = 100 * (urand() - 0.5);
    EfFapMap *m = ef_fapmap_train(N, F, D, 1e-3);
    assert_non_null(m);
    char path[600];
    const char *dir = ef_test_tmpfile("fapmap", "m.fapmap", path, sizeof path);
    assert_int_equal(ef_fapmap_write(path, m, "made by a test\nsecond line"), 0);
    EfFapMap *r = NULL;
    assert_int_equal(ef_fapmap_read(path, &r), 0);
    for (int k = 0; k < 12; k++)
        for (int j = 0; j < EF_FAPMAP_NOUT; j++) assert_true(ef_fapmap_coef(r, k, j) == ef_fapmap_coef(m, k, j));
    assert_true(ef_fapmap_ridge(r) == 1e-3);
    assert_int_equal(ef_fapmap_train_frames(r), N);
    assert_true(ef_fapmap_train_rmse(r) == ef_fapmap_train_rmse(m));
    /* damaged copies */
    size_t len;
    char *text = ef_read_file(path, 1 << 22, &len);
    assert_non_null(text);
    EfFapMap *bad = NULL;
    assert_int_equal(ef_fapmap_parse(text, len / 2, "half.fapmap", &bad), EF_ERR_FORMAT);
    assert_null(bad);
    assert_non_null(strstr(ef_error_message(), "half.fapmap:"));
    char *v2 = strdup(text);
    v2[strlen("emofap-fapmap ")] = '2';
    assert_int_equal(ef_fapmap_parse(v2, len, "v2.fapmap", &bad), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "version"));
    free(v2);
    char *nan = strdup(text);
    char *w = strstr(nan, "\nw 3 y ");
    assert_non_null(w);
    memcpy(w + 7, "nan", 3);
    assert_int_equal(ef_fapmap_parse(nan, len, "nan.fapmap", &bad), EF_ERR_FORMAT);
    free(nan);
    assert_int_equal(ef_fapmap_parse("", 0, "empty", &bad), EF_ERR_FORMAT);
    int rc = ef_fapmap_read("/nonexistent/x.fapmap", &bad);
    assert_true(rc == EF_ERR_IO || rc == EF_ERR_NOTFOUND);
    free(text);
    ef_fapmap_free(r);
    ef_fapmap_free(m);
    ef_remove_tree(dir);
}

/* The map learned from the three dlib video sequences reproduces their landmarks within
 * 0.025 of the eye-centre distance on average (neutral-face baseline: over twice that), and
 * transfers to the London pairs (other people, other annotation of the neutral face). */
EF_TEST(test_fapmap_on_real_video)
{
    EF_TEST_REQUIRE_DATA(d);
    const char *vids[3] = {"single_face", "cap12_edit", "cap13_edit2"};
    EfFapgenRows rows = {0}, london = {0};
    for (int k = 0; k < 3; k++) {
        char dir[1024];
        snprintf(dir, sizeof dir, "%s/video/%s.dlib68", d, vids[k]);
        EfShape *s;
        int *fr, n;
        assert_int_equal(ef_fapgen_load_landmarks(dir, &s, &fr, &n), 0);
        EfFapu u;
        assert_int_equal(ef_fapgen_fapu(&s[0], &u), 0);
        for (int t = 1; t < n; t++)
            assert_int_equal(ef_fapgen_rows_add_frame(&rows, &s[0], &u, &s[t], EF_FAPGEN_ALIGN_SIMILARITY), 0);
        free(s);
        free(fr);
    }
    for (int id = 1; id <= 200; id++) {
        EfShape ns, ss;
        if (!london_smile(d, id, &ns, &ss)) continue;
        EfFapu u;
        assert_int_equal(ef_fapgen_fapu(&ns, &u), 0);
        assert_int_equal(ef_fapgen_rows_add_frame(&london, &ns, &u, &ss, EF_FAPGEN_ALIGN_SIMILARITY), 0);
    }
    EfFapMap *m = ef_fapmap_train(rows.n, rows.fap12, rows.disp, 1e-3);
    assert_non_null(m);
    double me, mx, be, bx, le, lx, lbe, lbx;
    ef_fapgen_map_error(m, &rows, &me, &mx);
    ef_fapgen_map_error(NULL, &rows, &be, &bx);
    ef_fapgen_map_error(m, &london, &le, &lx);
    ef_fapgen_map_error(NULL, &london, &lbe, &lbx);
    fprintf(stderr,
            "fapmap on %d video frames: training error %.4f (max %.4f) vs neutral %.4f; on %d London pairs (held out) %.4f vs "
            "neutral %.4f\n",
            rows.n, me, mx, be, london.n, le, lbe);
    assert_true(me < 0.025);
    assert_true(me < 0.5 * be);
    assert_true(le < lbe);
    ef_fapmap_free(m);
    ef_fapgen_rows_free(&rows);
    ef_fapgen_rows_free(&london);
}

/* Similarity vs affine head-motion removal, measured by the leave-one-out error of the
 * stable points (docs/fapgen.md). Prints the numbers; checks both are small. */
EF_TEST(test_align_models_on_real_data)
{
    EF_TEST_REQUIRE_DATA(d);
    EfShape *s;
    int *fr, n = load_single_face(d, &s, &fr);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&s[0], &u), 0);
    double l[3] = {0};
    for (int t = 1; t < n; t++)
        for (int mode = 0; mode < 3; mode++) {
            double r, lo;
            assert_int_equal(ef_fapgen_align_residual(&s[t], &s[0], (EfFapgenAlign)mode, &r, &lo), 0);
            l[mode] += lo / (n - 1) / (u.unit[EF_FAPU_ES] * 1024);
        }
    fprintf(stderr, "single_face stable-point LOO error / ES0: similarity %.4f affine %.4f none %.4f\n", l[0], l[1], l[2]);
    assert_true(l[0] < 0.05 && l[1] < 0.05);
    assert_true(l[0] < l[2] && l[1] < l[2]);
    free(s);
    free(fr);
}

/* The committed default map (sample_data/models/default.fapmap) reads, and a smile (FAP 53
 * and 59 positive) moves both mouth corners outwards and up on another face; an open jaw
 * moves the chin and the jaw beside it down. */
EF_TEST(test_default_map)
{
    EfFapMap *m = NULL;
    assert_int_equal(ef_fapmap_read(EF_SOURCE_DIR "/sample_data/models/default.fapmap", &m), 0);
    assert_true(ef_fapmap_train_frames(m) > 1000);
    EfShape f, n, out;
    ef_test_make_face(&f);
    transform(&f, 0.15, 3.0, 0, 300, 250, &n);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&n, &u), 0);
    double smile[12] = {0}, jaw[12] = {0};
    smile[9] = 200;  /* FAP 53 */
    smile[10] = 250; /* FAP 59 */
    jaw[0] = 300;    /* FAP 3 */
    double d[EF_FAPMAP_NOUT];
    assert_int_equal(ef_fapmap_apply(m, &n, smile, &out), 0);
    ef_fapgen_to_canonical(&n, &u, &out, d);
    fprintf(stderr, "default map, smile: 54 (%.0f, %.0f) 48 (%.0f, %.0f) in FAPU\n", d[2 * 54], d[2 * 54 + 1], d[2 * 48],
            d[2 * 48 + 1]);
    assert_true(d[2 * 54] > 100 && d[2 * 54 + 1] < -100); /* subject's left corner: out (+x) and up */
    assert_true(d[2 * 48] < -50 && d[2 * 48 + 1] < -50);  /* right corner follows: out (-x) and up */
    assert_int_equal(ef_fapmap_apply(m, &n, jaw, &out), 0);
    ef_fapgen_to_canonical(&n, &u, &out, d);
    assert_true(d[2 * 8 + 1] > 200);
    assert_true(d[2 * 7 + 1] > 100 && d[2 * 9 + 1] > 100); /* the jaw next to the chin follows */
    /* made with --mirror --regions (make_default_fapmap.sh): symmetric, and the jaw line moves
     * with FAP 3 alone (anger at twice its amplitude swung the jaw to one side before) */
    for (int k = 0; k < 12; k++)
        for (int p = 0; p < EF_SHAPE_N; p++) {
            const int q = ef_shape_mirror(p);
            assert_true(fabs(ef_fapmap_coef(m, k, 2 * p) + ef_fapmap_coef(m, k, 2 * q)) < 1e-12);
            assert_true(fabs(ef_fapmap_coef(m, k, 2 * p + 1) - ef_fapmap_coef(m, k, 2 * q + 1)) < 1e-12);
            if (p <= 16 && k != 0) assert_true(ef_fapmap_coef(m, k, 2 * p) == 0 && ef_fapmap_coef(m, k, 2 * p + 1) == 0);
        }
    ef_fapmap_free(m);
}

EF_TEST_MAIN(test_fapmap_recovers_a_linear_truth, test_fapmap_file_round_trip_and_errors,
             test_default_map, test_fapmap_on_real_video, test_align_models_on_real_data)
