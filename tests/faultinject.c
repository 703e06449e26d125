/* faultinject: an LD_PRELOAD shim that makes the Nth file-system call of a kind fail, so that
 * tests can check what a command leaves behind on a full disk or an I/O error.
 *
 * Configured by environment variables (read once, at load):
 *   EF_FI_OPS    comma list of the calls counted: write, fsync, rename, close, mkdir, unlink,
 *                lstat ("write" also counts fflush/fwrite, "close" also fclose, "fsync" also
 *                fdatasync, "rename" also renameat/renameat2, "lstat" also lstat64). Default:
 *                write,fsync,rename,close.
 *   EF_FI_PATH   fnmatch(3) pattern; only calls on a path that matches it (the fd's path via
 *                /proc/self/fd, either name of a rename) are counted. Default "*". Calls on
 *                anything that is not a regular file or folder (pipes, terminals) never count.
 *   EF_FI_NTH    fail the Nth counted call (1-based); 0 or unset: fail nothing (count only).
 *   EF_FI_STICKY 1: also fail every counted call after the Nth (a disk that stays full).
 *   EF_FI_ERRNO  EIO (default), ENOSPC, or (for lstat's other failures) EACCES, ENOTDIR, ELOOP,
 *                ENOMEM.
 *   EF_FI_COUNT  a file the shim writes the number of counted calls to at exit, so a test
 *                can run once to count and then fail each call in turn.
 *   EF_FI_VERBOSE 1: say on stderr which call was failed.
 *   EF_FI_DELAY_US sleep this long before every counted call (a slow disk: spreads a kill -9
 *                at a random time evenly over the calls, swaps included).
 *   EF_FI_KILL   1: instead of failing the Nth counted call, kill the process with SIGKILL just
 *                before it is made (a power cut or kill -9 at exactly that step; with a clean
 *                count first, every step of a writer can be hit in turn).
 * A failed call does nothing and returns -1 (EOF for stdio) with errno set, except close and
 * fclose, which do close the descriptor (as the kernel does) and then report the error.
 *
 * Only the public entry points can be interposed: glibc's stdio flushes through internal
 * calls, so a buffer flushed implicitly inside fprintf is not seen; fflush/fclose are. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <fnmatch.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

enum { OP_WRITE = 1, OP_FSYNC = 2, OP_RENAME = 4, OP_CLOSE = 8, OP_MKDIR = 16, OP_UNLINK = 32, OP_LSTAT = 64 };

/* the errno values EF_FI_ERRNO can name */
static const struct {
    const char *name;
    int value;
} k_errnos[] = {{"EIO", EIO}, {"ENOSPC", ENOSPC}, {"EACCES", EACCES}, {"ENOTDIR", ENOTDIR}, {"ELOOP", ELOOP}, {"ENOMEM", ENOMEM}};

static int g_ops = OP_WRITE | OP_FSYNC | OP_RENAME | OP_CLOSE;
static char g_pattern[1024] = "*";
static long g_nth;
static int g_sticky;
static int g_errno = EIO;
static int g_verbose;
static long g_delay_us;
static int g_kill;
static char g_count_file[1024];
static long g_count;
static int g_ready;

static ssize_t (*real_write)(int, const void *, size_t);
static int (*real_fsync)(int);
static int (*real_fdatasync)(int);
static int (*real_rename)(const char *, const char *);
static int (*real_renameat)(int, const char *, int, const char *);
static int (*real_renameat2)(int, const char *, int, const char *, unsigned);
static int (*real_close)(int);
static int (*real_fclose)(FILE *);
static int (*real_fflush)(FILE *);
static size_t (*real_fwrite)(const void *, size_t, size_t, FILE *);
static int (*real_mkdir)(const char *, mode_t);
static int (*real_unlink)(const char *);
static int (*real_lstat)(const char *, struct stat *);
static int (*real_lstat64)(const char *, struct stat64 *);

#define RESOLVE(name) real_##name = (__typeof__(real_##name))dlsym(RTLD_NEXT, #name)

