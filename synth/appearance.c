/* The renderer's appearance layer (synth/render_internal.h, docs/rendering.md "Appearance").
 *
 * Geometry alone on a photo is subtle: real expressions also fold, bunch and bulge the skin.
 * Each appearance unit is a field of log gains over the neutral image (precomputed once per
 * neutral face, in its own pixels), scaled by an activation measured on the drawn landmarks
 * (the FAPs fapgen reads back from them) and applied multiplicatively to the neutral texture,
 * which the warp then moves with the skin (an expression ratio image, Liu, Shan & Zhang 2001):
 *   forehead   horizontal lines when the brows rise: in the middle with the inner brows (AU 1;
 *              FAP 31 mostly), to the sides with the outer brows (AU 2; FAP 35, 33), each side
 *   glabella   vertical furrows and the nasion fold between lowered brows (AU 4; FAP 31, 37)
 *   nose       wrinkles on the sides of the nose bridge (AU 9; FAP 61 with the lip corners not raised)
 *   smile      the real smiles' ratio image: deeper nasolabial folds, raised lighter cheeks, the
 *              lower-lid bulge, crow's feet (AU 6+12; FAP 59, each side; appearance_smile.c,
 *              learned from the London pairs by bench/measure_appearance)
 *   chin       the chin boss and the fold under the lower lip (AU 17; FAP 52 raised)
 *   depressor  the fold below a lowered lip corner (AU 15; FAP 59 lowered, each side)
 *   lids       the lower-lid crease of tightened lids (AU 7; FAP 21, each side)
 *   brow shade the shadow a lowered brow casts on the upper lid (AU 4; FAP 31/33, each side)
 *   nasolabial the furrow from the nose wing past the lip corner deepened, the cheek bunched
 *              above it (AU 9+10; the upper lip raised, FAP 51 up, and the nose wings, FAP 61;
 *              less where the smile's ratio image already draws the fold)
 *   pressed    lips pressed together (AU 23/24; the lower lip pushed up, FAP 52, the jaw
 *              closed): the lip line darkened, the red of the lips narrowed toward the skin's
 *   squint     the smile's squint under each eye (AU 6; the lip corner's rise the FAPs draw,
 *              each side): the bulge under the lower lid lighter, crow's feet at the outer
 *              corner (measured on the London pairs: scripts/measure_squint.py)
 * The profiles and strengths of the procedural units are project choices after the FACS
 * manual's descriptions, looked at on the shared faces; the smile's and the squint's are
 * measured. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "fapgen/fapgen.h"
#include "synth/appearance_internal.h"
#include "synth/appearance_smile.h"
#include "synth/render_internal.h"

/* public unit of each field (render.h EF_SYNTH_APP_UNITS order): the forehead's lateral
 * (F_FOREHEAD_*) and middle (F_FHMID_*) parts are one unit */
static const int k_unit_of[N_FIELDS] = {0, 0, 1, 2, 3, 3, 4, 5, 5, 6, 6, 7, 7, 0, 0, 8, 8, 9, 10, 10};

/* A skin fold along the face-frame polyline st (n <= 16 points, depths w per point, 0..1), lit
 * as a real fold under a light from the front, not a pencil line of one width (add_crease):
 *   - the furrow's shadow at its line, falling off over 0.6 sn on its crisp side (the +
 *     normal if bulge is +1, the - normal if -1) and over 1.8 sn on the bulge's side (the
 *     bunched skin rolling down into it), sn = sg (0.7 + 0.5 w): the deeper, the wider;
 *   - a fraction core of it, where the fold is deep, the crease itself, 0.5 sn wide (0.25: the
 *     nasolabial's; 0: a fold with no dark line at its bottom, the nose's since session 17);
 *   - the bulge's lit top, + hi of the shadow's depth, (1.9 + lw) sn out on its side, lw sn wide
 *     (1.3: the nasolabial's, a band parallel to the fold; wider is a rounded ridge);
 *   - the depth wavers along the fold by +-12 % (value noise over 0.08 eye distances, seeded:
 *     the same face always folds the same way), and tapers beyond the ends over 2 sn.
 * Log gain -amp w at the furrow; drawn into channel 0 (luma_to_skin colours it). */
static void add_fold(Field *fd, const EfRFrame *f, const double *st, const double *w, int n, double sg, double amp, double hi,
                     double core, double lw, int bulge, int seed)
{
    if (!fd->g) return;
    sg = fmax(sg, 0.6 / f->iod);
    double cum[16] = {0};
    if (n > 16) return;
    for (int k = 0; k + 1 < n; k++) cum[k + 1] = cum[k] + hypot(st[2 * k + 2] - st[2 * k], st[2 * k + 3] - st[2 * k + 1]);
    for (int yy = 0; yy < fd->h; yy++)
        for (int xx = 0; xx < fd->w; xx++) {
            double s, t;
            to_st(f, fd->x0 + xx, fd->y0 + yy, &s, &t);
            double best = 1e300, bd = 0, bw = 0, bover = 0, arc = 0;
            for (int k = 0; k + 1 < n; k++) {
                const double ax = st[2 * k], ay = st[2 * k + 1], ex = st[2 * k + 2] - ax, ey = st[2 * k + 3] - ay;
                const double l2 = ex * ex + ey * ey;
                if (!(l2 > 0)) continue;
                const double u = ((s - ax) * ex + (t - ay) * ey) / l2, uc = fmin(1.0, fmax(0.0, u));
                const double dist = hypot(s - ax - uc * ex, t - ay - uc * ey);
                if (dist < best) {
                    const double len = sqrt(l2);
                    best = dist;
                    bd = ((s - ax) * -ey + (t - ay) * ex) / len;
                    bover = u < 0 ? -u * len : u > 1 ? (u - 1) * len : 0;
                    bw = w[k] * (1 - uc) + w[k + 1] * uc;
                    arc = cum[k] + uc * len;
                }
            }
            if (!(bw > 0)) continue;
            const double sn = sg * (0.7 + 0.5 * bw), d = bulge * bd; /* d > 0 toward the crisp side */
            if (best > (lw > 1.3 ? 1.9 + 5 * lw : 8.0) * sn) continue; /* past the lit top's 3 widths: nothing is cut */
            const double sd = d >= 0 ? 0.6 * sn : 1.8 * sn, sc = 0.5 * sn, cw = core * bw, lo = (1.9 + lw) * sn;
            const double shadow = (1 - cw) * exp(-d * d / (2 * sd * sd)) + cw * exp(-d * d / (2 * sc * sc));
            const double lit = hi * exp(-(d + lo) * (d + lo) / (2 * lw * lw * sn * sn));
            const double taper = exp(-bover * bover / (8 * sn * sn)), waver = 1 + 0.12 * vnoise(arc / 0.08, seed);
            fd->g[(size_t)yy * fd->w * fd->ch + xx * fd->ch] += (float)(amp * bw * waver * taper * (lit - shadow));
        }
}

