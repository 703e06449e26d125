/* Tests that the default tracker model's shape space holds a turned head (issue 22; the
 * shape model learns turns from scripts/yaw_shapes.py's copies, docs/tracker.md "Head turns"),
 * and that its frontal shape model, which finishes nearly frontal fits (the frontal polish,
 * "Frontal polish"), does not. The turned shape is made here independently of the training
 * script: the model's own mean shape, lifted with the 3-D mean face's depths (fapgen/face3d.c)
 * and turned, its yaw checked by fapgen's pose fit. */
#include "tests/testutil.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/tem.h"
#include "fapgen/fapgen.h"
#include "tracker/asm_internal.h"
#include "tracker/shapemodel_internal.h"

#define MODEL EF_SOURCE_DIR "/sample_data/models/tracker.efasm"

/* The model's mean shape turned by deg about its vertical axis into out (x y layout). */
static void turned_mean(const EfTracker *t, double deg, double *out)
{
    static const int mirror[EF_SHAPE_N] = {16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0,
                                           26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 27, 28, 29, 30,
                                           35, 34, 33, 32, 31, 45, 44, 43, 42, 47, 46, 39, 38, 37, 36,
                                           41, 40, 54, 53, 52, 51, 50, 49, 48, 59, 58, 57, 56, 55,
                                           64, 63, 62, 61, 60, 67, 66, 65};
    const double(*X)[3] = ef_fapgen_face3d();
    double fx[EF_ASM_D], z[EF_SHAPE_N], zm = 0, cx = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        fx[2 * i] = X[i][0], fx[2 * i + 1] = X[i][1];
        z[i] = 0.5 * (X[i][2] + X[mirror[i]][2]); /* the table's jaw rows are not symmetric */
        zm += z[i] / EF_SHAPE_N;
        cx += t->mean[2 * i] / EF_SHAPE_N;
    }
    EfSim m;
    assert_int_equal(ef_sim_fit(fx, t->mean, NULL, EF_SHAPE_N, &m), 0);
    double s = ef_sim_scale(&m), th = deg * 0.017453292519943295;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        out[2 * i] = cx + (t->mean[2 * i] - cx) * cos(th) + s * (z[i] - zm) * sin(th);
        out[2 * i + 1] = t->mean[2 * i + 1];
    }
}

/* xy aligned onto a shape model's mean and projected on its modes: the residual the modes leave
 * (RMS per point over the eye distance) and the implausibility sum b_k^2 / lambda_k / t. */
static void project_on(const double *mean, const double *phi, const double *lambda, int tm, double ref,
                       const double *xy, double *resid, double *d2)
{
    double a[EF_ASM_D], r[EF_ASM_D];
    EfSim m;
    assert_int_equal(ef_sim_fit(xy, mean, NULL, EF_SHAPE_N, &m), 0);
    ef_sim_apply(&m, xy, EF_SHAPE_N, a);
    for (int k = 0; k < EF_ASM_D; k++) r[k] = a[k] - mean[k];
    double ss = 0;
    *d2 = 0;
    for (int j = 0; j < tm; j++) {
        double b = 0;
        for (int k = 0; k < EF_ASM_D; k++) b += phi[k * tm + j] * r[k];
        for (int k = 0; k < EF_ASM_D; k++) r[k] -= phi[k * tm + j] * b;
        *d2 += b * b / lambda[j] / tm;
    }
    for (int k = 0; k < EF_ASM_D; k++) ss += r[k] * r[k];
    *resid = sqrt(ss / EF_SHAPE_N) / ref;
}

static void project(const EfTracker *t, const double *xy, double *resid, double *d2)
{
    project_on(t->mean, t->phi, t->lambda, t->t, t->ref_size, xy, resid, d2);
}

static void project_front(const EfTracker *t, const double *xy, double *resid, double *d2)
{
    project_on(t->front_mean, t->front_phi, t->front_lambda, t->front_t, t->ref_size, xy, resid, d2);
}

