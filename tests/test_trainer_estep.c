/* Tests for the trainer's E-step kernels (trainer/estep*): against the general path, scaled
 * forward-backward against the log domain, non-finite emissions. */
#include "tests/trainer_util.h"

/* The E-step's diagonal kernel (trainer/estep_diag.h: emissions relative to a per-frame
 * offset, the scaled forward-backward, moments in transposed sums), in every build this CPU
 * can run (base, AVX2 + FMA, AVX-512), against the general path (log-domain forward-backward,
 * per-Gaussian sums, forced by ef_ssdbn_fb_log_domain): occupancies, moments, stay and leave
 * counts and log p agree to 1e-9 relative. Models: the default (4 states, 4 + 4 mixtures,
 * the specialised code), 3 and 6 states (the generic code, 2 blocks of states), an odd number
 * of mixtures, stream weights other than 1, odd and even lengths, and one sequence longer than
 * EF_ESTEP_KEEP_MAX (its responsibilities computed twice). The kernel must not hand over
 * (ef_ssdbn_fb_fallbacks unchanged), so the comparison is of the kernel itself. */
#include "trainer/estep_internal.h"
static void acc_close(const EfSsdbnAcc *a, const EfSsdbnAcc *b, const char *what)
{
    const EfSsdbn *m = a->m;
    const double tol = 1e-9;
#define CLOSE(x, y, scale)                                                                                      \
    do {                                                                                                      \
        if (!(fabs((x) - (y)) <= tol * (scale)))                                                              \
            fail_msg("%s: %s %.17g vs %.17g", what, #x, (double)(x), (double)(y));                          \
    } while (0)
    CLOSE(a->loglik, b->loglik, fabs(b->loglik));
    assert_int_equal(a->seqs, b->seqs);
    assert_int_equal(a->frames, b->frames);
    for (int s = 0; s + 1 < m->S; s++) {
        CLOSE(a->stay[s], b->stay[s], b->den[s] + 1);
        CLOSE(a->den[s], b->den[s], b->den[s] + 1);
    }
    for (int k = 0; k < 2; k++) {
        const int G = m->S * m->M[k], D = m->D[k];
        for (int g = 0; g < G; g++) {
            double xs = 1;
            for (int d = 0; d < D; d++) xs += fabs(b->sxx[k][(size_t)g * D + d]);
            CLOSE(a->occ[k][g], b->occ[k][g], b->occ[k][g] + 1);
            for (int d = 0; d < D; d++) {
                CLOSE(a->sx[k][(size_t)g * D + d], b->sx[k][(size_t)g * D + d], sqrt(xs * (b->occ[k][g] + 1)));
                CLOSE(a->sxx[k][(size_t)g * D + d], b->sxx[k][(size_t)g * D + d], xs);
            }
        }
    }
#undef CLOSE
}

EF_TEST(test_estep_kernels_match_general_path)
{
    struct {
        int S, Me, Mv, De, Dv;
        double we, wv;
        int T, long_seq;
    } cfg[] = {{4, 4, 4, 2, 12, 1.0, 1.0, 31, 0}, {4, 4, 4, 2, 12, 1.0, 1.0, 40, 1}, {3, 2, 3, 2, 5, 1.0, 1.0, 24, 0},
               {6, 3, 1, 2, 4, 0.7, 1.3, 27, 0}, {4, 4, 4, 2, 36, 0.5, 1.5, 20, 0}};
    int kernels = 0;
    for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++) {
        EfSsdbn *m = random_model(cfg[c].S, cfg[c].Me, cfg[c].Mv, cfg[c].De, cfg[c].Dv, 0, 0, 1.0);
        assert_int_equal(ef_ssdbn_set_stream_weight(m, 0, cfg[c].we), 0);
        assert_int_equal(ef_ssdbn_set_stream_weight(m, 1, cfg[c].wv), 0);
        Data d = sample_data(m, 7, cfg[c].T);
        Data big = {0};
        EfSsdbnSeq seqs[8];
        int n = 7;
        memcpy(seqs, d.seqs, sizeof(EfSsdbnSeq) * 7);
        if (cfg[c].long_seq) { /* longer than EF_ESTEP_KEEP_MAX */
            big = sample_data(m, 1, EF_ESTEP_KEEP_MAX + 101);
            seqs[n++] = big.seqs[0];
            /* and the scaled forward-backward takes it too (its bounds once doubled every frame:
             * every sequence past ~1000 frames went to the log domain) */
            const long fell = ef_ssdbn_fb_fallbacks;
            double *g = malloc(sizeof(double) * (size_t)big.T * cfg[c].S), lp;
            assert_int_equal(ef_ssdbn_posteriors(m, big.xe, big.xv, big.T, EF_SSDBN_USE_EV, g, &lp), 0);
            assert_int_equal(ef_ssdbn_fb_fallbacks, fell);
            free(g);
        }
        EfSsdbnAcc *ref = ef_ssdbn_acc_new(m);
        ef_ssdbn_fb_log_domain = 1;
        assert_int_equal(ef_ssdbn_acc_add_seqs(ref, seqs, n, 1), 0);
        ef_ssdbn_fb_log_domain = 0;
        for (int isa = 1; isa <= 3; isa++) {
            if (!ef_estep_isa_available(isa)) continue;
            EfSsdbnAcc *a = ef_ssdbn_acc_new(m);
            const long fell = ef_ssdbn_fb_fallbacks;
            ef_estep_isa = isa;
            assert_int_equal(ef_ssdbn_acc_add_seqs(a, seqs, n, 1), 0);
            ef_estep_isa = 0;
            if (ef_ssdbn_fb_fallbacks != fell) /* the kernel did it all */
                fail_msg("config %zu, build %d: %ld sequence(s) handed over", c, isa, ef_ssdbn_fb_fallbacks - fell);
            char what[64];
            snprintf(what, sizeof what, "config %zu, build %d", c, isa);
            acc_close(a, ref, what);
            ef_ssdbn_acc_free(a);
            kernels++;
        }
        ef_ssdbn_acc_free(ref);
        data_free(&d);
        if (cfg[c].long_seq) data_free(&big);
        ef_ssdbn_free(m);
    }
    assert_true(kernels >= 5); /* at least the base build of every configuration */

    /* Hard data: 4 states 60 standard deviations apart, sequences that run through them in
     * segments of random length and fall back to an earlier state's values for a few frames (the
     * chain cannot follow): emissions thousands of nats below the best, cut where states have
     * mass. The kernel carries its bounds (ef_estep_bounded) or hands over, and the statistics
     * are those of the log domain either way. */
    EfSsdbn *m = ef_ssdbn_new(4, 2, 2, 2, 3, 0, 0);
    for (int s = 0; s < 4; s++) {
        if (s < 3) assert_int_equal(ef_ssdbn_set_self_loop(m, s, 0.8), 0);
        for (int k = 0; k < 2; k++)
            for (int j = 0; j < 2; j++) {
                double mu[3], var[3] = {1, 1, 1};
                for (int d = 0; d < 3; d++) mu[d] = 60.0 * s + (j ? 2.0 : -2.0);
                assert_int_equal(ef_ssdbn_set_gaussian(m, k, s, j, mu, var), 0);
            }
    }
    enum { NS = 40, TMAX = 60 };
    static double xe[NS][TMAX * 2], xv[NS][TMAX * 3];
    EfSsdbnSeq hs[NS];
    for (int i = 0; i < NS; i++) {
        int T = 20 + (int)(urand() * 40), state = 0;
        for (int t = 0; t < T; t++) {
            if (state < 3 && urand() < 0.12) state++;
            int shown = urand() < 0.08 && state > 0 ? (int)(urand() * state) : state; /* a fall back */
            for (int d = 0; d < 2; d++) xe[i][t * 2 + d] = 60.0 * shown + nrand();
            for (int d = 0; d < 3; d++) xv[i][t * 3 + d] = 60.0 * shown + nrand();
        }
        hs[i] = (EfSsdbnSeq){xe[i], xv[i], T};
    }
    EfSsdbnAcc *ref = ef_ssdbn_acc_new(m);
    ef_ssdbn_fb_log_domain = 1;
    assert_int_equal(ef_ssdbn_acc_add_seqs(ref, hs, NS, 1), 0);
    ef_ssdbn_fb_log_domain = 0;
    const long b0 = ef_estep_bounded, f0 = ef_ssdbn_fb_fallbacks;
    EfSsdbnAcc *a = ef_ssdbn_acc_new(m);
    assert_int_equal(ef_ssdbn_acc_add_seqs(a, hs, NS, 1), 0);
    fprintf(stderr, "hard data: %d sequences, %ld with bounds carried, %ld handed over\n", ref->seqs,
            ef_estep_bounded - b0, ef_ssdbn_fb_fallbacks - f0);
    assert_true(ef_estep_bounded > b0);
    assert_true(ref->seqs > NS / 2);
    acc_close(a, ref, "hard data");
    ef_ssdbn_acc_free(a);
    ef_ssdbn_acc_free(ref);
    ef_ssdbn_free(m);
}