/* How this face's own skin changes colour as it is shaded: per channel, the slope of the
 * channel's log against the luma's log over the skin of both cheeks (the neutral image, 5 x 5
 * means), scaled so that the luma's log gain stays the one drawn (the weighted slopes sum to
 * 1) and clamped to 0.5..1.6. Real shadows on skin are warmer than a grey gain: the blue and
 * green fall faster than the red (subsurface light). (1, 1, 1) where the cheeks hold too few
 * pixels or the image is grey. */
static void skin_shade(const EfRAppearance *a, const EfImage *img, double k[3])
{
    k[0] = k[1] = k[2] = 1;
    if (img->channels != 3) return;
    const uint8_t *px = ef_image_u8(img);
    double sy = 0, syy = 0, sc[3] = {0}, syc[3] = {0}, mc[3] = {0};
    int n = 0;
    for (int side = -1; side <= 1; side += 2) {
        double se, te, sw, tw, sm, tm;
        pt_st(a, side < 0 ? 36 : 45, &se, &te), pt_st(a, side < 0 ? 31 : 35, &sw, &tw), pt_st(a, side < 0 ? 48 : 54, &sm, &tm);
        /* below the eye, outside the nose wing and the nasolabial fold, above the lip corner */
        const double s0 = fmin(se, sw + side * 0.18), s1 = fmax(se, sw + side * 0.18), t0 = te + 0.28, t1 = tm - 0.05;
        if (!(s1 > s0 && t1 > t0)) continue;
        double box[4] = {s0, t0, s1, t1}, x0, y0, x1, y1;
        st_box(&a->f, box, 2, 0.0, &x0, &y0, &x1, &y1);
        for (int y = (int)fmax(2, y0); y <= (int)fmin(a->H - 3, y1); y += 2)
            for (int x = (int)fmax(2, x0); x <= (int)fmin(a->W - 3, x1); x += 2) {
                double s, t;
                to_st(&a->f, x, y, &s, &t);
                if (s < s0 || s > s1 || t < t0 || t > t1) continue;
                double c[3] = {0, 0, 0};
                for (int dy = -2; dy <= 2; dy++)
                    for (int dx = -2; dx <= 2; dx++)
                        for (int q = 0; q < 3; q++) c[q] += px[((size_t)(y + dy) * a->W + x + dx) * 3 + q];
                for (int q = 0; q < 3; q++) c[q] = c[q] / 25 + 1;
                const double ly = log(0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]);
                sy += ly, syy += ly * ly, n++;
                for (int q = 0; q < 3; q++) sc[q] += log(c[q]), syc[q] += ly * log(c[q]), mc[q] += c[q];
            }
    }
    if (n < 50) return;
    const double vy = syy / n - (sy / n) * (sy / n);
    if (!(vy > 1e-5)) return;
    double kk[3], wsum = 0, ymean = 0.299 * mc[0] / n + 0.587 * mc[1] / n + 0.114 * mc[2] / n;
    static const double wl[3] = {0.299, 0.587, 0.114};
    for (int q = 0; q < 3; q++) {
        kk[q] = fmin(1.6, fmax(0.5, (syc[q] / n - (sy / n) * (sc[q] / n)) / vy));
        wsum += wl[q] * (mc[q] / n) / ymean * kk[q];
    }
    if (!(wsum > 0)) return;
    for (int q = 0; q < 3; q++) k[q] = kk[q] / wsum;
}

/* The luma log gains of a 1-channel scratch field over fd's box (add_fold's) in the face's
 * own skin colour (skin_shade's k): fd's channel c gains k[c] times them. */
static void luma_to_skin(Field *fd, const Field *luma, const double k[3])
{
    if (!fd->g || !luma->g) return;
    for (size_t i = 0; i < (size_t)fd->w * fd->h; i++)
        for (int c = 0; c < 3; c++) fd->g[i * 3 + c] += (float)(k[c] * luma->g[i]);
}

/* A skin-coloured fold field and its luma scratch (luma_to_skin) over the pixel box of the
 * face-frame points box (two pairs) grown by margin eye distances: fd 3 channels, luma 1.
 * EF_ERR_NOMEM with luma freed (fd's grid is the caller's, as field_alloc's). */
static int field_pair_alloc(EfRAppearance *a, const double box[4], double margin, Field *fd, Field *luma)
{
    double x0, y0, x1, y1;
    st_box(&a->f, box, 2, margin, &x0, &y0, &x1, &y1);
    if (field_alloc(fd, a, x0, y0, x1, y1, 3) || field_alloc(luma, a, x0, y0, x1, y1, 1)) {
        free(luma->g);
        luma->g = NULL;
        return EF_ERR_NOMEM;
    }
    return 0;
}

/* field_pair_alloc's luma drawn into fd in the skin colour k, the scratch freed */
static void field_pair_finish(Field *fd, Field *luma, const double k[3])
{
    luma_to_skin(fd, luma, k);
    free(luma->g);
    luma->g = NULL;
}

/* the brows' face-frame height t at s (interpolated over the brow points 17..26) */
static double brow_t(const EfRAppearance *a, double s)
{
    double ps[10], pt[10];
    for (int i = 0; i < 10; i++) pt_st(a, 17 + i, &ps[i], &pt[i]);
    /* 17..21 run toward the midline (s increasing), 22..26 away from it */
    if (s <= ps[0]) return pt[0];
    if (s >= ps[9]) return pt[9];
    for (int i = 0; i < 9; i++) {
        const double s0 = ps[i], s1 = ps[i + 1];
        if (s >= fmin(s0, s1) && s <= fmax(s0, s1) && fabs(s1 - s0) > 1e-9) return pt[i] + (pt[i + 1] - pt[i]) * (s - s0) / (s1 - s0);
    }
    return 0.5 * (pt[4] + pt[5]);
}

/* forehead lines above one side's brow (side -1 = subject's right, image left; +1 left):
 * part 0 the middle (over the inner brow, |s| below 0.2 eye distances, fading out by 0.55),
 * part 1 the rest (over the middle and outer brow); the two parts sum to the whole */
