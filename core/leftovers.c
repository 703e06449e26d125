#define _GNU_SOURCE
#include "core/leftovers.h"

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/import.h"
#include "core/lock.h"
#include "core/log.h"
#include "core/txn.h"
#include "core/txn_internal.h"

/* 1 if the process whose pid follows tag in leaf (".out.png.tmp-<pid>-...") still runs. */
static int pid_alive(const char *leaf, const char *tag)
{
    const char *t = strstr(leaf, tag);
    if (!t) return 0;
    char *end;
    const long pid = strtol(t + strlen(tag), &end, 10);
    if (end == t + strlen(tag) || pid <= 0) return 0;
    return kill((pid_t)pid, 0) == 0 || errno == EPERM;
}

/* Is leaf (kind 'd' folder / 'f' file) in dir a leftover of an interrupted run? Never the
 * staging of a run that is still writing (its txn lock, the corpus lock of an import, the
 * process of a temporary), never a hidden folder that emofap did not make (an `.import-*`
 * without the import's marker). */
static int is_leftover(const char *dir, const char *leaf, int kind, int corpus_busy)
{
    char nm[NAME_MAX + 1], p[TXN_PATH];
    if (kind == 'd' && ef_txn_leftover_name(leaf, nm, sizeof nm)) {
        if (snprintf(p, sizeof p, "%s/.%s.lock", dir, nm) >= (int)sizeof p) return 1;
        return !ef_lock_is_held(p);
    }
    if (kind == 'd' && strncmp(leaf, ".import-", 8) == 0) {
        if (ef_path_join(p, sizeof p, dir, leaf) != 0) return 0;
        return !corpus_busy && ef_import_is_stage(p);
    }
    if (kind == 'f') {
        /* the temporaries of core/tmpname.h (".<name>.tmp-<pid>-<n>-XXXXXX", ".partial-",
         * ".export-") and the older "<name>.tmpXXXXXX" */
        static const char *const tags[] = {".tmp-", ".partial-", ".export-"};
        for (int k = 0; k < 3; k++)
            if (leaf[0] == '.' && strstr(leaf, tags[k])) return !pid_alive(leaf, tags[k]);
        const char *t = strstr(leaf, ".tmp");
        if (t && strlen(t) == 10 && t != leaf) return 1;
    }
    return 0;
}

typedef struct {
    char **v;
    int n, cap;
    long long bytes;
} PathList;

static long long tree_bytes(const char *p)
{
    struct stat st;
    if (lstat(p, &st) != 0) return 0;
    if (!S_ISDIR(st.st_mode)) return (long long)st.st_size;
    long long sum = 0;
    DIR *d = opendir(p);
    if (!d) return 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) continue;
        char q[TXN_PATH];
        if (ef_path_join(q, sizeof q, p, e->d_name) == 0) sum += tree_bytes(q);
    }
    closedir(d);
    return sum;
}

static int scan_level(const char *dir, PathList *out, int corpus_busy)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    int rc = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (e->d_name[0] != '.' && !strstr(e->d_name, ".tmp")) continue;
        char p[TXN_PATH];
        if (ef_path_join(p, sizeof p, dir, e->d_name) != 0) continue;
        int k = ef_path_kind(p);
        if (!is_leftover(dir, e->d_name, k, corpus_busy)) continue;
        char **nv = ef_grow_array(out->v, &out->cap, out->n + 1, sizeof *nv, 16);
        if (!nv) {
            rc = ef_error_set(EF_ERR_NOMEM, "out of memory listing leftovers");
            break;
        }
        out->v = nv;
        if (!(out->v[out->n] = ef_strdup(p))) {
            rc = EF_ERR_NOMEM;
            break;
        }
        out->n++;
        out->bytes += tree_bytes(p);
    }
    closedir(d);
    return rc;
}

