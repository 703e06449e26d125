/* The renderer's plausibility guarantees (synth/render.h) on real London faces: the mouth
 * opening is painted as an interior when the lips part and not when they are closed, no
 * triangle joins the upper lip to the lower one, no triangle folds at the extreme FAP values
 * of the sample data, the same FAPs give the same pixels, and fapgen measuring the drawn
 * shape gives the FAPs back (a round trip, in FAPU); and the export of a rendered sequence
 * (synth/export.h: panes, PNGs and video, all or nothing). */
#include "tests/testutil.h"

#include <math.h>

#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/tem.h"
#include "fapgen/fapgen.h"
#include "fapgen/fapmap.h"
#include "synth/export.h"
#include "synth/render.h"
#include "adapters/cv.h"

/* London neutral face id (manual FRL landmarks converted to the 68 points). */
static EfImage *load_neutral(const char *data, int id, EfShape *pts)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/faces/frl-london/neutral/%03d_03.tem", data, id);
    if (ef_tem_read_ibug68(path, pts) != 0) return NULL;
    snprintf(path, sizeof path, "%s/faces/frl-london/neutral/%03d_03.jpg", data, id);
    return ef_image_read(path, 3);
}

/* A renderer on London face id's neutral (image and points returned, caller frees all three);
 * NULL when the face is not in the data. */
static EfSynthRenderer *london_renderer(const char *data, int id, EfImage **img, EfShape *pts)
{
    *img = load_neutral(data, id, pts);
    if (!*img) return NULL;
    EfSynthRenderer *r = ef_synth_renderer_new(*img, pts);
    assert_non_null(r);
    return r;
}

static int is_upper_lip(int i) { return (i >= 49 && i <= 53) || (i >= 61 && i <= 63); }
static int is_lower_lip(int i) { return (i >= 55 && i <= 59) || (i >= 65 && i <= 67); }

/* Mean luma of the RGB image over the pixel rectangle [x0, x1] x [y0, y1] (-1 when empty). */
static double rect_luma(const EfImage *img, int x0, int x1, int y0, int y1)
{
    double sum = 0;
    int n = 0;
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            const uint8_t *p = ef_image_u8(img) + ((size_t)y * img->width + x) * 3;
            sum += 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
            n++;
        }
    return n ? sum / n : -1;
}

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
    int tested = 0;
    for (int id = 1; id <= 12; id++) {
        EfShape pts;
        EfImage *img;
        EfSynthRenderer *r = london_renderer(data, id, &img, &pts);
        if (!r) continue;
        /* no triangle joins the upper lip to the lower one across the opening */
        int nt;
        const int *t = ef_synth_renderer_triangles(r, &nt);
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
        EfImage *out = ef_image_clone(img);
        EfSynthRenderStats st;
        /* closed: zero FAPs reproduce the neutral exactly, no interior painted */
        const double zero[12] = {0};
        assert_int_equal(ef_synth_renderer_fap(r, NULL, zero, out, NULL), 0);
        ef_synth_renderer_stats(r, &st);
        assert_int_equal(st.mouth_pixels, 0);
        assert_memory_equal(ef_image_u8(out), ef_image_u8(img), (size_t)img->width * img->height * 3);
        /* open: jaw and both mid lips apart (FAP 3 open_jaw, 51 down = -, 52 up = +) */
        double open[12] = {0};
        open[0] = 300, open[7] = -250, open[8] = -400;
        assert_int_equal(ef_synth_renderer_fap(r, NULL, open, out, NULL), 0);
        ef_synth_renderer_stats(r, &st);
        const EfShape *d = ef_synth_renderer_drawn_shape(r);
        /* the direct map's influence zones part the inner lips with the outer ones */
        const EfShape target = *d;
        assert_true((d->y[66] - d->y[62]) - (pts.y[66] - pts.y[62]) > 0.5 * ((d->y[57] - d->y[51]) - (pts.y[57] - pts.y[51])));
        assert_true(st.mouth_pixels > 20);
        const double before = mean_luma_in_mouth(img, &target), after = mean_luma_in_mouth(out, &target);
        /* the opening is dark (a cavity), not the lips stretched across it */
        assert_true(after < 90);
        assert_true(after < before - 30);
        /* the same FAPs give the same pixels */
        EfImage *again = ef_image_clone(img);
        assert_int_equal(ef_synth_renderer_shape(r, &target, again), 0);
        assert_memory_equal(ef_image_u8(out), ef_image_u8(again), (size_t)img->width * img->height * 3);
        if (id == 1) {
            char p[1024];
            snprintf(p, sizeof p, "%s/render_mouth_open.png", getenv("EMOFAP_TEST_OUT") ? getenv("EMOFAP_TEST_OUT") : "/tmp");
            ef_image_write(p, out);
        }
        ef_image_free(again);
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
        tested++;
    }
    assert_true(tested >= 10);
}

/* FAP extremes: every FAP at the most extreme magnitude seen on real data (the smile of
 * single_face.mp4 reaches -560 on FAP 52 and ~600 on FAP 19; the simulator's apexes are
 * smaller), in each sign, alone and all together: no triangle is left folded, and where the
 * target folds nothing, the drawn shape is the target (fapgen gives the FAPs back). */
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
                if (st.folded_in == 0 && st.lips_crossed == 0) {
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

/* single_face.mp4's first frame (RGB) and dlib's points of it (the renderer's neutral). */
static EfImage *single_face_neutral(const char *data, EfShape *n)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/video/single_face.dlib68/000001.pts", data);
    assert_int_equal(ef_pts_read(path, n), 0);
    EfCvVideo *v = ef_cv_video_open(EF_SOURCE_DIR "/sample_data/video/single_face.mp4");
    assert_non_null(v);
    EfImage *img = ef_image_new(ef_cv_video_width(v), ef_cv_video_height(v), 3, EF_PIX_U8);
    assert_non_null(img);
    assert_int_equal(ef_cv_video_read_rgb(v, ef_image_u8(img)), 1);
    ef_cv_video_close(v);
    return img;
}