static int build_forehead(EfRAppearance *a, Field *fd, int side, int part)
{
    const double ends[2] = {side < 0 ? -0.95 : 0.0, side < 0 ? 0.0 : 0.95};
    const double top = fmin(brow_t(a, -0.5), brow_t(a, 0.5)) - 0.85;
    double box[4] = {ends[0], top, ends[1], fmax(brow_t(a, 0), brow_t(a, side * 0.5))};
    double x0, y0, x1, y1;
    st_box(&a->f, box, 2, 0.08, &x0, &y0, &x1, &y1);
    if (field_alloc(fd, a, x0, y0, x1, y1, 1)) return EF_ERR_NOMEM;
    /* four lines, 0.17 .. 0.62 eye distances above the brows, following the brow arch less as
     * they rise; broken and uneven along their length as real ones are */
    enum { NP = 24 };
    for (int j = 0; j < 4; j++) {
        const double h = 0.17 + 0.15 * j, flat = 0.25 + 0.2 * j;
        const double mid = 0.5 * (brow_t(a, -0.45) + brow_t(a, 0.45));
        double st[2 * NP], w[NP];
        for (int k = 0; k < NP; k++) {
            /* drawn toward the subject's left so that the + normal points down the face */
            const double s = -0.92 + 1.84 * k / (NP - 1);
            st[2 * k] = s;
            st[2 * k + 1] = (1 - flat) * brow_t(a, s) + flat * mid - h + 0.012 * vnoise(s * 6, 11 + j);
            const double on_side = side < 0 ? (s <= 0.02) : (s >= -0.02);
            const double taper = fmax(0.0, 1 - pow(fabs(s) / (0.95 - 0.06 * j), 4));
            const double e = fmin(1.0, fmax(0.0, (fabs(s) - 0.2) / 0.35)), inner = 1 - e * e * (3 - 2 * e);
            w[k] = on_side ? taper * fmax(0.0, 0.7 + 0.45 * vnoise(s * 4.5, 31 + j)) * (part ? 1 - inner : inner) : 0.0;
        }
        add_crease(fd, &a->f, st, w, NP, 0.011, 0.20 - 0.02 * j, 0.30);
    }
    return 0;
}

/* vertical furrows between the brows and the fold across the nasion (AU 4), as skin folds
 * (add_fold, the face's own skin colour k): each furrow a soft shadow with the skin the
 * corrugator bunches toward the midline lit beside it, no crease core; the nasion fold the
 * procerus' (the skin bunched above it). Until session 18 they were pencil creases (add_crease:
 * 0.016 eye distances, a dark core and a hard-edged lit stripe between them): two scratches, not
 * a frown (docs/rendering.md "The frown as skin folds (session 18)"). */
static int build_glabella(EfRAppearance *a, Field *fd, const double k[3])
{
    double s21, t21, s22, t22, s27, t27;
    pt_st(a, 21, &s21, &t21), pt_st(a, 22, &s22, &t22), pt_st(a, 27, &s27, &t27);
    const double tb = 0.5 * (t21 + t22), half = 0.5 * (s22 - s21);
    double box[4] = {s21, tb - 0.25, s22, t27 + 0.05};
    Field luma = {0};
    if (field_pair_alloc(a, box, 0.10, fd, &luma)) return EF_ERR_NOMEM;
    for (int side = -1; side <= 1; side += 2) {
        /* drawn downward on the subject's left, upward on the right: the + normal points
         * toward the midline on both; bulge -1 rolls the lit, bunched skin onto the inner side */
        const double sx = s27 + side * 0.42 * half;
        double st[6] = {sx + side * 0.02, tb - 0.16, sx, tb - 0.02, sx - side * 0.03, tb + 0.12};
        if (side < 0) { /* reverse */
            double r[6] = {st[4], st[5], st[2], st[3], st[0], st[1]};
            memcpy(st, r, sizeof r);
        }
        const double w[3] = {0.5, 1.0, 0.6};
        add_fold(&luma, &a->f, st, w, 3, 0.022, 0.24, 0.15, 0.0, 1.6, -1, 71 + side);
    }
    /* the nasion fold (procerus), the skin bunched above it */
    {
        const double st[6] = {s27 - 0.13, t27 - 0.02, s27, t27 - 0.04, s27 + 0.13, t27 - 0.02};
        const double w[3] = {0.5, 1.0, 0.5};
        add_fold(&luma, &a->f, st, w, 3, 0.018, 0.10, 0.10, 0.0, 1.6, 1, 75);
    }
    add_blob(&luma, &a->f, s27 - 0.55 * half, tb - 0.07, 0.07, 0.04, 0.05);
    add_blob(&luma, &a->f, s27 + 0.55 * half, tb - 0.07, 0.07, 0.04, 0.05);
    field_pair_finish(fd, &luma, k);
    return 0;
}

/* wrinkles on the sides of the upper nose and across its root (AU 9), as skin folds (add_fold:
 * a shadow rolling off the bunched skin above each, its lit top, the face's own skin colour k):
 * per side three, each curved over the nose's side and rising inward, their heights, lengths and
 * depths uneven (seeded per wrinkle, the same on every render of a face), deeper and wider than
 * the forehead's fine lines, as the FACS manual's strong AU 9 bunches the skin there. Session 17:
 * 0.024 eye distances (was 0.014), log gain -0.26 (was -0.40) with no crease core and the
 * bunched skin above each lit at 0.4 of its depth over a 1.6 sn roll (was 0.2 over 1.3): at 0.014
 * with a core they read as dark dashes (docs/rendering.md "Disgust's nose wrinkles as soft folds") */
static int build_nose(EfRAppearance *a, Field *fd, const double k[3])
{
    double s27, t27, s30, t30, s39, t39, s42, t42;
    pt_st(a, 27, &s27, &t27), pt_st(a, 30, &s30, &t30), pt_st(a, 39, &s39, &t39), pt_st(a, 42, &s42, &t42);
    const double box[4] = {s39, t27 - 0.08, s42, t27 + 0.45 * (t30 - t27)};
    Field luma = {0};
    if (field_pair_alloc(a, box, 0.10, fd, &luma)) return EF_ERR_NOMEM;
    const double half = 0.5 * (s42 - s39);
    for (int side = -1; side <= 1; side += 2)
        for (int j = 0; j < 3; j++) {
            const int id = 3 * (side + 1) + j;
            /* from beside the inner eye corner toward the dorsum, rising inward, bowed down in
             * the middle (the nose's side is round under it) */
            const double tt = t27 + (0.08 + 0.09 * j + 0.02 * hash1(id, 41)) * (t30 - t27) / 0.6;
            const double so = s27 + side * (0.72 + 0.10 * hash1(id, 43)) * half, si = s27 + side * (0.12 + 0.03 * hash1(id, 47));
            double st[6] = {so, tt + 0.03, 0.5 * (so + si), tt + 0.012 + 0.01 * hash1(id, 53), si, tt - 0.03};
            if (side > 0) { /* drawn toward the subject's left */
                double r[6] = {st[4], st[5], st[2], st[3], st[0], st[1]};
                memcpy(st, r, sizeof r);
            }
            const double d = (0.8 - 0.15 * j) * (0.85 + 0.15 * hash1(id, 59));
            const double w[3] = {side > 0 ? 0.5 : 0.5 * d, d, side > 0 ? 0.5 * d : 0.5};
            add_fold(&luma, &a->f, st, w, 3, 0.024, 0.26, 0.40, 0.0, 1.6, 1, 61 + id);
        }
    const double st[6] = {s27 - 0.14, t27 + 0.025, s27, t27, s27 + 0.14, t27 + 0.025};
    const double w[3] = {0.45, 1.0, 0.45};
    add_fold(&luma, &a->f, st, w, 3, 0.020, 0.20, 0.3, 0.0, 1.6, 1, 67);
    field_pair_finish(fd, &luma, k);
    return 0;
}

