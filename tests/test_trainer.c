/* Tests for trainer/: the SS_DBN model, its file, inference against brute-force enumeration,
 * the delta windows. EM and the accumulators are in test_trainer_em.c, the E-step kernels and
 * scaled forward-backward in test_trainer_estep.c, the train / score commands in
 * test_trainer_cli.c. */
#include "tests/trainer_util.h"

/* Viterbi on ll finds the brute-force argmax of the np enumerated paths (T states each, log
 * probabilities lp), with its score; the path into vpath (T ints). */
static void check_viterbi_argmax(const EfSsdbn *m, const double *ll, int T, const int *paths, const double *lp, int np,
                                 int *vpath)
{
    int best = 0;
    for (int p = 1; p < np; p++)
        if (lp[p] > lp[best]) best = p;
    double vs;
    assert_int_equal(ef_ssdbn_viterbi_ll(m, ll, T, vpath, &vs), 0);
    NEAR(vs, lp[best], 1e-10);
    assert_memory_equal(vpath, paths + best * T, sizeof(int) * (size_t)T);
}

/* ------------------------------------------------------------------ inference vs brute force */

static void check_against_enumeration(int fe, int fv, int end_last, double we, int use)
{
    const int S = 3, T = 7;
    EfSsdbn *m = random_model(S, 2, 3, 2, 3, fe, fv, 1.0);
    ef_ssdbn_set_end_last(m, end_last);
    assert_int_equal(ef_ssdbn_set_stream_weight(m, 0, we), 0);
    assert_int_equal(ef_ssdbn_set_stream_weight(m, 1, 2 - we), 0);
    double xe[T * 2], xv[T * 3];
    for (int i = 0; i < T * 2; i++) xe[i] = 2 * urand();
    for (int i = 0; i < T * 3; i++) xv[i] = 2 * urand();
    int paths[128 * T];
    double lp[128];
    int np = enumerate(m, xe, xv, T, use, paths, lp);
    assert_true(np > 1);
    double ref = lse(lp, np);
    double logp, gamma[T * S], ll[T * S];
    assert_int_equal(ef_ssdbn_posteriors(m, xe, xv, T, use, gamma, &logp), 0);
    NEAR(logp, ref, 1e-10);
    double lp2;
    assert_int_equal(ef_ssdbn_loglik(m, xe, xv, T, use, &lp2), 0);
    NEAR(lp2, ref, 1e-10);
    /* posteriors: brute force, and sum to 1 per frame */
    for (int t = 0; t < T; t++) {
        double sum = 0;
        for (int s = 0; s < S; s++) {
            double g = 0;
            for (int p = 0; p < np; p++)
                if (paths[p * T + t] == s) g += exp(lp[p] - ref);
            NEAR(gamma[t * S + s], g, 1e-9);
            sum += gamma[t * S + s];
        }
        NEAR(sum, 1.0, 1e-12);
    }
    /* Viterbi = brute-force argmax */
    assert_int_equal(ef_ssdbn_emission_loglik(m, xe, xv, T, use, ll), 0);
    int vpath[T];
    check_viterbi_argmax(m, ll, T, paths, lp, np, vpath);
    /* N-best with N = all paths: the brute-force ranking, and the full posterior */
    int nb_paths[130 * T], nf = 0;
    double nb_scores[130];
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, T, np + 3, nb_paths, nb_scores, &nf), 0);
    assert_int_equal(nf, np);
    double sorted[128];
    memcpy(sorted, lp, sizeof(double) * np);
    for (int i = 0; i < np; i++)
        for (int j = i + 1; j < np; j++)
            if (sorted[j] > sorted[i]) {
                double t = sorted[i];
                sorted[i] = sorted[j];
                sorted[j] = t;
            }
    for (int i = 0; i < np; i++) {
        NEAR(nb_scores[i], sorted[i], 1e-10);
        if (i) assert_true(nb_scores[i] <= nb_scores[i - 1]);
        /* the path's score is its own brute-force score, and paths are distinct */
        int found = -1;
        for (int p = 0; p < np; p++)
            if (!memcmp(paths + p * T, nb_paths + i * T, sizeof(int) * T)) found = p;
        assert_true(found >= 0);
        NEAR(nb_scores[i], lp[found], 1e-10);
        for (int j = 0; j < i; j++) assert_true(memcmp(nb_paths + j * T, nb_paths + i * T, sizeof(int) * T) != 0);
    }
    NEAR(lse(nb_scores, nf), ref, 1e-10);
    for (int t = 0; t < T; t++)
        for (int s = 0; s < S; s++) {
            double g = 0;
            for (int i = 0; i < nf; i++)
                if (nb_paths[i * T + t] == s) g += exp(nb_scores[i] - ref);
            NEAR(g, gamma[t * S + s], 1e-9);
        }
    /* fewer paths than asked: the top ones */
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, T, 3, nb_paths, nb_scores, &nf), 0);
    assert_int_equal(nf, 3);
    for (int i = 0; i < 3; i++) NEAR(nb_scores[i], sorted[i], 1e-10);
    /* mixture posteriors sum to gamma over mixtures, and match the brute-force ratio */
    double mp[T * S * 3];
    assert_int_equal(ef_ssdbn_mix_posteriors(m, 1, xv, T, gamma, mp), 0);
    for (int t = 0; t < T; t++)
        for (int s = 0; s < S; s++) {
            double sum = 0, tot = ref_stream(m, 1, s, xv + t * 3);
            for (int j = 0; j < 3; j++) {
                double r = exp(ef_ssdbn_log_weight(m, 1, s, j) +
                               ref_lognorm(3, fv, ef_ssdbn_mean(m, 1, s, j), ef_ssdbn_cov(m, 1, s, j), xv + t * 3) - tot);
                NEAR(mp[(t * S + s) * 3 + j], gamma[t * S + s] * r, 1e-9);
                sum += mp[(t * S + s) * 3 + j];
            }
            NEAR(sum, gamma[t * S + s], 1e-12);
        }
    ef_ssdbn_free(m);
}

