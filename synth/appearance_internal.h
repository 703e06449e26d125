/* Internal to synth/ (appearance.c and appearance_eyes.c): the appearance layer's fields, its
 * state and the field primitives both files draw with. The public side is
 * synth/render_internal.h's ef_rappearance_*; docs/rendering.md "The appearance layer". */
#ifndef EF_SYNTH_APPEARANCE_INTERNAL_H
#define EF_SYNTH_APPEARANCE_INTERNAL_H

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "synth/render_internal.h"

/* internal fields: the public units split by side where the activation is per side */
enum {
    F_FOREHEAD_R, F_FOREHEAD_L, F_GLABELLA, F_NOSE, F_SMILE_R, F_SMILE_L, F_CHIN, F_DEPR_R, F_DEPR_L,
    F_LIDS_R, F_LIDS_L, F_SHADE_R, F_SHADE_L, F_FHMID_R, F_FHMID_L, F_NASOLAB_R, F_NASOLAB_L, F_PRESS, F_SQUINT_R,
    F_SQUINT_L, N_FIELDS
};

typedef struct {
    int x0, y0, w, h; /* box in the neutral image */
    int ch;           /* 1 (luma gain, applied to every channel) or 3 */
    float *g;         /* w*h*ch log gains at activation 1 */
} Field;

struct EfRAppearance {
    EfShape neutral;
    EfFapu fapu;
    EfRFrame f;
    Field fields[N_FIELDS];
    int W, H, channels;
    int bx0, by0, bx1, by1; /* union of the boxes */
    float *acc;             /* union box x 3 log gains, scratch */
    double rise[2];         /* the lip corners' rise the squint follows (ef_rappearance_set_rise) */
};

/* ---------------------------------------------------------------- face frame helpers */

/* face-frame coordinates (s along the eye line toward the subject's left, t down, in eye
 * distances from the eye-centre midpoint) <-> pixels */
static inline void to_px(const EfRFrame *f, double s, double t, double *x, double *y)
{
    *x = f->ox + f->iod * (s * f->ux + t * f->vx);
    *y = f->oy + f->iod * (s * f->uy + t * f->vy);
}

static inline void to_st(const EfRFrame *f, double x, double y, double *s, double *t)
{
    const double dx = x - f->ox, dy = y - f->oy;
    *s = (dx * f->ux + dy * f->uy) / f->iod;
    *t = (dx * f->vx + dy * f->vy) / f->iod;
}

static inline void pt_st(const EfRAppearance *a, int i, double *s, double *t) { to_st(&a->f, a->neutral.x[i], a->neutral.y[i], s, t); }

/* A deterministic value noise in [-1, 1] (smooth in x; the same face always gets the same
 * wrinkles) */
static inline double hash1(int i, int seed)
{
    uint32_t h = (uint32_t)i * 2654435761u ^ (uint32_t)seed * 2246822519u;
    h ^= h >> 15, h *= 2246822519u, h ^= h >> 13, h *= 3266489917u, h ^= h >> 16;
    return (h & 0xffffff) / (double)0x800000 - 1.0;
}

static inline double vnoise(double x, int seed)
{
    const double fl = floor(x);
    const int i = (int)fl;
    const double u = x - fl, w = u * u * (3 - 2 * u);
    return hash1(i, seed) * (1 - w) + hash1(i + 1, seed) * w;
}

/* ---------------------------------------------------------------- fields */

static inline int field_alloc(Field *fd, const EfRAppearance *a, double sx0, double sy0, double sx1, double sy1, int ch)
{
    int x0 = (int)floor(fmax(0, sx0)), y0 = (int)floor(fmax(0, sy0));
    int x1 = (int)ceil(fmin(a->W - 1, sx1)), y1 = (int)ceil(fmin(a->H - 1, sy1));
    if (x1 < x0 || y1 < y0) x1 = x0 - 1, y1 = y0 - 1; /* empty: off the image */
    fd->x0 = x0, fd->y0 = y0, fd->w = x1 - x0 + 1, fd->h = y1 - y0 + 1, fd->ch = ch;
    if (fd->w <= 0 || fd->h <= 0) {
        fd->w = fd->h = 0;
        fd->g = NULL;
        return 0;
    }
    fd->g = ef_calloc((size_t)fd->w * fd->h * ch, sizeof(float));
    return fd->g ? 0 : EF_ERR_NOMEM;
}

