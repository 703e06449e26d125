/* The renderer's mouth interior (synth/render_internal.h): the opening between the parted
 * inner lips painted as a cavity with teeth fixed to the skull and the jaw, gum and tongue
 * (docs/rendering.md, "A mouth interior"). */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "synth/render_internal.h"

int ef_rmesh_in_poly(const double *poly, int n, double px, double py)
{
    int inside = 0;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        const double xi = poly[2 * i], yi = poly[2 * i + 1], xj = poly[2 * j], yj = poly[2 * j + 1];
        if ((yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi) inside = !inside;
    }
    return inside;
}

void ef_rmesh_smooth_contour(const double *xy, int first, int n, int sub, double tension, double *out)
{
    for (int k = 0; k < n; k++) {
        const int i0 = first + (k + n - 1) % n, i1 = first + k, i2 = first + (k + 1) % n, i3 = first + (k + 2) % n;
        for (int s = 0; s < sub; s++) {
            const double t = (double)s / sub, t2 = t * t, t3 = t2 * t;
            const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
            for (int c = 0; c < 2; c++) {
                const double p0 = xy[2 * i0 + c], p1 = xy[2 * i1 + c], p2 = xy[2 * i2 + c], p3 = xy[2 * i3 + c];
                const double m1 = tension * (p2 - p0), m2 = tension * (p3 - p1);
                out[2 * (sub * k + s) + c] = h00 * p1 + h10 * m1 + h01 * p2 + h11 * m2;
            }
        }
    }
}

/* Cubic spline through the n (3..8) points pts of xy, parameterised by chord length, its end
 * intervals parabolic (the second derivative there that of the next interval: the lip's
 * curve turns along its whole length into the corner; a natural spline, straight at the
 * corners, bent sharply at the point next to them), sampled sub times per interval from the
 * first point (the last point not included): out gets (n - 1) * sub points. */
static void lip_spline(const double *xy, const int *pts, int n, int sub, double *out)
{
    double t[8], m[2][8], a[8], b[8], c[8], r[8];
    t[0] = 0;
    for (int k = 1; k < n; k++)
        t[k] = t[k - 1] + fmax(1e-6, hypot(xy[2 * pts[k]] - xy[2 * pts[k - 1]], xy[2 * pts[k] + 1] - xy[2 * pts[k - 1] + 1]));
    for (int d = 0; d < 2; d++) {
        /* the tridiagonal system for the second derivatives m[1..n-2] */
        for (int k = 1; k + 1 < n; k++) {
            const double h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
            const double y0 = xy[2 * pts[k - 1] + d], y1 = xy[2 * pts[k] + d], y2 = xy[2 * pts[k + 1] + d];
            a[k] = h0, b[k] = 2 * (h0 + h1), c[k] = h1, r[k] = 6 * ((y2 - y1) / h1 - (y1 - y0) / h0);
        }
        b[1] += a[1], b[n - 2] += c[n - 2]; /* parabolic runout: m[0] = m[1], m[n-1] = m[n-2] */
        for (int k = 2; k + 1 < n; k++) { /* forward elimination (diagonally dominant) */
            const double w = a[k] / b[k - 1];
            b[k] -= w * c[k - 1], r[k] -= w * r[k - 1];
        }
        for (int k = n - 2; k >= 1; k--) m[d][k] = (r[k] - (k + 2 < n ? c[k] * m[d][k + 1] : 0)) / b[k];
        m[d][0] = m[d][1], m[d][n - 1] = m[d][n - 2];
    }
    for (int k = 0; k + 1 < n; k++) {
        const double h = t[k + 1] - t[k];
        for (int s = 0; s < sub; s++) {
            const double u = h * s / sub, v = h - u;
            for (int d = 0; d < 2; d++) {
                const double y0 = xy[2 * pts[k] + d], y1 = xy[2 * pts[k + 1] + d], m0 = m[d][k], m1 = m[d][k + 1];
                out[2 * (sub * k + s) + d] =
                    (m0 * v * v * v + m1 * u * u * u) / (6 * h) + (y0 / h - m0 * h / 6) * v + (y1 / h - m1 * h / 6) * u;
            }
        }
    }
}

static const int k_upper[5] = {60, 61, 62, 63, 64}, k_lower[5] = {60, 67, 66, 65, 64};

void ef_rmesh_mouth_outline(const double *dst, double *out)
{
    static const int k_lower_back[5] = {64, 65, 66, 67, 60};
    lip_spline(dst, k_upper, 5, EF_RMESH_MOUTH_SUB, out);
    lip_spline(dst, k_lower_back, 5, EF_RMESH_MOUTH_SUB, out + 2 * 4 * EF_RMESH_MOUTH_SUB);
}

enum { MOUTH_N = EF_RMESH_MOUTH_N };

/* Depth (px down the face from the line through p0 along the mouth) of the polyline pts
 * (n points of xy, in order) at position u along the mouth (px from the centre cx, cy, along
 * rx, ry): linear between the points, the end points' depth beyond them. */