/* A renderer of single_face_neutral (*img gets the image, *n the points; caller frees both). */
static EfSynthRenderer *single_face_renderer(const char *data, EfShape *n, EfImage **img)
{
    *img = single_face_neutral(data, n);
    EfSynthRenderer *r = ef_synth_renderer_new(*img, n);
    assert_non_null(r);
    return r;
}

static void test_smile_corners_move(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape n;
    EfImage *img;
    EfSynthRenderer *r = single_face_renderer(data, &n, &img);
    EfImage *out = ef_image_clone(img);
    corners_follow(r, &n, out, "single_face");
    ef_image_free(out);
    ef_synth_renderer_free(r);
    ef_image_free(img);
    int faces = 0;
    for (int id = 1; id <= 12; id++) {
        char path[64];
        r = london_renderer(data, id, &img, &n);
        if (!r) continue;
        out = ef_image_clone(img);
        snprintf(path, sizeof path, "London %03d", id);
        corners_follow(r, &n, out, path);
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
        faces++;
    }
    assert_true(faces >= 10);
}

/* Mean luma of out in the band between depth a and b (pixels below the drawn inner upper lip
 * 62, image y) over the middle +-frac of the drawn inner mouth width. */
static double band_luma(const EfImage *out, const EfShape *d, double a, double b, double u0, double u1)
{
    const double w = d->x[64] - d->x[60];
    return rect_luma(out, (int)ceil(d->x[60] + u0 * w), (int)floor(d->x[60] + u1 * w), (int)ceil(d->y[62] + a),
                     (int)floor(d->y[62] + b));
}

/* The real smile of single_face.mp4 (frames 40-50: FAP 3 = 100, 51 = -470, 52 = -488,
 * 53 = 250, 59 = 400) on its own neutral shows teeth, not an open "ah": the lips retract
 * with the jaw nearly closed, so the opening above the neutral's mouth line is upper teeth
 * (bright) and the lower teeth follow the jaw just below it; the teeth are darker toward the
 * corners than in the middle. The open jaw of test_mouth_interior_when_lips_part stays dark.
 * A neutral with crossed inner lips renders the same smile. */
static void test_smile_shows_teeth(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    double f[12] = {0};
    EfShape n;
    EfImage *img;
    EfSynthRenderer *r = single_face_renderer(data, &n, &img);
    EfImage *out = ef_image_clone(img);
    f[0] = 100, f[7] = -470, f[8] = -488, f[9] = 250, f[10] = 400;
    assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
    EfSynthRenderStats st;
    ef_synth_renderer_stats(r, &st);
    assert_true(st.mouth_pixels > 100);
    const EfShape *d = ef_synth_renderer_drawn_shape(r);
    const double occ = 0.5 * (n.y[62] + n.y[66]) - d->y[62]; /* the neutral mouth line below the drawn lip */
    assert_true(occ > 6);
    const double mid = band_luma(out, d, 0.35 * occ, 0.85 * occ, 0.4, 0.6);
    const double side = band_luma(out, d, 0.35 * occ, 0.85 * occ, 0.12, 0.2);
    const double was = band_luma(img, d, 0.35 * occ, 0.85 * occ, 0.4, 0.6);
    fprintf(stderr, "smile teeth: luma %.0f in the middle (neutral there %.0f), %.0f toward the corner\n", mid, was, side);
    assert_true(mid > 150);
    assert_true(mid > was + 20);
    assert_true(side < mid - 15);
    char p[1024];
    snprintf(p, sizeof p, "%s/render_smile_teeth.png", getenv("EMOFAP_TEST_OUT") ? getenv("EMOFAP_TEST_OUT") : "/tmp");
    ef_image_write(p, out);
    ef_synth_renderer_free(r);
    /* The same neutral with its inner lips crossed by 3 px (our tracker's frame 1 of this clip
     * had the lower inner lip 3 px above the upper one) is a closed mouth, not an open one.
     * Before, the inverted inner-lip polygon counted as an open mouth (nothing painted) and the
     * smile warped the lips into each other (the demo's face-model frame). */
    EfShape x = n;
    for (int i = 61; i <= 63; i++) x.y[i] += 2.5;
    for (int i = 65; i <= 67; i++) x.y[i] -= 2.5;
    assert_true(x.y[66] < x.y[62] - 2);
    r = ef_synth_renderer_new(img, &x);
    assert_non_null(r);
    assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
    ef_synth_renderer_stats(r, &st);
    d = ef_synth_renderer_drawn_shape(r);
    const double mid_x = band_luma(out, d, 0.35 * occ, 0.85 * occ, 0.4, 0.6);
    fprintf(stderr, "smile teeth, crossed neutral lips: luma %.0f in the middle, %d mouth pixels\n", mid_x, st.mouth_pixels);
    assert_true(st.mouth_pixels > 100);
    assert_true(mid_x > 150);
    double zero[12] = {0}; /* and no FAPs still give the image back, byte for byte */
    assert_int_equal(ef_synth_renderer_fap(r, NULL, zero, out, NULL), 0);
    assert_memory_equal(ef_image_u8(out), ef_image_u8(img), (size_t)img->width * img->height * 3);
    ef_image_free(out);
    ef_synth_renderer_free(r);
    ef_image_free(img);
}

/* Wrinkle energy of the luma over a face-frame box (s0..s1 along the eyes, t0..t1 down, in
 * eye distances from the eye-centre midpoint of n): the mean squared second difference across
 * the lines (down the face), which horizontal creases raise and a smooth shift does not. */
