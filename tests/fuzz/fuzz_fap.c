/* libFuzzer target for the MPEG-4 .fap parser (core/fap.h). */
#include <stdint.h>
#include <stdlib.h>

#include "core/fap.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfFapSeq *f = NULL;
    if (ef_fap_parse((const char *)data, size, "fuzz.fap", &f) == 0) ef_fap_free(f);
    return 0;
}
