/* Issue 22: "a hand over part of the face keeps the visible points", and its opposite, a cut.
 * cap13_edit2 tracked from its first frame with a hand-like patch over the mouth and chin in
 * frames 300-360 (the region of dlib's points 48-67 and 4-12 of each frame, enlarged: the
 * cheeks' gray level, shading, three darker seams between fingers, noise). When the plain fit of
 * the covered face fails or jumps, ef_tracker_track weighs the robust fit from the last shape
 * against the re-detection or the plain fit (track.c); before, a re-detection's fit of a
 * half-covered face could squeeze the whole face into the visible half and the track kept it
 * after the hand went away, or the plain fit dragged the visible points toward the hand. */
#include "tests/tracker_util.h"

#include <stdint.h>
#include <string.h>

static int covered(int i) { return (i >= 48 && i <= 67) || (i >= 4 && i <= 12); }

/* Paints the hand over the covered points' box of ref (enlarged by a quarter each way). */
static void paint_hand(EfImage *g, const EfShape *ref, unsigned *seed)
{
    int w = g->width, h = g->height;
    uint8_t *px = ef_image_u8(g);
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9, skin = 0;
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (covered(i)) {
            x0 = fmin(x0, ref->x[i]), x1 = fmax(x1, ref->x[i]);
            y0 = fmin(y0, ref->y[i]), y1 = fmax(y1, ref->y[i]);
        }
    int n = 0;
    for (int i = 1; i <= 15; i += 14) { /* beside the cheeks' outline, inside the face */
        int x = (int)(0.75 * ref->x[i] + 0.25 * ref->x[33]), y = (int)(0.75 * ref->y[i] + 0.25 * ref->y[33]);
        if (x >= 0 && y >= 0 && x < w && y < h) skin += px[(size_t)y * w + x], n++;
    }
    skin = n ? skin / n : 140;
    double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1), rx = 0.75 * (x1 - x0), ry = 0.75 * (y1 - y0);
    for (int y = (int)(cy - ry); y <= (int)(cy + ry); y++)
        for (int x = (int)(cx - rx); x <= (int)(cx + rx); x++) {
            double u = (x - cx) / rx, v = (y - cy) / ry;
            if (x < 0 || y < 0 || x >= w || y >= h || u * u + v * v > 1) continue;
            double f = fmod((v + 1) * 1.5, 1.0), g8 = skin * (1 - 0.08 * v) + 6 * (urand(seed) - 0.5);
            if (f < 0.06 || f > 0.94) g8 -= 30; /* a seam between two fingers */
            px[(size_t)y * w + x] = (uint8_t)(g8 < 0 ? 0 : g8 > 255 ? 255 : g8);
        }
}

EF_TEST(test_hand_over_mouth_keeps_visible_points)
{
    EF_TEST_REQUIRE_DATA(data);
    EfTracker *t = load_model();
    EfImage *rgb;
    EfCvVideo *v = open_clip(data, "cap13_edit2.mp4", &rgb);
    EfTrackState st;
    ef_tracker_state_reset(&st);
    unsigned seed = 5;
    int frame = 0, lost = 0, n_occ = 0;
    double vis_sum = 0, vis_max = 0, after_max = 0;
    EfShape s, ref;
    EfImage *g;
    while (frame < 370 && (g = clip_frame(v, rgb, data, "cap13_edit2", frame + 1, &ref))) {
        frame++;
        int occl = frame >= 300 && frame <= 360;
        if (occl) paint_hand(g, &ref, &seed);
        EfFitInfo fi;
        if (!track_frame(t, g, &st, &s, &fi)) {
            lost++;
            continue;
        }
        double iod = ef_shape_interocular_outer(&ref), e = 0;
        for (int i = 0; i < EF_SHAPE_N; i++)
            if (!covered(i)) e += hypot(s.x[i] - ref.x[i], s.y[i] - ref.y[i]) / iod / (EF_SHAPE_N - 29);
        if (occl) {
            vis_sum += e, n_occ++;
            vis_max = fmax(vis_max, e);
        } else if (frame > 360) {
            after_max = fmax(after_max, ef_shape_nme(&s, &ref)); /* all 68 points once the hand is gone */
        }
    }
    ef_image_free(rgb);
    ef_cv_video_close(v);
    ef_tracker_free(t);
    fprintf(stderr, "  cap13_edit2, hand over the mouth and chin in frames 300-360: %d tracked, %d lost; visible points' "
            "NME mean %.4f max %.4f; frames 361-370 (all points) max %.4f\n",
            n_occ, lost, n_occ ? vis_sum / n_occ : NAN, vis_max, after_max);
    assert_int_equal(frame, 370);
    assert_int_equal(lost, 0);
    assert_int_equal(n_occ, 61);
    assert_true(vis_sum / n_occ < 0.040);
    assert_true(vis_max < 0.060);
    assert_true(after_max < 0.060);
}

