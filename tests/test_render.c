/* The renderer's plausibility guarantees (synth/render.h) on real London faces: the mouth
 * opening is painted as an interior when the lips part and not when they are closed, no
 * triangle joins the upper lip to the lower one, no triangle folds at the extreme FAP values
 * of the sample data, the same FAPs give the same pixels, and fapgen measuring the drawn
 * shape gives the FAPs back (a round trip, in FAPU). The appearance cues are in
 * test_render_appearance.c, the export in test_render_export.c. */
#include "tests/render_util.h"

#include "core/stats.h"

static int is_upper_lip(int i) { return (i >= 49 && i <= 53) || (i >= 61 && i <= 63); }
static int is_lower_lip(int i) { return (i >= 55 && i <= 59) || (i >= 65 && i <= 67); }

static double mean_luma_in_mouth(const EfImage *img, const EfShape *s)
{
    /* the lower middle of the opening (below the upper teeth): from half-way between 62 and 66
     * to 3/4 of the way, +-20 % of the mouth width */
    const double cx = 0.5 * (s->x[62] + s->x[66]), cy = 0.5 * (s->y[62] + s->y[66]);
    const double hw = 0.2 * (s->x[64] - s->x[60]), hh = 0.25 * fabs(s->y[66] - s->y[62]);
    return rect_luma(img, (int)(cx - hw), (int)(cx + hw), (int)cy, (int)(cy + hh));
}

static void test_mouth_interior_when_lips_part(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    LondonFace lf = {.data = data, .last = 12, .want = 0};
    while (london_next(&lf)) {
        /* no triangle joins the upper lip to the lower one across the opening */
        int nt;
        const int *t = ef_synth_renderer_triangles(lf.r, &nt);
        for (int k = 0; k < nt; k++) {
            int up = 0, lo = 0, inner = 0;
            for (int v = 0; v < 3; v++) {
                up += is_upper_lip(t[3 * k + v]);
                lo += is_lower_lip(t[3 * k + v]);
                inner += t[3 * k + v] >= 60 && t[3 * k + v] < 68;
            }
            assert_false(up && lo);
            assert_true(inner < 3);
        }
        EfImage *out = lf.out;
        EfSynthRenderStats st;
        /* closed: zero FAPs reproduce the neutral exactly, no interior painted */
        const double zero[12] = {0};
        assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, zero, out, NULL), 0);
        ef_synth_renderer_stats(lf.r, &st);
        assert_int_equal(st.mouth_pixels, 0);
        assert_memory_equal(ef_image_u8(out), ef_image_u8(lf.img), (size_t)lf.img->width * lf.img->height * 3);
        /* open: jaw and both mid lips apart (FAP 3 open_jaw, 51 down = -, 52 up = +) */
        double open[12] = {0};
        open[0] = 300, open[7] = -250, open[8] = -400;
        assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, open, out, NULL), 0);
        ef_synth_renderer_stats(lf.r, &st);
        const EfShape *d = ef_synth_renderer_drawn_shape(lf.r);
        /* the direct map's influence zones part the inner lips with the outer ones */
        const EfShape target = *d;
        assert_true((d->y[66] - d->y[62]) - (lf.pts.y[66] - lf.pts.y[62]) >
                    0.5 * ((d->y[57] - d->y[51]) - (lf.pts.y[57] - lf.pts.y[51])));
        assert_true(st.mouth_pixels > 20);
        const double before = mean_luma_in_mouth(lf.img, &target), after = mean_luma_in_mouth(out, &target);
        /* the opening is dark (a cavity), not the lips stretched across it */
        assert_true(after < 90);
        assert_true(after < before - 30);
        /* the same FAPs give the same pixels */
        EfImage *again = ef_image_clone(lf.img);
        assert_int_equal(ef_synth_renderer_shape(lf.r, &target, again), 0);
        assert_memory_equal(ef_image_u8(out), ef_image_u8(again), (size_t)lf.img->width * lf.img->height * 3);
        if (lf.id == 1) {
            char p[1024];
            snprintf(p, sizeof p, "%s/render_mouth_open.png", getenv("EMOFAP_TEST_OUT") ? getenv("EMOFAP_TEST_OUT") : "/tmp");
            ef_image_write(p, out);
        }
        ef_image_free(again);
    }
    assert_true(lf.tested >= 10);
}

/* FAP extremes: every FAP at the most extreme magnitude seen on real data (the smile of
 * single_face.mp4 reaches -560 on FAP 52 and ~600 on FAP 19; the simulator's apexes are
 * smaller), in each sign, alone and all together: no triangle is left folded, and where the
 * target folds nothing (and no lowered brow covers a raised lid, render_lids.c, nor is kept
 * above the eye, render_mesh.c), the drawn
 * shape is the target (fapgen gives the FAPs back). */
