/* libFuzzer target for the CK+ _landmarks.txt parser (core/ck.h). */
#include <stdint.h>
#include <stdlib.h>

#include "core/ck.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfShape s;
    ef_ck_landmarks_parse((const char *)data, size, "fuzz_landmarks.txt", &s);
    return 0;
}