static double crease_energy(const EfImage *img, const EfShape *n, double s0, double s1, double t0, double t1)
{
    double rx, ry, lx, ly;
    ef_shape_eye_centres(n, &rx, &ry, &lx, &ly);
    const double iod = hypot(lx - rx, ly - ry), ux = (lx - rx) / iod, uy = (ly - ry) / iod, ox = 0.5 * (rx + lx),
                 oy = 0.5 * (ry + ly);
    double e = 0;
    int cnt = 0;
    for (int y = 2; y < img->height - 2; y++)
        for (int x = 0; x < img->width; x++) {
            const double s = ((x - ox) * ux + (y - oy) * uy) / iod, t = ((x - ox) * -uy + (y - oy) * ux) / iod;
            if (s < s0 || s > s1 || t < t0 || t > t1) continue;
            double l[3];
            for (int k = -1; k <= 1; k++) {
                const uint8_t *p = ef_image_u8(img) + ((size_t)(y + 2 * k) * img->width + x) * 3;
                l[k + 1] = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
            }
            const double d2 = l[0] - 2 * l[1] + l[2];
            e += d2 * d2;
            cnt++;
        }
    return cnt ? e / cnt : 0;
}

/* Forehead lines (AU 1+2): with the brows raised (FAP 31, 33, 35 at 0, 60, 120, 180 ENS) the
 * forehead's crease energy of the full render exceeds the geometry-only render's by more at
 * each step (the same warp, so the difference is the appearance), by more than 20 luma^2 at
 * 180; the activation the renderer reports rises with the
 * raise, geometry-only reports none, and zero FAPs report none and give the neutral byte for
 * byte. On 6 London faces. */
static void test_forehead_lines_rise_with_brow_raise(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    int tested = 0;
    for (int id = 1; id <= 8; id++) {
        EfShape pts;
        EfImage *img;
        EfSynthRenderer *r = london_renderer(data, id, &img, &pts);
        if (!r) continue;
        EfImage *out = ef_image_clone(img);
        double prev = -1, act[EF_SYNTH_APP_UNITS], d[4];
        const double e0 = crease_energy(img, &pts, -0.7, 0.7, -1.05, -0.55);
        for (int step = 0; step < 4; step++) {
            double f[12] = {0};
            f[3] = f[4] = f[5] = 60.0 * step; /* FAP 31, 33, 35 */
            assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_FULL), 0);
            assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
            ef_synth_renderer_activations(r, act);
            if (step == 0) {
                assert_true(act[0] == 0);
                assert_memory_equal(ef_image_u8(out), ef_image_u8(img), (size_t)img->width * img->height * 3);
            } else {
                assert_true(act[0] > prev);
            }
            prev = act[0];
            const double e_full = crease_energy(out, &pts, -0.7, 0.7, -1.05, -0.55);
            assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_NONE), 0);
            assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
            ef_synth_renderer_activations(r, act);
            assert_true(act[0] == 0);
            d[step] = e_full - crease_energy(out, &pts, -0.7, 0.7, -1.05, -0.55);
        }
        fprintf(stderr, "London %03d forehead crease energy, full - geometry only: %.2f %.2f %.2f %.2f (neutral %.2f)\n", id, d[0],
                d[1], d[2], d[3], e0);
        assert_true(d[0] == 0);
        for (int step = 1; step < 4; step++) assert_true(d[step] > d[step - 1]);
        assert_true(d[3] > 20); /* luma^2: lines of about a tenth of the skin's luma */
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
        tested++;
    }
    assert_true(tested >= 6);
}

/* Outside the face the background stays put: with the strongest FAPs of the real data at once
 * (all maxima, all minima) and anger at twice the simulator's amplitude through the default
 * map, no pixel farther than 0.7 eye distances from every landmark and skin point moves by
 * more than 0.5 px, measured independently of the renderer's maps from its drawn mesh
 * (barycentric coordinates of each pixel in the drawn triangles), and those pixels are the
 * neutral's own. Before the ring of anchors, single_face's door edges (about 100 px from the
 * head) waved by several pixels. On single_face's neutral and 4 London faces. */
