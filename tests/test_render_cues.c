/* The renderer's action-unit cues for the mouth (synth/render_lips.c) on
 * real London faces: AU 10 raises the upper lip as a whole (not the maps' tent at FAP 51), AU 20
 * stretches the lips thin, AU 23/24 press them along the lip line; none moves a point that
 * defines one of the 12 FAPs (fapgen measures the same FAPs), a smile is left as the map draws
 * it, and zero FAPs give the neutral shape exactly (the renderer's neutral byte for byte is
 * tests/test_render.c's). */
#include "tests/testutil.h"

#include <math.h>

#include "core/shape.h"
#include "core/tem.h"
#include "fapgen/fapgen.h"
#include "fapgen/fapmap.h"
#include "synth/render.h"

/* London face id's manual neutral points (68) and their FAPU; 0 when the face is not in the data */
static int london_points(const char *data, int id, EfShape *pts, EfFapu *fu)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/faces/frl-london/neutral/%03d_03.tem", data, id);
    if (ef_tem_read_ibug68(path, pts) != 0) return 0;
    assert_int_equal(ef_fapgen_fapu(pts, fu), 0);
    return 1;
}

static EfFapMap *default_map(void)
{
    EfFapMap *map = NULL;
    assert_int_equal(ef_fapmap_read(EF_SOURCE_DIR "/sample_data/models/default.fapmap", &map), 0);
    return map;
}

/* A check of one London face: the learned map, the face's neutral points and FAPU, its id. */
typedef struct {
    void (*check)(const EfFapMap *map, const EfShape *n, const EfFapu *fu, int id);
} FaceCheck;

/* The test of every FaceCheck (its cmocka state): the check on the first 6 London faces of the
 * data (ids 1..10). */
static void on_six_faces(void **state)
{
    const FaceCheck *fc = *state;
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    int tested = 0;
    for (int id = 1; id <= 10 && tested < 6; id++) {
        EfShape n;
        EfFapu fu;
        if (!london_points(data, id, &n, &fu)) continue;
        fc->check(map, &n, &fu, id);
        tested++;
    }
    assert_true(tested >= 6);
    ef_fapmap_free(map);
}

/* the raise of point p (pixels, up the face) from n to s */
static double rise(const EfShape *n, const EfShape *s, const EfFapu *fu, int p)
{
    return -((s->x[p] - n->x[p]) * -fu->uy + (s->y[p] - n->y[p]) * fu->ux);
}

/* the 12 FAPs fapgen measures on s */
static void measure12(const EfShape *n, const EfFapu *fu, const EfShape *s, double got[12])
{
    double v[EF_FAP_COUNT];
    assert_int_equal(ef_fapgen_frame(n, fu, s, EF_FAPGEN_ALIGN_SIMILARITY, v, NULL), 0);
    ef_fapgen_select12(v, got);
}

/* fapgen measures the same 12 FAPs on a and b (to 1e-6 FAPU) */
static void assert_same_faps(const EfShape *n, const EfFapu *fu, const EfShape *a, const EfShape *b)
{
    double fa[12], fb[12];
    measure12(n, fu, a, fa);
    measure12(n, fu, b, fb);
    for (int k = 0; k < 12; k++) assert_true(fabs(fa[k] - fb[k]) < 1e-6);
}

/* f drawn by the learned map alone (plain) and by the renderer's FAPs -> points (drawn) */
static void map_and_draw(const EfFapMap *map, const EfShape *n, const double f[12], EfShape *plain, EfShape *drawn)
{
    assert_int_equal(ef_fapmap_apply(map, n, f, plain), 0);
    assert_int_equal(ef_synth_fap_to_shape(map, n, f, drawn), 0);
}

/* every point but the jaw line's 0..16 (not 8, FAP 3's own point): a dropped jaw's outline is
 * the renderer's hinge rule (render.c jaw_hinge; test_render's test_jaw_drops_on_its_hinge) */
