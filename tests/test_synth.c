/* Tests for synth/: Eq. 6 estimation (closed forms, N-best vs posterior), EM monotonicity,
 * model choice, online mode, the metrics. MLPG is in test_synth_mlpg.c, the warp and the
 * direct map in test_synth_warp.c, the eval/synth/render commands in test_synth_cli.c. */
#include "tests/synth_util.h"

/* Independent brute force: log of a diagonal GMM at y, computed here from the parameters. */
static double bf_gmm(const EfSsdbn *m, int s, int j, const double *y)
{
    const int M = ef_ssdbn_n_mix(m, s), D = ef_ssdbn_dim(m, s);
    double tot = 0;
    for (int k = 0; k < M; k++) {
        const double *mu = ef_ssdbn_mean(m, s, j, k), *cv = ef_ssdbn_cov(m, s, j, k);
        double l = log(exp(ef_ssdbn_log_weight(m, s, j, k)));
        for (int d = 0; d < D; d++) l += -0.5 * log(2 * M_PI * cv[d]) - 0.5 * (y[d] - mu[d]) * (y[d] - mu[d]) / cv[d];
        tot += exp(l);
    }
    return log(tot);
}

/* Brute force over every allowed state path: log p(E [, V]) and the state posteriors (gamma
 * may be NULL). Frames 0..T-1; with_v 0 = E only. Diagonal models only. */
static double bf_posterior(const EfSsdbn *m, const double *ea, const double *v, int T, double *gamma)
{
    const int S = ef_ssdbn_n_states(m), Dv = ef_ssdbn_dim(m, 1), end_last = ef_ssdbn_end_last(m);
    const double we = ef_ssdbn_stream_weight(m, 0), wv = ef_ssdbn_stream_weight(m, 1);
    int q[64];
    double tot = 0, ref = NAN;
    if (gamma) memset(gamma, 0, sizeof(double) * T * S);
    /* enumerate the T-1 binary move decisions */
    for (long code = 0; code < (1L << (T - 1)); code++) {
        q[0] = 0;
        int ok = 1;
        double lp = 0;
        for (int t = 1; t < T && ok; t++) {
            const int move = (code >> (t - 1)) & 1;
            const double a = ef_ssdbn_self_loop(m, q[t - 1]);
            if (move) {
                if (q[t - 1] == S - 1) ok = 0;
                q[t] = q[t - 1] + 1;
                lp += log(1 - a);
            } else {
                q[t] = q[t - 1];
                lp += log(a);
            }
        }
        if (!ok || (end_last && q[T - 1] != S - 1)) continue;
        for (int t = 0; t < T; t++) {
            lp += we * bf_gmm(m, 0, q[t], ea + 2 * t);
            if (v) lp += wv * bf_gmm(m, 1, q[t], v + (size_t)Dv * t);
        }
        if (isnan(ref)) ref = lp;
        const double p = exp(lp - ref);
        tot += p;
        if (gamma)
            for (int t = 0; t < T; t++) gamma[t * S + q[t]] += p;
    }
    if (gamma)
        for (int i = 0; i < T * S; i++) gamma[i] /= tot;
    return ref + log(tot);
}

/* One EM update computed by brute force: v'_t = sum_jk r P mu / sum_jk r P (diagonal). */
static void bf_em_update(const EfSsdbn *m, const double *ea, const double *v, int T, double *out)
{
    const int S = ef_ssdbn_n_states(m), M = ef_ssdbn_n_mix(m, 1), D = ef_ssdbn_dim(m, 1);
    double gamma[64 * 8];
    bf_posterior(m, ea, v, T, gamma);
    for (int t = 0; t < T; t++)
        for (int d = 0; d < D; d++) {
            double num = 0, den = 0;
            for (int j = 0; j < S; j++) {
                double rj[16], z = 0;
                for (int k = 0; k < M; k++) {
                    const double *mu = ef_ssdbn_mean(m, 1, j, k), *cv = ef_ssdbn_cov(m, 1, j, k);
                    double l = ef_ssdbn_log_weight(m, 1, j, k);
                    if (v)
                        for (int e = 0; e < D; e++)
                            l += -0.5 * log(2 * M_PI * cv[e]) - 0.5 * pow(v[t * D + e] - mu[e], 2) / cv[e];
                    rj[k] = exp(l);
                    z += rj[k];
                }
                for (int k = 0; k < M; k++) {
                    const double r = gamma[t * S + j] * rj[k] / z;
                    const double *mu = ef_ssdbn_mean(m, 1, j, k), *cv = ef_ssdbn_cov(m, 1, j, k);
                    num += r * mu[d] / cv[d];
                    den += r / cv[d];
                }
            }
            out[t * D + d] = num / den;
        }
}