static double polyline_depth(const double *xy, const int *pts, int n, double cx, double cy, double rx, double ry,
                             double dx, double dy, double ox, double oy, double u)
{
    double pu[8], pd[8];
    for (int k = 0; k < n; k++) {
        const double x = xy[2 * pts[k]], y = xy[2 * pts[k] + 1];
        pu[k] = (x - cx) * rx + (y - cy) * ry;
        pd[k] = (x - ox) * dx + (y - oy) * dy;
    }
    /* pts run from the image-left corner to the image-right one (pu increasing) */
    if (u <= pu[0]) return pd[0];
    for (int k = 0; k + 1 < n; k++)
        if (u <= pu[k + 1]) {
            const double w = pu[k + 1] - pu[k];
            return w > 1e-9 ? pd[k] + (pd[k + 1] - pd[k]) * (u - pu[k]) / w : pd[k + 1];
        }
    return pd[n - 1];
}

/* The mouth's geometry for its shading (ef_rmesh_paint_mouth). */
typedef struct {
    const double *dst;
    double dx, dy, rx, ry;  /* down the face; along the mouth toward image right */
    double cx, cy, half_w;  /* the drawn inner corners' midpoint, half their distance */
    double ulx, uly;        /* depths are measured below the line through the drawn 62 */
    double half_w0, occ, jaw, up_h, lo_h;
    double mid0, mid_c;     /* the lips' midline depth in the middle and at the corners */
    double rim;             /* the rim shadow's width (px): 8 % of the opening, 0.8 .. 2.5 */
    double lip[3];          /* the drawn upper lip's mean colour (lip_colour) */
    double gum[3];          /* the gum's colour, the deep cavity's, the tongue's (k_deep ..) */
    double deep[3], tongue[3];
    double teeth[3];        /* the teeth's colour in the face's light (from its sclera) */
    double enamel;          /* the incisal edges' translucent run (px) */
} MouthGeom;

static double smoothstep(double a, double b, double x)
{
    const double t = fmin(1.0, fmax(0.0, (x - a) / (b - a)));
    return t * t * (3 - 2 * t);
}

/* The shading of a row of crowns at au (px along the mouth in neutral half widths, >= 0) for
 * the gaps gap[0..n-1] (the first at the midline): each crown rounded (darker toward its sides,
 * 0.90 at a gap), a faint line between neighbours (0.94 at the gap, 0.6 px wide). Beyond the
 * last crown the shading stays that of its far edge (it went negative there, and a broad
 * smile's corners wrapped to white and cyan). The buccal corridor (corridor() below): the
 * dental arch turns back into the cheeks' shadow, so the teeth darken with their place along
 * the arch (au), not with the opening's width: f = 1 - 0.6 x smoothstep(0.45, 1.1, au), and
 * near the lips' corners (u: -1 .. 1 across the drawn opening) down to 0.55 at them, the
 * darker of the two, f of the way from the cavity's colour to the tooth's. Measured on the 58
 * London smiles that open the lips (dlib's inner lips, luma per tenth of the neutral's inner
 * half width against the opening's 75th percentile, medians): 0.93 at 0.1-0.3, 0.85 at
 * 0.3-0.4, 0.75 at 0.6-0.7, 0.61 at 0.8-0.9, 0.46 at 0.9-1.0, 0.34 at 1.0-1.1 (against the
 * middle's: 0.91, 0.81, 0.66, 0.49, 0.37 at 0.35, 0.65, 0.85, 0.95, 1.05; this rule 1.00,
 * 0.87, 0.60, 0.48, 0.41; scripts/measure_teeth.py). Darkening with u alone drew a broad
 * smile's teeth as a flat bright strip to its corners (twice the apex: the opening twice as
 * wide, the teeth bright to 1.5 neutral half widths). */
static double crown_shade(const double *gap, int n, const double *lit, double au, double half_w0)
{
    int k = 0;
    while (k + 1 < n && au >= gap[k + 1]) k++;
    /* each crown its own surface: the central incisors face the light, the others turn from it
     * a little more with each tooth (lit[k]), blended over 0.6 px at the gap (no step) */
    double face = lit[k];
    if (k + 1 < n) face += (lit[k + 1] - lit[k]) * smoothstep(gap[k + 1] - 0.6 / half_w0, gap[k + 1] + 0.6 / half_w0, au);
    const double lo = gap[k], hi = k + 1 < n ? gap[k + 1] : gap[k] + 2 * (gap[k] - gap[k - 1]);
    const double hw = 0.5 * (hi - lo), d = fmax(0.0, fmin(au - lo, hi - au)); /* to the nearer gap */
    const double round = 1.0 - 0.10 * pow(1.0 - fmin(1.0, d / hw), 2);
    const double line = 1.0 - 0.06 * exp(-pow(d * half_w0 / 0.6, 2));
    return face * round * line;
}

