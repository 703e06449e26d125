/* Tests for the tracker's detection: "no face" for garbage, tiny and faceless images, the
 * detector's gating, border and calibration, the dlib fit, and `emofap detect`. */
#include "tests/tracker_util.h"
#include "tracker/validator_internal.h"

static void test_no_face_for_garbage_tiny_and_faceless_images(void **state)
{
    (void)state;
    EfTracker *t = load_model();
    EfShape s;
    EfFitInfo fi;
    unsigned seed = 9;
    EfImage *noise = ef_image_new(320, 240, 1, EF_PIX_U8), *flat = ef_image_new(320, 240, 1, EF_PIX_U8),
            *tiny = ef_image_new(20, 20, 1, EF_PIX_U8), *stripes = ef_image_new(640, 480, 1, EF_PIX_U8);
    for (int i = 0; i < 320 * 240; i++) ef_image_u8(noise)[i] = (uint8_t)(255 * urand(&seed));
    memset(flat->data, 128, 320 * 240);
    for (int i = 0; i < 640 * 480; i++) ef_image_u8(stripes)[i] = ((i % 640) / 16) % 2 ? 220 : 30;
    EfImage *imgs[] = {noise, flat, tiny, stripes};
    for (int k = 0; k < 4; k++) {
        assert_int_equal(ef_tracker_detect(t, imgs[k], &s, NULL, &fi), EF_ERR_NOFACE);
        assert_non_null(strstr(ef_error_message(), "no face"));
        EfTrackState st;
        ef_tracker_state_reset(&st);
        assert_int_equal(ef_tracker_track(t, imgs[k], &st, &s, &fi), 0);
        assert_int_equal(fi.status, EF_TRACK_LOST);
        ef_image_free(imgs[k]);
    }
    /* a real photograph without a face (when the system has one) */
    const char *cars = "/usr/share/doc/libdlib19.1/examples/mmod_cars_test_image.jpg";
    if (ef_is_file(cars)) {
        EfImage *g = ef_image_read(cars, 1);
        assert_non_null(g);
        assert_int_equal(ef_tracker_detect(t, g, &s, NULL, &fi), EF_ERR_NOFACE);
        ef_image_free(g);
    }
    /* a frame too small for a face while tracking is 'lost', not an error (and never read
     * outside the image: a 1-pixel-wide image has no 2 x 2 bilinear neighbourhood) */
    EfImage *face = ef_image_new(64, 64, 1, EF_PIX_U8);
    EfShape good;
    ef_tracker_shape_from_box(t, (const double[4]){8, 8, 48, 48}, &good);
    ef_image_free(face);
    const int sizes[][2] = {{1, 1}, {640, 1}, {1, 480}, {2, 2}, {20, 20}};
    for (int k = 0; k < 5; k++) {
        EfImage *sm = ef_image_new(sizes[k][0], sizes[k][1], 1, EF_PIX_U8);
        EfTrackState st;
        ef_tracker_state_reset(&st);
        st.shape = good;
        st.have = 1;
        assert_int_equal(ef_tracker_track(t, sm, &st, &s, &fi), 0);
        assert_int_equal(fi.status, EF_TRACK_LOST);
        s = good;
        int want = sizes[k][0] < 2 || sizes[k][1] < 2 ? EF_ERR_RANGE : 0;
        assert_int_equal(ef_tracker_fit(t, sm, &s, -1, NULL), want);
        ef_image_free(sm);
    }
    /* a collapsed start shape (all zeros: a frame with no face) is an argument error, not NaN */
    EfImage *g64 = ef_image_new(64, 64, 1, EF_PIX_U8);
    unsigned char pin[EF_SHAPE_N] = {0};
    pin[8] = 1;
    memset(&s, 0, sizeof s);
    assert_int_equal(ef_tracker_fit(t, g64, &s, -1, NULL), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "degenerate"));
    assert_int_equal(ef_tracker_refit_pinned(t, g64, &s, pin, NULL), EF_ERR_RANGE);
    assert_int_equal(ef_tracker_refit_pinned(t, NULL, &s, pin, NULL), EF_ERR_RANGE);
    ef_image_free(g64);
    /* wrong pixel type is an argument error, not a crash */
    EfImage *rgb = ef_image_new(64, 64, 3, EF_PIX_U8);
    assert_int_equal(ef_tracker_detect(t, rgb, &s, NULL, &fi), EF_ERR_RANGE);
    ef_image_free(rgb);
    ef_tracker_free(t);
}

/* ---- the commands ---- */

/* A fit record with random quality terms (the calibration tests): shape d2, cost, validator score,
 * per-point costs, the first nparts part d2s, motion and jaw edge, drawn from seed in that order. */
static void random_fit(EfFitInfo *f, int nparts, unsigned *seed)
{
    memset(f, 0, sizeof *f);
    f->shape_d2 = 4 * urand(seed);
    f->cost = 0.3 + urand(seed);
    f->val_score = 0.2 * urand(seed);
    for (int i = 0; i < EF_SHAPE_N; i++) f->point_cost[i] = 0.2 + 2 * urand(seed);
    for (int p = 0; p < nparts; p++) f->part_d2[p] = 3 * urand(seed);
    f->motion = 0.05 * urand(seed);
    f->jaw_edge = 0.5 * urand(seed);
}

