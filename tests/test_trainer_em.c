/* Tests for the trainer's EM (trainer/em.c, init.c, acc_file.c): monotone, recovers known
 * models, the M-step against enumeration, accumulators merged, bad data, threads, the full
 * covariance floor, deltas. */
#include "tests/trainer_util.h"

EF_TEST(test_em_is_monotone)
{
    g_rng = 0x97d7dcd35b40e735ull; /* its draws of the one-file order (trainer_util.h) */
    for (int full = 0; full < 2; full++) {
        EfSsdbn *truth = random_model(4, 2, 3, 2, 4, full, full, 1.5);
        Data d = sample_data(truth, 30, 30);
        EfSsdbnTrainOpts o = ef_test_train_opts(0, 2, 3, 15);
        o.cov_e_full = o.cov_v_full = full;
        o.tol = 0;
        o.threads = 2;
        double L[16];
        int done = 0;
        EfSsdbn *m = ef_ssdbn_train(d.seqs, d.n, 2, 4, &o, L, &done);
        assert_non_null(m);
        assert_int_equal(done, 15);
        for (int k = 1; k <= done; k++) {
            if (L[k] < L[k - 1] - 1e-9 * fabs(L[k - 1])) fprintf(stderr, "iter %d: %.17g < %.17g\n", k, L[k], L[k - 1]);
            assert_true(L[k] >= L[k - 1] - 1e-9 * fabs(L[k - 1]));
        }
        assert_true(L[done] > L[0]);
        ef_ssdbn_free(m);
        ef_ssdbn_free(truth);
        data_free(&d);
    }
}

EF_TEST(test_training_recovers_known_models)
{
    const int S = 3;
    EfSsdbn *truth[2];
    for (int e = 0; e < 2; e++) {
        truth[e] = ef_ssdbn_new(S, 1, 2, 2, 3, 0, 0);
        for (int s = 0; s + 1 < S; s++) ef_ssdbn_set_self_loop(truth[e], s, 0.85);
        for (int s = 0; s < S; s++) {
            double mu_e[2] = {e ? 0.5 : -0.5, (s - 1) * 0.4}, var_e[2] = {0.01, 0.01};
            ef_ssdbn_set_gaussian(truth[e], 0, s, 0, mu_e, var_e);
            for (int j = 0; j < 2; j++) {
                double mu[3], var[3] = {0.25, 0.25, 0.25};
                for (int d = 0; d < 3; d++)
                    mu[d] = (e ? -1.0 : 1.0) * (4.0 * s + d) + (j ? (d == 0 ? 1.5 : -1.5) : 0.0);
                ef_ssdbn_set_gaussian(truth[e], 1, s, j, mu, var);
            }
            double w[2] = {0.4, 0.6};
            ef_ssdbn_set_weights(truth[e], 1, s, w);
        }
    }
    EfSsdbnTrainOpts o = ef_test_train_opts(S, 1, 2, 40);
    EfSsdbn *model[2];
    for (int e = 0; e < 2; e++) {
        Data d = sample_data(truth[e], 60, 40);
        model[e] = ef_ssdbn_train(d.seqs, d.n, 2, 3, &o, NULL, NULL);
        assert_non_null(model[e]);
        data_free(&d);
        for (int s = 0; s < S; s++) {
            const double *a = ef_ssdbn_mean(model[e], 0, s, 0), *b = ef_ssdbn_mean(truth[e], 0, s, 0);
            for (int q = 0; q < 2; q++) {
                if (!(fabs(a[q] - b[q]) < 0.05)) fprintf(stderr, "e %d s %d q %d: %g vs %g\n", e, s, q, a[q], b[q]);
                assert_true(fabs(a[q] - b[q]) < 0.05);
            }
            for (int j = 0; j < 2; j++) {
                /* mixtures may come out permuted: match by nearest mean */
                const double *t = ef_ssdbn_mean(truth[e], 1, s, j);
                double best = INFINITY;
                int bj = 0;
                for (int q = 0; q < 2; q++) {
                    const double *mm = ef_ssdbn_mean(model[e], 1, s, q);
                    double dd = 0;
                    for (int x = 0; x < 3; x++) dd += (mm[x] - t[x]) * (mm[x] - t[x]);
                    if (dd < best) {
                        best = dd;
                        bj = q;
                    }
                }
                if (!(sqrt(best) < 0.2)) {
                    const double *mm = ef_ssdbn_mean(model[e], 1, s, bj);
                    fprintf(stderr, "e %d s %d j %d: truth %g %g %g, model %g %g %g\n", e, s, j, t[0], t[1], t[2],
                            mm[0], mm[1], mm[2]);
                }
                assert_true(sqrt(best) < 0.2);
                NEAR(exp(ef_ssdbn_log_weight(model[e], 1, s, bj)), j ? 0.6 : 0.4, 0.15);
            }
            if (s + 1 < S) assert_true(fabs(ef_ssdbn_self_loop(model[e], s) - 0.85) < 0.05);
        }
    }
    /* held-out sequences are classified correctly */
    for (int e = 0; e < 2; e++) {
        Data d = sample_data(truth[e], 20, 40);
        for (int i = 0; i < d.n; i++) {
            double l0, l1;
            assert_int_equal(ef_ssdbn_loglik(model[0], d.seqs[i].xe, d.seqs[i].xv, 40, EF_SSDBN_USE_EV, &l0), 0);
            assert_int_equal(ef_ssdbn_loglik(model[1], d.seqs[i].xe, d.seqs[i].xv, 40, EF_SSDBN_USE_EV, &l1), 0);
            assert_int_equal(l1 > l0, e);
        }
        data_free(&d);
    }
    for (int e = 0; e < 2; e++) {
        ef_ssdbn_free(truth[e]);
        ef_ssdbn_free(model[e]);
    }
}