static void test_no_fold_at_extremes_and_round_trip(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape pts;
    EfImage *img = load_neutral(data, 3, &pts);
    assert_non_null(img);
    EfSynthRenderer *r = ef_synth_renderer_new(img, &pts);
    assert_non_null(r);
    EfImage *out = ef_image_clone(img);
    EfFapu fu;
    assert_int_equal(ef_fapgen_fapu(&pts, &fu), 0);
    int folded_targets = 0, exact = 0;
    for (int k = -1; k < 12; k++)
        for (int sign = -1; sign <= 1; sign += 2)
            for (int mag = 1; mag <= 3; mag++) {
                double f[12] = {0};
                for (int j = 0; j < 12; j++)
                    if (k < 0 || j == k) f[j] = sign * 300.0 * mag;
                EfShape s;
                assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, &s), 0);
                EfSynthRenderStats st;
                ef_synth_renderer_stats(r, &st);
                assert_int_equal(st.folded_out, 0);
                folded_targets += st.folded_in > 0;
                if (st.folded_in == 0 && st.lips_crossed == 0 && st.lids_covered == 0 && st.skin_kept == 0) {
                    /* round trip: the drawn shape measures as the FAPs asked for */
                    double v[EF_FAP_COUNT], got[12];
                    assert_int_equal(ef_fapgen_frame(&pts, &fu, ef_synth_renderer_drawn_shape(r),
                                                     EF_FAPGEN_ALIGN_SIMILARITY, v, NULL), 0);
                    ef_fapgen_select12(v, got);
                    for (int j = 0; j < 12; j++) assert_true(fabs(got[j] - f[j]) < 1e-6);
                    exact++;
                }
            }
    /* the test reaches both cases */
    assert_true(folded_targets > 0);
    assert_true(exact > 10);
    ef_image_free(out);
    ef_synth_renderer_free(r);
    ef_image_free(img);
}

/* The side-by-side original keeps its aspect: a 40x20 picture fitted into 30x30 is 30x15,
 * centred, with background rows above and below (no stretching). */
static void test_resize_fit_keeps_aspect(void **state)
{
    (void)state;
    uint8_t src[40 * 20], dst[30 * 30], tall[10 * 30];
    memset(src, 200, sizeof src);
    assert_int_equal(ef_cv_resize_fit(src, 40, 20, 1, dst, 30, 30, 7), 0);
    int rows = 0;
    for (int y = 0; y < 30; y++) {
        int content = dst[y * 30 + 15] == 200;
        rows += content;
        assert_int_equal(dst[y * 30 + 0] == 200, content); /* full width */
    }
    assert_int_equal(rows, 15);
    assert_int_equal(dst[0], 7);
    assert_int_equal(dst[29 * 30 + 29], 7);
    assert_int_equal(dst[15 * 30 + 15], 200);
    /* a wide target: pillarbox */
    assert_int_equal(ef_cv_resize_fit(src, 40, 20, 1, tall, 30, 10, 7), 0);
    int cols = 0;
    for (int x = 0; x < 30; x++) cols += tall[5 * 30 + x] == 200;
    assert_int_equal(cols, 20);
    assert_int_equal(ef_cv_resize_fit(src, 0, 20, 1, tall, 30, 10, 7), EF_ERR_RANGE);
}

/* The extreme FAP values of the real data, not round numbers: the 12 FAPs fapgen measures on
 * the dlib 68-point reference tracks of the three shared videos (frame 1 the neutral), each
 * FAP at its minimum and at its maximum over all frames (alone), every frame where some FAP
 * reaches its extreme (all 12 FAPs of that frame together), and all minima / all maxima
 * together, rendered on 12 London faces: no triangle is left folded, the inner lips never
 * cross, and the drawn shape stays within the image. */