EF_TEST(test_forward_equals_enumeration)
{
    for (int fe = 0; fe < 2; fe++)
        for (int fv = 0; fv < 2; fv++)
            for (int end = 0; end < 2; end++) {
                check_against_enumeration(fe, fv, end, 1.0, EF_SSDBN_USE_EV);
                check_against_enumeration(fe, fv, end, 0.6, EF_SSDBN_USE_EV);
            }
    check_against_enumeration(0, 1, 1, 1.4, EF_SSDBN_USE_E);
    check_against_enumeration(1, 0, 0, 0.7, EF_SSDBN_USE_V);
}

EF_TEST(test_stream_loglik_and_short_sequence)
{
    EfSsdbn *m = random_model(4, 2, 2, 2, 3, 0, 1, 1.0);
    double xv[3 * 3], sll[3 * 4], mll[3 * 4 * 2], ll[3 * 4], g[3 * 4], lp;
    for (int i = 0; i < 9; i++) xv[i] = urand();
    assert_int_equal(ef_ssdbn_stream_loglik(m, 1, xv, 3, sll, mll), 0);
    for (int t = 0; t < 3; t++)
        for (int s = 0; s < 4; s++) {
            NEAR(sll[t * 4 + s], ref_stream(m, 1, s, xv + t * 3), 1e-12);
            NEAR(lse(mll + (t * 4 + s) * 2, 2), sll[t * 4 + s], 1e-12);
        }
    /* T = 3 < S = 4 with the end constraint: no path, a clear error */
    for (int i = 0; i < 12; i++) ll[i] = -1;
    assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, 3, g, &lp), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "shorter"));
    ef_ssdbn_set_end_last(m, 0);
    assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, 3, g, &lp), 0);
    assert_true(isfinite(lp));
    ef_ssdbn_free(m);
}

EF_TEST(test_no_underflow_on_long_sequences)
{
    const int T = 100000, S = 4;
    EfSsdbn *m = random_model(S, 2, 2, 2, 12, 0, 0, 1.0);
    for (int s = 0; s + 1 < S; s++) ef_ssdbn_set_self_loop(m, s, 0.9999);
    double *xe = malloc(sizeof(double) * T * 2), *xv = malloc(sizeof(double) * T * 12);
    double *g = malloc(sizeof(double) * T * S);
    int *path = malloc(sizeof(int) * T);
    sample_seq(m, T, xe, xv, path);
    double lp;
    assert_int_equal(ef_ssdbn_posteriors(m, xe, xv, T, EF_SSDBN_USE_EV, g, &lp), 0);
    assert_true(isfinite(lp));
    assert_true(lp < -1e5); /* per-frame likelihoods multiply to far below DBL_MIN */
    for (int t = 0; t < T; t += 997) {
        double sum = 0;
        for (int s = 0; s < S; s++) {
            assert_true(isfinite(g[t * S + s]));
            sum += g[t * S + s];
        }
        NEAR(sum, 1.0, 1e-9);
    }
    NEAR(g[(T - 1) * S + S - 1], 1.0, 1e-12);
    free(xe);
    free(xv);
    free(g);
    free(path);
    ef_ssdbn_free(m);
}