static void test_default_model_holds_a_turned_head(void **state)
{
    (void)state;
    EfTracker *t = ef_tracker_load(MODEL);
    assert_non_null(t);
    double xy[EF_ASM_D], resid, d2;
    turned_mean(t, 0, xy);
    project(t, xy, &resid, &d2);
    assert_true(resid < 1e-6 && d2 < 1e-6); /* the mean itself */
    for (int deg = 10; deg <= 25; deg += 5) {
        turned_mean(t, deg, xy);
        EfShape s;
        ef_asm_xy_to_shape(xy, &s);
        EfFapgenPose pose; /* the turn is a turn: fapgen's pose fit (its own depth table) agrees */
        double ang[3];
        assert_int_equal(ef_fapgen_pose_fit(&s, &pose), 0);
        ef_fapgen_pose_angles(pose.R, NULL, ang);
        double yaw = fabs(ang[1]) * 57.29577951308232;
        project(t, xy, &resid, &d2);
        printf("turn %d deg: pose %.1f deg, residual %.4f, d2 %.3f\n", deg, yaw, resid, d2);
        assert_true(fabs(yaw - deg) < 3);
        /* session 6's frontal model left 0.0098 already at 10 deg (d2 0.68); this one 0.0005-0.0024 */
        assert_true(resid < 0.005);
        assert_true(d2 < t->d2_fail);
    }
    ef_tracker_free(t);
}

/* The yaw proxy (ef_asm_yaw_proxy) of the turned mean: 0 unturned, growing with the turn, its sign
 * the turn's; the frontal polish's threshold lies below the proxy of a 13 degree turn (where the
 * frontal model stops following, docs/tracker.md); the frontal shape model leaves far more of a
 * 15-25 degree turn than the turn-aware one. */
static void test_frontal_model_and_yaw_proxy(void **state)
{
    (void)state;
    EfTracker *t = ef_tracker_load(MODEL);
    assert_non_null(t);
    assert_true(ef_tracker_has_polish(t));
    assert_true(t->front_t >= 10 && t->front_t <= EF_ASM_FRONT_MAXT);
    double xy[EF_ASM_D], last = 0, ro, rf, d2;
    turned_mean(t, 0, xy);
    assert_true(fabs(ef_asm_yaw_proxy(xy)) < 0.005);
    for (int deg = 5; deg <= 25; deg += 5) {
        turned_mean(t, deg, xy);
        double p = ef_asm_yaw_proxy(xy);
        project(t, xy, &ro, &d2);
        project_front(t, xy, &rf, &d2);
        printf("turn %d deg: yaw proxy %.4f, residual turn-aware %.4f, frontal %.4f\n", deg, p, ro, rf);
        assert_true(fabs(p) > fabs(last) + 0.02);
        if (deg == 10) assert_true(fabs(p) < t->front_yaw + 0.03 && fabs(p) > t->front_yaw - 0.03);
        if (deg == 15) assert_true(fabs(p) > t->front_yaw);
        if (deg >= 15) assert_true(rf > 2 * ro && rf > 0.005);
        turned_mean(t, -deg, xy);
        assert_true(fabs(ef_asm_yaw_proxy(xy) + p) < 0.01);
        last = p;
    }
    ef_tracker_free(t);
}

/* The 16 held-out London stills (ids divisible by 5, manual points), detected, global fit only:
 * a polished fit lies 2-100x nearer the frontal model's span, and the polish brings the fits
 * nearer the manual points (global NME 0.0340 -> 0.0330; docs/tracker.md "Frontal polish"). */
