/* The `.emofap-written` manifest and the disposal of a folder by it (core/owned.h). */
#define _GNU_SOURCE
#include "core/owned.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"

#define OWNED_PATH 4096
#define OWNED_HEADER "emofap-written 1"

typedef struct {
    char *rel;
    long long size, sec, nsec;
} Entry;

struct EfOwned {
    Entry *v;
    int n;
};

/* ---------------------------------------------------------------- record ---- */

typedef struct {
    char *buf;
    size_t len, cap;
} Buf;

static int buf_add(Buf *b, const char *s, size_t n)
{
    if (b->len + n + 1 > b->cap) {
        size_t nc = b->cap ? 2 * b->cap : 4096;
        while (nc < b->len + n + 1) nc *= 2;
        char *nb = realloc(b->buf, nc);
        if (!nb) return ef_error_set(EF_ERR_NOMEM, "out of memory writing the manifest");
        b->buf = nb;
        b->cap = nc;
    }
    memcpy(b->buf + b->len, s, n);
    b->len += n;
    b->buf[b->len] = '\0';
    return 0;
}

static int record_walk(const char *root, const char *rel, Buf *b)
{
    char dir[OWNED_PATH];
    int rc = ef_path_join(dir, sizeof dir, root, rel[0] ? rel : ".");
    if (rc) return rc;
    DIR *d = opendir(dir);
    if (!d) return ef_error_set(EF_ERR_IO, "%s: cannot open: %s", dir, strerror(errno));
    struct dirent *e;
    while (rc == 0 && (e = readdir(d)) != NULL) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        if (!rel[0] && !strcmp(e->d_name, EF_OWNED_MANIFEST)) continue;
        if (strchr(e->d_name, '\n')) continue; /* not representable in a line: never ours */
        char r2[OWNED_PATH], full[OWNED_PATH];
        const int w = rel[0] ? snprintf(r2, sizeof r2, "%s/%s", rel, e->d_name) : snprintf(r2, sizeof r2, "%s", e->d_name);
        if (w < 0 || (size_t)w >= sizeof r2) {
            rc = ef_error_set(EF_ERR_RANGE, "%s/%s: path too long", dir, e->d_name);
            break;
        }
        if ((rc = ef_path_join(full, sizeof full, root, r2)) != 0) break;
        struct stat st;
        if (lstat(full, &st) != 0) continue;
        if (S_ISDIR(st.st_mode)) {
            rc = record_walk(root, r2, b);
        } else if (S_ISREG(st.st_mode)) {
            char line[OWNED_PATH + 64];
            const int n = snprintf(line, sizeof line, "%lld %lld.%09ld %s\n", (long long)st.st_size,
                                   (long long)st.st_mtim.tv_sec, (long)st.st_mtim.tv_nsec, r2);
            if (n > 0 && (size_t)n < sizeof line) rc = buf_add(b, line, (size_t)n);
        }
    }
    closedir(d);
    return rc;
}

int ef_owned_record(const char *dir)
{
    Buf b = {0};
    char p[OWNED_PATH];
    int rc = ef_path_join(p, sizeof p, dir, EF_OWNED_MANIFEST);
    if (rc == 0) rc = buf_add(&b, OWNED_HEADER "\n", strlen(OWNED_HEADER) + 1);
    if (rc == 0) rc = record_walk(dir, "", &b);
    if (rc == 0) rc = ef_write_file_atomic(p, b.buf, b.len);
    free(b.buf);
    return rc;
}

/* ---------------------------------------------------------------- load / has ---- */

static int cmp_entry(const void *a, const void *b) { return strcmp(((const Entry *)a)->rel, ((const Entry *)b)->rel); }

void ef_owned_free(EfOwned *o)
{
    if (!o) return;
    for (int i = 0; i < o->n; i++) free(o->v[i].rel);
    free(o->v);
    free(o);
}

EfOwned *ef_owned_load(const char *dir)
{
    EfOwned *o = ef_calloc(1, sizeof *o);
    if (!o) return NULL;
    char p[OWNED_PATH];
    struct stat st;
    /* only a real file: a link or FIFO planted as the manifest proves nothing */
    if (ef_path_join(p, sizeof p, dir, EF_OWNED_MANIFEST) != 0 || lstat(p, &st) != 0 || !S_ISREG(st.st_mode)) {
        ef_error_clear();
        return o;
    }
    char *text = ef_read_file(p, (size_t)1 << 28, NULL);
    if (!text) {
        ef_error_clear();
        return o;
    }
    int cap = 0, line_no = 0;
    for (char *save = NULL, *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        if (line_no++ == 0) {
            if (strcmp(line, OWNED_HEADER) != 0) break; /* not ours to read: nothing proven */
            continue;
        }
        long long size, sec, nsec;
        int used = 0;
        if (sscanf(line, "%lld %lld.%lld %n", &size, &sec, &nsec, &used) != 3 || used <= 0 || !line[used]) continue;
        if (o->n == cap) {
            cap = cap ? 2 * cap : 256;
            Entry *nv = realloc(o->v, (size_t)cap * sizeof *nv);
            if (!nv) break;
            o->v = nv;
        }
        if (!(o->v[o->n].rel = ef_strdup(line + used))) break;
        o->v[o->n].size = size;
        o->v[o->n].sec = sec;
        o->v[o->n].nsec = nsec;
        o->n++;
    }
    free(text);
    ef_error_clear();
    if (o->n) qsort(o->v, (size_t)o->n, sizeof *o->v, cmp_entry);
    return o;
}