/* One EM iteration against brute force: exact path posteriors by enumeration give the state
 * occupancies, the mixture responsibilities are computed from ref_lognorm, and the re-estimated
 * self-loops, mixture weights, means and (diag and full) covariances follow in closed form. */
EF_TEST(test_mstep_equals_enumeration)
{
    enum { S = 3, T = 8, NS = 6, M = 2, De = 2, Dv = 3 };
    EfSsdbn *m = random_model(S, M, M, De, Dv, 0, 1, 1.5);
    double xe[NS][T * De], xv[NS][T * Dv];
    int path[T];
    EfSsdbnSeq seqs[NS];
    for (int n = 0; n < NS; n++) {
        sample_seq(m, T, xe[n], xv[n], path);
        seqs[n] = (EfSsdbnSeq){xe[n], xv[n], T};
    }
    /* reference statistics */
    static double occ[2][S * M], sx[2][S * M * Dv], sxx[2][S * M * Dv * Dv];
    double stay[S] = {0}, den[S] = {0};
    memset(occ, 0, sizeof occ);
    memset(sx, 0, sizeof sx);
    memset(sxx, 0, sizeof sxx);
    static int paths[1 << (T - 1)][T];
    static double lp[1 << (T - 1)];
    const int Ds[2] = {De, Dv};
    for (int n = 0; n < NS; n++) {
        int cnt = enumerate(m, xe[n], xv[n], T, EF_SSDBN_USE_EV, &paths[0][0], lp);
        double tot = lse(lp, cnt);
        for (int c = 0; c < cnt; c++) {
            double pp = exp(lp[c] - tot);
            for (int t = 0; t < T; t++) {
                int s = paths[c][t];
                if (t + 1 < T && s < S - 1) {
                    den[s] += pp;
                    if (paths[c][t + 1] == s) stay[s] += pp;
                }
                for (int k = 0; k < 2; k++) {
                    const int D = Ds[k];
                    const double *x = (k ? xv[n] : xe[n]) + (size_t)t * D;
                    double l[M];
                    for (int j = 0; j < M; j++)
                        l[j] = ef_ssdbn_log_weight(m, k, s, j) +
                               ref_lognorm(D, ef_ssdbn_cov_full(m, k), ef_ssdbn_mean(m, k, s, j),
                                           ef_ssdbn_cov(m, k, s, j), x);
                    double ls = lse(l, M);
                    for (int j = 0; j < M; j++) {
                        double r = pp * exp(l[j] - ls);
                        int g = s * M + j;
                        occ[k][g] += r;
                        for (int d = 0; d < D; d++) {
                            sx[k][g * D + d] += r * x[d];
                            for (int e = 0; e < D; e++) sxx[k][(g * D + d) * D + e] += r * x[d] * x[e];
                        }
                    }
                }
            }
        }
    }
    EfSsdbnAcc *a = ef_ssdbn_acc_new(m);
    assert_non_null(a);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a, seqs, NS, 1), 0);
    EfSsdbn *m1 = ef_ssdbn_acc_mstep(a);
    assert_non_null(m1);
    for (int s = 0; s + 1 < S; s++) NEAR(ef_ssdbn_self_loop(m1, s), stay[s] / den[s], 1e-8);
    for (int k = 0; k < 2; k++) {
        const int D = Ds[k], full = ef_ssdbn_cov_full(m, k);
        for (int s = 0; s < S; s++) {
            double tot = 0;
            for (int j = 0; j < M; j++) tot += occ[k][s * M + j];
            for (int j = 0; j < M; j++) {
                int g = s * M + j;
                double o = occ[k][g], mu[Dv];
                assert_true(o > 0.5); /* the floors stay inactive: a closed-form check */
                NEAR(exp(ef_ssdbn_log_weight(m1, k, s, j)), o / tot, 1e-8);
                const double *mm = ef_ssdbn_mean(m1, k, s, j), *cc = ef_ssdbn_cov(m1, k, s, j);
                for (int d = 0; d < D; d++) {
                    mu[d] = sx[k][g * D + d] / o;
                    NEAR(mm[d], mu[d], 1e-8);
                }
                for (int d = 0; d < D; d++)
                    for (int e = 0; e < D; e++) {
                        double c = sxx[k][(g * D + d) * D + e] / o - mu[d] * mu[e];
                        if (full)
                            NEAR(cc[d * D + e], c, 1e-7);
                        else if (d == e)
                            NEAR(cc[d], c, 1e-7);
                    }
            }
        }
    }
    ef_ssdbn_free(m1);
    ef_ssdbn_acc_free(a);
    ef_ssdbn_free(m);
}

