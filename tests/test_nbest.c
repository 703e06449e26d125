/* N-best state paths (trainer/nbest.c): the merge pruned by its bound returns the full
 * merge's paths and scores bit for bit (ef_ssdbn_nbest_prune = 0 is the full merge), both are
 * the brute-force ranking on small cases (every path enumerated, its score summed in the
 * merge's order, so equal to the bit), ties included, and the bound prunes most tokens on a
 * sequence like synthesis'. */
#include "tests/testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/rng.h"
#include "trainer/ssdbn.h"
#include "trainer/ssdbn_internal.h"

static uint64_t g_rng = 0x9e3779b97f4a7c15ull;
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }

static EfSsdbn *chain(int S, const double *stay, int end_last)
{
    EfSsdbn *m = ef_ssdbn_new(S, 1, 1, 1, 1, 0, 0);
    assert_non_null(m);
    for (int s = 0; s + 1 < S; s++) assert_int_equal(ef_ssdbn_set_self_loop(m, s, stay[s]), 0);
    ef_ssdbn_set_end_last(m, end_last);
    return m;
}

/* ll from a path through S states with Gaussian-like scores, noise sd `noise` (0: ties) */
static void structured_ll(int S, int T, double noise, double *ll)
{
    int s = 0;
    for (int t = 0; t < T; t++) {
        if (t > 0 && s < S - 1 && urand() < (double)S / T) s++;
        const double x = s + noise * (urand() - 0.5) * 3.0;
        for (int j = 0; j < S; j++) ll[t * S + j] = -0.5 * (x - j) * (x - j) * 4.0;
    }
}

typedef struct {
    double score;
    int id;
} Ranked;

static int by_score_desc(const void *a, const void *b)
{
    const double x = ((const Ranked *)a)->score, y = ((const Ranked *)b)->score;
    return x < y ? 1 : x > y ? -1 : 0;
}

/* Every allowed path (state 0 first, each step stay or up by one; the last state at the end
 * when end_last), its score summed as the merge does: ((s + transition) + emission) per frame.
 * Returns how many (<= cap); paths cap x T. */
static int all_paths(int S, int T, const double *stay, int end_last, const double *ll, int cap, int *paths,
                     double *score)
{
    double la[16], lb[16];
    for (int i = 0; i < S; i++) {
        la[i] = i == S - 1 ? 0.0 : log(stay[i]);
        lb[i] = i == S - 1 ? -INFINITY : log1p(-stay[i]);
    }
    int n = 0;
    for (unsigned long code = 0; code < (1ul << (T - 1)); code++) {
        int s = 0, ok = 1, p[32];
        double sc = ll[0];
        p[0] = 0;
        for (int t = 1; t < T && ok; t++) {
            const int up = (int)((code >> (t - 1)) & 1);
            if (up && s == S - 1) ok = 0;
            else {
                sc = (sc + (up ? lb[s] : la[s])) + ll[t * S + s + up];
                s += up;
                p[t] = s;
            }
        }
        if (!ok || (end_last && s != S - 1) || sc == -INFINITY) continue;
        assert_true(n < cap);
        memcpy(paths + (size_t)n * T, p, sizeof(int) * T);
        score[n++] = sc;
    }
    return n;
}

/* nbest with and without the bound: the same paths and scores bit for bit; returns n_found */
static int both_equal(const EfSsdbn *m, const double *ll, int T, int N, int *paths, double *scores, long *kept,
                      long *full)
{
    int *p0 = malloc(sizeof(int) * (size_t)N * T);
    double *s0 = malloc(sizeof(double) * (size_t)N);
    assert_non_null(p0);
    assert_non_null(s0);
    int n0 = -1, n1 = -1;
    ef_ssdbn_nbest_prune = 0;
    long before = ef_ssdbn_nbest_tokens;
    const int rc0 = ef_ssdbn_nbest_ll(m, ll, T, N, p0, s0, &n0);
    if (full) *full = ef_ssdbn_nbest_tokens - before;
    ef_ssdbn_nbest_prune = 1;
    before = ef_ssdbn_nbest_tokens;
    const int rc1 = ef_ssdbn_nbest_ll(m, ll, T, N, paths, scores, &n1);
    if (kept) *kept = ef_ssdbn_nbest_tokens - before;
    assert_int_equal(rc1, rc0);
    if (rc0 == 0) {
        assert_int_equal(n1, n0);
        assert_memory_equal(s0, scores, sizeof(double) * (size_t)n0);
        assert_memory_equal(p0, paths, sizeof(int) * (size_t)n0 * T);
    }
    free(p0);
    free(s0);
    return rc0 ? -1 : n0;
}