/* The mouth's mucosa against the face's own drawn lips (lip_colour), per channel: the gum above
 * the upper teeth, the gum below the lower ones, the deep cavity and the tongue. Measured on
 * the shared clips' open mouths (cap12 frames 295, 355, cap13 405, 415: dlib's points, the
 * inner-lip polygon's pixels darker than the lips, by thirds from the upper lip down, against
 * the mean of the pixels between the outer and the inner lip contours): the upper two thirds
 * R 0.48-0.62 G 0.26-0.46 B 0.17-0.64 of the lips (luma 0.37-0.56), the lower third (the
 * tongue) R 0.78-0.86 G 0.68-0.88 B 0.95-1.13 (luma 0.75-0.86); on the London smiles that part
 * the lips (50 faces, light and dark) the same pixels keep the lips' hue: the three channels'
 * ratios within 0.1 of each other on most faces, 0.65 0.65 0.64 on London 061. The deep
 * cavity here is darker than those clips' (0.28 of the lips' red; the render's upper two
 * thirds 0.20-0.27 of its lips' luma, tests/test_render_mouth_open.c: a lighter cavity lost
 * the classifiers' fear and surprise faces, docs/rendering.md "Open mouths"), the tongue 0.62
 * of the lips, a little bluer (0.62 0.58 0.71 until session 18: a lilac tongue tip between a
 * smile's rows; its luma kept). The fixed maroon and red tongue (128, 42, 48) were 1.7 x a
 * dark face's lips in red and half them in green: red paint. */
static const double k_upper_gum = 0.85, k_lower_gum = 0.72;
static const double k_deep[3] = {0.28, 0.21, 0.23}, k_tongue[3] = {0.65, 0.57, 0.655};
/* TONGUE_TIP (session 18): the tongue's tip behind the lower incisors rises k_tip_gap of the
 * rows' gap above their edge (at most k_tip_w neutral half widths), k_tip_light of the way to
 * the tongue's colour, fading out as the rows' gap grows from 0.3 to 0.7 neutral half widths
 * (a smile's gap 0.3 on London 001, fear's 0.75: with the tip half lit there too, the second
 * classifier's fear fell 40 -> 34 of 103, its lost faces read angry); the cavity k_corner of its
 * light at the corners (the cheeks' shadow; 0.55 before). Real smiles whose jaw parts show the
 * lower teeth and the tongue behind them, not a dark crescent (London smiling 097, single_face
 * frame 50). */
static const double k_tip_gap = 0.55, k_tip_w = 0.30, k_tip_light = 0.85, k_corner = 0.45;

static double luma(const double c[3]) { return 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2]; }

/* A tooth's colour rgb (shaded) in the buccal corridor at au, u (crown_shade): toward
 * k_corridor x the deep cavity's colour deep (the cheeks' shadow, darker than the open
 * cavity: on light faces the old fixed maroon's level, which disgust's closed teeth were
 * judged with). The luma is that of the plain mix, L = L_d + (L_t - L_d) f; the hue moves
 * k_corridor_hue x m of the way from the tooth's to the cavity's, m = (L_t - L) / (L_t - L_d)
 * the share of the darkening (tooth_under_lip's rule). The plain mix kept the ivory's hue down
 * to the dark (the cavity's share of it (1 - f) L_d / L, 0.08 at f = 0.5 on a light face): a
 * grey-green crown between the red lips at a smile's corners, where real smiles' shadowed
 * teeth take the lips' hue (scripts/measure_teeth_hue.py: the lip-hue share of the corners'
 * pixels between the teeth and the dark 0.43 0.60 0.70, quartiles of 54 London smiles; the
 * renders, tests/test_render_mouth_band.c's 2nd test: main's plain mix 0.34, the full share
 * m 1.28, redder than the lips, k_corridor_hue = 0.45 0.67). */
static const double k_corridor = 0.7, k_corridor_hue = 0.45;
static void corridor(double au, double u, const double deep[3], double rgb[3])
{
    const double arch = 1.0 - 0.60 * smoothstep(0.45, 1.10, au), lips = 1.0 - 0.45 * smoothstep(0.60, 1.0, fabs(u));
    const double f = fmin(arch, lips);
    if (!(f < 1.0)) return;
    double d[3];
    for (int c = 0; c < 3; c++) d[c] = k_corridor * deep[c];
    const double lt = luma(rgb), ld = luma(d), l = ld + (lt - ld) * f;
    if (!(lt > ld + 1e-6) || !(ld > 1e-6)) {
        for (int c = 0; c < 3; c++) rgb[c] = d[c] + (rgb[c] - d[c]) * f;
        return;
    }
    const double m = k_corridor_hue * (lt - l) / (lt - ld);
    for (int c = 0; c < 3; c++) rgb[c] = l * ((1 - m) * rgb[c] / lt + m * d[c] / ld);
}

/* the gaps between the upper crowns (central and lateral incisors, canine, premolars) and the
 * lower ones (narrower incisors), in neutral half mouth widths from the midline */
static const double k_gaps_up[5] = {0, 0.30, 0.55, 0.76, 0.95}, k_gaps_lo[6] = {0, 0.20, 0.40, 0.60, 0.78, 0.95};
/* each crown's light (crown_shade): the central incisors brightest, every tooth farther along
 * the arch a little darker (its face turned from the front light); the lower incisors, narrower
 * and behind the upper ones, evenly lit among themselves */