static void test_no_fold_at_real_extremes(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    static const char *const videos[] = {"single_face", "cap12_edit", "cap13_edit2"};
    enum { MAXF = 4000 };
    double *fap = malloc(sizeof(double) * 12 * MAXF), lo[12], hi[12];
    int lo_at[12], hi_at[12], n = 0;
    for (int k = 0; k < 12; k++) lo[k] = 1e30, hi[k] = -1e30;
    for (int v = 0; v < 3; v++) {
        char path[1024];
        EfShape neutral, shape;
        snprintf(path, sizeof path, "%s/video/%s.dlib68/000001.pts", data, videos[v]);
        assert_int_equal(ef_pts_read(path, &neutral), 0);
        EfFapu fu;
        assert_int_equal(ef_fapgen_fapu(&neutral, &fu), 0);
        for (int f = 1; n < MAXF; f++) {
            snprintf(path, sizeof path, "%s/video/%s.dlib68/%06d.pts", data, videos[v], f);
            if (ef_pts_read(path, &shape) != 0) {
                ef_error_clear();
                break;
            }
            double all[EF_FAP_COUNT];
            assert_int_equal(ef_fapgen_frame(&neutral, &fu, &shape, EF_FAPGEN_ALIGN_SIMILARITY, all, NULL), 0);
            ef_fapgen_select12(all, fap + 12 * n);
            for (int k = 0; k < 12; k++) {
                if (fap[12 * n + k] < lo[k]) lo[k] = fap[12 * n + k], lo_at[k] = n;
                if (fap[12 * n + k] > hi[k]) hi[k] = fap[12 * n + k], hi_at[k] = n;
            }
            n++;
        }
    }
    fprintf(stderr, "real extremes over %d frames of 3 videos (FAPU):", n);
    for (int k = 0; k < 12; k++) fprintf(stderr, " [%.0f, %.0f]", lo[k], hi[k]);
    fprintf(stderr, "\n");
    assert_true(n > 2000);
    /* the targets: 24 single extremes, the frames holding them, all minima, all maxima */
    double targets[50][12];
    int nt = 0;
    for (int k = 0; k < 12; k++)
        for (int e = 0; e < 2; e++) {
            memset(targets[nt], 0, sizeof targets[nt]);
            targets[nt++][k] = e ? hi[k] : lo[k];
            memcpy(targets[nt++], fap + 12 * (e ? hi_at[k] : lo_at[k]), sizeof targets[0]);
        }
    memcpy(targets[nt++], lo, sizeof lo);
    memcpy(targets[nt++], hi, sizeof hi);
    int faces = 0, folded_targets = 0;
    for (int id = 1; id <= 12; id++) {
        EfShape pts;
        EfImage *img;
        EfSynthRenderer *r = london_renderer(data, id, &img, &pts);
        if (!r) continue;
        EfImage *out = ef_image_clone(img);
        for (int t = 0; t < nt; t++) {
            assert_int_equal(ef_synth_renderer_fap(r, NULL, targets[t], out, NULL), 0);
            EfSynthRenderStats st;
            ef_synth_renderer_stats(r, &st);
            assert_int_equal(st.folded_out, 0);
            folded_targets += st.folded_in > 0;
            /* independently of the renderer's stats: every triangle of the drawn mesh keeps the
             * neutral's orientation (signed area, border points fixed) */
            const EfShape *d = ef_synth_renderer_drawn_shape(r);
            int ntri;
            const int *tri = ef_synth_renderer_triangles(r, &ntri);
            for (int q = 0; q < ntri; q++) {
                double xy0[3][2], xy1[3][2];
                int border = 0;
                for (int c = 0; c < 3; c++) {
                    int vtx = tri[3 * q + c];
                    if (vtx >= EF_SHAPE_N) {
                        border = 1;
                        break;
                    }
                    xy0[c][0] = pts.x[vtx], xy0[c][1] = pts.y[vtx];
                    xy1[c][0] = d->x[vtx], xy1[c][1] = d->y[vtx];
                }
                if (border) continue;
                double a0 = (xy0[1][0] - xy0[0][0]) * (xy0[2][1] - xy0[0][1]) - (xy0[2][0] - xy0[0][0]) * (xy0[1][1] - xy0[0][1]);
                double a1 = (xy1[1][0] - xy1[0][0]) * (xy1[2][1] - xy1[0][1]) - (xy1[2][0] - xy1[0][0]) * (xy1[1][1] - xy1[0][1]);
                assert_true(a0 * a1 >= 0);
            }
            /* the inner lips do not cross further than on the neutral (lower below upper at the
             * three mid pairs) */
            static const int pairs[3][2] = {{62, 66}, {63, 65}, {61, 67}};
            for (int p = 0; p < 3; p++) {
                const int up = pairs[p][0], dn = pairs[p][1];
                const double gap = d->y[dn] - d->y[up], gap0 = pts.y[dn] - pts.y[up];
                if (gap < fmin(0, gap0) - 0.1) /* 0.1 px: the renderer measures along the face axis, this image y */
                    fprintf(stderr, "face %d target %d: inner lips %d/%d cross by %.3f px (neutral %.3f)\n", id, t, up, dn, gap, gap0);
                assert_true(gap >= fmin(0, gap0) - 0.1);
            }
            for (int p = 0; p < EF_SHAPE_N; p++) assert_true(d->x[p] > -img->width && d->x[p] < 2 * img->width);
            if (id == 1 && t >= nt - 2) { /* to look at: all minima, all maxima */
                char p[1024];
                snprintf(p, sizeof p, "%s/render_real_%s.png", getenv("EMOFAP_TEST_OUT") ? getenv("EMOFAP_TEST_OUT") : "/tmp",
                         t == nt - 1 ? "maxima" : "minima");
                ef_image_write(p, out);
            }
        }
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
        faces++;
    }
    fprintf(stderr, "real extremes: %d targets on %d London faces, %d renders had a fold to undo, 0 left\n", nt, faces, folded_targets);
    assert_true(faces >= 10);
    free(fap);
}

/* The corners of a smile (FAP 53 stretch_l_cornerlip_o = 250 MW, FAP 59 raise_l_cornerlip_o =
 * 400 MNS, their right partners mirrored, the rest 0) are drawn where the direct map puts
 * them: outward and upward by at least 70 % of the target displacement, 0 folded triangles.
 * Before the corner's influence zone carried the raise to the lips beside it (53/55 0.5 ->
 * 0.8), the corner rose above the upper lip's outer point beside it, that triangle folded and
 * unfolding pulled the corners back to 70 % or less (49 % on London face 012). On
 * single_face.mp4's own neutral (frame 1, dlib landmarks) and 12 London faces. */
