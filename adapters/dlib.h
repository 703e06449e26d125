/* emofap adapters: dlib's HOG face detector and 68-point shape predictor (Debian libdlib-dev,
 * libdlib-data) behind a C interface — a reference for the tracker's measurements and the
 * optional `--backend dlib`. Built only when dlib is found (EF_HAVE_DLIB is then defined for
 * targets that link ef_adapters_dlib). Every function catches all C++ exceptions and returns
 * 0 or a negative EF_ERR_* code with the message set. */
#ifndef EF_ADAPTERS_DLIB_H
#define EF_ADAPTERS_DLIB_H

#include <stdint.h>

#include "core/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EF_DLIB_DEFAULT_MODEL "/usr/share/dlib/shape_predictor_68_face_landmarks.dat"

typedef struct EfDlib EfDlib;

/* Loads the detector and the shape predictor (NULL path = EF_DLIB_DEFAULT_MODEL). NULL with
 * the error set on failure. Free with ef_dlib_free. Not thread-safe: one per thread. */
EfDlib *ef_dlib_new(const char *predictor_path);
void ef_dlib_free(EfDlib *d);

/* Detects faces in an 8-bit gray image (stride = width) and predicts the 68 points of the
 * largest. Returns 0, or EF_ERR_NOFACE when none is found. box (4: x y w h; may be NULL). */
int ef_dlib_detect(EfDlib *d, const uint8_t *gray, int width, int height, EfShape *shape, double box[4]);

/* Predicts the 68 points inside a given face box (x y w h). */
int ef_dlib_predict(EfDlib *d, const uint8_t *gray, int width, int height, const double box[4], EfShape *shape);

/* ---- the HOG frontal face detector alone (its model is built into dlib: no file needed) ---- */
typedef struct EfDlibHog EfDlibHog;
/* NULL with the error set on failure. Free with ef_dlib_hog_free. Not thread-safe: one per thread. */
EfDlibHog *ef_dlib_hog_new(void);
void ef_dlib_hog_free(EfDlibHog *d);
/* Detects faces in the region roi (x y w h, clipped to the image; NULL = whole image) of an 8-bit
 * gray image (stride = width), upsampled `upsample` times (0 or 1; each finds faces half as
 * large, 4x slower; dlib's smallest face is ~80 px without). Writes at most max boxes
 * (x y w h, image pixels, 4 per face) and their detector confidences (SVM score, > 0 = face;
 * scores may be NULL), highest confidence first; *n gets the count. Returns 0 or an error. */
int ef_dlib_hog_detect(EfDlibHog *d, const uint8_t *gray, int width, int height, const double roi[4], int upsample,
                       double *boxes, double *scores, int max, int *n);

#ifdef __cplusplus
}
#endif
#endif
