/* emofap tracker: pyramid and gradient profiles (see profile_internal.h). */
#include "tracker/profile_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"

/* No a * b + c of this file may become one FMA: the vector window costs (ef_profile_costs) must
 * be the scalar kernels' bits, and a compiler that contracts (Clang on a target with FMA:
 * aarch64, -march=native) would fuse the vector code's products where the scalar code's, split
 * across functions, stay apart (the session-17 cold review measured 4383 of 4620 cases differing
 * under clang -march=haswell). GCC does not know this pragma (it warns); for it, and for any
 * build, tracker/CMakeLists.txt passes -ffp-contract=off for this file. */
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif

void ef_pyr_init(EfPyr *p, const uint8_t *gray, int w, int h)
{
    memset(p, 0, sizeof *p);
    p->px[0] = gray;
    p->w[0] = w;
    p->h[0] = h;
    p->n = 1;
    p->memo_step = -1; /* no step yet (a step is > 0) */
}

int ef_pyr_get(EfPyr *p, int l)
{
    if (l >= EF_PYR_MAX) l = EF_PYR_MAX - 1;
    while (p->n <= l) {
        int k = p->n - 1;
        if (p->w[k] < 16 || p->h[k] < 16) break;
        int w2 = (p->w[k] + 1) / 2, h2 = (p->h[k] + 1) / 2;
        uint8_t *buf = ef_malloc_array((size_t)w2 * h2, 1);
        if (!buf) return EF_ERR_NOMEM;
        int rc = ef_cv_pyr_down(p->px[k], p->w[k], p->h[k], buf);
        if (rc < 0) {
            free(buf);
            return rc;
        }
        p->own[p->n] = buf;
        p->px[p->n] = buf;
        p->w[p->n] = w2;
        p->h[p->n] = h2;
        p->n++;
    }
    return p->n - 1 < l ? p->n - 1 : l;
}

void ef_pyr_free(EfPyr *p)
{
    for (int i = 0; i < EF_PYR_MAX; i++) free(p->own[i]);
    memset(p, 0, sizeof *p);
}

/* Contour neighbours (prev, next) of each iBUG point; -1 = none. */
static void neighbours(int i, int *pv, int *nx)
{
    static const int groups[][3] = {
        /* begin, end, closed */
        {0, 17, 0}, {17, 22, 0}, {22, 27, 0}, {27, 31, 0}, {31, 36, 0},
        {36, 42, 1}, {42, 48, 1}, {48, 60, 1}, {60, 68, 1},
    };
    for (size_t g = 0; g < sizeof groups / sizeof groups[0]; g++) {
        int b = groups[g][0], e = groups[g][1];
        if (i < b || i >= e) continue;
        if (groups[g][2]) {
            *pv = i == b ? e - 1 : i - 1;
            *nx = i == e - 1 ? b : i + 1;
        } else {
            *pv = i == b ? -1 : i - 1;
            *nx = i == e - 1 ? -1 : i + 1;
        }
        return;
    }
    *pv = *nx = -1;
}

void ef_profile_normals(const double *xy, double *nx, double *ny)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        int a, b;
        neighbours(i, &a, &b);
        if (a < 0) a = i;
        if (b < 0) b = i;
        double tx = xy[2 * b] - xy[2 * a], ty = xy[2 * b + 1] - xy[2 * a + 1];
        double l = hypot(tx, ty);
        if (!(l > 1e-9)) {
            nx[i] = 1;
            ny[i] = 0;
        } else {
            nx[i] = -ty / l;
            ny[i] = tx / l;
        }
    }
}

double ef_profile_scale(const double *xy)
{
    double cx, cy, ss = 0;
    ef_points_centroid(xy, EF_SHAPE_N, &cx, &cy);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double dx = xy[2 * i] - cx, dy = xy[2 * i + 1] - cy;
        ss += dx * dx + dy * dy;
    }
    return sqrt(ss / EF_SHAPE_N) / EF_ASM_REF_RMS;
}

/* Bilinear sample at (x, y) with 0 <= x <= w - 1.001 and 0 <= y <= h - 1.001. */
static inline double sample_inside(const uint8_t *px, int w, double x, double y)
{
    int x0 = (int)x, y0 = (int)y;
    double fx = x - x0, fy = y - y0;
    const uint8_t *r0 = px + (size_t)y0 * w + x0, *r1 = r0 + w;
    double a = r0[0] + fx * (r0[1] - r0[0]);
    double b = r1[0] + fx * (r1[1] - r1[0]);
    return a + fy * (b - a);
}

