/* Tests for fapgen/: FAPU, head-motion removal, the FAPs and their signs, filters, occluded
 * points and landmark gaps. The FAP -> landmark map and its file are in test_fapgen_fapmap.c,
 * the corpus driver, the commands and the real-data checks in test_fapgen_corpus.c. */
#include "tests/fapgen_util.h"

EF_TEST(test_fapu_matches_face_geometry)
{
    EfShape f, g;
    EfFapu u;
    ef_test_make_face(&f);
    assert_int_equal(ef_fapgen_fapu(&f, &u), 0);
    assert_true(fabs(u.unit[EF_FAPU_ES] - FACE_ES) < 1e-12);
    assert_true(fabs(u.unit[EF_FAPU_IRISD] - FACE_IRISD) < 1e-12);
    assert_true(fabs(u.unit[EF_FAPU_ENS] - FACE_ENS) < 1e-12);
    assert_true(fabs(u.unit[EF_FAPU_MNS] - FACE_MNS) < 1e-12);
    assert_true(fabs(u.unit[EF_FAPU_MW] - FACE_MW) < 1e-12);
    /* rotated and scaled by 2.5: every FAPU scales by 2.5, the axis turns with the face */
    transform(&f, 0.4, 2.5, 0, 310, 205, &g);
    assert_int_equal(ef_fapgen_fapu(&g, &u), 0);
    assert_true(fabs(u.unit[EF_FAPU_ES] - 2.5 * FACE_ES) < 1e-11);
    assert_true(fabs(u.unit[EF_FAPU_IRISD] - 2.5 * FACE_IRISD) < 1e-11);
    assert_true(fabs(u.unit[EF_FAPU_ENS] - 2.5 * FACE_ENS) < 1e-11);
    assert_true(fabs(u.unit[EF_FAPU_MNS] - 2.5 * FACE_MNS) < 1e-11);
    assert_true(fabs(u.unit[EF_FAPU_MW] - 2.5 * FACE_MW) < 1e-11);
    assert_true(fabs(u.ux - cos(0.4)) < 1e-12 && fabs(u.uy - sin(0.4)) < 1e-12);
    assert_true(fabs(u.ox - 310 - 2.5 * (-20) * -sin(0.4)) < 1e-9);
    /* closed eyes in the neutral frame: refused */
    for (int i = 36; i < 48; i++) f.y[i] = -20;
    assert_int_equal(ef_fapgen_fapu(&f, &u), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "IRISD0"));
}

static void check_exact(EfFapgenAlign mode, double shear)
{
    EfShape f, n, e, fr;
    Expect ex[32];
    int nex;
    ef_test_make_face(&f);
    make_expression(&e, ex, &nex);
    transform(&f, 0.12, 2.0, 0, 300, 200, &n);            /* neutral frame, tilted */
    transform(&e, -0.3, 1.7, shear, -40, 515, &fr);        /* expressive frame, another pose */
    /* the expression moves no stable point: the fit is exact */
    EfShape ft;
    transform(&f, -0.3, 1.7, shear, -40, 515, &ft);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&n, &u), 0);
    double v[EF_FAP_COUNT];
    unsigned char mask[EF_FAP_COUNT];
    assert_int_equal(ef_fapgen_frame(&n, &u, &fr, mode, v, mask), 0);
    const EfFapDef *defs;
    int nd = ef_fapgen_fap_defs(&defs);
    assert_int_equal(nd, 36);
    int nmask = 0;
    for (int id = 1; id <= EF_FAP_COUNT; id++) {
        nmask += mask[id - 1];
        assert_int_equal(mask[id - 1], ef_fapgen_fap_def(id) != NULL);
        double want = expected_of(ex, nex, id);
        if (fabs(v[id - 1] - want) > 1e-6) {
            fprintf(stderr, "FAP %d: got %.9f want %.9f\n", id, v[id - 1], want);
            fail();
        }
    }
    assert_int_equal(nmask, 36);
    /* head motion alone gives all-zero FAPs */
    assert_int_equal(ef_fapgen_frame(&n, &u, &ft, mode, v, NULL), 0);
    for (int id = 1; id <= EF_FAP_COUNT; id++) assert_true(fabs(v[id - 1]) < 1e-6);
}