static void corners_follow(EfSynthRenderer *r, const EfShape *n, EfImage *out, const char *what)
{
    double f[12] = {0};
    f[9] = 250, f[10] = 400;
    EfShape t;
    assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, &t), 0);
    EfSynthRenderStats st;
    ef_synth_renderer_stats(r, &st);
    const EfShape *d = ef_synth_renderer_drawn_shape(r);
    EfFapu fu;
    assert_int_equal(ef_fapgen_fapu(n, &fu), 0);
    for (int c = 0; c < 2; c++) {
        const int i = c ? 54 : 48;
        /* along the face axes: x toward the subject's left (image right), y down */
        const double tx = t.x[i] - n->x[i], ty = t.y[i] - n->y[i], dx = d->x[i] - n->x[i], dy = d->y[i] - n->y[i];
        const double t_out = (c ? 1 : -1) * (tx * fu.ux + ty * fu.uy), d_out = (c ? 1 : -1) * (dx * fu.ux + dy * fu.uy);
        const double t_up = -(-tx * fu.uy + ty * fu.ux), d_up = -(-dx * fu.uy + dy * fu.ux);
        if (!(t_out > 1 && t_up > 1 && d_out >= 0.7 * t_out && d_up >= 0.7 * t_up))
            fprintf(stderr, "%s corner %d: target out %.2f up %.2f px, drawn out %.2f up %.2f (folded %d)\n", what, i, t_out,
                    t_up, d_out, d_up, st.folded_in);
        assert_true(t_out > 1 && t_up > 1); /* the map moves the corners out and up */
        assert_true(d_out >= 0.7 * t_out);
        assert_true(d_up >= 0.7 * t_up);
    }
    assert_int_equal(st.folded_in, 0);
    assert_int_equal(st.folded_out, 0);
}

static void test_smile_corners_move(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    LondonFace lf = {.data = data, .single_face = 1, .last = 12};
    while (london_next(&lf)) {
        char name[64];
        snprintf(name, sizeof name, "London %03d", lf.id);
        corners_follow(lf.r, &lf.pts, lf.out, lf.id ? name : "single_face");
    }
    assert_true(lf.tested >= 1 + 10);
}

/* The width of the jaw outline 0..16 of s along the eye line (ux, uy) at height t (pixels along
 * the face's down axis (vx, vy), from the image origin). */
static double outline_width(const EfShape *s, double ux, double uy, double vx, double vy, double t)
{
    double lo = 1e300, hi = -1e300;
    for (int i = 0; i < 16; i++) {
        const double t0 = s->x[i] * vx + s->y[i] * vy, t1 = s->x[i + 1] * vx + s->y[i + 1] * vy;
        if ((t0 - t) * (t1 - t) > 0 || t0 == t1) continue;
        const double a = (t - t0) / (t1 - t0);
        const double u = (1 - a) * (s->x[i] * ux + s->y[i] * uy) + a * (s->x[i + 1] * ux + s->y[i + 1] * uy);
        lo = fmin(lo, u), hi = fmax(hi, u);
    }
    return hi > lo ? hi - lo : 0;
}

/* A dropped jaw lengthens the face and does not widen it (render.c jaw_hinge): surprise's apex
 * (the demo models' FAP 3 = 844) and twice it through the default map, on single_face and 6
 * London faces: the chin drops as the map drops it (FAP 3's point 8, so fapgen measures the
 * same FAPs), the outline above the ramus (0-2, 14-16) stays, no outline point moves sideways,
 * and the face's width at the mouth corners' height changes by at most a fifth of the chin's
 * drop (the jaw's sides lengthen below it), where the map's own FAP 3 row (the whole outline
 * down with the chin, and out) widens it by more than half the drop (single_face: 13-15 px a
 * side at row 270, the "bloated" lower face). */
static void test_jaw_drops_on_its_hinge(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    static const double surprise[12] = {844, -424, -147, 81, 176, 163, -30, -90, -1281, 24, -508, -16};
    LondonFace lf = {.data = data, .single_face = 1, .last = 6};
    while (london_next(&lf)) {
        const FaceFrame fr = face_frame(&lf.pts);
        const double iod = fr.iod, ux = fr.ux, uy = fr.uy, vx = fr.vx, vy = fr.vy;
        const double tm = 0.5 * (lf.pts.x[48] * vx + lf.pts.y[48] * vy + lf.pts.x[54] * vx + lf.pts.y[54] * vy);
        for (int k = 1; k <= 2; k++) {
            double f[12];
            for (int j = 0; j < 12; j++) f[j] = k * surprise[j];
            EfShape drawn, plain;
            assert_int_equal(ef_synth_fap_to_shape(map, &lf.pts, f, &drawn), 0);
            assert_int_equal(ef_fapmap_apply(map, &lf.pts, f, &plain), 0);
            assert_true(drawn.x[8] == plain.x[8] && drawn.y[8] == plain.y[8]);
            const double drop = (drawn.x[8] - lf.pts.x[8]) * vx + (drawn.y[8] - lf.pts.y[8]) * vy;
            assert_true(drop > 0.1 * iod);
            for (int i = 0; i <= 16; i++) {
                const double du = (drawn.x[i] - lf.pts.x[i]) * ux + (drawn.y[i] - lf.pts.y[i]) * uy;
                const double dv = (drawn.x[i] - lf.pts.x[i]) * vx + (drawn.y[i] - lf.pts.y[i]) * vy;
                assert_true(fabs(du) < 1e-6 + (i == 8 ? fabs(drop) : 0));
                if (i <= 2 || i >= 14) assert_true(fabs(dv) < 1e-6);
                assert_true(dv <= drop + 1e-6);
            }
            const double w0 = outline_width(&lf.pts, ux, uy, vx, vy, tm), w1 = outline_width(&drawn, ux, uy, vx, vy, tm);
            const double wm = outline_width(&plain, ux, uy, vx, vy, tm);
            fprintf(stderr, "face %d, surprise x %d: chin down %.1f px; width at the mouth corners %.1f -> %.1f px (the map: %.1f)\n",
                    lf.id, k, drop, w0, w1, wm);
            assert_true(fabs(w1 - w0) <= 0.2 * drop);
            assert_true(wm - w0 >= 0.5 * drop);
        }
    }
    assert_true(lf.tested >= 5);
    ef_fapmap_free(map);
}

