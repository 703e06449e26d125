/* Tests for the E-step's general path in blocks (trainer/estep.c, seq_general_blocked: the
 * checkpointed forward-backward of sequences longer than EF_ESTEP_BLOCK_MIN frames): the same
 * accumulator to the bit as the whole sequence at once, for every block length, and the
 * statistics of a tiny case against brute force over every state path; the emissions of
 * init's Viterbi rounds in blocks (infer.c). */
#include "tests/trainer_util.h"

#include "trainer/estep_internal.h"

/* Accumulators equal to the bit (every array and the totals). */
static void acc_same(const EfSsdbnAcc *a, const EfSsdbnAcc *b, const char *what)
{
    const EfSsdbn *m = b->m;
    if (memcmp(&a->loglik, &b->loglik, sizeof a->loglik))
        fail_msg("%s: loglik %.17g vs %.17g", what, a->loglik, b->loglik);
    assert_int_equal(a->seqs, b->seqs);
    assert_int_equal(a->skipped, b->skipped);
    assert_int_equal(a->frames, b->frames);
    if (memcmp(a->stay, b->stay, sizeof(double) * m->S) || memcmp(a->den, b->den, sizeof(double) * m->S))
        fail_msg("%s: stay or leave counts differ (stay[0] %.17g vs %.17g)", what, a->stay[0], b->stay[0]);
    for (int k = 0; k < 2; k++) {
        const size_t G = (size_t)m->S * m->M[k];
        const size_t C = m->full[k] ? (size_t)m->D[k] * m->D[k] : (size_t)m->D[k];
        if (memcmp(a->occ[k], b->occ[k], sizeof(double) * G) || memcmp(a->sx[k], b->sx[k], sizeof(double) * G * m->D[k]) ||
            memcmp(a->sxx[k], b->sxx[k], sizeof(double) * G * C))
            fail_msg("%s: stream %d's sums differ (occ[0] %.17g vs %.17g)", what, k, a->occ[k][0], b->occ[k][0]);
    }
}

/* The E-step of seqs on the general path with block length B (-1: the whole sequence). */
static EfSsdbnAcc *estep_blocks(const EfSsdbn *m, const EfSsdbnSeq *seqs, int n, int B, int threads)
{
    EfSsdbnAcc *a = ef_ssdbn_acc_alloc(m, 1); /* (acc_new refuses the chain that goes back) */
    assert_non_null(a);
    ef_ssdbn_fb_log_domain = 1; /* the diagonal models too take the general path */
    ef_estep_block_len = B;
    const int rc = ef_ssdbn_acc_add_seqs(a, seqs, n, threads);
    ef_estep_block_len = 0;
    ef_ssdbn_fb_log_domain = 0;
    assert_int_equal(rc, 0);
    return a;
}

EF_TEST(test_blocked_general_path_same_bits)
{
    struct {
        int S, Me, Mv, De, Dv, fe, fv, end_last, bidir;
        double we, wv;
    } cfg[] = {
        {4, 4, 4, 2, 12, 0, 0, 1, 0, 1.0, 1.0}, /* the default model */
        {3, 2, 3, 2, 4, 1, 1, 1, 0, 1.0, 1.0},  /* full covariances */
        {5, 3, 1, 2, 3, 0, 1, 0, 0, 0.7, 1.3},  /* no end state, one mixture, stream weights */
        {4, 2, 2, 2, 3, 0, 0, 0, 1, 1.0, 1.0},  /* the chain that goes back */
    };
    const int lens[] = {1, 2, 4, 5, 37, 211}, blocks[] = {1, 2, 3, 7, 16, 36, 37, 38, 300};
    for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++) {
        EfSsdbn *m = random_model(cfg[c].S, cfg[c].Me, cfg[c].Mv, cfg[c].De, cfg[c].Dv, cfg[c].fe, cfg[c].fv, 1.0);
        assert_int_equal(ef_ssdbn_set_stream_weight(m, 0, cfg[c].we), 0);
        assert_int_equal(ef_ssdbn_set_stream_weight(m, 1, cfg[c].wv), 0);
        ef_ssdbn_set_end_last(m, cfg[c].end_last);
        Data d[6];
        EfSsdbnSeq seqs[6];
        int n = 0;
        for (size_t i = 0; i < sizeof lens / sizeof lens[0]; i++) {
            if (cfg[c].end_last && lens[i] < cfg[c].S) continue;
            d[n] = sample_data(m, 1, lens[i]);
            seqs[n] = d[n].seqs[0];
            n++;
        }
        if (cfg[c].bidir) {
            for (int s = 0; s < cfg[c].S; s++) {
                const double stay = 0.5 + 0.1 * s / cfg[c].S;
                assert_int_equal(ef_ssdbn_set_transitions(m, s, stay, s == 0 ? 0.0 : s < cfg[c].S - 1 ? 0.15 : 1 - stay), 0);
            }
            assert_int_equal(ef_ssdbn_bidirectional(m), 1);
        }
        EfSsdbnAcc *ref = estep_blocks(m, seqs, n, -1, 1);
        assert_int_equal(ref->seqs, n);
        for (size_t b = 0; b < sizeof blocks / sizeof blocks[0]; b++)
            for (int threads = 1; threads <= 2; threads++) {
                EfSsdbnAcc *a = estep_blocks(m, seqs, n, blocks[b], threads);
                EfSsdbnAcc *r = threads == 1 ? ref : estep_blocks(m, seqs, n, -1, threads);
                char what[80];
                snprintf(what, sizeof what, "config %zu, blocks of %d, %d thread(s)", c, blocks[b], threads);
                acc_same(a, r, what);
                if (r != ref) ef_ssdbn_acc_free(r);
                ef_ssdbn_acc_free(a);
            }
        ef_ssdbn_acc_free(ref);
        for (int i = 0; i < n; i++) data_free(&d[i]);
        ef_ssdbn_free(m);
    }
}