static void test_frontal_polish_on_held_out_stills(void **state)
{
    const char *data = ef_test_shared_data();
    (void)state;
    if (!data) skip();
    EfTracker *t = ef_tracker_load(MODEL);
    assert_non_null(t);
    ef_tracker_set_refine(t, 0);
    ef_tracker_set_brow_pass(t, 0); /* its brows come from a second fit: the shape is no longer one fit's */
    double nme[2] = {0, 0};
    int n = 0, polished = 0;
    for (int id = 5; id <= 200; id += 5) {
        char img[1024], tem[1024];
        snprintf(img, sizeof img, "%s/faces/frl-london/neutral/%03d_03.jpg", data, id);
        snprintf(tem, sizeof tem, "%s/faces/frl-london/neutral/%03d_03.tem", data, id);
        if (!ef_is_file(tem)) continue;
        EfShape truth, s[2];
        assert_int_equal(ef_tem_read_ibug68(tem, &truth), 0);
        EfImage *g = ef_image_read(img, 1);
        assert_non_null(g);
        double box[4];
        for (int on = 0; on < 2; on++) {
            ef_tracker_set_polish(t, on);
            assert_int_equal(ef_tracker_detect(t, g, &s[on], box, NULL), 0);
            nme[on] += ef_shape_nme(&s[on], &truth);
        }
        double xy[EF_ASM_D], r[2], d2;
        for (int on = 0; on < 2; on++) {
            ef_asm_shape_to_xy(&s[on], xy);
            project_front(t, xy, &r[on], &d2);
        }
        printf("%03d_03: yaw proxy %.3f, the frontal model's residual: polish off %.5f, on %.5f\n", id,
               ef_asm_yaw_proxy(xy), r[0], r[1]);
        if (fabs(ef_asm_yaw_proxy(xy)) < t->front_yaw) {
            assert_true(r[1] < 0.5 * r[0]);
            polished++;
        }
        ef_image_free(g);
        n++;
    }
    printf("%d held-out stills (%d polished), global fit NME: turn-aware model %.4f, with the polish %.4f\n", n,
           polished, nme[0] / n, nme[1] / n);
    assert_true(n >= 15 && polished >= n - 1);
    assert_true(nme[1] < 0.99 * nme[0]); /* 0.0330 vs 0.0340 */
    ef_tracker_free(t);
}

/* The model file's frontal section: a bad header or a collapsed frontal mean is a path:line
 * format error; without the section a model has no polish. */
static void test_frontal_section_errors(void **state)
{
    (void)state;
    size_t len;
    char *txt = ef_read_file(MODEL, 1 << 26, &len);
    assert_non_null(txt);
    char *fr = strstr(txt, "\nfrontal 24 "), *end = strstr(txt, "\nend\n");
    assert_non_null(fr);
    assert_non_null(end);
    fr[9] = '9'; /* "frontal 94": more modes than EF_ASM_FRONT_MAXT */
    assert_null(ef_tracker_parse(txt, strlen(txt), "bad.efasm"));
    assert_non_null(strstr(ef_error_message(), "bad.efasm:"));
    assert_non_null(strstr(ef_error_message(), "frontal T YAW LEVELS"));
    fr[9] = '2';
    char *rv = strstr(fr + 1, "\n") + 1, *m0 = strstr(rv, "\n") + 1; /* the first frontal mean row */
    char *save = ef_strdup(txt);
    assert_non_null(save);
    for (int i = 0; i < 68; i++) { /* every mean row "0 0": a collapsed frontal mean */
        char *nl = strstr(m0, "\n");
        memset(m0, ' ', (size_t)(nl - m0));
        m0[0] = '0', m0[2] = '0';
        m0 = nl + 1;
    }
    assert_null(ef_tracker_parse(txt, strlen(txt), "flat.efasm"));
    assert_non_null(strstr(ef_error_message(), "flat.efasm:"));
    assert_non_null(strstr(ef_error_message(), "mean shape's size"));
    memmove(save + (fr - txt), save + (end - txt), strlen(save + (end - txt)) + 1); /* without the section */
    EfTracker *t = ef_tracker_parse(save, strlen(save), "old.efasm");
    assert_non_null(t);
    assert_false(ef_tracker_has_polish(t));
    ef_tracker_free(t);
    free(save);
    free(txt);
}

EF_TEST_MAIN(test_default_model_holds_a_turned_head, test_frontal_model_and_yaw_proxy,
             test_frontal_polish_on_held_out_stills, test_frontal_section_errors)
