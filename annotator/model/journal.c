/* emofap annotator: autosave journal (see journal.h). */
#define _POSIX_C_SOURCE 200809L
#include "annotator/model/journal.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"

static int dir_path(const char *root, const char *seq, char *out, size_t outsz)
{
    int k = snprintf(out, outsz, "%s/.emofap/autosave/%s", root, seq);
    if (k < 0 || (size_t)k >= outsz) return ef_error_set(EF_ERR_RANGE, "autosave path for %s is too long", seq);
    return 0;
}

int ef_journal_entry_path(const char *root, const char *seq, const char *rater, char *out, size_t outsz)
{
    char name[EF_TRACE_RATER_MAX + 16];
    int rc = ef_trace_file_name(rater, name, sizeof name);
    if (rc) return rc;
    int k = snprintf(out, outsz, "%s/.emofap/autosave/%s/%s", root, seq, name);
    if (k < 0 || (size_t)k >= outsz) return ef_error_set(EF_ERR_RANGE, "autosave path for %s/%s is too long", seq, rater);
    return 0;
}

int ef_journal_save(const char *root, const char *seq, const char *rater, const EfTrace *t)
{
    char dir[4096], path[4096];
    int rc = dir_path(root, seq, dir, sizeof dir);
    if (!rc) rc = ef_journal_entry_path(root, seq, rater, path, sizeof path);
    if (!rc) rc = ef_mkdirs_below(root, dir + strlen(root) + 1); /* never through a linked .emofap */
    if (!rc) rc = ef_trace_write(path, t);
    return rc;
}

int ef_journal_load(const char *root, const char *seq, const char *rater, EfTrace **out)
{
    char path[4096];
    *out = NULL;
    int rc = ef_journal_entry_path(root, seq, rater, path, sizeof path);
    if (rc) return rc;
    if (!ef_is_file(path)) return ef_error_set(EF_ERR_NOTFOUND, "no autosave for %s by %s", seq, rater);
    return ef_trace_read(path, out);
}

int ef_journal_remove(const char *root, const char *seq, const char *rater)
{
    char dir[4096], path[4096];
    int rc = dir_path(root, seq, dir, sizeof dir);
    if (!rc) rc = ef_journal_entry_path(root, seq, rater, path, sizeof path);
    if (rc) return rc;
    if (unlink(path) != 0 && ef_is_file(path)) return ef_error_set(EF_ERR_IO, "cannot remove %s", path);
    rmdir(dir); /* only succeeds when empty */
    return 0;
}

int ef_journal_list(const char *root, EfJournalEntry **entries, int *n)
{
    char base[4096];
    char **seqs = NULL;
    int nseq = 0, cap = 0, rc = 0;
    EfJournalEntry *list = NULL;
    *entries = NULL;
    *n = 0;
    int k = snprintf(base, sizeof base, "%s/.emofap/autosave", root);
    if (k < 0 || (size_t)k >= sizeof base) return ef_error_set(EF_ERR_RANGE, "autosave path too long");
    if (!ef_is_dir(base)) return 0;
    rc = ef_list_subdirs(base, &seqs, &nseq);
    if (rc) goto done;
    for (int i = 0; i < nseq; i++) {
        char dir[4096];
        char **files = NULL;
        int nf = 0;
        if (snprintf(dir, sizeof dir, "%s/%s", base, seqs[i]) >= (int)sizeof dir) continue;
        if (ef_list_dir(dir, ".csv", &files, &nf)) continue;
        for (int j = 0; j < nf; j++) {
            char rater[EF_TRACE_RATER_MAX + 1];
            if (!ef_trace_rater_of(files[j], rater, sizeof rater)) continue;
            EfJournalEntry *p = ef_grow_array(list, &cap, *n + 1, sizeof *p, 8);
            if (!p) {
                ef_free_names(files, nf);
                rc = ef_error_set(EF_ERR_NOMEM, "autosave list: no memory");
                goto done;
            }
            list = p;
            EfJournalEntry *e = &list[*n];
            memset(e, 0, sizeof *e);
            snprintf(e->seq, sizeof e->seq, "%s", seqs[i]);
            snprintf(e->rater, sizeof e->rater, "%s", rater);
            char path[8192];
            struct stat st;
            if (snprintf(path, sizeof path, "%s/%s", dir, files[j]) >= (int)sizeof path) path[0] = '\0';
            e->mtime = stat(path, &st) == 0 ? (long)st.st_mtime : 0;
            (*n)++;
        }
        ef_free_names(files, nf);
    }
done:
    ef_free_names(seqs, nseq);
    if (rc) {
        free(list);
        *n = 0;
        return rc;
    }
    *entries = list;
    return 0;
}