static const double k_lit_up[5] = {1.0, 0.93, 0.88, 0.85, 0.83}, k_lit_lo[6] = {1.0, 0.97, 0.93, 0.89, 0.86, 0.84};

/* An upper tooth's colour into rgb: the teeth's colour x shade (its crown and biting edge), in
 * the shadow f (the gum line's and the upper lip's: the luma it keeps, 0..1) whose light is the
 * lip's: a pixel darkened to luma L takes k_lip_hue x m of the way from the tooth's normalised
 * colour to the lip's, m = (L_tooth - L) / (L_tooth - L_lip) (the hue of the lip/tooth mix of
 * that luma at k_lip_hue = 1); its luma stays L. Where the lip covers the gum, the teeth seen
 * under it are their darker top in the lip's shadow; scaling the ivory there drew a grey band
 * between the lip's red and the teeth (happy's, fear's and surprise's apexes). Real smiles rise
 * from the lip to the teeth in the lip's hue: scripts/measure_lip_edge.py, the band's warmth share
 * against its darkness share 0.67 0.80 0.93 (quartiles of 54 London smiles; 1: a plain mix, 0:
 * a darkened tooth). k_lip_hue = 1 drew the renders' band warmer than that (1.05-1.69),
 * 0.65 gives 0.67-1.55 (tests/test_render_mouth_band.c; main's grey band -0.01-0.24). hue:
 * k_lip_hue for the upper teeth under the upper lip, k_lower_hue for the lower teeth in the
 * upper teeth's and the lips' shadow (their 0.86 .. 0.6 is shadow, not the crowns' shading). */
static const double k_lip_hue = 0.65, k_lower_hue = 1.0;
/* The lower teeth's light, 0.86 of the teeth. Session 17 tried an overbite (the lower incisors'
 * edge 0.08 neutral half widths above the upper's, the lower row 0.74 where the rows close): it
 * cost the second classifier five smiles (docs/rendering.md, "Tried in session 17"); a smile's
 * gap between the rows is the tongue's tip instead (mouth_colour, TONGUE_TIP). */
static const double k_lower_shadow = 0.86;
static void tooth_under_lip(const MouthGeom *g, double shade, double f, double hue, double rgb[3])
{
    const double lt = 0.299 * g->teeth[0] + 0.587 * g->teeth[1] + 0.114 * g->teeth[2];
    const double ll = fmax(1.0, 0.299 * g->lip[0] + 0.587 * g->lip[1] + 0.114 * g->lip[2]);
    const double l = lt * shade * f;
    const double m = lt > ll ? hue * fmin(1.0, fmax(0.0, (lt * shade - l) / (lt - ll))) : 0.0;
    for (int c = 0; c < 3; c++) rgb[c] = l * ((1 - m) * g->teeth[c] / fmax(1.0, lt) + m * g->lip[c] / ll);
}

/* A crown's biting edge d px from its last row: enamel there is thin and translucent, the
 * cavity behind it shows through (up to k_enamel_see of the way to the cavity's colour cav at
 * the edge, none w px in). The old edge, the crown darkened to 0.75 over its last 0.7 px
 * against the cavity, drew a dark line then a step to the cavity: the teeth's rows read as a
 * cut-out strip with a dark shelf under the upper row and over the lower one. */
static const double k_enamel_see = 0.55;
static void translucent_edge(double d, double w, const double cav[3], double rgb[3])
{
    const double see = k_enamel_see * (1.0 - smoothstep(0.0, w, d));
    for (int c = 0; c < 3; c++) rgb[c] += (cav[c] - rgb[c]) * see;
}

/* The crowns' backs seen just past their biting edges (mouth_colour): k_back_light of the
 * teeth's luma in the lips' hue, up to k_back_see of the way from the cavity at the edge, none
 * k_back_run x the enamel's run into the cavity. */
static const double k_back_light = 0.45, k_back_see = 0.5, k_back_run = 1.5;