EF_TEST(test_faps_exact_under_similarity_head_motion)
{
    check_exact(EF_FAPGEN_ALIGN_SIMILARITY, 0.0);
    check_exact(EF_FAPGEN_ALIGN_AFFINE, 0.0);
}

/* ------------------------------------------------------------------ 3-D head pose */

static void rot_xyz(double a, double b, double c, double R[3][3])
{
    const double Rx[3][3] = {{1, 0, 0}, {0, cos(a), -sin(a)}, {0, sin(a), cos(a)}};
    const double Ry[3][3] = {{cos(b), 0, sin(b)}, {0, 1, 0}, {-sin(b), 0, cos(b)}};
    const double Rz[3][3] = {{cos(c), -sin(c), 0}, {sin(c), cos(c), 0}, {0, 0, 1}};
    double T[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            T[i][j] = 0;
            for (int k = 0; k < 3; k++) T[i][j] += Ry[i][k] * Rz[k][j];
        }
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            R[i][j] = 0;
            for (int k = 0; k < 3; k++) R[i][j] += Rx[i][k] * T[k][j];
        }
}

/* The mean face plus an expression in the head's x-y plane (no stable point moves), seen
 * under rotation Rx(a) Ry(b) Rz(c), scale s and translation (tx, ty), orthographically. */
static void project_face(int expressive, double a, double b, double c, double s, double tx, double ty, EfShape *out)
{
    const double(*X)[3] = ef_fapgen_face3d();
    double R[3][3];
    rot_xyz(a, b, c, R);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double p[3] = {X[i][0], X[i][1], X[i][2]};
        if (expressive) {
            if (i == 43 || i == 44) p[1] += 0.3;          /* left upper eyelid down */
            if (i == 37 || i == 38) p[1] += 0.1;          /* right upper eyelid down a little */
            if (i == 54) p[0] += 0.4, p[1] -= 0.3;        /* left lip corner out and up */
            if (i == 48) p[0] -= 0.4, p[1] -= 0.3;
            if (i == 8) p[1] += 0.8;                      /* jaw open */
            if (i >= 17 && i <= 26) p[1] -= 0.35;         /* brows up */
        }
        out->x[i] = s * (R[0][0] * p[0] + R[0][1] * p[1] + R[0][2] * p[2]) + tx;
        out->y[i] = s * (R[1][0] * p[0] + R[1][1] * p[1] + R[1][2] * p[2]) + ty;
    }
}

EF_TEST(test_pose_closed_form)
{
    const double angles[][3] = {{0, 0, 0}, {0.2, 0, 0}, {0, -0.35, 0}, {0, 0, 0.3}, {0.15, 0.4, -0.2}, {-0.3, -0.5, 0.1}};
    for (size_t k = 0; k < sizeof angles / sizeof angles[0]; k++) {
        EfShape sh;
        const double a = angles[k][0], b = angles[k][1], c = angles[k][2];
        project_face(0, a, b, c, 23.5, 310, 205, &sh);
        EfFapgenPose p;
        assert_int_equal(ef_fapgen_pose_fit(&sh, &p), 0);
        double R[3][3], ang[3];
        rot_xyz(a, b, c, R);
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) assert_true(fabs(p.R[i][j] - R[i][j]) < 1e-9);
        assert_true(fabs(p.s - 23.5) < 1e-9);
        assert_true(p.rms < 1e-9);
        ef_fapgen_pose_angles(p.R, NULL, ang);
        assert_true(fabs(ang[0] - a) < 1e-9);  /* pitch */
        assert_true(fabs(ang[1] + b) < 1e-9);  /* yaw = -b */
        assert_true(fabs(ang[2] + c) < 1e-9);  /* roll = -c */
        /* the frontalised neutral is the frontal projection, and a relative pose is R R0^T */
        EfShape fr, want;
        assert_int_equal(ef_fapgen_frontalise(&sh, &fr, NULL), 0);
        project_face(0, 0, 0, 0, 23.5, p.tx, p.ty, &want);
        for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fabs(fr.x[i] - want.x[i]) < 1e-7 && fabs(fr.y[i] - want.y[i]) < 1e-7);
        double R0[3][3];
        rot_xyz(0.05, 0, 0, R0);
        ef_fapgen_pose_angles(R0, R0, ang);
        for (int i = 0; i < 3; i++) assert_true(fabs(ang[i]) < 1e-12);
    }
    /* MPEG-4 directions: the nose tip (30) moves down for + pitch, to image right for + yaw */
    EfShape f0, f1;
    project_face(0, 0, 0, 0, 20, 0, 0, &f0);
    project_face(0, 0.2, 0, 0, 20, 0, 0, &f1);
    assert_true(f1.y[30] > f0.y[30]);
    EfFapgenPose p;
    double ang[3];
    project_face(0, 0, -0.3, 0, 20, 0, 0, &f1); /* b < 0: yaw > 0 */
    assert_true(f1.x[30] > f0.x[30]);
    assert_int_equal(ef_fapgen_pose_fit(&f1, &p), 0);
    ef_fapgen_pose_angles(p.R, NULL, ang);
    assert_true(ang[1] > 0.29);
    /* too far turned, or degenerate */
    project_face(0, 0, 1.45, 0, 20, 0, 0, &f1);
    assert_int_equal(ef_fapgen_frontalise(&f1, &f1, NULL), EF_ERR_RANGE);
    EfShape z;
    memset(&z, 0, sizeof z);
    assert_int_equal(ef_fapgen_pose_fit(&z, &p), EF_ERR_NUMERIC);
}