/* The default: a sequence over EF_ESTEP_BLOCK_MIN frames goes in blocks of ceil(sqrt(T)) (a
 * last block shorter than the others), the same bits as the whole. */
EF_TEST(test_long_sequence_blocked_by_default)
{
    EfSsdbn *m = random_model(4, 4, 4, 2, 12, 0, 0, 1.0);
    const int T = EF_ESTEP_BLOCK_MIN + 1001;
    for (int s = 0; s < 3; s++) assert_int_equal(ef_ssdbn_set_self_loop(m, s, 1.0 - 4.0 / T), 0); /* every state visited */
    Data d = sample_data(m, 1, T);
    EfSsdbnAcc *ref = estep_blocks(m, d.seqs, 1, -1, 1), *a = estep_blocks(m, d.seqs, 1, 0, 1);
    acc_same(a, ref, "default blocks");
    assert_int_equal(a->seqs, 1);
    assert_true(isfinite(a->loglik));
    ef_ssdbn_acc_free(a);
    ef_ssdbn_acc_free(ref);
    data_free(&d);
    ef_ssdbn_free(m);
}

/* A sequence with a NaN in its last block is refused in pass 1 (skipped, nothing added), as
 * the whole-sequence path skips it; the next sequence is added. */
EF_TEST(test_blocked_skips_what_the_whole_path_skips)
{
    EfSsdbn *m = random_model(3, 2, 2, 2, 3, 0, 0, 1.0);
    Data d = sample_data(m, 2, 40);
    d.xv[38 * 3 + 1] = NAN; /* frame 38 of sequence 0 (ef_ssdbn_check_finite is not asked: the E-step itself) */
    EfSsdbnAcc *ref = ef_ssdbn_acc_alloc(m, 1), *a = ef_ssdbn_acc_alloc(m, 1);
    ef_ssdbn_fb_log_domain = 1;
    ef_estep_block_len = -1;
    assert_int_equal(ef_ssdbn_estep(ref, d.seqs, 2, 1), 0);
    ef_estep_block_len = 6;
    assert_int_equal(ef_ssdbn_estep(a, d.seqs, 2, 1), 0);
    ef_estep_block_len = 0;
    ef_ssdbn_fb_log_domain = 0;
    assert_int_equal(ref->skipped, 1);
    assert_int_equal(ref->seqs, 1);
    acc_same(a, ref, "a NaN frame");
    ef_ssdbn_acc_free(a);
    ef_ssdbn_acc_free(ref);
    data_free(&d);
    ef_ssdbn_free(m);
}

/* log sum exp of the mixture log-likelihoods l (M) and the responsibilities r. */
static double mix_resp(const double *l, int M, double *r)
{
    const double lz = lse(l, M);
    for (int j = 0; j < M; j++) r[j] = exp(l[j] - lz);
    return lz;
}

/* Brute force: every allowed path of a 7-frame sequence (trainer_util.h's enumerate, its own
 * Gaussian densities) gives log p(O), the state and stay posteriors and, with each frame's
 * mixture responsibilities, every occupancy and moment; the blocked E-step (blocks of 2 and 3)
 * agrees to 1e-12. */
