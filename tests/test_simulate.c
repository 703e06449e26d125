/* Tests for `emofap simulate`: deterministic by seed, documented prototypes, clean errors. */
#include "tests/testutil.h"

#include "core/corpus.h"
#include "core/fsutil.h"
#include "core/obs.h"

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
    assert_true(last[2 + 3] > 60 && last[2 + 4] > 60 && last[2 + 5] > 60);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_same_seed_same_corpus_other_seed_differs),
        cmocka_unit_test(test_apex_follows_prototypes),
        cmocka_unit_test(test_bad_usage_exits_2_and_writes_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