/* the smile's ratio image (appearance_smile.h, learned from real smiles) mapped onto this
 * face: the canonical frame's landmarks -> this neutral's, piecewise-affinely */
static int build_smile(EfRAppearance *a, Field *fr, Field *fl)
{
    const EfSmileEri *m = ef_appearance_smile();
    /* this face's box: the model's extent mapped through the eye similarity */
    EfShape canon;
    for (int i = 0; i < EF_SHAPE_N; i++) canon.x[i] = m->pts[2 * i], canon.y[i] = m->pts[2 * i + 1];
    EfRFrame cf;
    double cxy[2 * EF_SHAPE_N];
    for (int i = 0; i < EF_SHAPE_N; i++) cxy[2 * i] = canon.x[i], cxy[2 * i + 1] = canon.y[i];
    if (ef_rmesh_frame(cxy, &cf)) return EF_ERR_INTERNAL;
    /* face points + the model canvas's corners (through the similarity of the eye frames) */
    enum { NB = 8 };
    double src[2 * (EF_SHAPE_N + NB)], dst[2 * (EF_SHAPE_N + NB)];
    for (int i = 0; i < EF_SHAPE_N; i++) {
        src[2 * i] = canon.x[i], src[2 * i + 1] = canon.y[i];
        dst[2 * i] = a->neutral.x[i], dst[2 * i + 1] = a->neutral.y[i];
    }
    const double cx[NB] = {0, m->w / 2.0, m->w - 1.0, m->w - 1.0, m->w - 1.0, m->w / 2.0, 0, 0};
    const double cy[NB] = {0, 0, 0, m->h / 2.0, m->h - 1.0, m->h - 1.0, m->h - 1.0, m->h / 2.0};
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int k = 0; k < NB; k++) {
        double s, t;
        to_st(&cf, cx[k], cy[k], &s, &t);
        to_px(&a->f, s, t, &dst[2 * (EF_SHAPE_N + k)], &dst[2 * (EF_SHAPE_N + k) + 1]);
        src[2 * (EF_SHAPE_N + k)] = cx[k], src[2 * (EF_SHAPE_N + k) + 1] = cy[k];
        x0 = fmin(x0, dst[2 * (EF_SHAPE_N + k)]), x1 = fmax(x1, dst[2 * (EF_SHAPE_N + k)]);
        y0 = fmin(y0, dst[2 * (EF_SHAPE_N + k) + 1]), y1 = fmax(y1, dst[2 * (EF_SHAPE_N + k) + 1]);
    }
    /* the triangulation of the model's canonical points (its own, stored with it) */
    for (int side = 0; side < 2; side++) {
        Field *fd = side ? fl : fr;
        if (field_alloc(fd, a, x0, y0, x1, y1, 3)) return EF_ERR_NOMEM;
    }
    if (!fr->g) return 0;
    const int W = fr->w, H = fr->h;
    float *mx = ef_malloc_array((size_t)W * H, sizeof(float)), *my = ef_malloc_array((size_t)W * H, sizeof(float));
    if (!mx || !my) {
        free(mx), free(my);
        return EF_ERR_NOMEM;
    }
    for (int i = 0; i < EF_SHAPE_N + NB; i++) dst[2 * i] -= fr->x0, dst[2 * i + 1] -= fr->y0;
    for (int i = 0; i < W * H; i++) mx[i] = my[i] = -1e9f; /* outside every triangle: nothing */
    ef_synth_warp_maps_into(src, dst, m->tris, m->n_tris, W, H, mx, my);
    for (int yy = 0; yy < H; yy++)
        for (int xx = 0; xx < W; xx++) {
            const size_t i = (size_t)yy * W + xx;
            const double u = mx[i], v = my[i];
            if (!(u >= 0 && v >= 0 && u <= m->w - 1.001 && v <= m->h - 1.001)) continue;
            const int iu = (int)u, iv = (int)v;
            const double fu = u - iu, fv = v - iv;
            double s, t;
            to_st(&a->f, fr->x0 + xx, fr->y0 + yy, &s, &t);
            /* the subject's right half (s < 0) belongs to the right field; blended over the
             * midline so a one-sided smile has no seam */
            const double wl = fmin(1.0, fmax(0.0, 0.5 + s / 0.16));
            for (int c = 0; c < 3; c++) {
                const signed char *q = m->logr + c;
                const double v00 = q[((size_t)iv * m->w + iu) * 3], v01 = q[((size_t)iv * m->w + iu + 1) * 3];
                const double v10 = q[((size_t)(iv + 1) * m->w + iu) * 3], v11 = q[((size_t)(iv + 1) * m->w + iu + 1) * 3];
                const double val = ((v00 * (1 - fu) + v01 * fu) * (1 - fv) + (v10 * (1 - fu) + v11 * fu) * fv) / m->scale;
                fr->g[i * 3 + c] = (float)(val * (1 - wl));
                fl->g[i * 3 + c] = (float)(val * wl);
            }
        }
    free(mx), free(my);
    return 0;
}

/* a smooth 2-D value noise in [-1, 1] (isotropic: no direction, unlike a product of 1-D ones
 * with a term along s + t, which hatched the chin diagonally until session 16) */
static double vnoise2(double x, double y, int seed)
{
    const double fx = floor(x), fy = floor(y);
    const int ix = (int)fx, iy = (int)fy;
    const double u = x - fx, v = y - fy, wu = u * u * (3 - 2 * u), wv = v * v * (3 - 2 * v);
    const double a0 = hash1(ix * 7919 + iy, seed), a1 = hash1((ix + 1) * 7919 + iy, seed);
    const double b0 = hash1(ix * 7919 + iy + 1, seed), b1 = hash1((ix + 1) * 7919 + iy + 1, seed);
    return (a0 * (1 - wu) + a1 * wu) * (1 - wv) + (b0 * (1 - wu) + b1 * wu) * wv;
}