static void assert_same_points(const EfShape *a, const EfShape *b)
{
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (i > 16 || i == 8) assert_true(a->x[i] == b->x[i] && a->y[i] == b->y[i]);
}

/* the red of both lips: mean distance (pixels, along the face's down axis) between each of the
 * 6 outer/inner pairs facing each other */
static double lip_red(const EfShape *s, const EfFapu *fu)
{
    static const int pairs[6][2] = {{50, 61}, {51, 62}, {52, 63}, {58, 67}, {57, 66}, {56, 65}};
    double t = 0;
    for (int k = 0; k < 6; k++) {
        const int o = pairs[k][0], i = pairs[k][1];
        t += fabs((s->x[i] - s->x[o]) * -fu->uy + (s->y[i] - s->y[o]) * fu->ux) / 6;
    }
    return t;
}

/* AU 10 (FAP 51 raised, nose wings pulled: disgust's upper lip): with the learned map the lip's
 * neighbours of 51 rise less than 0.7 of it (the tent); drawn, 50/52 rise at least 0.9 of it and
 * 49/53 at least 0.65, with the direct map too; the 12 FAPs fapgen measures are the map's; zero
 * FAPs are the neutral; a smile (the corners raised) is drawn exactly as the map draws it. */
static void check_upper_lip(const EfFapMap *map, const EfShape *n, const EfFapu *fu, int id)
{
    EfShape tent, drawn;
    double f[12] = {0};
    f[7] = -466, f[8] = -200, f[10] = -200, f[11] = 180; /* FAP 51 52 59 61 */
    for (int m = 0; m < 2; m++) {
        const EfFapMap *mp = m ? NULL : map;
        assert_int_equal(ef_synth_fap_to_shape(mp, n, f, &drawn), 0);
        const double r51 = rise(n, &drawn, fu, 51);
        assert_true(r51 > 2);
        if (!m) {
            assert_int_equal(ef_fapmap_apply(map, n, f, &tent), 0);
            assert_true(rise(n, &tent, fu, 50) < 0.7 * rise(n, &tent, fu, 51));
            assert_same_faps(n, fu, &tent, &drawn);
        }
        fprintf(stderr, "London %03d %s map: 51 up %.1f px, 50/52 %.2f %.2f, 49/53 %.2f %.2f of it\n", id,
                m ? "direct" : "learned", r51, rise(n, &drawn, fu, 50) / r51, rise(n, &drawn, fu, 52) / r51,
                rise(n, &drawn, fu, 49) / r51, rise(n, &drawn, fu, 53) / r51);
        assert_true(rise(n, &drawn, fu, 50) >= 0.9 * r51 && rise(n, &drawn, fu, 52) >= 0.9 * r51);
        assert_true(rise(n, &drawn, fu, 49) >= 0.65 * r51 && rise(n, &drawn, fu, 53) >= 0.65 * r51);
    }
    /* zero FAPs: the neutral, every point, with both maps */
    const double zero[12] = {0};
    for (int m = 0; m < 2; m++) {
        assert_int_equal(ef_synth_fap_to_shape(m ? NULL : map, n, zero, &drawn), 0);
        assert_same_points(&drawn, n);
    }
    /* a smile: the map's shape, every point but the jaw line (its FAP 3 drops the jaw) */
    const double smile[12] = {252.5, 355, -79, -30, -56.5, -70.5, -11.5, -291, -406.5, 274.5, 423.5, 73};
    map_and_draw(map, n, smile, &tent, &drawn);
    assert_same_points(&drawn, &tent);
}

/* AU 20 (the corners pulled out and down, the jaw dropped: fear's mouth): the lips' red at most
 * 0.75 of what the learned map draws, the opening wider, the 12 FAPs the map's; without the
 * stretch (FAP 53 = 0) nothing is thinned. */
