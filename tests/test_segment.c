/* Tests of synth/segment.h (the models of a set joined through neutral; the workflow that calls
 * it, synth/run.h, is tested in test_segment_run.c): the composite's forward-backward, its
 * E-only posterior under the segments' restriction and its online estimator against brute force
 * over every state path (transitions written here from the header's definition); the segments
 * and the shortest stretch; a sad -> neutral -> happy curve with models trained on simulated
 * sequences (the criteria). */
#include "tests/segment_util.h"

static uint64_t g_seed_curve = 0x9E3779B97F4A7C15ULL; /* the session curve's noise */

/* A random diagonal model: S states, M mixtures per stream, dim_e 2, dim_v Dv; state j's means
 * around j (e) and 30 j (v). */
static EfSsdbn *random_model(int S, int M, int Dv)
{
    EfSsdbn *m = ef_ssdbn_new(S, M, M, 2, Dv, 0, 0);
    assert_non_null(m);
    ef_ssdbn_set_end_last(m, 0);
    double w[8], mu[16], cov[16];
    for (int j = 0; j < S; j++) {
        if (j < S - 1) assert_int_equal(ef_ssdbn_set_self_loop(m, j, 0.3 + 0.6 * urand()), 0);
        for (int s = 0; s < 2; s++) {
            const int D = s ? Dv : 2;
            for (int k = 0; k < M; k++) w[k] = 0.2 + urand();
            assert_int_equal(ef_ssdbn_set_weights(m, s, j, w), 0);
            for (int k = 0; k < M; k++) {
                for (int d = 0; d < D; d++) mu[d] = (s ? 30.0 : 0.4) * (urand() - 0.5 + j);
                for (int d = 0; d < D; d++) cov[d] = (s ? 20.0 : 0.08) * (0.5 + urand());
                assert_int_equal(ef_ssdbn_set_gaussian(m, s, j, k, mu, cov), 0);
            }
        }
    }
    return m;
}

/* log GMM of stream s, state j of m at y (diagonal), from the parameters */
static double bf_gmm(const EfSsdbn *m, int s, int j, const double *y)
{
    const int M = ef_ssdbn_n_mix(m, s), D = ef_ssdbn_dim(m, s);
    double tot = 0;
    for (int k = 0; k < M; k++) {
        const double *mu = ef_ssdbn_mean(m, s, j, k), *cv = ef_ssdbn_cov(m, s, j, k);
        double l = ef_ssdbn_log_weight(m, s, j, k);
        for (int d = 0; d < D; d++) l += -0.5 * log(2 * M_PI * cv[d]) - 0.5 * (y[d] - mu[d]) * (y[d] - mu[d]) / cv[d];
        tot += exp(l);
    }
    return log(tot);
}

/* The composite of n models written from segment.h's definition: global state q -> (model,
 * state); transition probability a -> b (each chain bidirectional, the heads one hub). */
typedef struct {
    int n, N, model[16], state[16], first[8];
    const EfSsdbn *bi[8]; /* the models made bidirectional */
} Comp;

static double comp_trans(const Comp *c, int a, int b)
{
    const int ma = c->model[a], sa = c->state[a], mb = c->model[b], sb = c->state[b];
    const EfSsdbn *m = c->bi[ma];
    const int S = ef_ssdbn_n_states(m);
    const double stay = sa + 1 < S ? ef_ssdbn_self_loop(m, sa) : 1.0 - ef_ssdbn_down_prob(m, sa);
    if (sa == 0 && sb == 0 && c->n > 1) return stay / c->n; /* head -> any head, evenly */
    if (ma != mb) return 0;
    if (sb == sa) return c->n > 1 && sa == 0 ? 0 : stay;
    if (sb == sa + 1) return ef_ssdbn_up_prob(m, sa);
    if (sb == sa - 1) return ef_ssdbn_down_prob(m, sa);
    return 0;
}

static void comp_init(Comp *c, EfSsdbn **bi, EfSsdbn *const *models, int n)
{
    memset(c, 0, sizeof *c);
    c->n = n;
    for (int i = 0; i < n; i++) {
        bi[i] = ef_ssdbn_clone(models[i]);
        assert_int_equal(ef_ssdbn_make_bidirectional(bi[i]), 0);
        c->bi[i] = bi[i];
        c->first[i] = c->N;
        for (int j = 0; j < ef_ssdbn_n_states(models[i]); j++, c->N++) {
            c->model[c->N] = i;
            c->state[c->N] = j;
        }
    }
}

/* Brute force over all N^T paths (allow: T x N flags or NULL; each weighted state's log density
 * at least floor): the E-only state posteriors (T x N) and log p(E). */