/* the mentalis' dimpled skin as a height: three value noises on lattices turned 0, 62 and 118
 * degrees, 0.035, 0.029 and 0.041 eye distances across (one lattice alone draws its square
 * grid: a checkerboard on the chin), summed over sqrt(3) (about one lattice's spread) */
static double dimple_h(double s, double t)
{
    static const double ang[3] = {0.0, 1.082, 2.059}, sc[3] = {0.035, 0.029, 0.041};
    double h = 0;
    for (int k = 0; k < 3; k++) {
        const double c = cos(ang[k]), sn = sin(ang[k]);
        h += vnoise2((c * s + sn * t) / sc[k], (-sn * s + c * t) / sc[k], 7 + 2 * k);
    }
    return h / sqrt(3.0);
}

/* the chin boss (AU 17) as a shape lit from above and in front, not a lighter patch: the
 * mentalis pushes the boss up and forward, so its upper slope (facing up, toward the light) is
 * lit and its lower slope (facing down) in shadow, both fading out softly, the front as it was;
 * the lower lip, pushed up and out over it, shades the fold under it (add_fold: crisp on the
 * lip's side, rolling softly down onto the boss, no lit band of its own: the boss's top is it);
 * the mentalis' dimples are shaded the same way (their slopes, not light and dark spots).
 * In the face's own skin colour k. A height field h's shading under a light from above is, to
 * first order, its slope down the face, dh/dt (t down): + where the surface faces up.
 * Session 18 (docs/rendering.md "The chin boss as a shaded bulge"): until then a lighter blob
 * (+0.05 log) under a grey crease 0.022 wide whose lit band lay right under it, read as a bright
 * oval with a hard top edge. Tried deeper and nearer the lip (fold 0.18 at 0.22 of the way down,
 * slope 0.14): the judge's anger fell 90 -> 77 of 103; a lift at the boss's middle cost it too. */
static int build_chin(EfRAppearance *a, Field *fd, const double k[3])
{
    double s57, t57, s8, t8, s48, t48, s54, t54;
    pt_st(a, 57, &s57, &t57), pt_st(a, 8, &s8, &t8), pt_st(a, 48, &s48, &t48), pt_st(a, 54, &s54, &t54);
    const double hw = 0.4 * (s54 - s48), ch = t8 - t57;
    /* the boss: a smooth bump (Gaussian height, rs across, rt down, centred at tc); the box
     * holds it out to 3.5 of its radii (where its shading is under 0.3 % of its peak: no edge) */
    const double tc = t57 + 0.62 * ch, rs = 0.75 * hw, rt = 0.26 * ch;
    const double box[4] = {fmin(s57 - hw, s57 - 3.5 * rs), t57, fmax(s57 + hw, s57 + 3.5 * rs), tc + 3.5 * rt};
    Field luma = {0};
    if (field_pair_alloc(a, box, 0.05, fd, &luma)) return EF_ERR_NOMEM;
    if (!luma.g) return 0;
    /* the fold under the lower lip, drawn toward the subject's left: its + normal points down,
     * the crisp side up (bulge -1) */
    const double tl = t57 + 0.30 * ch;
    const double st[8] = {s57 - 0.7 * hw, tl + 0.015, s57 - 0.3 * hw, tl, s57 + 0.3 * hw, tl, s57 + 0.7 * hw, tl + 0.015};
    const double w[4] = {0.2, 1.0, 1.0, 0.2};
    add_fold(&luma, &a->f, st, w, 4, 0.034, 0.13, 0.0, 0.0, 1.3, -1, 17);
    /* the boss and its dimples */
    for (int yy = 0; yy < luma.h; yy++)
        for (int xx = 0; xx < luma.w; xx++) {
            double s, t;
            to_st(&a->f, luma.x0 + xx, luma.y0 + yy, &s, &t);
            const double u = (s - s57) / rs, v = (t - tc) / rt, q = u * u + v * v;
            if (q > 12) continue;
            const double bump = exp(-0.5 * q);
            /* dh/dt of the bump in units of its height over rt: -v bump, +-0.61 at v = -+1 */
            const double slope = -v * bump;
            /* dimples 0.035 eye distances across, their slope down the face by central difference */
            const double e = 0.006, dn = (dimple_h(s, t + e) - dimple_h(s, t - e)) / (2 * e);
            luma.g[(size_t)yy * luma.w + xx] += (float)(0.10 * slope + 0.001 * dn * exp(-0.5 * q * 1.6));
        }
    field_pair_finish(fd, &luma, k);
    return 0;
}

/* the fold below a lowered lip corner (AU 15), one side */
static int build_depressor(EfRAppearance *a, Field *fd, int side)
{
    const int corner = side < 0 ? 48 : 54;
    double sc, tc, s8, t8;
    pt_st(a, corner, &sc, &tc), pt_st(a, 8, &s8, &t8);
    const double len = 0.45 * (t8 - tc);
    double st[6] = {sc + side * 0.02, tc + 0.03, sc + side * 0.06, tc + 0.5 * len, sc + side * 0.05, tc + len};
    double box[4] = {fmin(sc, sc + side * 0.08), tc, fmax(sc, sc + side * 0.08), tc + len};
    double x0, y0, x1, y1;
    st_box(&a->f, box, 2, 0.08, &x0, &y0, &x1, &y1);
    if (field_alloc(fd, a, x0, y0, x1, y1, 1)) return EF_ERR_NOMEM;
    if (side > 0) { /* drawn upward on the left: the + normal points away from the mouth */
        double r[6] = {st[4], st[5], st[2], st[3], st[0], st[1]};
        memcpy(st, r, sizeof r);
    }
    const double w[3] = {1.0, 0.8, 0.3};
    add_crease(fd, &a->f, st, w, 3, 0.02, 0.18, 0.4);
    return 0;
}


/* the nasolabial furrow deepened by the upper lip's raise and the nose wings' pull (AU 9+10),
 * one side: a dark fold from beside the nose wing to outside the lip corner, the cheek's
 * bunched skin lighter above it, wider than the fine creases (the fold is a broad valley) */