EF_TEST(test_accumulate_merge_equals_single_run)
{
    const char *dir = ef_test_tmpdir("acc");
    for (int full = 0; full < 2; full++) {
        EfSsdbn *truth = random_model(4, 2, 2, 2, 5, full, 0, 1.0);
        Data d = sample_data(truth, 24, 25);
        EfSsdbnTrainOpts o = ef_test_train_opts(0, 2, 2, 0);
        o.cov_e_full = full;
        EfSsdbn *m0 = ef_ssdbn_init(d.seqs, d.n, 2, 5, &o);
        assert_non_null(m0);
        /* one run: one EM iteration over all data */
        EfSsdbn *one = ef_ssdbn_clone(m0);
        o.max_iters = 1;
        assert_int_equal(ef_ssdbn_em(one, d.seqs, d.n, &o, NULL, NULL), 0);
        /* shards of 5, 11 and 8 sequences, written and read back, merged */
        int cuts[4] = {0, 5, 16, 24};
        EfSsdbnAcc *sum = NULL;
        for (int p = 0; p < 3; p++) {
            EfSsdbnAcc *a = ef_ssdbn_acc_new(m0);
            assert_int_equal(ef_ssdbn_acc_add_seqs(a, d.seqs + cuts[p], cuts[p + 1] - cuts[p], 1), 0);
            char path[700];
            snprintf(path, sizeof path, "%s/part%d.acc", dir, p);
            assert_int_equal(ef_ssdbn_acc_write(a, path), 0);
            ef_ssdbn_acc_free(a);
            EfSsdbnAcc *r = NULL;
            assert_int_equal(ef_ssdbn_acc_read(path, &r), 0);
            if (!sum)
                sum = r;
            else {
                assert_int_equal(ef_ssdbn_acc_merge(sum, r), 0);
                ef_ssdbn_acc_free(r);
            }
        }
        int ns;
        long nfr;
        ef_ssdbn_acc_totals(sum, NULL, &nfr, &ns);
        assert_int_equal(ns, 24);
        assert_int_equal(nfr, 24 * 25);
        EfSsdbn *merged = ef_ssdbn_acc_mstep(sum);
        assert_non_null(merged);
        assert_models_close(merged, one, 1e-9);
        /* and it really moved away from the initial model */
        assert_true(fabs(ef_ssdbn_mean(merged, 1, 0, 0)[0] - ef_ssdbn_mean(m0, 1, 0, 0)[0]) > 1e-6 ||
                    fabs(ef_ssdbn_self_loop(merged, 0) - ef_ssdbn_self_loop(m0, 0)) > 1e-6);
        /* accumulators under a different model are refused */
        EfSsdbnAcc *other = ef_ssdbn_acc_new(one);
        assert_int_equal(ef_ssdbn_acc_merge(sum, other), EF_ERR_RANGE);
        ef_ssdbn_acc_free(other);
        ef_ssdbn_acc_free(sum);
        ef_ssdbn_free(merged);
        ef_ssdbn_free(one);
        ef_ssdbn_free(m0);
        ef_ssdbn_free(truth);
        data_free(&d);
    }
}