static double bf_comp_posterior(const Comp *c, const double *ea, int T, const unsigned char *allow, double floor, double *gamma)
{
    long total = 1;
    for (int t = 0; t < T; t++) total *= c->N;
    double ref = NAN, tot = 0;
    memset(gamma, 0, sizeof(double) * T * c->N);
    for (long code = 0; code < total; code++) {
        int q[12];
        long k = code;
        for (int t = 0; t < T; t++) q[t] = (int)(k % c->N), k /= c->N;
        if (c->state[q[0]] != 0) continue;
        double lp = -log((double)c->n);
        int ok = 1;
        for (int t = 0; t < T && ok; t++) {
            if (allow && !allow[t * c->N + q[t]]) ok = 0;
            if (t > 0) {
                const double p = comp_trans(c, q[t - 1], q[t]);
                if (!(p > 0)) ok = 0;
                else lp += log(p);
            }
        }
        if (!ok) continue;
        for (int t = 0; t < T; t++)
            lp += fmax(floor, ef_ssdbn_stream_weight(c->bi[0], 0) * bf_gmm(c->bi[c->model[q[t]]], 0, c->state[q[t]], ea + 2 * t));
        if (isnan(ref)) ref = lp;
        const double w = exp(lp - ref);
        tot += w;
        for (int t = 0; t < T; t++) gamma[t * c->N + q[t]] += w;
    }
    for (int i = 0; i < T * c->N; i++) gamma[i] /= tot;
    return ref + log(tot);
}

/* Eq. 6 at one frame: the precision-weighted mean of every composite state's v Gaussians,
 * weighted by gamma (N values) and the mixture weights. */
static void check_eq6(const Comp *c, const double *gamma, const double *got, int D)
{
    for (int d = 0; d < D; d++) {
        double num = 0, den = 0;
        for (int q = 0; q < c->N; q++) {
            const EfSsdbn *m = c->bi[c->model[q]];
            for (int k = 0; k < ef_ssdbn_n_mix(m, 1); k++) {
                const double r = gamma[q] * exp(ef_ssdbn_log_weight(m, 1, c->state[q], k));
                const double *mu = ef_ssdbn_mean(m, 1, c->state[q], k), *cv = ef_ssdbn_cov(m, 1, c->state[q], k);
                num += r * mu[d] / cv[d];
                den += r / cv[d];
            }
        }
        if (!(fabs(got[d] - num / den) < 1e-8 * (1 + fabs(num / den))))
            fail_msg("Eq. 6 FAP %d: got %.12g, brute force %.12g", d, got[d], num / den);
    }
}

/* ---------------------------------------------------------------- kernels vs brute force */

/* The restricted E-only estimate (iteration 0, Eq. 6 as printed) and log p(E) of the
 * composite of two models, for segments that switch between them through neutral, equal brute
 * force over every path; so does the online composite (every lag, unrestricted). */