EF_TEST(test_single_state_single_mixture_gives_the_mean)
{
    g_rng = 0x6b0f16a14fcec293ull; /* its draws of the one-file order (synth_util.h) */
    for (int full = 0; full <= 1; full++) {
        EfSsdbn *m = random_model(1, 2, 1, 5, full, 1);
        const int T = 7;
        double ea[14], fap[35];
        sample_model(m, T, ea, NULL);
        for (int meth = 0; meth < 2; meth++) {
            EfSynthOpts o = paper_opts(); /* the paper's method */
            o.method = meth ? EF_SYNTH_POSTERIOR : EF_SYNTH_NBEST;
            EfSynthInfo info;
            assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap, NULL, &info), 0);
            const double *mu = ef_ssdbn_mean(m, 1, 0, 0);
            for (int t = 0; t < T; t++)
                for (int d = 0; d < 5; d++) assert_true(fabs(fap[t * 5 + d] - mu[d]) < 1e-9);
        }
        ef_ssdbn_free(m);
    }
}

/* The first estimate is Eq. 6 as printed (weights c, E-only state posterior), and every EM
 * iteration equals a brute-force EM update over all paths and mixtures. */
EF_TEST(test_em_iterations_match_brute_force)
{
    EfSsdbn *m = random_model(3, 2, 3, 2, 0, 1);
    const int T = 8, D = 2;
    double ea[16], v[16], ref[16], fap[16];
    sample_model(m, T, ea, v);
    bf_em_update(m, ea, NULL, T, ref); /* V^(0) */
    for (int k = 0; k <= 4; k++) {
        EfSynthOpts o = paper_opts(); /* the paper's method */
        o.max_iters = k;
        o.tol = 0;
        EfSynthInfo info;
        double lps[8];
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap, lps, &info), 0);
        assert_int_equal(info.iters, k);
        for (int i = 0; i < T * D; i++) assert_true(fabs(fap[i] - ref[i]) < 1e-8 * (1 + fabs(ref[i])));
        /* log p(E, V^(k)) by brute force */
        assert_true(fabs(lps[k] - bf_posterior(m, ea, ref, T, NULL)) < 1e-8 * fabs(lps[k]));
        assert_true(fabs(info.logp_e - bf_posterior(m, ea, NULL, T, NULL)) < 1e-8 * fabs(info.logp_e));
        double next[16];
        bf_em_update(m, ea, ref, T, next);
        memcpy(ref, next, sizeof next);
    }
    ef_ssdbn_free(m);
}

EF_TEST(test_nbest_with_all_paths_equals_posterior)
{
    for (int end_last = 0; end_last <= 1; end_last++) {
        EfSsdbn *m = random_model(3, 2, 2, 3, 0, end_last);
        const int T = 7, D = 3;
        double ea[14], a[21], b[21], c[21];
        sample_model(m, T, ea, NULL);
        EfSynthOpts o = paper_opts(); /* the paper's method */
        o.max_iters = 6;
        o.tol = 0;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, a, NULL, NULL), 0);
        o.method = EF_SYNTH_NBEST;
        o.n_best = 1000; /* more than the 64 paths of 7 frames */
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, b, NULL, NULL), 0);
        for (int i = 0; i < T * D; i++) assert_true(fabs(a[i] - b[i]) < 1e-7 * (1 + fabs(a[i])));
        /* and with a single path it is something else (the test can fail) */
        o.n_best = 1;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, c, NULL, NULL), 0);
        double diff = 0;
        for (int i = 0; i < T * D; i++) diff = fmax(diff, fabs(a[i] - c[i]));
        assert_true(diff > 1e-6);
        ef_ssdbn_free(m);
    }
}