static void test_background_stays_still(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = NULL;
    assert_int_equal(ef_fapmap_read(EF_SOURCE_DIR "/sample_data/models/default.fapmap", &map), 0);
    static const double targets[3][12] = {
        {907, 1304, 603, 205, 236, 177, 70, 139, 346, 277, 456, 89},
        {-767, -665, -1488, -121, -108, -225, -68, -311, -1094, -188, -594, -40},
        {0, -514, 376, -195, -330, -157.5, 80, -100, 563, 4, 0, 0}, /* anger x 2 */
    };
    for (int face = 0; face < 5; face++) {
        EfShape n;
        EfImage *img;
        EfSynthRenderer *r = face == 0 ? single_face_renderer(data, &n, &img) : london_renderer(data, 2 * face + 1, &img, &n);
        if (!r) continue;
        EfImage *out = ef_image_clone(img);
        double rx, ry, lx, ly;
        ef_shape_eye_centres(&n, &rx, &ry, &lx, &ly);
        const double iod = hypot(lx - rx, ly - ry);
        /* the pixels beyond 0.7 eye distances from every moving point of the neutral mesh */
        const double *src0;
        ef_synth_renderer_mesh(r, &src0, NULL);
        unsigned char *far = calloc((size_t)img->width * img->height, 1);
        assert_non_null(far);
        long outside = 0;
        for (int y = 0; y < img->height; y++)
            for (int x = 0; x < img->width; x++) {
                double dmin = 1e300;
                for (int q = 0; q < EF_SYNTH_MOVING_PTS && dmin >= 0.7 * iod; q++)
                    dmin = fmin(dmin, hypot(x - src0[2 * q], y - src0[2 * q + 1]));
                far[(size_t)y * img->width + x] = dmin >= 0.7 * iod;
                outside += dmin >= 0.7 * iod;
            }
        assert_true(outside > 1000);
        for (int t = 0; t < 3; t++) {
            assert_int_equal(ef_synth_renderer_fap(r, t < 2 ? NULL : map, targets[t], out, NULL), 0);
            const double *src, *dst;
            ef_synth_renderer_mesh(r, &src, &dst);
            int nt;
            const int *tri = ef_synth_renderer_triangles(r, &nt);
            double worst = 0;
            /* every drawn triangle over the far pixels it covers: the neutral point each samples */
            for (int k = 0; k < nt; k++) {
                const int a = tri[3 * k], b = tri[3 * k + 1], c = tri[3 * k + 2];
                const double det = (dst[2 * b] - dst[2 * a]) * (dst[2 * c + 1] - dst[2 * a + 1]) -
                                   (dst[2 * c] - dst[2 * a]) * (dst[2 * b + 1] - dst[2 * a + 1]);
                if (fabs(det) < 1e-9) continue;
                const int x0 = (int)fmax(0, floor(fmin(dst[2 * a], fmin(dst[2 * b], dst[2 * c]))));
                const int x1 = (int)fmin(img->width - 1, ceil(fmax(dst[2 * a], fmax(dst[2 * b], dst[2 * c]))));
                const int y0 = (int)fmax(0, floor(fmin(dst[2 * a + 1], fmin(dst[2 * b + 1], dst[2 * c + 1]))));
                const int y1 = (int)fmin(img->height - 1, ceil(fmax(dst[2 * a + 1], fmax(dst[2 * b + 1], dst[2 * c + 1]))));
                for (int y = y0; y <= y1; y++)
                    for (int x = x0; x <= x1; x++) {
                        if (!far[(size_t)y * img->width + x]) continue;
                        const double px = x - dst[2 * a], py = y - dst[2 * a + 1];
                        const double l1 = (px * (dst[2 * c + 1] - dst[2 * a + 1]) - (dst[2 * c] - dst[2 * a]) * py) / det;
                        const double l2 = ((dst[2 * b] - dst[2 * a]) * py - px * (dst[2 * b + 1] - dst[2 * a + 1])) / det;
                        if (l1 < -1e-9 || l2 < -1e-9 || l1 + l2 > 1 + 1e-9) continue;
                        const double sx = src[2 * a] + l1 * (src[2 * b] - src[2 * a]) + l2 * (src[2 * c] - src[2 * a]);
                        const double sy = src[2 * a + 1] + l1 * (src[2 * b + 1] - src[2 * a + 1]) + l2 * (src[2 * c + 1] - src[2 * a + 1]);
                        worst = fmax(worst, hypot(sx - x, sy - y));
                    }
            }
            for (size_t i = 0; i < (size_t)img->width * img->height; i++)
                if (far[i]) assert_memory_equal(ef_image_u8(out) + 3 * i, ef_image_u8(img) + 3 * i, 3);
            if (t == 2) fprintf(stderr, "face %d: background (%ld px beyond 0.7 eye distances) moves %.3f px at most\n", face, outside, worst);
            assert_true(worst <= 0.5);
        }
        free(far);
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
    }
    ef_fapmap_free(map);
}

/* in the polygon of points first..first+5 of s (even-odd), shrunk toward its centroid by r px */
static int in_eye(const EfShape *s, int first, double r, double x, double y)
{
    double cx = 0, cy = 0, px[6], py[6];
    for (int k = 0; k < 6; k++) cx += s->x[first + k] / 6, cy += s->y[first + k] / 6;
    for (int k = 0; k < 6; k++) {
        const double dx = s->x[first + k] - cx, dy = s->y[first + k] - cy, d = hypot(dx, dy);
        px[k] = cx + dx * fmax(0.0, d - r) / fmax(d, 1e-9), py[k] = cy + dy * fmax(0.0, d - r) / fmax(d, 1e-9);
    }
    int inside = 0;
    for (int i = 0, j = 5; i < 6; j = i++)
        if ((py[i] > y) != (py[j] > y) && x < (px[j] - px[i]) * (y - py[i]) / (py[j] - py[i]) + px[i]) inside = !inside;
    return inside;
}

/* Eyes open over a fixed eyeball: with the upper lids raised (FAP 19 = -300 IRISD, as in a
 * surprise), the pixels the neutral already showed (inside both openings, 1.5 px in) keep the
 * neutral's bytes (the iris is not stretched, as the warp alone stretched it), and the lids
 * uncover a band of eyeball. On 6 London faces. */
static void test_eyes_open_over_a_fixed_eyeball(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    int tested = 0;
    for (int id = 1; id <= 8 && tested < 6; id++) {
        EfShape pts;
        EfImage *img;
        EfSynthRenderer *r = london_renderer(data, id, &img, &pts);
        if (!r) continue;
        EfImage *out = ef_image_clone(img);
        double f[12] = {0};
        f[1] = -300; /* FAP 19 close_t_l_eyelid: up */
        assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
        const EfShape *d = ef_synth_renderer_drawn_shape(r);
        long same = 0, band = 0;
        double band_out = 0, band_in = 0;
        for (int e = 0; e < 2; e++) {
            const int first = e ? 42 : 36;
            for (int y = 0; y < img->height; y++)
                for (int x = 0; x < img->width; x++) {
                    const int in_n = in_eye(&pts, first, 1.5, x, y), in_d = in_eye(d, first, 1.5, x, y);
                    const size_t i = ((size_t)y * img->width + x) * 3;
                    if (in_n && in_d) {
                        assert_memory_equal(ef_image_u8(out) + i, ef_image_u8(img) + i, 3);
                        same++;
                    } else if (in_d && !in_eye(&pts, first, -1.5, x, y)) {
                        band_out += rect_luma(out, x, x, y, y);
                        band_in += rect_luma(img, x, x, y, y);
                        band++;
                    }
                }
        }
        fprintf(stderr, "London %03d eyes: %ld px kept, %ld uncovered: luma %.0f (lid there %.0f)\n", id, same, band,
                band ? band_out / band : 0, band ? band_in / band : 0);
        assert_true(same > 50);
        assert_true(band > 10);
        /* the band is not sclera throughout: over the iris it shows the iris' top
         * (test_raised_lid_shows_the_iris_top checks both parts) */
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
        tested++;
    }
    assert_true(tested >= 6);
}