static void test_composite_matches_brute_force(void **state)
{
    (void)state;
    /* three models; the segments name two, so the third is cut to its first state (segment.c) */
    EfSsdbn *models[3] = {random_model(2, 2, 2), random_model(3, 2, 2), random_model(2, 2, 2)}, *bi[3];
    Comp c;
    comp_init(&c, bi, models, 3);
    const int T = 7, D = 2, N = c.N;
    double ea[14], fap[14], gamma[7 * 7];
    for (int t = 0; t < T; t++) {
        ea[2 * t] = 0.3 * sin(t) + 0.1 * nrand();
        ea[2 * t + 1] = 0.2 * cos(0.7 * t) + 0.1 * nrand();
    }
    EfSynthSet *s = ef_synth_set_new((const EfSsdbn *const *)models, NULL, 3);
    assert_non_null(s);
    assert_int_equal(ef_synth_set_size(s), 3);
    assert_int_equal(ef_synth_set_states(s), N);
    /* model 0 on frames 0-1, neutral 2-3, model 1 on 4-6 */
    const EfSynthSeg seg[3] = {{0, 1, 0}, {2, 3, EF_SYNTH_NEUTRAL}, {4, 6, 1}};
    unsigned char allow[7 * 7];
    for (int t = 0; t < T; t++)
        for (int q = 0; q < N; q++) {
            const int lab = t <= 1 ? 0 : t <= 3 ? -1 : 1;
            allow[t * N + q] = c.state[q] == 0 || c.model[q] == lab || (lab == -1 && (c.model[q] == 0 || c.model[q] == 1));
        }
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    o.max_iters = 0;
    EfSynthInfo info;
    assert_int_equal(ef_synth_estimate_set(NULL, s, ea, T, &o, seg, 3, fap, NULL, &info), 0);
    const double lp = bf_comp_posterior(&c, ea, T, allow, -INFINITY, gamma);
    fprintf(stderr, "composite: log p(E) %.9f, brute force %.9f\n", info.logp_e, lp);
    assert_true(fabs(info.logp_e - lp) < 1e-9 * (1 + fabs(lp)));
    for (int t = 0; t < T; t++) check_eq6(&c, gamma + t * N, fap + t * D, D);
    /* segments that do not cover the curve are refused */
    const EfSynthSeg gap[2] = {{0, 2, 0}, {4, 6, 1}};
    assert_int_equal(ef_synth_estimate_set(NULL, s, ea, T, &o, gap, 2, fap, NULL, NULL), EF_ERR_RANGE);
    o.method = EF_SYNTH_NBEST;
    assert_int_equal(ef_synth_estimate_set(NULL, s, ea, T, &o, seg, 3, fap, NULL, NULL), EF_ERR_USAGE);
    /* online: the smoothed posterior of frame f given frames 0..f+lag, unrestricted, with the
     * density floor; the curve gets a far frame (3) for the floor to act */
    ea[6] = -1, ea[7] = 1;
    const double floor = log(EF_SYNTH_ONLINE_E_FLOOR / 4);
    for (int lag = 0; lag <= 2; lag++) {
        EfSynthOnline *on = ef_synth_online_new_set(s, lag, 0);
        assert_non_null(on);
        assert_int_equal(ef_synth_online_model(on), EF_SYNTH_NEUTRAL);
        double got[14];
        int n = 0, f;
        for (int t = 0; t < T; t++) {
            const int r = ef_synth_online_push(on, ea + 2 * t, got + D * n, &f);
            assert_true(r >= 0);
            n += r;
        }
        while (ef_synth_online_flush(on, got + D * n, &f) == 1) n++;
        assert_int_equal(n, T);
        for (int fr = 0; fr < T; fr++) {
            const int last = fr + lag < T - 1 ? fr + lag : T - 1;
            bf_comp_posterior(&c, ea, last + 1, NULL, floor, gamma);
            check_eq6(&c, gamma + fr * N, got + fr * D, D);
        }
        ef_synth_online_free(on);
    }
    ef_synth_set_free(s);
    for (int i = 0; i < 3; i++) {
        ef_ssdbn_free(models[i]);
        ef_ssdbn_free(bi[i]);
    }
}

/* ef_synth_net_fb on a hand-made net against a log-domain brute force, also where the scaled
 * pass underflows (the best emission on a state the prediction reaches with 1e-290) and must
 * hand over to the log domain. */
static void test_net_forward_backward(void **state)
{
    (void)state;
    EfSynthNet net;
    assert_int_equal(ef_synth_net_alloc(&net, 3, 2), 0); /* chain 0: states 0, 1; chain 1: state 2 */
    const int chain[3] = {0, 0, 1}, first[3] = {0, 2, 3};
    memcpy(net.chain, chain, sizeof chain);
    memcpy(net.first, first, sizeof first);
    const double stay[3] = {0, 1.0, 0}, up[3] = {1e-290, 0, 0}, down[3] = {0, 0.0, 0}, hub[2] = {0.5 * (1 - 1e-290), 0.5};
    memcpy(net.stay, stay, sizeof stay);
    memcpy(net.up, up, sizeof up);
    memcpy(net.down, down, sizeof down);
    memcpy(net.hub, hub, sizeof hub);
    const int T = 4, N = 3;
    double ll[12] = {-1, -50, -2, -700, 0, -700, -3, 0, -2, -1, 0, -4}; /* frame 1: state 1 best, reached with 1e-290 */
    double gamma[12], lp, bf_gamma[12] = {0}, scratch[64];
    assert_true(ef_synth_net_fb_scratch(&net, T) <= 64);
    assert_int_equal(ef_synth_net_fb(&net, ll, T, gamma, &lp, scratch), 0);
    /* brute force: A(a, b) from the same arrays, in the log domain */
    double lw[81], mx = -INFINITY;
    int n = 0;
    for (int code = 0; code < 81; code++) {
        int q[4], k = code;
        for (int t = 0; t < T; t++) q[t] = k % 3, k /= 3;
        double l = (q[0] == 0 || q[0] == 2) ? log(0.5) : -INFINITY;
        for (int t = 1; t < T; t++) {
            const int a = q[t - 1], b = q[t];
            double p = 0;
            if (a == b) p = net.stay[a];
            if (b == a + 1 && chain[a] == chain[b]) p = net.up[a];
            if (b == a - 1 && chain[a] == chain[b]) p = net.down[a];
            if (first[chain[a]] == a && first[chain[b]] == b) p += net.hub[chain[a]];
            l += log(p);
        }
        for (int t = 0; t < T; t++) l += ll[t * N + q[t]];
        lw[n++] = l;
        if (l > mx) mx = l;
    }
    double tot = 0;
    for (int i = 0; i < n; i++) tot += exp(lw[i] - mx);
    const double ref = mx + log(tot);
    for (int code = 0; code < 81; code++) {
        int q[4], k = code;
        for (int t = 0; t < T; t++) q[t] = k % 3, k /= 3;
        for (int t = 0; t < T; t++) bf_gamma[t * N + q[t]] += exp(lw[code] - ref);
    }
    fprintf(stderr, "net fb: log p %.12g, brute force %.12g\n", lp, ref);
    assert_true(fabs(lp - ref) < 1e-9 * fabs(ref));
    for (int i = 0; i < T * N; i++) assert_true(fabs(gamma[i] - bf_gamma[i]) < 1e-9);
    /* a NaN emission is refused; no allowed state at a frame is EF_ERR_RANGE */
    ll[5] = NAN;
    assert_int_equal(ef_synth_net_fb(&net, ll, T, gamma, &lp, scratch), EF_ERR_NUMERIC);
    for (int q = 0; q < N; q++) ll[3 + q] = -INFINITY;
    assert_int_equal(ef_synth_net_fb(&net, ll, T, gamma, &lp, scratch), EF_ERR_RANGE);
    ef_synth_net_free(&net);
}

