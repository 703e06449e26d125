/* emofap adapters: OpenCV behind a C interface (video decoding, face detection, and the
 * image operations the tracker and renderer need). Every function catches all C++
 * exceptions and returns 0 or a negative EF_ERR_* code with the message set.
 * Sections are owned by the modules that use them; append, keep each function thin. */
#ifndef EF_ADAPTERS_CV_H
#define EF_ADAPTERS_CV_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- video decoding (core import) ---- */
typedef struct EfCvVideo EfCvVideo;
/* Opens a video file. NULL with EF_ERR_NOTFOUND / EF_ERR_FORMAT on failure. */
EfCvVideo *ef_cv_video_open(const char *path);
void ef_cv_video_close(EfCvVideo *v);
int ef_cv_video_width(const EfCvVideo *v);
int ef_cv_video_height(const EfCvVideo *v);
double ef_cv_video_fps(const EfCvVideo *v);
/* Frame count as the container reports it (may be approximate; decode to be sure). */
int ef_cv_video_frame_count_hint(const EfCvVideo *v);
/* Decodes the next frame as 8-bit RGB into rgb (width*height*3, caller-owned). Returns 1 if a
 * frame was read, 0 at the end of the video, negative on error. */
int ef_cv_video_read_rgb(EfCvVideo *v, uint8_t *rgb);

/* ---- face detection (tracker) ---- */
typedef struct { double x, y, w, h; } EfRect;
typedef struct EfCvCascade EfCvCascade;
/* Loads a Haar/LBP cascade XML (e.g. /usr/share/opencv4/haarcascades/haarcascade_frontalface_default.xml). */
EfCvCascade *ef_cv_cascade_load(const char *path);
void ef_cv_cascade_free(EfCvCascade *c);
/* Detects faces in an 8-bit gray image (stride = width); writes at most max rects sorted by
 * area (largest first); *n gets the number written. min_size in pixels (0 = default). */
int ef_cv_cascade_detect(EfCvCascade *c, const uint8_t *gray, int width, int height, int min_size, EfRect *rects,
                         int max, int *n);

/* ---- tracker ---- */
/* One Gaussian pyramid step (cv::pyrDown, 5x5 kernel, reflected border): src is w x h 8-bit
 * gray (stride w); dst (caller-owned, ((w+1)/2) x ((h+1)/2), stride (w+1)/2) receives the
 * half-size image. Destination pixel (i, j) is centred on source pixel (2i, 2j). */
int ef_cv_pyr_down(const uint8_t *src, int w, int h, uint8_t *dst);

#ifdef __cplusplus
}
#endif
#endif
