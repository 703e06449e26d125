/* emofap fapgen: FAPU, head-motion removal, FAP measurement, filtering (kernels). */
#include "fapgen/fapgen.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/linalg.h"
#include "core/stats.h"
#include "core/textio.h"

const int ef_fapgen_fap12_ids[12] = {3, 19, 21, 31, 33, 35, 37, 51, 52, 53, 59, 61};

static const int k_stable[] = {27, 28, 29, 30, 32, 33, 34, 36, 39, 42, 45};
#define N_STABLE ((int)(sizeof k_stable / sizeof k_stable[0]))

/* Every FAP the 68 iBUG points determine. value = sign * displacement(axis) / FAPU, with
 * axis 0 = face x (towards the subject's left = image right), 1 = face y (down). */
static const EfFapDef k_defs[] = {
    {3, "open_jaw", EF_FAPU_MNS, 1, {8, 8}, 1, +1, "down"},
    {4, "lower_t_midlip", EF_FAPU_MNS, 1, {62, 62}, 1, +1, "down"},
    {5, "raise_b_midlip", EF_FAPU_MNS, 1, {66, 66}, 1, -1, "up"},
    {6, "stretch_l_cornerlip", EF_FAPU_MW, 1, {64, 64}, 0, +1, "left"},
    {7, "stretch_r_cornerlip", EF_FAPU_MW, 1, {60, 60}, 0, -1, "right"},
    {8, "lower_t_lip_lm", EF_FAPU_MNS, 1, {63, 63}, 1, +1, "down"},
    {9, "lower_t_lip_rm", EF_FAPU_MNS, 1, {61, 61}, 1, +1, "down"},
    {10, "raise_b_lip_lm", EF_FAPU_MNS, 1, {65, 65}, 1, -1, "up"},
    {11, "raise_b_lip_rm", EF_FAPU_MNS, 1, {67, 67}, 1, -1, "up"},
    {12, "raise_l_cornerlip", EF_FAPU_MNS, 1, {64, 64}, 1, -1, "up"},
    {13, "raise_r_cornerlip", EF_FAPU_MNS, 1, {60, 60}, 1, -1, "up"},
    {15, "shift_jaw", EF_FAPU_MW, 1, {8, 8}, 0, -1, "right"},
    {19, "close_t_l_eyelid", EF_FAPU_IRISD, 2, {43, 44}, 1, +1, "down"},
    {20, "close_t_r_eyelid", EF_FAPU_IRISD, 2, {37, 38}, 1, +1, "down"},
    {21, "close_b_l_eyelid", EF_FAPU_IRISD, 2, {46, 47}, 1, -1, "up"},
    {22, "close_b_r_eyelid", EF_FAPU_IRISD, 2, {40, 41}, 1, -1, "up"},
    {31, "raise_l_i_eyebrow", EF_FAPU_ENS, 1, {22, 22}, 1, -1, "up"},
    {32, "raise_r_i_eyebrow", EF_FAPU_ENS, 1, {21, 21}, 1, -1, "up"},
    {33, "raise_l_m_eyebrow", EF_FAPU_ENS, 1, {24, 24}, 1, -1, "up"},
    {34, "raise_r_m_eyebrow", EF_FAPU_ENS, 1, {19, 19}, 1, -1, "up"},
    {35, "raise_l_o_eyebrow", EF_FAPU_ENS, 1, {26, 26}, 1, -1, "up"},
    {36, "raise_r_o_eyebrow", EF_FAPU_ENS, 1, {17, 17}, 1, -1, "up"},
    {37, "squeeze_l_eyebrow", EF_FAPU_ES, 1, {22, 22}, 0, -1, "right"},
    {38, "squeeze_r_eyebrow", EF_FAPU_ES, 1, {21, 21}, 0, +1, "left"},
    {51, "lower_t_midlip_o", EF_FAPU_MNS, 1, {51, 51}, 1, +1, "down"},
    {52, "raise_b_midlip_o", EF_FAPU_MNS, 1, {57, 57}, 1, -1, "up"},
    {53, "stretch_l_cornerlip_o", EF_FAPU_MW, 1, {54, 54}, 0, +1, "left"},
    {54, "stretch_r_cornerlip_o", EF_FAPU_MW, 1, {48, 48}, 0, -1, "right"},
    {55, "lower_t_lip_lm_o", EF_FAPU_MNS, 2, {52, 53}, 1, +1, "down"},
    {56, "lower_t_lip_rm_o", EF_FAPU_MNS, 2, {49, 50}, 1, +1, "down"},
    {57, "raise_b_lip_lm_o", EF_FAPU_MNS, 2, {55, 56}, 1, -1, "up"},
    {58, "raise_b_lip_rm_o", EF_FAPU_MNS, 2, {58, 59}, 1, -1, "up"},
    {59, "raise_l_cornerlip_o", EF_FAPU_MNS, 1, {54, 54}, 1, -1, "up"},
    {60, "raise_r_cornerlip_o", EF_FAPU_MNS, 1, {48, 48}, 1, -1, "up"},
    {61, "stretch_l_nose", EF_FAPU_ENS, 1, {35, 35}, 0, +1, "left"},
    {62, "stretch_r_nose", EF_FAPU_ENS, 1, {31, 31}, 0, -1, "right"},
};
#define N_DEFS ((int)(sizeof k_defs / sizeof k_defs[0]))

