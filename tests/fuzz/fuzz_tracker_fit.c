/* libFuzzer target for the per-frame fit quality parser (.fit). */
#include <stdint.h>
#include <stdlib.h>

#include "tracker/tracker.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfFitInfo fi;
    ef_tracker_fit_parse((const char *)data, size, "fuzz.fit", &fi);
    return 0;
}
