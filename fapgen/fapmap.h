/* emofap fapgen: the inverse mapping, 12 FAPs -> displacements of all 68 points.
 *
 * A linear map without intercept (zero FAPs give the neutral face), learned by ridge least
 * squares from training frames: canonical displacements d (136 = 68 x {x, y}, see
 * ef_fapgen_to_canonical: face axes of the neutral frame, each point's axis divided by its
 * region's FAPU) = W^T fap12. Because both sides are in FAPU of the training face, the map
 * transfers to any other neutral face: ef_fapmap_apply measures that face's FAPU.
 *
 * Model file (text, versioned; values %.17g so they read back bit-identically):
 *   emofap-fapmap 1
 *   faps 3 19 21 31 33 35 37 51 52 53 59 61
 *   ridge <r>
 *   train_frames <n>
 *   train_rmse <canonical RMS residual>
 *   w <point 0..67> <axis x|y> <12 coefficients>     (136 lines, points in order, x then y)
 *   end
 * Lines starting with '#' are comments. */
#ifndef EF_FAPGEN_FAPMAP_H
#define EF_FAPGEN_FAPMAP_H

#include <stddef.h>

#include "core/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EF_FAPMAP_NFAP 12
#define EF_FAPMAP_NOUT (2 * EF_SHAPE_N)

typedef struct EfFapMap EfFapMap;

/* Learns the map from n training rows: fap12 (n x 12, row-major, FAPU) and disp (n x 136,
 * canonical displacements, row-major), with ridge penalty ridge >= 0 (in FAPU^2 units,
 * added to the normal equations). Needs n >= 1. Returns a new map (caller frees with
 * ef_fapmap_free) or NULL with the error set. */
EfFapMap *ef_fapmap_train(int n, const double *fap12, const double *disp, double ridge);
void ef_fapmap_free(EfFapMap *m);

/* Training options (docs/fapgen.md, "A symmetric, regional map"). */
typedef struct {
    int mirror;  /* train on every row and its mirror image (the face flipped left-right, its
                  * left FAPs measured on the flipped displacements), then draw the right side
                  * as the left one mirrored: the 12 left-side FAPs stand for both sides, so the
                  * map is symmetric (a midline point does not move sideways) */
    int regions; /* each point moves only with the FAPs of its own face region
                  * (ef_fapmap_allowed): no jaw swing from a brow, no cheek from a lid */
} EfFapmapTrainOpts;
/* ef_fapmap_train with options (NULL or both off: exactly ef_fapmap_train). train_frames
 * counts the mirrored rows; train_rmse is over the given rows. */
EfFapMap *ef_fapmap_train_opts(int n, const double *fap12, const double *disp, double ridge, const EfFapmapTrainOpts *opt);
/* Whether the regional mask lets FAP k (ef_fapgen_fap12_ids order) move output j
 * (2 * point + axis): 3 -> jaw and mouth, 19/21 -> eyes, 31/33/35/37 -> brows,
 * 51/52/53/59 -> mouth, 61 -> nose. */
int ef_fapmap_allowed(int k, int j);

/* Canonical displacements for a FAP vector: d (136) = W^T fap12. */
void ef_fapmap_apply_canonical(const EfFapMap *m, const double fap12[EF_FAPMAP_NFAP], double d[EF_FAPMAP_NOUT]);

/* The renderer's entry point: the 68 points of `neutral` moved by the FAPs (in the FAPU of
 * `neutral`, which is measured here). out may not alias neutral. Returns 0 or the error of
 * ef_fapgen_fapu (a degenerate neutral face). */
int ef_fapmap_apply(const EfFapMap *m, const EfShape *neutral, const double fap12[EF_FAPMAP_NFAP], EfShape *out);

/* Coefficient of FAP k (column order of ef_fapgen_fap12_ids) for output j (2*point + axis). */
double ef_fapmap_coef(const EfFapMap *m, int k, int j);
double ef_fapmap_ridge(const EfFapMap *m);
int ef_fapmap_train_frames(const EfFapMap *m);
/* RMS residual of the training rows in canonical units (FAPU). */
double ef_fapmap_train_rmse(const EfFapMap *m);

/* Strict parse of a model file held in memory (len bytes, need not be NUL-terminated).
 * Errors (EF_ERR_FORMAT) name path:line. *out caller-owned. */
int ef_fapmap_parse(const char *text, size_t len, const char *path, EfFapMap **out);
int ef_fapmap_read(const char *path, EfFapMap **out);
/* Atomic write, with optional comment lines (note may be NULL; each '\n'-separated line is
 * written as "# ..."). */
int ef_fapmap_write(const char *path, const EfFapMap *m, const char *note);

#ifdef __cplusplus
}
#endif
#endif
