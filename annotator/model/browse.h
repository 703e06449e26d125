/* emofap annotator: the browser's filter over the sequences of a corpus (what each has on
 * disk is core/corpus.h ef_corpus_seq_status). No GL. */
#ifndef EF_ANNOTATOR_BROWSE_H
#define EF_ANNOTATOR_BROWSE_H

#include "core/corpus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* 1 if the sequence matches the filter text: every space-separated word of filter occurs
 * (case-insensitively) in its id, emotion, split or one of its raters' names; an empty
 * filter matches everything. Words "traced" / "untraced" match sequences with / without
 * traces. */
int ef_browse_matches(const EfCorpusSeq *s, const EfCorpusSeqStatus *st, const char *filter);

#ifdef __cplusplus
}
#endif
#endif
