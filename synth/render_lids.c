/* The upper lids under a lowered brow and the eyes under a raised cheek
 * (synth/render_internal.h, docs/rendering.md "The upper lid under a lowered brow",
 * "Happy's eyes: the lower lid under a raised cheek" and "Happy's upper lid").
 *
 * The 12 FAPs move the upper lid (FAP 19) and the brows (31, 33, 35) independently, and the
 * warp then squeezes the skin between them: anger's FAPs (AU 4 + 5 + 7: the brows lowered by
 * 130-200 ENS, the upper lid raised by 317 IRISD) drew the brows low with the lids raised
 * under them, the white above the iris showing as in surprise and fear. On a face the skin
 * between brow and lid does not fold away: the FACS manual's AU 4 pushes the eye cover fold
 * down over the upper lid, and in 4 + 5 the lowered brow covers the raised lid (the stare of
 * anger is a lid drawn back under a lowered fold, not white above the iris). Here, for each
 * upper-lid point (37, 38, 43, 44), the skin between it and the brow above it (the brow's
 * polyline at the lid point's place along the eye line) keeps at least k_keep of its neutral
 * height: what the brow's descent and the lid's rise take beyond that, the lid's rise gives
 * back (never more than the rise: the lid does not go below where the FAPs put it).
 *
 * Brows raised (surprise, fear: AU 1 + 2 + 5) or a lid raised under a still brow change
 * nothing; a lowered brow over a lid that does not rise changes nothing either (AU 4 alone,
 * sadness's drooping lids). Only the four upper-lid points move here. Tried and not kept: letting
 * the lid go below the neutral too (by up to a quarter of the eye's opening, AU 4's "narrowed
 * eye"): the eyes looked sleepy rather than hard, and one more anger render read sad. The
 * value is a project choice after the FACS manual's descriptions, looked at on the shared
 * faces (docs/rendering.md). */
#include <math.h>

#include "synth/render_internal.h"

/* the skin between brow and upper lid keeps at least this share of its neutral height */
static const double k_keep = 0.70;

/* face-frame coordinates (eye distances) of point i of xy: along the eye line, down the face */
static void st_of(const EfRFrame *f, const double *xy, int i, double *s, double *t)
{
    const double dx = xy[2 * i] - f->ox, dy = xy[2 * i + 1] - f->oy;
    *s = (dx * f->ux + dy * f->uy) / f->iod;
    *t = (dx * f->vx + dy * f->vy) / f->iod;
}

/* the height t (down the face) of the brow polyline b0..b0+4 of xy at s, the brow's point s
 * of the neutral src (so that the same brow place is followed when it moves sideways) */
static double brow_at(const EfRFrame *f, const double *src, const double *xy, int b0, double s)
{
    double ss[5], tt[5], unused;
    for (int k = 0; k < 5; k++) {
        st_of(f, src, b0 + k, &ss[k], &unused);
        st_of(f, xy, b0 + k, &unused, &tt[k]);
    }
    /* the right brow (17..21) runs toward the midline, s increasing; the left one (22..26)
     * away from it, s increasing too */
    if (s <= ss[0]) return tt[0];
    if (s >= ss[4]) return tt[4];
    for (int k = 0; k < 4; k++)
        if (s >= ss[k] && s <= ss[k + 1] && ss[k + 1] - ss[k] > 1e-9)
            return tt[k] + (tt[k + 1] - tt[k]) * (s - ss[k]) / (ss[k + 1] - ss[k]);
    return 0.5 * (tt[0] + tt[4]);
}

/* The eye under a raised cheek (AU 6 with AU 12; docs/rendering.md "Happy's eyes", "Happy's
 * upper lid").
 *
 * FACS AU 6 raises the cheek and pushes the skin around the eye up: the lower lid rises and
 * the eye narrows from below. The 12 FAPs have no cheek and no eye corner: fapgen measures the
 * lids (FAPs 19, 21) against the head frame its stable points give, and a smile moves that
 * frame (single_face's smile: the whole eye about 2 px lower in the aligned frame, so its FAP
 * 21 is -202, "down"); the learned map then lowers the whole eye, corners and lower lid, by 1-3
 * px over the eyeball, which the renderer holds with the skull (render_eyes.c): a band of
 * sclera showed under the iris and the eyes looked rolled up. Under lip corners that rise by c
 * (eye distances, up the face, from the neutral), for each eye and the lip corner below it
 * (36-41 with 48, 42-47 with 54):
 * - the eye's corners (36 39, 42 45) give back a drop in proportion min(1, c / k_cheek_full);
 * - each lower-lid point (40 41, 46 47) sits higher under the line through its eye's drawn
 *   corners than in the neutral by at least k_cheek_lift c, and gives back a drop against them
 *   in the same proportion. Measured against the eye's corners the lower lid rises with the lip
 *   corners in real smiles: by 0.075 of their rise (the slope over the 102 London
 *   neutral/smiling pairs, manual neutral vs dlib smiling points, both eyes) and by 0.06 on
 *   single_face's smile (0.8 px for 13.5 px, dlib's points on frames 1 and 50).
 * - each upper-lid point (37 38, 43 44) sits under the same line no lower than in the neutral
 *   by more than k_cheek_upper c, giving back the rest of its drop against them in the same
 *   proportion, never rising above its neutral place (anger's learned lip corners rise a
 *   little: its lids, which the lowered brows cover, stay covered). A smile narrows the eye
 *   from below and the upper lid barely moves, but the same head frame gives happy's FAP 19 =
 *   343-386 (the upper lid a third of the opening lower: sleepy eyes, nearly shut at twice
 *   the apex). Measured with dlib's points on both
 *   photos of the 102 London pairs (one annotation style; the manual neutral points against
 *   dlib's smiling ones differ in style by more than the motion), against the eye's corners:
 *   the upper lid comes down by 0.064 c (r 0.29; median 0.005 eye distances, 4 % of the
 *   opening), the lower lid rises by 0.070 c (eyes9's 0.075 from manual vs dlib points), the
 *   corners stay against the eye centres (0.003 c); single_face's smile (frames 40-70 vs 1):
 *   the upper lid 0.08 c lower (docs/rendering.md "Happy's upper lid": the commands).
 * Continuous (no corner rise: nothing changes); points only move up. Lip corners that stay or
 * fall (surprise, fear, sadness, disgust, anger) change nothing. */