/* ------------------------------------------------------------------ model file */

static void assert_models_bit_identical(const EfSsdbn *a, const EfSsdbn *b)
{
    assert_int_equal(ef_ssdbn_n_states(a), ef_ssdbn_n_states(b));
    assert_int_equal(ef_ssdbn_end_last(a), ef_ssdbn_end_last(b));
    assert_int_equal(ef_ssdbn_deltas(a), ef_ssdbn_deltas(b));
    assert_string_equal(ef_ssdbn_emotion(a), ef_ssdbn_emotion(b));
    assert_string_equal(ef_ssdbn_traces(a), ef_ssdbn_traces(b));
    int S = ef_ssdbn_n_states(a);
    for (int s = 0; s < S; s++) assert_true(ef_ssdbn_self_loop(a, s) == ef_ssdbn_self_loop(b, s));
    for (int k = 0; k < 2; k++) {
        int D = ef_ssdbn_dim(a, k), M = ef_ssdbn_n_mix(a, k);
        assert_int_equal(D, ef_ssdbn_dim(b, k));
        assert_int_equal(M, ef_ssdbn_n_mix(b, k));
        assert_int_equal(ef_ssdbn_cov_full(a, k), ef_ssdbn_cov_full(b, k));
        assert_true(ef_ssdbn_stream_weight(a, k) == ef_ssdbn_stream_weight(b, k));
        assert_memory_equal(ef_ssdbn_var_floor(a, k), ef_ssdbn_var_floor(b, k), sizeof(double) * D);
        size_t C = ef_ssdbn_cov_full(a, k) ? (size_t)D * D : (size_t)D;
        for (int s = 0; s < S; s++)
            for (int j = 0; j < M; j++) {
                assert_true(ef_ssdbn_log_weight(a, k, s, j) == ef_ssdbn_log_weight(b, k, s, j));
                assert_memory_equal(ef_ssdbn_mean(a, k, s, j), ef_ssdbn_mean(b, k, s, j), sizeof(double) * D);
                assert_memory_equal(ef_ssdbn_cov(a, k, s, j), ef_ssdbn_cov(b, k, s, j), sizeof(double) * C);
                assert_memory_equal(ef_ssdbn_precision(a, k, s, j), ef_ssdbn_precision(b, k, s, j), sizeof(double) * C);
                assert_memory_equal(ef_ssdbn_chol(a, k, s, j), ef_ssdbn_chol(b, k, s, j), sizeof(double) * C);
                assert_true(ef_ssdbn_log_norm(a, k, s, j) == ef_ssdbn_log_norm(b, k, s, j));
            }
    }
}

/* ------------------------------------------------------------------ the chain that goes back */

/* Every one of the S^T state sequences from state 0, scored with the stay/up/down getters. */
static int enumerate_bidir(const EfSsdbn *m, const double *xe, const double *xv, int T, int *paths, double *lp)
{
    int S = ef_ssdbn_n_states(m), cnt = 0;
    long total = 1;
    for (int t = 1; t < T; t++) total *= S;
    for (long code = 0; code < total; code++) {
        int p[16];
        long c = code;
        p[0] = 0;
        for (int t = 1; t < T; t++, c /= S) p[t] = (int)(c % S);
        double l = 0;
        for (int t = 0; t < T && l > -INFINITY; t++) {
            if (t > 0) {
                int a = p[t - 1], b = p[t];
                double pr = b == a ? ef_ssdbn_self_loop(m, a)
                          : b == a + 1 ? ef_ssdbn_up_prob(m, a)
                          : b == a - 1 ? ef_ssdbn_down_prob(m, a) : 0.0;
                l += log(pr);
            }
            l += ef_ssdbn_stream_weight(m, 0) * ref_stream(m, 0, p[t], xe + (size_t)t * ef_ssdbn_dim(m, 0));
            l += ef_ssdbn_stream_weight(m, 1) * ref_stream(m, 1, p[t], xv + (size_t)t * ef_ssdbn_dim(m, 1));
        }
        if (!(l > -INFINITY)) continue;
        if (ef_ssdbn_end_last(m) && p[T - 1] != S - 1) continue;
        memcpy(paths + (size_t)cnt * T, p, (size_t)T * sizeof(int));
        lp[cnt++] = l;
    }
    return cnt;
}