int ef_journal_write_session(const char *root, const EfJournalSession *s)
{
    char dir[4096], path[4096], text[512];
    int k = snprintf(dir, sizeof dir, "%s/.emofap", root);
    if (k < 0 || (size_t)k >= sizeof dir) return ef_error_set(EF_ERR_RANGE, "session path too long");
    if (snprintf(path, sizeof path, "%s/session.txt", dir) >= (int)sizeof path) return ef_error_set(EF_ERR_RANGE, "session path too long");
    int rc = ef_mkdirs_below(root, ".emofap");
    if (rc) return rc;
    k = snprintf(text, sizeof text, "seq=%s\nrater=%s\nmode=%s\nframe=%d\n", s->seq, s->rater, s->mode, s->frame);
    return ef_write_file_atomic(path, text, (size_t)k);
}

int ef_journal_parse_session(const char *text, size_t len, EfJournalSession *s)
{
    memset(s, 0, sizeof *s);
    size_t i = 0;
    while (i < len) {
        size_t j = i;
        while (j < len && text[j] != '\n') j++;
        /* line [i, j) */
        size_t eq = i;
        while (eq < j && text[eq] != '=') eq++;
        if (eq < j) {
            size_t kl = eq - i, vl = j - eq - 1;
            const char *k = text + i, *v = text + eq + 1;
            if (vl > 0 && v[vl - 1] == '\r') vl--;
            char *dst = NULL;
            size_t cap = 0;
            if (kl == 3 && !memcmp(k, "seq", 3)) dst = s->seq, cap = sizeof s->seq;
            else if (kl == 5 && !memcmp(k, "rater", 5)) dst = s->rater, cap = sizeof s->rater;
            else if (kl == 4 && !memcmp(k, "mode", 4)) dst = s->mode, cap = sizeof s->mode;
            if (dst) {
                size_t n = vl < cap - 1 ? vl : cap - 1;
                memcpy(dst, v, n);
                dst[n] = '\0';
            } else if (kl == 5 && !memcmp(k, "frame", 5)) {
                long f = 0;
                for (size_t q = 0; q < vl && v[q] >= '0' && v[q] <= '9'; q++) {
                    f = f * 10 + (v[q] - '0');
                    if (f > 1000000000L) f = 1000000000L;
                }
                s->frame = (int)f;
            }
        }
        i = j + 1;
    }
    return 0;
}

int ef_journal_read_session(const char *root, EfJournalSession *s)
{
    char path[4096];
    memset(s, 0, sizeof *s);
    int k = snprintf(path, sizeof path, "%s/.emofap/session.txt", root);
    if (k < 0 || (size_t)k >= sizeof path) return ef_error_set(EF_ERR_RANGE, "session path too long");
    if (!ef_is_file(path)) return ef_error_set(EF_ERR_NOTFOUND, "no session file %s", path);
    size_t len = 0;
    char *text = ef_read_file(path, 1 << 16, &len);
    if (!text) return ef_error_code();
    ef_journal_parse_session(text, len, s);
    free(text);
    return 0;
}