/* The pixel box of face-frame points st (n pairs), grown by margin eye distances. */
static inline void st_box(const EfRFrame *f, const double *st, int n, double margin, double *x0, double *y0, double *x1, double *y1)
{
    *x0 = *y0 = 1e300, *x1 = *y1 = -1e300;
    for (int i = 0; i < n; i++)
        for (int c = 0; c < 4; c++) {
            double x, y;
            to_px(f, st[2 * i] + (c & 1 ? margin : -margin), st[2 * i + 1] + (c & 2 ? margin : -margin), &x, &y);
            *x0 = fmin(*x0, x), *y0 = fmin(*y0, y), *x1 = fmax(*x1, x), *y1 = fmax(*y1, y);
        }
}

/* A crease along the face-frame polyline st (n points, weights w per point): at signed
 * distance d (eye distances, + toward the polyline's left normal, which is down the face for a
 * polyline drawn toward the subject's left) the log gain gains
 *   amp * w * (-exp(-d^2 / 2 sg^2) + hi * exp(-(d - 2.5 sg)^2 / 2 (2 sg)^2))
 * a dark fold with a softer light roll beside it; sg in eye distances, at least 0.6 px. */
static inline void add_crease(Field *fd, const EfRFrame *f, const double *st, const double *w, int n, double sg, double amp, double hi)
{
    if (!fd->g) return;
    sg = fmax(sg, 0.6 / f->iod);
    const double reach = 6 * sg;
    for (int yy = 0; yy < fd->h; yy++)
        for (int xx = 0; xx < fd->w; xx++) {
            double s, t;
            to_st(f, fd->x0 + xx, fd->y0 + yy, &s, &t);
            double best = 1e300, bd = 0, bw = 0;
            for (int k = 0; k + 1 < n; k++) {
                const double ax = st[2 * k], ay = st[2 * k + 1], bx = st[2 * k + 2], by = st[2 * k + 3];
                const double ex = bx - ax, ey = by - ay, l2 = ex * ex + ey * ey;
                if (!(l2 > 0)) continue;
                double u = ((s - ax) * ex + (t - ay) * ey) / l2;
                const double uc = fmin(1.0, fmax(0.0, u));
                const double qx = ax + uc * ex, qy = ay + uc * ey;
                const double dist = hypot(s - qx, t - qy);
                if (dist < best) {
                    best = dist;
                    /* signed: + on the side (-ey, ex) */
                    const double len = sqrt(l2);
                    bd = ((s - ax) * -ey + (t - ay) * ex) / len;
                    /* taper beyond the ends, weight along the segment */
                    const double over = u < 0 ? -u * sqrt(l2) : u > 1 ? (u - 1) * sqrt(l2) : 0;
                    bw = (w[k] * (1 - uc) + w[k + 1] * uc) * exp(-over * over / (2 * sg * sg * 4));
                }
            }
            if (best > reach) continue;
            const double d = bd;
            const double prof = -exp(-d * d / (2 * sg * sg)) + hi * exp(-(d - 2.5 * sg) * (d - 2.5 * sg) / (8 * sg * sg));
            fd->g[(size_t)yy * fd->w * fd->ch + xx * fd->ch] += (float)(amp * bw * prof);
        }
}

/* A soft blob of log gain amp at face-frame (s, t), radii rs, rt (eye distances). */
static inline void add_blob(Field *fd, const EfRFrame *f, double s0, double t0, double rs, double rt, double amp)
{
    if (!fd->g) return;
    for (int yy = 0; yy < fd->h; yy++)
        for (int xx = 0; xx < fd->w; xx++) {
            double s, t;
            to_st(f, fd->x0 + xx, fd->y0 + yy, &s, &t);
            const double q = (s - s0) * (s - s0) / (rs * rs) + (t - t0) * (t - t0) / (rt * rt);
            if (q > 9) continue;
            fd->g[(size_t)yy * fd->w * fd->ch + xx * fd->ch] += (float)(amp * exp(-0.5 * q));
        }
}

/* The squint's activation 1: the London pairs' median lip-corner rise (eye distances). */
#define EF_RAPP_SQUINT_C_REF 0.0785

/* The eye cues (appearance_eyes.c), each building one field for one side (-1 right, 1 left):
 * the crease below a tightened lower lid (AU 7), the shade of a lowered brow over the upper lid
 * (AU 4), the smile's squint (AU 6). Return 0 or EF_ERR_NOMEM. */
int ef_rapp_build_lids(EfRAppearance *a, Field *fd, int side);
int ef_rapp_build_shade(EfRAppearance *a, Field *fd, int side);
int ef_rapp_build_squint(EfRAppearance *a, Field *fd, int side);

#endif