EF_TEST(test_bad_training_data)
{
    EfSsdbnTrainOpts o = ef_test_train_opts(0, 2, 2, 5);
    /* a constant feature, and one too-short sequence: trained, no NaN */
    const int T = 20, n = 6;
    double xe[6][T * 2], xv[6][T * 12];
    EfSsdbnSeq seqs[6];
    for (int i = 0; i < n; i++) {
        for (int t = 0; t < T; t++) {
            xe[i][t * 2] = 0.25; /* constant */
            xe[i][t * 2 + 1] = nrand() * 0.1 + t * 0.01;
            for (int d = 0; d < 12; d++) xv[i][t * 12 + d] = d == 3 ? 7.0 : nrand() + t * 0.1;
        }
        seqs[i].xe = xe[i];
        seqs[i].xv = xv[i];
        seqs[i].T = i == 0 ? 2 : T;
    }
    EfSsdbn *m = ef_ssdbn_train(seqs, n, 2, 12, &o, NULL, NULL);
    assert_non_null(m);
    char *text;
    size_t len;
    assert_int_equal(ef_ssdbn_to_text(m, &text, &len), 0);
    assert_null(strstr(text, "nan"));
    assert_null(strstr(text, "inf"));
    free(text);
    ef_ssdbn_free(m);
    /* NaN in the data: refused with the sequence and frame */
    xv[2][5 * 12 + 1] = NAN;
    assert_null(ef_ssdbn_train(seqs, n, 2, 12, &o, NULL, NULL));
    assert_int_equal(ef_error_code(), EF_ERR_NUMERIC);
    assert_non_null(strstr(ef_error_message(), "sequence 2 frame 6"));
    xv[2][5 * 12 + 1] = 0;
    /* every sequence too short */
    for (int i = 0; i < n; i++) seqs[i].T = 3;
    assert_null(ef_ssdbn_train(seqs, n, 2, 12, &o, NULL, NULL));
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    /* no sequence at all */
    assert_null(ef_ssdbn_train(seqs, 0, 2, 12, &o, NULL, NULL));
}

EF_TEST(test_threads_give_the_same_statistics)
{
    EfSsdbn *truth = random_model(4, 2, 3, 2, 4, 0, 1, 1.0);
    Data d = sample_data(truth, 17, 23);
    EfSsdbnAcc *a1 = ef_ssdbn_acc_new(truth), *a3 = ef_ssdbn_acc_new(truth);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a1, d.seqs, d.n, 1), 0);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a3, d.seqs, d.n, 3), 0);
    double l1, l3;
    int n1, n3;
    ef_ssdbn_acc_totals(a1, &l1, NULL, &n1);
    ef_ssdbn_acc_totals(a3, &l3, NULL, &n3);
    assert_int_equal(n1, 17);
    assert_int_equal(n3, 17);
    NEAR(l1, l3, 1e-12);
    EfSsdbn *m1 = ef_ssdbn_acc_mstep(a1), *m3 = ef_ssdbn_acc_mstep(a3);
    assert_models_close(m1, m3, 1e-9);
    ef_ssdbn_free(m1);
    ef_ssdbn_free(m3);
    ef_ssdbn_acc_free(a1);
    ef_ssdbn_acc_free(a3);
    ef_ssdbn_free(truth);
    data_free(&d);
}

