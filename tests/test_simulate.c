/* Tests for `emofap simulate`: deterministic by seed, documented prototypes, clean errors. */
#include "tests/testutil.h"

#include <math.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "trainer/simulate.h"

static char *slurp(const char *path)
{
    char *s = ef_read_file(path, 1u << 26, NULL);
    assert_non_null(s);
    return s;
}

static void test_same_seed_same_corpus_other_seed_differs(void **state)
{
    (void)state;
    char a[600], b[600], c[600], cmd[2048], pa[700], pb[700], pc[700];
    snprintf(a, sizeof a, "%s/a", ef_test_tmpdir("sim"));
    snprintf(b, sizeof b, "%s/b", ef_test_tmpdir("sim"));
    snprintf(c, sizeof c, "%s/c", ef_test_tmpdir("sim"));
    snprintf(cmd, sizeof cmd, "%s simulate %s --subjects 3 --seed 7 >/dev/null", EF_EMOFAP_BIN, a);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
    snprintf(cmd, sizeof cmd, "%s simulate %s --subjects 3 --seed 7 >/dev/null", EF_EMOFAP_BIN, b);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
    snprintf(cmd, sizeof cmd, "%s simulate %s --subjects 3 --seed 8 >/dev/null", EF_EMOFAP_BIN, c);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
    snprintf(pa, sizeof pa, "%s/seq/P002_happy/obs.csv", a);
    snprintf(pb, sizeof pb, "%s/seq/P002_happy/obs.csv", b);
    snprintf(pc, sizeof pc, "%s/seq/P002_happy/obs.csv", c);
    char *sa = slurp(pa), *sb = slurp(pb), *sc = slurp(pc);
    assert_string_equal(sa, sb);
    assert_true(strcmp(sa, sc) != 0);
    free(sa);
    free(sb);
    free(sc);
    EfCorpus *corp = ef_corpus_open(a);
    assert_non_null(corp);
    assert_int_equal(ef_corpus_count(corp), 18);
    ef_corpus_free(corp);
}

/* At the apex the prototype's signs show: happy stretches and raises the lip corners (FAP 53,
 * 59 > 0) with positive evaluation; surprise opens the jaw (FAP 3 > 0) and raises the brows
 * (FAP 31/33/35 > 0); sadness has negative activation; at frame 1 everything is near 0. */
static void test_apex_follows_prototypes(void **state)
{
    (void)state;
    char root[600], cmd[2048], p[700];
    snprintf(root, sizeof root, "%s/s", ef_test_tmpdir("sim"));
    snprintf(cmd, sizeof cmd, "%s simulate %s --subjects 2 >/dev/null", EF_EMOFAP_BIN, root);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
    EfObs *o = NULL;
    snprintf(p, sizeof p, "%s/seq/P001_happy/obs.csv", root);
    assert_int_equal(ef_obs_read(p, &o), 0);
    const double *last = o->x + (size_t)(o->n - 1) * EF_OBS_DIM, *first = o->x;
    assert_true(last[0] > 0.3);          /* evaluation */
    assert_true(last[2 + 9] > 50);       /* FAP 53 */
    assert_true(last[2 + 10] > 50);      /* FAP 59 */
    assert_true(first[2 + 9] < 30 && first[2 + 9] > -30);
    ef_obs_free(o);
    snprintf(p, sizeof p, "%s/seq/P001_surprise/obs.csv", root);
    assert_int_equal(ef_obs_read(p, &o), 0);
    last = o->x + (size_t)(o->n - 1) * EF_OBS_DIM;
    assert_true(last[2 + 0] > 100);
    /* outer brow (FAP 35): 54 FAPU in the calibrated prototype (was 180), so only its sign */
    assert_true(last[2 + 3] > 60 && last[2 + 4] > 60 && last[2 + 5] > 0);
    ef_obs_free(o);
    snprintf(p, sizeof p, "%s/seq/P001_sadness/obs.csv", root);
    assert_int_equal(ef_obs_read(p, &o), 0);
    last = o->x + (size_t)(o->n - 1) * EF_OBS_DIM;
    assert_true(last[1] < -0.1);
    ef_obs_free(o);
}

static void test_bad_usage_exits_2_and_writes_nothing(void **state)
{
    (void)state;
    char root[600], cmd[2048], err[2048];
    snprintf(root, sizeof root, "%s/x", ef_test_tmpdir("sim"));
    snprintf(cmd, sizeof cmd, "%s simulate %s --subjects 0", EF_EMOFAP_BIN, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "--subjects"));
    assert_false(ef_is_dir(root));
    snprintf(cmd, sizeof cmd, "%s simulate %s --frames 9:3", EF_EMOFAP_BIN, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    snprintf(cmd, sizeof cmd, "%s simulate", EF_EMOFAP_BIN);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    /* an existing non-empty folder is refused without --force */
    snprintf(cmd, sizeof cmd, "%s simulate %s --subjects 1 >/dev/null", EF_EMOFAP_BIN, root);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 2);
    assert_non_null(strstr(err, "not empty"));
}


/* The kernel against closed forms. With zero noise: before the onset every value is exactly 0;
 * at the last frame (apex, t1 <= 1) FAP_k = (f_k + b_k) s with b_k ~ N(0, 10) and
 * s ~ U(0.53, 1.60), so over many sequences its mean is f_k (0.53 + 1.60) / 2 and its variance
 * f_k^2 (1.07)^2 / 12 + 100 E[s^2]; with noise sd 7 the frames before the onset have sd 7. */