/* The default topology (the chain made bidirectional): EM is exact (monotone, log p that of the
 * bidirectional model); on a two-state model whose states are "neutral" and "apex" the FAPs
 * follow a curve up, back down and up again, where the paper's chain stays up. */
EF_TEST(test_bidirectional_follows_the_curve)
{
    g_rng = 0x42e405854956ab80ull; /* its draws of the one-file order (synth_util.h) */
    EfSsdbn *m = random_model(4, 3, 4, 12, 0, 1);
    const int T = 80, D = 12;
    double *ea = malloc(sizeof(double) * T * 2), *fap = malloc(sizeof(double) * T * D);
    sample_model(m, T, ea, NULL);
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    EfSynthInfo info;
    estimate_never_falls(m, ea, T, &o, 20, fap, &info);
    EfSsdbn *bm = ef_ssdbn_clone(m);
    assert_int_equal(ef_ssdbn_make_bidirectional(bm), 0);
    double check;
    assert_int_equal(ef_synth_loglik_ev(bm, ea, fap, T, &check), 0);
    assert_true(fabs(check - info.logp) < 1e-9 * fabs(check));
    /* the bidirectional model given explicitly gives the same estimate */
    double *fap2 = malloc(sizeof(double) * T * D);
    assert_int_equal(ef_synth_estimate(bm, ea, T, &o, fap2, NULL, NULL), 0);
    for (int i = 0; i < T * D; i++) assert_true(fap2[i] == fap[i]);
    o.method = EF_SYNTH_NBEST;
    o.topology = EF_SYNTH_TOPO_BIDIR;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap2, NULL, NULL), EF_ERR_RANGE);
    o.topology = EF_SYNTH_TOPO_CHAIN;
    assert_int_equal(ef_synth_estimate(bm, ea, T, &o, fap2, NULL, NULL), EF_ERR_RANGE);
    free(fap2);
    ef_ssdbn_free(bm);
    ef_ssdbn_free(m);
    /* neutral / apex: state 0 at (E, A) = 0 with FAPs 0, state 1 at (0.7, 0.5) with FAPs 100 */
    EfSsdbn *h = ef_ssdbn_new(2, 1, 1, 2, D, 0, 0);
    double mu0[2] = {0, 0}, mu1[2] = {0.7, 0.5}, ce[2] = {0.01, 0.01}, v0[12] = {0}, v1[12], cv[12];
    for (int d = 0; d < D; d++) v1[d] = 100, cv[d] = 25;
    assert_int_equal(ef_ssdbn_set_gaussian(h, 0, 0, 0, mu0, ce), 0);
    assert_int_equal(ef_ssdbn_set_gaussian(h, 0, 1, 0, mu1, ce), 0);
    assert_int_equal(ef_ssdbn_set_gaussian(h, 1, 0, 0, v0, cv), 0);
    assert_int_equal(ef_ssdbn_set_gaussian(h, 1, 1, 0, v1, cv), 0);
    assert_int_equal(ef_ssdbn_set_self_loop(h, 0, 0.9), 0);
    for (int t = 0; t < T; t++) { /* up on 10..29 and 50..69 */
        const int up = (t >= 10 && t < 30) || (t >= 50 && t < 70);
        ea[2 * t] = up ? 0.7 : 0.0;
        ea[2 * t + 1] = up ? 0.5 : 0.0;
    }
    ef_synth_opts_default(&o);
    assert_int_equal(ef_synth_estimate(h, ea, T, &o, fap, NULL, NULL), 0);
    for (int t = 0; t < T; t++) {
        const int up = (t >= 10 && t < 30) || (t >= 50 && t < 70);
        assert_true(fabs(fap[t * D] - (up ? 100.0 : 0.0)) < 1e-3);
    }
    o.topology = EF_SYNTH_TOPO_CHAIN;
    assert_int_equal(ef_synth_estimate(h, ea, T, &o, fap, NULL, NULL), 0);
    /* the paper's chain cannot come back between the bumps: the E-only default keeps frame 40
     * near the apex (98.5: a little posterior on the path that waits in state 0 for the second
     * bump), EM iterations settle on the apex */
    assert_true(fap[40 * D] > 95.0);
    o.max_iters = 10;
    assert_int_equal(ef_synth_estimate(h, ea, T, &o, fap, NULL, NULL), 0);
    assert_true(fap[40 * D] > 99.0);
    ef_ssdbn_free(h);
    free(ea);
    free(fap);
}