/* Small chains, random and tied emissions, both ends: the brute-force ranking. */
EF_TEST(test_nbest_small_cases_equal_brute_force)
{
    enum { CAP = 4096 };
    int *bp = malloc(sizeof(int) * CAP * 13), *np = malloc(sizeof(int) * CAP * 13);
    double *bs = malloc(sizeof(double) * CAP), *ns = malloc(sizeof(double) * CAP);
    Ranked *r = malloc(sizeof(Ranked) * CAP);
    assert_non_null(bp);
    assert_non_null(np);
    assert_non_null(bs);
    assert_non_null(ns);
    assert_non_null(r);
    int cases = 0;
    for (int it = 0; it < 400; it++) {
        const int S = 1 + it % 5, T = 1 + (int)(urand() * 13), end_last = it % 3 != 0;
        const int kind = it % 4; /* 0 random, 1 structured, 2 ties, 3 some -inf */
        const int Ns[] = {1, 2, 3, 7, 20, 50, 5000};
        const int N = Ns[(it / 5) % 7];
        double stay[16], ll[13 * 5];
        for (int s = 0; s < S; s++) stay[s] = kind == 2 ? 0.5 : 0.05 + 0.9 * urand();
        if (kind == 1) structured_ll(S, T, 0.8, ll);
        else
            for (int i = 0; i < T * S; i++)
                ll[i] = kind == 2 ? -(double)(int)(urand() * 3) : kind == 3 && urand() < 0.15 ? -INFINITY : -3.0 * urand();
        EfSsdbn *m = chain(S, stay, end_last);
        const int n_all = all_paths(S, T, stay, end_last, ll, CAP, bp, bs);
        const int n = both_equal(m, ll, T, N, np, ns, NULL, NULL);
        if (n_all == 0) {
            assert_int_equal(n, -1); /* no allowed path: an error, both ways */
            ef_ssdbn_free(m);
            continue;
        }
        assert_int_equal(n, n_all < N ? n_all : N);
        for (int i = 0; i < n_all; i++) r[i] = (Ranked){bs[i], i};
        qsort(r, (size_t)n_all, sizeof *r, by_score_desc);
        for (int i = 0; i < n; i++) {
            assert_true(ns[i] == r[i].score); /* the k-th best score, to the bit */
            int hit = -1;
            for (int q = 0; q < n_all && hit < 0; q++)
                if (!memcmp(bp + (size_t)q * T, np + (size_t)i * T, sizeof(int) * T)) hit = q;
            assert_true(hit >= 0);       /* an allowed path */
            assert_true(bs[hit] == ns[i]); /* with its own score */
            for (int j = 0; j < i; j++) assert_true(memcmp(np + (size_t)j * T, np + (size_t)i * T, sizeof(int) * T));
        }
        cases++;
        ef_ssdbn_free(m);
    }
    assert_true(cases > 300);
    free(bp);
    free(np);
    free(bs);
    free(ns);
    free(r);
}

/* Synthesis-sized sequences (250 frames, 4 states, N = 10 and 50): the bound keeps the same
 * paths and prunes most of the merge; long sequences and heavy ties too. */
EF_TEST(test_nbest_bound_prunes_and_keeps_the_paths)
{
    enum { T = 250, S = 4 };
    static double ll[T * S];
    static int paths[200 * T];
    static double scores[200];
    const double stay[S] = {0.95, 0.97, 0.96, 1.0};
    for (int e = 0; e < 2; e++) {
        EfSsdbn *m = chain(S, stay, e);
        long kept_all = 0, full_all = 0;
        for (int it = 0; it < 12; it++) {
            structured_ll(S, T, 0.4 + 0.1 * it, ll);
            long kept = 0, full = 0;
            const int N = it % 3 == 0 ? 10 : it % 3 == 1 ? 50 : 200;
            assert_true(both_equal(m, ll, T, N, paths, scores, &kept, &full) == N);
            assert_true(kept <= full);
            kept_all += kept;
            full_all += full;
        }
        print_message("nbest bound (end_last %d): %ld of %ld tokens kept (%.1f %%)\n", e, kept_all, full_all,
                      100.0 * kept_all / full_all);
        assert_true(kept_all * 2 < full_all);
        /* ties everywhere: integer emissions and equal transitions */
        const double half[S] = {0.5, 0.5, 0.5, 1.0};
        EfSsdbn *h = chain(S, half, e);
        for (int i = 0; i < T * S; i++) ll[i] = -(double)(int)(urand() * 2);
        assert_true(both_equal(h, ll, T, 50, paths, scores, NULL, NULL) == 50);
        /* a long sequence */
        enum { TL = 5000 };
        double *lll = malloc(sizeof(double) * TL * S);
        int *pl = malloc(sizeof(int) * 50 * TL);
        assert_non_null(lll);
        assert_non_null(pl);
        structured_ll(S, TL, 0.7, lll);
        assert_true(both_equal(m, lll, TL, 50, pl, scores, NULL, NULL) == 50);
        free(lll);
        free(pl);
        ef_ssdbn_free(h);
        ef_ssdbn_free(m);
    }
}

/* What nbest refuses: bad arguments, a chain that goes back, a sequence shorter than the model
 * that must end in its last state; a sequence no path explains is an error, not zero paths. */
EF_TEST(test_nbest_refusals)
{
    const double stay[3] = {0.9, 0.9, 1.0};
    EfSsdbn *m = chain(3, stay, 1);
    double ll[6] = {0, 0, 0, 0, 0, 0}, sc[4];
    int p[8], nf = -1;
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, 0, 2, p, sc, &nf), EF_ERR_RANGE);
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, 2, 0, p, sc, &nf), EF_ERR_RANGE);
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, 2, 2, p, sc, &nf), EF_ERR_RANGE); /* 2 frames, 3 states */
    assert_non_null(strstr(ef_error_message(), "cannot end in the last"));
    for (int i = 0; i < 6; i++) ll[i] = -INFINITY; /* no state explains a frame */
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, 2, 1, p, sc, &nf), EF_ERR_RANGE);
    ef_ssdbn_set_end_last(m, 0);
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, 2, 1, p, sc, &nf), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "zero likelihood"));
    assert_int_equal(nf, -1);
    assert_int_equal(ef_ssdbn_set_transitions(m, 1, 0.5, 0.2), 0); /* goes back */
    assert_int_equal(ef_ssdbn_nbest_ll(m, ll, 2, 1, p, sc, &nf), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "left-to-right"));
    ef_ssdbn_free(m);
}

EF_TEST_MAIN(test_nbest_small_cases_equal_brute_force, test_nbest_bound_prunes_and_keeps_the_paths,
             test_nbest_refusals)