/* An image coding one coordinate (axis 0: x, 1: y) of each pixel: R = 2c mod 256 and
 * G = 2c + 128 mod 256 (two ramps half a period apart, so one of them is away from its wrap). */
static EfImage *coded_image(int w, int h, int axis)
{
    EfImage *img = ef_image_new(w, h, 3, EF_PIX_U8);
    assert_non_null(img);
    uint8_t *p = ef_image_u8(img);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const int c = axis ? y : x;
            p[3 * ((size_t)y * w + x)] = (uint8_t)((2 * c) & 255);
            p[3 * ((size_t)y * w + x) + 1] = (uint8_t)((2 * c + 128) & 255);
            p[3 * ((size_t)y * w + x) + 2] = 0;
        }
    return img;
}

/* The coordinate the render of a coded image sampled at pixel i (c0: the pixel's own), from
 * the ramp whose neutral value is mid-range: within +-32 px of c0, to a quarter pixel. */
static double decoded(const EfImage *out, size_t i, int c0)
{
    const uint8_t *p = ef_image_u8(out) + 3 * i;
    const int off = ((2 * c0) & 255) >= 64 && ((2 * c0) & 255) < 192 ? 0 : 128;
    const int e = (2 * c0 + off) & 255, v = p[off ? 1 : 0];
    int d = v - e;
    if (d >= 128) d -= 256;
    if (d < -128) d += 256;
    return c0 + 0.5 * d;
}

/* Whether (x, y) is inside the polygon of the jaw outline 0..16 (closed across the face). */
static int inside_outline(const EfShape *s, double x, double y)
{
    int in = 0;
    for (int i = 0, j = 16; i <= 16; j = i++)
        if ((s->y[i] > y) != (s->y[j] > y) && x < (s->x[j] - s->x[i]) * (y - s->y[i]) / (s->y[j] - s->y[i]) + s->x[i])
            in = !in;
    return in;
}

static double outline_distance(const EfShape *s, double x, double y)
{
    double d = 1e300;
    for (int i = 0; i < 16; i++) {
        const double ex = s->x[i + 1] - s->x[i], ey = s->y[i + 1] - s->y[i], l2 = ex * ex + ey * ey;
        const double u = l2 > 0 ? fmin(1.0, fmax(0.0, ((x - s->x[i]) * ex + (y - s->y[i]) * ey) / l2)) : 0;
        d = fmin(d, hypot(x - s->x[i] - u * ex, y - s->y[i] - u * ey));
    }
    return d;
}

/* Outside the face the background stays put: with the strongest FAPs of the real data at once
 * (all maxima, all minima), anger at twice the simulator's amplitude and surprise's apex (the
 * demo models' FAP 3 = 844, a dropped jaw) and twice it through the default map, no pixel
 * outside the face moves by more than 0.5 px, and those pixels are the neutral's own. Outside
 * the face: farther than 0.7 eye distances from every landmark and skin point, and beside and
 * below the jaw line (below the top of the outline, outside the neutral's jaw outline 0..16 by
 * more than 1 px and the drawn one by more than its edge, EF_SYNTH_JAW_EDGE eye distances, + 1
 * px): the door beside single_face's cheek, the neck, the shirt.
 * Measured on the render itself, independently of the renderer's maps: the same neutral points
 * on images coding each pixel's x and y give the position each output pixel sampled. Before
 * the ring of anchors, single_face's door edges (about 100 px from the head) waved by several
 * pixels; before the jaw's hinge and the background drawn under the jaw line, surprise's apex
 * bent the door beside the cheek by 7 px and dragged the shirt under the chin. On
 * single_face's neutral and 4 London faces. */
