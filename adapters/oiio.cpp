// OpenImageIO behind emofap's C interface (adapters/oiio.h).
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <sys/stat.h>
#include <unistd.h>

extern "C" {
#include "adapters/oiio.h"
#include "core/caps.h"
#include "core/error.h"
}

using namespace OIIO;

extern "C" int ef_oiio_read_size(const char *path, int *width, int *height)
{
    try {
        struct stat st;
        if (stat(path, &st) != 0) return ef_error_set(EF_ERR_NOTFOUND, "%s: no such image file", path);
        auto in = ImageInput::open(path);
        if (!in) {
            std::string e = OIIO::geterror();
            return ef_error_set(EF_ERR_FORMAT, "%s: not a readable image (%s)", path, e.c_str());
        }
        const ImageSpec &spec = in->spec();
        *width = spec.width;
        *height = spec.height;
        // the header's claim, checked before anyone allocates for it (core/caps.h)
        int cap = ef_check_pixels(path, spec.width, (long long)spec.height * (spec.depth > 1 ? spec.depth : 1), spec.nchannels);
        in->close();
        if (cap != 0) return cap;
        if (*width <= 0 || *height <= 0 || *width > 65536 || *height > 65536)
            return ef_error_set(EF_ERR_FORMAT, "%s: unsupported image size %dx%d", path, *width, *height);
        return 0;
    } catch (const std::exception &ex) {
        return ef_error_set(EF_ERR_INTERNAL, "%s: OpenImageIO: %s", path, ex.what());
    } catch (...) {
        return ef_error_set(EF_ERR_INTERNAL, "%s: OpenImageIO: unknown exception", path);
    }
}

extern "C" int ef_oiio_read_u8(const char *path, int width, int height, int channels, uint8_t *out)
{
    try {
        auto in = ImageInput::open(path);
        if (!in) {
            std::string e = OIIO::geterror();
            return ef_error_set(EF_ERR_FORMAT, "%s: not a readable image (%s)", path, e.c_str());
        }
        const ImageSpec &spec = in->spec();
        if (spec.width != width || spec.height != height) {
            in->close();
            return ef_error_set(EF_ERR_FORMAT, "%s: size changed while reading", path);
        }
        int nc = spec.nchannels;
        if (nc < 1) {
            in->close();
            return ef_error_set(EF_ERR_FORMAT, "%s: image has no channels", path);
        }
        if (int cap = ef_check_pixels(path, width, (long long)height * (spec.depth > 1 ? spec.depth : 1), nc)) {
            in->close();
            return cap;
        }
        std::vector<uint8_t> buf((size_t)width * height * nc);
        if (!in->read_image(0, 0, 0, nc, TypeDesc::UINT8, buf.data())) {
            std::string e = in->geterror();
            in->close();
            return ef_error_set(EF_ERR_FORMAT, "%s: cannot decode image (%s)", path, e.c_str());
        }
        in->close();
        size_t n = (size_t)width * height;
        for (size_t i = 0; i < n; i++) {
            const uint8_t *p = &buf[i * nc];
            uint8_t r = p[0], g = nc >= 3 ? p[1] : p[0], b = nc >= 3 ? p[2] : p[0];
            if (channels == 1) {
                out[i] = nc >= 3 ? (uint8_t)((299 * r + 587 * g + 114 * b + 500) / 1000) : r;
            } else {
                out[3 * i] = r;
                out[3 * i + 1] = g;
                out[3 * i + 2] = b;
            }
        }
        return 0;
    } catch (const std::exception &ex) {
        return ef_error_set(EF_ERR_INTERNAL, "%s: OpenImageIO: %s", path, ex.what());
    } catch (...) {
        return ef_error_set(EF_ERR_INTERNAL, "%s: OpenImageIO: unknown exception", path);
    }
}

extern "C" int ef_oiio_write_u8(const char *path, int width, int height, int channels, const uint8_t *data)
{
    std::string tmp;
    try {
        std::string p(path);
        size_t dot = p.rfind('.');
        size_t slash = p.rfind('/');
        if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
            return ef_error_set(EF_ERR_USAGE, "%s: no file extension to choose the image format", path);
        // temporary name keeps the extension so OIIO picks the format
        tmp = p.substr(0, dot) + ".tmp" + std::to_string((long)getpid()) + p.substr(dot);
        auto out = ImageOutput::create(tmp);
        if (!out) return ef_error_set(EF_ERR_USAGE, "%s: unsupported image format", path);
        ImageSpec spec(width, height, channels, TypeDesc::UINT8);
        if (!out->open(tmp, spec)) {
            std::string e = out->geterror();
            return ef_error_set(EF_ERR_IO, "%s: cannot write (%s)", path, e.c_str());
        }
        if (!out->write_image(TypeDesc::UINT8, data)) {
            std::string e = out->geterror();
            out->close();
            unlink(tmp.c_str());
            return ef_error_set(EF_ERR_IO, "%s: cannot write (%s)", path, e.c_str());
        }
        out->close();
        if (rename(tmp.c_str(), path) != 0) {
            unlink(tmp.c_str());
            return ef_error_set(EF_ERR_IO, "%s: cannot rename into place", path);
        }
        return 0;
    } catch (const std::exception &ex) {
        if (!tmp.empty()) unlink(tmp.c_str());
        return ef_error_set(EF_ERR_INTERNAL, "%s: OpenImageIO: %s", path, ex.what());
    } catch (...) {
        if (!tmp.empty()) unlink(tmp.c_str());
        return ef_error_set(EF_ERR_INTERNAL, "%s: OpenImageIO: unknown exception", path);
    }
}
