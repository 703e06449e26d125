/* Tests for synth's MLPG (synth/mlpg.c): against dense normal equations, the banded solver
 * layout, closed forms, the methods, workspace reuse, a trained delta model. */
#include "tests/synth_util.h"

/* core/linalg.h's banded SPD solve (LAPACKE row-major 'L' band layout) against a dense LU
 * solve of the same random banded SPD matrix. */
EF_TEST(test_band_solve_layout_matches_dense)
{
    const int n = 9, kd = 3, nrhs = 2;
    double A[81] = {0}, ab[4 * 9], b[18], bd[18];
    for (int i = 0; i < n; i++)
        for (int j = i - kd < 0 ? 0 : i - kd; j <= i; j++) {
            double v = urand() - 0.5;
            if (i == j) v = 4.0 + urand();
            A[i * n + j] = A[j * n + i] = v;
        }
    for (int i = 0; i < n * nrhs; i++) b[i] = bd[i] = urand() * 2 - 1;
    for (int d = 0; d <= kd; d++)
        for (int j = 0; j < n; j++) ab[d * n + j] = (j + d < n) ? A[(j + d) * n + j] : 0.0;
    double Acopy[81];
    memcpy(Acopy, A, sizeof A);
    assert_int_equal(ef_linalg_band_spd_solve(n, kd, ab, nrhs, b), 0);
    assert_int_equal(ef_linalg_solve(n, Acopy, nrhs, bd), 0);
    for (int i = 0; i < n * nrhs; i++) assert_true(fabs(b[i] - bd[i]) < 1e-10);
}

/* Dense reference: builds W explicitly (T*od x T*D), forms W^T P W and W^T P mu, solves. */
static void dense_mlpg(int T, int D, const EfMlpgWindows *w, const double *prec, const double *pm, double *c)
{
    const int od = w->n_win * D, N = T * D, R = T * od;
    double *W = calloc((size_t)R * N, sizeof *W);
    double *A = calloc((size_t)N * N, sizeof *A);
    double *b = calloc((size_t)N, sizeof *b);
    for (int t = 0; t < T; t++)
        for (int k = 0; k < w->n_win; k++)
            for (int d = 0; d < D; d++) {
                int row = t * od + k * D + d;
                for (int tau = -w->half[k]; tau <= w->half[k]; tau++) {
                    int s = t + tau;
                    s = s < 0 ? 0 : (s > T - 1 ? T - 1 : s);
                    W[(size_t)row * N + s * D + d] += w->coef[k][tau + w->half[k]];
                }
            }
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < N; j++) {
            double s = 0;
            for (int r = 0; r < R; r++) s += W[(size_t)r * N + i] * prec[r] * W[(size_t)r * N + j];
            A[(size_t)i * N + j] = s;
        }
        double s = 0;
        for (int r = 0; r < R; r++) s += W[(size_t)r * N + i] * pm[r];
        b[i] = s;
    }
    assert_int_equal(ef_linalg_solve(N, A, 1, b), 0);
    memcpy(c, b, (size_t)N * sizeof *c);
    free(W);
    free(A);
    free(b);
}

/* ef_synth_mlpg_diag on T frames of D dimensions (diagonal precisions prec, precision-weighted
 * means pm, T x nw*D) equals the dense normal equations' solution, to 1e-9 relative. */
static void diag_equals_dense(int T, int D, const EfMlpgWindows *w, const double *prec, const double *pm)
{
    double *c = malloc(sizeof(double) * T * D), *cd = malloc(sizeof(double) * T * D);
    assert_int_equal(ef_synth_mlpg_diag(T, D, w, prec, pm, c), 0);
    dense_mlpg(T, D, w, prec, pm, cd);
    for (int i = 0; i < T * D; i++) assert_true(fabs(c[i] - cd[i]) < 1e-9 * (1 + fabs(cd[i])));
    free(c);
    free(cd);
}