EF_TEST(test_posterior_em_is_monotone)
{
    for (int full = 0; full <= 1; full++) {
        EfSsdbn *m = random_model(4, 3, 4, 12, full, 1);
        const int T = 60, D = 12;
        double *ea = malloc(sizeof(double) * T * 2), *fap = malloc(sizeof(double) * T * D);
        sample_model(m, T, ea, NULL);
        EfSynthOpts o = paper_opts(); /* the paper's method */
        o.max_iters = 25;
        o.tol = 0;
        double lps[26];
        EfSynthInfo info;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, fap, lps, &info), 0);
        assert_int_equal(info.iters, 25);
        for (int k = 1; k <= 25; k++) assert_true(lps[k] >= lps[k - 1] - 1e-9 * fabs(lps[k]));
        assert_true(lps[25] > lps[0]);
        double check;
        assert_int_equal(ef_synth_loglik_ev(m, ea, fap, T, &check), 0);
        assert_true(fabs(check - info.logp) < 1e-9 * fabs(check));
        free(ea);
        free(fap);
        ef_ssdbn_free(m);
    }
}

EF_TEST(test_pick_model_and_errors)
{
    g_rng = 0xb805b4490d50b1a3ull; /* its draws of the one-file order (synth_util.h) */
    EfSsdbn *ms[3];
    for (int i = 0; i < 3; i++) ms[i] = random_model(3, 2, 2, 3, 0, 1);
    const int T = 40;
    double ea[80], lp[3], fap[120];
    for (int truth = 0; truth < 3; truth++) {
        sample_model(ms[truth], T, ea, NULL);
        int best = ef_synth_pick_model((const EfSsdbn *const *)ms, 3, ea, T, lp);
        assert_true(best >= 0);
        for (int i = 0; i < 3; i++) assert_true(lp[best] >= lp[i]);
        assert_true(isfinite(lp[best]));
        assert_true(fabs(lp[best] - bf_posterior(ms[best], ea, NULL, 12, NULL)) > 0);
    }
    /* fewer frames than states with the end constraint: no path */
    EfSynthOpts co;
    ef_synth_opts_default(&co);
    co.topology = EF_SYNTH_TOPO_CHAIN;
    assert_int_equal(ef_synth_estimate(ms[0], ea, 2, &co, fap, NULL, NULL), EF_ERR_RANGE);
    /* the default (bidirectional, no end constraint) has paths of any length */
    assert_int_equal(ef_synth_estimate(ms[0], ea, 2, NULL, fap, NULL, NULL), 0);
    assert_true(ef_synth_pick_model((const EfSsdbn *const *)ms, 3, ea, 2, lp) < 0);
    EfSynthMethod meth;
    assert_int_equal(ef_synth_method_parse("mlpg", &meth), 0);
    assert_int_equal(meth, EF_SYNTH_MLPG);
    assert_int_equal(ef_synth_method_parse("viterbi", &meth), EF_ERR_USAGE);
    for (int i = 0; i < 3; i++) ef_ssdbn_free(ms[i]);
}

/* Brute force over all S^T state paths of a chain with stay/up/down transitions (read back
 * through the model's getters): the E-only state posteriors of frames 0..T-1 (diagonal). */