/* The scaled forward-backward (trainer/infer.c fb_scaled, the default path of
 * ef_ssdbn_forward_backward_ll) against the log-domain pass (fb_core, forced by
 * ef_ssdbn_fb_log_domain): chain and bidirectional, with and without the end constraint,
 * 1..300 frames. Mild emissions: the scaled path is taken and agrees (gamma to 1e-12, log p to
 * 1e-13 relative). Emissions thousands of nats apart, with the data leaving a state and
 * coming back to it (a scaled pass underflows there: a frame no surviving state explains): the
 * guards (scale 0, backward overflow, the error bounds) hand over to the log domain, whose
 * result is then returned exactly. Without the handover these trials return -inf or NaN. */
#include "trainer/ssdbn_internal.h"
EF_TEST(test_scaled_forward_backward_matches_log_domain)
{
    g_rng = 0x4729c28ae3a0e749ull; /* its draws of the one-file order (trainer_util.h) */
    int taken = 0, handed = 0;
    for (int trial = 0; trial < 120; trial++) {
        const int S = 1 + trial % 6, T = trial % 5 == 0 ? 1 + trial % 7 : 20 + (trial * 37) % 281;
        const int bidir = (trial / 6) % 2, end_last = (trial / 12) % 2, extreme = (trial / 24) % 2;
        EfSsdbn *m = ef_ssdbn_new(S, 1, 1, 1, 1, 0, 0);
        assert_non_null(m);
        for (int j = 0; j < S - 1; j++) assert_int_equal(ef_ssdbn_set_self_loop(m, j, 0.5 + 0.45 * urand()), 0);
        if (bidir) assert_int_equal(ef_ssdbn_make_bidirectional(m), 0);
        ef_ssdbn_set_end_last(m, end_last && !bidir);
        if (ef_ssdbn_end_last(m) && T < S) {
            ef_ssdbn_free(m);
            continue;
        }
        double *ll = malloc(sizeof(double) * T * S), *g0 = malloc(sizeof(double) * T * S), *g1 = malloc(sizeof(double) * T * S);
        for (int t = 0; t < T; t++) {
            /* extreme: the data sits in one state for a stretch, then another, far apart */
            const int here = (t / 15) % S;
            for (int j = 0; j < S; j++)
                ll[t * S + j] = extreme ? -3000.0 * abs(j - here) - 50 * urand() : -5.0 * urand() - 2.0 * abs(j - here);
        }
        double lp0, lp1;
        ef_ssdbn_fb_log_domain = 1;
        const int r0 = ef_ssdbn_forward_backward_ll(m, ll, T, g0, &lp0);
        ef_ssdbn_fb_log_domain = 0;
        const long before = ef_ssdbn_fb_fallbacks;
        const int r1 = ef_ssdbn_forward_backward_ll(m, ll, T, g1, &lp1);
        const int fell = ef_ssdbn_fb_fallbacks != before;
        assert_int_equal(r0, r1);
        if (r0 == 0) {
            if (!(fabs(lp1 - lp0) <= 1e-13 * fabs(lp0)))
                fail_msg("trial %d (S %d T %d bidir %d end %d extreme %d): log p %.17g vs %.17g", trial, S, T, bidir,
                         ef_ssdbn_end_last(m), extreme, lp1, lp0);
            for (int i = 0; i < T * S; i++)
                if (!(fabs(g1[i] - g0[i]) <= 1e-12)) fail_msg("trial %d: gamma[%d] %.17g vs %.17g", trial, i, g1[i], g0[i]);
            double lq;
            assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, T, NULL, &lq), 0); /* forward only */
            assert_true(fabs(lq - lp0) <= 1e-13 * fabs(lp0));
            if (fell) {
                handed++;
                assert_true(lp1 == lp0); /* the log domain's own result */
            } else {
                taken++;
            }
            if (!extreme && T > 10) assert_false(fell);
        }
        free(ll);
        free(g0);
        free(g1);
        ef_ssdbn_free(m);
    }
    fprintf(stderr, "scaled forward-backward: taken %d times, handed to the log domain %d times\n", taken, handed);
    assert_true(taken > 40);
    assert_true(handed > 5);
}

