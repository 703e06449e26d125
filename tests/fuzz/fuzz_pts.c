/* libFuzzer target for the iBUG .pts parser. */
#include <stdint.h>
#include <stdlib.h>

#include "core/pts.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    double *xy = NULL;
    int n = 0;
    if (ef_pts_parse((const char *)data, size, "fuzz.pts", &xy, &n) == 0) free(xy);
    return 0;
}
