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

/* A new corpus at root whose index holds one sequence id (happy, train, n_frames), saved, with
 * its folders made. The caller frees it (ef_corpus_free). */
static inline EfCorpus *ef_test_corpus_one(const char *root, const char *id, int n_frames)
{
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    ef_test_corpus_put(c, id, "happy", "train", n_frames);
    assert_int_equal(ef_corpus_save(c), 0);
    assert_int_equal(ef_corpus_make_seq_dirs(c, id), 0);
    return c;
}

#endif
