/* emofap annotator: sequence status for the browser (see browse.h). */
#include "annotator/browse.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>

#include "annotator/journal.h"
#include "core/error.h"
#include "core/fsutil.h"

static int count_files(const char *dir, const char *suffix)
{
    char **names = NULL;
    int n = 0;
    if (!ef_is_dir(dir)) return 0;
    if (ef_list_dir(dir, suffix, &names, &n)) return 0;
    ef_free_names(names, n);
    return n;
}

int ef_browse_seq_status(const EfCorpus *c, const char *id, EfSeqStatus *st)
{
    char dir[4096], sub[4200];
    char **names = NULL;
    int n = 0;
    memset(st, 0, sizeof *st);
    int rc = ef_corpus_seq_path(c, id, NULL, dir, sizeof dir);
    if (rc) return rc;
    st->fps = ef_corpus_seq_fps(c, id);
    if (!ef_is_dir(dir)) return 0;
    if (ef_list_dir(dir, ".csv", &names, &n) == 0) {
        for (int i = 0; i < n && st->n_raters < EF_BROWSE_MAX_RATERS; i++) {
            char r[EF_TRACE_RATER_MAX + 1];
            if (!ef_trace_rater_of(names[i], r, sizeof r)) continue;
            snprintf(st->raters[st->n_raters++], 64, "%s", r);
        }
        ef_free_names(names, n);
    }
    snprintf(sub, sizeof sub, "%s/frames", dir);
    st->n_frames_on_disk = count_files(sub, NULL);
    snprintf(sub, sizeof sub, "%s/landmarks", dir);
    st->n_landmarks = count_files(sub, ".pts");
    snprintf(sub, sizeof sub, "%s/faps.fap", dir);
    st->has_faps = ef_is_file(sub);
    snprintf(sub, sizeof sub, "%s/obs.csv", dir);
    st->has_obs = ef_is_file(sub);
    return 0;
}

static int contains_ci(const char *hay, const char *needle, size_t nl)
{
    size_t hl = strlen(hay);
    for (size_t i = 0; i + nl <= hl; i++) {
        size_t k = 0;
        while (k < nl && tolower((unsigned char)hay[i + k]) == tolower((unsigned char)needle[k])) k++;
        if (k == nl) return 1;
    }
    return 0;
}

int ef_browse_matches(const EfCorpusSeq *s, const EfSeqStatus *st, const char *filter)
{
    const char *p = filter ? filter : "";
    while (*p) {
        while (*p == ' ') p++;
        if (!*p) break;
        const char *w = p;
        while (*p && *p != ' ') p++;
        size_t nl = (size_t)(p - w);
        int ok;
        if (nl == 6 && !strncmp(w, "traced", 6)) ok = st->n_raters > 0;
        else if (nl == 8 && !strncmp(w, "untraced", 8)) ok = st->n_raters == 0;
        else {
            ok = contains_ci(s->id, w, nl) || contains_ci(s->emotion, w, nl) || contains_ci(s->split, w, nl);
            for (int i = 0; !ok && i < st->n_raters; i++) ok = contains_ci(st->raters[i], w, nl);
        }
        if (!ok) return 0;
    }
    return 1;
}