static void bf_posterior_tri(const EfSsdbn *m, const double *ea, int T, double *gamma)
{
    const int S = ef_ssdbn_n_states(m);
    const double we = ef_ssdbn_stream_weight(m, 0);
    long total = 1;
    for (int t = 0; t < T; t++) total *= S;
    double ref = NAN, tot = 0;
    memset(gamma, 0, sizeof(double) * T * S);
    for (long code = 0; code < total; code++) {
        int q[16];
        long c = code;
        for (int t = 0; t < T; t++) q[t] = (int)(c % S), c /= S;
        if (q[0] != 0) continue;
        double lp = 0;
        int ok = 1;
        for (int t = 1; t < T && ok; t++) {
            const int a = q[t - 1], b = q[t];
            const double p = b == a ? (a == S - 1 ? 1.0 - ef_ssdbn_down_prob(m, a) : ef_ssdbn_self_loop(m, a))
                             : b == a + 1 ? ef_ssdbn_up_prob(m, a)
                             : b == a - 1 ? ef_ssdbn_down_prob(m, a)
                                          : 0.0;
            if (!(p > 0)) ok = 0;
            else lp += log(p);
        }
        if (!ok) continue;
        for (int t = 0; t < T; t++) lp += we * bf_gmm(m, 0, q[t], ea + 2 * t);
        if (isnan(ref)) ref = lp;
        const double w = exp(lp - ref);
        tot += w;
        for (int t = 0; t < T; t++) gamma[t * S + q[t]] += w;
    }
    for (int i = 0; i < T * S; i++) gamma[i] /= tot;
}

/* Eq. 6 at one frame of a 3-state, 2-mixture model: got (D values) is the mean of the
 * v-stream Gaussians weighted by the state posteriors gamma (3 values), the mixture weights
 * and the precisions. */
static void check_eq6_frame(const EfSsdbn *m, const double *gamma, const double *got, int D)
{
    for (int d = 0; d < D; d++) {
        double num = 0, den = 0;
        for (int j = 0; j < 3; j++)
            for (int k = 0; k < 2; k++) {
                const double r = gamma[j] * exp(ef_ssdbn_log_weight(m, 1, j, k));
                const double *mu = ef_ssdbn_mean(m, 1, j, k), *cv = ef_ssdbn_cov(m, 1, j, k);
                num += r * mu[d] / cv[d];
                den += r / cv[d];
            }
        assert_true(fabs(got[d] - num / den) < 1e-8 * (1 + fabs(num / den)));
    }
}

/* Online with the bidirectional topology (the review mode's live face): fixed-lag posteriors
 * equal brute force over every path of the chain made bidirectional; the chain topology is
 * ef_synth_online_new's, bit for bit. */
EF_TEST(test_online_bidirectional_matches_brute_force)
{
    EfSsdbn *m = random_model(3, 2, 2, 2, 0, 0);
    EfSsdbn *bi = ef_ssdbn_clone(m);
    assert_int_equal(ef_ssdbn_make_bidirectional(bi), 0);
    assert_true(ef_ssdbn_bidirectional(bi));
    const int T = 8, D = 2;
    double ea[16], got[16], ref_chain[16];
    sample_model(m, T, ea, NULL);
    for (int lag = 0; lag <= 2; lag++) {
        EfSynthOnline *on = ef_synth_online_new_topology(m, lag, 0, EF_SYNTH_TOPO_AUTO);
        EfSynthOnline *ch = ef_synth_online_new_topology(m, lag, 0, EF_SYNTH_TOPO_CHAIN);
        EfSynthOnline *old = ef_synth_online_new(m, lag, 0);
        assert_non_null(on);
        assert_non_null(ch);
        assert_non_null(old);
        int n = 0, f;
        double tmp[2];
        for (int t = 0; t < T; t++) {
            int r = ef_synth_online_push(on, ea + 2 * t, got + D * n, &f);
            assert_true(r >= 0);
            n += r;
            r = ef_synth_online_push(ch, ea + 2 * t, ref_chain + D * (t - lag >= 0 ? t - lag : 0), &f);
            assert_true(r >= 0);
            if (r) {
                assert_int_equal(ef_synth_online_push(old, ea + 2 * t, tmp, &f), 1);
                assert_memory_equal(tmp, ref_chain + D * f, sizeof tmp);
            } else {
                assert_int_equal(ef_synth_online_push(old, ea + 2 * t, tmp, &f), 0);
            }
        }
        while (ef_synth_online_flush(on, got + D * n, &f) == 1) n++;
        assert_int_equal(n, T);
        for (int fr = 0; fr < T; fr++) {
            const int last = fr + lag < T - 1 ? fr + lag : T - 1;
            double gamma[16 * 3];
            bf_posterior_tri(bi, ea, last + 1, gamma);
            check_eq6_frame(bi, gamma + fr * 3, got + fr * D, D);
        }
        ef_synth_online_free(on);
        ef_synth_online_free(ch);
        ef_synth_online_free(old);
    }
    ef_ssdbn_free(bi);
    ef_ssdbn_free(m);
}

