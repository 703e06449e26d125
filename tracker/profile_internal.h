/* Internal to tracker/ (not a public header): image pyramid and gray-level gradient
 * profiles along shape normals (kernels on plain arrays, no I/O). */
#ifndef EF_TRACKER_PROFILE_INTERNAL_H
#define EF_TRACKER_PROFILE_INTERNAL_H

#include <stdint.h>

#include "tracker/asm_internal.h"

#define EF_PYR_MAX 6

typedef struct {
    const uint8_t *px[EF_PYR_MAX];
    int w[EF_PYR_MAX], h[EF_PYR_MAX];
    int n;                    /* levels available */
    uint8_t *own[EF_PYR_MAX]; /* owned buffers (level 0 is the caller's) */
    double memo_step;         /* ef_profile_strip's last step and the level it wanted for it (a */
    int memo_want;            /* fit asks the same step for every point of a level: one log2) */
} EfPyr;

/* Pyramid over an 8-bit gray image of w x h; levels are built lazily by ef_pyr_get. */
void ef_pyr_init(EfPyr *p, const uint8_t *gray, int w, int h);
/* Level l (building it if needed); returns the level actually available (<= l), or an error. */
int ef_pyr_get(EfPyr *p, int l);
void ef_pyr_free(EfPyr *p);

/* Unit normals of the 68-point shape xy (interleaved) along its contours. */
void ef_profile_normals(const double *xy, double *nx, double *ny);

/* Profile scale of a shape: image pixels per model sample at level 0. */
double ef_profile_scale(const double *xy);

/* Samples the normalised gradient profile strip for point (x, y) with normal (nx, ny) at
 * model level `level` (image step = scale * 2^level): writes 2*(half+search)+1 gradient
 * values to g (un-normalised). pyr levels are built as needed. Returns 0 or an error. */
int ef_profile_strip(EfPyr *pyr, double x, double y, double nx, double ny, double scale, int level, int half,
                     int search, double *g);

/* Normalises the window g[0..plen) into out: g / (mean |g| + eps). eps (gray levels per sample)
 * keeps a flat window from being blown up to unit contrast; the model file's profile_eps
 * (EfTracker.profile_eps, asm_internal.h). */
void ef_profile_normalise(const double *g, int plen, double eps, double *out);

/* Mahalanobis distance (v - mean)^T icov (v - mean), plen-dimensional. */
double ef_profile_mahal(const double *v, const double *mean, const double *icov, int plen);

/* The profile costs of the n windows of a strip g (n + plen - 1 values, n <= 2 * 16 + 1):
 * cost[c] = ef_profile_mahal of ef_profile_normalise(g + c), bit for bit (the same operations in
 * the same order per window), a block of windows at a time: the search's hot loop. */
void ef_profile_costs(const double *g, int n, int plen, double eps, const double *mean, const double *icov,
                      double *cost);
/* ef_profile_costs with its vector width chosen (for the tests): 4 = the AVX2 path (x86-64 with
 * AVX2 only; elsewhere the 2 path), 2 = the two-double path every build has. ef_profile_costs
 * takes 4 where it can. Returns the width used. */
int ef_profile_costs_width(int width, const double *g, int n, int plen, double eps, const double *mean,
                           const double *icov, double *cost);

#endif
