/* emofap core: the names a message offers for a name that does not exist ("no sequence 'hvv'",
 * "no model 'happpy'"), so that a typo's message shows what was meant. One rule for every
 * such message (core/corpus.h ef_corpus_lookup, trainer/modelset.h ef_modelset_lookup). */
#ifndef EF_CORE_SUGGEST_H
#define EF_CORE_SUGGEST_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Edit distance between a and b, case-insensitive: insertions, deletions, substitutions and
 * swaps of two neighbours (optimal string alignment). Strings longer than 127 bytes: -1. */
int ef_suggest_distance(const char *a, const char *b);

/* Writes into out (cap bytes, truncated with "...") the clause a message adds for name, which
 * is not among names[0..n):
 *   "nearest: a, b"     up to 3 names within edit distance max(2, strlen(name) / 3), or that
 *                       start with name, closest first (ties in the order of names);
 *   "WHAT: a, b, c"     else every name when there are at most 8;
 *   "N WHAT, none close" else;  "no WHAT" when n is 0.
 * what: the plural the names are ("sequences", "models"). */
void ef_suggest(const char *name, const char *const *names, int n, const char *what, char *out, size_t cap);

#ifdef __cplusplus
}
#endif
#endif