/* Online: fixed-lag smoothed posteriors equal brute force over the frames seen so far. */
EF_TEST(test_online_matches_brute_force)
{
    EfSsdbn *m = random_model(3, 2, 2, 2, 0, 0);
    const int T = 10, D = 2;
    double ea[20], got[20];
    sample_model(m, T, ea, NULL);
    for (int lag = 0; lag <= 3; lag++) {
        EfSynthOnline *on = ef_synth_online_new(m, lag, 0);
        assert_non_null(on);
        int nout = 0, f;
        for (int t = 0; t < T; t++) {
            int r = ef_synth_online_push(on, ea + 2 * t, got + D * nout, &f);
            assert_true(r >= 0);
            if (r) {
                assert_int_equal(f, nout);
                nout++;
            }
        }
        assert_int_equal(nout, T - lag);
        while (ef_synth_online_flush(on, got + D * nout, &f) == 1) {
            assert_int_equal(f, nout);
            nout++;
        }
        assert_int_equal(nout, T);
        /* reference: frame f's posterior from frames 0..min(f+lag, T-1), then Eq. 6 with c */
        for (int fr = 0; fr < T; fr++) {
            const int last = fr + lag < T - 1 ? fr + lag : T - 1;
            double gamma[64 * 3];
            bf_posterior(m, ea, NULL, last + 1, gamma);
            check_eq6_frame(m, gamma + fr * 3, got + fr * D, D);
        }
        ef_synth_online_free(on);
    }
    ef_synth_online_free(NULL);
    ef_ssdbn_free(m);

    /* local EM at the frame: a single-state model (gamma = 1) makes it the GMM mode search,
     * so log GMM(v) must not decrease with more local iterations, and must rise overall */
    m = random_model(1, 1, 4, 2, 0, 0);
    double prev = -INFINITY, first = 0, last = 0;
    for (int it = 0; it <= 8; it++) {
        EfSynthOnline *on = ef_synth_online_new(m, 0, it);
        assert_non_null(on);
        double v[2], sll[1];
        int f;
        assert_int_equal(ef_synth_online_push(on, ea, v, &f), 1);
        assert_int_equal(ef_ssdbn_stream_loglik(m, 1, v, 1, sll, NULL), 0);
        assert_true(sll[0] >= prev - 1e-9);
        if (it == 0) first = sll[0];
        last = sll[0];
        prev = sll[0];
        ef_synth_online_free(on);
    }
    assert_true(last > first);
    ef_ssdbn_free(m);
}

/* ---------------------------------------------------------------- metrics */

EF_TEST(test_metrics_closed_forms)
{
    const double x[5] = {1, 2, 3, 4, 5}, y[10] = {2, 0, 4, 0, 6, 0, 8, 0, 10, 0}, q[5] = {0, 1, 4, 9, 16};
    assert_true(fabs(ef_stats_rmse(x, 1, x, 1, 5)) < 1e-15);
    assert_true(fabs(ef_stats_rmse(x, 1, y, 2, 5) - sqrt((1 + 4 + 9 + 16 + 25) / 5.0)) < 1e-12);
    assert_true(fabs(ef_stats_pearson(x, 1, y, 2, 5) - 1.0) < 1e-12);
    const double neg[5] = {5, 4, 3, 2, 1};
    assert_true(fabs(ef_stats_pearson(x, 1, neg, 1, 5) + 1.0) < 1e-12);
    assert_true(isnan(ef_stats_pearson(x, 1, y + 1, 2, 5))); /* constant */
    assert_true(fabs(ef_stats_smoothness(x, 1, 5)) < 1e-15);  /* linear: zero curvature */
    assert_true(fabs(ef_stats_smoothness(q, 1, 5) - 4.0) < 1e-12); /* second difference 2 */
}