/* Issue 13: detector choice, faceless frames, loss and recovery through gating, a face leaving
 * the frame, the quality calibration (against a closed form, with a sub-model and the motion term;
 * "calib 9" and "calib 11" models read with 0 for the terms they lack) and the per-point confidences. */
static void test_detector_gating_border_and_calibration(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfTracker *t = load_model();
#ifdef EF_HAVE_DLIB
    assert_string_equal(ef_tracker_detector_name(t), "dlib-hog");
#endif
    EfImage *g[3];
    EfShape ref[3];
    int h;
    const int w = single_face_gray(data, 3, g, ref, &h);
    /* the face of frame 2 painted out (box of dlib's points grown by 40%): no face there */
    EfImage *blank = ef_image_new(w, h, 1, EF_PIX_U8);
    memcpy(blank->data, g[1]->data, (size_t)w * h);
    double x0, y0, x1, y1;
    ef_shape_bbox(&ref[1], &x0, &y0, &x1, &y1);
    double mx = 0.4 * (x1 - x0), my = 0.4 * (y1 - y0);
    for (int y = (int)fmax(0, y0 - 2 * my); y < (int)fmin(h, y1 + my); y++)
        for (int x = (int)fmax(0, x0 - mx); x < (int)fmin(w, x1 + mx); x++) ef_image_u8(blank)[(size_t)y * w + x] = 128;
    EfShape s, last;
    EfFitInfo fi;
    assert_int_equal(ef_tracker_detect(t, blank, &s, NULL, &fi), EF_ERR_NOFACE);
    /* track: detected, then the face vanishes (lost, the last good shape kept), then returns */
    EfTrackState st;
    ef_tracker_state_reset(&st);
    assert_int_equal(ef_tracker_track(t, g[0], &st, &s, &fi), 0);
    assert_int_equal(fi.status, EF_TRACK_DETECTED);
    assert_true(ef_shape_nme(&s, &ref[0]) < 0.08);
    assert_true(fi.quality > 0 && fi.quality < 1 && fi.nme_hat >= 0);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fi.point_conf[i] > 0 && fi.point_conf[i] <= 1);
    last = s;
    assert_int_equal(ef_tracker_track(t, blank, &st, &s, &fi), 0);
    assert_int_equal(fi.status, EF_TRACK_LOST);
    assert_memory_equal(&s, &last, sizeof s);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fi.point_conf[i] == 0);
    assert_int_equal(ef_tracker_track(t, g[2], &st, &s, &fi), 0);
    assert_int_not_equal(fi.status, EF_TRACK_LOST);
    assert_true(ef_shape_nme(&s, &ref[2]) < 0.08);
    /* the face half out of the frame (shifted left by its centre): lost, not squeezed inside */
    double cx = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) cx += ref[2].x[i] / EF_SHAPE_N;
    EfImage *shifted = ef_image_new(w, h, 1, EF_PIX_U8);
    int sh = (int)cx;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            ef_image_u8(shifted)[(size_t)y * w + x] = x + sh < w ? ef_image_u8(g[2])[(size_t)y * w + x + sh] : 128;
    EfTrackState st2 = st;
    for (int i = 0; i < EF_SHAPE_N; i++) st2.shape.x[i] -= sh; /* as if it had moved there smoothly */
    assert_int_equal(ef_tracker_track(t, shifted, &st2, &s, &fi), 0);
    assert_int_equal(fi.status, EF_TRACK_LOST);
    /* calibration: with nme = 0.01 + 0.02 shape_d2 + 0.01 mouth d2 + 0.3 motion (+ 0.002 eye d2,
     * which the calibration leaves out), the calibrated prediction of any new fit is the plane
     * without the eye term, up to that term's share (ridge shrinkage 1e-3); the eye weight is
     * exactly 0 although it would explain part of the error */
    EfFitInfo fits[60];
    double nme[60];
    unsigned seed = 5;
    for (int k = 0; k < 60; k++) {
        random_fit(&fits[k], 3, &seed);
        nme[k] = 0.01 + 0.02 * fits[k].shape_d2 + 0.01 * fits[k].part_d2[0] + 0.3 * fits[k].motion +
                 0.04 * fits[k].jaw_edge + 0.002 * 0.5 * (fits[k].part_d2[1] + fits[k].part_d2[2]);
    }
    assert_int_equal(ef_tracker_calibrate(t, fits, nme, 10), EF_ERR_RANGE);
    assert_int_equal(ef_tracker_calibrate(t, fits, nme, 60), 0);
    s = ref[2];
    assert_int_equal(ef_tracker_fit(t, g[2], &s, 1, &fi), 0);
    assert_true(fi.motion == 0); /* a single fit has no previous frame */
    /* the eye term's mean (0.002 x its mean 1.5 over the fits) moves into the bias */
    double closed = 0.01 + 0.003 + 0.02 * fi.shape_d2 + 0.01 * fi.part_d2[0] + 0.04 * fi.jaw_edge;
    fprintf(stderr, "  calibrated: nme_hat %.5f, closed form %.5f (mouth d2 %.3f, jaw edge %.4f)\n", fi.nme_hat, closed,
            fi.part_d2[0], fi.jaw_edge);
    assert_true(fi.jaw_edge > 0); /* computed on every fit (the closed form above checks its weight) */
    assert_true(fi.part_d2[0] > 0 && fi.part_d2[1] > 0 && fi.part_d2[2] > 0); /* the default model refines */
    assert_true(fabs(fi.nme_hat - closed) < 2e-3);
    assert_true(fabs(fi.quality - 1 / (1 + exp((fi.nme_hat - 0.08) / 0.02))) < 1e-12);
    /* a tracked frame's motion term: frame 3 from frame 1's reference shape, against the least-
     * squares similarity in closed form (complex numbers: z = sum conj(a) b / sum |a|^2, centred) */
    EfTrackState st3;
    ef_tracker_state_reset(&st3);
    st3.shape = ref[0];
    st3.have = 1;
    EfFitInfo ft;
    assert_int_equal(ef_tracker_track(t, g[2], &st3, &s, &ft), 0);
    assert_int_equal(ft.status, EF_TRACK_FIT);
    {
        double ax = 0, ay = 0, bx = 0, by = 0;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            ax += ref[0].x[i] / EF_SHAPE_N, ay += ref[0].y[i] / EF_SHAPE_N;
            bx += s.x[i] / EF_SHAPE_N, by += s.y[i] / EF_SHAPE_N;
        }
        double zr = 0, zi = 0, aa = 0;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            double pr = ref[0].x[i] - ax, pi = ref[0].y[i] - ay, qr = s.x[i] - bx, qi = s.y[i] - by;
            zr += pr * qr + pi * qi;
            zi += pr * qi - pi * qr;
            aa += pr * pr + pi * pi;
        }
        zr /= aa, zi /= aa;
        double ss = 0;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            double pr = ref[0].x[i] - ax, pi = ref[0].y[i] - ay;
            ss += pow(s.x[i] - bx - (zr * pr - zi * pi), 2) + pow(s.y[i] - by - (zr * pi + zi * pr), 2);
        }
        double want = sqrt(ss / EF_SHAPE_N) / ef_shape_interocular_outer(&s);
        fprintf(stderr, "  motion frame 1 -> 3: %.6f, closed form %.6f\n", ft.motion, want);
        assert_true(want > 1e-3 && fabs(ft.motion - want) < 1e-9);
        double closed3 = 0.01 + 0.003 + 0.02 * ft.shape_d2 + 0.01 * ft.part_d2[0] + 0.3 * ft.motion + 0.04 * ft.jaw_edge;
        assert_true(fabs(ft.nme_hat - closed3) < 2e-3);
        assert_true(fabs(ft.quality - 1 / (1 + exp((ft.nme_hat - 0.08) / 0.02))) < 1e-12);
    }
    /* no motion after a lost frame, nor on a first detection */
    {
        EfTrackState sl = st3;
        sl.lost = 1;
        EfShape s2;
        EfFitInfo fl;
        assert_int_equal(ef_tracker_track(t, g[2], &sl, &s2, &fl), 0);
        assert_int_not_equal(fl.status, EF_TRACK_LOST);
        assert_true(fl.motion == 0);
        ef_tracker_state_reset(&sl);
        assert_int_equal(ef_tracker_track(t, g[2], &sl, &s2, &fl), 0);
        assert_int_equal(fl.status, EF_TRACK_DETECTED);
        assert_true(fl.motion == 0);
    }
    /* model files from before the sub-model terms ("calib 9"), before the motion term ("calib 11")
     * and before the jaw edge ("calib 12") read with 0 for the terms they lack */
    {
        const char *d = ef_test_tmpdir("trk-calib");
        char mp[600];
        snprintf(mp, sizeof mp, "%s/m.asm", d);
        assert_int_equal(ef_tracker_save(t, mp), 0);
        size_t len;
        char *txt = ef_read_file(mp, 1 << 26, &len);
        assert_non_null(txt);
        char *c = strstr(txt, "\ncalib 13\n");
        assert_non_null(c);
        double cal[13];
        char *q = c + strlen("\ncalib 13\n"), *end;
        for (int k = 0; k < 13; k++) {
            cal[k] = strtod(q, &end);
            assert_true(end > q);
            q = end;
        }
        assert_true(cal[10] == 0 && fabs(cal[11] - 0.3) < 0.02 && fabs(cal[12] - 0.04) < 0.004);
        static const int old_nc[] = {9, 11, 12};
        for (int oi = 0; oi < 3; oi++) {
            int nc = old_nc[oi];
            char *old = malloc(len + 64);
            assert_non_null(old);
            int off = snprintf(old, len + 64, "%.*s\ncalib %d\n", (int)(c - txt), txt, nc);
            for (int k = 0; k < nc; k++) off += snprintf(old + off, len + 64 - (size_t)off, k ? " %.17g" : "%.17g", cal[k]);
            memcpy(old + off, q, len - (size_t)(q - txt)); /* the rest from the row's newline */
            off += (int)(len - (size_t)(q - txt));
            EfTracker *to = ef_tracker_parse(old, (size_t)off, "calib-old.asm");
            assert_non_null(to);
            EfShape so;
            EfFitInfo fo;
            ef_tracker_state_reset(&st3);
            st3.shape = ref[0];
            st3.have = 1;
            assert_int_equal(ef_tracker_track(to, g[2], &st3, &so, &fo), 0);
            assert_memory_equal(&so, &s, sizeof s); /* the calibration decides nothing in the tracking */
            double want = ft.nme_hat - cal[12] * ft.jaw_edge;
            if (nc <= 11) want -= cal[11] * ft.motion;
            if (nc == 9) want -= cal[9] * ft.part_d2[0] + cal[10] * 0.5 * (ft.part_d2[1] + ft.part_d2[2]);
            assert_true(fabs(fo.nme_hat - want) < 1e-9);
            ef_tracker_free(to);
            free(old);
        }
        /* a calibration of another version (a newer emofap's) is a clear format error */
        c[8] = '4'; /* "\ncalib 13\n" -> "\ncalib 14\n" */
        assert_null(ef_tracker_parse(txt, len, "calib14.asm"));
        assert_int_equal(ef_error_code(), EF_ERR_FORMAT);
        fprintf(stderr, "  %s\n", ef_error_message());
        assert_non_null(strstr(ef_error_message(), "'calib 14': this build reads the quality calibration 'calib 13'"));
        ef_error_clear();
        free(txt);
    }
    /* a cascade chosen explicitly */
    assert_int_equal(ef_tracker_set_cascade(t, EF_TRACKER_DEFAULT_CASCADE), 0);
    assert_string_equal(ef_tracker_detector_name(t), "cascade");
    assert_int_equal(ef_tracker_detect(t, g[0], &s, NULL, &fi), 0);
    assert_true(ef_shape_nme(&s, &ref[0]) < 0.08);
    for (int f = 0; f < 3; f++) ef_image_free(g[f]);
    ef_image_free(blank);
    ef_image_free(shifted);
    ef_tracker_free(t);
}