EF_TEST(test_mlpg_equals_dense_normal_equations)
{
    for (int nw = 1; nw <= 3; nw++) {
        for (int T = 1; T <= 9; T += 4) {
            const int D = 3, od = nw * D;
            EfMlpgWindows w;
            ef_synth_mlpg_default_windows(&w, nw);
            double *prec = malloc(sizeof(double) * T * od), *pm = malloc(sizeof(double) * T * od);
            for (int i = 0; i < T * od; i++) {
                prec[i] = 0.2 + urand() * 3;
                pm[i] = prec[i] * (urand() * 10 - 5);
            }
            diag_equals_dense(T, D, &w, prec, pm);
            free(prec);
            free(pm);
        }
    }
    /* D = 12 (the FAPs: mlpg.c's own vector build), values from a formula so that the random
     * stream of the tests after this one is unchanged */
    {
        const int T = 30, D = 12, od = 3 * D;
        EfMlpgWindows w;
        ef_synth_mlpg_default_windows(&w, 3);
        double *prec = malloc(sizeof(double) * T * od), *pm = malloc(sizeof(double) * T * od);
        for (int i = 0; i < T * od; i++) {
            prec[i] = 0.2 + 3 * fabs(sin(1.7 * i + 0.3));
            pm[i] = prec[i] * 5 * sin(0.37 * i);
        }
        diag_equals_dense(T, D, &w, prec, pm);
        free(prec);
        free(pm);
    }
}

/* Full per-frame precision matrices: the block-banded MLPG against the dense normal equations
 * built from an explicit W. */
EF_TEST(test_mlpg_full_equals_dense)
{
    for (int T = 1; T <= 7; T += 3) {
        const int D = 3, nw = 3, od = nw * D, N = T * D, R = T * od;
        EfMlpgWindows w;
        ef_synth_mlpg_default_windows(&w, nw);
        double *P = calloc((size_t)T * od * od, sizeof *P), *pm = malloc(sizeof(double) * T * od);
        double *c = malloc(sizeof(double) * N), *W = calloc((size_t)R * N, sizeof *W);
        double *A = calloc((size_t)N * N, sizeof *A), *b = calloc(N, sizeof *b);
        for (int t = 0; t < T; t++) {
            double B[81];
            for (int i = 0; i < od * od; i++) B[i] = urand() - 0.5;
            for (int i = 0; i < od; i++)
                for (int j = 0; j < od; j++) {
                    double v = i == j ? 1.0 : 0.0;
                    for (int k = 0; k < od; k++) v += B[i * od + k] * B[j * od + k];
                    P[(size_t)t * od * od + i * od + j] = v;
                }
            for (int i = 0; i < od; i++) pm[t * od + i] = 10 * (urand() - 0.5);
        }
        assert_int_equal(ef_synth_mlpg_full(T, D, &w, P, pm, c), 0);
        for (int t = 0; t < T; t++)
            for (int k = 0; k < nw; k++)
                for (int d = 0; d < D; d++)
                    for (int tau = -w.half[k]; tau <= w.half[k]; tau++) {
                        int s2 = t + tau;
                        s2 = s2 < 0 ? 0 : (s2 > T - 1 ? T - 1 : s2);
                        W[(size_t)(t * od + k * D + d) * N + s2 * D + d] += w.coef[k][tau + w.half[k]];
                    }
        /* A = W^T blockdiag(P) W, b = W^T pm */
        for (int i = 0; i < N; i++) {
            for (int j = 0; j < N; j++) {
                double sum = 0;
                for (int t = 0; t < T; t++)
                    for (int r1 = 0; r1 < od; r1++)
                        for (int r2 = 0; r2 < od; r2++)
                            sum += W[(size_t)(t * od + r1) * N + i] * P[(size_t)t * od * od + r1 * od + r2] *
                                   W[(size_t)(t * od + r2) * N + j];
                A[(size_t)i * N + j] = sum;
            }
            double sum = 0;
            for (int r = 0; r < R; r++) sum += W[(size_t)r * N + i] * pm[r];
            b[i] = sum;
        }
        assert_int_equal(ef_linalg_solve(N, A, 1, b), 0);
        for (int i = 0; i < N; i++) assert_true(fabs(c[i] - b[i]) < 1e-8 * (1 + fabs(b[i])));
        free(P);
        free(pm);
        free(c);
        free(W);
        free(A);
        free(b);
    }
}

/* With only the static window MLPG is the per-frame precision-weighted mean (closed form);
 * with delta windows and a very confident zero-delta prior the trajectory is flat (the mean
 * of the static means weighted by their precisions). */