EF_TEST(test_bidirectional_chain)
{
    g_rng = 0x79510b4726755b7full; /* its draws of the one-file order (trainer_util.h) */
    const int S = 3, T = 7;
    EfSsdbn *m = random_model(S, 2, 3, 2, 3, 0, 1, 1.0);
    const double a0 = ef_ssdbn_self_loop(m, 0), a1 = ef_ssdbn_self_loop(m, 1);
    assert_int_equal(ef_ssdbn_bidirectional(m), 0);
    assert_int_equal(ef_ssdbn_make_bidirectional(m), 0);
    assert_int_equal(ef_ssdbn_bidirectional(m), 1);
    assert_int_equal(ef_ssdbn_end_last(m), 0);
    /* the closed form of the forward + reversed transition counts */
    NEAR(ef_ssdbn_up_prob(m, 0), (1 - a0) / 2, 1e-15);
    NEAR(ef_ssdbn_down_prob(m, 0), 0.0, 0);
    NEAR(ef_ssdbn_up_prob(m, 1), (1 - a1) / 2, 1e-15);
    NEAR(ef_ssdbn_down_prob(m, 1), (1 - a1) / 2, 1e-15);
    NEAR(ef_ssdbn_down_prob(m, 2), (1 - a1) / 2, 1e-15);
    NEAR(ef_ssdbn_up_prob(m, 2), 0.0, 0);
    for (int i = 0; i < S; i++)
        NEAR(ef_ssdbn_self_loop(m, i) + ef_ssdbn_up_prob(m, i) + ef_ssdbn_down_prob(m, i), 1.0, 1e-15);
    double xe[T * 2], xv[T * 3];
    for (int i = 0; i < T * 2; i++) xe[i] = 2 * urand();
    for (int i = 0; i < T * 3; i++) xv[i] = 2 * urand();
    static int paths[729 * 7];
    static double lp[729];
    for (int end = 0; end < 2; end++) {
        ef_ssdbn_set_end_last(m, end);
        int np = enumerate_bidir(m, xe, xv, T, paths, lp);
        assert_true(np > 20);
        double ref = lse(lp, np), logp, gamma[T * S], ll[T * S];
        assert_int_equal(ef_ssdbn_posteriors(m, xe, xv, T, EF_SSDBN_USE_EV, gamma, &logp), 0);
        NEAR(logp, ref, 1e-10);
        for (int t = 0; t < T; t++)
            for (int s = 0; s < S; s++) {
                double g = 0;
                for (int p = 0; p < np; p++)
                    if (paths[p * T + t] == s) g += exp(lp[p] - ref);
                NEAR(gamma[t * S + s], g, 1e-9);
            }
        assert_int_equal(ef_ssdbn_emission_loglik(m, xe, xv, T, EF_SSDBN_USE_EV, ll), 0);
        int vpath[T];
        check_viterbi_argmax(m, ll, T, paths, lp, np, vpath);
        int nf;
        double sc[4];
        assert_int_equal(ef_ssdbn_nbest_ll(m, ll, T, 2, vpath, sc, &nf), EF_ERR_RANGE);
    }
    /* version-2 file: round trip bit-identical; a chain still writes version 1 */
    char *t1, *t2;
    size_t n1, n2;
    EfSsdbn *r = NULL;
    assert_int_equal(ef_ssdbn_to_text(m, &t1, &n1), 0);
    assert_true(!strncmp(t1, "emofap-ssdbn 2\n", 15));
    assert_int_equal(ef_ssdbn_parse(t1, n1, "m.ssdbn", &r), 0);
    assert_models_bit_identical(m, r);
    for (int i = 0; i < S; i++) assert_true(ef_ssdbn_down_prob(r, i) == ef_ssdbn_down_prob(m, i));
    assert_int_equal(ef_ssdbn_to_text(r, &t2, &n2), 0);
    assert_int_equal(n1, n2);
    assert_memory_equal(t1, t2, n1);
    free(t2);
    ef_ssdbn_free(r);
    /* a version-2 file with no down move, or a bad one, is rejected */
    char *d = strstr(t1, "\ndown ");
    assert_non_null(d);
    char *bad = strdup(t1);
    memcpy(bad + (d - t1), "\ndown 0.5 ", 11);
    assert_int_equal(ef_ssdbn_parse(bad, strlen(bad), "bad.ssdbn", &r), EF_ERR_FORMAT);
    free(bad);
    free(t1);
    /* EM trains only the chain */
    assert_null(ef_ssdbn_acc_new(m));
    EfSsdbn *c = random_model(S, 2, 3, 2, 3, 0, 0, 1.0);
    assert_int_equal(ef_ssdbn_to_text(c, &t1, &n1), 0);
    assert_true(!strncmp(t1, "emofap-ssdbn 1\n", 15));
    free(t1);
    ef_ssdbn_free(c);
    ef_ssdbn_free(m);
}