/* The quality's jaw-edge term (ef_val_jaw_edge) against its closed form on a drawn face: a bright
 * disk (200) on a dark ground (50), a shape whose 17 jaw points lie on a circle of radius R about
 * the disk's centre (the other points inside it, the eye corners 36 / 45 200 px apart: a sample
 * step of 2 px). Away from the edge the central differences are 0, across it 150 (the step is
 * blurred over one pixel by the bilinear sampler, and a central difference spans two samples =
 * 4 px), so the term is log(151 / 1) when the disk's edge lies 0.06 eye distances outside
 * the jaw, and 0 when it lies on the jaw (a = 150 > o = 0), inside it (o = 0: only the outside
 * counts) or beyond the window (0.13 eye distances out). A flat image and a collapsed shape
 * give 0. */
static void test_quality_jaw_edge_term(void **state)
{
    (void)state;
    enum { W = 640, H = 640 };
    const double cx = 320, cy = 300, R = 200, iod = 200;
    double xy[2 * EF_SHAPE_N];
    for (int i = 0; i < 17; i++) { /* the jaw: the lower half-circle, image left to right */
        double a = M_PI * (1 - i / 16.0);
        xy[2 * i] = cx + R * cos(a);
        xy[2 * i + 1] = cy + R * sin(a);
    }
    for (int i = 17; i < EF_SHAPE_N; i++) { /* the inner points: a small cluster about the centre */
        xy[2 * i] = cx + 20 * cos(i);
        xy[2 * i + 1] = cy - 40 + 20 * sin(i);
    }
    xy[72] = cx - iod / 2, xy[73] = cy - 60, xy[90] = cx + iod / 2, xy[91] = cy - 60;
    uint8_t *px = malloc((size_t)W * H);
    assert_non_null(px);
    const double rr[] = {R + 0.06 * iod, R, R - 0.06 * iod, R + 0.13 * iod};
    const double want[] = {log(151.0), 0, 0, 0};
    for (int c = 0; c < 4; c++) {
        for (int y = 0; y < H; y++)
            for (int x = 0; x < W; x++) px[(size_t)y * W + x] = hypot(x - cx, y - cy) < rr[c] ? 200 : 50;
        double e = ef_val_jaw_edge(px, W, H, xy);
        fprintf(stderr, "  jaw edge, disk radius R %+.3f eye distances: %.6f (closed form %.6f)\n", (rr[c] - R) / iod, e,
                want[c]);
        assert_true(fabs(e - want[c]) < 1e-9);
    }
    memset(px, 90, (size_t)W * H);
    assert_true(ef_val_jaw_edge(px, W, H, xy) == 0);
    double z[2 * EF_SHAPE_N] = {0};
    assert_true(ef_val_jaw_edge(px, W, H, z) == 0);
    free(px);
}