/* The other side of the same choice: a cut (the whole picture moved at once, a jump the plain
 * fit cannot follow) is a re-detection, not a covered face. single_face with every frame from 30
 * on shifted right by dx pixels on a wider canvas (the uncovered strip repeats each row's first
 * pixel): within 0.15 of dlib's points moved with it on the cut's frame and the next (a
 * re-detection's fit), within 0.05 after. Before session 9 a shift of 120 px left the fit on the
 * streaked strip for the rest of the clip (NME 1.39: cost 1.37 under cost_fail, the validator's
 * score 0.31 above its detection threshold 0.25 but not a failure rule). */
static void track_with_cut(const char *data, int dx, int *lost, double worst[2])
{
    EfTracker *t = load_model();
    EfImage *rgb, *g;
    EfCvVideo *v = open_clip(data, "single_face.mp4", &rgb);
    EfTrackState st;
    ef_tracker_state_reset(&st);
    EfShape s, ref;
    int frame = 0;
    worst[0] = worst[1] = 0;
    *lost = 0;
    while ((g = clip_frame(v, rgb, data, "single_face", frame + 1, &ref))) {
        frame++;
        int sh = frame >= 30 ? dx : 0, w = g->width, h = g->height;
        EfImage *c = ef_image_new(w + dx, h, 1, EF_PIX_U8);
        assert_non_null(c);
        uint8_t *dst = ef_image_u8(c), *src = ef_image_u8(g);
        for (int y = 0; y < h; y++) {
            memset(dst + (size_t)y * (w + dx), src[(size_t)y * w], (size_t)(w + dx));
            memcpy(dst + (size_t)y * (w + dx) + sh, src + (size_t)y * w, (size_t)w);
        }
        ef_image_free(g);
        for (int i = 0; i < EF_SHAPE_N; i++) ref.x[i] += sh;
        EfFitInfo fi;
        if (!track_frame(t, c, &st, &s, &fi)) {
            (*lost)++;
            continue;
        }
        if (frame >= 30) worst[frame >= 32] = fmax(worst[frame >= 32], ef_shape_nme(&s, &ref));
    }
    ef_image_free(rgb);
    ef_cv_video_close(v);
    ef_tracker_free(t);
}

EF_TEST(test_cut_is_redetected)
{
    EF_TEST_REQUIRE_DATA(data);
    for (int dx = 60; dx <= 180; dx += 60) {
        int lost;
        double worst[2];
        track_with_cut(data, dx, &lost, worst);
        fprintf(stderr, "  single_face moved %d px at frame 30: worst NME frames 30-31 %.4f, 32-72 %.4f; %d lost\n", dx,
                worst[0], worst[1], lost);
        assert_int_equal(lost, 0);
        assert_true(worst[0] < 0.15); /* the cut's frame and the next: a re-detection's fit */
        assert_true(worst[1] < 0.05);
    }
}

EF_TEST_MAIN(test_hand_over_mouth_keeps_visible_points, test_cut_is_redetected)