static const double k_cheek_lift = 0.07; /* the lid's rise per unit of the lip corner's rise */
static const double k_cheek_upper = 0.064; /* the upper lid's drop, the same way */
static const double k_cheek_full = 0.02; /* lip-corner rise (eye distances) that cancels a drop */

/* height t (down the face) of point p of xy under the line through the eye corners a, b of xy,
 * read at p's place along the eye in the neutral src */
static double under_corners(const EfRFrame *f, const double *src, const double *xy, int p, int a, int b)
{
    double sp, sa, sb, tp, ta, tb, unused;
    st_of(f, src, p, &sp, &unused);
    st_of(f, src, a, &sa, &unused);
    st_of(f, src, b, &sb, &unused);
    st_of(f, xy, p, &unused, &tp);
    st_of(f, xy, a, &unused, &ta);
    st_of(f, xy, b, &unused, &tb);
    const double w = fabs(sb - sa) > 1e-9 ? (sp - sa) / (sb - sa) : 0.5;
    return tp - (ta + (tb - ta) * w);
}

/* moves point p of dst up the face by up eye distances when up > 0; returns whether it moved */
static int lift(const EfRFrame *f, double *dst, int p, double up)
{
    if (!(up > 1e-9)) return 0;
    dst[2 * p] -= up * f->iod * f->vx;
    dst[2 * p + 1] -= up * f->iod * f->vy;
    return 1;
}

static int eyes_under_cheeks(const EfRFrame *f, const double *src, double *dst)
{
    /* each eye's first point and the lip corner below it */
    static const int k_eye[2][2] = {{36, 48}, {42, 54}};
    int lifted = 0;
    for (int e = 0; e < 2; e++) {
        const int first = k_eye[e][0], a = first, b = first + 3;
        double s, ct0, ct1;
        st_of(f, src, k_eye[e][1], &s, &ct0);
        st_of(f, dst, k_eye[e][1], &s, &ct1);
        const double rise = ct0 - ct1; /* the lip corner's rise, up the face */
        if (!(rise > 0)) continue;
        const double g = fmin(1.0, rise / k_cheek_full);
        for (int k = 0; k < 2; k++) { /* the corners: a drop given back */
            const int p = k ? b : a;
            double t0, t1;
            st_of(f, src, p, &s, &t0);
            st_of(f, dst, p, &s, &t1);
            lifted += lift(f, dst, p, g * (t1 - t0));
        }
        for (int k = 0; k < 2; k++) { /* the lower lid (first + 4, first + 5) between them */
            const int p = first + 4 + k;
            const double h0 = under_corners(f, src, src, p, a, b), h1 = under_corners(f, src, dst, p, a, b);
            const double ceiling = h0 - k_cheek_lift * rise + (1 - g) * fmax(0.0, h1 - h0);
            lifted += lift(f, dst, p, h1 - ceiling);
        }
        for (int k = 0; k < 2; k++) { /* the upper lid (first + 1, first + 2): the drop past AU 6's given back */
            const int p = first + 1 + k;
            const double h0 = under_corners(f, src, src, p, a, b), h1 = under_corners(f, src, dst, p, a, b);
            double t0, t1;
            st_of(f, src, p, &s, &t0);
            st_of(f, dst, p, &s, &t1);
            /* never above the neutral: a lid the lowered brow covered (anger) stays covered */
            lifted += lift(f, dst, p, fmin(g * (h1 - h0 - k_cheek_upper * rise), t1 - t0));
        }
    }
    return lifted;
}

int ef_rlids_cover(const EfRFrame *f, const double *src, double *dst)
{
    /* the upper-lid points and the first point of the brow above each */
    static const int k_lid[4][2] = {{37, 17}, {38, 17}, {43, 22}, {44, 22}};
    int covered = 0;
    for (int k = 0; k < 4; k++) {
        const int p = k_lid[k][0], b0 = k_lid[k][1];
        double s0, t0, s1, t1;
        st_of(f, src, p, &s0, &t0);
        st_of(f, dst, p, &s1, &t1); /* s1 unused: the brow is read at the neutral place s0 */
        const double gap0 = t0 - brow_at(f, src, src, b0, s0); /* brow to lid, neutral */
        if (!(gap0 > 0)) continue;
        const double gap1 = t1 - brow_at(f, src, dst, b0, s0);
        /* the squeeze past k_keep, given back by the lid's rise (up the face: t0 - t1) */
        const double back = fmin(k_keep * gap0 - gap1, t0 - t1);
        if (!(back > 0)) continue;
        dst[2 * p] += back * f->iod * f->vx;
        dst[2 * p + 1] += back * f->iod * f->vy;
        covered++;
    }
    return covered + eyes_under_cheeks(f, src, dst);
}