/* ---------------------------------------------------------------- export (synth/export.h) */

static int count_png(const char *dir)
{
    char **names = NULL;
    int n = 0;
    if (ef_list_dir(dir, ".png", &names, &n) != 0) return -1;
    ef_free_names(names, n);
    return n;
}

static int cancel_at_2(void *ctx, int done, int total)
{
    (void)total;
    *(int *)ctx = done;
    return done >= 2;
}

/* One export of a London face (675 x 675: odd, so the video pads): original | face | second
 * face, as PNGs and a video at once. Each pane is checked against the computation it stands
 * for (the renderer on that frame's FAPs, the original letterboxed into the pane); the video
 * reads back with every frame at the even size; the folder is marked; the refusals, --force,
 * a cancel and a failing original leave nothing behind and the targets as they were. */
static void test_export_side_by_side(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfImage *img = NULL;
    EfShape pts;
    EfSynthRenderer *r = london_renderer(data, 1, &img, &pts);
    if (!r) skip();
    const int W = img->width, H = img->height, n = 4;
    assert_true(W % 2 == 1 && H % 2 == 1);
    char dir[600], odir[700], png[700], mp4[700], p[800];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("export"));
    snprintf(odir, sizeof odir, "%s/orig", dir);
    snprintf(png, sizeof png, "%s/frames", dir);
    snprintf(mp4, sizeof mp4, "%s/out.mp4", dir);
    /* two 4:3 originals (a horizontal ramp, then flat) for four frames: the last repeats */
    assert_int_equal(mkdir(odir, 0755), 0);
    EfImage *o[2] = {ef_image_new(200, 150, 3, EF_PIX_U8), ef_image_new(200, 150, 3, EF_PIX_U8)};
    for (int y = 0; y < 150; y++)
        for (int x = 0; x < 200; x++)
            for (int c = 0; c < 3; c++) {
                ef_image_u8(o[0])[(y * 200 + x) * 3 + c] = (uint8_t)x;
                ef_image_u8(o[1])[(y * 200 + x) * 3 + c] = (uint8_t)(c == 1 ? 200 : 60);
            }
    char *names[2] = {"a.png", "b.png"};
    for (int i = 0; i < 2; i++) {
        snprintf(p, sizeof p, "%s/%s", odir, names[i]);
        assert_int_equal(ef_image_write(p, o[i]), 0);
    }
    double fap[4 * 12] = {0}, right[4 * 12] = {0};
    for (int t = 0; t < n; t++) {
        fap[t * 12 + 0] = 150.0 * t;  /* open_jaw */
        fap[t * 12 + 10] = 80.0 * t;  /* raise_l_cornerlip_o */
        right[t * 12 + 3] = 60.0 * t; /* raise_l_i_eyebrow */
    }
    int last = 0;
    EfSynthExport x = {.neutral = img, .renderer = r, .fap = fap, .fap_right = right, .n = n, .orig_dir = odir,
                       .orig_names = names, .n_orig = 2, .png_dir = png, .video = mp4, .fps = 10, .source = "test",
                       .ctx = &last};
    assert_int_equal(ef_synth_export(&x), 0);
    int w, h, vw, vh;
    ef_synth_export_size(&x, 0, &w, &h);
    ef_synth_export_size(&x, 1, &vw, &vh);
    assert_int_equal(w, 3 * W);
    assert_int_equal(h, H);
    assert_int_equal(vw, 3 * W + 1);
    assert_int_equal(vh, H + 1);
    assert_int_equal(count_png(png), n);
    snprintf(p, sizeof p, "%s/.emofap-render", png);
    assert_true(ef_is_file(p));
    /* frame 3 (t = 2): the panes are what they stand for */
    snprintf(p, sizeof p, "%s/000003.png", png);
    EfImage *f3 = ef_image_read(p, 3), *face = ef_image_clone(img), *fit = ef_image_clone(img);
    assert_true(f3 && face && fit);
    assert_int_equal(f3->width, w);
    assert_int_equal(f3->height, h);
    assert_int_equal(ef_cv_resize_fit(ef_image_u8(o[1]), 200, 150, 3, ef_image_u8(fit), W, H, 24), 0);
    long diff[3] = {0, 0, 0};
    for (int pane = 0; pane < 3; pane++) {
        if (pane) assert_int_equal(ef_synth_renderer_fap(r, NULL, (pane == 1 ? fap : right) + 2 * 12, face, NULL), 0);
        const EfImage *want = pane ? face : fit;
        for (int y = 0; y < H; y++)
            diff[pane] += memcmp(ef_image_u8(f3) + ((size_t)y * w + (size_t)pane * W) * 3, ef_image_u8(want) + (size_t)y * W * 3,
                                 (size_t)W * 3) != 0;
    }
    assert_int_equal(diff[0] + diff[1] + diff[2], 0);
    /* letterboxed: 200 x 150 into 675 x 675 is 675 x 506, the background 24 above it */
    assert_int_equal(ef_image_u8(f3)[(10 * w + W / 2) * 3], 24);
    assert_int_equal(ef_image_u8(f3)[((H / 2) * w + W / 2) * 3 + 1], 200);
    /* the second face is not the first (its FAPs differ) */
    long differ = 0;
    for (int y = 0; y < H; y++)
        differ += memcmp(ef_image_u8(f3) + ((size_t)y * w + W) * 3, ef_image_u8(f3) + ((size_t)y * w + 2 * W) * 3, (size_t)W * 3) != 0;
    assert_true(differ > 10);
    /* the video: every frame at the even size */
    EfCvVideo *v = ef_cv_video_open(mp4);
    assert_non_null(v);
    assert_int_equal(ef_cv_video_width(v), vw);
    assert_int_equal(ef_cv_video_height(v), vh);
    uint8_t *buf = malloc((size_t)vw * vh * 3);
    int frames = 0;
    while (ef_cv_video_read_rgb(v, buf) == 1) frames++;
    assert_int_equal(frames, n);
    free(buf);
    ef_cv_video_close(v);
    assert_int_equal(ef_test_export_temporaries(dir), 0);

    /* a folder with the user's own file: refused, untouched; --force on an exported folder
     * replaces its frames (two now) and keeps a note the user put there */
    char foreign[700];
    snprintf(foreign, sizeof foreign, "%s/mine", dir);
    assert_int_equal(mkdir(foreign, 0755), 0);
    snprintf(p, sizeof p, "%s/notes.txt", foreign);
    ef_test_write(p, "mine\n");
    EfSynthExport y = x;
    y.video = NULL, y.png_dir = foreign;
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE);
    assert_int_equal(count_png(foreign), 0);
    assert_true(ef_is_file(p));
    snprintf(p, sizeof p, "%s/keep.txt", png);
    ef_test_write(p, "keep\n");
    y.png_dir = png, y.n = 2;
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE); /* exported, but no force */
    assert_int_equal(count_png(png), n);
    y.force = 1;
    assert_int_equal(ef_synth_export(&y), 0);
    assert_int_equal(count_png(png), 2);
    assert_true(ef_is_file(p));

    /* a cancel after frame 2, and an original that cannot be read at frame 2: nothing is made,
     * the video that was there stays as it was */
    char cpng[700], cmp4[700];
    snprintf(cpng, sizeof cpng, "%s/cancelled", dir);
    snprintf(cmp4, sizeof cmp4, "%s/cancelled.mp4", dir);
    y = x;
    y.png_dir = cpng, y.video = cmp4, y.progress = cancel_at_2;
    ef_test_assert_nothing_made(ef_synth_export(&y), "cancelled", cpng);
    assert_int_equal(last, 2);
    assert_false(ef_is_file(cmp4));
    char *bad_names[2] = {"a.png", "missing.png"};
    y = x;
    y.png_dir = NULL; /* an existing video without force: refused before anything is rendered */
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "exists (--force replaces it)"));
    y.png_dir = cpng, y.video = mp4, y.orig_names = bad_names, y.force = 1;
    long before = 0;
    FILE *fp = fopen(mp4, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    before = ftell(fp);
    fclose(fp);
    ef_test_assert_nothing_made(ef_synth_export(&y), "missing.png", cpng);
    fp = fopen(mp4, "rb");
    fseek(fp, 0, SEEK_END);
    assert_int_equal(ftell(fp), before);
    fclose(fp);
    assert_int_equal(ef_test_export_temporaries(dir), 0);
    /* nothing to write */
    y = x;
    y.png_dir = y.video = NULL;
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE);

    ef_image_free(f3);
    ef_image_free(face);
    ef_image_free(fit);
    ef_image_free(o[0]);
    ef_image_free(o[1]);
    ef_synth_renderer_free(r);
    ef_image_free(img);
    ef_remove_tree(dir);
}

