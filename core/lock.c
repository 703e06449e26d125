#define _GNU_SOURCE
#include "core/lock.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <time.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/error.h"

struct EfLock {
    int fd;
    dev_t dev;
    ino_t ino;
    int refs;
    char *path;
    EfLock *next;
};

/* locks this process holds, so that re-locking the same file counts a reference (a second
 * flock on a new open file description would conflict with our own lock) */
static pthread_mutex_t g_mu = PTHREAD_MUTEX_INITIALIZER;
static EfLock *g_held;

static void read_cmdline(char *out, size_t outsz)
{
    out[0] = '\0';
    FILE *fp = fopen("/proc/self/cmdline", "rb");
    if (!fp) return;
    size_t n = fread(out, 1, outsz - 1, fp);
    fclose(fp);
    out[n] = '\0';
    for (size_t i = 0; i + 1 < n; i++)
        if (out[i] == '\0') out[i] = ' ';
    for (size_t i = 0; i < n; i++)
        if (out[i] == '\n' || out[i] == '"') out[i] = ' ';
}

int ef_lock_holder(const char *path, char *out, unsigned outsz)
{
    char buf[1024] = "";
    if (!outsz) return 0;
    out[0] = '\0';
    FILE *fp = fopen(path, "rb");
    if (!fp) return 0;
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    long pid = 0;
    char cmd[600] = "", started[64] = "";
    for (char *line = strtok(buf, "\n"); line; line = strtok(NULL, "\n")) {
        if (strncmp(line, "pid ", 4) == 0) pid = strtol(line + 4, NULL, 10);
        else if (strncmp(line, "command ", 8) == 0) snprintf(cmd, sizeof cmd, "%s", line + 8);
        else if (strncmp(line, "started ", 8) == 0) snprintf(started, sizeof started, "%s", line + 8);
    }
    if (pid > 0) snprintf(out, outsz, "pid %ld, \"%s\", started %s", pid, cmd, started);
    return 0;
}

static void write_holder(int fd)
{
    char cmd[512], stamp[64] = "?", text[800];
    read_cmdline(cmd, sizeof cmd);
    time_t now = time(NULL);
    struct tm tm;
    if (gmtime_r(&now, &tm)) strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &tm);
    int n = snprintf(text, sizeof text, "pid %ld\ncommand %s\nstarted %s\n", (long)getpid(), cmd, stamp);
    if (n < 0) return;
    if ((size_t)n >= sizeof text) n = (int)sizeof text - 1;
    /* information only: a failure to write it does not make the lock any weaker */
    if (ftruncate(fd, 0) == 0 && pwrite(fd, text, (size_t)n, 0) == n) fsync(fd);
}

/* 1 if path (not followed) is still the file st describes, 0 if it was removed (ENOENT) or
 * replaced (another file there); -1 with EF_ERR_IO set if lstat fails otherwise (EACCES, EIO,
 * ENOTDIR, ELOOP, ENOMEM, ...): that says nothing about the file, and taking it for a removal
 * would retry up to LOCK_TRIES times and then report a lock file "that keeps being replaced".
 * The message names what the lock is for (what, may be NULL) and, when busy, that another run
 * holds it (the more useful fact for the user). */
static int still_at(const char *path, const struct stat *st, const char *what, int busy)
{
    struct stat now;
    if (lstat(path, &now) != 0) {
        const int err = errno;
        if (err == ENOENT) return 0;
        ef_error_set(EF_ERR_IO, "%s: cannot check that the lock file%s%s is still in place%s: %s", path,
                     what ? " for " : "", what ? what : "", busy ? " (it is locked by another emofap run)" : "",
                     strerror(err));
        return -1;
    }
    return now.st_dev == st->st_dev && now.st_ino == st->st_ino;
}

/* A lock whose file its holder removed or replaced meanwhile: 1 if another try is allowed
 * (LOCK_TRIES in all), after a pause: the first three at once, then 50 us doubling to 2 ms, so
 * that a burst of removals by other runs does not use up the tries at once (at most ~0.2 s in
 * all); else 0 with EF_ERR_BUSY set. */
#define LOCK_TRIES 100
static int retry(int *tries, const char *path)
{
    if (++*tries >= LOCK_TRIES) {
        ef_error_set(EF_ERR_BUSY, "%s: the lock file keeps being replaced; try again", path);
        return 0;
    }
    if (*tries > 3) {
        long us = 50L << (*tries - 4 < 6 ? *tries - 4 : 6);
        struct timespec ts = {0, (us > 2000 ? 2000 : us) * 1000L};
        while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
        }
    }
    return 1;
}