/* The per-point confidence pooled over a neighbourhood (ef_val_point_conf), against the closed
 * form: points farther apart than half the eye distance keep their own cost's confidence; two
 * points 0.25 eye distances apart pool with weight (1 - 0.25^2 / 0.5^2)^2 = 0.5625; a covered
 * cluster (five points at 5x the cost) drags a visible point inside it down, not one outside. */
static void test_point_conf_pooled(void **state)
{
    (void)state;
    const double cref = 0.7, iod = 100;
    double xy[2 * EF_SHAPE_N], cost[EF_SHAPE_N], conf[EF_SHAPE_N];
    unsigned seed = 9;
    for (int i = 0; i < EF_SHAPE_N; i++) { /* a grid 2 eye distances apart */
        xy[2 * i] = 200.0 * (i % 9);
        xy[2 * i + 1] = 200.0 * (i / 9);
        cost[i] = 0.2 + 2 * urand(&seed);
    }
    xy[72] = 100, xy[73] = 5000, xy[90] = 100 + iod, xy[91] = 5000; /* points 36 and 45: the eye distance */
    xy[2] = xy[0] + 15, xy[3] = xy[1] + 20;                            /* point 1: 25 px from point 0 */
    ef_val_point_conf(xy, cost, cref, conf);
    for (int i = 2; i < EF_SHAPE_N; i++) {
        const double r = cost[i] / (3 * cref);
        assert_true(fabs(conf[i] - 1 / (1 + r * r)) < 1e-12);
    }
    const double w = 0.5625;
    for (int i = 0; i < 2; i++) {
        const double pooled = exp((log(cost[i]) + w * log(cost[1 - i])) / (1 + w)) / (3 * cref);
        fprintf(stderr, "  point %d: pooled confidence %.6f, closed form %.6f (own %.6f)\n", i, conf[i],
                1 / (1 + pooled * pooled), 1 / (1 + pow(cost[i] / (3 * cref), 2)));
        assert_true(fabs(conf[i] - 1 / (1 + pooled * pooled)) < 1e-12);
    }
    /* a cluster: points 10-14 within 0.1 eye distances of point 20's place, at 5x cost_ref; point
     * 20 at the training cost; point 21 a whole eye distance away */
    for (int i = 10; i <= 14; i++) {
        xy[2 * i] = 1000 + 4.0 * (i - 12), xy[2 * i + 1] = 3000, cost[i] = 5 * cref;
    }
    xy[40] = 1000, xy[41] = 3005, cost[20] = cref;
    xy[42] = 1000 + iod, xy[43] = 3000, cost[21] = cref;
    ef_val_point_conf(xy, cost, cref, conf);
    assert_true(conf[20] < 0.7 && fabs(conf[21] - 0.9) < 1e-12);
    /* a degenerate shape (no eye distance) or no cost_ref: each point's own cost */
    for (int i = 0; i < EF_SHAPE_N; i++) xy[2 * i] = xy[2 * i + 1] = 0;
    ef_val_point_conf(xy, cost, cref, conf);
    assert_true(fabs(conf[20] - 0.9) < 1e-12);
}

