/* The appearance layer's eye cues (synth/appearance_internal.h; split from appearance.c, which
 * builds the other units and applies them): the lower-lid crease of tightened lids, the shade
 * of a lowered brow, the smile's squint. */
#include "synth/appearance_internal.h"

/* the crease below a tightened lower lid (AU 7) and the bulge above it, one side */
int ef_rapp_build_lids(EfRAppearance *a, Field *fd, int side)
{
    const int p0 = side < 0 ? 36 : 42, p3 = side < 0 ? 39 : 45, lo1 = side < 0 ? 41 : 46, lo2 = side < 0 ? 40 : 47;
    double s0, t0, s3, t3, s1, t1, s2, t2;
    pt_st(a, p0, &s0, &t0), pt_st(a, p3, &s3, &t3), pt_st(a, lo1, &s1, &t1), pt_st(a, lo2, &s2, &t2);
    const double sl = fmin(s0, s3), sr = fmax(s0, s3), tl = 0.5 * (t1 + t2);
    double box[4] = {sl, tl, sr, tl + 0.2};
    double x0, y0, x1, y1;
    st_box(&a->f, box, 2, 0.05, &x0, &y0, &x1, &y1);
    if (field_alloc(fd, a, x0, y0, x1, y1, 1)) return EF_ERR_NOMEM;
    const double st[8] = {sl + 0.05, tl + 0.07, sl + 0.3 * (sr - sl), tl + 0.11, sl + 0.7 * (sr - sl), tl + 0.11, sr - 0.03, tl + 0.06};
    const double w[4] = {0.5, 1.0, 1.0, 0.4};
    add_crease(fd, &a->f, st, w, 4, 0.014, 0.16, 0.0);
    add_blob(fd, &a->f, 0.5 * (sl + sr), tl + 0.05, 0.35 * (sr - sl), 0.035, 0.06);
    return 0;
}

/* the shade of a lowered brow over the upper lid, one side */
int ef_rapp_build_shade(EfRAppearance *a, Field *fd, int side)
{
    const int b0 = side < 0 ? 17 : 22, e0 = side < 0 ? 36 : 42, e3 = side < 0 ? 39 : 45;
    double sb, tb, sa, ta, sc, tc;
    pt_st(a, b0 + 2, &sb, &tb), pt_st(a, e0, &sa, &ta), pt_st(a, e3, &sc, &tc);
    const double se = 0.5 * (sa + sc), te = 0.5 * (ta + tc);
    double box[4] = {fmin(sa, sc) - 0.1, tb, fmax(sa, sc) + 0.1, te + 0.05};
    double x0, y0, x1, y1;
    st_box(&a->f, box, 2, 0.05, &x0, &y0, &x1, &y1);
    if (field_alloc(fd, a, x0, y0, x1, y1, 1)) return EF_ERR_NOMEM;
    add_blob(fd, &a->f, se, 0.55 * tb + 0.45 * te, 0.28, 0.09, -0.16);
    return 0;
}

/* The smile's squint under one eye (AU 6; docs/rendering.md "Happy's squint"), in luma, at the
 * activation of the London pairs' median lip-corner rise (0.0785 eye distances). Measured on the
 * 102 pairs (dlib's points on both photos, each photo against its OWN lower lid, log luma
 * ratios smiling / neutral relative to the nose bridge's; scripts/measure_squint.py, medians
 * per unit of the lip corner's rise over the 155 eyes with a rise > 0.05): the band 0.02-0.08
 * eye distances under the lid lighter by 0.187 c (the pretarsal bulge catching the light),
 * the band 0.10-0.20 below darker by 0.443 c (the infraorbital furrow under the bulge; the
 * cheek below rises into it), the outer corner's patch (0.05-0.20 beyond it) darker by 0.09 c
 * with its fine texture (mean |Laplacian|) up by 1.05 c in log: crow's feet. Drawn: the bulge,
 * a light Gaussian band 0.05 under the neutral's lower lid across the eye (sd 0.022, fading
 * beyond its corners with a Gaussian of 0.035 eye distances), and four fine creases fanning
 * out from the outer corner (0.04 to 0.17 beyond it, from 25 degrees up to 30 down, log depth
 * 0.05 at activation 1). Not drawn: the furrow (as measured it cost the judge a London face
 * whose own dark circles it deepened: 096 happy -> neutral) and crow's feet at the measured
 * texture gain (0.10: the second classifier lost two smiles to surprise); docs/rendering.md
 * "Happy's squint" has the bisection. The warp moves the field with the skin. */