EfLock *ef_lock_file(const char *path, const char *what)
{
    EfLock *l = NULL;
    int tries = 0;
again:;
    /* never through a link (the holder text would truncate whatever it points to), never a
     * FIFO (O_NONBLOCK: opening one would wait for a writer) or device */
    int fd = open(path, O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0644);
    if (fd < 0) {
        const int err = errno;
        if (err == ELOOP)
            ef_error_set(EF_ERR_USAGE, "%s: the lock file is a symbolic link; emofap never opens a lock through a link "
                         "(remove it: a real lock file is made in its place)", path);
        else
            ef_error_set(err == ENOENT ? EF_ERR_NOTFOUND : EF_ERR_IO, "%s: cannot create the lock file%s%s: %s", path,
                         what ? " for " : "", what ? what : "", strerror(err));
        return NULL;
    }
    struct stat st;
    const int stat_ok = fstat(fd, &st) == 0;
    if (stat_ok && S_ISREG(st.st_mode) && st.st_nlink == 0) {
        /* removed by its holder (ef_lock_release_remove) since our open: lock the file now at path */
        close(fd);
        if (retry(&tries, path)) goto again;
        return NULL;
    }
    if (!stat_ok || !S_ISREG(st.st_mode) || st.st_nlink != 1) {
        const int nl = S_ISREG(st.st_mode) && st.st_nlink != 1;
        close(fd);
        ef_error_set(EF_ERR_USAGE, "%s: the lock file is %s; not using it (remove it: a real lock file is made in its place)",
                     path, nl ? "a hard link to another file" : "not a regular file");
        return NULL;
    }
    pthread_mutex_lock(&g_mu);
    for (EfLock *h = g_held; h; h = h->next) {
        if (h->dev == st.st_dev && h->ino == st.st_ino) {
            h->refs++;
            pthread_mutex_unlock(&g_mu);
            close(fd);
            return h;
        }
    }
    int locked = flock(fd, LOCK_EX | LOCK_NB) == 0;
    const int at = locked ? still_at(path, &st, what, 0) : 1;
    if (at <= 0) {
        /* at 0: its holder removed the file (ef_lock_release_remove) between our open and our
         * lock: that inode guards nothing now; lock the file at path (a new one) instead.
         * At -1: the path cannot be checked (the error is set): not locked, not retried. */
        pthread_mutex_unlock(&g_mu);
        close(fd);
        if (at == 0 && retry(&tries, path)) goto again;
        return NULL;
    }
    if (!locked) {
        int err = errno;
        pthread_mutex_unlock(&g_mu);
        close(fd);
        const int busy_at = err == EWOULDBLOCK ? still_at(path, &st, what, 1) : 1;
        if (busy_at < 0) return NULL;
        if (busy_at == 0) {
            /* a file no longer at the path, removed by its holder, which another run that opened it
             * before the removal locks for the moment it takes to see that (as we would): it guards
             * nothing; the file at path may be free */
            if (retry(&tries, path)) goto again;
            return NULL;
        }
        if (err == EWOULDBLOCK) {
            char holder[800];
            ef_lock_holder(path, holder, sizeof holder);
            ef_error_set(EF_ERR_BUSY, "%s: %s%slocked by another emofap run (%s); wait for it to finish or stop it", path,
                         what ? what : "", what ? " is " : "", holder[0] ? holder : "holder unknown");
        } else {
            ef_error_set(EF_ERR_IO, "%s: cannot lock: %s", path, strerror(err));
        }
        return NULL;
    }
    l = ef_calloc(1, sizeof *l);
    if (l) l->path = ef_strdup(path);
    if (!l || !l->path) {
        pthread_mutex_unlock(&g_mu);
        close(fd);
        if (l) free(l);
        return NULL;
    }
    l->fd = fd;
    l->dev = st.st_dev;
    l->ino = st.st_ino;
    l->refs = 1;
    l->next = g_held;
    g_held = l;
    pthread_mutex_unlock(&g_mu);
    write_holder(fd);
    return l;
}

/* 1 if dir is <corpus>/seq/<id> (its parent is named seq); *seq_link: that seq/ is a
 * symbolic link. A sequence folder or seq/ that is a link would let its writer write outside
 * the corpus; the corpus folder itself, named by the user, may be one. */
