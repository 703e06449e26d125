/* Tests the gradient profiles' contrast floor (issue 22, session 10): each profile is divided by
 * (its mean |g| + eps), eps stored in the model file's profile_eps line (files without it read
 * with 2, the floor until then; docs/tracker.md "Model file"). */
#include "tests/testutil.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "tracker/asm_internal.h"
#include "tracker/profile_internal.h"

#define MODEL EF_SOURCE_DIR "/sample_data/models/tracker.efasm"

/* ef_profile_normalise against the formula computed here. */
static void test_normalise(void **state)
{
    (void)state;
    const double g[5] = {3, -1, 0, 2, -6};
    double out[5];
    for (int k = 0; k < 2; k++) {
        double eps = k ? 0.5 : 2.0, d = (3 + 1 + 0 + 2 + 6) / 5.0 + eps;
        ef_profile_normalise(g, 5, eps, out);
        for (int j = 0; j < 5; j++) assert_true(fabs(out[j] - g[j] / d) < 1e-15);
    }
}

/* The model text without its profile_eps line (if any), and a copy with `line` put before "mean". */
static char *with_line(const char *txt, const char *line)
{
    char *s = ef_strdup(txt);
    assert_non_null(s);
    char *p = strstr(s, "\nprofile_eps ");
    if (p) {
        char *nl = strchr(p + 1, '\n');
        memmove(p, nl, strlen(nl) + 1);
    }
    if (!line) return s;
    char *m = strstr(s, "\nmean\n");
    assert_non_null(m);
    size_t n = strlen(s) + strlen(line) + 2;
    char *o = ef_malloc(n);
    assert_non_null(o);
    snprintf(o, n, "%.*s\n%s%s", (int)(m - s), s, line, m);
    free(s);
    return o;
}

static void test_profile_eps_line(void **state)
{
    (void)state;
    size_t len;
    char *txt = ef_read_file(MODEL, 1 << 26, &len);
    assert_non_null(txt);
    char *old = with_line(txt, NULL); /* a file from before the line: the old floor */
    EfTracker *t = ef_tracker_parse(old, strlen(old), "old.efasm");
    assert_non_null(t);
    assert_true(t->profile_eps == EF_ASM_PROFILE_EPS_V1);
    ef_tracker_free(t);
    char *set = with_line(txt, "profile_eps 0.75");
    t = ef_tracker_parse(set, strlen(set), "set.efasm");
    assert_non_null(t);
    assert_true(t->profile_eps == 0.75);
    char path[4096];
    const char *dir = ef_test_tmpfile("contrast", "m.efasm", path, sizeof path);
    assert_int_equal(ef_tracker_save(t, path), 0); /* saved and read back */
    ef_tracker_free(t);
    t = ef_tracker_load(path);
    assert_non_null(t);
    assert_true(t->profile_eps == 0.75);
    ef_tracker_free(t);
    char *back = ef_read_file(path, 1 << 26, &len);
    assert_non_null(back);
    assert_non_null(strstr(back, "\nprofile_eps 0.75\n"));
    free(back);
    remove(path);
    rmdir(dir);
    static const char *const bad[] = {"profile_eps 0", "profile_eps -1", "profile_eps x", "profile_eps 1 2",
                                      "profile_eps 300", "profile_eps nan"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char *b = with_line(txt, bad[k]);
        assert_null(ef_tracker_parse(b, strlen(b), "bad.efasm"));
        assert_non_null(strstr(ef_error_message(), "bad.efasm:"));
        assert_non_null(strstr(ef_error_message(), "profile_eps"));
        ef_error_clear();
        free(b);
    }
    free(set);
    free(old);
    free(txt);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_normalise),
        cmocka_unit_test(test_profile_eps_line),
    };
    return EF_TEST_RUN(tests, NULL, NULL);
}