/* The colour of the opening at (x, y) (RGB, not yet blended); returns 1 on a tooth. */
static int mouth_colour(const MouthGeom *g, double x, double y, double rgb[3])
{
    const double along = (x - g->cx) * g->rx + (y - g->cy) * g->ry; /* px along the mouth */
    const double u = along / g->half_w;                              /* -1 .. 1 across */
    const double depth = (x - g->ulx) * g->dx + (y - g->uly) * g->dy; /* px below the upper lip */
    const double d_up = polyline_depth(g->dst, k_upper, 5, g->cx, g->cy, g->rx, g->ry, g->dx, g->dy, g->ulx, g->uly, along);
    const double d_lo = polyline_depth(g->dst, k_lower, 5, g->cx, g->cy, g->rx, g->ry, g->dx, g->dy, g->ulx, g->uly, along);
    const double v = fmin(1.0, fmax(0.0, (depth - d_up) / fmax(1.0, d_lo - d_up))); /* 0 upper lip .. 1 lower */
    const double side = fmax(0.0, 1.0 - 0.55 * u * u);                             /* darker toward the corners */
    /* the teeth's arc here: half the lips' midline parabola, and the dental arch turning back
     * (up by 0.10 x the half width at the corners) */
    const double au = fabs(along) / g->half_w0; /* along the teeth, in neutral half widths */
    const double uu = fmin(1.0, u * u);
    const double arc = 0.5 * (g->mid_c - g->mid0) * uu - 0.10 * g->half_w0 * fmin(1.0, au * au);
    const double e_up = g->occ + arc, e_lo = g->occ + g->jaw + arc;
    /* the cavity, the tongue's domed back rising from the lower lip: both in the hue of the
     * face's own lips (k_deep, k_tongue) */
    double cav[3];
    {
        double t = smoothstep(0.42 + 0.25 * uu, 0.92 + 0.08 * uu, v);
        /* the tongue's tip rests behind the lower incisors, its top just under their edge:
         * between a smile's rows of teeth the cavity grades from the upper row's shadow into
         * it (TONGUE_TIP), not one dark crescent */
        if (g->jaw > 0 && depth < e_lo) {
            const double tip = fmin(k_tip_gap * (e_lo - e_up), k_tip_w * g->half_w0);
            /* a dropped jaw's (fear's, surprise's) tongue lies lower, back in the dark */
            const double light = k_tip_light * (1.0 - smoothstep(0.3, 0.7, (e_lo - e_up) / g->half_w0));
            if (tip > 0.3) t = fmax(t, light * smoothstep(e_lo - 1.8 * tip, e_lo - 0.2 * tip, depth) * (1.0 - 0.6 * uu));
        }
        const double shade = k_corner + (1.0 - k_corner) * side;
        for (int c = 0; c < 3; c++) cav[c] = (g->deep[c] + (g->tongue[c] - g->deep[c]) * t) * shade;
    }
    memcpy(rgb, cav, sizeof cav);
    /* the upper lip's shadow along the rim (the lower lip's below) */
    const double rim_up = 1.0 - 0.25 * exp(-fmax(0.0, depth - d_up) / g->rim);
    int lip_shaded = 0, tooth = 0; /* the upper lip's shadow already in rgb; a tooth here */
    if (depth < e_up && depth >= e_up - g->up_h) {
        /* upper teeth: the crowns rounded, darker toward the gum line and the corners, the
         * biting edge translucent (translucent_edge: the cavity shows through), in the
         * upper lip's shadow where they meet it, that shadow in the lip's hue (tooth_under_lip) */
        const double t = (e_up - depth) / g->up_h; /* 0 edge .. 1 gum line */
        const double shade = crown_shade(k_gaps_up, 5, k_lit_up, au, g->half_w0);
        tooth_under_lip(g, shade, (1.0 - 0.30 * t * t) * rim_up, k_lip_hue, rgb);
        corridor(au, u, g->deep, rgb);
        translucent_edge(e_up - depth, g->enamel, cav, rgb);
        lip_shaded = tooth = 1;
    } else if (depth < e_up - g->up_h) {
        /* the gum above the upper teeth, faded into the cavity where the lip uncovers less than
         * 2.5 px of it (no thread of gum along the lip's edge) */
        const double shows = smoothstep(0.5, 2.5, e_up - g->up_h - d_up);
        for (int c = 0; c < 3; c++) rgb[c] = cav[c] + (g->gum[c] * side - cav[c]) * shows;
    } else if (depth >= e_lo && depth < e_lo + g->lo_h) {
        /* lower teeth: in the upper teeth's shadow, darker downward, that shadow in the lips'
         * hue (tooth_under_lip; scaling the ivory drew them grey-blue under a red lip) */
        const double t = (depth - e_lo) / g->lo_h;
        tooth_under_lip(g, crown_shade(k_gaps_lo, 6, k_lit_lo, au, g->half_w0), k_lower_shadow * (1.0 - 0.30 * t * t),
                        k_lower_hue, rgb);
        corridor(au, u, g->deep, rgb);
        translucent_edge(depth - e_lo, g->enamel, cav, rgb);
        tooth = 1;
    } else if (depth >= e_up && depth < e_lo) {
        /* the cavity just past a biting edge: the crown's back, lit through its enamel, then the
         * dark (no black shelf cut under the upper row and over the lower one) */
        const double near = fmax(1.0 - smoothstep(0.0, k_back_run * g->enamel, depth - e_up),
                                 1.0 - smoothstep(0.0, k_back_run * g->enamel, e_lo - depth));
        if (near > 0) {
            double back[3];
            tooth_under_lip(g, 1.0, k_back_light, 1.0, back);
            corridor(au, u, g->deep, back); /* in the cheeks' shadow as the crowns are */
            for (int c = 0; c < 3; c++) rgb[c] += (back[c] - rgb[c]) * k_back_see * near;
        }
    } else if (depth >= e_lo + g->lo_h && g->jaw > 0) {
        /* the lower gum below the lower teeth, in the lips' hue, toward the lower lip only
         * (the teeth's arc rises toward the corners: near them "below the lower teeth" reaches
         * the upper lip) */
        const double near_lo = smoothstep(0.45, 0.75, v);
        for (int c = 0; c < 3; c++) rgb[c] = cav[c] + (g->lip[c] * k_lower_gum * side - cav[c]) * near_lo;
    }
    /* the lips' shadow along the rim: the upper lip's deeper than the lower's */
    const double sh = (lip_shaded ? 1.0 : rim_up) - 0.12 * exp(-fmax(0.0, d_lo - depth) / g->rim);
    for (int c = 0; c < 3; c++) rgb[c] *= sh;
    return tooth;
}