/* ---------------------------------------------------------------- the set and segments */

static void test_set_checks_and_neutral(void **state)
{
    (void)state;
    EfSsdbn *a = random_model(3, 2, 12), *b = random_model(2, 3, 12);
    const EfSsdbn *ab[2] = {a, b};
    const char *names[2] = {"anger", "joy"};
    assert_null(ef_synth_set_new(ab, names, 2)); /* 2 and 3 mixtures */
    assert_int_equal(ef_error_code(), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "anger and joy differ in their (E, A) mixtures"));
    assert_null(ef_synth_set_new(ab, NULL, 0));
    const EfSsdbn *many[3] = {a, a, a};
    EfSsdbn *big = ef_ssdbn_new(30, 2, 2, 2, 12, 0, 0);
    const EfSsdbn *two_big[3] = {big, big, big};
    assert_null(ef_synth_set_new(two_big, NULL, 3)); /* 90 states */
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    /* the hub's neutral face: the mixture of the first states, each model 1/n (computed here) */
    EfSynthSet *s = ef_synth_set_new(many, NULL, 3);
    assert_non_null(s);
    assert_int_equal(ef_synth_set_dim(s), 12);
    double mean[12], sd[12];
    ef_synth_set_neutral(s, mean, sd);
    for (int k = 0; k < 12; k++) {
        double m1 = 0, m2 = 0;
        for (int j = 0; j < 2; j++) {
            const double w = exp(ef_ssdbn_log_weight(a, 1, 0, j)), mu = ef_ssdbn_mean(a, 1, 0, j)[k];
            m1 += w * mu;
            m2 += w * (mu * mu + ef_ssdbn_cov(a, 1, 0, j)[k]);
        }
        assert_true(fabs(mean[k] - m1) < 1e-9 * (1 + fabs(m1)));
        assert_true(fabs(sd[k] - sqrt(m2 - m1 * m1)) < 1e-9 * (1 + sd[k]));
    }
    ef_synth_set_free(s);
    ef_synth_set_free(NULL);
    ef_ssdbn_free(a);
    ef_ssdbn_free(b);
    ef_ssdbn_free(big);
}

/* Two clear emotions: state 0 neutral at (0, 0), apex states at (+-0.7, 0.4); the segments
 * follow the curve, a short excursion is neutral, a short dip between two stretches of one
 * emotion is filled, a dip between two emotions is kept. */