const char *ef_fapgen_fapu_name(int kind)
{
    static const char *names[EF_FAPU_COUNT] = {"ES", "IRISD", "ENS", "MNS", "MW"};
    return (kind >= 0 && kind < EF_FAPU_COUNT) ? names[kind] : "?";
}

int ef_fapgen_stable_points(const int **idx)
{
    if (idx) *idx = k_stable;
    return N_STABLE;
}

int ef_fapgen_fap_defs(const EfFapDef **defs)
{
    if (defs) *defs = k_defs;
    return N_DEFS;
}

const EfFapDef *ef_fapgen_fap_def(int id)
{
    for (int i = 0; i < N_DEFS; i++)
        if (k_defs[i].id == id) return &k_defs[i];
    return NULL;
}

static void mean_pts(const EfShape *s, int n, const int *idx, double *x, double *y)
{
    double sx = 0, sy = 0;
    for (int k = 0; k < n; k++) {
        sx += s->x[idx[k]];
        sy += s->y[idx[k]];
    }
    *x = sx / n;
    *y = sy / n;
}

int ef_fapgen_fapu(const EfShape *neutral, EfFapu *out)
{
    if (!neutral || !out) return ef_error_set(EF_ERR_INTERNAL, "ef_fapgen_fapu: NULL argument");
    if (!ef_shape_is_finite(neutral)) return ef_error_set(EF_ERR_RANGE, "neutral shape has non-finite points");
    double rx, ry, lx, ly;
    ef_shape_eye_centres(neutral, &rx, &ry, &lx, &ly);
    double ex = lx - rx, ey = ly - ry;
    double es = sqrt(ex * ex + ey * ey);
    if (!(es > 1e-6)) return ef_error_set(EF_ERR_RANGE, "neutral shape: the eye centres coincide (ES0 = %g)", es);
    EfFapu f;
    f.ux = ex / es;
    f.uy = ey / es;
    f.ox = 0.5 * (rx + lx);
    f.oy = 0.5 * (ry + ly);
    const double vx = -f.uy, vy = f.ux; /* face y axis, down the face */
#define PROJ_Y(px, py) (((px) - f.ox) * vx + ((py) - f.oy) * vy)
#define PROJ_X(px, py) (((px) - f.ox) * f.ux + ((py) - f.oy) * f.uy)
    /* IRISD0: lower eyelid minus upper eyelid, both eyes. */
    static const int lu[2] = {43, 44}, ll[2] = {46, 47}, ru[2] = {37, 38}, rl[2] = {40, 41};
    double ax, ay, bx, by;
    mean_pts(neutral, 2, lu, &ax, &ay);
    mean_pts(neutral, 2, ll, &bx, &by);
    double irisd = PROJ_Y(bx, by) - PROJ_Y(ax, ay);
    mean_pts(neutral, 2, ru, &ax, &ay);
    mean_pts(neutral, 2, rl, &bx, &by);
    irisd = 0.5 * (irisd + PROJ_Y(bx, by) - PROJ_Y(ax, ay));
    double ens = PROJ_Y(neutral->x[33], neutral->y[33]);
    double mns = PROJ_Y(neutral->x[62], neutral->y[62]) - ens;
    double mw = PROJ_X(neutral->x[54], neutral->y[54]) - PROJ_X(neutral->x[48], neutral->y[48]);
#undef PROJ_X
#undef PROJ_Y
    if (!(irisd > 0.01 * es))
        return ef_error_set(EF_ERR_RANGE, "neutral shape: eyes closed or eyelids crossed (IRISD0 = %.3g px, ES0 = %.3g px)", irisd, es);
    if (!(ens > 0.05 * es))
        return ef_error_set(EF_ERR_RANGE, "neutral shape: nose bottom not below the eyes (ENS0 = %.3g px)", ens);
    if (!(mns > 0.01 * es))
        return ef_error_set(EF_ERR_RANGE, "neutral shape: upper lip not below the nose (MNS0 = %.3g px)", mns);
    if (!(mw > 0.05 * es))
        return ef_error_set(EF_ERR_RANGE, "neutral shape: mouth corners degenerate (MW0 = %.3g px)", mw);
    f.unit[EF_FAPU_ES] = es / 1024.0;
    f.unit[EF_FAPU_IRISD] = irisd / 1024.0;
    f.unit[EF_FAPU_ENS] = ens / 1024.0;
    f.unit[EF_FAPU_MNS] = mns / 1024.0;
    f.unit[EF_FAPU_MW] = mw / 1024.0;
    *out = f;
    return 0;
}

