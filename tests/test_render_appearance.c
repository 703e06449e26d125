/* The renderer's appearance (synth/render.h, synth/appearance*): teeth in a smile and along
 * the lips' arc, forehead lines with a brow raise, eyes opening over a fixed eyeball, the
 * action units' cues rising with their FAPs, a raised lid uncovering the iris' top. */
#include "tests/render_util.h"

/* Mean luma of out in the band between depth a and b (pixels below the drawn inner upper lip
 * 62, image y) over the middle +-frac of the drawn inner mouth width. */
static double band_luma(const EfImage *out, const EfShape *d, double a, double b, double u0, double u1)
{
    const double w = d->x[64] - d->x[60];
    return rect_luma(out, (int)ceil(d->x[60] + u0 * w), (int)floor(d->x[60] + u1 * w), (int)ceil(d->y[62] + a),
                     (int)floor(d->y[62] + b));
}

/* single_face.mp4's real smile (FAP 3 = 100, 51 = -470, 52 = -488, 53 = 250, 59 = 400, into f)
 * rendered on its neutral: the renderer, *n the neutral's points, *img the neutral, *out the
 * smile. */
static EfSynthRenderer *single_face_smile(const char *data, double f[12], EfShape *n, EfImage **img, EfImage **out)
{
    EfSynthRenderer *r = single_face_renderer(data, n, img);
    *out = ef_image_clone(*img);
    f[0] = 100, f[7] = -470, f[8] = -488, f[9] = 250, f[10] = 400;
    assert_int_equal(ef_synth_renderer_fap(r, NULL, f, *out, NULL), 0);
    return r;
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
    EfImage *img, *out;
    EfSynthRenderer *r = single_face_smile(data, f, &n, &img, &out);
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
    const FaceFrame fr = face_frame(n);
    const double iod = fr.iod, ux = fr.ux, uy = fr.uy, ox = fr.ox, oy = fr.oy;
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
    LondonFace lf = {.data = data, .last = 8, .want = 0};
    while (london_next(&lf)) {
        double prev = -1, act[EF_SYNTH_APP_UNITS], d[4];
        const double e0 = crease_energy(lf.img, &lf.pts, -0.7, 0.7, -1.05, -0.55);
        for (int step = 0; step < 4; step++) {
            double f[12] = {0};
            f[3] = f[4] = f[5] = 60.0 * step; /* FAP 31, 33, 35 */
            assert_int_equal(ef_synth_renderer_set_appearance(lf.r, EF_SYNTH_APPEARANCE_FULL), 0);
            assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, f, lf.out, NULL), 0);
            ef_synth_renderer_activations(lf.r, act);
            if (step == 0) {
                assert_true(act[0] == 0);
                assert_memory_equal(ef_image_u8(lf.out), ef_image_u8(lf.img), (size_t)lf.img->width * lf.img->height * 3);
            } else {
                assert_true(act[0] > prev);
            }
            prev = act[0];
            const double e_full = crease_energy(lf.out, &lf.pts, -0.7, 0.7, -1.05, -0.55);
            assert_int_equal(ef_synth_renderer_set_appearance(lf.r, EF_SYNTH_APPEARANCE_NONE), 0);
            assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, f, lf.out, NULL), 0);
            ef_synth_renderer_activations(lf.r, act);
            assert_true(act[0] == 0);
            d[step] = e_full - crease_energy(lf.out, &lf.pts, -0.7, 0.7, -1.05, -0.55);
        }
        fprintf(stderr, "London %03d forehead crease energy, full - geometry only: %.2f %.2f %.2f %.2f (neutral %.2f)\n",
                lf.id, d[0], d[1], d[2], d[3], e0);
        assert_true(d[0] == 0);
        for (int step = 1; step < 4; step++) assert_true(d[step] > d[step - 1]);
        assert_true(d[3] > 20); /* luma^2: lines of about a tenth of the skin's luma */
    }
    assert_true(lf.tested >= 6);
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
 * surprise), the pixels the neutral showed clearly (inside both openings, 1.5 px in, and 7 px
 * inside the neutral's: past its lash line and the lid's shadow, which move with the lid,
 * render_eyes.c) keep the neutral's bytes (the iris is not stretched, as the warp alone
 * stretched it), and the lids uncover a band of eyeball. On 6 London faces. */
