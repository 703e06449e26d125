/* libFuzzer target for the corpus.tsv parser (core/corpus.h). */
#include <stdint.h>
#include <stdlib.h>

#include "core/corpus.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    EfCorpus *c = NULL;
    if (ef_corpus_parse_tsv((const char *)data, size, "corpus.tsv", &c) == 0) ef_corpus_free(c);
    return 0;
}