/* Transform: x' = a*x + b*y + c, y' = d*x + e*y + f. */
typedef struct {
    double a, b, c, d, e, f;
} Xform;

/* Fits the transform mapping src points (n, skipping index skip, or -1) onto dst. */
static int fit_xform(const double *sx, const double *sy, const double *dx, const double *dy, int n, int skip,
                     EfFapgenAlign mode, Xform *t)
{
    if (mode == EF_FAPGEN_ALIGN_NONE) {
        *t = (Xform){1, 0, 0, 0, 1, 0};
        return 0;
    }
    int m = 0;
    double msx = 0, msy = 0, mdx = 0, mdy = 0;
    for (int i = 0; i < n; i++) {
        if (i == skip) continue;
        msx += sx[i];
        msy += sy[i];
        mdx += dx[i];
        mdy += dy[i];
        m++;
    }
    msx /= m;
    msy /= m;
    mdx /= m;
    mdy /= m;
    if (mode == EF_FAPGEN_ALIGN_SIMILARITY) {
        double num_c = 0, num_s = 0, den = 0;
        for (int i = 0; i < n; i++) {
            if (i == skip) continue;
            double px = sx[i] - msx, py = sy[i] - msy, qx = dx[i] - mdx, qy = dy[i] - mdy;
            num_c += px * qx + py * qy;
            num_s += px * qy - py * qx;
            den += px * px + py * py;
        }
        if (!(den > 1e-12)) return ef_error_set(EF_ERR_NUMERIC, "head-motion fit: stable points coincide");
        double c = num_c / den, s = num_s / den;
        t->a = c;
        t->b = -s;
        t->d = s;
        t->e = c;
    } else {
        /* Affine on centred points: 2x2 normal equations. */
        double sxx = 0, sxy = 0, syy = 0, bxx = 0, bxy = 0, byx = 0, byy = 0;
        for (int i = 0; i < n; i++) {
            if (i == skip) continue;
            double px = sx[i] - msx, py = sy[i] - msy, qx = dx[i] - mdx, qy = dy[i] - mdy;
            sxx += px * px;
            sxy += px * py;
            syy += py * py;
            bxx += px * qx;
            bxy += py * qx;
            byx += px * qy;
            byy += py * qy;
        }
        double det = sxx * syy - sxy * sxy;
        if (!(fabs(det) > 1e-12 * (sxx * syy + 1e-300)) || !(det > 0))
            return ef_error_set(EF_ERR_NUMERIC, "head-motion fit: stable points are collinear");
        /* [a b] = [bxx bxy] * inv([[sxx sxy],[sxy syy]]) */
        t->a = (bxx * syy - bxy * sxy) / det;
        t->b = (bxy * sxx - bxx * sxy) / det;
        t->d = (byx * syy - byy * sxy) / det;
        t->e = (byy * sxx - byx * sxy) / det;
    }
    t->c = mdx - (t->a * msx + t->b * msy);
    t->f = mdy - (t->d * msx + t->e * msy);
    return 0;
}