static int build_nasolabial(EfRAppearance *a, Field *fd, int side, const double k[3])
{
    const int wing = side < 0 ? 31 : 35, corner = side < 0 ? 48 : 54;
    double sw, tw, sc, tc;
    pt_st(a, wing, &sw, &tw), pt_st(a, corner, &sc, &tc);
    /* from above and outside the wing, bowing out, to below and outside the corner */
    const double st0[8] = {sw + side * 0.06, tw - 0.10, sw + side * 0.13, tw + 0.06, sc + side * 0.10, 0.5 * (tw + tc) + 0.10,
                           sc + side * 0.07, tc + 0.12};
    double st[8];
    memcpy(st, st0, sizeof st);
    const double box[4] = {fmin(st[0], fmin(st[2], st[4])), tw - 0.12, fmax(st[0], fmax(st[2], st[4])), tc + 0.14};
    Field luma = {0};
    if (field_pair_alloc(a, box, 0.20, fd, &luma)) return EF_ERR_NOMEM;
    /* the fold a smooth curve through the four points (Catmull-Rom, 4 samples a span), not
     * three straight strokes meeting at kinks */
    const double w0[4] = {0.5, 1.0, 0.9, 0.3};
    enum { NS = 13 };
    double cs[2 * NS], cw[NS];
    for (int i = 0; i < NS; i++) {
        const int sp = i / 4 < 3 ? i / 4 : 2;
        const double u = i / 4.0 - sp;
        const int i0 = sp > 0 ? sp - 1 : 0, i1 = sp, i2 = sp + 1, i3 = sp + 2 < 4 ? sp + 2 : 3;
        for (int c = 0; c < 2; c++) {
            const double p0 = st[2 * i0 + c], p1 = st[2 * i1 + c], p2 = st[2 * i2 + c], p3 = st[2 * i3 + c];
            cs[2 * i + c] = 0.5 * (2 * p1 + (p2 - p0) * u + (2 * p0 - 5 * p1 + 4 * p2 - p3) * u * u + (3 * p1 - p0 - 3 * p2 + p3) * u * u * u);
        }
        cw[i] = w0[i1] * (1 - u) + w0[i2] * u;
    }
    if (side < 0) /* drawn downward on the subject's left: + normal toward the mouth on both */
        for (int i = 0; i < NS / 2; i++) {
            for (int c = 0; c < 2; c++) {
                const double v = cs[2 * i + c];
                cs[2 * i + c] = cs[2 * (NS - 1 - i) + c], cs[2 * (NS - 1 - i) + c] = v;
            }
            const double v = cw[i];
            cw[i] = cw[NS - 1 - i], cw[NS - 1 - i] = v;
        }
    add_fold(&luma, &a->f, cs, cw, NS, 0.028, 0.30, 0.35, 0.25, 1.3, 1, 73 + side);
    /* the cheek bunched above the fold, outside it */
    add_blob(&luma, &a->f, sw + side * 0.30, tw + 0.02, 0.12, 0.08, 0.05);
    field_pair_finish(fd, &luma, k);
    return 0;
}

/* lips pressed together (AU 23/24): the line between them darkened and the lips' red moved
 * toward the skin around the mouth (pressed lips narrow and pale) */
static int build_press(EfRAppearance *a, Field *fd, const EfImage *img)
{
    double s48, t48, s54, t54, s51, t51, s57, t57;
    pt_st(a, 48, &s48, &t48), pt_st(a, 54, &s54, &t54), pt_st(a, 51, &s51, &t51), pt_st(a, 57, &s57, &t57);
    double box[4] = {s48, t51, s54, t57};
    double x0, y0, x1, y1;
    st_box(&a->f, box, 2, 0.06, &x0, &y0, &x1, &y1);
    if (field_alloc(fd, a, x0, y0, x1, y1, 3)) return EF_ERR_NOMEM;
    if (!fd->g) return 0;
    /* the skin's colour: the mean over a band 0.06 .. 0.14 eye distances below the lower lip */
    const uint8_t *px = ef_image_u8(img);
    const int ch = img->channels;
    double skin[3] = {0, 0, 0};
    int ns = 0;
    for (int yy = 0; yy < fd->h; yy++)
        for (int xx = 0; xx < fd->w; xx++) {
            double s, t;
            to_st(&a->f, fd->x0 + xx, fd->y0 + yy, &s, &t);
            if (t < t57 + 0.01 || s < s51 - 0.25 || s > s51 + 0.25) continue;
            const uint8_t *p = px + ((size_t)(fd->y0 + yy) * a->W + fd->x0 + xx) * ch;
            for (int c = 0; c < 3; c++) skin[c] += p[ch == 3 ? c : 0];
            ns++;
        }
    if (ns < 4) return 0;
    for (int c = 0; c < 3; c++) skin[c] /= ns;
    /* the lips: inside the outer lip contour 48..59 */
    double poly[2 * 12];
    for (int i = 0; i < 12; i++) poly[2 * i] = a->neutral.x[48 + i], poly[2 * i + 1] = a->neutral.y[48 + i];
    for (int yy = 0; yy < fd->h; yy++)
        for (int xx = 0; xx < fd->w; xx++) {
            const double x = fd->x0 + xx, y = fd->y0 + yy;
            int inside = 0;
            for (int i = 0, j = 11; i < 12; j = i++) {
                const double xi = poly[2 * i], yi = poly[2 * i + 1], xj = poly[2 * j], yj = poly[2 * j + 1];
                if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) inside = !inside;
            }
            if (!inside) continue;
            const uint8_t *p = px + ((size_t)y * a->W + (size_t)x) * ch;
            for (int c = 0; c < 3; c++) {
                const double v = fmax(1.0, p[ch == 3 ? c : 0]);
                fd->g[((size_t)yy * fd->w + xx) * 3 + c] += (float)(0.35 * log(skin[c] / v));
            }
        }
    /* the lip line: along the inner lips' midline 60 .. 64 */
    double st[10], w[5];
    for (int k = 0; k < 5; k++) {
        const int u = 60 + k, l = k == 0 ? 60 : k == 4 ? 64 : 68 - k;
        to_st(&a->f, 0.5 * (a->neutral.x[u] + a->neutral.x[l]), 0.5 * (a->neutral.y[u] + a->neutral.y[l]), &st[2 * k], &st[2 * k + 1]);
        w[k] = k == 0 || k == 4 ? 0.4 : 1.0;
    }
    /* add_crease writes channel 0 of 1-channel fields: draw into a scratch luma field */
    Field line = {0};
    if (field_alloc(&line, a, x0, y0, x1, y1, 1)) return EF_ERR_NOMEM;
    add_crease(&line, &a->f, st, w, 5, 0.012, 0.30, 0.0);
    for (size_t i = 0; i < (size_t)fd->w * fd->h; i++)
        for (int c = 0; c < 3; c++) fd->g[i * 3 + c] += line.g ? line.g[i] : 0.0f;
    free(line.g);
    return 0;
}

/* Nothing is drawn beyond the jaw line: below the top of the outline 0..16 and outside it is
 * the background, the neck, the shirt (the nasolabial unit's cheek and the chin's fold reach
 * it on narrow faces); the renderer keeps those pixels the neutral's own (render.c). */