/* The FAPs an export animates from a .fap: the 12 of every frame (masked-off ones 0), and a
 * file whose masks set none of them refused by name. */
static void test_export_faps(void **state)
{
    (void)state;
    EfFapSeq *fs = ef_fap_new(3, 25, "t");
    assert_non_null(fs);
    for (int t = 0; t < 3; t++) {
        fs->mask[(size_t)t * EF_FAP_COUNT + 2] = 1; /* FAP 3 */
        fs->value[(size_t)t * EF_FAP_COUNT + 2] = 10 * (t + 1);
        fs->mask[(size_t)t * EF_FAP_COUNT + 5] = 1; /* FAP 6: not one of the 12 */
    }
    double *f = NULL;
    assert_int_equal(ef_synth_export_faps(fs, "t.fap", &f), 0);
    for (int t = 0; t < 3; t++)
        for (int k = 0; k < 12; k++) assert_true(f[t * 12 + k] == (k == 0 ? 10.0 * (t + 1) : 0.0));
    free(f);
    for (int t = 0; t < 3; t++) fs->mask[(size_t)t * EF_FAP_COUNT + 2] = 0;
    assert_int_equal(ef_synth_export_faps(fs, "t.fap", &f), EF_ERR_FORMAT);
    assert_null(f);
    assert_non_null(strstr(ef_error_message(), "t.fap"));
    ef_fap_free(fs);
}

/* Mean over a face-frame box (s0..s1 along the eyes, t0..t1 down, eye distances from the
 * eye-centre midpoint of n) of channel c (0..2) minus k x channel 1 of img: luma when c < 0. */
static double frame_mean(const EfImage *img, const EfShape *n, double s0, double s1, double t0, double t1, int c, double k)
{
    double rx, ry, lx, ly;
    ef_shape_eye_centres(n, &rx, &ry, &lx, &ly);
    const double iod = hypot(lx - rx, ly - ry), ux = (lx - rx) / iod, uy = (ly - ry) / iod, ox = 0.5 * (rx + lx),
                 oy = 0.5 * (ry + ly);
    double sum = 0;
    int cnt = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const double s = ((x - ox) * ux + (y - oy) * uy) / iod, t = ((x - ox) * -uy + (y - oy) * ux) / iod;
            if (s < s0 || s > s1 || t < t0 || t > t1) continue;
            const uint8_t *p = ef_image_u8(img) + ((size_t)y * img->width + x) * 3;
            sum += c < 0 ? 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2] : p[c] - k * p[1];
            cnt++;
        }
    return cnt ? sum / cnt : 0;
}

