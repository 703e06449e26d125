/* Issue 22: "a hand over part of the face keeps the visible points". cap13_edit2 tracked from
 * its first frame with a hand-like patch over the mouth and chin in frames 300-360 (the region
 * of dlib's points 48-67 and 4-12 of each frame, enlarged: the cheeks' gray level, shading, three
 * darker seams between fingers, noise). When the plain fit of the covered face fails its cost
 * rule, ef_tracker_track weighs a re-detection against the robust fit from the last shape
 * (track.c); a re-detection's fit of a half-covered face squeezed the whole face into the
 * visible half and the track kept it after the hand went away (visible points' NME up to 0.10
 * on the default model, the jaw 0.10-0.15 for ten frames after). */
#include "tests/tracker_util.h"

#include <stdint.h>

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hand_over_mouth_keeps_visible_points),
    };
    return EF_TEST_RUN(tests, NULL, NULL);
}
