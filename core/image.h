/* emofap core: images. 8-bit (gray or RGB, interleaved, row-major, no padding) or float
 * (gray), origin top-left. Reading and writing go through adapters/oiio (OpenImageIO). */
#ifndef EF_CORE_IMAGE_H
#define EF_CORE_IMAGE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum { EF_PIX_U8 = 0, EF_PIX_F32 = 1 } EfPixType;

typedef struct {
    int width, height, channels; /* channels: 1 or 3 (u8), 1 (f32) */
    EfPixType type;
    void *data;                  /* width*height*channels elements, owned by the image */
} EfImage;

/* New zeroed image; NULL (EF_ERR_NOMEM / EF_ERR_RANGE) on failure. Free with ef_image_free. */
EfImage *ef_image_new(int width, int height, int channels, EfPixType type);
void ef_image_free(EfImage *img);
/* Deep copy; caller frees. */
EfImage *ef_image_clone(const EfImage *img);
/* 8-bit gray version (luma 0.299/0.587/0.114 from RGB); caller frees. */
EfImage *ef_image_to_gray(const EfImage *img);

static inline uint8_t *ef_image_u8(const EfImage *img) { return (uint8_t *)img->data; }
static inline float *ef_image_f32(const EfImage *img) { return (float *)img->data; }

/* Reads any format OpenImageIO reads into 8-bit; channels_wanted 1 (gray) or 3 (RGB).
 * NULL on failure with the error naming path. Caller frees. */
EfImage *ef_image_read(const char *path, int channels_wanted);
/* Writes an 8-bit image (format from the extension: .png, .jpg, .tif, ...) atomically. */
int ef_image_write(const char *path, const EfImage *img);

#ifdef __cplusplus
}
#endif
#endif