/* FAPs under pose3d of a turned expressive frame against a turned neutral (different poses)
 * equal the FAPs of the frontal projections (an independent 2-D computation), and a 2-D
 * similarity move of the frame changes nothing. */
EF_TEST(test_pose3d_faps_exact_under_3d_head_motion)
{
    EfShape n3, e3, nf2, ef2, moved;
    project_face(0, 0.1, 0.3, -0.05, 21, 300, 200, &n3);
    project_face(1, -0.2, -0.45, 0.15, 17, 140, 260, &e3);
    project_face(0, 0, 0, 0, 21, 0, 0, &nf2);
    project_face(1, 0, 0, 0, 21, 0, 0, &ef2);
    EfFapu u2;
    double want[EF_FAP_COUNT], got[EF_FAP_COUNT], got2[EF_FAP_COUNT];
    assert_int_equal(ef_fapgen_fapu(&nf2, &u2), 0);
    assert_int_equal(ef_fapgen_frame(&nf2, &u2, &ef2, EF_FAPGEN_ALIGN_SIMILARITY, want, NULL), 0);
    EfShape seq[2] = {n3, e3};
    double v[2 * EF_FAP_COUNT];
    assert_int_equal(ef_fapgen_sequence_ex(seq, 2, 0, 0, EF_FAPGEN_ALIGN_POSE3D, EF_FAPGEN_FILTER_NONE, v), 0);
    memcpy(got, v + EF_FAP_COUNT, sizeof got);
    int nonzero = 0;
    for (int id = 1; id <= EF_FAP_COUNT; id++) {
        if (id >= 48 && id <= 50) continue;
        if (fabs(got[id - 1] - want[id - 1]) > 1e-6) {
            fprintf(stderr, "FAP %d: pose3d %.9f, frontal %.9f\n", id, got[id - 1], want[id - 1]);
            fail();
        }
        nonzero += fabs(want[id - 1]) > 1;
        assert_true(fabs(v[id - 1]) < 1e-6); /* the neutral frame itself */
    }
    assert_true(nonzero >= 8);
    /* head rotation relative to the neutral: R_e R_n^T */
    double Rn[3][3], Re[3][3], ang[3];
    rot_xyz(0.1, 0.3, -0.05, Rn);
    rot_xyz(-0.2, -0.45, 0.15, Re);
    ef_fapgen_pose_angles(Re, Rn, ang);
    for (int c = 0; c < 3; c++) assert_true(fabs(got[47 + c] - ang[c] / EF_FAPGEN_AU) < 1e-3);
    /* the 2-D similarity move of the image */
    for (int i = 0; i < EF_SHAPE_N; i++) {
        const double c = cos(0.4), s = sin(0.4);
        moved.x[i] = 1.3 * (c * e3.x[i] - s * e3.y[i]) + 55;
        moved.y[i] = 1.3 * (s * e3.x[i] + c * e3.y[i]) - 20;
    }
    seq[1] = moved;
    assert_int_equal(ef_fapgen_sequence_ex(seq, 2, 0, 0, EF_FAPGEN_ALIGN_POSE3D, EF_FAPGEN_FILTER_NONE, v), 0);
    memcpy(got2, v + EF_FAP_COUNT, sizeof got2);
    for (int id = 1; id <= 47; id++) assert_true(fabs(got2[id - 1] - got[id - 1]) < 1e-6);
    /* a median neutral of identical frames is that frame */
    EfShape three[4] = {n3, n3, n3, e3};
    double v3[4 * EF_FAP_COUNT];
    assert_int_equal(ef_fapgen_sequence_ex(three, 4, 0, 3, EF_FAPGEN_ALIGN_POSE3D, EF_FAPGEN_FILTER_NONE, v3), 0);
    for (int id = 1; id <= EF_FAP_COUNT; id++) assert_true(fabs(v3[3 * EF_FAP_COUNT + id - 1] - got[id - 1]) < 1e-6);
    assert_int_equal(ef_fapgen_sequence_ex(three, 4, 0, EF_FAPGEN_MAX_NEUTRAL_K + 1, EF_FAPGEN_ALIGN_POSE3D,
                                           EF_FAPGEN_FILTER_NONE, v3), EF_ERR_RANGE);
}