static void test_segments_and_shortest_stretch(void **state)
{
    (void)state;
    EfSsdbn *ms[2] = {clear_model(0.7, 0.4, 100), clear_model(-0.7, 0.4, -100)};
    EfSynthSet *s = ef_synth_set_new((const EfSsdbn *const *)ms, NULL, 2);
    assert_non_null(s);
    enum { T = 120 };
    double ea[2 * T];
    int want[T];
    for (int t = 0; t < T; t++) {
        /* model 0 on 10-39; a 4-frame neutral dip 40-43; model 0 on 44-59; neutral 60-69;
         * model 1 on 70-89; a 5-frame excursion of model 0 on 100-104 */
        const int lab = (t >= 10 && t < 40) || (t >= 44 && t < 60) || (t >= 100 && t < 105) ? 0 : t >= 70 && t < 90 ? 1 : -1;
        ea[2 * t] = lab == 0 ? 0.7 : lab == 1 ? -0.7 : 0.0;
        ea[2 * t + 1] = lab >= 0 ? 0.4 : 0.0;
        want[t] = lab;
    }
    EfSynthSeg seg[T];
    int n = 0;
    assert_int_equal(ef_synth_segment(NULL, s, ea, T, 0, seg, &n), 0);
    for (int i = 0; i < n; i++)
        for (int t = seg[i].first; t <= seg[i].last; t++) assert_int_equal(seg[i].model, want[t]);
    assert_int_equal(n, 9);
    /* the shortest stretch 8 frames: the 5-frame excursion is neutral, the 4-frame dip filled */
    assert_int_equal(ef_synth_segment(NULL, s, ea, T, 8, seg, &n), 0);
    const EfSynthSeg expect[5] = {{0, 9, -1}, {10, 59, 0}, {60, 69, -1}, {70, 89, 1}, {90, 119, -1}};
    assert_int_equal(n, 5);
    for (int i = 0; i < 5; i++) {
        assert_int_equal(seg[i].first, expect[i].first);
        assert_int_equal(seg[i].last, expect[i].last);
        assert_int_equal(seg[i].model, expect[i].model);
    }
    /* a dip between two different emotions stays, however short */
    for (int t = 60; t < 70; t++) ea[2 * t] = t < 68 ? 0.7 : 0.0, ea[2 * t + 1] = t < 68 ? 0.4 : 0.0;
    assert_int_equal(ef_synth_segment(NULL, s, ea, T, 8, seg, &n), 0);
    assert_int_equal(n, 5);
    assert_int_equal(seg[2].model, EF_SYNTH_NEUTRAL);
    assert_true(seg[2].last - seg[2].first + 1 <= 2 && seg[2].last - seg[2].first + 1 >= 1);
    /* the FAPs of each stretch come from its own model: +100 / -100 at the apexes, 0 between */
    double fap[12 * T];
    assert_int_equal(ef_synth_estimate_set(NULL, s, ea, T, NULL, seg, n, fap, NULL, NULL), 0);
    assert_true(fabs(fap[30 * 12] - 100) < 1e-3 && fabs(fap[80 * 12] + 100) < 1e-3 && fabs(fap[5 * 12]) < 1e-3);
    /* labels to segments */
    const int lab[6] = {-1, -1, 2, 2, 2, -1};
    assert_int_equal(ef_synth_segments_from_labels(lab, 6, seg), 3);
    assert_int_equal(seg[1].first, 2);
    assert_int_equal(seg[1].last, 4);
    assert_int_equal(ef_synth_segments_from_labels(lab, 0, seg), 0);
    /* the shortest stretch on labels: a 2-frame excursion goes, a 2-frame dip inside one
     * emotion is filled, a 1-frame gap between two emotions stays */
    int lab2[32], n2 = 0;
    const int runs[][2] = {{-1, 3}, {0, 2}, {-1, 5}, {1, 10}, {-1, 2}, {1, 5}, {-1, 1}, {0, 4}};
    for (int i = 0; i < 8; i++)
        for (int k = 0; k < runs[i][1]; k++) lab2[n2++] = runs[i][0];
    const int ns2 = ef_synth_segments_shortest(lab2, n2, 3, seg);
    assert_int_equal(ns2, 4);
    assert_true(seg[0].model == -1 && seg[0].last == 9);
    assert_true(seg[1].model == 1 && seg[1].first == 10 && seg[1].last == 26);
    assert_true(seg[2].model == -1 && seg[2].first == 27 && seg[2].last == 27);
    assert_true(seg[3].model == 0 && seg[3].first == 28);
    assert_int_equal(lab2[4], -1);
    assert_int_equal(lab2[21], 1);
    /* bad arguments, a NaN in the curve */
    assert_int_equal(ef_synth_segment(NULL, s, ea, 0, 0, seg, &n), EF_ERR_RANGE);
    ea[7] = NAN;
    assert_true(ef_synth_segment(NULL, s, ea, T, 0, seg, &n) < 0);
    ef_synth_set_free(s);
    ef_ssdbn_free(ms[0]);
    ef_ssdbn_free(ms[1]);
}

/* ---------------------------------------------------------------- a session's curve */

/* Six models trained as `emofap simulate` + `emofap train` make them (9 simulated subjects
 * per emotion, the trainer's defaults), in a model set built here. */