static void gather_stable(const EfShape *s, double *x, double *y)
{
    for (int k = 0; k < N_STABLE; k++) {
        x[k] = s->x[k_stable[k]];
        y[k] = s->y[k_stable[k]];
    }
}

/* The fit ef_fapgen_align and ef_fapgen_align_residual start with: under POSE3D the frame is
 * frontalised into *front (neutral already is, see the header) and *frame, *mode become it
 * and SIMILARITY; then the stable points of the frame (sx, sy) and of neutral (dx, dy), and
 * the transform *t that takes the first onto the second. */
static int fit_stable(const EfShape **frame, EfShape *front, const EfShape *neutral, EfFapgenAlign *mode, double *sx,
                      double *sy, double *dx, double *dy, Xform *t)
{
    if (*mode == EF_FAPGEN_ALIGN_POSE3D) {
        int rc = ef_fapgen_frontalise(*frame, front, NULL);
        if (rc) return rc;
        *frame = front;
        *mode = EF_FAPGEN_ALIGN_SIMILARITY;
    }
    gather_stable(*frame, sx, sy);
    gather_stable(neutral, dx, dy);
    return fit_xform(sx, sy, dx, dy, N_STABLE, -1, *mode, t);
}

/* the head-motion models' names, in the order a message lists them */
static const EfName k_aligns[] = {{"pose3d", EF_FAPGEN_ALIGN_POSE3D}, {"similarity", EF_FAPGEN_ALIGN_SIMILARITY},
                                   {"affine", EF_FAPGEN_ALIGN_AFFINE}, {"none", EF_FAPGEN_ALIGN_NONE}};
#define N_ALIGNS ((int)(sizeof k_aligns / sizeof k_aligns[0]))

int ef_fapgen_align_parse(const char *name, EfFapgenAlign *out)
{
    int v = 0, rc = ef_name_parse(name, k_aligns, N_ALIGNS, "head-motion model", &v);
    if (rc == 0) *out = (EfFapgenAlign)v;
    return rc;
}

const char *ef_fapgen_align_name(EfFapgenAlign a) { return ef_name_of(k_aligns, N_ALIGNS, (int)a); }

int ef_fapgen_align(const EfShape *frame, const EfShape *neutral, EfFapgenAlign mode, EfShape *out)
{
    if (!frame || !neutral || !out) return ef_error_set(EF_ERR_INTERNAL, "ef_fapgen_align: NULL argument");
    if (mode != EF_FAPGEN_ALIGN_SIMILARITY && mode != EF_FAPGEN_ALIGN_AFFINE && mode != EF_FAPGEN_ALIGN_NONE &&
        mode != EF_FAPGEN_ALIGN_POSE3D)
        return ef_error_set(EF_ERR_RANGE, "ef_fapgen_align: unknown mode %d", (int)mode);
    if (!ef_shape_is_finite(frame)) return ef_error_set(EF_ERR_RANGE, "frame shape has non-finite points");
    EfShape front;
    double sx[N_STABLE], sy[N_STABLE], dx[N_STABLE], dy[N_STABLE];
    Xform t;
    int rc = fit_stable(&frame, &front, neutral, &mode, sx, sy, dx, dy, &t);
    if (rc) return rc;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double x = frame->x[i], y = frame->y[i];
        out->x[i] = t.a * x + t.b * y + t.c;
        out->y[i] = t.d * x + t.e * y + t.f;
    }
    return 0;
}

