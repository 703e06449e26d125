/* Tests ef_tracker_detect's several starts per face (issue 22, session 11; tracker/detect.c,
 * docs/tracker.md "Several starts"): with dlib HOG the cascade's boxes are fitted too, every
 * box's fit is re-seeded from its own pose, and of one face's fits the lowest profile cost is
 * kept; ef_tracker_set_multistart(t, 0) is one start per box, as before. */
#include "tests/tracker_util.h"

#include <stdio.h>
#include <string.h>

/* g detected by t[0] (several starts) and t[1] (one start): each one's NME and jaw NME (points
 * 0-16) against the manual points added to nme[] and jaw[]; the first fit never costs more. */
static void detect_both(EfTracker *t[2], const EfImage *g, const EfShape *truth, double nme[2], double jaw[2])
{
    EfShape s[2];
    EfFitInfo fi[2];
    const double d = ef_shape_interocular_outer(truth);
    for (int j = 0; j < 2; j++) {
        assert_int_equal(ef_tracker_detect(t[j], g, &s[j], NULL, &fi[j]), 0);
        assert_int_equal(fi[j].status, EF_TRACK_DETECTED);
        nme[j] += ef_shape_nme(&s[j], truth);
        for (int i = 0; i <= 16; i++) jaw[j] += hypot(s[j].x[i] - truth->x[i], s[j].y[i] - truth->y[i]) / d / 17;
    }
    assert_true(fi[0].cost <= fi[1].cost + 1e-12);
}

/* The 16 held-out London faces (ids divisible by 5, which every shipped model holds out)
 * detected both ways: the fit kept from several starts never has a higher profile cost than the
 * single start's (it is the lowest of a set that holds that fit), and it is nearer the manual
 * points (mean NME 0.0252 against 0.0273 with dlib HOG, 0.0257 before session 12's brow pass; the
 * jaw 0.0370 against 0.0406). */
static void test_multistart_heldout_stills(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char **ids;
    int n = london_heldout(data, &ids);
    EfTracker *t[2] = {load_model(), load_model()}; /* several starts, one */
    ef_tracker_set_multistart(t[1], 0);
    double nme[2] = {0, 0}, jaw[2] = {0, 0};
    for (int k = 0; k < n; k++) {
        EfShape truth;
        EfImage *g = london_face(data, ids[k], &truth);
        detect_both(t, g, &truth, nme, jaw);
        ef_image_free(g);
    }
    ef_free_names(ids, n);
    assert_int_equal(n, 16);
    printf("held-out London, ef_tracker_detect (%s): several starts NME %.4f (jaw %.4f), one start %.4f (jaw %.4f)\n",
           ef_tracker_detector_name(t[0]), nme[0] / n, jaw[0] / n, nme[1] / n, jaw[1] / n);
    assert_true(nme[0] / n < 0.0265);
    assert_true(nme[0] / n < nme[1] / n - 0.001);
    assert_true(jaw[0] < jaw[1]);
    for (int j = 0; j < 2; j++) ef_tracker_free(t[j]);
}

/* London 124: the cascade's first box is not the face (its fit lands far from the manual
 * points); detection with several starts, which fits the cascade's boxes too, still finds the
 * face: a wrong box loses on the profile cost or the validator. */
static void test_multistart_wrong_box(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfTracker *t = load_model();
    EfShape truth, s;
    EfFitInfo fi;
    EfImage *g = london_face(data, "124_03", &truth);
    EfCvCascade *cc = ef_cv_cascade_load(EF_TRACKER_DEFAULT_CASCADE);
    assert_non_null(cc);
    EfRect r[4];
    int nr = 0;
    assert_int_equal(ef_cv_cascade_detect(cc, ef_image_u8(g), g->width, g->height, 0, r, 4, &nr), 0);
    assert_true(nr > 0);
    double box[4] = {r[0].x, r[0].y, r[0].w, r[0].h};
    ef_tracker_shape_from_box(t, box, &s);
    assert_int_equal(ef_tracker_fit(t, g, &s, -1, &fi), 0);
    double wrong = ef_shape_nme(&s, &truth);
    assert_int_equal(ef_tracker_detect(t, g, &s, NULL, &fi), 0);
    double found = ef_shape_nme(&s, &truth);
    printf("London 124: the fit from the cascade's first box NME %.3f, detected (%s, several starts) %.4f\n", wrong,
           ef_tracker_detector_name(t), found);
    ef_cv_cascade_free(cc);
    ef_image_free(g);
    ef_tracker_free(t);
    assert_true(wrong > 0.2);
    assert_true(found < 0.04);
}

EF_TEST_MAIN(test_multistart_heldout_stills, test_multistart_wrong_box)
