/* libFuzzer target: the landmark-correction sidecar parser (annotator/model/lmedit.h). */
#include <stddef.h>
#include <stdint.h>

#include "annotator/model/lmedit.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    unsigned char flags[EF_SHAPE_N];
    if (ef_lmflags_parse((const char *)data, size, "fuzz.flags", flags) == 0)
        for (int i = 0; i < EF_SHAPE_N; i++)
            if (flags[i] & ~(EF_LM_CORRECTED | EF_LM_OCCLUDED)) __builtin_trap();
    return 0;
}
