/* libFuzzer target for the CARMA CSV parser (core/trace.h). */
#include <stdint.h>
#include <stdlib.h>

#include "core/trace.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    double *s = NULL, *v = NULL;
    int n = 0;
    if (ef_carma_parse((const char *)data, size, "fuzz.csv", &s, &v, &n) == 0) {
        free(s);
        free(v);
    }
    return 0;
}