EF_TEST(test_median_neutral_resists_one_bad_frame)
{
    /* 2-D: frames 1-5 the same neutral but frame 1 blocky (eyelids 2 px off): the median of 5
     * gives the true neutral's FAPs, frame 1 does not */
    EfShape f, sh[6];
    ef_test_make_face(&f);
    for (int k = 0; k < 6; k++) transform(&f, 0.02 * k, 1.0 + 0.01 * k, 0, 5 * k, -3 * k, &sh[k]);
    sh[0].y[43] += 2, sh[0].y[44] += 2;
    double v[6 * EF_FAP_COUNT];
    assert_int_equal(ef_fapgen_sequence_ex(sh, 6, 0, 5, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    assert_true(fabs(v[5 * EF_FAP_COUNT + 18]) < 1e-6);
    assert_int_equal(ef_fapgen_sequence_ex(sh, 6, 0, 0, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    assert_true(fabs(v[5 * EF_FAP_COUNT + 18]) > 10);
}

EF_TEST(test_affine_removes_shear_similarity_does_not)
{
    check_exact(EF_FAPGEN_ALIGN_AFFINE, 0.08);
    /* with shear the similarity model leaves a residual: FAPs are not all zero */
    EfShape f, n, ft;
    ef_test_make_face(&f);
    transform(&f, 0.12, 2.0, 0, 300, 200, &n);
    transform(&f, -0.3, 1.7, 0.08, -40, 515, &ft);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&n, &u), 0);
    double v[EF_FAP_COUNT], maxabs = 0;
    assert_int_equal(ef_fapgen_frame(&n, &u, &ft, EF_FAPGEN_ALIGN_SIMILARITY, v, NULL), 0);
    for (int i = 0; i < EF_FAP_COUNT; i++) maxabs = fmax(maxabs, fabs(v[i]));
    assert_true(maxabs > 1.0);
    /* and no head-motion removal at all leaks the pose into the FAPs */
    assert_int_equal(ef_fapgen_frame(&n, &u, &ft, EF_FAPGEN_ALIGN_NONE, v, NULL), 0);
    maxabs = 0;
    for (int i = 0; i < EF_FAP_COUNT; i++) maxabs = fmax(maxabs, fabs(v[i]));
    assert_true(maxabs > 100.0);
}

/* Signs: MPEG-4 directions on a face in a non-trivial pose. */
static double fap_after(void (*expr)(EfShape *), int id)
{
    EfShape f, e, n, fr;
    ef_test_make_face(&f);
    e = f;
    expr(&e);
    transform(&f, -0.2, 3.0, 0, 100, 100, &n);
    transform(&e, 0.25, 2.6, 0, 140, 90, &fr);
    EfFapu u;
    double v[EF_FAP_COUNT];
    assert_int_equal(ef_fapgen_fapu(&n, &u), 0);
    assert_int_equal(ef_fapgen_frame(&n, &u, &fr, EF_FAPGEN_ALIGN_SIMILARITY, v, NULL), 0);
    return v[id - 1];
}

static void raise_brows(EfShape *e)
{
    for (int i = 17; i < 27; i++) e->y[i] -= 5;
}
static void open_jaw(EfShape *e)
{
    for (int i = 5; i < 12; i++) e->y[i] += 8;
    for (int i = 55; i < 60; i++) e->y[i] += 6;
    for (int i = 65; i < 68; i++) e->y[i] += 6;
    e->y[57] += 0;
}

static void close_eyes(EfShape *e)
{
    for (int i = 37; i <= 38; i++) e->y[i] += 5;
    for (int i = 43; i <= 44; i++) e->y[i] += 5;
    for (int i = 40; i <= 41; i++) e->y[i] -= 1;
    for (int i = 46; i <= 47; i++) e->y[i] -= 1;
}
static void frown(EfShape *e) /* brows squeezed towards the midline */
{
    e->x[21] += 3;
    e->x[22] -= 3;
}
static void flare_nose(EfShape *e)
{
    e->x[31] -= 2;
    e->x[35] += 2;
}

EF_TEST(test_mpeg4_signs)
{
    assert_true(fap_after(raise_brows, 31) > 100);
    assert_true(fap_after(raise_brows, 33) > 100);
    assert_true(fap_after(raise_brows, 35) > 100);
    assert_true(fap_after(raise_brows, 32) > 100);
    assert_true(fap_after(raise_brows, 36) > 100);
    assert_true(fap_after(open_jaw, 3) > 100);
    assert_true(fap_after(open_jaw, 52) < -100); /* lower lip goes down: raise_b_midlip_o < 0 */
    assert_true(fabs(fap_after(open_jaw, 15)) < 1e-6);
    assert_true(fap_after(smile, 53) > 50);
    assert_true(fap_after(smile, 54) > 50);
    assert_true(fap_after(smile, 59) > 50);
    assert_true(fap_after(smile, 60) > 50);
    assert_true(fap_after(smile, 6) > 50);
    assert_true(fap_after(smile, 7) > 50);
    assert_true(fap_after(close_eyes, 19) > 100);
    assert_true(fap_after(close_eyes, 20) > 100);
    assert_true(fap_after(close_eyes, 21) > 50);
    assert_true(fap_after(frown, 37) > 20);
    assert_true(fap_after(frown, 38) > 20);
    assert_true(fap_after(flare_nose, 61) > 20);
    assert_true(fap_after(flare_nose, 62) > 20);
}

EF_TEST(test_fap_table_is_consistent)
{
    const EfFapDef *d;
    int n = ef_fapgen_fap_defs(&d);
    const int *st;
    int ns = ef_fapgen_stable_points(&st);
    for (int k = 0; k < n; k++) {
        if (k) assert_true(d[k].id > d[k - 1].id);
        assert_true(d[k].npts == 1 || d[k].npts == 2);
        assert_true(d[k].sign == 1 || d[k].sign == -1);
        /* "up"/"down" are y, "left"/"right" x; up and right are negative image directions */
        if (!strcmp(d[k].dir, "up")) assert_true(d[k].axis == 1 && d[k].sign == -1);
        if (!strcmp(d[k].dir, "down")) assert_true(d[k].axis == 1 && d[k].sign == 1);
        if (!strcmp(d[k].dir, "left")) assert_true(d[k].axis == 0 && d[k].sign == 1);
        if (!strcmp(d[k].dir, "right")) assert_true(d[k].axis == 0 && d[k].sign == -1);
        /* no FAP is measured on a stable point */
        for (int p = 0; p < d[k].npts; p++)
            for (int s = 0; s < ns; s++) assert_int_not_equal(d[k].pts[p], st[s]);
        /* a FAP on the subject's left uses image-right points: mirror FAP pairs mirror points */
    }
    const int pairs[][2] = {{19, 20}, {21, 22}, {31, 32}, {33, 34}, {35, 36}, {37, 38}, {53, 54}, {59, 60}, {61, 62},
                            {6, 7},   {8, 9},   {10, 11}, {12, 13}, {55, 56}, {57, 58}};
    for (size_t k = 0; k < sizeof pairs / sizeof pairs[0]; k++) {
        const EfFapDef *l = ef_fapgen_fap_def(pairs[k][0]), *r = ef_fapgen_fap_def(pairs[k][1]);
        assert_non_null(l);
        assert_non_null(r);
        assert_int_equal(l->npts, r->npts);
        for (int p = 0; p < l->npts; p++) {
            int m = ef_shape_mirror(l->pts[p]);
            assert_true(m == r->pts[0] || m == r->pts[r->npts - 1]);
        }
    }
    /* the 12 in obs order */
    for (int k = 0; k < 12; k++) assert_int_equal(ef_fapgen_fap12_ids[k], ef_obs_fap_ids[k]);
    assert_null(ef_fapgen_fap_def(1));
    assert_null(ef_fapgen_fap_def(48));
}

EF_TEST(test_filters)
{
    EfFapgenFilter f;
    assert_int_equal(ef_fapgen_filter_parse("median3", &f), 0);
    assert_int_equal(f, EF_FAPGEN_FILTER_MEDIAN3);
    assert_int_equal(ef_fapgen_filter_parse("none", &f), 0);
    assert_int_equal(f, EF_FAPGEN_FILTER_NONE);
    assert_int_equal(ef_fapgen_filter_parse("gauss", &f), EF_ERR_USAGE);
    /* two columns: a spike and a ramp */
    double v[2 * 7] = {0, 0, 0, 1, 9, 2, 0, 3, 0, 4, 0, 5, 0, 6};
    double w[14];
    memcpy(w, v, sizeof v);
    assert_int_equal(ef_fapgen_filter(EF_FAPGEN_FILTER_NONE, 7, 2, w), 0);
    assert_memory_equal(w, v, sizeof v);
    assert_int_equal(ef_fapgen_filter(EF_FAPGEN_FILTER_MEDIAN3, 7, 2, w), 0);
    for (int t = 0; t < 7; t++) {
        assert_true(w[2 * t] == 0.0);           /* the spike is gone */
        assert_true(w[2 * t + 1] == v[2 * t + 1]); /* a ramp survives a median */
    }
    memcpy(w, v, sizeof v);
    assert_int_equal(ef_fapgen_filter(EF_FAPGEN_FILTER_MEAN3, 7, 2, w), 0);
    assert_true(fabs(w[2 * 1] - 3.0) < 1e-12 && fabs(w[2 * 2] - 3.0) < 1e-12 && fabs(w[2 * 3] - 3.0) < 1e-12);
    assert_true(w[0] == 0.0 && w[2 * 6] == 0.0); /* ends: the window shrinks to the frame itself */
    for (int t = 1; t < 6; t++) assert_true(fabs(w[2 * t + 1] - v[2 * t + 1]) < 1e-12);
    memcpy(w, v, sizeof v);
    assert_int_equal(ef_fapgen_filter(EF_FAPGEN_FILTER_MEDIAN5, 7, 2, w), 0);
    for (int t = 0; t < 7; t++) assert_true(w[2 * t] == 0.0);
    assert_int_equal(ef_fapgen_filter(EF_FAPGEN_FILTER_MEDIAN3, -1, 2, w), EF_ERR_RANGE);
}

/* Points marked occluded in the landmark mode's sidecar: the FAPs they define are missing in
 * faps.fap on that frame (mask 0), the frame leaves obs.csv when one of the 12 FAPs needs
 * the point, and a point no FAP needs changes nothing. */
EF_TEST(test_occluded_points_make_faps_missing)
{
    const char *root = make_test_corpus();
    char path[1024];
    snprintf(path, sizeof path, "%s/seq/a/landmarks/000003.flags", root);
    ef_test_write(path, "emofap-flags 1\ncorrected 57\noccluded 57\n"); /* 57: FAP 52's point */
    snprintf(path, sizeof path, "%s/seq/a/landmarks/000004.flags", root);
    ef_test_write(path, "emofap-flags 1\noccluded 30\n"); /* the nose tip defines no FAP */
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    EfFapgenOptions o;
    ef_fapgen_options_default(&o);
    o.neutral_k = 0;
    o.align = EF_FAPGEN_ALIGN_SIMILARITY;
    o.filter = EF_FAPGEN_FILTER_NONE;
    EfFapgenSeqResult r;
    assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_int_equal(r.n_occluded_faps, 1);
    assert_int_equal(r.n_occluded_frames, 1);
    EfFapSeq *fs = NULL;
    snprintf(path, sizeof path, "%s/seq/a/faps.fap", root);
    assert_int_equal(ef_fap_read(path, &fs), 0);
    for (int t = 0; t < 5; t++)
        for (int id = 1; id <= EF_FAP_COUNT; id++) {
            const int want = ef_fapgen_fap_def(id) != NULL && !(t == 2 && id == 52);
            assert_int_equal(fs->mask[t * EF_FAP_COUNT + id - 1], want);
        }
    assert_int_equal(fs->value[2 * EF_FAP_COUNT + 52 - 1], 0);
    ef_fap_free(fs);
    EfObs *ob = NULL;
    snprintf(path, sizeof path, "%s/seq/a/obs.csv", root);
    assert_int_equal(ef_obs_read(path, &ob), 0);
    assert_int_equal(ob->n, 4);
    const int frames[4] = {1, 2, 4, 5};
    for (int t = 0; t < 4; t++) assert_int_equal(ob->frame[t], frames[t]);
    ef_obs_free(ob);
    /* a broken sidecar is an error naming it, and nothing is guessed */
    expect_format_error(c, &o, root, "a", "landmarks/000004.flags", "emofap-flags 1\noccluded 99\n", "000004.flags:2");
    ef_corpus_free(c);
}

/* Landmark frames with a gap (1, 2, 4): faps.fap has frames 1..4, frame 3 repeating frame 2;
 * obs.csv has the three landmark frames. */
EF_TEST(test_landmark_gap)
{
    char root[700], path[1200];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-gap"));
    EfCorpus *c = ef_test_corpus_one(root, "g", 4);
    const int fr[3] = {1, 2, 4};
    for (int k = 0; k < 3; k++) {
        EfShape s;
        seq_frame(fr[k] + 1, &s); /* frames 2, 3, 5 of the test sequence: not neutral-only */
        snprintf(path, sizeof path, "%s/seq/g/landmarks/%06d.pts", root, fr[k]);
        assert_int_equal(ef_pts_write(path, &s), 0);
    }
    snprintf(path, sizeof path, "%s/seq/g/trace.x.csv", root);
    write_trace(path, 4, 25.0, 0.1, 0.0, 0.2, 0.0);
    EfFapgenOptions o;
    options_2d(&o);
    EfFapgenSeqResult r;
    assert_int_equal(ef_fapgen_corpus_seq(c, "g", &o, &r), 0);
    assert_int_equal(r.wrote_obs, 1);
    EfFapSeq *fs = NULL;
    snprintf(path, sizeof path, "%s/seq/g/faps.fap", root);
    assert_int_equal(ef_fap_read(path, &fs), 0);
    assert_int_equal(fs->n_frames, 4);
    assert_memory_equal(fs->value + 2 * EF_FAP_COUNT, fs->value + 1 * EF_FAP_COUNT, EF_FAP_COUNT * sizeof(int));
    assert_true(fs->value[3 * EF_FAP_COUNT + 2] != fs->value[1 * EF_FAP_COUNT + 2]); /* frame 4 moved on (FAP 3) */
    for (int j = 0; j < EF_FAP_COUNT; j++) assert_int_equal(fs->value[j], 0);  /* frame 1 is the neutral */
    ef_fap_free(fs);
    EfObs *ob = NULL;
    snprintf(path, sizeof path, "%s/seq/g/obs.csv", root);
    assert_int_equal(ef_obs_read(path, &ob), 0);
    assert_int_equal(ob->n, 3);
    assert_int_equal(ob->frame[2], 4);
    ef_obs_free(ob);
    ef_corpus_free(c);
}

EF_TEST_MAIN(test_fapu_matches_face_geometry, test_faps_exact_under_similarity_head_motion,
             test_affine_removes_shear_similarity_does_not, test_mpeg4_signs,
             test_fap_table_is_consistent, test_filters, test_landmark_gap,
             test_occluded_points_make_faps_missing, test_pose_closed_form,
             test_pose3d_faps_exact_under_3d_head_motion, test_median_neutral_resists_one_bad_frame)