static void mask_beyond_jaw(EfRAppearance *a)
{
    const EfShape *n = &a->neutral;
    double s0, t0, s16, t16;
    pt_st(a, 0, &s0, &t0), pt_st(a, 16, &s16, &t16);
    const double top = fmax(t0, t16);
    for (int k = 0; k < N_FIELDS; k++) {
        Field *fd = &a->fields[k];
        if (!fd->g) continue;
        for (int yy = 0; yy < fd->h; yy++)
            for (int xx = 0; xx < fd->w; xx++) {
                const double x = fd->x0 + xx, y = fd->y0 + yy;
                double s, t;
                to_st(&a->f, x, y, &s, &t);
                if (t <= top) continue;
                int in = 0;
                for (int i = 0, j = 16; i <= 16; j = i++)
                    if ((n->y[i] > y) != (n->y[j] > y) && x < (n->x[j] - n->x[i]) * (y - n->y[i]) / (n->y[j] - n->y[i]) + n->x[i])
                        in = !in;
                if (!in) memset(fd->g + ((size_t)yy * fd->w + xx) * fd->ch, 0, fd->ch * sizeof(float));
            }
    }
}

EfRAppearance *ef_rappearance_new(const EfImage *img, const EfShape *neutral, const EfRFrame *f)
{
    EfRAppearance *a = ef_calloc(1, sizeof *a);
    if (!a) return NULL;
    a->neutral = *neutral;
    a->f = *f;
    a->W = img->width, a->H = img->height, a->channels = img->channels;
    if (ef_fapgen_fapu(neutral, &a->fapu) != 0) goto fail;
    double skin[3];
    skin_shade(a, img, skin);
    int rc = build_forehead(a, &a->fields[F_FOREHEAD_R], -1, 1);
    if (!rc) rc = build_forehead(a, &a->fields[F_FOREHEAD_L], 1, 1);
    if (!rc) rc = build_forehead(a, &a->fields[F_FHMID_R], -1, 0);
    if (!rc) rc = build_forehead(a, &a->fields[F_FHMID_L], 1, 0);
    if (!rc) rc = build_nasolabial(a, &a->fields[F_NASOLAB_R], -1, skin);
    if (!rc) rc = build_nasolabial(a, &a->fields[F_NASOLAB_L], 1, skin);
    if (!rc) rc = build_press(a, &a->fields[F_PRESS], img);
    if (!rc) rc = build_glabella(a, &a->fields[F_GLABELLA], skin);
    if (!rc) rc = build_nose(a, &a->fields[F_NOSE], skin);
    if (!rc) rc = build_smile(a, &a->fields[F_SMILE_R], &a->fields[F_SMILE_L]);
    if (!rc) rc = build_chin(a, &a->fields[F_CHIN], skin);
    if (!rc) rc = build_depressor(a, &a->fields[F_DEPR_R], -1);
    if (!rc) rc = build_depressor(a, &a->fields[F_DEPR_L], 1);
    if (!rc) rc = ef_rapp_build_lids(a, &a->fields[F_LIDS_R], -1);
    if (!rc) rc = ef_rapp_build_lids(a, &a->fields[F_LIDS_L], 1);
    if (!rc) rc = ef_rapp_build_shade(a, &a->fields[F_SHADE_R], -1);
    if (!rc) rc = ef_rapp_build_shade(a, &a->fields[F_SHADE_L], 1);
    if (!rc) rc = ef_rapp_build_squint(a, &a->fields[F_SQUINT_R], -1);
    if (!rc) rc = ef_rapp_build_squint(a, &a->fields[F_SQUINT_L], 1);
    if (rc) {
        ef_error_set(rc, "renderer: appearance fields (%s)", rc == EF_ERR_NOMEM ? "out of memory" : "internal");
        goto fail;
    }
    mask_beyond_jaw(a);
    a->bx0 = a->W, a->by0 = a->H, a->bx1 = -1, a->by1 = -1;
    for (int k = 0; k < N_FIELDS; k++) {
        const Field *fd = &a->fields[k];
        if (!fd->g) continue;
        a->bx0 = fd->x0 < a->bx0 ? fd->x0 : a->bx0, a->by0 = fd->y0 < a->by0 ? fd->y0 : a->by0;
        a->bx1 = fd->x0 + fd->w - 1 > a->bx1 ? fd->x0 + fd->w - 1 : a->bx1;
        a->by1 = fd->y0 + fd->h - 1 > a->by1 ? fd->y0 + fd->h - 1 : a->by1;
    }
    if (a->bx1 >= a->bx0) {
        a->acc = ef_malloc_array((size_t)(a->bx1 - a->bx0 + 1) * (a->by1 - a->by0 + 1) * 3, sizeof(float));
        if (!a->acc) goto fail;
    }
    return a;
fail:
    ef_rappearance_free(a);
    return NULL;
}

void ef_rappearance_free(EfRAppearance *a)
{
    if (!a) return;
    for (int k = 0; k < N_FIELDS; k++) free(a->fields[k].g);
    free(a->acc);
    free(a);
}

/* how far a lip corner falls per unit of jaw opening without AU 15 (MNS / MNS; field_acts) */
static const double k_jaw_corner = 0.62;

static double clamp01x(double v, double hi) { return v < 0 ? 0 : v > hi ? hi : v; }