/* (x, y) where sample needs no clamp. */
static inline int inside(int w, int h, double x, double y) { return x >= 0 && y >= 0 && x <= w - 1.001 && y <= h - 1.001; }

/* Bilinear sample clamped to the image (NaN -> 0). Needs w >= 2 and h >= 2 (the tracker's
 * entry points refuse smaller images; pyramid levels are at least 8 x 8). */
static inline double sample(const uint8_t *px, int w, int h, double x, double y)
{
    if (!(x >= 0)) x = 0;
    if (!(y >= 0)) y = 0;
    if (x > w - 1.001) x = w - 1.001;
    if (y > h - 1.001) y = h - 1.001;
    return sample_inside(px, w, x, y);
}

int ef_profile_strip(EfPyr *pyr, double x, double y, double nx, double ny, double scale, int level, int half,
                     int search, double *g)
{
    double step = scale * (double)(1 << level);
    int want = pyr->memo_want;
    if (step != pyr->memo_step) {
        want = step > 1 ? (step < 1e6 ? (int)floor(log2(step) + 0.5) : EF_PYR_MAX - 1) : 0;
        pyr->memo_step = step;
        pyr->memo_want = want;
    }
    int p = ef_pyr_get(pyr, want);
    if (p < 0) return p;
    double f = 1.0 / (double)(1 << p);
    double st = step * f, px = x * f, py = y * f;
    int r = half + search + 1, ns = 2 * r + 1;
    double s[2 * (EF_ASM_MAX_PLEN + 16) + 3];
    const uint8_t *im = pyr->px[p];
    int w = pyr->w[p], h = pyr->h[p];
    double o0 = -r * st, o1 = r * st;
    /* the samples lie on a segment (each coordinate is monotone in j, rounding included): with
     * both ends inside the image, none needs sample's clamps */
    if (inside(w, h, px + o0 * nx, py + o0 * ny) && inside(w, h, px + o1 * nx, py + o1 * ny)) {
        for (int j = 0; j < ns; j++) {
            double o = (j - r) * st;
            s[j] = sample_inside(im, w, px + o * nx, py + o * ny);
        }
    } else {
        for (int j = 0; j < ns; j++) {
            double o = (j - r) * st;
            s[j] = sample(im, w, h, px + o * nx, py + o * ny);
        }
    }
    for (int j = 1; j < ns - 1; j++) g[j - 1] = 0.5 * (s[j + 1] - s[j - 1]);
    return 0;
}

void ef_profile_normalise(const double *g, int plen, double eps, double *out)
{
    double sa = 0;
    for (int j = 0; j < plen; j++) sa += fabs(g[j]);
    double k = 1.0 / (sa / plen + eps);
    for (int j = 0; j < plen; j++) out[j] = g[j] * k;
}

double ef_profile_mahal(const double *v, const double *mean, const double *icov, int plen)
{
    double d[EF_ASM_MAX_PLEN], s = 0;
    for (int j = 0; j < plen; j++) d[j] = v[j] - mean[j];
    for (int i = 0; i < plen; i++) {
        const double *row = icov + i * plen;
        double a = 0;
        for (int j = 0; j < plen; j++) a += row[j] * d[j];
        s += a * d[i];
    }
    return s;
}

/* The windows are costed two at a time, one lane each (with GCC and Clang in a two-double
 * vector, SSE2's register on x86-64; other compilers call the scalar kernels): the lanes are
 * independent, so each is still the scalar sequence of ef_profile_normalise and
 * ef_profile_mahal, operation for operation (+, -, *, / and the sign bit's clearing are the
 * same IEEE operations in a vector register, and nothing is contracted into an FMA: the pragma
 * at the top and -ffp-contract=off), and a pair's whole computation stays in registers. */
#if defined(__GNUC__)
typedef double EfPair __attribute__((vector_size(2 * sizeof(double))));
typedef long long EfPairBits __attribute__((vector_size(2 * sizeof(double))));

static inline EfPair load_pair(const double *p)
{
    EfPair x;
    memcpy(&x, p, sizeof x);
    return x;
}

