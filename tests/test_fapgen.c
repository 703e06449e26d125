/* Tests for fapgen/: FAPU, head-motion removal, the FAPs and their signs, filters, the
 * FAP -> landmark map and its file, the corpus driver and the fapgen/fapmap commands, and
 * real-data checks on ../shared/data. */
#include "tests/testutil.h"
#include "tests/testcorpus.h"

#include <math.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "core/pts.h"
#include "core/tem.h"
#include "core/trace.h"
#include "core/rng.h"
#include "fapgen/fapgen.h"
#include "fapgen/neutral.h"
#include "fapgen/fapgen_corpus.h"
#include "fapgen/fapmap.h"
#include "tests/testface.h"

/* ---- the synthetic upright face: ef_test_make_face (tests/testface.h) ---- */

/* The FAPU of ef_test_make_face (independent: read off its coordinates), pixels per FAPU. */
#define FACE_ES (70.0 / 1024)    /* eye centres (-35,-20), (35,-20) */
#define FACE_IRISD (12.0 / 1024) /* lids at -26 and -14 */
#define FACE_ENS (42.0 / 1024)   /* eye midpoint y -20 to nose bottom y 22 */
#define FACE_MNS (22.0 / 1024)   /* nose bottom 22 to inner upper lip 44 */
#define FACE_MW (50.0 / 1024)    /* corners -25 .. 25 */

/* Similarity x' = s R(theta) x + t, or with shear when shear != 0 (x' += shear*y). */
static void transform(const EfShape *a, double theta, double scale, double shear, double tx, double ty, EfShape *out)
{
    double c = cos(theta) * scale, s = sin(theta) * scale;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double x = a->x[i] + shear * a->y[i], y = a->y[i];
        out->x[i] = c * x - s * y + tx;
        out->y[i] = s * x + c * y + ty;
    }
}

/* Moves point i by (dx, dy) in face coordinates (x towards the subject's left, y down). */
static void move(EfShape *s, int i, double dx, double dy)
{
    s->x[i] += dx;
    s->y[i] += dy;
}