static EfModelSet *simulated_models(void)
{
    const EfSimProto *pr;
    const int np = ef_trainer_sim_prototypes(&pr);
    EfSimRng rng;
    ef_trainer_sim_seed(&rng, 7);
    EfSsdbn *models[16];
    const char *names[16];
    assert_true(np <= 16);
    for (int p = 0; p < np; p++) {
        enum { NS = 9 };
        double *obs[NS], *xe[NS], *xv[NS];
        EfSsdbnSeq seqs[NS];
        for (int i = 0; i < NS; i++) {
            const int T = 30 + (int)(21 * ef_trainer_sim_uniform(&rng));
            obs[i] = malloc(sizeof(double) * T * EF_OBS_DIM);
            xe[i] = malloc(sizeof(double) * T * 2);
            xv[i] = malloc(sizeof(double) * T * 12);
            assert_int_equal(ef_trainer_sim_sequence(&rng, &pr[p], T, obs[i]), 0);
            ef_ssdbn_split_obs(obs[i], T, 0, xe[i], xv[i]);
            seqs[i] = (EfSsdbnSeq){xe[i], xv[i], T};
        }
        EfSsdbnTrainOpts o;
        ef_ssdbn_train_opts_default(&o);
        models[p] = ef_ssdbn_train(seqs, NS, 2, 12, &o, NULL, NULL);
        assert_non_null(models[p]);
        names[p] = pr[p].name;
        for (int i = 0; i < NS; i++) {
            free(obs[i]);
            free(xe[i]);
            free(xv[i]);
        }
    }
    return set_of(np, names, models);
}

/* The curve of the issue: 472 frames at 25 fps, neutral, a rise to sadness (-0.65, -0.45)
 * on frames 20-50 held to 170, back to neutral by 200, a neutral valley to 260, a rise to
 * happiness (0.8, 0.45) by 290 held to the end; rater noise N(0, 0.02), the same draws (noise,
 * 2 T values) for every part: 0 both bumps, 1 the sad bump alone, 2 the happy one alone. */
static void session_curve(double *ea, int T, int part, const double *noise)
{
    for (int t = 0; t < T; t++) {
        const double bs = part != 2 ? ramp((t - 20) / 30.0) * (1 - ramp((t - 170) / 30.0)) : 0;
        const double bh = part != 1 ? ramp((t - 260) / 30.0) : 0;
        ea[2 * t] = fmax(-1, fmin(1, -0.65 * bs + 0.8 * bh + noise[2 * t]));
        ea[2 * t + 1] = fmax(-1, fmin(1, -0.45 * bs + 0.45 * bh + noise[2 * t + 1]));
    }
}

/* largest |v_t - v_{t-1}| of FAP k over frames a..b (inclusive) */
static double max_step(const double *fap, int k, int a, int b)
{
    double m = 0;
    for (int t = a + 1; t <= b; t++) m = fmax(m, fabs(fap[t * 12 + k] - fap[(t - 1) * 12 + k]));
    return m;
}

/* The criteria on a sad -> neutral -> happy curve: the segments; FAP 59 < 0 over the
 * sad stretch and > 0 over the happy one; the valley neutral (every FAP within the models'
 * neutral noise); at every switch, no frame-to-frame change of any FAP beyond the largest the
 * same models produce within one emotion (the sad model on the sad bump alone, the happy
 * model on the happy bump alone). Offline (the default, E-only, and 10 EM iterations) and
 * online (the default, no local EM, and 3 local EM steps). EM iterations pull a neutral frame
 * onto one of the hub's mixture components (the six models' first states: 24 neutral faces,
 * spread over the neutral noise), the single-emotion synthesis onto one of its own model's
 * four, so their steps differ by which component each lands on: under EM a FAP's step at a
 * switch may exceed the single-emotion one by up to one neutral sd (a neutral face to another;
 * docs/synthesis.md), the overall largest step keeps the bound. */
