/* Tests for core/alloc.h's growing arrays: ef_grow_capacity's doubling (against the
 * hand-written rule it replaces, `cap ? cap * 2 : first` doubled until it holds the need) and
 * ef_grow_array's contents, capacity and failure. */
#include "tests/testutil.h"

#include <limits.h>

#include "core/alloc.h"

/* The rule the call sites wrote by hand, in 64 bits (no overflow in the reference). */
static long long ref_capacity(long long cap, long long need, long long first)
{
    if (need <= cap) return cap;
    long long nc = cap ? cap * 2 : first;
    while (nc < need) nc *= 2;
    return nc;
}

EF_TEST(test_grow_capacity_doubles_like_the_sites_did)
{
    /* one element at a time from empty: first, 2 first, 4 first, ... */
    const int firsts[] = {1, 4, 8, 16, 64, 256};
    for (size_t f = 0; f < sizeof firsts / sizeof firsts[0]; f++) {
        int cap = 0, grew = 0;
        for (int n = 0; n < 5000; n++) {
            int nc = ef_grow_capacity(cap, n + 1, firsts[f]);
            assert_true(nc == ref_capacity(cap, n + 1, firsts[f]));
            assert_true(nc >= n + 1);
            if (nc != cap) grew++;
            cap = nc;
        }
        assert_true(cap >= 5000 && cap < 2 * 5000 + firsts[f]);
        assert_true(grew < 16); /* doubling: a logarithmic number of reallocs */
    }
    /* a need far past the next doubling (reserve sites) */
    assert_int_equal(ef_grow_capacity(0, 1000, 256), 1024);
    assert_int_equal(ef_grow_capacity(256, 257, 256), 512);
    assert_int_equal(ef_grow_capacity(256, 3000, 256), 4096);
    assert_int_equal(ef_grow_capacity(300, 200, 256), 300); /* room already */
    assert_int_equal(ef_grow_capacity(0, 3, 4), 4);
    assert_int_equal(ef_grow_capacity(0, 1, 0), 1); /* first < 1 counts as 1 */
}

EF_TEST(test_grow_capacity_stops_at_int_max)
{
    /* where `cap * 2` in int would overflow (undefined), the capacity is INT_MAX */
    assert_int_equal(ef_grow_capacity(INT_MAX / 2 + 1, INT_MAX / 2 + 2, 64), INT_MAX);
    assert_int_equal(ef_grow_capacity(INT_MAX - 1, INT_MAX, 64), INT_MAX);
    assert_int_equal(ef_grow_capacity(1 << 29, (1 << 29) + 1, 64), 1 << 30);
    assert_int_equal(ef_grow_capacity(0, INT_MAX, 3), INT_MAX);
}

EF_TEST(test_grow_array_keeps_contents_and_capacity)
{
    int *v = NULL, cap = 0, n = 0;
    for (int i = 0; i < 1000; i++) {
        const int old = cap;
        int *nv = ef_grow_array(v, &cap, n + 1, sizeof *v, 8);
        assert_non_null(nv);
        v = nv;
        assert_true(cap == ref_capacity(old, n + 1, 8));
        v[n++] = 3 * i + 1;
    }
    assert_int_equal(cap, 1024);
    for (int i = 0; i < n; i++) assert_int_equal(v[i], 3 * i + 1);
    /* room already: the same array, the same capacity */
    int *same = ef_grow_array(v, &cap, 1000, sizeof *v, 8);
    assert_ptr_equal(same, v);
    assert_int_equal(cap, 1024);
    free(v);
}

EF_TEST(test_grow_array_failure_leaves_the_array)
{
    double *v = NULL;
    int cap = 0;
    v = ef_grow_array(v, &cap, 4, sizeof *v, 4);
    assert_non_null(v);
    for (int i = 0; i < 4; i++) v[i] = i + 0.5;
    ef_error_clear();
    /* elements so large that n * size overflows size_t: refused, nothing moved */
    void *q = ef_grow_array(v, &cap, 5, SIZE_MAX / 4, 4);
    assert_null(q);
    assert_int_equal(ef_error_code(), EF_ERR_NOMEM);
    assert_int_equal(cap, 4);
    for (int i = 0; i < 4; i++) assert_true(v[i] == i + 0.5);
    free(v);
}

EF_TEST_MAIN(test_grow_capacity_doubles_like_the_sites_did, test_grow_capacity_stops_at_int_max,
             test_grow_array_keeps_contents_and_capacity, test_grow_array_failure_leaves_the_array)