static void test_background_stays_still(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    enum { NT = 5 };
    static const double targets[NT][12] = {
        {907, 1304, 603, 205, 236, 177, 70, 139, 346, 277, 456, 89},
        {-767, -665, -1488, -121, -108, -225, -68, -311, -1094, -188, -594, -40},
        {0, -514, 376, -195, -330, -157.5, 80, -100, 563, 4, 0, 0},                  /* anger x 2 */
        {844, -424, -147, 81, 176, 163, -30, -90, -1281, 24, -508, -16},             /* surprise */
        {1688, -848, -294, 162, 352, 326, -60, -180, -2562, 48, -1016, -32},         /* surprise x 2 */
    };
    LondonFace lf = {.data = data, .single_face = 1, .first = 3, .last = 9, .step = 2}; /* London 003, 005, 007, 009 */
    while (london_next(&lf)) {
        const int W = lf.img->width, H = lf.img->height;
        EfImage *cx = coded_image(W, H, 0), *cy = coded_image(W, H, 1);
        EfImage *ox = ef_image_clone(cx), *oy = ef_image_clone(cy);
        EfSynthRenderer *rx = ef_synth_renderer_new(cx, &lf.pts), *ry = ef_synth_renderer_new(cy, &lf.pts);
        assert_non_null(rx), assert_non_null(ry);
        assert_int_equal(ef_synth_renderer_set_appearance(rx, EF_SYNTH_APPEARANCE_NONE), 0);
        assert_int_equal(ef_synth_renderer_set_appearance(ry, EF_SYNTH_APPEARANCE_NONE), 0);
        /* the face frame's down axis, and the top of the jaw outline along it */
        const FaceFrame fr = face_frame(&lf.pts);
        const double iod = fr.iod, vx = fr.vx, vy = fr.vy;
        const double top = fmax(lf.pts.x[0] * vx + lf.pts.y[0] * vy, lf.pts.x[16] * vx + lf.pts.y[16] * vy);
        /* the face's edge beyond its drawn outline (the chin's soft edge and shadow), + 1 px */
        const double edge = EF_SYNTH_JAW_EDGE * iod + 1;
        const double *src0;
        ef_synth_renderer_mesh(lf.r, &src0, NULL);
        unsigned char *far = calloc((size_t)W * H, 1);
        assert_non_null(far);
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) {
                double dmin = 1e300;
                for (int q = 0; q < EF_SYNTH_MOVING_PTS && dmin >= 0.7 * iod; q++)
                    dmin = fmin(dmin, hypot(x - src0[2 * q], y - src0[2 * q + 1]));
                far[(size_t)y * W + x] = dmin >= 0.7 * iod;
            }
        for (int t = 0; t < NT; t++) {
            const EfFapMap *m = t < 2 ? NULL : map;
            assert_int_equal(ef_synth_renderer_fap(lf.r, m, targets[t], lf.out, NULL), 0);
            assert_int_equal(ef_synth_renderer_fap(rx, m, targets[t], ox, NULL), 0);
            assert_int_equal(ef_synth_renderer_fap(ry, m, targets[t], oy, NULL), 0);
            const EfShape *drawn = ef_synth_renderer_drawn_shape(lf.r);
            double worst_far = 0, worst_jaw = 0;
            long n_jaw = 0, n_far = 0, changed = 0;
            int wx = -1, wy = -1;
            for (int y = 0; y < H; y++)
                for (int x = 0; x < W; x++) {
                    const size_t i = (size_t)y * W + x;
                    const int jaw = x * vx + y * vy > top && !inside_outline(&lf.pts, x, y) && !inside_outline(drawn, x, y) &&
                                    outline_distance(&lf.pts, x, y) > 1 && outline_distance(drawn, x, y) > edge;
                    if (!jaw && !far[i]) continue;
                    const double moved = hypot(decoded(ox, i, x) - x, decoded(oy, i, y) - y);
                    if (moved > fmax(worst_far, worst_jaw)) wx = x, wy = y;
                    if (jaw) worst_jaw = fmax(worst_jaw, moved), n_jaw++;
                    if (far[i]) worst_far = fmax(worst_far, moved), n_far++;
                    changed += memcmp(ef_image_u8(lf.out) + 3 * i, ef_image_u8(lf.img) + 3 * i, 3) != 0;
                }
            fprintf(stderr, "face %d, target %d: %ld px far / %ld beside and below the jaw line move %.3f / %.3f px at most"
                    " (at %d, %d); %ld of them not the neutral's bytes\n", lf.id, t, n_far, n_jaw, worst_far, worst_jaw, wx, wy, changed);
            assert_true(n_far > 1000 && n_jaw > 1000);
            assert_true(worst_far <= 0.5);
            if (t == 1) {
                /* all minima: FAP 3 = -767 raises the chin 0.3 eye distances above its neutral
                 * (no jaw closes further than its teeth: a tracked head nod); the background
                 * below it follows the outline in, by no more than the outline moved */
                double in = 0;
                for (int i = 0; i <= 16; i++) in = fmax(in, hypot(drawn->x[i] - lf.pts.x[i], drawn->y[i] - lf.pts.y[i]));
                assert_true(worst_jaw <= in + 0.5);
            } else {
                assert_true(worst_jaw <= 0.5);
                assert_int_equal(changed, 0);
            }
        }
        free(far);
        ef_synth_renderer_free(rx), ef_synth_renderer_free(ry);
        ef_image_free(ox), ef_image_free(oy), ef_image_free(cx), ef_image_free(cy);
    }
    assert_true(lf.tested >= 4);
    ef_fapmap_free(map);
}