/* A frame log emission that is not finite is treated the same by the scaled and the
 * log-domain forward-backward: -inf is probability 0 (both succeed and agree, the state's
 * posterior there is 0; a frame no state explains is a zero likelihood in both), NaN or +inf
 * is refused with EF_ERR_NUMERIC by both, wherever it sits (the scaled pass used to take a NaN
 * beside a finite maximum as probability 0 while the log domain failed on it). */
EF_TEST(test_forward_backward_nonfinite_emissions)
{
    enum { S = 3, T = 12 };
    EfSsdbn *m = ef_ssdbn_new(S, 1, 1, 1, 1, 0, 0);
    assert_non_null(m);
    for (int j = 0; j < S - 1; j++) assert_int_equal(ef_ssdbn_set_self_loop(m, j, 0.7), 0);
    for (int end_last = 0; end_last < 2; end_last++) {
        ef_ssdbn_set_end_last(m, end_last);
        static const double bad[] = {NAN, INFINITY, -INFINITY};
        for (int b = 0; b < 3; b++)
            for (int at = 0; at < T * S; at += 5) { /* every state, early and late frames */
                double ll[T * S], g0[T * S], g1[T * S], lp0 = 0, lp1 = 0;
                for (int i = 0; i < T * S; i++) ll[i] = -1.0 - 0.3 * ((i * 7) % 5);
                ll[at] = bad[b];
                ef_ssdbn_fb_log_domain = 1;
                const int r0 = ef_ssdbn_forward_backward_ll(m, ll, T, g0, &lp0);
                ef_ssdbn_fb_log_domain = 0;
                const int r1 = ef_ssdbn_forward_backward_ll(m, ll, T, g1, &lp1);
                if (r0 != r1) fail_msg("emission %g at %d (end %d): log domain %d, scaled %d", bad[b], at, end_last, r0, r1);
                if (b < 2) {
                    assert_int_equal(r0, EF_ERR_NUMERIC);
                    assert_non_null(strstr(ef_error_message(), b == 0 ? "NaN" : "+inf"));
                    continue;
                }
                if (r0 != 0) { /* -inf where every path must pass (state 0 at frame 0): zero likelihood */
                    assert_int_equal(r0, EF_ERR_RANGE);
                    continue;
                }
                assert_true(fabs(lp1 - lp0) <= 1e-12 * fabs(lp0));
                for (int i = 0; i < T * S; i++) assert_true(fabs(g1[i] - g0[i]) <= 1e-12);
                assert_true(g0[at] == 0.0 && g1[at] == 0.0);
            }
    }
    /* a frame that no state explains (every emission -inf): zero likelihood in both */
    double ll[T * S], g[T * S], lp;
    for (int i = 0; i < T * S; i++) ll[i] = i / S == 4 ? -INFINITY : -1.0;
    for (int dom = 0; dom < 2; dom++) {
        ef_ssdbn_fb_log_domain = dom;
        assert_int_equal(ef_ssdbn_forward_backward_ll(m, ll, T, g, &lp), EF_ERR_RANGE);
    }
    ef_ssdbn_fb_log_domain = 0;
    ef_ssdbn_free(m);
}

EF_TEST_MAIN(test_forward_backward_nonfinite_emissions, test_scaled_forward_backward_matches_log_domain,
             test_estep_kernels_match_general_path)