/* ef_val_point_conf on a far-apart grid at cost_ref with a cluster of five points 10-14 (4 px
 * apart, eye distance 100) at 5x cost_ref, point 14's place and cost given. */
static void conf_cluster(double x14, double c14, double *conf)
{
    const double cref = 0.7;
    double xy[2 * EF_SHAPE_N], cost[EF_SHAPE_N];
    for (int i = 0; i < EF_SHAPE_N; i++) {
        xy[2 * i] = 200.0 * (i % 9), xy[2 * i + 1] = 200.0 * (i / 9), cost[i] = cref;
    }
    xy[72] = 100, xy[73] = 5000, xy[90] = 200, xy[91] = 5000; /* points 36 and 45 */
    for (int i = 10; i <= 14; i++) xy[2 * i] = 1000 + 4.0 * (i - 12), xy[2 * i + 1] = 3000, cost[i] = 5 * cref;
    xy[28] = x14, cost[14] = c14;
    ef_val_point_conf(xy, cost, cref, conf);
}

/* A point cost that is not a number >= 0 (NaN, negative, infinite) gives that point no
 * confidence (0) and is left out of its neighbours' pools: they read as if it were far away
 * (session-14 review C.4: fmax took a NaN for the floor, full confidence, and it lifted its
 * neighbours). A cost of 0 pools as the floor 0.1 cost_ref (it was 1e-6: one such point lifted a
 * covered cluster's confidence from 0.27 to 0.99); point 12 against the closed form. */
static void test_point_conf_nan_and_floor(void **state)
{
    (void)state;
    const double cref = 0.7;
    double far[EF_SHAPE_N], conf[EF_SHAPE_N], fl[EF_SHAPE_N];
    conf_cluster(5000, 5 * cref, far); /* point 14 pools with nobody */
    const double bad[3] = {NAN, -1, INFINITY};
    for (int k = 0; k < 3; k++) {
        conf_cluster(1008, bad[k], conf);
        fprintf(stderr, "  point 14 cost %g: confidence %.4f; point 12 %.4f (14 away %.4f)\n", bad[k], conf[14], conf[12],
                far[12]);
        assert_true(conf[14] == 0);
        for (int i = 10; i <= 13; i++) assert_true(fabs(conf[i] - far[i]) < 1e-12);
    }
    conf_cluster(1008, 0, conf);
    conf_cluster(1008, 0.1 * cref, fl);
    const double w4 = pow(1 - 16.0 / 2500, 2), w8 = pow(1 - 64.0 / 2500, 2), sw = 1 + 2 * w4 + 2 * w8;
    const double pooled = exp(((1 + 2 * w4 + w8) * log(5 * cref) + w8 * log(0.1 * cref)) / sw) / (3 * cref);
    fprintf(stderr, "  point 14 cost 0: point 12 confidence %.4f, closed form %.4f (14 away %.4f)\n", conf[12],
            1 / (1 + pooled * pooled), far[12]);
    for (int i = 10; i <= 14; i++) assert_true(fabs(conf[i] - fl[i]) < 1e-12);
    assert_true(fabs(conf[12] - 1 / (1 + pooled * pooled)) < 1e-12);
    assert_true(conf[12] < 0.7);
}

