#include "core/caps.h"

#include <stdlib.h>

#include "core/error.h"

long long ef_max_pixels(void)
{
    const char *e = getenv("EMOFAP_MAX_PIXELS");
    if (e && *e) {
        char *end = NULL;
        long long v = strtoll(e, &end, 10);
        if (end && *end == '\0' && v > 0) return v;
    }
    return EF_DEFAULT_MAX_PIXELS;
}

int ef_check_pixels(const char *path, long long width, long long height, long long channels)
{
    if (width <= 0 || height <= 0 || channels <= 0)
        return ef_error_set(EF_ERR_FORMAT, "%s: bad image size %lldx%lld (%lld channels)", path, width, height, channels);
    long long cap = ef_max_pixels();
    /* width, height < 2^31 each: the products fit in 64 bits; channels is checked stepwise */
    long long px = width * height;
    if (px > cap || channels > 4 * cap / px)
        return ef_error_set(EF_ERR_RANGE,
                            "%s: image claims %lldx%lld pixels x %lld channels, over the cap of %lld pixels "
                            "(set EMOFAP_MAX_PIXELS to raise it)",
                            path, width, height, channels, cap);
    return 0;
}
