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

/* ---- synth (rendering) ---- */
/* Delaunay triangulation of n points xy (x0 y0 x1 y1 ..., all inside [0,width] x [0,height])
 * with cv::Subdiv2D. tris (caller-owned, 3*max_tris ints) receives point-index triples;
 * *n_tris the count. Points that coincide with an earlier one are merged into it (they appear
 * in no triangle). Returns 0, EF_ERR_RANGE (a point outside, too many triangles) or
 * EF_ERR_INTERNAL. */
int ef_cv_delaunay(const double *xy, int n, int width, int height, int *tris, int max_tris, int *n_tris);
/* dst = src sampled at (map_x, map_y) per destination pixel (cv::remap, bilinear, border
 * replicated). src and dst are w x h 8-bit images with ch (1 or 3) interleaved channels;
 * maps are w x h floats. */
int ef_cv_remap(const uint8_t *src, int w, int h, int ch, const float *map_x, const float *map_y, uint8_t *dst);
/* Resizes an 8-bit image (ch 1 or 3 interleaved) from sw x sh to dw x dh (cv::resize, area
 * when shrinking, bilinear when enlarging). dst caller-owned. */
int ef_cv_resize(const uint8_t *src, int sw, int sh, int ch, uint8_t *dst, int dw, int dh);
/* The same, keeping the source's aspect ratio: the largest picture of src's aspect that fits
 * dw x dh, centred, the rest filled with gray level bg (letterbox / pillarbox). Never
 * stretches. dst caller-owned (dw*dh*ch). */
int ef_cv_resize_fit(const uint8_t *src, int sw, int sh, int ch, uint8_t *dst, int dw, int dh, uint8_t bg);
/* Video writer (cv::VideoWriter; the container from the extension, .mp4 -> mp4v, .avi -> MJPG). */
typedef struct EfCvVideoWriter EfCvVideoWriter;
/* Opens path for w x h RGB frames at fps. NULL with EF_ERR_IO if no codec/backend can write it. */
EfCvVideoWriter *ef_cv_video_writer_open(const char *path, int w, int h, double fps);
/* Appends one RGB frame (w*h*3). */
int ef_cv_video_writer_write_rgb(EfCvVideoWriter *v, const uint8_t *rgb);
/* Finishes the file and frees v (accepts NULL). Returns 0 or EF_ERR_IO. */
int ef_cv_video_writer_close(EfCvVideoWriter *v);

#ifdef __cplusplus
}
#endif
#endif
