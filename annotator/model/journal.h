/* emofap annotator: the autosave journal that keeps unsaved work across crashes.
 *
 *   CORPUS/.emofap/autosave/<seq>/trace.<rater>.csv   unsaved trace of <rater> on <seq>
 *   CORPUS/.emofap/session.txt                        last state (key=value lines)
 *
 * An autosave entry exists only while its work is unsaved: saving the trace into the corpus
 * removes it. Every write is atomic (core/fsutil.h). */
#ifndef EF_ANNOTATOR_JOURNAL_H
#define EF_ANNOTATOR_JOURNAL_H

#include <stddef.h>

#include "core/trace.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Rater names: ef_trace_valid_rater (core/trace.h), the one rule of every module. */

/* Path of the autosave entry for (seq, rater) into out. EF_ERR_RANGE if it does not fit. */
int ef_journal_entry_path(const char *root, const char *seq, const char *rater, char *out, size_t outsz);
/* Writes t as the autosave entry for (seq, rater) (creating the folders). */
int ef_journal_save(const char *root, const char *seq, const char *rater, const EfTrace *t);
/* Reads the entry; EF_ERR_NOTFOUND if there is none. Caller frees *out. */
int ef_journal_load(const char *root, const char *seq, const char *rater, EfTrace **out);
/* Removes the entry (no error if absent). */
int ef_journal_remove(const char *root, const char *seq, const char *rater);

typedef struct {
    char seq[128];
    char rater[64];
    long mtime; /* seconds since the epoch */
} EfJournalEntry;
/* Lists every entry (sorted by seq, rater). *entries has *n items; caller frees *entries. */
int ef_journal_list(const char *root, EfJournalEntry **entries, int *n);

typedef struct {
    char seq[128];
    char rater[64];
    char mode[16];
    int frame;
} EfJournalSession;
/* Parses session.txt text (len bytes, need not be NUL-terminated): key=value lines; unknown
 * keys and lines without '=' are ignored, values are truncated to their fields, frame is
 * clamped to 0..10^9. Always returns 0 (a damaged session file only loses the state). */
int ef_journal_parse_session(const char *text, size_t len, EfJournalSession *s);
/* Writes / reads CORPUS/.emofap/session.txt. Read returns EF_ERR_NOTFOUND when absent. */
int ef_journal_write_session(const char *root, const EfJournalSession *s);
int ef_journal_read_session(const char *root, EfJournalSession *s);

#ifdef __cplusplus
}
#endif
#endif