/* The calibration's weights: a weight of 2 is the fit counted twice; a weight that is not
 * positive and finite is refused. */
static void test_calibrate_weighted(void **state)
{
    (void)state;
    EfTracker *t = load_model();
    EfFitInfo fits[90];
    double nme[90], w[60];
    unsigned seed = 11;
    for (int k = 0; k < 60; k++) {
        random_fit(&fits[k], 4, &seed);
        nme[k] = 0.02 + 0.1 * urand(&seed); /* no plane: the weights matter */
        w[k] = k < 30 ? 2 : 1;
    }
    for (int k = 0; k < 30; k++) fits[60 + k] = fits[k], nme[60 + k] = nme[k];
    EfFitInfo probe = fits[7];
    probe.shape_d2 = 1.3, probe.motion = 0.01;
    assert_int_equal(ef_tracker_calibrate(t, fits, nme, 90), 0); /* the first 30 twice */
    ef_asm_set_quality(t, &probe);
    const double dup = probe.nme_hat;
    assert_int_equal(ef_tracker_calibrate_weighted(t, fits, nme, w, 60), 0);
    ef_asm_set_quality(t, &probe);
    fprintf(stderr, "  weighted calibration: %.9f, duplicated fits %.9f\n", probe.nme_hat, dup);
    assert_true(fabs(probe.nme_hat - dup) < 1e-9);
    assert_int_equal(ef_tracker_calibrate(t, fits, nme, 60), 0); /* unweighted: another answer */
    ef_asm_set_quality(t, &probe);
    assert_true(fabs(probe.nme_hat - dup) > 1e-6);
    w[5] = 0;
    assert_int_equal(ef_tracker_calibrate_weighted(t, fits, nme, w, 60), EF_ERR_RANGE);
    w[5] = NAN;
    assert_int_equal(ef_tracker_calibrate_weighted(t, fits, nme, w, 60), EF_ERR_RANGE);
    ef_error_clear();
    ef_tracker_free(t);
}

/* dlib's detection as a fit (ef_tracker_dlib_fit, used by detect --backend dlib and dlib
 * sequence tracking): a London face's points near its manual ones with a detection's record,
 * a 20 x 20 image is no face; without dlib in the build, a usage error. */
static void test_dlib_fit(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char p[1024];
    EfShape s, truth;
    EfFitInfo fi;
    snprintf(p, sizeof p, "%s/faces/frl-london/neutral/005_03.jpg", data);
    EfImage *g = ef_image_read(p, 1), *tiny = ef_image_new(20, 20, 1, EF_PIX_U8);
    assert_true(g && tiny);
#ifdef EF_HAVE_DLIB
    EfDlib *dl = ef_dlib_new(NULL);
    assert_non_null(dl);
    assert_int_equal(ef_tracker_dlib_fit(dl, g, &s, &fi), 0);
    snprintf(p, sizeof p, "%s/faces/frl-london/neutral/005_03.tem", data);
    assert_int_equal(ef_tem_read_ibug68(p, &truth), 0);
    assert_true(ef_shape_nme(&s, &truth) < 0.06);
    assert_int_equal(fi.status, EF_TRACK_DETECTED);
    assert_true(fi.quality == 1 && fi.nme_hat == -1 && fi.val_score == -1);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(fi.point_conf[i] == 1);
    assert_int_equal(ef_tracker_dlib_fit(dl, tiny, &s, &fi), EF_ERR_NOFACE);
    assert_non_null(strstr(ef_error_message(), "20x20"));
    ef_dlib_free(dl);
#else
    (void)s, (void)truth;
    assert_int_equal(ef_tracker_dlib_fit(NULL, g, &s, &fi), EF_ERR_USAGE);
#endif
    ef_image_free(g);
    ef_image_free(tiny);
}