static void test_eyes_open_over_a_fixed_eyeball(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    LondonFace lf = {.data = data, .last = 8, .want = 6};
    while (london_next(&lf)) {
        double f[12] = {0};
        f[1] = -300; /* FAP 19 close_t_l_eyelid: up */
        assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, f, lf.out, NULL), 0);
        const EfShape *d = ef_synth_renderer_drawn_shape(lf.r);
        long same = 0, band = 0;
        double band_out = 0, band_in = 0;
        for (int e = 0; e < 2; e++) {
            const int first = e ? 42 : 36;
            for (int y = 0; y < lf.img->height; y++)
                for (int x = 0; x < lf.img->width; x++) {
                    const int in_n = in_eye(&lf.pts, first, 1.5, x, y), in_d = in_eye(d, first, 1.5, x, y);
                    const size_t i = ((size_t)y * lf.img->width + x) * 3;
                    if (in_n && in_d && in_eye(&lf.pts, first, 7, x, y)) {
                        assert_memory_equal(ef_image_u8(lf.out) + i, ef_image_u8(lf.img) + i, 3);
                        same++;
                    } else if (in_d && !in_eye(&lf.pts, first, -1.5, x, y)) {
                        band_out += rect_luma(lf.out, x, x, y, y);
                        band_in += rect_luma(lf.img, x, x, y, y);
                        band++;
                    }
                }
        }
        fprintf(stderr, "London %03d eyes: %ld px kept, %ld uncovered: luma %.0f (lid there %.0f)\n", lf.id, same, band,
                band ? band_out / band : 0, band ? band_in / band : 0);
        assert_true(same > 50);
        assert_true(band > 10);
        /* the band is not sclera throughout: over the iris it shows the iris' top
         * (test_raised_lid_shows_the_iris_top checks both parts) */
    }
    assert_true(lf.tested >= 6);
}

/* Mean over a face-frame box (s0..s1 along the eyes, t0..t1 down, eye distances from the
 * eye-centre midpoint of n) of channel c (0..2) minus k x channel 1 of img: luma when c < 0. */
static double frame_mean(const EfImage *img, const EfShape *n, double s0, double s1, double t0, double t1, int c, double k)
{
    const FaceFrame fr = face_frame(n);
    const double iod = fr.iod, ux = fr.ux, uy = fr.uy, ox = fr.ox, oy = fr.oy;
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
    const FaceFrame fr = face_frame(n);
    const double t51 = (n->y[51] - fr.oy) / fr.iod, t57 = (n->y[57] - fr.oy) / fr.iod;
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
    LondonFace lf = {.data = data, .last = 8, .want = 6};
    while (london_next(&lf)) {
        const double zero[12] = {0};
        assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, zero, lf.out, NULL), 0);
        assert_memory_equal(ef_image_u8(lf.out), ef_image_u8(lf.img), (size_t)lf.img->width * lf.img->height * 3);
        double mid[4] = {0}, side[4] = {0}, nl[4] = {0}, red[4] = {0};
        for (int k = 1; k <= 3; k++) {
            double f[12] = {0};
            f[3] = 40.0 * k, f[5] = -50; /* FAP 31, 35 */
            mid[k] = app_diff(lf.r, &lf.pts, f, lf.out, fh_mid);
            side[k] = app_diff(lf.r, &lf.pts, f, lf.out, fh_side);
            double g[12] = {0};
            g[7] = -60.0 * k, g[11] = 90; /* FAP 51, 61 */
            nl[k] = app_diff(lf.r, &lf.pts, g, lf.out, nasolab);
            double h[12] = {0};
            h[8] = 100.0 * k; /* FAP 52 */
            red[k] = app_diff(lf.r, &lf.pts, h, lf.out, lip_red);
        }
        fprintf(stderr, "London %03d AU1 mid %.1f %.1f %.1f (sides %.1f %.1f %.1f); AU9+10 nasolabial luma %.2f %.2f %.2f; "
                        "AU23/24 lip R-G %.2f %.2f %.2f\n",
                lf.id, mid[1], mid[2], mid[3], side[1], side[2], side[3], nl[1], nl[2], nl[3], red[1], red[2], red[3]);
        for (int k = 1; k <= 3; k++) {
            assert_true(mid[k] > mid[k - 1]);
            assert_true(nl[k] < nl[k - 1]);
            assert_true(red[k] < red[k - 1]);
        }
        assert_true(mid[3] > 15);          /* luma^2 */
        assert_true(mid[3] > 3 * side[3]); /* the middle, not the sides */
        assert_true(nl[3] < -3);           /* luma, over a band 4 times the furrow's width */
        assert_true(red[3] < -2.5);
    }
    assert_true(lf.tested >= 6);
}

/* The teeth follow the lips' arc: in single_face's smile (test_smile_shows_teeth's FAPs) the
 * upper teeth's lower edge (going down each column from the drawn upper lip, the last pixel
 * over 0.82 of the brightest so far before one under 0.6 of it) lies higher toward the raised
 * corners than in the middle, by more than a pixel: an arc, not a straight band. */
