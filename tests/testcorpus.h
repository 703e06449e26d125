/* Corpus fixtures shared by emofap's cmocka tests (header-only; include after testutil.h). */
#ifndef EF_TESTS_TESTCORPUS_H
#define EF_TESTS_TESTCORPUS_H

#include <stdio.h>
#include <string.h>

#include "core/corpus.h"

/* Adds sequence id (emotion, split, n_frames) to the index of c; folders are not made. */
static inline void ef_test_corpus_put(EfCorpus *c, const char *id, const char *emotion, const char *split, int n_frames)
{
    EfCorpusSeq s;
    memset(&s, 0, sizeof s);
    snprintf(s.id, sizeof s.id, "%s", id);
    snprintf(s.emotion, sizeof s.emotion, "%s", emotion);
    snprintf(s.split, sizeof s.split, "%s", split);
    s.n_frames = n_frames;
    assert_int_equal(ef_corpus_put(c, &s), 0);
}

#endif