/* Why the default runs no EM iterations (docs/synthesis.md): an apex state whose FAP mixture
 * holds three subject intensities (100 / 200 / 300 FAPU, the weakest the commonest). The default
 * estimate of a frame held in that state is Eq. 6, the components' means weighted by c P
 * (computed here from the parameters); EM iterations climb to a mode of p(E, V): one
 * component's mean, the commonest and weakest one, so the apex shrinks. */
EF_TEST(test_default_keeps_the_apex_em_takes_a_component)
{
    const int D = 12, T = 40;
    EfSsdbn *h = ef_ssdbn_new(2, 1, 3, 2, D, 0, 0);
    assert_non_null(h);
    ef_ssdbn_set_end_last(h, 0);
    const double mu0[2] = {0, 0}, mu1[2] = {0.7, 0.5}, ce[2] = {0.01, 0.01};
    const double level[3] = {100, 200, 300}, var[3] = {100, 400, 900}, w1[3] = {0.5, 0.3, 0.2}, w0[3] = {1, 1, 1};
    double v[12], cv[12];
    assert_int_equal(ef_ssdbn_set_gaussian(h, 0, 0, 0, mu0, ce), 0);
    assert_int_equal(ef_ssdbn_set_gaussian(h, 0, 1, 0, mu1, ce), 0);
    assert_int_equal(ef_ssdbn_set_weights(h, 1, 0, w0), 0);
    assert_int_equal(ef_ssdbn_set_weights(h, 1, 1, w1), 0);
    for (int k = 0; k < 3; k++) {
        for (int d = 0; d < D; d++) v[d] = 0, cv[d] = 25;
        assert_int_equal(ef_ssdbn_set_gaussian(h, 1, 0, k, v, cv), 0);
        for (int d = 0; d < D; d++) v[d] = level[k] * (d % 2 ? -1 : 1), cv[d] = var[k];
        assert_int_equal(ef_ssdbn_set_gaussian(h, 1, 1, k, v, cv), 0);
    }
    assert_int_equal(ef_ssdbn_set_self_loop(h, 0, 0.9), 0);
    double ea[80], fap[40 * 12];
    for (int t = 0; t < T; t++) ea[2 * t] = t < 10 ? 0 : 0.7, ea[2 * t + 1] = t < 10 ? 0 : 0.5;
    double num = 0, den = 0; /* Eq. 6 in the apex state: sum c P mu / sum c P */
    for (int k = 0; k < 3; k++) num += w1[k] / var[k] * level[k], den += w1[k] / var[k];
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    assert_int_equal(o.max_iters, 0);
    EfSynthInfo info;
    assert_int_equal(ef_synth_estimate(h, ea, T, &o, fap, NULL, &info), 0);
    assert_int_equal(info.method, EF_SYNTH_POSTERIOR); /* auto, no deltas */
    for (int d = 0; d < D; d++) assert_true(fabs(fap[30 * D + d] - (d % 2 ? -1 : 1) * num / den) < 1e-6);
    o.max_iters = 10;
    assert_int_equal(ef_synth_estimate(h, ea, T, &o, fap, NULL, &info), 0);
    assert_true(info.iters >= 1);
    for (int d = 0; d < D; d++) assert_true(fabs(fap[30 * D + d] - (d % 2 ? -1 : 1) * level[0]) < 0.5);
    fprintf(stderr, "apex: default (Eq. 6) %.1f FAPU, after EM %.1f (the commonest component's mean %.0f)\n", num / den,
            fap[30 * D], level[0]);
    ef_ssdbn_free(h);
}

EF_TEST_MAIN(test_single_state_single_mixture_gives_the_mean, test_em_iterations_match_brute_force,
             test_nbest_with_all_paths_equals_posterior, test_posterior_em_is_monotone,
             test_pick_model_and_errors, test_online_matches_brute_force,
             test_online_bidirectional_matches_brute_force, test_metrics_closed_forms,
             test_bidirectional_follows_the_curve, test_default_keeps_the_apex_em_takes_a_component)
