/* libFuzzer target for the observation CSV parser (core/obs.h). */
#include <stdint.h>
#include <stdlib.h>

#include "core/obs.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfObs *o = NULL;
    if (ef_obs_parse((const char *)data, size, "fuzz.csv", &o) == 0) ef_obs_free(o);
    return 0;
}