int ef_corpus_leftovers(const char *corpus, char ***paths, int *count, long long *bytes)
{
    PathList pl = {0};
    char seq[TXN_PATH];
    int rc;
    *paths = NULL;
    *count = 0;
    if (bytes) *bytes = 0;
    if (!ef_is_dir(corpus)) return ef_error_set(EF_ERR_NOTFOUND, "%s: no such corpus folder", corpus);
    if ((rc = ef_path_join(seq, sizeof seq, corpus, "seq")) != 0) return rc;
    char lk[TXN_PATH];
    const int busy = ef_path_join(lk, sizeof lk, corpus, ".lock") == 0 && ef_lock_is_held(lk);
    if ((rc = scan_level(corpus, &pl, busy)) == 0 && (rc = scan_level(seq, &pl, busy)) == 0) {
        char **ids = NULL;
        int nid = 0;
        if (ef_is_dir(seq) && ef_list_subdirs(seq, &ids, &nid) == 0) {
            for (int i = 0; i < nid && rc == 0; i++) {
                char sd[TXN_PATH];
                if (ef_path_join(sd, sizeof sd, seq, ids[i]) != 0) continue;
                rc = scan_level(sd, &pl, busy);
                /* one level more: temporaries inside landmarks/, frames/ */
                char **subs = NULL;
                int ns = 0;
                if (rc == 0 && ef_list_subdirs(sd, &subs, &ns) == 0) {
                    for (int j = 0; j < ns && rc == 0; j++) {
                        char ss[TXN_PATH];
                        if (ef_path_join(ss, sizeof ss, sd, subs[j]) == 0) rc = scan_level(ss, &pl, busy);
                    }
                    ef_free_names(subs, ns);
                }
            }
            ef_free_names(ids, nid);
        }
    }
    if (rc != 0) {
        ef_free_names(pl.v, pl.n);
        return rc;
    }
    if (pl.n) qsort(pl.v, (size_t)pl.n, sizeof *pl.v, ef_names_cmp);
    *paths = pl.v;
    *count = pl.n;
    if (bytes) *bytes = pl.bytes;
    return 0;
}

static int clean_level(const char *dir, const char *corpus, int *removed, int *kept)
{
    PathList pl = {0};
    int rc = scan_level(dir, &pl, 0), n_imports = 0;
    for (int i = 0; i < pl.n && rc == 0; i++) {
        const char *leaf = strrchr(pl.v[i], '/');
        leaf = leaf ? leaf + 1 : pl.v[i];
        int k = ef_path_kind(pl.v[i]);
        if (k == 'f') {
            if (unlink(pl.v[i]) != 0) rc = ef_error_set(EF_ERR_IO, "%s: cannot remove: %s", pl.v[i], strerror(errno));
            else (*removed)++;
        } else if (strncmp(leaf, ".import-", 8) == 0) {
            n_imports++;
        }
    }
    if (rc == 0 && n_imports && corpus) { /* rolled back, or forward when corpus.tsv has their rows */
        int n = 0;
        if ((rc = ef_import_recover(corpus, &n, NULL, NULL)) == 0) *removed += n;
    }
    if (rc == 0) {
        EfTxnReport rep;
        rc = ef_txn_recover_in(dir, &rep);
        *removed += rep.rolled_back + rep.rolled_forward;
        *kept += rep.restored + rep.backups + rep.busy;
    }
    ef_free_names(pl.v, pl.n);
    return rc;
}

int ef_corpus_clean_leftovers(const char *corpus, int *removed, int *kept)
{
    int r = 0, k = 0, rc = 0;
    char seq[TXN_PATH];
    if (!ef_is_dir(corpus)) return ef_error_set(EF_ERR_NOTFOUND, "%s: no such corpus folder", corpus);
    EfLock *lock = ef_lock_dir(corpus);
    if (!lock) return ef_error_code();
    if ((rc = ef_path_join(seq, sizeof seq, corpus, "seq")) != 0) goto done;
    if ((rc = clean_level(corpus, NULL, &r, &k)) != 0) goto done;
    if (ef_is_dir(seq)) {
        if ((rc = clean_level(seq, corpus, &r, &k)) != 0) goto done;
        char **ids = NULL;
        int nid = 0;
        if ((rc = ef_list_subdirs(seq, &ids, &nid)) != 0) goto done;
        for (int i = 0; i < nid && rc == 0; i++) {
            char sd[TXN_PATH];
            if ((rc = ef_path_join(sd, sizeof sd, seq, ids[i])) != 0) break;
            EfLock *sl = ef_lock_dir(sd);
            if (!sl) {
                if (ef_error_code() != EF_ERR_BUSY) {
                    rc = ef_error_code();
                    break;
                }
                ef_error_clear();
                k++;
                continue;
            }
            rc = clean_level(sd, NULL, &r, &k);
            char **subs = NULL;
            int ns = 0;
            if (rc == 0 && ef_list_subdirs(sd, &subs, &ns) == 0) {
                for (int j = 0; j < ns && rc == 0; j++) {
                    char ss[TXN_PATH];
                    if ((rc = ef_path_join(ss, sizeof ss, sd, subs[j])) == 0) rc = clean_level(ss, NULL, &r, &k);
                }
                ef_free_names(subs, ns);
            }
            ef_lock_release(sl);
        }
        ef_free_names(ids, nid);
    }
done:
    ef_lock_release(lock);
    if (removed) *removed = r;
    if (kept) *kept = k;
    return rc;
}