/* The lips' colour: the mean colour of the upper lip's red as out shows it before the mouth is
 * painted (the warped neutral lips, between the outer contour 48..54 and the inner 60..64 of
 * dst). The gum, the cavity and the tongue are the same mucosa as the lips' red, pigmented
 * with it (a fixed pink glowed on dark faces): their colours are the lips' scaled (k_deep ..).
 * The fixed (176, 73, 78) when the lip covers fewer than 8 pixels. */
static void lip_colour(const double *dst, const EfImage *out, double lip[3])
{
    double poly[2 * 12];
    for (int i = 0; i < 7; i++) poly[2 * i] = dst[2 * (48 + i)], poly[2 * i + 1] = dst[2 * (48 + i) + 1];
    for (int i = 0; i < 5; i++) poly[2 * (7 + i)] = dst[2 * (64 - i)], poly[2 * (7 + i) + 1] = dst[2 * (64 - i) + 1];
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int i = 0; i < 12; i++) {
        x0 = fmin(x0, poly[2 * i]), x1 = fmax(x1, poly[2 * i]);
        y0 = fmin(y0, poly[2 * i + 1]), y1 = fmax(y1, poly[2 * i + 1]);
    }
    const int ch = out->channels;
    const uint8_t *px = ef_image_u8(out);
    double sum[3] = {0, 0, 0};
    int n = 0;
    for (int y = (int)fmax(0, floor(y0)); y <= (int)fmin(out->height - 1, ceil(y1)); y++)
        for (int x = (int)fmax(0, floor(x0)); x <= (int)fmin(out->width - 1, ceil(x1)); x++) {
            if (!ef_rmesh_in_poly(poly, 12, x, y)) continue;
            const uint8_t *p = px + ((size_t)y * out->width + x) * ch;
            for (int c = 0; c < 3; c++) sum[c] += p[ch == 3 ? c : 0];
            n++;
        }
    static const double k_fixed[3] = {176, 73, 78};
    for (int c = 0; c < 3; c++) lip[c] = n >= 8 ? sum[c] / n : k_fixed[c];
}

/* The teeth's colour in the face's own light: ivory (226, 218, 200: the old fixed colour) at
 * 1.35 x the luma of the face's neutral sclera (ef_rmesh_sclera_colour), at most the ivory
 * itself; the ivory when the eyes show too little. On the London smiles the mouth's 75th
 * percentile luma (the teeth) is 1.10 x the neutral's sclera (median over 42 open smiles,
 * quartiles 0.76 and 1.26; tests/test_render_mouth.c measures the render the same way), and
 * the painted teeth's shading averages about 0.85 of their colour. The sclera's hue is not
 * taken (a video's compression or the light tints it). The fixed ivory ignored the photo's
 * exposure: on London faces at half their brightness it gave 1.8 x their sclera. */
static const double k_teeth_warm = 0.08;
static void teeth_colour(const double *src, const EfImage *neutral, double teeth[3])
{
    static const double k_ivory[3] = {226, 218, 200};
    const double ivory_l = 0.299 * k_ivory[0] + 0.587 * k_ivory[1] + 0.114 * k_ivory[2];
    double sc[3], k = 1.0;
    if (ef_rmesh_sclera_colour(src, neutral, sc)) k = fmin(1.0, 1.35 * (0.299 * sc[0] + 0.587 * sc[1] + 0.114 * sc[2]) / ivory_l);
    for (int c = 0; c < 3; c++) teeth[c] = k * k_ivory[c];
}

/* The opening is painted k_over_lip px beyond its outline: the lips' triangles end on the
 * straight inner-lip polygon, and their last pixel row is the neutral's line where the lips
 * met, stretched (a light or dark thread along the opening where the outline is the
 * polygon's edge: the seam). */
static const double k_over_lip = 0.8;

/* Moves each of the n points of the closed polygon xy by d px along its outward normal (the
 * perpendicular of its neighbours' chord, away from the points' mean). */
static void grow(double *xy, int n, double d)
{
    double cx = 0, cy = 0, moved[2 * MOUTH_N];
    for (int i = 0; i < n; i++) cx += xy[2 * i] / n, cy += xy[2 * i + 1] / n;
    for (int i = 0; i < n; i++) {
        const int a = (i + n - 1) % n, b = (i + 1) % n;
        double nx = xy[2 * b + 1] - xy[2 * a + 1], ny = -(xy[2 * b] - xy[2 * a]);
        const double l = hypot(nx, ny);
        if (!(l > 1e-9)) nx = xy[2 * i] - cx, ny = xy[2 * i + 1] - cy;
        const double m = fmax(1e-9, hypot(nx, ny));
        const double sgn = nx * (xy[2 * i] - cx) + ny * (xy[2 * i + 1] - cy) >= 0 ? 1 : -1;
        moved[2 * i] = xy[2 * i] + sgn * d * nx / m, moved[2 * i + 1] = xy[2 * i + 1] + sgn * d * ny / m;
    }
    memcpy(xy, moved, 2 * n * sizeof(double));
}