/* Renders f with the appearance on (full) and off; returns full - none of measure(). */
typedef double (*Measure)(const EfImage *img, const EfShape *n, const EfShape *drawn);

static double app_diff(EfSynthRenderer *r, const EfShape *n, const double f[12], EfImage *out, Measure m)
{
    assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_FULL), 0);
    assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
    const double full = m(out, n, ef_synth_renderer_drawn_shape(r));
    assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_NONE), 0);
    assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
    const double none = m(out, n, ef_synth_renderer_drawn_shape(r));
    assert_int_equal(ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_FULL), 0);
    return full - none;
}

/* the middle of the forehead's crease energy, and the sides' (both sides averaged) */
static double fh_mid(const EfImage *img, const EfShape *n, const EfShape *d)
{
    (void)d;
    return crease_energy(img, n, -0.18, 0.18, -1.05, -0.5);
}
static double fh_side(const EfImage *img, const EfShape *n, const EfShape *d)
{
    (void)d;
    return 0.5 * (crease_energy(img, n, -0.95, -0.65, -1.0, -0.55) + crease_energy(img, n, 0.65, 0.95, -1.0, -0.55));
}
/* the nasolabial furrows' luma: beside the nose wings, down to the lip corners (both sides) */
static double nasolab(const EfImage *img, const EfShape *n, const EfShape *d)
{
    (void)d;
    return 0.5 * (frame_mean(img, n, -0.55, -0.3, 0.6, 1.0, -1, 0) + frame_mean(img, n, 0.3, 0.55, 0.6, 1.0, -1, 0));
}
/* the lips' redness (R - G) over the middle of the mouth, between the neutral's lips */
static double lip_red(const EfImage *img, const EfShape *n, const EfShape *d)
{
    (void)d;
    double rx, ry, lx, ly;
    ef_shape_eye_centres(n, &rx, &ry, &lx, &ly);
    const double iod = hypot(lx - rx, ly - ry), oy = 0.5 * (ry + ly);
    const double t51 = (n->y[51] - oy) / iod, t57 = (n->y[57] - oy) / iod;
    return frame_mean(img, n, -0.2, 0.2, t51 + 0.01, t57 - 0.01, 0, 1.0);
}

/* The cues of the action units the FAPs stand for, each the appearance's alone (full render
 * minus geometry-only, the same warp) on 6 London faces, rising with its FAP, zero FAPs the
 * neutral byte for byte:
 *   AU 1 (inner brow raised, FAP 31 = 40, 80, 120 with the outer brow lowered, FAP 35 = -50,
 *        as in sadness): lines in the middle of the forehead, rising, and more there than on
 *        its sides (the outer brows do not rise: no lines there);
 *   AU 9+10 (upper lip raised, FAP 51 = -60, -120, -180 with the nose wings, FAP 61 = 90): the
 *        nasolabial furrows darker, more at each step;
 *   AU 23/24 (lower lip pushed up, FAP 52 = 100, 200, 300, jaw closed): the lips less red. */
static void test_action_unit_cues_rise_with_their_faps(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    int tested = 0;
    for (int id = 1; id <= 8 && tested < 6; id++) {
        EfShape n;
        EfImage *img;
        EfSynthRenderer *r = london_renderer(data, id, &img, &n);
        if (!r) continue;
        EfImage *out = ef_image_clone(img);
        const double zero[12] = {0};
        assert_int_equal(ef_synth_renderer_fap(r, NULL, zero, out, NULL), 0);
        assert_memory_equal(ef_image_u8(out), ef_image_u8(img), (size_t)img->width * img->height * 3);
        double mid[4] = {0}, side[4] = {0}, nl[4] = {0}, red[4] = {0};
        for (int k = 1; k <= 3; k++) {
            double f[12] = {0};
            f[3] = 40.0 * k, f[5] = -50; /* FAP 31, 35 */
            mid[k] = app_diff(r, &n, f, out, fh_mid);
            side[k] = app_diff(r, &n, f, out, fh_side);
            double g[12] = {0};
            g[7] = -60.0 * k, g[11] = 90; /* FAP 51, 61 */
            nl[k] = app_diff(r, &n, g, out, nasolab);
            double h[12] = {0};
            h[8] = 100.0 * k; /* FAP 52 */
            red[k] = app_diff(r, &n, h, out, lip_red);
        }
        fprintf(stderr, "London %03d AU1 mid %.1f %.1f %.1f (sides %.1f %.1f %.1f); AU9+10 nasolabial luma %.2f %.2f %.2f; "
                        "AU23/24 lip R-G %.2f %.2f %.2f\n",
                id, mid[1], mid[2], mid[3], side[1], side[2], side[3], nl[1], nl[2], nl[3], red[1], red[2], red[3]);
        for (int k = 1; k <= 3; k++) {
            assert_true(mid[k] > mid[k - 1]);
            assert_true(nl[k] < nl[k - 1]);
            assert_true(red[k] < red[k - 1]);
        }
        assert_true(mid[3] > 15);          /* luma^2 */
        assert_true(mid[3] > 3 * side[3]); /* the middle, not the sides */
        assert_true(nl[3] < -3);           /* luma, over a band 4 times the furrow's width */
        assert_true(red[3] < -2.5);
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
        tested++;
    }
    assert_true(tested >= 6);
}

/* The teeth follow the lips' arc: in single_face's smile (test_smile_shows_teeth's FAPs) the
 * upper teeth's lower edge (the last bright pixel going down each column from the drawn upper
 * lip) lies higher toward the raised corners than in the middle, by more than a pixel: an arc,
 * not a straight band. */