/* The costs of the windows w[0 .. plen) and w[1 .. plen + 1) into out[0], out[1]. */
static inline void costs_pair(const double *w, int plen, double eps, const double *mean, const double *icov, double *out)
{
    const EfPairBits magnitude = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL};
    EfPair sa = {0, 0}, d[EF_ASM_MAX_PLEN], s = {0, 0};
    for (int j = 0; j < plen; j++) sa += (EfPair)((EfPairBits)load_pair(w + j) & magnitude); /* fabs */
    const EfPair k = 1.0 / (sa / plen + eps);
    for (int j = 0; j < plen; j++) d[j] = load_pair(w + j) * k - mean[j];
    for (int i = 0; i < plen; i++) {
        const double *row = icov + i * plen;
        EfPair a = {0, 0};
        for (int j = 0; j < plen; j++) a += row[j] * d[j];
        s += a * d[i];
    }
    memcpy(out, &s, sizeof s);
}

#if defined(__x86_64__) && (defined(__clang__) || __GNUC__ >= 6)
/* The same with four windows in one AVX register (x86-64 processors that have AVX2, chosen at run
 * time: the default build targets SSE2). The target adds no FMA, so the operations are those of
 * costs_pair lane for lane. */
#define EF_PROFILE_QUADS 1
typedef double EfQuad __attribute__((vector_size(4 * sizeof(double))));
typedef long long EfQuadBits __attribute__((vector_size(4 * sizeof(double))));

__attribute__((target("avx2"))) static void costs_quads(const double *w, int n, int plen, double eps,
                                                        const double *mean, const double *icov, double *cost)
{
    const EfQuadBits magnitude = {0x7fffffffffffffffLL, 0x7fffffffffffffffLL, 0x7fffffffffffffffLL,
                                  0x7fffffffffffffffLL};
    for (int c = 0; c < n; c += 4, w += 4) {
        EfQuad sa = {0, 0, 0, 0}, d[EF_ASM_MAX_PLEN], s = {0, 0, 0, 0}, x;
        for (int j = 0; j < plen; j++) {
            memcpy(&x, w + j, sizeof x);
            sa += (EfQuad)((EfQuadBits)x & magnitude); /* fabs */
        }
        const EfQuad k = 1.0 / (sa / plen + eps);
        for (int j = 0; j < plen; j++) {
            memcpy(&x, w + j, sizeof x);
            d[j] = x * k - mean[j];
        }
        for (int i = 0; i < plen; i++) {
            const double *row = icov + i * plen;
            EfQuad a = {0, 0, 0, 0};
            for (int j = 0; j < plen; j++) a += row[j] * d[j];
            s += a * d[i];
        }
        double out[4];
        memcpy(out, &s, sizeof s);
        for (int q = 0; q < 4 && c + q < n; q++) cost[c + q] = out[q];
    }
}
#endif
#else
static void costs_pair(const double *w, int plen, double eps, const double *mean, const double *icov, double *out)
{
    double v[EF_ASM_MAX_PLEN];
    for (int c = 0; c < 2; c++) {
        ef_profile_normalise(w + c, plen, eps, v);
        out[c] = ef_profile_mahal(v, mean, icov, plen);
    }
}
#endif

void ef_profile_costs(const double *g, int n, int plen, double eps, const double *mean, const double *icov,
                      double *cost)
{
    ef_profile_costs_width(4, g, n, plen, eps, mean, icov, cost);
}

int ef_profile_costs_width(int width, const double *g, int n, int plen, double eps, const double *mean,
                           const double *icov, double *cost)
{
    /* the strip with zeros after it: the last pair (quad) may run up to one (three) windows past it */
    double gp[2 * (EF_ASM_MAX_PLEN + 16) + 4] = {0}, out[2];
    memcpy(gp, g, sizeof(double) * (size_t)(n + plen - 1));
#ifdef EF_PROFILE_QUADS
    if (width == 4 && __builtin_cpu_supports("avx2")) {
        costs_quads(gp, n, plen, eps, mean, icov, cost);
        return 4;
    }
#else
    (void)width;
#endif
    for (int c = 0; c < n; c += 2) {
        costs_pair(gp + c, plen, eps, mean, icov, out);
        cost[c] = out[0];
        if (c + 1 < n) cost[c + 1] = out[1];
    }
    return 2;
}
