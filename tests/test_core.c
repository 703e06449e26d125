/* Tests for core/: errors, text parsing, file helpers, the 68-point scheme, .pts. */
#include "tests/testutil.h"

#include <math.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/textio.h"

static void test_error_message_and_exit_codes(void **state)
{
    (void)state;
    assert_int_equal(ef_error_set(EF_ERR_FORMAT, "%s:%d: expected %d points", "a.pts", 3, 68), EF_ERR_FORMAT);
    assert_string_equal(ef_error_message(), "a.pts:3: expected 68 points");
    ef_error_prefix("import");
    assert_string_equal(ef_error_message(), "import: a.pts:3: expected 68 points");
    assert_int_equal(ef_error_exit_code(EF_ERR_FORMAT), 2);
    assert_int_equal(ef_error_exit_code(EF_ERR_USAGE), 2);
    assert_int_equal(ef_error_exit_code(EF_ERR_NOMEM), 1);
    assert_int_equal(ef_error_exit_code(EF_ERR_INTERNAL), 1);
    assert_int_equal(ef_error_exit_code(0), 0);
}

static void test_parse_numbers_strict(void **state)
{
    (void)state;
    double d;
    long l;
    assert_true(ef_parse_double(" 1.5e2 ", &d));
    assert_true(d == 150.0);
    assert_false(ef_parse_double("nan", &d));
    assert_false(ef_parse_double("inf", &d));
    assert_false(ef_parse_double("1e999", &d));
    assert_false(ef_parse_double("1.0x", &d));
    assert_false(ef_parse_double("", &d));
    assert_false(ef_parse_double("0x10", &d));
    assert_true(ef_parse_int("-42", &l));
    assert_int_equal(l, -42);
    assert_false(ef_parse_int("4.2", &l));
    assert_false(ef_parse_int("99999999999999999999999", &l));
}

static void test_mirror_table_is_an_involution_that_swaps_sides(void **state)
{
    (void)state;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        int j = ef_shape_mirror(i);
        assert_true(j >= 0 && j < EF_SHAPE_N);
        assert_int_equal(ef_shape_mirror(j), i);
    }
    assert_int_equal(ef_shape_mirror(EF_PT_REYE_OUTER), EF_PT_LEYE_OUTER);
    assert_int_equal(ef_shape_mirror(EF_PT_MOUTH_RCORNER), EF_PT_MOUTH_LCORNER);
    assert_int_equal(ef_shape_mirror(EF_PT_CHIN), EF_PT_CHIN);
    assert_int_equal(ef_shape_mirror(EF_PT_NOSE_BOTTOM), EF_PT_NOSE_BOTTOM);
}

static void test_pts_round_trip_and_errors(void **state)
{
    (void)state;
    const char *dir = ef_test_tmpdir("pts");
    char path[600];
    EfShape s, r;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s.x[i] = 100.125 + i;
        s.y[i] = 200.5 - 0.25 * i;
    }
    snprintf(path, sizeof path, "%s/a.pts", dir);
    assert_int_equal(ef_pts_write(path, &s), 0);
    assert_int_equal(ef_pts_read(path, &r), 0);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        assert_true(fabs(r.x[i] - s.x[i]) < 1e-9);
        assert_true(fabs(r.y[i] - s.y[i]) < 1e-9);
    }
    double *xy;
    int n;
    const char *bad[] = {
        "",                                             /* empty */
        "version: 2\nn_points: 1\n{\n1 2\n}\n",         /* wrong header */
        "version: 1\nn_points: 2\n{\n1 2\n}\n",         /* too few */
        "version: 1\nn_points: 1\n{\n1 2\n3 4\n}\n",    /* too many */
        "version: 1\nn_points: 1\n{\nnan 2\n}\n",       /* NaN */
        "version: 1\nn_points: 1\n{\n1 inf\n}\n",       /* inf */
        "version: 1\nn_points: 1\n{\n1e300 2\n}\n",     /* huge */
        "version: 1\nn_points: 1\n{\n1 2\n",            /* truncated */
        "version: 1\nn_points: -5\n{\n}\n",             /* negative count */
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        int rc = ef_pts_parse(bad[k], strlen(bad[k]), "bad.pts", &xy, &n);
        assert_int_equal(rc, EF_ERR_FORMAT);
        assert_non_null(strstr(ef_error_message(), "bad.pts:"));
    }
    const char garbage[] = "version: 1\n\0\x01\x02";
    assert_int_equal(ef_pts_parse(garbage, sizeof garbage - 1, "bin.pts", &xy, &n), EF_ERR_FORMAT);
    ef_remove_tree(dir);
}

static void test_pts_reads_ibug_fixtures(void **state)
{
    (void)state;
    const char *data = ef_test_shared_data();
    if (!data) skip();
    char path[600];
    EfShape s;
    snprintf(path, sizeof path, "%s/landmarks/ibug-pts/einstein.pts", data);
    assert_int_equal(ef_pts_read(path, &s), 0);
    /* the chin is below the nose tip, the subject's left eye on the image right */
    assert_true(s.y[EF_PT_CHIN] > s.y[EF_PT_NOSE_TIP]);
    assert_true(s.x[EF_PT_LEYE_OUTER] > s.x[EF_PT_REYE_OUTER]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_message_and_exit_codes),
        cmocka_unit_test(test_parse_numbers_strict),
        cmocka_unit_test(test_mirror_table_is_an_involution_that_swaps_sides),
        cmocka_unit_test(test_pts_round_trip_and_errors),
        cmocka_unit_test(test_pts_reads_ibug_fixtures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