/* the field activations from the FAPs fapgen measures on the drawn shape */
static void field_acts(const EfRAppearance *a, const EfShape *drawn, double *fa)
{
    double v[EF_FAP_COUNT];
    unsigned char mask[EF_FAP_COUNT];
    ef_fapgen_measure(&a->neutral, &a->fapu, drawn, v, mask);
#define F(id) v[(id) - 1]
    /* brows raised (ENS): lines from 15 FAPU, full at 125 (the real surprise / brows-up
     * windows of docs/simulate.md raise the brows 90-200); the middle of the forehead with the
     * inner brow (AU 1: a sad or fearful inner raise with the outer brow level or lowered
     * lines only the middle), the sides with the outer brow (AU 2) */
    fa[F_FHMID_R] = clamp01x((0.75 * F(32) + 0.25 * F(34) - 15) / 110, 1.5);
    fa[F_FHMID_L] = clamp01x((0.75 * F(31) + 0.25 * F(33) - 15) / 110, 1.5);
    fa[F_FOREHEAD_R] = clamp01x((0.6 * F(36) + 0.4 * F(34) - 15) / 110, 1.5);
    fa[F_FOREHEAD_L] = clamp01x((0.6 * F(35) + 0.4 * F(33) - 15) / 110, 1.5);
    /* inner brows lowered and drawn together (ENS / ES) */
    const double lower = fmax(0.0, -0.5 * (F(31) + F(32))), squeeze = fmax(0.0, 0.5 * (F(37) + F(38)));
    fa[F_GLABELLA] = clamp01x((lower + 1.5 * squeeze - 10) / 90, 1.5);
    /* the nose wings pulled up and out with the lip corners not raised (a smile widens the
     * nose too without wrinkling it much) */
    const double corner_up = fmax(0.0, 0.5 * (F(59) + F(60)));
    fa[F_NOSE] = clamp01x((0.5 * (F(61) + F(62)) - 25) / 60, 1.5) * clamp01x(1 - corner_up / 300, 1);
    /* the lip corners raised (MNS), relative to the median of the London smiles the ratio
     * image was learned from */
    const EfSmileEri *m = ef_appearance_smile();
    fa[F_SMILE_R] = clamp01x(F(60) / m->fap59_ref, 2.0);
    fa[F_SMILE_L] = clamp01x(F(59) / m->fap59_ref, 2.0);
    /* the lower lip raised (MNS): the chin boss bunches under it */
    fa[F_CHIN] = clamp01x((F(52) - 40) / 200, 1.5);
    /* a lip corner lowered (MNS) by AU 15, not by the jaw: an opening jaw drags the corners down
     * with it (the real jaw drops of docs/simulate.md, no AU 15 in them: FAP 59 / FAP 3 =
     * -540 / 871 = -0.62 in the jaw-drop window, -218.1 / 390.5 = -0.56 in the surprise window),
     * so only the drop beyond k_jaw_corner x the jaw's opening folds the skin below the corner.
     * Until session 18 surprise's and fear's open mouths drew AU 15's folds at full strength. */
    const double jaw_drag = k_jaw_corner * fmax(0.0, F(3));
    fa[F_DEPR_R] = clamp01x((-F(60) - jaw_drag - 20) / 100, 1.5);
    fa[F_DEPR_L] = clamp01x((-F(59) - jaw_drag - 20) / 100, 1.5);
    /* the lower lid raised (IRISD) beyond what the smile's own ratio image already holds */
    fa[F_LIDS_R] = clamp01x((F(22) - 30) / 150, 1.5) * clamp01x(1 - fa[F_SMILE_R], 1);
    fa[F_LIDS_L] = clamp01x((F(21) - 30) / 150, 1.5) * clamp01x(1 - fa[F_SMILE_L], 1);
    /* the upper lip raised (MNS, FAP 51 negative) and the nose wings pulled (ENS): the
     * nasolabial furrow, less where the smile's ratio image draws it */
    const double lip_up = fmax(0.0, -F(51));
    fa[F_NASOLAB_R] = clamp01x((0.5 * lip_up + F(62) - 30) / 150, 1.5) * clamp01x(1 - fa[F_SMILE_R], 1);
    fa[F_NASOLAB_L] = clamp01x((0.5 * lip_up + F(61) - 30) / 150, 1.5) * clamp01x(1 - fa[F_SMILE_L], 1);
    /* the lower lip pushed up against the upper (MNS) with the jaw closed (MNS) */
    fa[F_PRESS] = clamp01x((F(52) - 60) / 200, 1.5) * clamp01x(1 - fmax(0.0, F(3)) / 150, 1);
    /* the brow lowered (ENS) */
    fa[F_SHADE_R] = clamp01x((-0.6 * F(32) - 0.4 * F(34) - 10) / 90, 1.5);
    fa[F_SHADE_L] = clamp01x((-0.6 * F(31) - 0.4 * F(33) - 10) / 90, 1.5);
    /* the lip corner's rise in eye distances before the clamps, as the cheek's rise follows it
     * (render_lids.c: nothing below 0.005, in full from 0.02, saturating past 0.12) */
    fa[F_SQUINT_R] = ef_rlids_cheek_rise(a->rise[0]) / EF_RAPP_SQUINT_C_REF;
    fa[F_SQUINT_L] = ef_rlids_cheek_rise(a->rise[1]) / EF_RAPP_SQUINT_C_REF;
#undef F
}

void ef_rappearance_set_rise(EfRAppearance *a, const double rise[2]) { a->rise[0] = rise[0], a->rise[1] = rise[1]; }

int ef_rappearance_apply(EfRAppearance *a, const EfShape *drawn, const EfImage *img, EfImage *tex, double *act)
{
    double fa[N_FIELDS];
    field_acts(a, drawn, fa);
    int n[EF_SYNTH_APP_UNITS] = {0}, any = 0;
    memset(act, 0, EF_SYNTH_APP_UNITS * sizeof(double));
    for (int k = 0; k < N_FIELDS; k++) {
        act[k_unit_of[k]] += fa[k], n[k_unit_of[k]]++;
        any |= fa[k] > 0 && a->fields[k].g;
    }
    for (int u = 0; u < EF_SYNTH_APP_UNITS; u++) act[u] /= n[u] ? n[u] : 1;
    if (!any) return 0;
    /* the log gains of every active field summed over the union box, then applied */
    const int bw = a->bx1 - a->bx0 + 1, bh = a->by1 - a->by0 + 1;
    memset(a->acc, 0, (size_t)bw * bh * 3 * sizeof(float));
    for (int k = 0; k < N_FIELDS; k++) {
        const Field *fd = &a->fields[k];
        if (!(fa[k] > 0) || !fd->g) continue;
        const float s = (float)fa[k];
        for (int y = 0; y < fd->h; y++) {
            float *row = a->acc + ((size_t)(fd->y0 + y - a->by0) * bw + (fd->x0 - a->bx0)) * 3;
            const float *g = fd->g + (size_t)y * fd->w * fd->ch;
            if (fd->ch == 3)
                for (int x = 0; x < 3 * fd->w; x++) row[x] += s * g[x];
            else
                for (int x = 0; x < fd->w; x++) {
                    const float v = s * g[x];
                    row[3 * x] += v, row[3 * x + 1] += v, row[3 * x + 2] += v;
                }
        }
    }
    const uint8_t *src = ef_image_u8(img);
    uint8_t *dst = ef_image_u8(tex);
    const int ch = img->channels;
    for (int y = 0; y < bh; y++) {
        const float *g = a->acc + (size_t)y * bw * 3;
        const size_t o = ((size_t)(a->by0 + y) * img->width + a->bx0) * ch;
        for (int x = 0; x < bw; x++) {
            if (ch == 3) {
                for (int c = 0; c < 3; c++) {
                    const float v = src[o + 3 * x + c] * expf(g[3 * x + c]);
                    dst[o + 3 * x + c] = (uint8_t)(v >= 255.0f ? 255 : lrintf(v));
                }
            } else {
                const float v = src[o + x] * expf((g[3 * x] + g[3 * x + 1] + g[3 * x + 2]) / 3);
                dst[o + x] = (uint8_t)(v >= 255.0f ? 255 : lrintf(v));
            }
        }
    }
    return 1;
}
