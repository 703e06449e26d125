/* libFuzzer target for the tracker model parser ("emofap-asm 1"). */
#include <stdint.h>
#include <stdlib.h>

#include "tracker/tracker.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    ef_tracker_free(ef_tracker_parse((const char *)data, size, "fuzz.asm"));
    return 0;
}
