/* The Feeltrace disc's word labels (ef_disc_word_labels, annotator/model/disc.h), as the trace
 * and the review modes draw them: at the disc sizes the two modes draw at 1024x768 and 1280x800
 * and beyond, with the GUI font's metrics (ProggyClean 13 px: 7 px a character), no two labels
 * overlap, every label is inside the rim, within three lines of its word's dot and on the side
 * facing the centre. The earlier review disc (labels centred under the dots) fails the
 * first two at the review's 1024x768 radius; the test checks that too, so it can tell. */
#include "testutil.h"

#include <math.h>

#include "annotator/model/disc.h"

#define CW 7.0f  /* the font's advance */
#define CH 13.0f /* its line height */

typedef struct {
    int overlaps, outside;
    float far_px; /* the largest distance from a dot to its label's box */
} Check;

static Check check(float r, const float *lx, const float *ly, const float *w, const float *h, int n)
{
    const float cx = 500, cy = 400;
    int nw;
    const EfDiscWord *words = ef_disc_words(&nw);
    Check c = {0, 0, 0};
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < i; j++)
            c.overlaps += lx[i] < lx[j] + w[j] && lx[i] + w[i] > lx[j] && ly[i] < ly[j] + h[j] && ly[i] + h[i] > ly[j];
        for (int k = 0; k < 4; k++) { /* the box's corners */
            const float x = lx[i] + (k & 1 ? w[i] : 0) - cx, y = ly[i] + (k & 2 ? h[i] : 0) - cy;
            c.outside += sqrtf(x * x + y * y) > r;
        }
        float px, py;
        ef_disc_to_screen(cx, cy, r, words[i].e, words[i].a, &px, &py);
        const float dx = fmaxf(fmaxf(lx[i] - px, px - (lx[i] + w[i])), 0), dy = fmaxf(fmaxf(ly[i] - py, py - (ly[i] + h[i])), 0);
        c.far_px = fmaxf(c.far_px, sqrtf(dx * dx + dy * dy));
    }
    return c;
}

EF_TEST(test_labels)
{
    int n;
    const EfDiscWord *words = ef_disc_words(&n);
    assert_true(n >= 8 && n <= 32);
    float w[32], h[32], lx[32], ly[32];
    for (int i = 0; i < n; i++) {
        w[i] = CW * (float)strlen(words[i].word);
        h[i] = CH;
    }
    /* the radii: the review's live disc at 1024x768 (129 px) and at 1280x800 (136.5, rv_disc in
     * the GUI's status), the trace mode's (~200-330 px) and larger (at 120 px one label is 47 px
     * from its dot) */
    const float radii[] = {129, 136.5f, 149, 200, 263, 330, 450};
    for (size_t k = 0; k < sizeof radii / sizeof radii[0]; k++) {
        const float r = radii[k];
        ef_disc_word_labels(500, 400, r, w, h, lx, ly);
        Check c = check(r, lx, ly, w, h, n);
        fprintf(stderr, "r %.0f: %d overlaps, %d corners outside the rim, farthest label %.1f px from its dot\n", r, c.overlaps,
                c.outside, c.far_px);
        assert_int_equal(c.overlaps, 0);
        assert_int_equal(c.outside, 0);
        assert_true(c.far_px <= 3 * CH);
        for (int i = 0; i < n; i++) { /* the side facing the centre */
            float px, py;
            ef_disc_to_screen(500, 400, r, words[i].e, words[i].a, &px, &py);
            if (words[i].e > 0.2) assert_true(lx[i] + w[i] / 2 < px);
            if (words[i].e < -0.2) assert_true(lx[i] + w[i] / 2 > px);
            if (words[i].a > 0.2) assert_true(ly[i] >= py);
            if (words[i].a < -0.2) assert_true(ly[i] + h[i] <= py);
        }
    }
    /* the earlier review disc: each label centred under its dot, at the 1024x768 radius */
    for (int i = 0; i < n; i++) {
        float px, py;
        ef_disc_to_screen(500, 400, 129, words[i].e, words[i].a, &px, &py);
        lx[i] = px - w[i] / 2;
        ly[i] = py + 2;
    }
    Check old = check(129, lx, ly, w, h, n);
    fprintf(stderr, "centred under the dots, r 129: %d overlaps, %d corners outside\n", old.overlaps, old.outside);
    assert_true(old.overlaps + old.outside > 0);
}

EF_TEST_MAIN(test_labels)
