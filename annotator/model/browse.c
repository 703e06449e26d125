/* emofap annotator: the browser's filter (see browse.h). */
#include "annotator/model/browse.h"

#include <ctype.h>
#include <string.h>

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

int ef_browse_matches(const EfCorpusSeq *s, const EfCorpusSeqStatus *st, const char *filter)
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
