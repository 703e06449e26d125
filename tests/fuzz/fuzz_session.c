/* libFuzzer target: the annotator's session.txt parser (annotator/model/journal.h). */
#define _POSIX_C_SOURCE 200809L
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "annotator/model/journal.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfJournalSession s;
    ef_journal_parse_session((const char *)data, size, &s);
    /* every field is NUL-terminated within its buffer */
    if (strnlen(s.seq, sizeof s.seq) == sizeof s.seq || strnlen(s.rater, sizeof s.rater) == sizeof s.rater ||
        strnlen(s.mode, sizeof s.mode) == sizeof s.mode || s.frame < 0)
        __builtin_trap();
    return 0;
}