static void test_cli_detect(void **state)
{
    (void)state;
    const char *d = ef_test_tmpdir("trk-detect");
    char cmd[4096], err[4096], p[1024];
    snprintf(p, sizeof p, "%s/garbage.jpg", d);
    ef_test_write(p, "this is not a jpeg");
    assert_int_equal(ef_test_emofap(err, sizeof err, "detect %s -o %s/out", p, d), 2);
    assert_non_null(strstr(err, "cannot read the image"));
    /* a missing file: said so, its name once */
    assert_int_equal(ef_test_emofap(err, sizeof err, "detect %s/nosuch.jpg -o %s/out", d, d), 2);
    assert_non_null(strstr(err, "cannot read the image (no such image file)"));
    const char *first = strstr(err, "nosuch.jpg");
    assert_non_null(first);
    assert_null(strstr(first + 1, "nosuch.jpg"));
    /* a truncated JPEG decodes partly (libjpeg fills the missing rows with gray): it is said to be
     * truncated, not "no face found" */
    EfImage *pic = ef_image_new(240, 240, 1, EF_PIX_U8);
    assert_non_null(pic);
    unsigned seed = 5;
    for (int i = 0; i < 240 * 240; i++) ef_image_u8(pic)[i] = (uint8_t)((i % 240 + i / 240) / 2 + 40 * urand(&seed));
    snprintf(p, sizeof p, "%s/whole.jpg", d);
    assert_int_equal(ef_image_write(p, pic), 0);
    ef_image_free(pic);
    EfImage *whole = ef_image_read(p, 1); /* the whole file reads */
    assert_non_null(whole);
    ef_image_free(whole);
    size_t len = 0;
    char *bytes = ef_test_read_all(p, &len);
    assert_true(bytes && len > 1000);
    snprintf(p, sizeof p, "%s/cut.jpg", d);
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(bytes, 1, len / 2, f), len / 2);
    assert_int_equal(fclose(f), 0);
    free(bytes);
    assert_null(ef_image_read(p, 1));
    assert_int_equal(ef_error_code(), EF_ERR_FORMAT);
    ef_error_clear();
    assert_int_equal(ef_test_emofap(err, sizeof err, "detect %s -o %s/out", p, d), 2);
    if (!strstr(err, "cannot read the image (truncated or corrupt: ")) fail_msg("truncated JPEG: %s", err);
    assert_null(strstr(err, "no face"));
    first = strstr(err, "cut.jpg");
    assert_null(strstr(first + 1, "cut.jpg")); /* named once */
    /* a JPEG of its headers alone (cut before the scan): one line that names the file once and
     * says why once, not OpenImageIO's nested, multi-line text */
    snprintf(cmd, sizeof cmd, "%s/whole.jpg", d);
    bytes = ef_test_read_all(cmd, &len);
    assert_non_null(bytes);
    size_t sos = 0;
    while (sos + 1 < len && !((uint8_t)bytes[sos] == 0xff && (uint8_t)bytes[sos + 1] == 0xda)) sos++;
    assert_true(sos > 20 && sos + 1 < len);
    snprintf(p, sizeof p, "%s/head.jpg", d);
    f = fopen(p, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(bytes, 1, sos, f), sos);
    assert_int_equal(fclose(f), 0);
    free(bytes);
    assert_int_equal(ef_test_emofap(err, sizeof err, "detect %s -o %s/out", p, d), 2);
    first = strstr(err, "head.jpg");
    if (!first || strstr(first + 1, "head.jpg") || strstr(err, "((") || strstr(err, "not a readable image") ||
        strchr(err, '\n') != err + strlen(err) - 1 || !strstr(err, "cannot read the image (JPEG error: "))
        fail_msg("header-only JPEG: %s", err);
    snprintf(p, sizeof p, "%s/out", d);
    assert_false(ef_is_dir(p)); /* no partial output: not even an empty folder */
    assert_int_equal(ef_test_emofap(err, sizeof err, "detect -o %s/out", d), 2);
    /* an output folder that cannot be written: its name, not only its lock file's */
    if (ef_is_dir("/proc/self")) {
        snprintf(p, sizeof p, "%s/whole.jpg", d);
        assert_int_not_equal(ef_test_emofap(err, sizeof err, "detect %s -o /proc/emofap-no-such", p), 0);
        if (!strstr(err, "emofap detect: /proc/emofap-no-such: cannot write this folder")) fail_msg("-o /proc/..: %s", err);
    }
    assert_int_equal(ef_test_emofap(err, sizeof err, "detect --help > %s/help.txt", d), 0);
    snprintf(p, sizeof p, "%s/help.txt", d); /* the brow pass's points keep the first fit's confidences: said */
    char *help = ef_test_read_all(p, &len);
    assert_non_null(help);
    if (!strstr(help, "their confidences in the .fit (c17-c26) and\nthe quality are the first fit's")) fail_msg("%s", help);
    free(help);
    const char *data = ef_test_shared_data();
    if (data) {
        assert_int_equal(ef_test_emofap(err, sizeof err, "detect %s/faces/frl-london/neutral/005_03.jpg -o %s/out >/dev/null",
                 data, d), 0);
        EfShape s, truth;
        snprintf(p, sizeof p, "%s/out/005_03.pts", d);
        assert_int_equal(ef_pts_read(p, &s), 0);
        snprintf(p, sizeof p, "%s/faces/frl-london/neutral/005_03.tem", data);
        assert_int_equal(ef_tem_read_ibug68(p, &truth), 0);
        assert_true(ef_shape_nme(&s, &truth) < 0.06);
        EfFitInfo fi;
        snprintf(p, sizeof p, "%s/out/005_03.fit", d);
        assert_int_equal(ef_tracker_fit_read(p, &fi), 0);
        assert_int_equal(fi.status, EF_TRACK_DETECTED);
        snprintf(p, sizeof p, "%s/.out.lock", d); /* nothing left beside the output folder */
        assert_false(ef_path_kind(p));
        /* the dlib backend works when built (this test is built like emofap), or says clearly
         * that it is absent */
        snprintf(cmd, sizeof cmd, "%s detect --backend dlib %s/faces/frl-london/neutral/005_03.jpg -o %s/dl >/dev/null",
                 EF_EMOFAP_BIN, data, d);
        int st = ef_test_run(cmd, err, sizeof err);
#ifdef EF_HAVE_DLIB
        if (st != 0) fail_msg("detect --backend dlib in a build with dlib: exit %d: %s", st, err);
#endif
        if (st == 0) {
            snprintf(p, sizeof p, "%s/dl/005_03.pts", d);
            assert_int_equal(ef_pts_read(p, &s), 0);
            assert_true(ef_shape_nme(&s, &truth) < 0.06);
        } else {
            assert_int_equal(st, 2);
            assert_non_null(strstr(err, "without dlib"));
        }
    }
    ef_remove_tree(d);
}

