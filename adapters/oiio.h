/* emofap adapters: OpenImageIO image I/O behind a C interface. Every function catches all
 * C++ exceptions and returns 0 or a negative EF_ERR_* code with the message set. */
#ifndef EF_ADAPTERS_OIIO_H
#define EF_ADAPTERS_OIIO_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Size of the first subimage of path. EF_ERR_NOTFOUND if absent, EF_ERR_FORMAT if unreadable. */
int ef_oiio_read_size(const char *path, int *width, int *height);
/* Reads path into out (width*height*channels bytes, caller-owned), converting to 8-bit and to
 * gray (channels 1) or RGB (channels 3). width/height must match ef_oiio_read_size. */
int ef_oiio_read_u8(const char *path, int width, int height, int channels, uint8_t *out);
/* Writes an 8-bit image atomically (temporary file + rename); format from the extension. */
int ef_oiio_write_u8(const char *path, int width, int height, int channels, const uint8_t *data);

#ifdef __cplusplus
}
#endif
#endif