EF_TEST(test_model_file_round_trip)
{
    char path[600];
    const char *dir = ef_test_tmpfile("ssdbn", "m.ssdbn", path, sizeof path);
    for (int full = 0; full < 2; full++) {
        EfSsdbn *m = random_model(4, 3, 2, 2, 12, full, full, 1.0 / 3.0);
        ef_ssdbn_set_emotion(m, "happy");
        ef_ssdbn_set_stream_weight(m, 0, 0.7000000000000001);
        ef_ssdbn_set_stream_weight(m, 1, 1.3);
        double fl[12];
        for (int d = 0; d < 12; d++) fl[d] = 1e-3 / 7 * (d + 1);
        ef_ssdbn_set_var_floor(m, 1, fl);
        ef_ssdbn_set_end_last(m, full);
        /* the traces record (raters.h): written as a 'traces' line when set, read back */
        if (full) assert_int_equal(ef_ssdbn_set_traces(m, "mixed: fuse=ewe lag=auto x12, fuse=mean lag=none x2"), 0);
        assert_int_equal(ef_ssdbn_write(m, path), 0);
        EfSsdbn *r = NULL;
        assert_int_equal(ef_ssdbn_read(path, &r), 0);
        assert_models_bit_identical(m, r);
        /* and the text of the re-written model is the same text */
        char *t1, *t2;
        size_t n1, n2;
        assert_int_equal(ef_ssdbn_to_text(m, &t1, &n1), 0);
        assert_int_equal(ef_ssdbn_to_text(r, &t2, &n2), 0);
        assert_int_equal(n1, n2);
        assert_memory_equal(t1, t2, n1);
        free(t1);
        free(t2);
        ef_ssdbn_free(r);
        ef_ssdbn_free(m);
    }
    /* a delta model */
    EfSsdbn *m = ef_ssdbn_new(2, 1, 1, 2, 36, 0, 0);
    assert_int_equal(ef_ssdbn_set_deltas(m, 1), 0);
    assert_int_equal(ef_ssdbn_write(m, path), 0);
    EfSsdbn *r = NULL;
    assert_int_equal(ef_ssdbn_read(path, &r), 0);
    assert_int_equal(ef_ssdbn_deltas(r), 1);
    ef_ssdbn_free(r);
    ef_ssdbn_free(m);
    EfSsdbn *bad = ef_ssdbn_new(2, 1, 1, 2, 13, 0, 0);
    assert_int_equal(ef_ssdbn_set_deltas(bad, 1), EF_ERR_RANGE);
    assert_int_equal(ef_ssdbn_set_traces(bad, " fuse=ewe"), EF_ERR_RANGE);
    assert_int_equal(ef_ssdbn_set_traces(bad, "fuse=ewe\nstates 9"), EF_ERR_RANGE);
    assert_string_equal(ef_ssdbn_traces(bad), "");
    ef_ssdbn_free(bad);
    ef_remove_tree(dir);
}

