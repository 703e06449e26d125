/* libFuzzer target for the Psychomorph .tem parser and the FRL -> iBUG 68 conversion (core/tem.h). */
#include <stdint.h>
#include <stdlib.h>

#include "core/tem.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    double *xy = NULL;
    int n = 0;
    if (ef_tem_parse((const char *)data, size, "fuzz.tem", &xy, &n) == 0) {
        EfShape s;
        ef_tem_to_ibug68(xy, n, &s);
        free(xy);
    }
    return 0;
}