/* Degenerate data for a full covariance (v dim 1 == v dim 0 exactly): the eigenvalue floor
 * keeps every covariance positive definite with G^-1 C G^-1 >= I, G = diag(sqrt floor). */
EF_TEST(test_full_covariance_eigenvalue_floor)
{
    EfSsdbn *truth = random_model(3, 1, 2, 2, 3, 0, 1, 1.0);
    Data d = sample_data(truth, 20, 20);
    for (int i = 0; i < d.n * d.T; i++) d.xv[i * 3 + 1] = d.xv[i * 3];
    EfSsdbnTrainOpts o = ef_test_train_opts(3, 1, 2, 5);
    o.cov_v_full = 1;
    EfSsdbn *m = ef_ssdbn_train(d.seqs, d.n, 2, 3, &o, NULL, NULL);
    assert_non_null(m);
    const double *f = ef_ssdbn_var_floor(m, 1);
    for (int s = 0; s < 3; s++)
        for (int j = 0; j < 2; j++) {
            const double *c = ef_ssdbn_cov(m, 1, s, j);
            double a[9];
            for (int p = 0; p < 3; p++)
                for (int q = 0; q < 3; q++) {
                    assert_true(isfinite(c[p * 3 + q]));
                    a[p * 3 + q] = c[p * 3 + q] / sqrt(f[p] * f[q]);
                }
            /* the Rayleigh quotient of G^-1 C G^-1 along the direction the data made degenerate,
             * (1, -1, 0): without the floor it would be ~0 */
            double v[3] = {1 / sqrt(2.0), -1 / sqrt(2.0), 0}, r = 0;
            for (int p = 0; p < 3; p++)
                for (int q = 0; q < 3; q++) r += v[p] * a[p * 3 + q] * v[q];
            assert_true(r >= 1.0 - 1e-9);
            assert_true(isfinite(ef_ssdbn_log_norm(m, 1, s, j)));
        }
    ef_ssdbn_free(m);
    ef_ssdbn_free(truth);
    data_free(&d);
}

EF_TEST(test_training_with_deltas)
{
    const int T = 30, n = 10;
    double *obs = malloc(sizeof(double) * n * T * 14), *xe = malloc(sizeof(double) * n * T * 2),
           *xv = malloc(sizeof(double) * n * T * 36);
    EfSsdbnSeq seqs[10];
    for (int i = 0; i < n; i++) {
        for (int t = 0; t < T; t++)
            for (int c = 0; c < 14; c++)
                obs[(i * T + t) * 14 + c] = (c < 2 ? 0.02 : 1.0) * (sin(0.2 * t + c) * (c + 1) + 0.3 * nrand());
        ef_ssdbn_split_obs(obs + i * T * 14, T, 1, xe + i * T * 2, xv + i * T * 36);
        seqs[i].xe = xe + i * T * 2;
        seqs[i].xv = xv + i * T * 36;
        seqs[i].T = T;
    }
    EfSsdbnTrainOpts o = ef_test_train_opts(0, 0, 2, 5);
    o.deltas = 1;
    EfSsdbn *m = ef_ssdbn_train(seqs, n, 2, 36, &o, NULL, NULL);
    assert_non_null(m);
    assert_int_equal(ef_ssdbn_deltas(m), 1);
    assert_int_equal(ef_ssdbn_dim(m, 1), 36);
    double lp;
    assert_int_equal(ef_ssdbn_loglik(m, seqs[0].xe, seqs[0].xv, T, EF_SSDBN_USE_EV, &lp), 0);
    assert_true(isfinite(lp));
    ef_ssdbn_free(m);
    free(obs);
    free(xe);
    free(xv);
}

EF_TEST_MAIN(test_em_is_monotone, test_training_recovers_known_models, test_mstep_equals_enumeration,
             test_accumulate_merge_equals_single_run, test_bad_training_data,
             test_threads_give_the_same_statistics, test_full_covariance_eigenvalue_floor,
             test_training_with_deltas)