static const double k_crows_feet = 0.05;     /* the creases' log depth at activation 1 */

int ef_rapp_build_squint(EfRAppearance *a, Field *fd, int side)
{
    /* the lower lid from the outer corner to the inner one */
    const int lid[4] = {side < 0 ? 36 : 45, side < 0 ? 41 : 46, side < 0 ? 40 : 47, side < 0 ? 39 : 42};
    double ls[4], lt[4];
    for (int k = 0; k < 4; k++) pt_st(a, lid[k], &ls[k], &lt[k]);
    const double out = ls[0] < ls[3] ? -1 : 1; /* the outer side along s */
    const double s_lo = fmin(ls[0], ls[3]), s_hi = fmax(ls[0], ls[3]);
    double box[4] = {s_lo - (out < 0 ? 0.24 : 0.08), fmin(lt[0], lt[3]) - 0.12, s_hi + (out > 0 ? 0.24 : 0.08),
                     fmax(lt[1], lt[2]) + 0.32};
    double x0, y0, x1, y1;
    st_box(&a->f, box, 2, 0.02, &x0, &y0, &x1, &y1);
    if (field_alloc(fd, a, x0, y0, x1, y1, 1)) return EF_ERR_NOMEM;
    if (!fd->g) return 0;
    const double bulge = 0.187 * EF_RAPP_SQUINT_C_REF;
    for (int yy = 0; yy < fd->h; yy++)
        for (int xx = 0; xx < fd->w; xx++) {
            double s, t;
            to_st(&a->f, fd->x0 + xx, fd->y0 + yy, &s, &t);
            /* the lower lid's height at s (piecewise linear, held beyond the corners) */
            const double sc = fmin(s_hi, fmax(s_lo, s));
            double tl = lt[0];
            for (int k = 0; k < 3; k++) {
                const double sa = ls[k], sb = ls[k + 1];
                if (sc >= fmin(sa, sb) && sc <= fmax(sa, sb) && fabs(sb - sa) > 1e-9) {
                    tl = lt[k] + (lt[k + 1] - lt[k]) * (sc - sa) / (sb - sa);
                    break;
                }
            }
            const double dt = t - tl;
            const double beyond = s < s_lo ? s_lo - s : s > s_hi ? s - s_hi : 0;
            const double wb = exp(-beyond * beyond / (2 * 0.035 * 0.035)), gb = (dt - 0.05) / 0.022;
            fd->g[(size_t)yy * fd->w + xx] += (float)(bulge * wb * exp(-0.5 * gb * gb));
        }
    /* crow's feet: fine creases fanning out from the outer corner */
    static const double k_angle[4] = {-25, -8, 10, 30}; /* degrees, + down the face */
    for (int j = 0; j < 4; j++) {
        const double ang = k_angle[j] * 3.14159265358979 / 180, ca = cos(ang), sa = sin(ang);
        double st[6];
        for (int k = 0; k < 3; k++) {
            const double r = 0.04 + 0.065 * k;
            st[2 * k] = ls[0] + out * r * ca;
            st[2 * k + 1] = lt[0] + r * sa;
        }
        if (out < 0) { /* drawn toward the subject's left (s increasing) */
            const double r[6] = {st[4], st[5], st[2], st[3], st[0], st[1]};
            memcpy(st, r, sizeof r);
        }
        const double w[3] = {out < 0 ? 0.3 : 0.8, 1.0, out < 0 ? 0.8 : 0.3};
        add_crease(fd, &a->f, st, w, 3, 0.006, k_crows_feet, 0.3);
    }
    return 0;
}