static void fi_report(void)
{
    if (!g_count_file[0]) return;
    int fd = open(g_count_file, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return;
    char buf[32];
    int n = snprintf(buf, sizeof buf, "%ld\n", g_count);
    if (real_write(fd, buf, (size_t)n) < 0) {
        /* nothing to do: the test sees a missing count */
    }
    real_close(fd);
}

__attribute__((constructor)) static void fi_init(void)
{
    RESOLVE(write);
    RESOLVE(fsync);
    RESOLVE(fdatasync);
    RESOLVE(rename);
    RESOLVE(renameat);
    RESOLVE(renameat2);
    RESOLVE(close);
    RESOLVE(fclose);
    RESOLVE(fflush);
    RESOLVE(fwrite);
    RESOLVE(mkdir);
    RESOLVE(unlink);
    RESOLVE(lstat);
    RESOLVE(lstat64);
    const char *e;
    if ((e = getenv("EF_FI_OPS")) && *e) {
        g_ops = 0;
        if (strstr(e, "write")) g_ops |= OP_WRITE;
        if (strstr(e, "fsync")) g_ops |= OP_FSYNC;
        if (strstr(e, "rename")) g_ops |= OP_RENAME;
        if (strstr(e, "close")) g_ops |= OP_CLOSE;
        if (strstr(e, "mkdir")) g_ops |= OP_MKDIR;
        if (strstr(e, "unlink")) g_ops |= OP_UNLINK;
        if (strstr(e, "lstat")) g_ops |= OP_LSTAT;
    }
    if ((e = getenv("EF_FI_PATH")) && *e) snprintf(g_pattern, sizeof g_pattern, "%s", e);
    if ((e = getenv("EF_FI_NTH"))) g_nth = strtol(e, NULL, 10);
    if ((e = getenv("EF_FI_STICKY"))) g_sticky = atoi(e) != 0;
    if ((e = getenv("EF_FI_ERRNO"))) {
        /* an errno the shim does not know would stay EIO and let a test pass for the wrong reason */
        size_t k = 0;
        while (k < sizeof k_errnos / sizeof k_errnos[0] && strcmp(e, k_errnos[k].name) != 0) k++;
        if (k == sizeof k_errnos / sizeof k_errnos[0]) {
            fprintf(stderr, "faultinject: EF_FI_ERRNO=%s is not one the shim knows (add it to k_errnos)\n", e);
            abort();
        }
        g_errno = k_errnos[k].value;
    }
    if ((e = getenv("EF_FI_VERBOSE"))) g_verbose = atoi(e) != 0;
    if ((e = getenv("EF_FI_DELAY_US"))) g_delay_us = strtol(e, NULL, 10);
    if ((e = getenv("EF_FI_KILL"))) g_kill = atoi(e) != 0;
    if ((e = getenv("EF_FI_COUNT")) && *e) {
        snprintf(g_count_file, sizeof g_count_file, "%s", e);
        atexit(fi_report);
    }
    g_ready = 1;
}

/* Whether fd names a regular file or folder whose path matches the pattern. */
static int fd_matches(int fd)
{
    struct stat st;
    if (fd < 0 || fstat(fd, &st) != 0 || !(S_ISREG(st.st_mode) || S_ISDIR(st.st_mode))) return 0;
    if (strcmp(g_pattern, "*") == 0) return 1;
    char link[64], path[4096];
    snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
    ssize_t n = readlink(link, path, sizeof path - 1);
    if (n < 0) return 0;
    path[n] = '\0';
    return fnmatch(g_pattern, path, 0) == 0;
}

static int path_matches(const char *p) { return p && fnmatch(g_pattern, p, 0) == 0; }

static const char *errno_name(int e)
{
    for (size_t k = 0; k < sizeof k_errnos / sizeof k_errnos[0]; k++)
        if (k_errnos[k].value == e) return k_errnos[k].name;
    return "?";
}

/* Counts one call of kind op that matched; 1 if it must fail. */
static int fi_hit(int op, const char *what, const char *detail)
{
    if (!g_ready || !(g_ops & op)) return 0;
    g_count++;
    if (g_delay_us > 0) {
        struct timespec ts = {g_delay_us / 1000000, (g_delay_us % 1000000) * 1000};
        nanosleep(&ts, NULL);
    }
    int fail = g_nth > 0 && (g_count == g_nth || (g_sticky && g_count > g_nth));
    if (fail && g_kill) {
        if (g_verbose) {
            char buf[600];
            int n = snprintf(buf, sizeof buf, "faultinject: killing before %s #%ld (%s)\n", what, g_count, detail ? detail : "");
            if (n > 0) real_write(2, buf, (size_t)(n < (int)sizeof buf ? n : (int)sizeof buf - 1));
        }
        raise(SIGKILL);
    }
    if (fail && g_verbose) {
        char buf[600];
        int n = snprintf(buf, sizeof buf, "faultinject: failing %s #%ld (%s) with %s\n", what, g_count,
                         detail ? detail : "", errno_name(g_errno));
        if (n > 0) real_write(2, buf, (size_t)(n < (int)sizeof buf ? n : (int)sizeof buf - 1));
    }
    if (fail) errno = g_errno;
    return fail;
}

ssize_t write(int fd, const void *buf, size_t n)
{
    if (!real_write) RESOLVE(write);
    if (g_ready && (g_ops & OP_WRITE) && fd_matches(fd) && fi_hit(OP_WRITE, "write", NULL)) return -1;
    return real_write(fd, buf, n);
}

/* A real failed write sets the stream's error indicator (ferror), which writers check at
 * close; a failure made here must too (glibc's flag; elsewhere only the return value). */
static void set_stream_error(FILE *fp)
{
#ifdef _IO_ERR_SEEN
    fp->_flags |= _IO_ERR_SEEN;
#else
    (void)fp;
#endif
}

size_t fwrite(const void *p, size_t size, size_t n, FILE *fp)
{
    if (!real_fwrite) RESOLVE(fwrite);
    if (g_ready && (g_ops & OP_WRITE) && fd_matches(fileno(fp)) && fi_hit(OP_WRITE, "fwrite", NULL)) {
        set_stream_error(fp);
        return 0;
    }
    return real_fwrite(p, size, n, fp);
}

int fflush(FILE *fp)
{
    if (!real_fflush) RESOLVE(fflush);
    if (fp && g_ready && (g_ops & OP_WRITE) && fd_matches(fileno(fp)) && fi_hit(OP_WRITE, "fflush", NULL)) {
        set_stream_error(fp);
        return EOF;
    }
    return real_fflush(fp);
}

int fsync(int fd)
{
    if (!real_fsync) RESOLVE(fsync);
    if (g_ready && (g_ops & OP_FSYNC) && fd_matches(fd) && fi_hit(OP_FSYNC, "fsync", NULL)) return -1;
    return real_fsync(fd);
}

int fdatasync(int fd)
{
    if (!real_fdatasync) RESOLVE(fdatasync);
    if (g_ready && (g_ops & OP_FSYNC) && fd_matches(fd) && fi_hit(OP_FSYNC, "fdatasync", NULL)) return -1;
    return real_fdatasync(fd);
}

int close(int fd)
{
    if (!real_close) RESOLVE(close);
    int hit = g_ready && (g_ops & OP_CLOSE) && fd_matches(fd) && fi_hit(OP_CLOSE, "close", NULL);
    int rc = real_close(fd);
    if (hit) {
        errno = g_errno;
        return -1;
    }
    return rc;
}

int fclose(FILE *fp)
{
    if (!real_fclose) RESOLVE(fclose);
    int hit = fp && g_ready && (g_ops & OP_CLOSE) && fd_matches(fileno(fp)) && fi_hit(OP_CLOSE, "fclose", NULL);
    int rc = real_fclose(fp);
    if (hit) {
        errno = g_errno;
        return EOF;
    }
    return rc;
}

int rename(const char *a, const char *b)
{
    if (!real_rename) RESOLVE(rename);
    if (g_ready && (g_ops & OP_RENAME) && (path_matches(a) || path_matches(b)) && fi_hit(OP_RENAME, "rename", b)) return -1;
    return real_rename(a, b);
}

int renameat(int da, const char *a, int db, const char *b)
{
    if (!real_renameat) RESOLVE(renameat);
    if (g_ready && (g_ops & OP_RENAME) && (path_matches(a) || path_matches(b)) && fi_hit(OP_RENAME, "renameat", b)) return -1;
    return real_renameat(da, a, db, b);
}

int renameat2(int da, const char *a, int db, const char *b, unsigned flags)
{
    if (!real_renameat2) RESOLVE(renameat2);
    if (g_ready && (g_ops & OP_RENAME) && (path_matches(a) || path_matches(b)) && fi_hit(OP_RENAME, "renameat2", b)) return -1;
    return real_renameat2(da, a, db, b, flags);
}

int mkdir(const char *p, mode_t mode)
{
    if (!real_mkdir) RESOLVE(mkdir);
    if (g_ready && (g_ops & OP_MKDIR) && path_matches(p) && fi_hit(OP_MKDIR, "mkdir", p)) return -1;
    return real_mkdir(p, mode);
}

int unlink(const char *p)
{
    if (!real_unlink) RESOLVE(unlink);
    if (g_ready && (g_ops & OP_UNLINK) && path_matches(p) && fi_hit(OP_UNLINK, "unlink", p)) return -1;
    return real_unlink(p);
}

/* glibc >= 2.33 exports lstat and lstat64 as functions (before: inline wrappers of __lxstat, which
 * this shim does not see); a program built with _FILE_OFFSET_BITS=64 calls lstat64. */
int lstat(const char *p, struct stat *st)
{
    if (!real_lstat) RESOLVE(lstat);
    if (g_ready && (g_ops & OP_LSTAT) && path_matches(p) && fi_hit(OP_LSTAT, "lstat", p)) return -1;
    return real_lstat(p, st);
}

int lstat64(const char *p, struct stat64 *st)
{
    if (!real_lstat64) RESOLVE(lstat64);
    if (g_ready && (g_ops & OP_LSTAT) && path_matches(p) && fi_hit(OP_LSTAT, "lstat64", p)) return -1;
    return real_lstat64(p, st);
}