static void test_teeth_follow_the_lip_arc(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    double f[12] = {0};
    EfShape n;
    EfImage *img;
    EfSynthRenderer *r = single_face_renderer(data, &n, &img);
    EfImage *out = ef_image_clone(img);
    f[0] = 100, f[7] = -470, f[8] = -488, f[9] = 250, f[10] = 400;
    assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
    const EfShape *d = ef_synth_renderer_drawn_shape(r);
    const double w = d->x[64] - d->x[60];
    double edge[3];
    const double at[3] = {0.5, 0.2, 0.8};
    for (int k = 0; k < 3; k++) {
        const int x = (int)lround(d->x[60] + at[k] * w);
        /* from the drawn inner upper lip at this column (linear between its points) down */
        int y0 = (int)floor(fmin(d->y[61], fmin(d->y[62], d->y[63]))), y1 = (int)ceil(fmax(d->y[65], fmax(d->y[66], d->y[67])));
        int last = -1, seen = 0;
        for (int y = y0; y <= y1; y++) {
            const double l = rect_luma(out, x, x, y, y);
            if (l > 150) seen = 1, last = y;
            else if (seen && l < 110) break;
        }
        assert_true(last >= 0);
        edge[k] = last;
    }
    fprintf(stderr, "smile teeth edge rows: middle %.0f, image-left side %.0f, right side %.0f\n", edge[0], edge[1], edge[2]);
    assert_true(edge[1] < edge[0] - 1);
    assert_true(edge[2] < edge[0] - 1);
    ef_image_free(out);
    ef_synth_renderer_free(r);
    ef_image_free(img);
}

/* A raised upper lid shows the iris' top where it uncovers the iris, the white beside it: with
 * FAP 19 = -300 (AU 5), the uncovered pixels (in the drawn opening, not the neutral's) within
 * 0.08 eye widths of the neutral iris' column (the mean column of the darkest third of the
 * neutral eye's pixels, found here independently) are darker by more than 15 luma than those
 * farther than 0.21 eye widths from it (sclera: the iris' radius is 0.195 eye widths).
 * Before, the whole uncovered band was sclera: a white line drawn over the iris. On 6 London
 * faces. */
static void test_raised_lid_shows_the_iris_top(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    int tested = 0;
    for (int id = 1; id <= 8 && tested < 6; id++) {
        EfShape pts;
        EfImage *img;
        EfSynthRenderer *r = london_renderer(data, id, &img, &pts);
        if (!r) continue;
        EfImage *out = ef_image_clone(img);
        double f[12] = {0};
        f[1] = -300;
        assert_int_equal(ef_synth_renderer_fap(r, NULL, f, out, NULL), 0);
        const EfShape *d = ef_synth_renderer_drawn_shape(r);
        for (int e = 0; e < 2; e++) {
            const int first = e ? 42 : 36;
            const double ew = hypot(pts.x[first + 3] - pts.x[first], pts.y[first + 3] - pts.y[first]);
            /* the neutral iris' column: luma histogram of the eye, the darkest third's mean x */
            int hist[256] = {0}, n = 0;
            for (int y = 0; y < img->height; y++)
                for (int x = 0; x < img->width; x++)
                    if (in_eye(&pts, first, 0, x, y)) hist[(int)lround(rect_luma(img, x, x, y, y))]++, n++;
            int thr = 0, acc = 0;
            while (thr < 255 && (acc += hist[thr]) < n / 3) thr++;
            double sx = 0;
            int nd = 0;
            for (int y = 0; y < img->height; y++)
                for (int x = 0; x < img->width; x++)
                    if (in_eye(&pts, first, 0, x, y) && rect_luma(img, x, x, y, y) <= thr) sx += x, nd++;
            assert_true(nd > 4);
            const double ix = sx / nd;
            double lc = 0, ls = 0, ln = 0;
            int nc = 0, ns = 0;
            for (int y = 0; y < img->height; y++)
                for (int x = 0; x < img->width; x++) {
                    if (!in_eye(d, first, 1.0, x, y) || in_eye(&pts, first, -1.0, x, y)) continue;
                    const double l = rect_luma(out, x, x, y, y);
                    if (fabs(x - ix) < 0.08 * ew) lc += l, nc++;
                    else if (fabs(x - ix) > 0.21 * ew) ls += l, ln += rect_luma(img, x, x, y, y), ns++;
                }
            fprintf(stderr, "London %03d eye %d uncovered: over the iris luma %.0f (%d px), beside it %.0f (%d px; lid there %.0f)\n",
                    id, e, nc ? lc / nc : 0, nc, ns ? ls / ns : 0, ns, ns ? ln / ns : 0);
            assert_true(nc > 2 && ns >= 2);
            assert_true(lc / nc < ls / ns - 15);
        }
        ef_image_free(out);
        ef_synth_renderer_free(r);
        ef_image_free(img);
        tested++;
    }
    assert_true(tested >= 6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mouth_interior_when_lips_part),
        cmocka_unit_test(test_no_fold_at_extremes_and_round_trip),
        cmocka_unit_test(test_resize_fit_keeps_aspect),
        cmocka_unit_test(test_no_fold_at_real_extremes),
        cmocka_unit_test(test_smile_corners_move),
        cmocka_unit_test(test_smile_shows_teeth),
        cmocka_unit_test(test_forehead_lines_rise_with_brow_raise),
        cmocka_unit_test(test_background_stays_still),
        cmocka_unit_test(test_eyes_open_over_a_fixed_eyeball),
        cmocka_unit_test(test_export_side_by_side),
        cmocka_unit_test(test_export_faps),
        cmocka_unit_test(test_action_unit_cues_rise_with_their_faps),
        cmocka_unit_test(test_teeth_follow_the_lip_arc),
        cmocka_unit_test(test_raised_lid_shows_the_iris_top),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