static int in_seq_folder(const char *dir, int *seq_link)
{
    char p[4096];
    size_t n = strlen(dir);
    while (n > 1 && dir[n - 1] == '/') n--;
    if (n >= sizeof p) return 0;
    memcpy(p, dir, n);
    p[n] = '\0';
    char *sl = strrchr(p, '/');
    if (!sl) return 0;
    *sl = '\0';
    const char *pb = strrchr(p, '/');
    pb = pb ? pb + 1 : p;
    if (strcmp(pb, "seq") != 0) return 0;
    struct stat st;
    *seq_link = lstat(p, &st) == 0 && S_ISLNK(st.st_mode);
    return 1;
}

EfLock *ef_lock_dir(const char *dir)
{
    struct stat st;
    int seq_link = 0;
    if (in_seq_folder(dir, &seq_link) && (seq_link || (lstat(dir, &st) == 0 && S_ISLNK(st.st_mode)))) {
        ef_error_set(EF_ERR_USAGE, "%s: %s is a symbolic link; emofap writes only into the real folders of a corpus "
                     "(replace the link by the folder it points to)", dir, seq_link ? "its seq/ folder" : "the sequence folder");
        return NULL;
    }
    if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no such folder to lock", dir);
        return NULL;
    }
    size_t n = strlen(dir);
    char *p = ef_malloc(n + 8);
    if (!p) return NULL;
    snprintf(p, n + 8, "%s%s.lock", dir, n && dir[n - 1] == '/' ? "" : "/");
    EfLock *l = ef_lock_file(p, NULL);
    free(p);
    return l;
}

/* 1 if /proc/locks lists a flock on the file (dev, ino), 0 if not, -1 if it cannot be read. */
static int proc_locks_has(dev_t dev, ino_t ino)
{
    FILE *fp = fopen("/proc/locks", "re");
    if (!fp) return -1;
    char line[256];
    int found = 0;
    while (!found && fgets(line, sizeof line, fp)) {
        /* "1: FLOCK  ADVISORY  WRITE 4242 08:01:1234567 0 EOF" (device in hex, inode decimal) */
        char kind[16];
        unsigned maj, mnr;
        unsigned long long in;
        if (sscanf(line, "%*d: %15s %*s %*s %*d %x:%x:%llu", kind, &maj, &mnr, &in) == 4 && !strcmp(kind, "FLOCK") &&
            maj == major(dev) && mnr == minor(dev) && in == (unsigned long long)ino)
            found = 1;
    }
    fclose(fp);
    return found;
}

int ef_lock_is_held(const char *path)
{
    /* read-only, never created, never through a link: a probe must not write */
    const int fd = open(path, O_RDONLY | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK);
    if (fd < 0) return 0;
    struct stat st;
    int held = 0;
    if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
        pthread_mutex_lock(&g_mu);
        for (EfLock *h = g_held; h; h = h->next)
            if (h->dev == st.st_dev && h->ino == st.st_ino) held = 1;
        pthread_mutex_unlock(&g_mu);
        /* /proc/locks first: taking even a shared flock to probe would make a writer that
         * locks at that instant fail as "busy"; the flock probe only where /proc is absent */
        const int p = held ? 1 : proc_locks_has(st.st_dev, st.st_ino);
        if (p >= 0) held = p;
        else if (flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK) held = 1;
    }
    close(fd); /* drops the probe's shared lock, if it got one */
    return held;
}

/* ef_lock_release; remove: the last reference also removes the lock file (before unlocking). */
static void release(EfLock *lock, int remove)
{
    if (!lock) return;
    pthread_mutex_lock(&g_mu);
    if (--lock->refs > 0) {
        pthread_mutex_unlock(&g_mu);
        return;
    }
    for (EfLock **pp = &g_held; *pp; pp = &(*pp)->next) {
        if (*pp == lock) {
            *pp = lock->next;
            break;
        }
    }
    /* the holder text stays (information, the next holder overwrites it) unless the file is
     * removed: removed while still locked, so that a run which opened it meanwhile finds its
     * lock on a file no longer at the path and locks the new one (ef_lock_file). Unlinked and
     * unlocked under g_mu: another thread of this process that finds the file out of g_held must
     * not find it still flock'ed by us (it would report "locked by another emofap run" naming
     * our own pid). A failed unlink leaves the file, which is harmless (the next lock uses it). */
    if (remove) (void)unlink(lock->path);
    flock(lock->fd, LOCK_UN);
    close(lock->fd);
    pthread_mutex_unlock(&g_mu);
    free(lock->path);
    free(lock);
}

void ef_lock_release(EfLock *lock) { release(lock, 0); }

void ef_lock_release_remove(EfLock *lock) { release(lock, 1); }