EF_TEST(test_mlpg_closed_forms)
{
    const int T = 6, D = 1;
    EfMlpgWindows w;
    ef_synth_mlpg_default_windows(&w, 1);
    double prec[6], pm[6], c[6];
    for (int t = 0; t < T; t++) {
        prec[t] = 1.0 + t;
        pm[t] = prec[t] * (t * 2.0 - 3);
    }
    assert_int_equal(ef_synth_mlpg_diag(T, D, &w, prec, pm, c), 0);
    for (int t = 0; t < T; t++) assert_true(fabs(c[t] - (t * 2.0 - 3)) < 1e-12);

    ef_synth_mlpg_default_windows(&w, 2);
    double p2[12], m2[12], c2[6], num = 0, den = 0;
    for (int t = 0; t < T; t++) {
        p2[2 * t] = 1.0 + t;
        m2[2 * t] = p2[2 * t] * (t * 2.0 - 3);
        num += m2[2 * t];
        den += p2[2 * t];
        p2[2 * t + 1] = 1e9;
        m2[2 * t + 1] = 0.0;
    }
    assert_int_equal(ef_synth_mlpg_diag(T, D, &w, p2, m2, c2), 0);
    for (int t = 0; t < T; t++) assert_true(fabs(c2[t] - num / den) < 1e-5);

    /* zero precision on the only window: not positive definite */
    for (int t = 0; t < T; t++) prec[t] = 0.0;
    ef_synth_mlpg_default_windows(&w, 1);
    assert_int_equal(ef_synth_mlpg_diag(T, D, &w, prec, pm, c), EF_ERR_NUMERIC);
}

/* A delta model: MLPG's EM is monotone too; its deltas equal the trainer's windows; with
 * uninformative delta Gaussians MLPG reduces to the posterior method on the static part. */
static EfSsdbn *delta_model(int S, int M, int D, double delta_var)
{
    EfSsdbn *st = random_model(S, 2, M, D, 0, 1);
    EfSsdbn *m = ef_ssdbn_new(S, 2, M, 2, 3 * D, 0, 0);
    assert_non_null(m);
    assert_int_equal(ef_ssdbn_set_deltas(m, 1), 0);
    double w[16], mu[64], cov[64];
    for (int j = 0; j < S; j++) {
        if (j < S - 1) ef_ssdbn_set_self_loop(m, j, ef_ssdbn_self_loop(st, j));
        for (int s = 0; s < 2; s++) {
            const int Ms = ef_ssdbn_n_mix(st, s);
            for (int k = 0; k < Ms; k++) w[k] = exp(ef_ssdbn_log_weight(st, s, j, k));
            ef_ssdbn_set_weights(m, s, j, w);
            for (int k = 0; k < Ms; k++) {
                if (s == 0) {
                    ef_ssdbn_set_gaussian(m, 0, j, k, ef_ssdbn_mean(st, 0, j, k), ef_ssdbn_cov(st, 0, j, k));
                    continue;
                }
                for (int d = 0; d < D; d++) {
                    mu[d] = ef_ssdbn_mean(st, 1, j, k)[d];
                    cov[d] = ef_ssdbn_cov(st, 1, j, k)[d];
                    mu[D + d] = urand() - 0.5;
                    mu[2 * D + d] = urand() - 0.5;
                    cov[D + d] = delta_var * (0.5 + urand());
                    cov[2 * D + d] = delta_var * (0.5 + urand());
                }
                assert_int_equal(ef_ssdbn_set_gaussian(m, 1, j, k, mu, cov), 0);
            }
        }
    }
    ef_ssdbn_free(st);
    return m;
}