static void test_teeth_follow_the_lip_arc(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    double f[12] = {0};
    EfShape n;
    EfImage *img, *out;
    EfSynthRenderer *r = single_face_smile(data, f, &n, &img, &out);
    const EfShape *d = ef_synth_renderer_drawn_shape(r);
    const double w = d->x[64] - d->x[60];
    double edge[3];
    const double at[3] = {0.5, 0.2, 0.8};
    for (int k = 0; k < 3; k++) {
        const int x = (int)lround(d->x[60] + at[k] * w);
        /* from the drawn inner upper lip at this column (linear between its points) down */
        int y0 = (int)floor(fmin(d->y[61], fmin(d->y[62], d->y[63]))), y1 = (int)ceil(fmax(d->y[65], fmax(d->y[66], d->y[67])));
        /* bright / dark against the brightest pixel so far down the column (the teeth darken
         * toward the corners along the dental arch: render_mouth.c's buccal corridor) */
        double top = 0;
        int last = -1;
        for (int y = y0; y <= y1; y++) {
            const double l = rect_luma(out, x, x, y, y);
            top = fmax(top, l);
            if (l > 0.82 * top) last = y;
            else if (l < 0.6 * top) break;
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
    LondonFace lf = {.data = data, .last = 8, .want = 6};
    while (london_next(&lf)) {
        double f[12] = {0};
        f[1] = -300;
        assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, f, lf.out, NULL), 0);
        const EfShape *d = ef_synth_renderer_drawn_shape(lf.r);
        for (int e = 0; e < 2; e++) {
            const int first = e ? 42 : 36;
            const double ew = hypot(lf.pts.x[first + 3] - lf.pts.x[first], lf.pts.y[first + 3] - lf.pts.y[first]);
            /* the neutral iris' column: luma histogram of the eye, the darkest third's mean x */
            int hist[256] = {0}, n = 0;
            for (int y = 0; y < lf.img->height; y++)
                for (int x = 0; x < lf.img->width; x++)
                    if (in_eye(&lf.pts, first, 0, x, y)) hist[(int)lround(rect_luma(lf.img, x, x, y, y))]++, n++;
            int thr = 0, acc = 0;
            while (thr < 255 && (acc += hist[thr]) < n / 3) thr++;
            double sx = 0;
            int nd = 0;
            for (int y = 0; y < lf.img->height; y++)
                for (int x = 0; x < lf.img->width; x++)
                    if (in_eye(&lf.pts, first, 0, x, y) && rect_luma(lf.img, x, x, y, y) <= thr) sx += x, nd++;
            assert_true(nd > 4);
            const double ix = sx / nd;
            double lc = 0, ls = 0, ln = 0;
            int nc = 0, ns = 0;
            for (int y = 0; y < lf.img->height; y++)
                for (int x = 0; x < lf.img->width; x++) {
                    if (!in_eye(d, first, 1.0, x, y) || in_eye(&lf.pts, first, -1.0, x, y)) continue;
                    const double l = rect_luma(lf.out, x, x, y, y);
                    if (fabs(x - ix) < 0.08 * ew) lc += l, nc++;
                    else if (fabs(x - ix) > 0.21 * ew) ls += l, ln += rect_luma(lf.img, x, x, y, y), ns++;
                }
            fprintf(stderr, "London %03d eye %d uncovered: over the iris luma %.0f (%d px), beside it %.0f (%d px; lid there %.0f)\n",
                    lf.id, e, nc ? lc / nc : 0, nc, ns ? ls / ns : 0, ns, ns ? ln / ns : 0);
            assert_true(nc > 2 && ns >= 2);
            assert_true(lc / nc < ls / ns - 15);
        }
    }
    assert_true(lf.tested >= 6);
}

/* AU 15's folds below the lip corners come with a corner pulled down, not with one an opening
 * jaw drags down: the real jaw-drop window's apex (FAP 3 871, 52 -1304, 59 -540; no AU 15 in
 * it, docs/simulate.md) reports no depressor (unit 5), sadness' lowered corners with the jaw
 * closed (59 -250) and the same corners lowered further on a half-open jaw (3 400, 59 -500) do.
 * Until session 18 the jaw drop reported it at full strength (1.5). */
static void test_depressor_only_beyond_the_jaw(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    LondonFace lf = {.data = data, .last = 8, .want = 4};
    while (london_next(&lf)) {
        double act[3][EF_SYNTH_APP_UNITS];
        double f[3][12] = {{0}};
        f[0][0] = 871, f[0][8] = -1304, f[0][10] = -540; /* FAP 3, 52, 59 */
        f[1][10] = -250;
        f[2][0] = 400, f[2][10] = -500;
        for (int k = 0; k < 3; k++) {
            assert_int_equal(ef_synth_renderer_fap(lf.r, NULL, f[k], lf.out, NULL), 0);
            ef_synth_renderer_activations(lf.r, act[k]);
        }
        fprintf(stderr, "London %03d depressor: jaw drop %.2f, sad corners %.2f, corners beyond a half-open jaw %.2f\n", lf.id,
                act[0][5], act[1][5], act[2][5]);
        assert_true(act[0][5] < 0.05);
        assert_true(act[1][5] > 1.0);
        assert_true(act[2][5] > 1.0);
    }
    assert_true(lf.tested >= 4);
}

EF_TEST_MAIN(test_smile_shows_teeth, test_forehead_lines_rise_with_brow_raise,
             test_eyes_open_over_a_fixed_eyeball, test_action_unit_cues_rise_with_their_faps,
             test_teeth_follow_the_lip_arc, test_raised_lid_shows_the_iris_top, test_depressor_only_beyond_the_jaw)