static void test_fapu_matches_face_geometry(void **state)
{
    (void)state;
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

typedef struct {
    int id;
    double value;
} Expect;

/* The expression used by the exactness tests and its expected FAPs (FAPU of ef_test_make_face). */
static void make_expression(EfShape *e, Expect *ex, int *nex)
{
    ef_test_make_face(e);
    int n = 0;
    move(e, 8, 0, 6); /* jaw down 6 */
    ex[n++] = (Expect){3, 6 / FACE_MNS};
    move(e, 22, -2, -4); /* left inner brow up 4 and 2 towards the midline */
    ex[n++] = (Expect){31, 4 / FACE_ENS};
    ex[n++] = (Expect){37, 2 / FACE_ES};
    move(e, 24, 0, -3);
    ex[n++] = (Expect){33, 3 / FACE_ENS};
    move(e, 26, 0, -2);
    ex[n++] = (Expect){35, 2 / FACE_ENS};
    move(e, 43, 0, 1.5);
    move(e, 44, 0, 1.5);
    ex[n++] = (Expect){19, 1.5 / FACE_IRISD};
    move(e, 46, 0, -0.5);
    move(e, 47, 0, -0.5);
    ex[n++] = (Expect){21, 0.5 / FACE_IRISD};
    move(e, 51, 0, 1);
    ex[n++] = (Expect){51, 1 / FACE_MNS};
    move(e, 57, 0, 3); /* lower lip down: raise_b_midlip_o negative */
    ex[n++] = (Expect){52, -3 / FACE_MNS};
    move(e, 54, 4, -2.5); /* left corner out and up */
    ex[n++] = (Expect){53, 4 / FACE_MW};
    ex[n++] = (Expect){59, 2.5 / FACE_MNS};
    move(e, 35, 1.5, 0);
    ex[n++] = (Expect){61, 1.5 / FACE_ENS};
    move(e, 17, 0, -1); /* right outer brow up 1 */
    ex[n++] = (Expect){36, 1 / FACE_ENS};
    move(e, 48, -3, 0); /* right corner outwards (image left) */
    ex[n++] = (Expect){54, 3 / FACE_MW};
    *nex = n;
}

static double expected_of(const Expect *ex, int n, int id)
{
    for (int k = 0; k < n; k++)
        if (ex[k].id == id) return ex[k].value;
    return 0.0;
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

static void test_faps_exact_under_similarity_head_motion(void **state)
{
    (void)state;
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

static void test_pose_closed_form(void **state)
{
    (void)state;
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
static void test_pose3d_faps_exact_under_3d_head_motion(void **state)
{
    (void)state;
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

static void test_median_neutral_resists_one_bad_frame(void **state)
{
    (void)state;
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

static void test_affine_removes_shear_similarity_does_not(void **state)
{
    (void)state;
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
static void smile(EfShape *e)
{
    e->x[54] += 4;
    e->y[54] -= 3;
    e->x[48] -= 4;
    e->y[48] -= 3;
    e->x[64] += 3;
    e->x[60] -= 3;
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

static void test_mpeg4_signs(void **state)
{
    (void)state;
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

static void test_fap_table_is_consistent(void **state)
{
    (void)state;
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

static void test_filters(void **state)
{
    (void)state;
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

/* ---- the FAP -> landmark map ---- */

static uint64_t g_rng = 88172645463325252ull; /* Marsaglia xorshift64, core/rng.h */
static double urand(void) { return ef_rng_u53(ef_rng_next_xorshift64(&g_rng)); }

/* A ground-truth linear map consistent with the FAP definitions: FAP k moves its own point
 * along its own axis by exactly 1 FAPU (signed), plus random amounts of "free" coordinates
 * (points no 12-FAP uses and not stable). */
static void make_truth_map(double *B /* 12 x 136 */)
{
    memset(B, 0, sizeof(double) * 12 * EF_FAPMAP_NOUT);
    int used[EF_SHAPE_N] = {0};
    const int *st;
    int ns = ef_fapgen_stable_points(&st);
    for (int s = 0; s < ns; s++) used[st[s]] = 1;
    for (int k = 0; k < 12; k++) {
        const EfFapDef *d = ef_fapgen_fap_def(ef_fapgen_fap12_ids[k]);
        for (int p = 0; p < d->npts; p++) used[d->pts[p]] = 1;
    }
    for (int k = 0; k < 12; k++) {
        const EfFapDef *d = ef_fapgen_fap_def(ef_fapgen_fap12_ids[k]);
        for (int p = 0; p < d->npts; p++) B[k * EF_FAPMAP_NOUT + 2 * d->pts[p] + d->axis] = d->sign;
        for (int i = 0; i < EF_SHAPE_N; i++)
            if (!used[i] && urand() < 0.3) {
                B[k * EF_FAPMAP_NOUT + 2 * i] = 2 * urand() - 1;
                B[k * EF_FAPMAP_NOUT + 2 * i + 1] = 2 * urand() - 1;
            }
    }
}

static void test_fapmap_recovers_a_linear_truth(void **state)
{
    (void)state;
    enum { N = 60 };
    static double B[12 * EF_FAPMAP_NOUT];
    make_truth_map(B);
    EfShape f, n;
    ef_test_make_face(&f);
    transform(&f, 0.1, 2.2, 0, 320, 240, &n);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&n, &u), 0);
    static double F[N * 12], D[N * EF_FAPMAP_NOUT];
    static EfShape frames[N];
    for (int t = 0; t < N; t++) {
        double fap[12], d[EF_FAPMAP_NOUT] = {0};
        for (int k = 0; k < 12; k++) fap[k] = 400 * (urand() - 0.5);
        for (int k = 0; k < 12; k++)
            for (int j = 0; j < EF_FAPMAP_NOUT; j++) d[j] += fap[k] * B[k * EF_FAPMAP_NOUT + j];
        EfShape e;
        ef_fapgen_from_canonical(&n, &u, d, &e);
        /* then a random head pose */
        EfShape c = e;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            c.x[i] -= 320;
            c.y[i] -= 240;
        }
        transform(&c, 0.3 * (urand() - 0.5), 0.8 + 0.4 * urand(), 0, 320 + 30 * urand(), 240 - 20 * urand(), &frames[t]);
        /* fapgen sees the posed frame; the FAPs it measures are the generating ones */
        EfShape al;
        double v[EF_FAP_COUNT];
        assert_int_equal(ef_fapgen_align(&frames[t], &n, EF_FAPGEN_ALIGN_SIMILARITY, &al), 0);
        ef_fapgen_measure(&n, &u, &al, v, NULL);
        ef_fapgen_select12(v, F + t * 12);
        for (int k = 0; k < 12; k++) assert_true(fabs(F[t * 12 + k] - fap[k]) < 1e-6);
        ef_fapgen_to_canonical(&n, &u, &al, D + t * EF_FAPMAP_NOUT);
    }
    EfFapMap *m = ef_fapmap_train(N, F, D, 0.0);
    assert_non_null(m);
    for (int k = 0; k < 12; k++)
        for (int j = 0; j < EF_FAPMAP_NOUT; j++) assert_true(fabs(ef_fapmap_coef(m, k, j) - B[k * EF_FAPMAP_NOUT + j]) < 1e-8);
    /* the options off are the plain training, bit for bit; mirror + regions give a map whose
     * right side is its left side mirrored (midline points never sideways) and whose points
     * move only with their region's FAPs, although the truth here is neither */
    {
        const EfFapmapTrainOpts off = {0, 0}, on = {1, 1};
        EfFapMap *p = ef_fapmap_train_opts(N, F, D, 0.0, &off), *q = ef_fapmap_train_opts(N, F, D, 1e-3, &on);
        assert_non_null(p);
        assert_non_null(q);
        int zeros = 0;
        for (int k = 0; k < 12; k++)
            for (int j = 0; j < EF_FAPMAP_NOUT; j++) {
                assert_true(ef_fapmap_coef(p, k, j) == ef_fapmap_coef(m, k, j));
                const int pt = j / 2, mp = ef_shape_mirror(pt), ax = j % 2;
                const double c = ef_fapmap_coef(q, k, j), cm = ef_fapmap_coef(q, k, 2 * mp + ax);
                if (mp == pt && ax == 0) assert_true(c == 0.0);
                else assert_true(fabs(c - (ax ? cm : -cm)) < 1e-12);
                if (!ef_fapmap_allowed(k, j)) assert_true(c == 0.0), zeros++;
                else if (mp != pt || ax) assert_true(c != 0.0);
            }
        assert_true(zeros > 12 * EF_FAPMAP_NOUT / 2);
        ef_fapmap_free(p);
        ef_fapmap_free(q);
    }
    assert_true(ef_fapmap_train_rmse(m) < 1e-8);
    /* apply on another face (scaled, rotated): the FAP points move by exactly fap * FAPU */
    EfShape other, out;
    transform(&f, -0.2, 1.3, 0, 100, 80, &other);
    double fap[12] = {200, 100, 50, 120, 80, 60, 30, 40, -70, 90, 110, 20};
    assert_int_equal(ef_fapmap_apply(m, &other, fap, &out), 0);
    EfFapu uo;
    assert_int_equal(ef_fapgen_fapu(&other, &uo), 0);
    double v[EF_FAP_COUNT], f12[12];
    ef_fapgen_measure(&other, &uo, &out, v, NULL);
    ef_fapgen_select12(v, f12);
    for (int k = 0; k < 12; k++) assert_true(fabs(f12[k] - fap[k]) < 1e-6);
    /* zero FAPs: the neutral face itself */
    double zero[12] = {0};
    assert_int_equal(ef_fapmap_apply(m, &other, zero, &out), 0);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(out.x[i] == other.x[i] && out.y[i] == other.y[i]);
    /* ridge shrinks the coefficients */
    EfFapMap *r = ef_fapmap_train(N, F, D, 10.0);
    assert_non_null(r);
    assert_true(fabs(ef_fapmap_coef(r, 0, 2 * 8 + 1)) < 0.5);
    ef_fapmap_free(r);
    ef_fapmap_free(m);
    assert_null(ef_fapmap_train(0, F, D, 0.0));
    assert_null(ef_fapmap_train(N, F, D, -1.0));
}

static void test_fapmap_file_round_trip_and_errors(void **state)
{
    (void)state;
    enum { N = 30 };
    static double F[N * 12], D[N * EF_FAPMAP_NOUT];
    for (int i = 0; i < N * 12; i++) F[i] = 300 * (urand() - 0.5);
    for (int i = 0; i < N * EF_FAPMAP_NOUT; i++) D[i] = 100 * (urand() - 0.5);
    EfFapMap *m = ef_fapmap_train(N, F, D, 1e-3);
    assert_non_null(m);
    char path[600];
    const char *dir = ef_test_tmpfile("fapmap", "m.fapmap", path, sizeof path);
    assert_int_equal(ef_fapmap_write(path, m, "made by a test\nsecond line"), 0);
    EfFapMap *r = NULL;
    assert_int_equal(ef_fapmap_read(path, &r), 0);
    for (int k = 0; k < 12; k++)
        for (int j = 0; j < EF_FAPMAP_NOUT; j++) assert_true(ef_fapmap_coef(r, k, j) == ef_fapmap_coef(m, k, j));
    assert_true(ef_fapmap_ridge(r) == 1e-3);
    assert_int_equal(ef_fapmap_train_frames(r), N);
    assert_true(ef_fapmap_train_rmse(r) == ef_fapmap_train_rmse(m));
    /* damaged copies */
    size_t len;
    char *text = ef_read_file(path, 1 << 22, &len);
    assert_non_null(text);
    EfFapMap *bad = NULL;
    assert_int_equal(ef_fapmap_parse(text, len / 2, "half.fapmap", &bad), EF_ERR_FORMAT);
    assert_null(bad);
    assert_non_null(strstr(ef_error_message(), "half.fapmap:"));
    char *v2 = strdup(text);
    v2[strlen("emofap-fapmap ")] = '2';
    assert_int_equal(ef_fapmap_parse(v2, len, "v2.fapmap", &bad), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "version"));
    free(v2);
    char *nan = strdup(text);
    char *w = strstr(nan, "\nw 3 y ");
    assert_non_null(w);
    memcpy(w + 7, "nan", 3);
    assert_int_equal(ef_fapmap_parse(nan, len, "nan.fapmap", &bad), EF_ERR_FORMAT);
    free(nan);
    assert_int_equal(ef_fapmap_parse("", 0, "empty", &bad), EF_ERR_FORMAT);
    int rc = ef_fapmap_read("/nonexistent/x.fapmap", &bad);
    assert_true(rc == EF_ERR_IO || rc == EF_ERR_NOTFOUND);
    free(text);
    ef_fapmap_free(r);
    ef_fapmap_free(m);
    ef_remove_tree(dir);
}

/* ---- the corpus driver and the commands ---- */

/* Frame f (1-based) of the test sequence: the make_expression displacements scaled by
 * (f-1)/4, in a pose that changes every frame. */
static void seq_frame(int f, EfShape *out)
{
    EfShape n, e;
    Expect ex[32];
    int nex;
    ef_test_make_face(&n);
    make_expression(&e, ex, &nex);
    double k = (f - 1) / 4.0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        e.x[i] = n.x[i] + k * (e.x[i] - n.x[i]);
        e.y[i] = n.y[i] + k * (e.y[i] - n.y[i]);
    }
    transform(&e, 0.05 * f - 0.1, 2.0 + 0.1 * f, 0, 320 + 3 * f, 240 - 2 * f, out);
}

static void write_trace(const char *path, int n, double fps, double e0, double de, double a0, double da)
{
    EfTrace *t = ef_trace_new(n);
    assert_non_null(t);
    for (int i = 0; i < n; i++) {
        t->frame[i] = i + 1;
        t->time[i] = i / fps;
        t->e[i] = e0 + de * t->time[i];
        t->a[i] = a0 + da * t->time[i];
    }
    assert_int_equal(ef_trace_write(path, t), 0);
    ef_trace_free(t);
}

/* fapgen's options for the synthetic 2-D face: the 2-D pipeline (exact there), similarity
 * alignment, no temporal filter. */
static void options_2d(EfFapgenOptions *o)
{
    ef_fapgen_options_default(o);
    o->neutral_k = 0;
    o->align = EF_FAPGEN_ALIGN_SIMILARITY;
    o->filter = EF_FAPGEN_FILTER_NONE;
    o->traces.fuse = EF_RATERS_FUSE_MEAN; /* these tests check the resampled raters' plain mean */
}

/* Writes text into seq/<seq>/<file> of the corpus at root: fapgen then fails on seq with
 * EF_ERR_FORMAT and a message that contains msg (the file named). */
static void expect_format_error(const EfCorpus *c, const EfFapgenOptions *o, const char *root, const char *seq,
                                const char *file, const char *text, const char *msg)
{
    char path[1024];
    EfFapgenSeqResult r;
    snprintf(path, sizeof path, "%s/seq/%s/%s", root, seq, file);
    ef_test_write(path, text);
    assert_int_equal(ef_fapgen_corpus_seq(c, seq, o, &r), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), msg));
}

/* CORPUS with seq "a" (5 frames, two raters at 25 and 12.5 Hz), "b" (landmarks, no trace),
 * "c" (no landmarks). Returns the corpus root (static buffer). */
static const char *make_test_corpus(void)
{
    static char root[700];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-corpus"));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    const char *ids[3] = {"a", "b", "c"};
    for (int k = 0; k < 3; k++) {
        ef_test_corpus_put(c, ids[k], "happy", "train", 5);
        assert_int_equal(ef_corpus_make_seq_dirs(c, ids[k]), 0);
    }
    assert_int_equal(ef_corpus_save(c), 0);
    char path[1024];
    for (int k = 0; k < 2; k++)
        for (int f = 1; f <= 5; f++) {
            EfShape s;
            seq_frame(f, &s);
            snprintf(path, sizeof path, "%s/seq/%s/landmarks/%06d.pts", root, ids[k], f);
            assert_int_equal(ef_pts_write(path, &s), 0);
        }
    snprintf(path, sizeof path, "%s/seq/b/meta.txt", root);
    ef_test_write(path, "fps=30\n");
    snprintf(path, sizeof path, "%s/seq/a/trace.r1.csv", root);
    write_trace(path, 5, 25.0, 0.0, 1.0, 0.0, -1.0);   /* e = t, a = -t */
    snprintf(path, sizeof path, "%s/seq/a/trace.r2.csv", root);
    write_trace(path, 3, 12.5, 0.2, 2.0, 0.1, 0.0);    /* e = 0.2 + 2t, a = 0.1, at 12.5 Hz */
    ef_corpus_free(c);
    return root;
}

static void check_seq_a_outputs(const char *root, int both_raters)
{
    char path[1024];
    Expect ex[32];
    int nex;
    EfShape e;
    make_expression(&e, ex, &nex);
    EfFapSeq *fs = NULL;
    snprintf(path, sizeof path, "%s/seq/a/faps.fap", root);
    assert_int_equal(ef_fap_read(path, &fs), 0);
    assert_int_equal(fs->n_frames, 5);
    assert_true(fs->fps == 25.0);
    assert_string_equal(fs->name, "a");
    for (int t = 0; t < 5; t++)
        for (int id = 1; id <= EF_FAP_COUNT; id++) {
            assert_int_equal(fs->mask[t * EF_FAP_COUNT + id - 1], ef_fapgen_fap_def(id) != NULL);
            double want = t / 4.0 * expected_of(ex, nex, id);
            if (ef_fapgen_fap_def(id)) assert_true(fabs(fs->value[t * EF_FAP_COUNT + id - 1] - want) <= 0.5 + 0.1);
        }
    /* written again from what was read, the file is byte-identical */
    char copy[1100];
    snprintf(copy, sizeof copy, "%s/seq/a/copy.fap", root);
    assert_int_equal(ef_fap_write(copy, fs), 0);
    ef_fap_free(fs);
    size_t l1, l2len;
    char *text = ef_read_file(path, 1 << 20, &l1);
    char *text2 = ef_read_file(copy, 1 << 20, &l2len);
    assert_non_null(text);
    assert_non_null(text2);
    /* fapgen's faps.fap ends with the pair record naming obs.csv and obs.fusion with their
     * hashes (core/fapobs.h) */
    char *rec = strstr(text, "# emofap-pair obs.csv ");
    assert_non_null(rec);
    assert_int_equal(strlen(rec), strlen("# emofap-pair obs.csv ") + 17 + strlen("obs.fusion ") + 17);
    assert_non_null(strstr(rec, " obs.fusion "));
    l1 = (size_t)(rec - text);
    assert_int_equal(l1, l2len);
    assert_memory_equal(text, text2, l1);
    free(text2);
    unlink(copy);
    /* the file follows the format: header, then 68 flags and frame + values per frame */
    assert_memory_equal(text, "2.1 a 25 5\n", 11);
    const char *l2 = text + 11;
    int flags = 0;
    for (const char *p = l2; *p && *p != '\n'; p++)
        if (*p == '0' || *p == '1') flags++;
    assert_int_equal(flags, 68);
    assert_non_null(strstr(text, "\n0 "));
    free(text);
    EfObs *o = NULL;
    snprintf(path, sizeof path, "%s/seq/a/obs.csv", root);
    assert_int_equal(ef_obs_read(path, &o), 0);
    assert_int_equal(o->n, 5);
    for (int t = 0; t < 5; t++) {
        double time = t / 25.0;
        assert_int_equal(o->frame[t], t + 1);
        double e2 = time <= 0.16 ? 0.2 + 2 * time : 0.52;
        double we = both_raters ? 0.5 * (time + e2) : time;
        double wa = both_raters ? 0.5 * (-time + 0.1) : -time;
        assert_true(fabs(o->x[t * EF_OBS_DIM + 0] - we) < 1e-9);
        assert_true(fabs(o->x[t * EF_OBS_DIM + 1] - wa) < 1e-9);
        for (int k = 0; k < 12; k++) {
            double want = t / 4.0 * expected_of(ex, nex, ef_obs_fap_ids[k]);
            /* fractional; exact up to the 3-decimal rounding of the .pts coordinates */
            assert_true(fabs(o->x[t * EF_OBS_DIM + 2 + k] - want) < 0.1);
        }
    }
    ef_obs_free(o);
}

static void test_corpus_driver(void **state)
{
    (void)state;
    const char *root = make_test_corpus();
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    EfFapgenOptions o;
    options_2d(&o);
    EfFapgenSeqResult r;
    assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_int_equal(r.wrote_fap, 1);
    assert_int_equal(r.wrote_obs, 1);
    assert_int_equal(r.n_raters, 2);
    check_seq_a_outputs(root, 1);
    o.rater = "r1";
    assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_int_equal(r.n_raters, 1);
    check_seq_a_outputs(root, 0);
    o.rater = "nobody";
    assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_int_equal(r.wrote_obs, 0);
    assert_non_null(strstr(r.note, "trace.nobody.csv"));
    /* the obs.csv of the earlier run no longer matches the new faps.fap: removed, and said */
    {
        char op[1024];
        snprintf(op, sizeof op, "%s/seq/a/obs.csv", root);
        assert_false(ef_is_file(op));
        assert_non_null(strstr(r.note, "stale obs.csv"));
        assert_int_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
        assert_null(strstr(r.note, "stale"));   /* nothing left to remove the second time */
    }
    o.rater = NULL;
    assert_int_equal(ef_fapgen_corpus_seq(c, "b", &o, &r), 0);
    assert_int_equal(r.wrote_fap, 1);
    assert_int_equal(r.wrote_obs, 0);
    assert_int_equal(ef_fapgen_corpus_seq(c, "c", &o, &r), 0);
    assert_int_equal(r.wrote_fap, 0);
    assert_non_null(strstr(r.note, "no .pts"));
    o.neutral_frame = 9;
    assert_int_not_equal(ef_fapgen_corpus_seq(c, "a", &o, &r), 0);
    assert_non_null(strstr(ef_error_message(), "neutral frame 9"));
    /* map rows: 4 non-neutral frames from each of a and b, c skipped */
    o.neutral_frame = 0;
    EfFapgenRows rows = {0};
    int ns, nk;
    assert_int_equal(ef_fapgen_rows_add_corpus(&rows, c, &o, &ns, &nk), 0);
    assert_int_equal(rows.n, 8);
    assert_int_equal(ns, 2);
    assert_int_equal(nk, 1);
    ef_fapgen_rows_free(&rows);
    /* a degenerate neutral face (every point at one place) is an error naming the frame */
    {
        char np[1024];
        snprintf(np, sizeof np, "%s/seq/b/landmarks/000002.pts", root);
        char *keep = ef_read_file(np, 1 << 20, NULL);
        assert_non_null(keep);
        EfShape z;
        for (int i = 0; i < EF_SHAPE_N; i++) z.x[i] = z.y[i] = 5.0;
        assert_int_equal(ef_pts_write(np, &z), 0);
        o.neutral_frame = 2;
        /* all points at one place: bad input (exit 2) naming the file */
        assert_int_equal(ef_fapgen_corpus_seq(c, "b", &o, &r), EF_ERR_FORMAT);
        assert_non_null(strstr(ef_error_message(), "landmarks/000002.pts: all 68 points coincide"));
        o.neutral_frame = 0;
        ef_test_write(np, keep);
        free(keep);
    }
    /* a broken landmark file is an error naming it */
    expect_format_error(c, &o, root, "b", "landmarks/000003.pts", "version: 1\nn_points: 68\n{\n1 2\n}\n", "000003.pts");
    ef_corpus_free(c);
}


/* Points marked occluded in the landmark mode's sidecar: the FAPs they define are missing in
 * faps.fap on that frame (mask 0), the frame leaves obs.csv when one of the 12 FAPs needs
 * the point, and a point no FAP needs changes nothing. */
static void test_occluded_points_make_faps_missing(void **state)
{
    (void)state;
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

static void test_cli_fapgen_and_fapmap(void **state)
{
    (void)state;
    const char *root = make_test_corpus();
    char cmd[4096], err[4096];
    /* the defaults (pose3d, median neutral, median3): FAPs 48-50 in the mask */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s > /dev/null", root), 0);
    {
        char fp[1024];
        snprintf(fp, sizeof fp, "%s/seq/a/faps.fap", root);
        EfFapSeq *f3 = NULL;
        assert_int_equal(ef_fap_read(fp, &f3), 0);
        for (int id = 48; id <= 50; id++) assert_int_equal(f3->mask[id - 1], 1);
        ef_fap_free(f3);
    }
    /* the 2-D pipeline of before, exact on the synthetic 2-D face */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --fuse mean --align similarity --filter none --neutral-median 1 > /dev/null", root), 0);
    check_seq_a_outputs(root, 1);
    char path[1024];
    snprintf(path, sizeof path, "%s/seq/b/faps.fap", root);
    assert_true(ef_is_file(path));
    snprintf(path, sizeof path, "%s/seq/b/obs.csv", root);
    assert_false(ef_is_file(path));
    snprintf(path, sizeof path, "%s/seq/b/faps.fap", root);
    char *bt = ef_read_file(path, 1 << 20, NULL);
    assert_non_null(bt);
    assert_memory_equal(bt, "2.1 b 30 5\n", 11); /* fps from seq/b/meta.txt */
    free(bt);
    snprintf(cmd, sizeof cmd, "EMOFAP_LOG=info %s fapgen %s --filter median3 > /dev/null", EF_EMOFAP_BIN, root);
    assert_int_equal(ef_test_run(cmd, err, sizeof err), 0);
    assert_non_null(strstr(err, "c: skipped"));
    assert_non_null(strstr(err, "b: no trace"));
    /* usage and input errors: exit 2 with a message */
    /* FAPs without a trace: a success with a warning (exit 0), as the help says */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --seq b > /dev/null", root), 0);
    assert_non_null(strstr(err, "obs.csv not written"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --seq c > /dev/null", root), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --seq zz > /dev/null", root), 2);
    assert_non_null(strstr(err, "zz"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --filter gauss > /dev/null", root), 2);
    assert_non_null(strstr(err, "gauss"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --neutral 0 > /dev/null", root), 2);
    /* --neutral N and --neutral-median K name the neutral two ways: both is a usage error */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --neutral 1 --neutral-median 3 > /dev/null", root), 2);
    assert_non_null(strstr(err, "mutually exclusive"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen /nonexistent/corpus > /dev/null"), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen --help > /dev/null"), 0);
    /* the single-rater run of seq a */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --seq a --rater r1 --align similarity --filter none --neutral-median 1 > /dev/null", root), 0);
    check_seq_a_outputs(root, 0);
    /* fapmap */
    char map[1024];
    snprintf(map, sizeof map, "%s/m.fapmap", root);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapmap %s -o %s > /dev/null", root, map), 0);
    EfFapMap *m = NULL;
    assert_int_equal(ef_fapmap_read(map, &m), 0);
    assert_int_equal(ef_fapmap_train_frames(m), 8);
    ef_fapmap_free(m);
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapmap %s > /dev/null", root), 2);
    assert_non_null(strstr(err, "-o"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapmap %s -o %s/x.fapmap --ridge -1 > /dev/null", root, root), 2);
    /* a pairs list with a bad line: exit 2 naming list:line, no output */
    snprintf(path, sizeof path, "%s/pairs.txt", root);
    ef_test_write(path, "# neutral expressive\nseq/a/landmarks/000001.pts seq/a/landmarks/000005.pts\nonly-one.pts\n");
    snprintf(map, sizeof map, "%s/y.fapmap", root);
    ef_test_emofap_refused("pairs.txt:3", map, "fapmap --pairs %s -o %s > /dev/null", path, map);
    ef_test_write(path, "# neutral expressive\nseq/a/landmarks/000001.pts seq/a/landmarks/000005.pts\n");
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapmap --pairs %s -o %s/y.fapmap > /dev/null", path, root), 0);
    assert_true(ef_is_file(map));
}

/* ---- real data ---- */

static void test_london_smiles_give_positive_53_and_59(void **state)
{
    EF_TEST_REQUIRE_DATA(d);
    int n = 0, pos53 = 0, pos59 = 0, pos54 = 0, pos60 = 0;
    for (int id = 1; id <= 200; id++) {
        char a[1024], b[1024];
        snprintf(a, sizeof a, "%s/faces/frl-london/neutral/%03d_03.tem", d, id);
        snprintf(b, sizeof b, "%s/faces/frl-london/smiling-dlib68/%03d_08.pts", d, id);
        if (!ef_is_file(a) || !ef_is_file(b)) continue;
        EfShape ns, ss;
        assert_int_equal(ef_tem_read_ibug68(a, &ns), 0); /* manual points, converted */
        assert_int_equal(ef_pts_read(b, &ss), 0);        /* dlib points */
        EfFapu u;
        double v[EF_FAP_COUNT];
        assert_int_equal(ef_fapgen_fapu(&ns, &u), 0);
        assert_int_equal(ef_fapgen_frame(&ns, &u, &ss, EF_FAPGEN_ALIGN_SIMILARITY, v, NULL), 0);
        n++;
        pos53 += v[53 - 1] > 0;
        pos59 += v[59 - 1] > 0;
        pos54 += v[54 - 1] > 0;
        pos60 += v[60 - 1] > 0;
    }
    fprintf(stderr, "London neutral -> smiling: %d pairs, FAP 53 > 0: %d, 59 > 0: %d, 54 > 0: %d, 60 > 0: %d\n", n, pos53,
            pos59, pos54, pos60);
    assert_true(n >= 100);
    assert_true(pos53 >= 0.85 * n);
    assert_true(pos59 >= 0.85 * n);
    assert_true(pos54 >= 0.8 * n);
    assert_true(pos60 >= 0.85 * n);
}

static void test_video_smile_onset(void **state)
{
    EF_TEST_REQUIRE_DATA(d);
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/video/single_face.dlib68", d);
    EfShape *s;
    int *fr, n;
    assert_int_equal(ef_fapgen_load_landmarks(dir, &s, &fr, &n), 0);
    assert_int_equal(n, 72);
    double *v = malloc(sizeof(double) * n * EF_FAP_COUNT);
    assert_int_equal(ef_fapgen_sequence(s, n, 0, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    /* the last 10 frames are the smile apex: corners out and up on both sides */
    double m53 = 0, m54 = 0, m59 = 0, m60 = 0, first10 = 0;
    for (int t = n - 10; t < n; t++) {
        m53 += v[t * EF_FAP_COUNT + 52] / 10;
        m54 += v[t * EF_FAP_COUNT + 53] / 10;
        m59 += v[t * EF_FAP_COUNT + 58] / 10;
        m60 += v[t * EF_FAP_COUNT + 59] / 10;
    }
    for (int t = 0; t < 10; t++) first10 += fabs(v[t * EF_FAP_COUNT + 58]) / 10;
    fprintf(stderr, "single_face apex: FAP53 %.1f 54 %.1f 59 %.1f 60 %.1f; first 10 frames |59| %.1f\n", m53, m54, m59, m60,
            first10);
    assert_true(m53 > 20 && m54 > 20 && m59 > 100 && m60 > 100);
    assert_true(first10 < m59 / 4);
    free(v);
    free(s);
    free(fr);
}

/* The map learned from the three dlib video sequences reproduces their landmarks within
 * 0.025 of the eye-centre distance on average (neutral-face baseline: over twice that), and
 * transfers to the London pairs (other people, other annotation of the neutral face). */
static void test_fapmap_on_real_video(void **state)
{
    EF_TEST_REQUIRE_DATA(d);
    const char *vids[3] = {"single_face", "cap12_edit", "cap13_edit2"};
    EfFapgenRows rows = {0}, london = {0};
    for (int k = 0; k < 3; k++) {
        char dir[1024];
        snprintf(dir, sizeof dir, "%s/video/%s.dlib68", d, vids[k]);
        EfShape *s;
        int *fr, n;
        assert_int_equal(ef_fapgen_load_landmarks(dir, &s, &fr, &n), 0);
        EfFapu u;
        assert_int_equal(ef_fapgen_fapu(&s[0], &u), 0);
        for (int t = 1; t < n; t++)
            assert_int_equal(ef_fapgen_rows_add_frame(&rows, &s[0], &u, &s[t], EF_FAPGEN_ALIGN_SIMILARITY), 0);
        free(s);
        free(fr);
    }
    for (int id = 1; id <= 200; id++) {
        char a[1024], b[1024];
        snprintf(a, sizeof a, "%s/faces/frl-london/neutral/%03d_03.tem", d, id);
        snprintf(b, sizeof b, "%s/faces/frl-london/smiling-dlib68/%03d_08.pts", d, id);
        if (!ef_is_file(a) || !ef_is_file(b)) continue;
        EfShape ns, ss;
        EfFapu u;
        assert_int_equal(ef_tem_read_ibug68(a, &ns), 0);
        assert_int_equal(ef_pts_read(b, &ss), 0);
        assert_int_equal(ef_fapgen_fapu(&ns, &u), 0);
        assert_int_equal(ef_fapgen_rows_add_frame(&london, &ns, &u, &ss, EF_FAPGEN_ALIGN_SIMILARITY), 0);
    }
    EfFapMap *m = ef_fapmap_train(rows.n, rows.fap12, rows.disp, 1e-3);
    assert_non_null(m);
    double me, mx, be, bx, le, lx, lbe, lbx;
    ef_fapgen_map_error(m, &rows, &me, &mx);
    ef_fapgen_map_error(NULL, &rows, &be, &bx);
    ef_fapgen_map_error(m, &london, &le, &lx);
    ef_fapgen_map_error(NULL, &london, &lbe, &lbx);
    fprintf(stderr,
            "fapmap on %d video frames: training error %.4f (max %.4f) vs neutral %.4f; on %d London pairs (held out) %.4f vs "
            "neutral %.4f\n",
            rows.n, me, mx, be, london.n, le, lbe);
    assert_true(me < 0.025);
    assert_true(me < 0.5 * be);
    assert_true(le < lbe);
    ef_fapmap_free(m);
    ef_fapgen_rows_free(&rows);
    ef_fapgen_rows_free(&london);
}

/* Similarity vs affine head-motion removal, measured by the leave-one-out error of the
 * stable points (docs/fapgen.md). Prints the numbers; checks both are small. */
static void test_align_models_on_real_data(void **state)
{
    EF_TEST_REQUIRE_DATA(d);
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/video/single_face.dlib68", d);
    EfShape *s;
    int *fr, n;
    assert_int_equal(ef_fapgen_load_landmarks(dir, &s, &fr, &n), 0);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&s[0], &u), 0);
    double l[3] = {0};
    for (int t = 1; t < n; t++)
        for (int mode = 0; mode < 3; mode++) {
            double r, lo;
            assert_int_equal(ef_fapgen_align_residual(&s[t], &s[0], (EfFapgenAlign)mode, &r, &lo), 0);
            l[mode] += lo / (n - 1) / (u.unit[EF_FAPU_ES] * 1024);
        }
    fprintf(stderr, "single_face stable-point LOO error / ES0: similarity %.4f affine %.4f none %.4f\n", l[0], l[1], l[2]);
    assert_true(l[0] < 0.05 && l[1] < 0.05);
    assert_true(l[0] < l[2] && l[1] < l[2]);
    free(s);
    free(fr);
}

/* Independent linear interpolation with held ends (the expected trace value at time x). */
static double lerp_held(const EfTrace *t, const double *v, double x)
{
    if (x <= t->time[0]) return v[0];
    for (int i = 1; i < t->n; i++)
        if (x <= t->time[i]) {
            double w = (x - t->time[i - 1]) / (t->time[i] - t->time[i - 1]);
            return v[i - 1] + w * (v[i] - v[i - 1]);
        }
    return v[t->n - 1];
}

/* fapgen --lag/--fuse on a 30 s sequence whose face follows a latent expression (an
 * expression every 3 s, of varying size) and three raters who trace it late by 0.6, 1.8 and
 * 3.2 s (the third noisy): each lag is found against the sequence's own FAP intensity within
 * one frame, the bad rater weighs least, obs.csv's E is the lag-corrected EWE, obs.fusion
 * records it; --lag none --fuse mean gives the plain mean of the raw traces. */
static double latent_k(double t)
{
    double k = 0;
    for (int i = 0; i < 10; i++) {
        const double c = 1.5 + 3.0 * i + 0.7 * sin(i * 1.7), w = 0.5 + 0.25 * (i % 3), u = (t - c) / w;
        k += (0.5 + 0.5 * ((i * 7) % 5) / 4.0) * exp(-0.5 * u * u);
    }
    return k;
}

static void test_corpus_lag_and_fusion(void **state)
{
    (void)state;
    static char root[700];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-lag"));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    const int n = 750; /* 30 s at 25 fps */
    ef_test_corpus_put(c, "L", "happy", "train", n);
    assert_int_equal(ef_corpus_make_seq_dirs(c, "L"), 0);
    assert_int_equal(ef_corpus_save(c), 0);
    char path[1024];
    EfShape nf, ex;
    Expect exs[32];
    int nex;
    ef_test_make_face(&nf);
    make_expression(&ex, exs, &nex);
    for (int f = 1; f <= n; f++) {
        const double k = latent_k((f - 1) / 25.0);
        EfShape s;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            s.x[i] = nf.x[i] + k * (ex.x[i] - nf.x[i]);
            s.y[i] = nf.y[i] + k * (ex.y[i] - nf.y[i]);
        }
        snprintf(path, sizeof path, "%s/seq/L/landmarks/%06d.pts", root, f);
        assert_int_equal(ef_pts_write(path, &s), 0);
    }
    const double lags[3] = {0.6, 1.8, 3.2};
    const char *names[3] = {"ann", "ben", "cat"};
    uint64_t rs = 5;
    EfTrace *tr[3];
    for (int j = 0; j < 3; j++) {
        tr[j] = ef_trace_new(n);
        for (int f = 0; f < n; f++) {
            const double k = latent_k(f / 25.0 - lags[j]);
            const double noise = j == 2 ? 0.25 * ef_rng_normal(&rs) : 0.02 * ef_rng_normal(&rs);
            tr[j]->frame[f] = f + 1;
            tr[j]->time[f] = f / 25.0;
            tr[j]->e[f] = fmin(1, fmax(-1, 0.8 * k + noise));
            tr[j]->a[f] = fmin(1, fmax(-1, 0.4 * k + 0.5 * noise));
        }
        snprintf(path, sizeof path, "%s/seq/L/trace.%s.csv", root, names[j]);
        assert_int_equal(ef_trace_write(path, tr[j]), 0);
    }
    EfFapgenOptions o;
    options_2d(&o);
    o.traces.fuse = EF_RATERS_FUSE_EWE; /* the default */
    EfFapgenSeqResult r;
    assert_int_equal(ef_fapgen_corpus_seq(c, "L", &o, &r), 0);
    assert_int_equal(r.wrote_obs, 1);
    assert_int_equal(r.n_raters, 3);
    assert_non_null(strstr(r.fusion, "fuse=ewe lag=auto (face)"));
    EfRatersRecord rec;
    snprintf(path, sizeof path, "%s/seq/L/obs.fusion", root);
    assert_int_equal(ef_raters_record_read(path, &rec), 0);
    assert_int_equal(rec.lag_used, EF_RATERS_LAG_FACE);
    assert_int_equal(rec.k, 3);
    for (int j = 0; j < 3; j++) {
        assert_string_equal(rec.name[j], names[j]);
        if (fabs(rec.lag_s[j] - lags[j]) > 1.0 / 25 + 1e-6) fail_msg("%s: lag %.3f s, true %.3f s", names[j], rec.lag_s[j], lags[j]);
    }
    assert_true(rec.weight[2][0] < rec.weight[0][0] && rec.weight[2][0] < rec.weight[1][0]);
    /* obs.csv's E: the raters' E at t + their lag, EWE-weighted (the three are defined at every
     * frame but the last 3.2 s of cat's, where the others carry it) */
    EfObs *obs = NULL;
    snprintf(path, sizeof path, "%s/seq/L/obs.csv", root);
    assert_int_equal(ef_obs_read(path, &obs), 0);
    assert_int_equal(obs->n, n);
    for (int t = 100; t < 600; t += 37) {
        double s = 0, sw = 0;
        for (int j = 0; j < 3; j++) {
            const double x = t / 25.0 + rec.lag_s[j], u = x * 25.0;
            const int i = (int)floor(u);
            const double v = tr[j]->e[i] + (u - i) * (tr[j]->e[i + 1] - tr[j]->e[i]);
            s += rec.weight[j][0] * v;
            sw += rec.weight[j][0];
        }
        assert_true(fabs(obs->x[t * EF_OBS_DIM] - s / sw) < 1e-5); /* the record has 6 decimals */
    }
    ef_obs_free(obs);
    /* --lag none --fuse mean: the plain mean as traced */
    o.traces.fuse = EF_RATERS_FUSE_MEAN;
    o.traces.lag = EF_RATERS_LAG_NONE;
    assert_int_equal(ef_fapgen_corpus_seq(c, "L", &o, &r), 0);
    assert_non_null(strstr(r.fusion, "fuse=mean lag=none (none)"));
    assert_int_equal(ef_obs_read(path, &obs), 0);
    for (int t = 0; t < n; t += 41) {
        const double want = (tr[0]->e[t] + tr[1]->e[t] + tr[2]->e[t]) / 3;
        assert_true(fabs(obs->x[t * EF_OBS_DIM] - want) < 1e-9);
    }
    ef_obs_free(obs);
    /* a trace gone: obs.csv and obs.fusion removed together */
    o.rater = "nobody";
    assert_int_equal(ef_fapgen_corpus_seq(c, "L", &o, &r), 0);
    assert_false(ef_is_file(path));
    snprintf(path, sizeof path, "%s/seq/L/obs.fusion", root);
    assert_false(ef_is_file(path));
    for (int j = 0; j < 3; j++) ef_trace_free(tr[j]);
    ef_corpus_free(c);
    ef_remove_tree(root);
}

/* End to end on real data: the single_face dlib track (30 fps) as a corpus sequence, and the
 * two CARMA raters' 1 Hz ratings (another clip, used here only as two real traces at another
 * rate) as trace.AP.csv and trace.JG.csv: emofap fapgen --fuse mean writes 72 obs rows whose E
 * is the mean of the two raters interpolated at each frame's time (2.4 s: no lag). */
static void test_real_corpus_end_to_end(void **state)
{
    EF_TEST_REQUIRE_DATA(d);
    char root[700], path[1200], target[1200], err[4096];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-real"));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    ef_test_corpus_put(c, "single_face", "happy", "test", 72);
    assert_int_equal(ef_corpus_save(c), 0);
    snprintf(path, sizeof path, "%s/seq/single_face", root);
    assert_int_equal(ef_mkdirs(path), 0);
    snprintf(path, sizeof path, "%s/seq/single_face/landmarks", root);
    snprintf(target, sizeof target, "%s/video/single_face.dlib68", d);
    assert_int_equal(symlink(target, path), 0);
    snprintf(path, sizeof path, "%s/seq/single_face/meta.txt", root);
    ef_test_write(path, "fps=30\n");
    const char *raters[2] = {"AP", "JG"};
    EfTrace *tr[2];
    for (int k = 0; k < 2; k++) {
        snprintf(target, sizeof target, "%s/traces/carma/2F10_08_%s.csv", d, raters[k]);
        assert_int_equal(ef_carma_import(target, NULL, 1.0, &tr[k]), 0);
        snprintf(path, sizeof path, "%s/seq/single_face/trace.%s.csv", root, raters[k]);
        assert_int_equal(ef_trace_write(path, tr[k]), 0);
    }
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --filter median3 --fuse mean > /dev/null", root), 0);
    EfObs *o = NULL;
    snprintf(path, sizeof path, "%s/seq/single_face/obs.csv", root);
    assert_int_equal(ef_obs_read(path, &o), 0);
    assert_int_equal(o->n, 72);
    for (int t = 0; t < 72; t++) {
        double x = t / 30.0;
        double want = 0.5 * (lerp_held(tr[0], tr[0]->e, x) + lerp_held(tr[1], tr[1]->e, x));
        assert_int_equal(o->frame[t], t + 1);
        assert_true(fabs(o->x[t * EF_OBS_DIM] - want) < 1e-9);
        assert_true(fabs(o->x[t * EF_OBS_DIM + 1]) < 1e-12);
    }
    /* the smile is in the FAPs: FAP 53 and 59 (columns 9, 10) high over the last 10 frames */
    double m53 = 0, m59 = 0;
    for (int t = 62; t < 72; t++) {
        m53 += o->x[t * EF_OBS_DIM + 2 + 9] / 10;
        m59 += o->x[t * EF_OBS_DIM + 2 + 10] / 10;
    }
    assert_true(m53 > 100 && m59 > 100);
    EfFapSeq *fs = NULL;
    snprintf(path, sizeof path, "%s/seq/single_face/faps.fap", root);
    assert_int_equal(ef_fap_read(path, &fs), 0);
    assert_int_equal(fs->n_frames, 72);
    assert_true(fs->fps == 30.0);
    assert_int_equal(fs->value[71 * EF_FAP_COUNT + 52], (int)lround(o->x[71 * EF_OBS_DIM + 2 + 9])); /* .fap = rounded obs */
    ef_fap_free(fs);
    ef_obs_free(o);
    ef_trace_free(tr[0]);
    ef_trace_free(tr[1]);
    ef_corpus_free(c);
}

/* ---- the neutral frame (issue 21 item 2; fapgen/neutral.h) ---- */

/* Frame f (1-based) of a 60-frame clip at 25 fps: eyes closed in frames 1-8 (downcast), mouth
 * open in 9-12, then the neutral face with a smile growing from frame 13 on (closed mouth),
 * each frame in its own 2-D pose. */
static void neutral_clip_frame(int f, EfShape *out)
{
    EfShape s;
    ef_test_make_face(&s);
    if (f <= 8) {
        const int up[4] = {37, 38, 43, 44}, lo[4] = {41, 40, 47, 46};
        for (int j = 0; j < 4; j++) {
            const double m = 0.5 * (s.y[up[j]] + s.y[lo[j]]) + 4;
            s.y[up[j]] = m - 0.4;
            s.y[lo[j]] = m + 0.4;
        }
    } else if (f <= 12) {
        for (int i = 55; i <= 59; i++) s.y[i] += 15;
        for (int i = 65; i <= 67; i++) s.y[i] += 15;
    } else {
        const double k = (f - 13) / 47.0; /* the smile: corners out and up */
        s.x[48] -= 8 * k, s.y[48] -= 6 * k, s.x[60] -= 6 * k, s.y[60] -= 5 * k;
        s.x[54] += 8 * k, s.y[54] -= 6 * k, s.x[64] += 6 * k, s.y[64] -= 5 * k;
    }
    transform(&s, 0.01 * (f % 7) - 0.03, 2.0 + 0.01 * (f % 5), 0, 320 + f % 3, 240 - f % 4, out);
}

static void test_neutral_choice(void **state)
{
    (void)state;
    /* the features against a direct computation on the test face: eye width 30, lids 12 apart
     * (aspect ratio 0.4); inner lips 3 apart, mouth 50 wide (0.06) */
    EfShape face;
    ef_test_make_face(&face);
    double eye, mouth;
    ef_fapgen_neutral_features(&face, &eye, &mouth);
    assert_true(fabs(eye - 12.0 / 30.0) < 1e-12 && fabs(mouth - 3.0 / 50.0) < 1e-12);
    enum { N = 60 };
    EfShape sh[N];
    int fr[N];
    for (int t = 0; t < N; t++) {
        neutral_clip_frame(t + 1, &sh[t]);
        fr[t] = t + 1;
    }
    EfFapgenNeutral nt;
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, N, NULL, 25.0, 5, &nt), 0);
    fprintf(stderr, "neutral: %s\n", nt.text);
    /* not a closed-eye or open-mouth frame, and the least smile: the first open frames */
    assert_int_equal(nt.n_idx, 5);
    for (int j = 0; j < 5; j++) assert_true(nt.idx[j] >= 12 && nt.idx[j] <= 17);
    assert_int_equal(nt.n_eyes, 8);
    assert_int_equal(nt.n_mouth, 4);
    assert_non_null(strstr(nt.text, "eyes open, mouth closed"));
    /* the eyelid FAPs against it: 0 on the open frames; against the first frames' median (the
     * earlier default) they are off by the whole lid height on every open frame */
    double *v = malloc(sizeof *v * N * EF_FAP_COUNT);
    assert_non_null(v);
    assert_int_equal(ef_fapgen_sequence_neutral(sh, N, nt.idx, nt.n_idx, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    for (int t = 12; t < N; t++) assert_true(fabs(v[t * EF_FAP_COUNT + 18]) < 1 && fabs(v[t * EF_FAP_COUNT + 19]) < 1);
    assert_int_equal(ef_fapgen_sequence_ex(sh, N, 0, 5, EF_FAPGEN_ALIGN_SIMILARITY, EF_FAPGEN_FILTER_NONE, v), 0);
    assert_true(fabs(v[20 * EF_FAP_COUNT + 18]) > 100);
    free(v);
    /* occluded mouth points in frames 13-20: those are not candidates */
    unsigned char *occ = calloc((size_t)N * EF_SHAPE_N, 1);
    assert_non_null(occ);
    for (int t = 12; t < 20; t++) occ[(size_t)t * EF_SHAPE_N + 62] = 1;
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, N, occ, 25.0, 1, &nt), 0);
    assert_true(nt.idx[0] >= 20 && nt.n_occluded == 8);
    free(occ);
    /* none among the first 50: the stretch after them; none at all: refused, saying why */
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, 12, NULL, 25.0, 5, &nt), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "no frame qualifies"));
    assert_non_null(strstr(ef_error_message(), "eyes not open in 8, mouth open in 4"));
    assert_non_null(strstr(ef_error_message(), "--neutral N"));
    EfShape late[N];
    for (int t = 0; t < N; t++) late[t] = sh[t < 52 ? t % 8 : t]; /* eyes closed up to frame 52 */
    assert_int_equal(ef_fapgen_neutral_choose(late, fr, N, NULL, 25.0, 3, &nt), 0);
    assert_true(nt.idx[0] >= 52);
    assert_non_null(strstr(nt.text, "none of the first 50 qualifies"));
    assert_int_equal(ef_fapgen_neutral_choose(sh, fr, N, NULL, 25.0, 0, &nt), EF_ERR_RANGE);

    /* the corpus: chosen by default (said in the result), the frame marked in meta.txt, a bad
     * mark named by file:line, a failed run leaves faps.fap marked stale (info shows it) */
    char root[700], path[1200], err[4096];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-neutral"));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    ef_test_corpus_put(c, "n", "happy", "train", N);
    assert_int_equal(ef_corpus_save(c), 0);
    assert_int_equal(ef_corpus_make_seq_dirs(c, "n"), 0);
    for (int t = 0; t < N; t++) {
        snprintf(path, sizeof path, "%s/seq/n/landmarks/%06d.pts", root, t + 1);
        assert_int_equal(ef_pts_write(path, &sh[t]), 0);
    }
    snprintf(path, sizeof path, "%s/seq/n/meta.txt", root);
    ef_test_write(path, "fps=25\nsource=/x/y.mp4\n");
    EfFapgenOptions o;
    EfFapgenSeqResult r;
    ef_fapgen_options_default(&o);
    o.align = EF_FAPGEN_ALIGN_SIMILARITY;
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    assert_true(r.neutral_frame >= 13 && r.neutral_frame <= 18);
    assert_non_null(strstr(r.neutral, "least expression"));
    assert_int_equal(ef_corpus_seq_set_meta(c, "n", "neutral", "30"), 0);
    assert_true(ef_corpus_seq_fps(c, "n") == 25.0); /* the other lines kept */
    char val[64];
    assert_int_equal(ef_corpus_seq_meta(c, "n", "source", val, sizeof val, NULL, 0, NULL), 1);
    assert_string_equal(val, "/x/y.mp4");
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    assert_int_equal(r.neutral_frame, 30);
    assert_string_equal(r.neutral, "frame 30 (marked in meta.txt)");
    o.neutral_frame = 14; /* --neutral N wins over the mark */
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    assert_int_equal(r.neutral_frame, 14);
    o.neutral_frame = 0;
    assert_int_equal(ef_corpus_seq_set_meta(c, "n", "neutral", "x1"), 0);
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "meta.txt:3: neutral=x1"));
    snprintf(path, sizeof path, "%s/seq/n/%s", root, EF_CORPUS_FAPS_STALE);
    assert_true(ef_is_file(path));
    assert_int_equal(ef_test_emofap(err, sizeof err, "info %s > %s/info.txt", root, root), 0);
    snprintf(path, sizeof path, "%s/info.txt", root);
    char *info = ef_read_file(path, 1 << 20, NULL);
    assert_non_null(info);
    assert_non_null(strstr(info, "  stale "));
    free(info);
    assert_int_equal(ef_corpus_seq_set_meta(c, "n", "neutral", NULL), 0); /* unmarked: chosen again */
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), 0);
    snprintf(path, sizeof path, "%s/seq/n/%s", root, EF_CORPUS_FAPS_STALE);
    assert_false(ef_is_file(path));
    o.neutral_frame = 999; /* a bad --neutral on inputs faps.fap reflects: an error, not stale */
    assert_int_equal(ef_fapgen_corpus_seq(c, "n", &o, &r), EF_ERR_NOTFOUND);
    assert_false(ef_is_file(path));
    o.neutral_frame = 0;
    /* the command says which neutral, and refuses a clip with no possible neutral (exit 2) */
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s --align similarity > %s/out.txt", root, root), 0);
    snprintf(path, sizeof path, "%s/out.txt", root);
    info = ef_read_file(path, 1 << 20, NULL);
    assert_non_null(info);
    assert_non_null(strstr(info, "fapgen: n: neutral frame "));
    free(info);
    for (int t = 12; t < N; t++) {
        snprintf(path, sizeof path, "%s/seq/n/landmarks/%06d.pts", root, t + 1);
        assert_int_equal(ef_pts_write(path, &sh[t % 8]), 0);
    }
    assert_int_equal(ef_test_emofap(err, sizeof err, "fapgen %s > /dev/null", root), 2);
    assert_non_null(strstr(err, "no frame qualifies as the neutral face"));
    ef_corpus_free(c);
}

/* Landmark frames with a gap (1, 2, 4): faps.fap has frames 1..4, frame 3 repeating frame 2;
 * obs.csv has the three landmark frames. */
static void test_landmark_gap(void **state)
{
    (void)state;
    char root[700], path[1200];
    snprintf(root, sizeof root, "%s/corpus", ef_test_tmpdir("fapgen-gap"));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    ef_test_corpus_put(c, "g", "happy", "train", 4);
    assert_int_equal(ef_corpus_save(c), 0);
    assert_int_equal(ef_corpus_make_seq_dirs(c, "g"), 0);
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

/* The committed default map (sample_data/models/default.fapmap) reads, and a smile (FAP 53
 * and 59 positive) moves both mouth corners outwards and up on another face; an open jaw
 * moves the chin and the jaw beside it down. */
static void test_default_map(void **state)
{
    (void)state;
    EfFapMap *m = NULL;
    assert_int_equal(ef_fapmap_read(EF_SOURCE_DIR "/sample_data/models/default.fapmap", &m), 0);
    assert_true(ef_fapmap_train_frames(m) > 1000);
    EfShape f, n, out;
    ef_test_make_face(&f);
    transform(&f, 0.15, 3.0, 0, 300, 250, &n);
    EfFapu u;
    assert_int_equal(ef_fapgen_fapu(&n, &u), 0);
    double smile[12] = {0}, jaw[12] = {0};
    smile[9] = 200;  /* FAP 53 */
    smile[10] = 250; /* FAP 59 */
    jaw[0] = 300;    /* FAP 3 */
    double d[EF_FAPMAP_NOUT];
    assert_int_equal(ef_fapmap_apply(m, &n, smile, &out), 0);
    ef_fapgen_to_canonical(&n, &u, &out, d);
    fprintf(stderr, "default map, smile: 54 (%.0f, %.0f) 48 (%.0f, %.0f) in FAPU\n", d[2 * 54], d[2 * 54 + 1], d[2 * 48],
            d[2 * 48 + 1]);
    assert_true(d[2 * 54] > 100 && d[2 * 54 + 1] < -100); /* subject's left corner: out (+x) and up */
    assert_true(d[2 * 48] < -50 && d[2 * 48 + 1] < -50);  /* right corner follows: out (-x) and up */
    assert_int_equal(ef_fapmap_apply(m, &n, jaw, &out), 0);
    ef_fapgen_to_canonical(&n, &u, &out, d);
    assert_true(d[2 * 8 + 1] > 200);
    assert_true(d[2 * 7 + 1] > 100 && d[2 * 9 + 1] > 100); /* the jaw next to the chin follows */
    /* made with --mirror --regions (make_default_fapmap.sh): symmetric, and the jaw line moves
     * with FAP 3 alone (anger at twice its amplitude swung the jaw to one side before) */
    for (int k = 0; k < 12; k++)
        for (int p = 0; p < EF_SHAPE_N; p++) {
            const int q = ef_shape_mirror(p);
            assert_true(fabs(ef_fapmap_coef(m, k, 2 * p) + ef_fapmap_coef(m, k, 2 * q)) < 1e-12);
            assert_true(fabs(ef_fapmap_coef(m, k, 2 * p + 1) - ef_fapmap_coef(m, k, 2 * q + 1)) < 1e-12);
            if (p <= 16 && k != 0) assert_true(ef_fapmap_coef(m, k, 2 * p) == 0 && ef_fapmap_coef(m, k, 2 * p + 1) == 0);
        }
    ef_fapmap_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fapu_matches_face_geometry),
        cmocka_unit_test(test_faps_exact_under_similarity_head_motion),
        cmocka_unit_test(test_affine_removes_shear_similarity_does_not),
        cmocka_unit_test(test_mpeg4_signs),
        cmocka_unit_test(test_fap_table_is_consistent),
        cmocka_unit_test(test_filters),
        cmocka_unit_test(test_fapmap_recovers_a_linear_truth),
        cmocka_unit_test(test_fapmap_file_round_trip_and_errors),
        cmocka_unit_test(test_default_map),
        cmocka_unit_test(test_landmark_gap),
        cmocka_unit_test(test_corpus_lag_and_fusion),
        cmocka_unit_test(test_real_corpus_end_to_end),
        cmocka_unit_test(test_corpus_driver),
        cmocka_unit_test(test_occluded_points_make_faps_missing),
        cmocka_unit_test(test_cli_fapgen_and_fapmap),
        cmocka_unit_test(test_london_smiles_give_positive_53_and_59),
        cmocka_unit_test(test_video_smile_onset),
        cmocka_unit_test(test_fapmap_on_real_video),
        cmocka_unit_test(test_align_models_on_real_data),
        cmocka_unit_test(test_pose_closed_form),
        cmocka_unit_test(test_pose3d_faps_exact_under_3d_head_motion),
        cmocka_unit_test(test_median_neutral_resists_one_bad_frame),
        cmocka_unit_test(test_neutral_choice),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