static void test_curve_crosses_emotions(void **state)
{
    (void)state;
    EfModelSet *ms = simulated_models();
    const int sad = ef_modelset_find(ms, "sadness"), happy = ef_modelset_find(ms, "happy");
    assert_true(sad >= 0 && happy >= 0);
    enum { T = 472 };
    static double ea[2 * T], ea_sad[2 * T], ea_happy[2 * T], noise[2 * T];
    if (getenv("EF_TEST_SEED")) g_seed_curve = strtoull(getenv("EF_TEST_SEED"), NULL, 0);
    g_rng = g_seed_curve; /* the same curve whichever tests ran before */
    for (int i = 0; i < 2 * T; i++) noise[i] = 0.02 * nrand();
    session_curve(ea, T, 0, noise);
    session_curve(ea_sad, T, 1, noise);
    session_curve(ea_happy, T, 2, noise);
    EfSynthSet *set = ef_synth_set_new((const EfSsdbn *const *)ms->models, (const char *const *)ms->names, ms->n);
    assert_non_null(set);
    double nmean[12], nsd[12], offset[12] = {0};
    ef_synth_set_neutral(set, nmean, nsd);
    ef_synth_set_free(set);
    /* how far each model's own neutral face (its first state's mean) is from the hub's */
    for (int i = 0; i < ms->n; i++)
        for (int k = 0; k < 12; k++) {
            double m1 = 0;
            for (int j = 0; j < ef_ssdbn_n_mix(ms->models[i], 1); j++)
                m1 += exp(ef_ssdbn_log_weight(ms->models[i], 1, 0, j)) * ef_ssdbn_mean(ms->models[i], 1, 0, j)[k];
            offset[k] = fmax(offset[k], fabs(m1 - nmean[k]));
        }
    for (int variant = 0; variant < 4; variant++) {
        EfSynthRunOpts o;
        ef_synth_run_opts_default(&o);
        assert_int_equal(o.synth.max_iters, 0); /* the default: E-only (posterior: no deltas here) */
        if (variant == 1) o.synth.max_iters = 10;
        if (variant >= 2) o.online_lag = 5;
        if (variant == 3) o.local_iters = 3;
        const char *const vnames[4] = {"default (E-only)", "posterior, 10 EM iterations", "online lag 5",
                                       "online lag 5, 3 local EM steps"};
        const char *vname = vnames[variant];
        const int em = variant == 1; /* neutral frames on a hub component: one neutral sd more per FAP */
        EfSynthRun r;
        if (ef_synth_run(NULL, ms, ea, T, &o, &r) != 0) fail_msg("%s", ef_error_message());
        fprintf(stderr, "%s:", vname);
        for (int i = 0; i < r.n_seg; i++)
            fprintf(stderr, " %d-%d %s", r.seg[i].first + 1, r.seg[i].last + 1, ef_synth_label_name(ms, r.seg[i].model));
        fprintf(stderr, "\n");
        /* the stretches: sad over its plateau, neutral in the valley, happy over its plateau */
        for (int t = 50; t < 170; t++) assert_int_equal(ef_synth_run_label(&r, t), sad);
        for (int t = 215; t < 245; t++) assert_int_equal(ef_synth_run_label(&r, t), EF_SYNTH_NEUTRAL);
        for (int t = 300; t < T; t++) assert_int_equal(ef_synth_run_label(&r, t), happy);
        int n_emo = 0;
        for (int i = 0; i < r.n_seg; i++) n_emo += r.seg[i].model != EF_SYNTH_NEUTRAL;
        assert_int_equal(n_emo, 2);
        double s59 = 0, h59 = 0, worst_valley = 0;
        for (int t = 50; t < 170; t++) {
            assert_true(r.fap[t * 12 + 10] < 0);
            s59 += r.fap[t * 12 + 10] / 120;
        }
        for (int t = 300; t < T; t++) {
            assert_true(r.fap[t * 12 + 10] > 0);
            h59 += r.fap[t * 12 + 10] / (T - 300);
        }
        for (int t = 215; t < 245; t++)
            for (int k = 0; k < 12; k++) {
                worst_valley = fmax(worst_valley, fabs(r.fap[t * 12 + k]) / nsd[k]);
                if (fabs(r.fap[t * 12 + k]) > nsd[k])
                    fail_msg("%s: valley frame %d FAP %d = %.1f, neutral noise %.1f", vname, t + 1, ef_obs_fap_ids[k],
                             r.fap[t * 12 + k], nsd[k]);
            }
        /* the switches: frames 170-300 hold both (sad -> neutral -> happy); within one emotion:
         * the sad model on the sad bump, the happy model on the happy bump, the same estimator */
        /* within one emotion: the sad model on the sad bump alone, the happy model on the happy
         * bump alone (the same noise draws, the same estimator on the same bidirectional chain);
         * at the switches: frames 170-300 of the session */
        EfSynthRun rs, rh;
        EfSynthRunOpts o1 = o;
        o1.online_topology = EF_SYNTH_TOPO_BIDIR; /* the chains the composite joins */
        o1.model = sad;
        if (ef_synth_run(NULL, ms, ea_sad, T, &o1, &rs) != 0) fail_msg("%s", ef_error_message());
        o1.model = happy;
        if (ef_synth_run(NULL, ms, ea_happy, T, &o1, &rh) != 0) fail_msg("%s", ef_error_message());
        double at_all = 0, within_all = 0, excess = 0, off_all = 0;
        for (int k = 0; k < 12; k++) {
            const double within = fmax(max_step(rs.fap, k, 0, T - 1), max_step(rh.fap, k, 0, T - 1));
            const double at = max_step(r.fap, k, 170, 300);
            at_all = fmax(at_all, at);
            within_all = fmax(within_all, within);
            excess = fmax(excess, (at - within) / nsd[k]);
            if (getenv("EF_TEST_VERBOSE")) {
                int wt = 171;
                for (int t = 171; t <= 300; t++)
                    if (fabs(r.fap[t * 12 + k] - r.fap[(t - 1) * 12 + k]) == at) wt = t;
                fprintf(stderr, "  FAP %d: %.4f at a switch (frame %d: %.1f -> %.1f; alone %.1f -> %.1f), %.4f within\n",
                        ef_obs_fap_ids[k], at, wt + 1, r.fap[(wt - 1) * 12 + k], r.fap[wt * 12 + k],
                        (wt < 230 ? rs : rh).fap[(wt - 1) * 12 + k], (wt < 230 ? rs : rh).fap[wt * 12 + k], within);
            }
            /* per FAP, no more beyond than the distance between the model's own neutral face and
             * the hub's (the frame before an onset is the hub's), plus half a FAPU (the .fap's
             * integer rounding) */
            off_all = fmax(off_all, offset[k]);
            if (!(at <= within + offset[k] + 0.5 + (em ? nsd[k] : 0)))
                fail_msg("%s: FAP %d changes by %.1f from one frame to the next at a switch, %.1f within one emotion", vname,
                         ef_obs_fap_ids[k], at, within);
        }
        /* overall: the same bound */
        if (!(at_all <= within_all + off_all + 0.5))
            fail_msg("%s: the largest frame-to-frame FAP change at a switch is %.2f, within one emotion %.2f", vname, at_all,
                     within_all);
        /* each stretch's apex is its emotion's own apex (so it renders, and reads, as that
         * emotion synthesized alone does): frames 110 and 400 against the bumps alone */
        for (int k = 0; k < 12; k++) {
            assert_true(fabs(r.fap[110 * 12 + k] - rs.fap[110 * 12 + k]) <= 0.5);
            assert_true(fabs(r.fap[400 * 12 + k] - rh.fap[400 * 12 + k]) <= 0.5);
        }
        ef_synth_run_free(&rs);
        ef_synth_run_free(&rh);
        fprintf(stderr, "%s: FAP 59 sad %.1f, happy %.1f; valley |FAP| <= %.2f x the neutral noise; largest step at a switch "
                        "%.2f FAPU, within one emotion %.2f (per FAP at most %+.2f neutral sd beyond; neutral faces %.1f FAPU "
                        "apart at most)\n", vname, s59, h59, worst_valley, at_all, within_all, excess, off_all);
        ef_synth_run_free(&r);
    }
    /* live: a cursor held 60 frames anywhere on the rim of the disc, then on the happy apex:
     * the online composite leaves the first stretch through neutral and is happy within 12
     * frames (without the density floor it stayed in surprise, anger... for good) */
    EfSynthOnline *on = ef_synth_run_online_new(ms, EF_SYNTH_AUTO, 0, 3, EF_SYNTH_TOPO_AUTO);
    assert_non_null(on);
    int worst_wait = 0;
    for (int k = 0; k < 16; k++) {
        ef_synth_online_reset(on);
        const double rim[2] = {cos(2 * M_PI * k / 16), sin(2 * M_PI * k / 16)}, apex[2] = {0.8, 0.45};
        double v[12];
        int f, wait = -1;
        for (int t = 0; t < 60; t++) assert_int_equal(ef_synth_online_push(on, rim, v, &f), 1);
        for (int t = 0; t < 40 && wait < 0; t++) {
            assert_int_equal(ef_synth_online_push(on, apex, v, &f), 1);
            if (ef_synth_online_model(on) == happy && v[10] > 100) wait = t + 1;
        }
        if (wait < 0 || wait > 12) fail_msg("cursor from (%.2f, %.2f) to the happy apex: happy after %d frames", rim[0], rim[1], wait);
        if (wait > worst_wait) worst_wait = wait;
    }
    fprintf(stderr, "live jumps from the rim to the happy apex: happy (FAP 59 > 100) within %d frames\n", worst_wait);
    ef_synth_online_free(on);
    ef_modelset_free(ms);
}

EF_TEST_MAIN(test_net_forward_backward, test_composite_matches_brute_force,
             test_set_checks_and_neutral, test_segments_and_shortest_stretch,
             test_curve_crosses_emotions)
