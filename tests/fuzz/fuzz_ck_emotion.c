/* libFuzzer target for the CK+ _emotion.txt parser (core/ck.h). */
#include <stdint.h>
#include <stdlib.h>

#include "core/ck.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int code;
    if (ef_ck_emotion_parse((const char *)data, size, "fuzz_emotion.txt", &code) == 0 && !ef_ck_emotion_name(code))
        abort(); /* a parsed code always has a name */
    return 0;
}