EF_TEST(test_mlpg_method)
{
    g_rng = 0x6067d32090810930ull; /* its draws of the one-file order (synth_util.h) */
    const int T = 50, D = 4;
    double ea[100], a[200], b[200];
    /* windows = the trainer's deltas */
    {
        double c[200], o1[600], o2[600];
        for (int i = 0; i < T * D; i++) c[i] = urand() * 10;
        EfMlpgWindows w;
        ef_synth_mlpg_default_windows(&w, 3);
        ef_synth_mlpg_apply_windows(T, D, &w, c, o1);
        ef_ssdbn_append_deltas(c, T, D, o2);
        for (int i = 0; i < T * 3 * D; i++) assert_true(fabs(o1[i] - o2[i]) < 1e-12);
    }
    EfSsdbn *m = delta_model(3, 3, D, 0.5);
    sample_model(m, T, ea, NULL);
    EfSynthOpts o = paper_opts(); /* the paper's method */
    o.method = EF_SYNTH_MLPG;
    EfSynthInfo info;
    estimate_never_falls(m, ea, T, &o, 15, a, &info);
    double check;
    assert_int_equal(ef_synth_loglik_ev(m, ea, a, T, &check), 0);
    assert_true(fabs(check - info.logp) < 1e-9 * fabs(check));
    /* the posterior method on a delta model is not smoother; MLPG is */
    o.method = EF_SYNTH_POSTERIOR;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, b, NULL, NULL), 0);
    double s2a = 0, s2b = 0;
    for (int t = 1; t < T - 1; t++)
        for (int d = 0; d < D; d++) {
            s2a += pow(a[(t + 1) * D + d] - 2 * a[t * D + d] + a[(t - 1) * D + d], 2);
            s2b += pow(b[(t + 1) * D + d] - 2 * b[t * D + d] + b[(t - 1) * D + d], 2);
        }
    assert_true(s2a < s2b);
    ef_ssdbn_free(m);

    /* huge delta variances: MLPG == posterior on the static marginal */
    m = delta_model(3, 2, D, 1e12);
    sample_model(m, T, ea, NULL);
    o.method = EF_SYNTH_MLPG;
    o.max_iters = 5;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, a, NULL, NULL), 0);
    o.method = EF_SYNTH_POSTERIOR;
    assert_int_equal(ef_synth_estimate(m, ea, T, &o, b, NULL, NULL), 0);
    for (int i = 0; i < T * D; i++) assert_true(fabs(a[i] - b[i]) < 1e-4 * (1 + fabs(b[i])));
    /* mlpg on a model without deltas is refused */
    EfSsdbn *nd = random_model(2, 1, 1, 2, 0, 1);
    assert_int_equal(ef_synth_estimate(nd, ea, T, &o, a, NULL, NULL), 0);
    o.method = EF_SYNTH_MLPG;
    assert_int_equal(ef_synth_estimate(nd, ea, T, &o, a, NULL, NULL), EF_ERR_RANGE);
    ef_ssdbn_free(nd);
    ef_ssdbn_free(m);
}

/* One workspace reused over different models, lengths and methods gives the same results as
 * fresh allocations. */
EF_TEST(test_workspace_reuse)
{
    EfSsdbn *a = random_model(3, 2, 3, 4, 0, 1), *b = delta_model(2, 2, 4, 0.5);
    EfSynthWork *w = ef_synth_work_new();
    assert_non_null(w);
    const int Ts[4] = {30, 8, 45, 12};
    for (int i = 0; i < 8; i++) {
        const int T = Ts[i % 4];
        const EfSsdbn *m = i % 3 == 2 ? b : a;
        double ea[90], x[180], y[180];
        sample_model(m, T, ea, NULL);
        EfSynthOpts o = paper_opts(); /* the paper's method */
        o.method = (EfSynthMethod)(i % 3);
        o.n_best = 3 + i;
        assert_int_equal(ef_synth_estimate(m, ea, T, &o, x, NULL, NULL), 0);
        memset(y, 0, sizeof y);
        assert_int_equal(ef_synth_estimate_ws(w, m, ea, T, &o, y, NULL, NULL), 0);
        assert_memory_equal(x, y, sizeof(double) * T * 4);
    }
    ef_synth_work_free(w);
    ef_synth_work_free(NULL);
    ef_ssdbn_free(a);
    ef_ssdbn_free(b);
}

/* A model trained with the trainer's delta features: MLPG gives smoother FAP curves than the
 * frame-wise posterior method without losing accuracy against the true FAPs. */