EF_TEST(test_malformed_model_files_rejected)
{
    EfSsdbn *m = random_model(2, 1, 2, 2, 3, 0, 1, 1.0);
    char *text;
    size_t n;
    assert_int_equal(ef_ssdbn_to_text(m, &text, &n), 0);
    EfSsdbn *r = NULL;
    assert_int_equal(ef_ssdbn_parse(text, n, "ok.ssdbn", &r), 0);
    ef_ssdbn_free(r);
    struct {
        const char *from, *to, *expect;
    } cases[] = {
        {"emofap-ssdbn 1", "emofap-ssdbn 3", "m.ssdbn:1:"},
        {"emofap-ssdbn 1", "emofap-ssdbn 2", "m.ssdbn:11: expected 'down'"},
        {"states 2", "states 0", "m.ssdbn:3:"},
        {"states 2", "states x", "m.ssdbn:3:"},
        {"cov diag", "cov band", "m.ssdbn:6:"},
        {"self_loop ", "self_loop 1.5 ", "m.ssdbn:10:"},
        {"gaussian e 0 0", "gaussian e 0 7", "m.ssdbn:11:"},
        {"\nmean ", "\nmean nan ", "m.ssdbn:12:"},
        {"\ncov ", "\ncov -1 ", "m.ssdbn:13:"},
        {"\nend\n", "\n", "end of file"},
        {"\nend\n", "\nend\nextra\n", "after 'end'"},
        {"logw ", "logw 1", "m.ssdbn:11:"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const char *p = strstr(text, cases[i].from);
        assert_non_null(p);
        char buf[65536];
        size_t pre = (size_t)(p - text);
        snprintf(buf, sizeof buf, "%.*s%s%s", (int)pre, text, cases[i].to, p + strlen(cases[i].from));
        r = NULL;
        int rc = ef_ssdbn_parse(buf, strlen(buf), "m.ssdbn", &r);
        if (rc != EF_ERR_FORMAT) fprintf(stderr, "case %zu: rc %d\n", i, rc);
        assert_int_equal(rc, EF_ERR_FORMAT);
        assert_null(r);
        if (!strstr(ef_error_message(), cases[i].expect))
            fprintf(stderr, "case %zu: message '%s' lacks '%s'\n", i, ef_error_message(), cases[i].expect);
        assert_non_null(strstr(ef_error_message(), cases[i].expect));
    }
    /* mixture weights that do not sum to 1 */
    char buf[65536];
    snprintf(buf, sizeof buf, "%s", text);
    char *p = strstr(buf, "gaussian v 0 0 logw ");
    assert_non_null(p);
    p += strlen("gaussian v 0 0 logw ");
    memcpy(p, "-9", 2); /* overwrites the start of the number: weights no longer sum to 1 */
    assert_int_equal(ef_ssdbn_parse(buf, strlen(buf), "m.ssdbn", &r), EF_ERR_FORMAT);
    /* binary garbage and empty */
    assert_int_equal(ef_ssdbn_parse("\0\1\2", 3, "m.ssdbn", &r), EF_ERR_FORMAT);
    assert_int_equal(ef_ssdbn_parse("", 0, "m.ssdbn", &r), EF_ERR_FORMAT);
    free(text);
    ef_ssdbn_free(m);
}

EF_TEST(test_deltas_windows)
{
    double x[4 * 2] = {1, 10, 2, 20, 4, 40, 8, 80}, out[4 * 6];
    ef_ssdbn_append_deltas(x, 4, 2, out);
    /* t=0: prev = x0 (replicated): delta = (2-1)/2, delta2 = 2 - 2 + 1 = 1 */
    double expect[4][6] = {{1, 10, 0.5, 5, 1, 10},
                           {2, 20, 1.5, 15, 1, 10},
                           {4, 40, 3, 30, 2, 20},
                           {8, 80, 2, 20, -4, -40}};
    for (int t = 0; t < 4; t++)
        for (int d = 0; d < 6; d++) assert_true(out[t * 6 + d] == expect[t][d]);
    double obs[3 * 14], xe[6], xv[3 * 36];
    for (int i = 0; i < 42; i++) obs[i] = i;
    ef_ssdbn_split_obs(obs, 3, 1, xe, xv);
    assert_true(xe[2] == 14 && xe[3] == 15);
    assert_true(xv[36 + 0] == 16);                       /* static fap3 at t=1 */
    assert_true(xv[36 + 12] == (30.0 - 2.0) / 2.0);     /* delta fap3 at t=1 */
    assert_true(xv[36 + 24] == 30.0 - 2 * 16.0 + 2.0);  /* delta2 fap3 at t=1 */
}

EF_TEST_MAIN(test_forward_equals_enumeration, test_stream_loglik_and_short_sequence,
             test_no_underflow_on_long_sequences, test_model_file_round_trip,
             test_malformed_model_files_rejected, test_deltas_windows,
             test_bidirectional_chain /* last: its random draws move no other test's */)