/* Luma of RGB img at (x, y), bilinear (clamped to the image). */
static double luma_at(const EfImage *img, double x, double y)
{
    x = fmin(img->width - 1.0, fmax(0.0, x)), y = fmin(img->height - 1.0, fmax(0.0, y));
    const int ix = (int)fmin(img->width - 2.0, floor(x)), iy = (int)fmin(img->height - 2.0, floor(y));
    const double fx = x - ix, fy = y - iy;
    double v = 0;
    for (int k = 0; k < 4; k++) {
        const int dx = k & 1, dy = k >> 1;
        const uint8_t *p = ef_image_u8(img) + 3 * ((size_t)(iy + dy) * img->width + ix + dx);
        v += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]);
    }
    return v;
}

/* The chin's edge across the jaw line, down the face, at 40 places along s's outline points
 * 6..10: the luma profile from 4 px above the outline to band + 4 px below it (0.5 px steps),
 * its darkest point from 1 px above the outline to the band's end, and how much darker that is
 * than the profile 1 px to either side (the darker of the two: a thin dark line is darker than
 * both, a shadow's gradient is not). Returns the median over the places. */
static double chin_dip(const EfImage *img, const EfShape *s, double vx, double vy, double band)
{
    enum { NP = 40 };
    double dips[NP], prof[64];
    const int nt = (int)ceil(2 * (band + 8)) + 1;
    assert_true(nt <= 64);
    for (int p = 0; p < NP; p++) {
        const double u = 6 + 4.0 * (p + 0.5) / NP;
        const int i = (int)u;
        const double a = u - i, cx = (1 - a) * s->x[i] + a * s->x[i + 1], cy = (1 - a) * s->y[i] + a * s->y[i + 1];
        for (int t = 0; t < nt; t++) prof[t] = luma_at(img, cx + (t * 0.5 - 4) * vx, cy + (t * 0.5 - 4) * vy);
        int tm = 6;
        for (int t = 6; t <= (int)(2 * (band + 4)); t++)
            if (prof[t] < prof[tm]) tm = t;
        dips[p] = fmax(0.0, fmin(prof[tm - 2], prof[tm + 2]) - prof[tm]);
    }
    return ef_stats_median(dips, NP);
}

/* The chin's edge is the face's own, not a seam (render.c jaw_edge): with surprise's apex and
 * twice it (a dropped chin) through the default map, on single_face and London 001, 003, 005,
 * 007, no thin dark line runs along the drawn chin: the darkest point of the profile across it
 * is at most 4.5 luma levels (2 on average) darker, against the profile 1 px to either side,
 * than the neutral's own edge is across its outline. Before (main d443f61), the band beyond the
 * outline blended sampling positions, squeezing the neutral's strip between the old and the new
 * chin (its shadow on the neck) into a few pixels: 1.3-23.2 levels deeper than the neutral's
 * edge, 8.6 on average, a thin dark stippled line along the chin (the cold review of session 9;
 * London 001 x 2: 24.0 against 0.8). Now 0.1-3.9 on the London faces, 1.2 on average. */
static void test_chin_edge_is_no_seam(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    static const double surprise[12] = {844, -424, -147, 81, 176, 163, -30, -90, -1281, 24, -508, -16};
    int n_excess = 0;
    double excess = 0;
    LondonFace lf = {.data = data, .single_face = 1, .last = 7, .step = 2}; /* London 001, 003, 005, 007 */
    while (london_next(&lf)) {
        const FaceFrame fr = face_frame(&lf.pts);
        const double vx = fr.vx, vy = fr.vy, band = EF_SYNTH_JAW_EDGE * fr.iod;
        const double dip0 = chin_dip(lf.img, &lf.pts, vx, vy, band);
        for (int k = 1; k <= 2; k++) {
            double f[12];
            for (int j = 0; j < 12; j++) f[j] = k * surprise[j];
            assert_int_equal(ef_synth_renderer_fap(lf.r, map, f, lf.out, NULL), 0);
            const double dip = chin_dip(lf.out, ef_synth_renderer_drawn_shape(lf.r), vx, vy, band);
            fprintf(stderr, "face %d, surprise x %d: the chin's edge %.1f luma darker than 1 px beside it (neutral %.1f)\n",
                    lf.id, k, dip, dip0);
            assert_true(dip <= dip0 + 4.5);
            excess += dip - dip0, n_excess++;
        }
    }
    fprintf(stderr, "the chin's edge: %.1f luma deeper than the neutral's, on average\n", excess / n_excess);
    assert_true(excess / n_excess <= 2.0);
    assert_true(lf.tested >= 4);
    ef_fapmap_free(map);
}

/* A sub-pixel chin motion leaves the neutral's own edge: anger's and disgust's apexes raise the
 * chin by FAP 3 = -3 (0.07-0.12 px); the edge band must not then grow the jaw a rim of skin.
 * With FAP 3 = -3 alone (geometry only), on single_face and London 001, 003, 005, 007, no pixel
 * beyond the drawn jaw line (below the top of the outline) differs from the neutral by more
 * than 8 levels (now 3-6: the background following the raised chin in by a tenth of a pixel).
 * Before the band faded in with the outline's motion: 19-86 levels on 174-405 pixels, a ~1 px
 * rim along the jaw's sides (held-out disgust read angry on 3 more faces). */
