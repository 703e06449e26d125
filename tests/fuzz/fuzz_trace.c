/* libFuzzer target for the trace CSV parser (core/trace.h), with a resample of what parses. */
#include <stdint.h>
#include <stdlib.h>

#include "core/trace.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfTrace *t = NULL, *r = NULL;
    if (ef_trace_parse((const char *)data, size, "fuzz.csv", &t) == 0) {
        if (ef_trace_resample(t, 25.0, 64, &r) == 0) ef_trace_free(r);
        ef_trace_free(t);
    }
    return 0;
}