/* gray rotated by deg (clockwise on screen) about (cx, cy), bilinear, the border replicated; the
 * same rotation of ref into *rot */
static EfImage *rotate_gray(const EfImage *g, double deg, double cx, double cy, const EfShape *ref, EfShape *rot)
{
    const int w = g->width, h = g->height;
    EfImage *o = ef_image_new(w, h, 1, EF_PIX_U8);
    assert_non_null(o);
    const double a = deg * 3.14159265358979323846 / 180, c = cos(a), s = sin(a);
    const uint8_t *src = ef_image_u8(g);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) { /* the source of (x, y): the inverse rotation */
            const double sx = fmin(w - 1, fmax(0, cx + c * (x - cx) + s * (y - cy)));
            const double sy = fmin(h - 1, fmax(0, cy - s * (x - cx) + c * (y - cy)));
            const int x0 = (int)fmin(w - 2, floor(sx)), y0 = (int)fmin(h - 2, floor(sy));
            const double fx = sx - x0, fy = sy - y0;
            const uint8_t *p = src + (size_t)y0 * w + x0;
            ef_image_u8(o)[(size_t)y * w + x] =
                (uint8_t)lround((1 - fy) * ((1 - fx) * p[0] + fx * p[1]) + fy * ((1 - fx) * p[w] + fx * p[w + 1]));
        }
    for (int i = 0; i < EF_SHAPE_N; i++) {
        rot->x[i] = cx + c * (ref->x[i] - cx) - s * (ref->y[i] - cy);
        rot->y[i] = cy + s * (ref->x[i] - cx) + c * (ref->y[i] - cy);
    }
    return o;
}

/* Rolled starts (ef_tracker_set_roll_starts, session 17): single_face's frames rotated by 30 and
 * -35 degrees (a tilted head) are found and tracked within 0.05 of dlib's points rotated alike,
 * where a track from the upright start alone loses its first frame or fits it upright and wrong
 * (> 0.1); an upright frame never triggers them (the same fit with and without). */
static void test_roll_starts(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfTracker *t = load_model();
    enum { nf = 8 };
    EfImage *g[nf];
    EfShape ref[nf];
    int h;
    const int w = single_face_gray(data, nf, g, ref, &h);
    EfShape a, b;
    EfFitInfo fa, fb;
    assert_int_equal(ef_tracker_detect(t, g[0], &a, NULL, &fa), 0);
    ef_tracker_set_roll_starts(t, 0);
    assert_int_equal(ef_tracker_detect(t, g[0], &b, NULL, &fb), 0);
    ef_tracker_set_roll_starts(t, 1);
    assert_memory_equal(&a, &b, sizeof a);
    static const double k_deg[2] = {30, -35};
    for (int k = 0; k < 2; k++) {
        EfImage *r[nf];
        EfShape rref[8], s;
        EfFitInfo fi;
        for (int f = 0; f < nf; f++) r[f] = rotate_gray(g[f], k_deg[k], 0.5 * w, 0.5 * h, &ref[f], &rref[f]);
        /* a track's first frame from the upright start alone (one start per box): lost, or
         * upright and wrong (ef_tracker_detect's several starts happen to find this one) */
        EfTrackState st;
        ef_tracker_state_reset(&st);
        ef_tracker_set_roll_starts(t, 0);
        assert_int_equal(ef_tracker_track(t, r[0], &st, &s, &fi), 0);
        const int lost = fi.status == EF_TRACK_LOST;
        const double off = lost ? HUGE_VAL : ef_shape_nme(&s, &rref[0]);
        ef_tracker_set_roll_starts(t, 1);
        assert_int_equal(ef_tracker_detect(t, r[0], &s, NULL, &fi), 0);
        const double on = ef_shape_nme(&s, &rref[0]);
        ef_tracker_state_reset(&st);
        double worst = 0;
        for (int f = 0; f < nf; f++) {
            assert_int_equal(ef_tracker_track(t, r[f], &st, &s, &fi), 0);
            assert_int_not_equal(fi.status, EF_TRACK_LOST);
            worst = fmax(worst, ef_shape_nme(&s, &rref[f]));
        }
        fprintf(stderr, "rolled %+.0f deg: detect NME %.4f; tracked frames 1-%d worst %.4f (the upright start alone: first frame %s %.4f)\n",
                k_deg[k], on, nf, worst, lost ? "lost" : "NME", lost ? 0.0 : off);
        assert_true(off > 0.1);
        assert_true(on < 0.05);
        assert_true(worst < 0.05);
        for (int f = 0; f < nf; f++) ef_image_free(r[f]);
    }
    for (int f = 0; f < nf; f++) ef_image_free(g[f]);
    ef_tracker_free(t);
}

EF_TEST_MAIN(test_no_face_for_garbage_tiny_and_faceless_images, test_detector_gating_border_and_calibration,
             test_quality_jaw_edge_term, test_point_conf_pooled, test_point_conf_nan_and_floor, test_calibrate_weighted, test_dlib_fit, test_cli_detect,
             test_roll_starts)