static void test_subpixel_chin_keeps_its_edge(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    const double f[12] = {-3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    LondonFace lf = {.data = data, .single_face = 1, .last = 7, .step = 2}; /* London 001, 003, 005, 007 */
    while (london_next(&lf)) {
        assert_int_equal(ef_synth_renderer_set_appearance(lf.r, EF_SYNTH_APPEARANCE_NONE), 0);
        assert_int_equal(ef_synth_renderer_fap(lf.r, map, f, lf.out, NULL), 0);
        const EfShape *drawn = ef_synth_renderer_drawn_shape(lf.r);
        double moved = 0;
        for (int i = 0; i <= 16; i++) moved = fmax(moved, hypot(drawn->x[i] - lf.pts.x[i], drawn->y[i] - lf.pts.y[i]));
        const FaceFrame fr = face_frame(&lf.pts);
        const double vx = fr.vx, vy = fr.vy;
        const double top = fmax(lf.pts.x[0] * vx + lf.pts.y[0] * vy, lf.pts.x[16] * vx + lf.pts.y[16] * vy);
        long differ = 0, beyond = 0;
        int worst = 0;
        for (int y = 0; y < lf.img->height; y++)
            for (int x = 0; x < lf.img->width; x++) {
                if (x * vx + y * vy <= top || inside_outline(drawn, x, y)) continue;
                const uint8_t *a = ef_image_u8(lf.out) + 3 * ((size_t)y * lf.img->width + x), *b = ef_image_u8(lf.img) + 3 * ((size_t)y * lf.img->width + x);
                beyond++;
                const int dm = abs(a[0] - b[0]) > abs(a[1] - b[1]) ? abs(a[0] - b[0]) : abs(a[1] - b[1]);
                worst = dm > worst ? dm : worst;
                differ += dm > 2;
            }
        fprintf(stderr, "face %d, FAP 3 = -3: the outline moves %.2f px; %ld of %ld pixels beyond the jaw line differ (at most %d)\n",
                lf.id, moved, differ, beyond, worst);
        assert_true(moved > 0 && moved < 1.5);
        assert_true(worst <= 8);
    }
    assert_true(lf.tested >= 4);
    ef_fapmap_free(map);
}

/* A neutral with its lips apart is reported (ef_synth_renderer_neutral_mouth_open; `render`
 * warns): none of the 102 London neutrals nor single_face's first frame, a London smiling photo
 * whose teeth show (097, dlib's points) and London 001 with its lower inner lip dropped by a
 * fifth of the mouth's width. */
static void test_open_neutral_reported(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    int open = 0, n = 0;
    double worst = 0, ratio;
    LondonFace lf = {.data = data, .last = 200, .single_face = 1};
    while (london_next(&lf)) {
        open += ef_synth_renderer_neutral_mouth_open(lf.r, &ratio);
        worst = fmax(worst, ratio);
        n++;
    }
    fprintf(stderr, "neutrals: %d of %d reported open (largest opening %.4f of the width squared)\n", open, n, worst);
    assert_true(n >= 103);
    assert_int_equal(open, 0);
    char p[1024];
    EfShape pts;
    snprintf(p, sizeof p, "%s/faces/frl-london/smiling-dlib68/097_08.pts", data);
    assert_int_equal(ef_pts_read(p, &pts), 0);
    snprintf(p, sizeof p, "%s/faces/frl-london/smiling/097_08.jpg", data);
    EfImage *img = ef_image_read(p, 3);
    assert_non_null(img);
    EfSynthRenderer *r = ef_synth_renderer_new(img, &pts);
    assert_non_null(r);
    assert_int_equal(ef_synth_renderer_neutral_mouth_open(r, &ratio), 1);
    fprintf(stderr, "London 097 smiling: opening %.4f\n", ratio);
    assert_true(ratio > 0.03);
    ef_synth_renderer_free(r);
    ef_image_free(img);
    img = load_neutral(data, 1, &pts);
    assert_non_null(img);
    const double w = hypot(pts.x[54] - pts.x[48], pts.y[54] - pts.y[48]);
    for (int i = 65; i <= 67; i++) pts.y[i] += 0.2 * w;
    r = ef_synth_renderer_new(img, &pts);
    assert_non_null(r);
    assert_int_equal(ef_synth_renderer_neutral_mouth_open(r, &ratio), 1);
    assert_true(ratio > 0.03);
    ef_synth_renderer_free(r);
    ef_image_free(img);
}

EF_TEST_MAIN(test_mouth_interior_when_lips_part, test_no_fold_at_extremes_and_round_trip,
             test_resize_fit_keeps_aspect, test_no_fold_at_real_extremes, test_smile_corners_move,
             test_background_stays_still, test_jaw_drops_on_its_hinge, test_chin_edge_is_no_seam,
             test_subpixel_chin_keeps_its_edge, test_open_neutral_reported)