int ef_owned_has(const EfOwned *o, const char *rel, const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0 || !S_ISREG(st.st_mode)) return 0;
    if (!strcmp(rel, EF_OWNED_MANIFEST)) return 1;
    if (!o || !o->n) return 0;
    Entry key = {.rel = (char *)rel};
    const Entry *e = bsearch(&key, o->v, (size_t)o->n, sizeof *o->v, cmp_entry);
    return e && e->size == (long long)st.st_size && e->sec == (long long)st.st_mtim.tv_sec &&
           e->nsec == (long long)st.st_mtim.tv_nsec;
}

/* ---------------------------------------------------------------- backup / dispose ---- */

int ef_backup_name(char *out, size_t outsz, const char *base)
{
    char stamp[32] = "unknown";
    const time_t now = time(NULL);
    struct tm tm;
    if (localtime_r(&now, &tm)) strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &tm);
    struct stat st;
    for (int k = 1; k < 1000; k++) {
        const int w = k == 1 ? snprintf(out, outsz, "%s-%s", base, stamp) : snprintf(out, outsz, "%s-%s-%d", base, stamp, k);
        if (w < 0 || (size_t)w >= outsz) return ef_error_set(EF_ERR_RANGE, "%s: path too long for a backup", base);
        if (lstat(out, &st) != 0) return 0;
    }
    return ef_error_set(EF_ERR_IO, "%s-%s: no free backup name", base, stamp);
}

static int dispose_walk(const char *root, const char *rel, const EfOwned *mine, const char *backup, int *kept)
{
    char dir[OWNED_PATH];
    int rc = ef_path_join(dir, sizeof dir, root, rel[0] ? rel : ".");
    if (rc) return rc;
    char **names = NULL;
    int n = 0;
    if ((rc = ef_list_entries(dir, &names, &n)) != 0) return rc; /* names first: the folder changes */
    for (int i = 0; i < n && rc == 0; i++) {
        char r2[OWNED_PATH], src[OWNED_PATH], dst[OWNED_PATH];
        const int w = rel[0] ? snprintf(r2, sizeof r2, "%s/%s", rel, names[i]) : snprintf(r2, sizeof r2, "%s", names[i]);
        if (w < 0 || (size_t)w >= sizeof r2) {
            rc = ef_error_set(EF_ERR_RANGE, "%s/%s: path too long", dir, names[i]);
            break;
        }
        if ((rc = ef_path_join(src, sizeof src, root, r2)) != 0) break;
        struct stat st;
        if (lstat(src, &st) != 0) continue;
        if (S_ISDIR(st.st_mode)) {
            if ((rc = dispose_walk(root, r2, mine, backup, kept)) == 0 && rmdir(src) != 0)
                rc = ef_error_set(EF_ERR_IO, "%s: cannot remove: %s", src, strerror(errno));
        } else if (ef_owned_has(mine, r2, src) || (!strcmp(names[i], ".lock") && S_ISREG(st.st_mode))) {
            /* ours, or a lock file (core/lock.h: emofap's own; this folder no longer has its
             * path, so nobody can wait on it) */
            if (unlink(src) != 0) rc = ef_error_set(EF_ERR_IO, "%s: cannot remove: %s", src, strerror(errno));
        } else {
            if ((rc = ef_path_join(dst, sizeof dst, backup, r2)) != 0) break;
            char up[OWNED_PATH];
            snprintf(up, sizeof up, "%s", dst);
            char *sl = strrchr(up, '/');
            if (sl) *sl = '\0';
            if ((rc = ef_mkdirs(up)) != 0) break;
            if (rename(src, dst) != 0) {
                rc = ef_error_set(EF_ERR_IO, "%s: cannot move to the backup %s: %s", src, dst, strerror(errno));
                break;
            }
            if (kept) (*kept)++;
        }
    }
    ef_free_names(names, n);
    return rc;
}

int ef_owned_dispose(const char *old, const char *backup, int *n_kept)
{
    int kept = 0;
    EfOwned *mine = ef_owned_load(old);
    if (!mine) return EF_ERR_NOMEM;
    int rc = dispose_walk(old, "", mine, backup, &kept);
    ef_owned_free(mine);
    if (rc == 0 && rmdir(old) != 0) rc = ef_error_set(EF_ERR_IO, "%s: cannot remove: %s", old, strerror(errno));
    if (n_kept) *n_kept = kept;
    return rc;
}