EF_TEST(test_blocked_against_brute_force)
{
    for (int end_last = 0; end_last <= 1; end_last++) {
        EfSsdbn *m = random_model(3, 2, 3, 2, 2, 0, 1, 0.4); /* close states: no posterior below the prune */
        ef_ssdbn_set_end_last(m, end_last);
        enum { T = 7, S = 3 };
        Data d = sample_data(m, 1, T);
        int paths[64 * T], cnt;
        double lp[64];
        cnt = enumerate(m, d.xe, d.xv, T, 3, paths, lp);
        assert_true(cnt > 10);
        const double L = lse(lp, cnt);
        double gam[T][S] = {{0}}, stay[S] = {0}, den[S] = {0};
        for (int p = 0; p < cnt; p++) {
            const double w = exp(lp[p] - L);
            const int *s = paths + (size_t)p * T;
            for (int t = 0; t < T; t++) {
                gam[t][s[t]] += w;
                if (t + 1 < T) {
                    den[s[t]] += s[t] < S - 1 ? w : 0.0;
                    if (s[t + 1] == s[t] && s[t] < S - 1) stay[s[t]] += w;
                }
            }
        }
        EfSsdbnAcc *ref = ef_ssdbn_acc_new(m);
        for (int k = 0; k < 2; k++) {
            const int M = ef_ssdbn_n_mix(m, k), D = ef_ssdbn_dim(m, k), full = ef_ssdbn_cov_full(m, k);
            const double *x = k ? d.xv : d.xe;
            for (int t = 0; t < T; t++)
                for (int s = 0; s < S; s++) {
                    double l[8], r[8];
                    for (int j = 0; j < M; j++)
                        l[j] = ef_ssdbn_log_weight(m, k, s, j) +
                               ref_lognorm(D, full, ef_ssdbn_mean(m, k, s, j), ef_ssdbn_cov(m, k, s, j), x + t * D);
                    mix_resp(l, M, r);
                    for (int j = 0; j < M; j++) {
                        const double p = gam[t][s] * r[j];
                        const int g = s * M + j;
                        ref->occ[k][g] += p;
                        for (int a = 0; a < D; a++) {
                            ref->sx[k][g * D + a] += p * x[t * D + a];
                            if (!full) ref->sxx[k][g * D + a] += p * x[t * D + a] * x[t * D + a];
                            for (int b = a; full && b < D; b++) ref->sxx[k][(g * D + a) * D + b] += p * x[t * D + a] * x[t * D + b];
                        }
                    }
                }
        }
        for (int B = 2; B <= 3; B++) {
            EfSsdbnAcc *a = estep_blocks(m, d.seqs, 1, B, 1);
            NEAR(a->loglik, L, 1e-12);
            for (int s = 0; s < S - 1; s++) {
                NEAR(a->stay[s], stay[s], 1e-12);
                NEAR(a->den[s], den[s], 1e-12);
            }
            for (int k = 0; k < 2; k++) {
                const int G = S * ef_ssdbn_n_mix(m, k), D = ef_ssdbn_dim(m, k);
                const int C = ef_ssdbn_cov_full(m, k) ? D * D : D;
                for (int g = 0; g < G; g++) {
                    NEAR(a->occ[k][g], ref->occ[k][g], 1e-12);
                    for (int i = 0; i < D; i++) NEAR(a->sx[k][g * D + i], ref->sx[k][g * D + i], 1e-12);
                    for (int i = 0; i < C; i++)
                        if (!ef_ssdbn_cov_full(m, k) || i % D >= i / D) /* the upper triangle is summed */
                            NEAR(a->sxx[k][g * C + i], ref->sxx[k][g * C + i], 1e-12);
                }
            }
            ef_ssdbn_acc_free(a);
        }
        ef_ssdbn_acc_free(ref);
        data_free(&d);
        ef_ssdbn_free(m);
    }
}

/* ef_ssdbn_emission_loglik evaluates its second stream in blocks of EF_SSDBN_LL_BLOCK frames
 * (init's scratch): the same bits as the two streams evaluated whole and weighted. */
EF_TEST(test_emission_loglik_in_blocks)
{
    EfSsdbn *m = random_model(4, 3, 4, 2, 5, 0, 1, 1.0);
    assert_int_equal(ef_ssdbn_set_stream_weight(m, 0, 0.8), 0);
    assert_int_equal(ef_ssdbn_set_stream_weight(m, 1, 1.25), 0);
    const int T = 2 * EF_SSDBN_LL_BLOCK + 17, S = 4;
    Data d = sample_data(m, 1, T);
    double *ll = malloc(sizeof(double) * T * S), *a = malloc(sizeof(double) * T * S), *b = malloc(sizeof(double) * T * S);
    assert_int_equal(ef_ssdbn_emission_loglik(m, d.xe, d.xv, T, EF_SSDBN_USE_EV, ll), 0);
    assert_int_equal(ef_ssdbn_stream_loglik(m, 0, d.xe, T, a, NULL), 0);
    assert_int_equal(ef_ssdbn_stream_loglik(m, 1, d.xv, T, b, NULL), 0);
    for (int i = 0; i < T * S; i++) {
        const double want = 0.8 * a[i] + 1.25 * b[i];
        if (memcmp(&ll[i], &want, sizeof want)) fail_msg("frame %d state %d: %.17g vs %.17g", i / S, i % S, ll[i], want);
    }
    free(ll);
    free(a);
    free(b);
    data_free(&d);
    ef_ssdbn_free(m);
}

EF_TEST_MAIN(test_blocked_general_path_same_bits, test_long_sequence_blocked_by_default,
             test_blocked_skips_what_the_whole_path_skips, test_blocked_against_brute_force,
             test_emission_loglik_in_blocks)