static void check_stretched_lips(const EfFapMap *map, const EfShape *n, const EfFapu *fu, int id)
{
    EfShape plain, drawn;
    const double fear[12] = {388, -422, 60.25, 149, -2.75, 58.8, 80, -102.1, -529, 274.5, -209, 0};
    map_and_draw(map, n, fear, &plain, &drawn);
    const double t0 = lip_red(&plain, fu), t1 = lip_red(&drawn, fu);
    const double o0 = rise(n, &plain, fu, 62) - rise(n, &plain, fu, 66);
    const double o1 = rise(n, &drawn, fu, 62) - rise(n, &drawn, fu, 66);
    fprintf(stderr, "London %03d fear: lip red %.1f -> %.1f px, opening %.1f -> %.1f px\n", id, t0, t1, o0, o1);
    assert_true(t1 <= 0.75 * t0);
    assert_true(o1 > o0 + 1);
    assert_same_faps(n, fu, &plain, &drawn);
    /* the same mouth without the stretch: the lips' red as the map draws it */
    double nostretch[12];
    for (int k = 0; k < 12; k++) nostretch[k] = fear[k];
    nostretch[7] = 0, nostretch[9] = 0; /* no AU 10, no AU 20 */
    map_and_draw(map, n, nostretch, &plain, &drawn);
    assert_true(fabs(lip_red(&plain, fu) - lip_red(&drawn, fu)) < 1e-9);
}

/* AU 23/24 (the corners drawn in, the lower lip pushed up with the jaw closed: anger's pressed
 * lips): the lips meet near the neutral's lip line (the middle of the inner lips rises at most
 * 0.4 of what the map gives it: no inverted U), the lower lip's red at most 0.75 of the map's,
 * the 12 FAPs the map's; the same lower lip without the corners drawn in (AU 17 alone,
 * sadness's pout) is drawn exactly as the map draws it. */
static void check_pressed_lips(const EfFapMap *map, const EfShape *n, const EfFapu *fu, int id)
{
    EfShape plain, drawn;
    const double anger[12] = {0, -317.5, 241, -135, -198.75, -132.5, 80, -80.5, 311, -100, 0, 0};
    map_and_draw(map, n, anger, &plain, &drawn);
    const double line0 = 0.5 * (rise(n, &plain, fu, 62) + rise(n, &plain, fu, 66));
    const double line1 = 0.5 * (rise(n, &drawn, fu, 62) + rise(n, &drawn, fu, 66));
    /* the lower lip's red in the middle: 66 (inner) to 57 (outer) down the face */
    const double lo0 = (plain.x[57] - plain.x[66]) * -fu->uy + (plain.y[57] - plain.y[66]) * fu->ux;
    const double lo1 = (drawn.x[57] - drawn.x[66]) * -fu->uy + (drawn.y[57] - drawn.y[66]) * fu->ux;
    fprintf(stderr, "London %03d anger: lip line up %.1f -> %.1f px, lower lip red %.1f -> %.1f px\n", id, line0, line1, lo0,
            lo1);
    assert_true(line0 > 2 && line1 <= 0.4 * line0);
    assert_true(fabs(lo1) <= 0.75 * fabs(lo0));
    assert_same_faps(n, fu, &plain, &drawn);
    const double pout[12] = {0, 150, 0, 149, -79.5, -106, 40, 0, 311, 0, -250, 0};
    map_and_draw(map, n, pout, &plain, &drawn);
    assert_same_points(&drawn, &plain);
}

static const FaceCheck k_upper_lip = {check_upper_lip}, k_stretched = {check_stretched_lips},
                       k_pressed = {check_pressed_lips};

int main(void)
{
    /* each a FaceCheck run by on_six_faces, named after what it shows */
    const struct CMUnitTest tests[] = {
        {"test_upper_lip_rises_as_a_whole", on_six_faces, NULL, NULL, (void *)&k_upper_lip},
        {"test_stretched_lips_are_thin", on_six_faces, NULL, NULL, (void *)&k_stretched},
        {"test_pressed_lips_meet_on_the_lip_line", on_six_faces, NULL, NULL, (void *)&k_pressed},
    };
    return EF_TEST_RUN(tests, NULL, NULL);
}