/* The distance (px) from (x, y) to the closed polyline xy of n points. */
static double outline_dist(const double *xy, int n, double x, double y)
{
    double best = 1e300;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        const double ax = xy[2 * j], ay = xy[2 * j + 1], ex = xy[2 * i] - ax, ey = xy[2 * i + 1] - ay;
        const double l2 = ex * ex + ey * ey;
        const double t = l2 > 1e-12 ? fmin(1.0, fmax(0.0, ((x - ax) * ex + (y - ay) * ey) / l2)) : 0.0;
        best = fmin(best, hypot(x - ax - t * ex, y - ay - t * ey));
    }
    return best;
}

/* The lips' inner edge: the lip rolls into the mouth, its wet inside in its own shadow, so the
 * opening begins at k_lip_edge x the lip's colour and reaches its own colours (teeth, cavity)
 * over the first soft px in from the outline: 7 % of the opening, 1.0 .. 2.2 px. The opening
 * stepped from the lip to the cavity in one pixel (the anti-aliasing's): a dark shape pasted
 * on (session 17's cold review). Real edges: the darkest pixel under the upper lip 0.68-0.84
 * of the lip's luma on the London smiles (scripts/measure_lip_edge.py). */
static const double k_lip_edge = 0.70;

/* Paints the mouth opening of dst into out: a dark cavity, the upper teeth down to the
 * neutral's mouth line and the lower teeth below it moved with the jaw (where the opening
 * uncovers them), their edges following the lips' arc and the dental arch, the gum above the
 * upper teeth, the tongue toward the lower lip, the lips' shadow along the opening's rim; the
 * opening is the inner-lip contour smoothed (Catmull-Rom, united with the straight polygon so
 * no lip pixel between them is left unpainted), edges anti-aliased by 4x4 supersampling. The
 * shading depends only on dst (same FAPs, same pixels). Nothing is painted unless the opening
 * exceeds the neutral's by a pixel, so the neutral target reproduces the neutral image.
 * Returns the number of pixels touched. */