static void test_kernel_closed_forms(void **state)
{
    (void)state;
    EfSimProto p;
    memset(&p, 0, sizeof p);
    p.name = "x";
    p.e = 0.5;
    p.a = -0.5;
    for (int k = 0; k < EF_OBS_NFAP; k++) p.fap[k] = 100.0 * (k + 1);
    EfSimRng r;
    ef_trainer_sim_seed(&r, 42);
    enum { N = 40, REPS = 4000 };
    static double x[N * EF_OBS_DIM];
    double sum[EF_OBS_NFAP] = {0}, sum2[EF_OBS_NFAP] = {0};
    const double lo = ef_trainer_sim_intensity[0], hi = ef_trainer_sim_intensity[1];
    for (int rep = 0; rep < REPS; rep++) {
        assert_int_equal(ef_trainer_sim_sequence(&r, &p, N, x), 0);
        for (int k = 0; k < EF_OBS_NFAP; k++) assert_true(x[2 + k] == 0.0); /* frame 1: u = 0 < t0 */
        const double *last = x + (size_t)(N - 1) * EF_OBS_DIM;
        for (int k = 0; k < EF_OBS_NFAP; k++) {
            sum[k] += last[2 + k];
            sum2[k] += last[2 + k] * last[2 + k];
        }
    }
    const double es = (lo + hi) / 2, es2 = (lo * lo + lo * hi + hi * hi) / 3;
    for (int k = 0; k < EF_OBS_NFAP; k++) {
        double mean = sum[k] / REPS, var = sum2[k] / REPS - mean * mean;
        double want_var = p.fap[k] * p.fap[k] * (es2 - es * es) + 100 * es2;
        assert_true(fabs(mean - p.fap[k] * es) < 4 * sqrt(want_var / REPS));
        assert_true(fabs(var / want_var - 1) < 0.1);
    }
    /* noise only */
    memset(p.fap, 0, sizeof p.fap);
    for (int k = 0; k < EF_OBS_NFAP; k++) p.noise[k] = 7;
    double s2 = 0;
    long cnt = 0;
    for (int rep = 0; rep < 2000; rep++) {
        assert_int_equal(ef_trainer_sim_sequence(&r, &p, N, x), 0);
        for (int t = 0; t < 4; t++) /* before the earliest onset (t0 >= 0.10): noise only */
            for (int k = 0; k < EF_OBS_NFAP; k++) {
                s2 += x[t * EF_OBS_DIM + 2 + k] * x[t * EF_OBS_DIM + 2 + k];
                cnt++;
            }
    }
    assert_true(fabs(sqrt(s2 / cnt) / 7 - 1) < 0.03);
    assert_int_equal(ef_trainer_sim_sequence(&r, &p, 0, x), EF_ERR_RANGE);
}

/* The calibrated prototypes keep the measured signs: a smile raises and stretches the lip
 * corners (FAP 59 = 201.3 and 53 = 72.1, the London medians); surprise opens the jaw most. */
static void test_prototypes_are_the_documented_values(void **state)
{
    (void)state;
    const EfSimProto *p;
    assert_int_equal(ef_trainer_sim_prototypes(&p), 6);
    assert_string_equal(p[0].name, "happy");
    assert_true(p[0].fap[10] == 201.3 && p[0].fap[9] == 72.1);
    double maxjaw = 0;
    int arg = -1;
    for (int i = 0; i < 6; i++)
        if (p[i].fap[0] > maxjaw) maxjaw = p[i].fap[0], arg = i;
    assert_string_equal(p[arg].name, "surprise");
}

/* The library driver writes the corpus the CLI writes (same seed, same bytes). */
static void test_library_driver_matches_cli(void **state)
{
    (void)state;
    char a[600], b[600], cmd[2048], pa[700], pb[700];
    snprintf(a, sizeof a, "%s/lib", ef_test_tmpdir("sim"));
    snprintf(b, sizeof b, "%s/cli", ef_test_tmpdir("sim"));
    EfSimParams prm;
    ef_trainer_sim_defaults(&prm);
    prm.subjects = 2;
    prm.seed = 5;
    int nseq = 0, ntest = 0;
    assert_int_equal(ef_trainer_sim_corpus(a, &prm, &nseq, &ntest), 0);
    assert_int_equal(nseq, 12);
    snprintf(cmd, sizeof cmd, "%s simulate %s --subjects 2 --seed 5 >/dev/null", EF_EMOFAP_BIN, b);
    assert_int_equal(ef_test_run(cmd, NULL, 0), 0);
    snprintf(pa, sizeof pa, "%s/seq/P002_fear/obs.csv", a);
    snprintf(pb, sizeof pb, "%s/seq/P002_fear/obs.csv", b);
    char *sa = slurp(pa), *sb = slurp(pb);
    assert_string_equal(sa, sb);
    free(sa);
    free(sb);
    prm.subjects = 0;
    assert_int_equal(ef_trainer_sim_corpus(a, &prm, NULL, NULL), EF_ERR_RANGE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_same_seed_same_corpus_other_seed_differs),
        cmocka_unit_test(test_apex_follows_prototypes),
        cmocka_unit_test(test_bad_usage_exits_2_and_writes_nothing),
        cmocka_unit_test(test_kernel_closed_forms),
        cmocka_unit_test(test_prototypes_are_the_documented_values),
        cmocka_unit_test(test_library_driver_matches_cli),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
