/* emofap core: the names offered for a name that does not exist (see suggest.h). */
#define _POSIX_C_SOURCE 200809L
#include "core/suggest.h"

#include <ctype.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

enum { MAX_LEN = 127, MAX_NEAREST = 3, MAX_LISTED = 8 };

int ef_suggest_distance(const char *a, const char *b)
{
    const int la = (int)strlen(a), lb = (int)strlen(b);
    if (la > MAX_LEN || lb > MAX_LEN) return -1;
    static _Thread_local int d[MAX_LEN + 1][MAX_LEN + 1];
    for (int i = 0; i <= la; i++) d[i][0] = i;
    for (int j = 0; j <= lb; j++) d[0][j] = j;
    for (int i = 1; i <= la; i++)
        for (int j = 1; j <= lb; j++) {
            const int ca = tolower((unsigned char)a[i - 1]), cb = tolower((unsigned char)b[j - 1]);
            int v = d[i - 1][j - 1] + (ca != cb);
            if (d[i - 1][j] + 1 < v) v = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < v) v = d[i][j - 1] + 1;
            if (i > 1 && j > 1 && ca == tolower((unsigned char)b[j - 2]) && tolower((unsigned char)a[i - 2]) == cb &&
                d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    return d[la][lb];
}

/* appends s (and a separator before it unless first) to out, "..." once when full */
static void append(char *out, size_t cap, size_t *used, const char *s, int first)
{
    if (*used >= cap) return;
    const int k = snprintf(out + *used, cap - *used, "%s%s", first ? "" : ", ", s);
    if (k < 0 || (size_t)k >= cap - *used) {
        if (cap >= 4) snprintf(out + cap - 4, 4, "...");
        *used = cap;
        return;
    }
    *used += (size_t)k;
}

/* the distance that ranks candidate c for name (prefix matches count as 1), or -1: not near */
static int nearness(const char *name, const char *c)
{
    const size_t ln = strlen(name);
    const int limit = ln / 3 > 2 ? (int)(ln / 3) : 2;
    int d = ef_suggest_distance(name, c);
    if (ln > 0 && strncasecmp(c, name, ln) == 0 && (d < 0 || d > 1)) d = 1;
    return d >= 0 && d <= limit ? d : -1;
}

void ef_suggest(const char *name, const char *const *names, int n, const char *what, char *out, size_t cap)
{
    if (cap == 0) return;
    out[0] = '\0';
    if (n <= 0) {
        snprintf(out, cap, "no %s", what);
        return;
    }
    int best[MAX_NEAREST], bd[MAX_NEAREST], nb = 0; /* the nearest so far, by distance */
    for (int i = 0; i < n; i++) {
        const int d = nearness(name, names[i]);
        if (d < 0 || (nb == MAX_NEAREST && d >= bd[nb - 1])) continue; /* ties keep the earlier */
        int pos = 0;
        while (pos < nb && bd[pos] <= d) pos++;
        if (nb < MAX_NEAREST) nb++;
        for (int k = nb - 1; k > pos; k--) best[k] = best[k - 1], bd[k] = bd[k - 1];
        best[pos] = i, bd[pos] = d;
    }
    size_t used = 0;
    if (nb > 0) {
        append(out, cap, &used, "nearest: ", 1);
        for (int k = 0; k < nb; k++) append(out, cap, &used, names[best[k]], k == 0);
    } else if (n <= MAX_LISTED) {
        char head[64];
        snprintf(head, sizeof head, "%s: ", what);
        append(out, cap, &used, head, 1);
        for (int i = 0; i < n; i++) append(out, cap, &used, names[i], i == 0);
    } else {
        snprintf(out, cap, "%d %s, none close", n, what);
    }
}