int ef_fapgen_align_residual(const EfShape *frame, const EfShape *neutral, EfFapgenAlign mode, double *rms,
                             double *loo_rms)
{
    EfShape front;
    double sx[N_STABLE], sy[N_STABLE], dx[N_STABLE], dy[N_STABLE];
    Xform t;
    int rc = fit_stable(&frame, &front, neutral, &mode, sx, sy, dx, dy, &t);
    if (rc) return rc;
    double ss = 0;
    for (int k = 0; k < N_STABLE; k++) {
        double ex = t.a * sx[k] + t.b * sy[k] + t.c - dx[k];
        double ey = t.d * sx[k] + t.e * sy[k] + t.f - dy[k];
        ss += ex * ex + ey * ey;
    }
    if (rms) *rms = sqrt(ss / N_STABLE);
    if (loo_rms) {
        double sl = 0;
        for (int k = 0; k < N_STABLE; k++) {
            Xform u = {0}; /* fit_xform fills it on success; -O3 cannot see that (maybe-uninitialized) */
            rc = fit_xform(sx, sy, dx, dy, N_STABLE, k, mode, &u);
            if (rc) return rc;
            double ex = u.a * sx[k] + u.b * sy[k] + u.c - dx[k];
            double ey = u.d * sx[k] + u.e * sy[k] + u.f - dy[k];
            sl += ex * ex + ey * ey;
        }
        *loo_rms = sqrt(sl / N_STABLE);
    }
    return 0;
}

void ef_fapgen_measure(const EfShape *neutral, const EfFapu *fapu, const EfShape *aligned,
                       double values[EF_FAP_COUNT], unsigned char mask[EF_FAP_COUNT])
{
    for (int i = 0; i < EF_FAP_COUNT; i++) {
        values[i] = 0.0;
        if (mask) mask[i] = 0;
    }
    const double vx = -fapu->uy, vy = fapu->ux;
    for (int k = 0; k < N_DEFS; k++) {
        const EfFapDef *d = &k_defs[k];
        double ax, ay, nx, ny;
        mean_pts(aligned, d->npts, d->pts, &ax, &ay);
        mean_pts(neutral, d->npts, d->pts, &nx, &ny);
        double ddx = ax - nx, ddy = ay - ny;
        double comp = d->axis == 0 ? ddx * fapu->ux + ddy * fapu->uy : ddx * vx + ddy * vy;
        values[d->id - 1] = d->sign * comp / fapu->unit[d->fapu];
        if (mask) mask[d->id - 1] = 1;
    }
}

int ef_fapgen_frame(const EfShape *neutral, const EfFapu *fapu, const EfShape *frame, EfFapgenAlign mode,
                    double values[EF_FAP_COUNT], unsigned char *mask)
{
    EfShape al;
    int rc = ef_fapgen_align(frame, neutral, mode, &al);
    if (rc) return rc;
    ef_fapgen_measure(neutral, fapu, &al, values, mask);
    return 0;
}

void ef_fapgen_select12(const double values[EF_FAP_COUNT], double fap12[12])
{
    for (int k = 0; k < 12; k++) fap12[k] = values[ef_fapgen_fap12_ids[k] - 1];
}

int ef_fapgen_canonical_unit(int i, int axis)
{
    if (i >= EF_RBROW_BEGIN && i < EF_LBROW_END) return axis == 0 ? EF_FAPU_ES : EF_FAPU_ENS;
    if (i >= EF_NOSE_BRIDGE_BEGIN && i < EF_NOSE_BASE_END) return EF_FAPU_ENS;
    if (i >= EF_REYE_BEGIN && i < EF_LEYE_END) return axis == 0 ? EF_FAPU_ES : EF_FAPU_IRISD;
    /* jaw and mouth */
    return axis == 0 ? EF_FAPU_MW : EF_FAPU_MNS;
}

void ef_fapgen_to_canonical(const EfShape *neutral, const EfFapu *fapu, const EfShape *aligned,
                            double d[2 * EF_SHAPE_N])
{
    const double vx = -fapu->uy, vy = fapu->ux;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double ddx = aligned->x[i] - neutral->x[i], ddy = aligned->y[i] - neutral->y[i];
        d[2 * i] = (ddx * fapu->ux + ddy * fapu->uy) / fapu->unit[ef_fapgen_canonical_unit(i, 0)];
        d[2 * i + 1] = (ddx * vx + ddy * vy) / fapu->unit[ef_fapgen_canonical_unit(i, 1)];
    }
}

