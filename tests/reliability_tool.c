/* reliability_tool: a small real process for tests/test_reliability.c, so that fault
 * injection (LD_PRELOAD), kill -9 and lock contention act on a separate process.
 *   reliability_tool commit DIR GEN NFILES   replace DIR (ef_txn) with NFILES files f%03d.dat
 *                                            holding "gen GEN file i" lines (owned: *.dat)
 *   reliability_tool naive DIR GEN NFILES    the same files written one by one into DIR, removing
 *                                            those written on failure (train -o before ef_txn:
 *                                            the test shows the fault loop catches it)
 *   reliability_tool lock DIR SECONDS        hold DIR/.lock for SECONDS, saying "locked" on stdout
 *   reliability_tool atomic PATH TEXT        ef_write_file_atomic(PATH, TEXT)
 *   reliability_tool recover DIR             ef_txn_recover(DIR): what the next commit into DIR
 *                                            does first (roll back, forward, or restore)
 *   reliability_imgtool image PATH W H V     ef_image_write of a W x H gray image of value V
 *                                            (the same file built with EF_RT_IMAGE, ef_core)
 * Exit codes as emofap's: 0, 2 (input / busy / i/o), 1 (internal); the message on stderr. */
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/lock.h"
#include "core/txn.h"
#ifdef EF_RT_IMAGE
#include "core/image.h"
#endif

static int fail(int rc)
{
    fprintf(stderr, "reliability_tool: %s\n", ef_error_message());
    return ef_error_exit_code(rc);
}

static int cmd_commit(const char *dir, int gen, int nfiles)
{
    static const char *const owned[] = {"*.dat", NULL};
    EfTxn *t = ef_txn_begin(dir, owned);
    if (!t) return fail(ef_error_code());
    printf("begun\n"); /* for the kill -9 test: the commit's own work starts now */
    fflush(stdout);
    int rc = 0;
    char *buf = malloc(64 * 100);
    if (!buf) return 1;
    for (int i = 0; i < nfiles && rc == 0; i++) {
        char name[32], p[4096];
        size_t len = 0;
        for (int k = 0; k < 100; k++) len += (size_t)sprintf(buf + len, "gen %d file %d line %d\n", gen, i, k);
        snprintf(name, sizeof name, "f%03d.dat", i);
        if ((rc = ef_txn_path(t, name, p, sizeof p)) == 0) rc = ef_write_file_atomic(p, buf, len);
    }
    free(buf);
    if (rc != 0) {
        ef_txn_abort(t);
        return fail(rc);
    }
    if ((rc = ef_txn_commit(t)) != 0) return fail(rc);
    return 0;
}

static int cmd_naive(const char *dir, int gen, int nfiles)
{
    char buf[64 * 100], p[4096];
    int rc = ef_mkdirs(dir), i;
    for (i = 0; i < nfiles && rc == 0; i++) {
        size_t len = 0;
        for (int k = 0; k < 100; k++) len += (size_t)sprintf(buf + len, "gen %d file %d line %d\n", gen, i, k);
        snprintf(p, sizeof p, "%s/f%03d.dat", dir, i);
        rc = ef_write_file_atomic(p, buf, len);
    }
    if (rc != 0) {
        for (int j = 0; j < i - 1; j++) {
            snprintf(p, sizeof p, "%s/f%03d.dat", dir, j);
            remove(p);
        }
        return fail(rc);
    }
    return 0;
}

static int cmd_lock(const char *dir, int seconds)
{
    EfLock *l = ef_lock_dir(dir);
    if (!l) return fail(ef_error_code());
    printf("locked\n");
    fflush(stdout);
    sleep((unsigned)seconds);
    ef_lock_release(l);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc == 5 && !strcmp(argv[1], "commit")) return cmd_commit(argv[2], atoi(argv[3]), atoi(argv[4]));
    if (argc == 5 && !strcmp(argv[1], "naive")) return cmd_naive(argv[2], atoi(argv[3]), atoi(argv[4]));
    if (argc == 4 && !strcmp(argv[1], "lock")) return cmd_lock(argv[2], atoi(argv[3]));
    if (argc == 3 && !strcmp(argv[1], "recover")) {
        int rc = ef_txn_recover(argv[2], NULL);
        return rc ? fail(rc) : 0;
    }
    if (argc == 4 && !strcmp(argv[1], "atomic")) {
        int rc = ef_write_file_atomic(argv[2], argv[3], strlen(argv[3]));
        return rc ? fail(rc) : 0;
    }
#ifdef EF_RT_IMAGE
    if (argc == 6 && !strcmp(argv[1], "image")) {
        EfImage *img = ef_image_new(atoi(argv[3]), atoi(argv[4]), 1, EF_PIX_U8);
        if (!img) return fail(ef_error_code());
        memset(ef_image_u8(img), atoi(argv[5]), (size_t)atoi(argv[3]) * (size_t)atoi(argv[4]));
        int rc = ef_image_write(argv[2], img);
        ef_image_free(img);
        return rc ? fail(rc) : 0;
    }
#endif
    fprintf(stderr, "usage: reliability_tool commit DIR GEN NFILES | lock DIR SECONDS | atomic PATH TEXT\n");
    return 2;
}
