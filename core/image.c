#include "core/image.h"

#include <stdlib.h>
#include <string.h>

#include "adapters/oiio.h"
#include "core/alloc.h"
#include "core/error.h"

EfImage *ef_image_new(int width, int height, int channels, EfPixType type)
{
    if (width <= 0 || height <= 0 || width > 65536 || height > 65536 || (channels != 1 && channels != 3)) {
        ef_error_set(EF_ERR_RANGE, "bad image size %dx%dx%d", width, height, channels);
        return NULL;
    }
    EfImage *img = ef_calloc(1, sizeof *img);
    if (!img) return NULL;
    size_t elem = type == EF_PIX_F32 ? sizeof(float) : 1;
    img->data = ef_calloc((size_t)width * (size_t)height * (size_t)channels, elem);
    if (!img->data) {
        free(img);
        return NULL;
    }
    img->width = width;
    img->height = height;
    img->channels = channels;
    img->type = type;
    return img;
}

void ef_image_free(EfImage *img)
{
    if (!img) return;
    free(img->data);
    free(img);
}

EfImage *ef_image_clone(const EfImage *img)
{
    EfImage *c = ef_image_new(img->width, img->height, img->channels, img->type);
    if (!c) return NULL;
    size_t elem = img->type == EF_PIX_F32 ? sizeof(float) : 1;
    memcpy(c->data, img->data, (size_t)img->width * (size_t)img->height * (size_t)img->channels * elem);
    return c;
}

EfImage *ef_image_to_gray(const EfImage *img)
{
    if (img->type != EF_PIX_U8) {
        ef_error_set(EF_ERR_INTERNAL, "ef_image_to_gray: only 8-bit images");
        return NULL;
    }
    if (img->channels == 1) return ef_image_clone(img);
    EfImage *g = ef_image_new(img->width, img->height, 1, EF_PIX_U8);
    if (!g) return NULL;
    const uint8_t *s = ef_image_u8(img);
    uint8_t *d = ef_image_u8(g);
    size_t n = (size_t)img->width * (size_t)img->height;
    for (size_t i = 0; i < n; i++)
        d[i] = (uint8_t)((299 * s[3 * i] + 587 * s[3 * i + 1] + 114 * s[3 * i + 2] + 500) / 1000);
    return g;
}

EfImage *ef_image_read(const char *path, int channels_wanted)
{
    int w = 0, h = 0;
    if (channels_wanted != 1 && channels_wanted != 3) {
        ef_error_set(EF_ERR_INTERNAL, "ef_image_read: channels must be 1 or 3");
        return NULL;
    }
    if (ef_oiio_read_size(path, &w, &h) != 0) return NULL;
    EfImage *img = ef_image_new(w, h, channels_wanted, EF_PIX_U8);
    if (!img) return NULL;
    if (ef_oiio_read_u8(path, w, h, channels_wanted, ef_image_u8(img)) != 0) {
        ef_image_free(img);
        return NULL;
    }
    return img;
}

int ef_image_write(const char *path, const EfImage *img)
{
    if (img->type != EF_PIX_U8) return ef_error_set(EF_ERR_INTERNAL, "ef_image_write: only 8-bit images");
    return ef_oiio_write_u8(path, img->width, img->height, img->channels, ef_image_u8(img));
}