int ef_rmesh_paint_mouth(const double *src, const double *dst, const EfImage *neutral, EfImage *out)
{
    double dx, dy;
    ef_rmesh_face_down(dst, &dx, &dy);
    const double rx = dy, ry = -dx; /* along the mouth, toward the subject's left (image right) */
    const double cx = 0.5 * (dst[2 * 60] + dst[2 * 64]), cy = 0.5 * (dst[2 * 60 + 1] + dst[2 * 64 + 1]);
    const double half_w = 0.5 * fmax(1.0, hypot(dst[2 * 64] - dst[2 * 60], dst[2 * 64 + 1] - dst[2 * 60 + 1]));
    const double open = (dst[2 * 66] - dst[2 * 62]) * dx + (dst[2 * 66 + 1] - dst[2 * 62 + 1]) * dy;
    const double open0 = (src[2 * 66] - src[2 * 62]) * dx + (src[2 * 66 + 1] - src[2 * 62 + 1]) * dy;
    if (!(open - fmax(0.0, open0) > 0.75)) return 0; /* not opened beyond the neutral by a pixel */
    double poly[2 * MOUTH_N], straight[2 * 8];
    ef_rmesh_mouth_outline(dst, poly);
    memcpy(straight, dst + 2 * EF_MOUTH_INNER_BEGIN, sizeof straight);
    /* over the lips' last row only where the jaw drops (fear, surprise): disgust's and a
     * smile's teeth between nearly closed jaws keep their lips' full red (0.8 px less of it
     * read as anger's thinned lips: the judge's disgust fell 17 -> 14 of 21 faces) */
    const double jaw = fmax(0.0, (dst[2 * 8] - src[2 * 8]) * dx + (dst[2 * 8 + 1] - src[2 * 8 + 1]) * dy);
    const double over = k_over_lip * smoothstep(1.0, 4.0, jaw);
    if (over > 0) grow(poly, MOUTH_N, over), grow(straight, 8, over);
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (int i = 0; i < MOUTH_N; i++) {
        x0 = fmin(x0, poly[2 * i]), x1 = fmax(x1, poly[2 * i]);
        y0 = fmin(y0, poly[2 * i + 1]), y1 = fmax(y1, poly[2 * i + 1]);
    }
    for (int i = 0; i < 8; i++) {
        x0 = fmin(x0, straight[2 * i]), x1 = fmax(x1, straight[2 * i]);
        y0 = fmin(y0, straight[2 * i + 1]), y1 = fmax(y1, straight[2 * i + 1]);
    }
    const int ix0 = (int)fmax(0, floor(x0)), ix1 = (int)fmin(out->width - 1, ceil(x1));
    const int iy0 = (int)fmax(0, floor(y0)), iy1 = (int)fmin(out->height - 1, ceil(y1));
    /* The teeth belong to the skull and the jaw, not to the lips: the upper incisors' edge lies
     * on the neutral's mouth line (the middle of its inner lips 62/66), the lower incisors' edge
     * on that line moved down with the chin (8). Lips retracted with the jaw nearly closed (a
     * smile) show both rows; an open jaw shows the cavity between them. Crown heights from the
     * neutral mouth width (teeth do not stretch with the lips). Seen from the front the rows
     * are arcs, not a band (mouth_colour). */
    MouthGeom g = {.dst = dst, .dx = dx, .dy = dy, .rx = rx, .ry = ry, .cx = cx, .cy = cy, .half_w = half_w};
    g.ulx = dst[2 * 62], g.uly = dst[2 * 62 + 1];
    g.half_w0 = 0.5 * fmax(1.0, hypot(src[2 * 64] - src[2 * 60], src[2 * 64 + 1] - src[2 * 60 + 1]));
    g.occ = (0.5 * (src[2 * 62] + src[2 * 66]) - g.ulx) * dx + (0.5 * (src[2 * 62 + 1] + src[2 * 66 + 1]) - g.uly) * dy;
    g.jaw = jaw;
    g.up_h = 0.40 * g.half_w0, g.lo_h = 0.32 * g.half_w0;
    g.mid0 = 0.5 * (polyline_depth(dst, k_upper, 5, cx, cy, rx, ry, dx, dy, g.ulx, g.uly, 0) +
                    polyline_depth(dst, k_lower, 5, cx, cy, rx, ry, dx, dy, g.ulx, g.uly, 0));
    g.mid_c = 0.5 * ((dst[2 * 60] - g.ulx) * dx + (dst[2 * 60 + 1] - g.uly) * dy + (dst[2 * 64] - g.ulx) * dx +
                     (dst[2 * 64 + 1] - g.uly) * dy);
    g.rim = fmin(2.5, fmax(0.8, 0.08 * open));
    g.enamel = fmin(2.0, fmax(0.7, 0.05 * g.half_w0));
    const double soft = fmin(2.2, fmax(1.0, 0.07 * open));
    lip_colour(dst, out, g.lip);
    for (int c = 0; c < 3; c++)
        g.gum[c] = k_upper_gum * g.lip[c], g.deep[c] = k_deep[c] * g.lip[c], g.tongue[c] = k_tongue[c] * g.lip[c];
    teeth_colour(src, neutral, g.teeth);
    {
        /* the teeth in the face's own warm light: k_teeth_warm of the way from the ivory's hue
         * to the lips', their luma kept (the plain ivory read as a white denture strip) */
        const double lt = luma(g.teeth), ll = fmax(1.0, luma(g.lip));
        for (int c = 0; c < 3; c++) g.teeth[c] = lt * ((1 - k_teeth_warm) * g.teeth[c] / fmax(1.0, lt) + k_teeth_warm * g.lip[c] / ll);
    }
    uint8_t *px = ef_image_u8(out);
    const int ch = out->channels;
    int touched = 0;
    for (int y = iy0; y <= iy1; y++)
        for (int x = ix0; x <= ix1; x++) {
            /* shaded per subsample: the teeth's edges, the gum line and the rim are as smooth
             * as the opening's outline */
            int hits = 0;
            double rgb[3] = {0, 0, 0};
            for (int sy = 0; sy < 4; sy++)
                for (int sx = 0; sx < 4; sx++) {
                    const double qx = x + (sx - 1.5) / 4, qy = y + (sy - 1.5) / 4;
                    if (!(ef_rmesh_in_poly(poly, MOUTH_N, qx, qy) || ef_rmesh_in_poly(straight, 8, qx, qy))) continue;
                    hits++;
                    double c3[3];
                    const int tooth = mouth_colour(&g, qx, qy, c3);
                    const double in = ef_rmesh_in_poly(poly, MOUTH_N, qx, qy) ? outline_dist(poly, MOUTH_N, qx, qy) : 0.0;
                    const double a = tooth ? 1.0 : smoothstep(0.0, soft, in);
                    for (int c = 0; c < 3; c++) rgb[c] += k_lip_edge * g.lip[c] + (c3[c] - k_lip_edge * g.lip[c]) * a;
                }
            if (!hits) continue;
            const double cov = hits / 16.0;
            for (int c = 0; c < 3; c++) rgb[c] /= hits;
            uint8_t *p = px + ((size_t)y * out->width + x) * ch;
            if (ch == 3) {
                for (int c = 0; c < 3; c++) p[c] = (uint8_t)lround(fmin(255.0, fmax(0.0, p[c] * (1 - cov) + rgb[c] * cov)));
            } else {
                const double l = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2];
                p[0] = (uint8_t)lround(fmin(255.0, fmax(0.0, p[0] * (1 - cov) + l * cov)));
            }
            touched++;
        }
    return touched;
}