void ef_fapgen_from_canonical(const EfShape *neutral, const EfFapu *fapu, const double d[2 * EF_SHAPE_N],
                              EfShape *out)
{
    const double vx = -fapu->uy, vy = fapu->ux;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double cx = d[2 * i] * fapu->unit[ef_fapgen_canonical_unit(i, 0)];
        double cy = d[2 * i + 1] * fapu->unit[ef_fapgen_canonical_unit(i, 1)];
        out->x[i] = neutral->x[i] + cx * fapu->ux + cy * vx;
        out->y[i] = neutral->y[i] + cx * fapu->uy + cy * vy;
    }
}

/* ---- temporal filters ---- */

static const EfName k_filters[] = {{"none", EF_FAPGEN_FILTER_NONE},         {"median3", EF_FAPGEN_FILTER_MEDIAN3},
                                    {"median5", EF_FAPGEN_FILTER_MEDIAN5},   {"mean3", EF_FAPGEN_FILTER_MEAN3},
                                    {"median3+mean3", EF_FAPGEN_FILTER_MEDIAN3_MEAN3}};
#define N_FILTERS ((int)(sizeof k_filters / sizeof k_filters[0]))

int ef_fapgen_filter_parse(const char *name, EfFapgenFilter *out)
{
    int v = 0, rc = ef_name_parse(name, k_filters, N_FILTERS, "filter", &v);
    if (rc == 0) *out = (EfFapgenFilter)v;
    return rc;
}

const char *ef_fapgen_filter_name(EfFapgenFilter f) { return ef_name_of(k_filters, N_FILTERS, (int)f); }

/* One pass of a centred window of half-width h (median or mean); windows shrink
 * symmetrically at the ends. src and dst are distinct column buffers of n values. */
static void filter_pass(int median, int h, int n, const double *src, double *dst)
{
    double win[16];
    for (int t = 0; t < n; t++) {
        int r = h;
        if (t < r) r = t;
        if (n - 1 - t < r) r = n - 1 - t;
        int m = 0;
        for (int k = t - r; k <= t + r; k++) win[m++] = src[k];
        if (median) {
            qsort(win, (size_t)m, sizeof win[0], ef_stats_cmp_double);
            dst[t] = win[m / 2]; /* m is odd */
        } else {
            double s = 0;
            for (int k = 0; k < m; k++) s += win[k];
            dst[t] = s / m;
        }
    }
}

int ef_fapgen_filter(EfFapgenFilter f, int n_frames, int ncols, double *values)
{
    if (n_frames < 0 || ncols < 0 || (n_frames > 0 && !values))
        return ef_error_set(EF_ERR_RANGE, "ef_fapgen_filter: bad sizes %d x %d", n_frames, ncols);
    if ((int)f < 0 || (int)f >= N_FILTERS) return ef_error_set(EF_ERR_RANGE, "ef_fapgen_filter: unknown filter %d", (int)f);
    if (f == EF_FAPGEN_FILTER_NONE || n_frames < 3 || ncols == 0) return 0;
    double *a = ef_malloc_array((size_t)n_frames * 2, sizeof(double));
    if (!a) return EF_ERR_NOMEM;
    double *b = a + n_frames;
    for (int c = 0; c < ncols; c++) {
        for (int t = 0; t < n_frames; t++) a[t] = values[(size_t)t * ncols + c];
        switch (f) {
        case EF_FAPGEN_FILTER_MEDIAN3: filter_pass(1, 1, n_frames, a, b); break;
        case EF_FAPGEN_FILTER_MEDIAN5: filter_pass(1, 2, n_frames, a, b); break;
        case EF_FAPGEN_FILTER_MEAN3: filter_pass(0, 1, n_frames, a, b); break;
        case EF_FAPGEN_FILTER_MEDIAN3_MEAN3:
            filter_pass(1, 1, n_frames, a, b);
            memcpy(a, b, (size_t)n_frames * sizeof(double));
            filter_pass(0, 1, n_frames, a, b);
            break;
        default: memcpy(b, a, (size_t)n_frames * sizeof(double)); break;
        }
        for (int t = 0; t < n_frames; t++) values[(size_t)t * ncols + c] = b[t];
    }
    free(a);
    return 0;
}