EF_TEST(test_mlpg_with_a_trained_delta_model)
{
    g_rng = 0x4fcc447ba6dc5b03ull; /* its draws of the one-file order (synth_util.h) */
    const int N = 10, T = 40, D = 12;
    double *xe[10], *xs[10], *xv[10];
    EfSsdbnSeq seqs[10];
    for (int i = 0; i < N; i++) {
        xe[i] = malloc(sizeof(double) * T * 2);
        xs[i] = malloc(sizeof(double) * T * D);
        xv[i] = malloc(sizeof(double) * T * 3 * D);
        /* a neutral -> apex onset (smoothstep), as in Cohn-Kanade, with a little noise */
        const double t0 = T * (0.15 + 0.1 * urand()), t1 = T * (0.6 + 0.1 * urand());
        for (int t = 0; t < T; t++) {
            double u = (t - t0) / (t1 - t0);
            u = u < 0 ? 0 : (u > 1 ? 1 : u);
            const double p = u * u * (3 - 2 * u);
            xe[i][2 * t] = 0.7 * p + 0.03 * (urand() - 0.5);
            xe[i][2 * t + 1] = 0.5 * p + 0.03 * (urand() - 0.5);
            for (int d = 0; d < D; d++) xs[i][t * D + d] = (20.0 + 15.0 * d) * p + 4.0 * (urand() - 0.5);
        }
        ef_ssdbn_append_deltas(xs[i], T, D, xv[i]);
        seqs[i] = (EfSsdbnSeq){xe[i], xv[i], T};
    }
    EfSsdbnTrainOpts o = ef_test_train_opts(3, 1, 2, 10);
    o.deltas = 1;
    EfSsdbn *m = ef_ssdbn_train(seqs, N - 2, 2, 3 * D, &o, NULL, NULL);
    assert_non_null(m);
    assert_int_equal(ef_ssdbn_deltas(m), 1);
    double sm_mlpg = 0, sm_post = 0, rm_mlpg = 0, rm_post = 0;
    double *a = malloc(sizeof(double) * T * D), *b = malloc(sizeof(double) * T * D);
    for (int i = N - 2; i < N; i++) {
        EfSynthOpts so = paper_opts(); /* the paper's method */
        so.method = EF_SYNTH_MLPG;
        assert_int_equal(ef_synth_estimate(m, xe[i], T, &so, a, NULL, NULL), 0);
        so.method = EF_SYNTH_POSTERIOR;
        assert_int_equal(ef_synth_estimate(m, xe[i], T, &so, b, NULL, NULL), 0);
        for (int d = 0; d < D; d++) {
            sm_mlpg += ef_stats_smoothness(a + d, D, T);
            sm_post += ef_stats_smoothness(b + d, D, T);
            rm_mlpg += pow(ef_stats_rmse(a + d, D, xs[i] + d, D, T), 2);
            rm_post += pow(ef_stats_rmse(b + d, D, xs[i] + d, D, T), 2);
        }
    }
    assert_true(sm_mlpg < 0.1 * sm_post);
    assert_true(rm_mlpg < rm_post);
    /* full covariances (36 x 36): the block-banded MLPG; EM still monotone */
    o.cov_v_full = 1;
    o.n_mix_v = 1;
    EfSsdbn *mf = ef_ssdbn_train(seqs, N - 2, 2, 3 * D, &o, NULL, NULL);
    assert_non_null(mf);
    EfSynthOpts so = paper_opts(); /* the paper's method */
    so.method = EF_SYNTH_MLPG;
    so.tol = 0;
    so.max_iters = 6;
    double lps[7];
    assert_int_equal(ef_synth_estimate(mf, xe[N - 1], T, &so, a, lps, NULL), 0);
    for (int k = 1; k <= 6; k++) assert_true(lps[k] >= lps[k - 1] - 1e-9 * fabs(lps[k]));
    double check;
    assert_int_equal(ef_synth_loglik_ev(mf, xe[N - 1], a, T, &check), 0);
    assert_true(fabs(check - lps[6]) < 1e-9 * fabs(check));
    ef_ssdbn_free(mf);
    free(a);
    free(b);
    for (int i = 0; i < N; i++) {
        free(xe[i]);
        free(xs[i]);
        free(xv[i]);
    }
    ef_ssdbn_free(m);
}

EF_TEST_MAIN(test_band_solve_layout_matches_dense, test_mlpg_equals_dense_normal_equations,
             test_mlpg_closed_forms, test_mlpg_full_equals_dense, test_mlpg_method,
             test_workspace_reuse, test_mlpg_with_a_trained_delta_model)
