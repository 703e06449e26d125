/* Tests ef_tracker_detect's brow pass (issue 22, session 12; tracker/detect.c brow_pass,
 * docs/tracker.md "Brow pass"): the picked face's brows come from a second fit whose along-brow
 * search moves the outer brow ends only; every other point is the picked fit's. */
#include "tests/tracker_util.h"

#include <stdio.h>
#include <string.h>

/* Mean distance of points lo..hi of a to ref's, over ref's outer eye-corner distance. */
static double region_nme(const EfShape *a, const EfShape *ref, int lo, int hi)
{
    double s = 0;
    for (int i = lo; i <= hi; i++) s += hypot(a->x[i] - ref->x[i], a->y[i] - ref->y[i]);
    return s / (hi - lo + 1) / ef_shape_interocular_outer(ref);
}

/* The 16 held-out London faces (ids divisible by 5) detected with the pass and without: the
 * points outside the brows are the same to the bit, the brows nearer the manual points (fold 0:
 * 0.0383 against 0.0418 with dlib HOG), and the inner brow ends further apart (the pass keeps
 * them off the glabella; the manual points' gap is the widest). */
static void test_brow_pass_heldout_stills(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char **ids;
    int n = london_heldout(data, &ids);
    EfTracker *t[2] = {load_model(), load_model()}; /* with the pass, without */
    ef_tracker_set_brow_pass(t[1], 0);
    double brows[2] = {0, 0}, gap[3] = {0, 0, 0};
    for (int k = 0; k < n; k++) {
        EfShape truth, s[2];
        EfImage *g = london_face(data, ids[k], &truth);
        for (int j = 0; j < 2; j++) {
            EfFitInfo fi;
            assert_int_equal(ef_tracker_detect(t[j], g, &s[j], NULL, &fi), 0);
            brows[j] += region_nme(&s[j], &truth, 17, 26);
            gap[j] += hypot(s[j].x[22] - s[j].x[21], s[j].y[22] - s[j].y[21]) / ef_shape_interocular_outer(&s[j]);
        }
        gap[2] += hypot(truth.x[22] - truth.x[21], truth.y[22] - truth.y[21]) / ef_shape_interocular_outer(&truth);
        for (int i = 0; i < EF_SHAPE_N; i++)
            if (i < 17 || i > 26) {
                assert_true(s[0].x[i] == s[1].x[i]);
                assert_true(s[0].y[i] == s[1].y[i]);
            }
        ef_image_free(g);
    }
    ef_free_names(ids, n);
    assert_int_equal(n, 16);
    printf("held-out London brows (%s): brow pass %.4f (inner gap %.3f), without %.4f (%.3f), manual gap %.3f\n",
           ef_tracker_detector_name(t[0]), brows[0] / n, gap[0] / n, brows[1] / n, gap[1] / n, gap[2] / n);
    assert_true(brows[0] / n < brows[1] / n - 0.002);
    assert_true(gap[0] > gap[1] && gap[0] < gap[2]);
    for (int j = 0; j < 2; j++) ef_tracker_free(t[j]);
}

/* Tracking never runs the pass: a track's first frame (a detection with one start) is the same
 * with the pass switched off. */
static void test_brow_pass_not_in_tracking(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape truth, s[2];
    EfImage *g = london_face(data, "010_03", &truth);
    EfTracker *t[2] = {load_model(), load_model()};
    ef_tracker_set_brow_pass(t[1], 0);
    for (int j = 0; j < 2; j++) {
        EfTrackState st;
        EfFitInfo fi;
        memset(&st, 0, sizeof st);
        assert_int_equal(ef_tracker_track(t[j], g, &st, &s[j], &fi), 0);
    }
    assert_memory_equal(&s[0], &s[1], sizeof s[0]);
    ef_image_free(g);
    for (int j = 0; j < 2; j++) ef_tracker_free(t[j]);
}

EF_TEST_MAIN(test_brow_pass_heldout_stills, test_brow_pass_not_in_tracking)
