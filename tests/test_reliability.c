/* Tests of issue 15's mechanisms, one per failure class: all-or-nothing folder commits under
 * injected faults and kill -9 (core/txn.h), locks contended by two real processes
 * (core/lock.h), removal of only what the program wrote, unique temporaries and long paths
 * (core/fsutil.h), the pixel cap against a PNG bomb (core/caps.h, adapters/oiio.cpp),
 * messages that keep their reason (core/error.c), BOM in corpus.tsv, the model variance floor,
 * and the corpus leftovers list and clean. */
#include "tests/testutil.h"

/* test paths are short temporary folders; the fixed buffers are sized for them */
#if defined(__GNUC__) && !defined(__clang__)
#if defined(__GNUC__) && !defined(__clang__) /* clang has no -Wformat-truncation */
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif
#endif

#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <time.h>

#include "core/caps.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/lock.h"
#include "core/obs.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/leftovers.h"
#include "core/txn.h"
#include "tests/faultinject.h"
#include "tests/reltest.h"
#include "tests/testface.h"
#include "trainer/ssdbn.h"

#define TOOL EF_RELIABILITY_TOOL










/* The generation that all nfiles f%03d.dat in dir share, or -1 if they are mixed/missing. */
static int dir_generation(const char *dir, int nfiles)
{
    int gen = -2;
    for (int i = 0; i < nfiles; i++) {
        char p[4096];
        snprintf(p, sizeof p, "%s/f%03d.dat", dir, i);
        char *t = slurp(p);
        if (!t) return -1;
        int g = -1, fi = -1, lines = 0;
        for (char *line = strtok(t, "\n"); line; line = strtok(NULL, "\n")) {
            int a, b, c;
            if (sscanf(line, "gen %d file %d line %d", &a, &b, &c) != 3 || c != lines) {
                free(t);
                return -1;
            }
            if (lines == 0) g = a, fi = b;
            if (a != g || b != fi) {
                free(t);
                return -1;
            }
            lines++;
        }
        free(t);
        if (lines != 100 || fi != i) return -1;
        if (gen == -2) gen = g;
        else if (gen != g) return -1;
    }
    return gen;
}

/* A folder committed at generation 0 with NF files plus things the program did not write. */
#define NF 6
static const char *make_committed(const char *tag, char *parent, char *dir)
{
    /* on tmpfs when there is one: fsync costs ~nothing there, so the loops stay short
     * (kill -9 does not lose the page cache, and the shim fakes the disk errors) */
    const char *old = getenv("TMPDIR");
    char *saved = old ? strdup(old) : NULL;
    if (ef_is_dir("/dev/shm") && access("/dev/shm", W_OK) == 0) setenv("TMPDIR", "/dev/shm", 1);
    snprintf(parent, 512, "%s", ef_test_tmpdir(tag));
    if (saved) setenv("TMPDIR", saved, 1);
    else unsetenv("TMPDIR");
    free(saved);
    snprintf(dir, 600, "%s/models", parent);
    const char *argv[] = {TOOL, "commit", dir, "0", "6", NULL};
    char err[2048];
    assert_int_equal(ef_fi_run(argv, NULL, err, sizeof err), 0);
    write_at(dir, "notes.txt", "hand-written notes\n");
    mkdir_p(dir);
    char sub[700];
    snprintf(sub, sizeof sub, "%s/hand", dir);
    mkdir_p(sub);
    write_at(sub, "corrected.pts", "version: 1\n");
    return dir;
}

/* ================================================================ fault injection ===== */

/* The shim counts and fails what it is told to: a clean count, then each call in turn. */
static void test_shim_atomic_write(void **state)
{
    (void)state;
    char path[600];
    const char *tmp = ef_test_tmpfile("fi-atomic", "out.txt", path, sizeof path);
    ef_test_write(path, "old\n");
    const char *argv[] = {TOOL, "atomic", path, "new contents\n", NULL};
    const char *env0[] = {"EF_FI_PATH=*", NULL};
    long n = ef_fi_count(argv, env0);
    assert_true(n >= 3); /* fflush/fwrite, fsync, fclose, rename at least */
    int failed = 0;
    for (long k = 1; k <= n; k++) {
        ef_test_write(path, "old\n");
        char nth[32], err[2048];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {nth, "EF_FI_ERRNO=ENOSPC", NULL};
        int st = ef_fi_run(argv, env, err, sizeof err);
        char *t = slurp(path);
        assert_non_null(t);
        if (st != 0) {
            failed++;
            assert_int_equal(st, 2);
            assert_non_null(strstr(err, path)); /* names the file */
            assert_string_equal(t, "old\n");    /* nothing replaced */
        } else {
            assert_true(!strcmp(t, "new contents\n") || !strcmp(t, "old\n"));
        }
        free(t);
        assert_int_equal(count_leftovers(tmp), 0); /* no temporary left behind */
    }
    /* every call before the rename is fatal; the folder fsync after it is not */
    assert_true(failed >= 3);
    ef_remove_tree(tmp);
}

/* The image writer checks close and fsync: failing any call of a PNG write leaves the
 * previous file byte-identical (exit 2), never an empty or truncated PNG with exit 0. */
static void test_image_write_faults(void **state)
{
    (void)state;
    char path[600];
    const char *tmp = ef_test_tmpfile("fi-image", "frame.png", path, sizeof path);
    const char *first[] = {EF_RELIABILITY_IMGTOOL, "image", path, "8", "8", "10", NULL};
    assert_int_equal(ef_fi_run(first, NULL, NULL, 0), 0);
    char *old = slurp(path);
    size_t oldlen = 0;
    free(ef_read_file(path, 1 << 20, &oldlen));
    const char *argv[] = {EF_RELIABILITY_IMGTOOL, "image", path, "64", "64", "200", NULL};
    char pat[700];
    snprintf(pat, sizeof pat, "EF_FI_PATH=%s/*", tmp);
    const char *env0[] = {pat, NULL};
    long n = ef_fi_count(argv, env0);
    assert_true(n >= 3);
    int failed = 0;
    for (long k = 1; k <= n; k++) {
        const char *again[] = {EF_RELIABILITY_IMGTOOL, "image", path, "8", "8", "10", NULL};
        assert_int_equal(ef_fi_run(again, NULL, NULL, 0), 0);
        char nth[32], err[2048];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {pat, nth, "EF_FI_ERRNO=ENOSPC", NULL};
        int st = ef_fi_run(argv, env, err, sizeof err);
        EfImage *img = ef_image_read(path, 1);
        assert_non_null(img);
        if (st != 0) {
            failed++;
            assert_int_equal(st, 2);
            assert_non_null(strstr(err, "frame.png"));
            assert_int_equal(img->width, 8);
            size_t len = 0;
            char *now = ef_read_file(path, 1 << 20, &len);
            assert_true(len == oldlen && memcmp(now, old, len) == 0);
            free(now);
        } else {
            assert_int_equal(img->width, 64);
            assert_int_equal(ef_image_u8(img)[64 * 64 - 1], 200);
        }
        ef_image_free(img);
        assert_int_equal(count_leftovers(tmp), 0);
    }
    fprintf(stderr, "PNG write: %ld counted calls, %d failed with exit 2 and the old file intact\n", n, failed);
    assert_true(failed >= 2);
    free(old);
    ef_remove_tree(tmp);
}

/* ================================================================ all-or-nothing ===== */

/* Failing each write/fsync/rename/close of a commit in turn (once, and a disk that stays full)
 * leaves the previous folder byte-identical, or the complete new one; never a mix, never a
 * lost hand-made file, never a leftover after recovery. */
static void test_txn_fault_each_call(void **state)
{
    (void)state;
    char parent[512], dir[600];
    make_committed("txn-fault", parent, dir);
    char gen_s[16];
    const char *argv[] = {TOOL, "commit", dir, gen_s, "6", NULL};
    snprintf(gen_s, sizeof gen_s, "1");
    char pat[700];
    snprintf(pat, sizeof pat, "EF_FI_PATH=%s*", parent);
    const char *env0[] = {pat, NULL};
    long n = ef_fi_count(argv, env0);
    /* the count run committed generation 1 */
    assert_int_equal(dir_generation(dir, NF), 1);
    assert_true(n > 2 * NF);
    int gen = 1, before_swap = 0, after_swap = 0;
    /* pass 0: each call once; 1: a disk that stays broken from every 5th call on; 2: renames
     * only, sticky (the swap's second rename and the rename back both fail) */
    const char *renames_only[] = {pat, "EF_FI_OPS=rename", NULL};
    snprintf(gen_s, sizeof gen_s, "%d", gen + 1);
    long n_ren = ef_fi_count(argv, renames_only);
    gen++; /* that count run committed too */
    assert_int_equal(dir_generation(dir, NF), gen);
    assert_true(n_ren >= NF + 2);
    for (int pass = 0; pass < 3; pass++) {
        int sticky = pass > 0;
        long nk = pass == 2 ? n_ren : n;
        for (long k = 1; k <= nk; k += pass == 1 ? 5 : 1) {
            char *before = snapshot(dir);
            snprintf(gen_s, sizeof gen_s, "%d", gen + 1);
            char nth[32], err[4096];
            snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
            const char *env[] = {pat, nth, sticky ? "EF_FI_STICKY=1" : "EF_FI_STICKY=0",
                                 pass == 2 ? "EF_FI_OPS=rename" : "EF_FI_OPS=write,fsync,rename,close", "EF_FI_ERRNO=EIO", NULL};
            int st = ef_fi_run(argv, env, err, sizeof err);
            if (st != 0) assert_int_equal(st, 2);
            if (st != 0 && !strstr(err, "committed")) {
                /* failed before the swap: byte-identical previous state, nothing left over
                 * (when even the rename back failed, the message says so and the recovery
                 * restores it) */
                if (strstr(err, "restored by the next run")) assert_int_equal(ef_txn_recover(dir, NULL), 0);
                char *after = snapshot(dir);
                if (strcmp(before, after) != 0) fprintf(stderr, "k=%ld pass=%d: %s\n", k, pass, err);
                assert_string_equal(before, after);
                free(after);
                assert_int_equal(count_leftovers(parent), 0);
                before_swap++;
            } else {
                /* committed (maybe with a failed merge, finished by the recovery) */
                EfTxnReport rep;
                assert_int_equal(ef_txn_recover(dir, &rep), 0);
                gen++;
                after_swap++;
            }
            assert_int_equal(dir_generation(dir, NF), gen);
            char p[700];
            snprintf(p, sizeof p, "%s/notes.txt", dir);
            char *t = slurp(p);
            assert_non_null(t);
            assert_string_equal(t, "hand-written notes\n");
            free(t);
            snprintf(p, sizeof p, "%s/hand/corrected.pts", dir);
            assert_true(ef_is_file(p));
            assert_int_equal(count_leftovers(parent), 0);
            free(before);
        }
    }
    fprintf(stderr, "txn faults: %ld counted calls, %d failed before the swap, %d committed\n", n, before_swap, after_swap);
    assert_true(before_swap > 2 * NF);
    ef_remove_tree(parent);
}

/* The same fault loop catches the class in the naive way of writing several files (one by one,
 * removing on failure what this run wrote: train -o before ef_txn): previous files are lost. */
static void test_fault_loop_catches_naive_writes(void **state)
{
    (void)state;
    char parent[512], dir[600];
    make_committed("naive", parent, dir);
    char gen_s[16] = "1";
    const char *argv[] = {TOOL, "naive", dir, gen_s, "6", NULL};
    char pat[700];
    snprintf(pat, sizeof pat, "EF_FI_PATH=%s*", parent);
    const char *env0[] = {pat, NULL};
    long n = ef_fi_count(argv, env0);
    assert_true(n > NF);
    int gen = 1, broken = 0;
    for (long k = 1; k <= n; k++) {
        snprintf(gen_s, sizeof gen_s, "%d", gen + 1);
        char nth[32];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {pat, nth, NULL};
        int st = ef_fi_run(argv, env, NULL, 0);
        int g = dir_generation(dir, NF);
        if (st == 0) gen++;
        else if (g != gen) broken++; /* a failed run changed or destroyed the previous state */
        /* back to a complete generation for the next round */
        const char *fix[] = {TOOL, "naive", dir, gen_s, "6", NULL};
        assert_int_equal(ef_fi_run(fix, NULL, NULL, 0), 0);
        gen++;
    }
    fprintf(stderr, "naive multi-file write: %d of %ld injected faults left a mixed or lost previous state\n", broken, n);
    assert_true(broken > 0);
    ef_remove_tree(parent);
}

/* kill -9 at random points of a commit, a few dozen times: after recovery the folder is the
 * previous or the new generation, complete, with the hand-made files, and nothing left over. */
static void test_txn_kill9(void **state)
{
    (void)state;
    char parent[512], dir[600];
    make_committed("txn-kill", parent, dir);
    char gen_s[16];
    const char *argv[] = {TOOL, "commit", dir, gen_s, "6", NULL};
    /* a slow disk (1 ms per file-system call) so that a kill at a uniformly random time of
     * the commit's own work lands between any two of its calls, the renames included */
    const char *env[] = {"EF_FI_NTH=0", "EF_FI_DELAY_US=1000", NULL};
    int pfd[2];
    char line[16];
    /* duration of one clean commit, from "begun" to its exit */
    snprintf(gen_s, sizeof gen_s, "1");
    assert_int_equal(pipe(pfd), 0);
    pid_t pid = ef_fi_spawn(argv, env, "/dev/null", pfd[1]);
    close(pfd[1]);
    assert_true(read(pfd[0], line, sizeof line) > 0);
    double t0 = now_s();
    assert_int_equal(ef_fi_wait(pid), 0);
    double dur = now_s() - t0;
    close(pfd[0]);
    int gen = 1, killed = 0, finished = 0, forward = 0, back = 0;
    srand(12345);
    double start = now_s();
    for (int it = 0; it < 32 && now_s() - start < 6.0; it++) {
        snprintf(gen_s, sizeof gen_s, "%d", gen + 1);
        assert_int_equal(pipe(pfd), 0);
        pid = ef_fi_spawn(argv, env, "/dev/null", pfd[1]);
        assert_true(pid > 0);
        close(pfd[1]);
        assert_true(read(pfd[0], line, sizeof line) > 0);
        close(pfd[0]);
        /* every other kill in the last 40 %: the swap and the merge */
        double u = (double)rand() / RAND_MAX;
        useconds_t us = (useconds_t)((it % 2 ? u * 1.1 : 0.6 + u * 0.5) * dur * 1e6);
        usleep(us);
        kill(pid, SIGKILL);
        int st = ef_fi_wait(pid);
        if (st == 128 + SIGKILL) killed++;
        else {
            assert_int_equal(st, 0);
            finished++;
        }
        EfTxnReport rep;
        assert_int_equal(ef_txn_recover(dir, &rep), 0);
        forward += rep.rolled_forward;
        back += rep.rolled_back + rep.restored;
        int g = dir_generation(dir, NF);
        assert_true(g == gen || g == gen + 1);
        gen = g;
        char p[700];
        snprintf(p, sizeof p, "%s/notes.txt", dir);
        assert_true(ef_is_file(p));
        snprintf(p, sizeof p, "%s/hand/corrected.pts", dir);
        assert_true(ef_is_file(p));
        assert_int_equal(count_leftovers(parent), 0);
    }
    fprintf(stderr, "kill -9: %d killed, %d finished; recovery rolled %d forward, %d back (one commit %.1f ms)\n", killed,
            finished, forward, back, dur * 1e3);
    assert_true(killed > 0 && back > 0);
    ef_remove_tree(parent);
}

/* Stale files the program owns go; files it does not own stay; a name that changes kind is
 * kept as a visible backup; a second commit of the same folder waits for the first's lock. */
static void test_txn_merge_rules(void **state)
{
    (void)state;
    char dir[600];
    const char *tmp = ef_test_tmpfile("txn-merge", "lm", dir, sizeof dir);
    const char *owned[] = {"*.pts", NULL};
    /* the first generation, committed by the program (so its manifest proves what it wrote) */
    EfTxn *t = ef_txn_begin(dir, owned);
    assert_non_null(t);
    write_at(ef_txn_dir(t), "000001.pts", "old 1");
    write_at(ef_txn_dir(t), "000002.pts", "old 2 (stale)");
    write_at(ef_txn_dir(t), "000004.pts", "old 4");
    char sub[700];
    snprintf(sub, sizeof sub, "%s/kind", ef_txn_dir(t));
    mkdir_p(sub);
    write_at(sub, "x", "a folder that becomes a file");
    assert_int_equal(ef_txn_commit(t), 0);
    /* then the user's own files: a note, a hand-made .pts, and an edit of the program's */
    write_at(dir, "README", "mine");
    write_at(dir, "000003.pts", "hand-made");
    write_at(dir, "000004.pts", "edited by hand");
    t = ef_txn_begin(dir, owned);
    assert_non_null(t);
    /* the same folder cannot be committed twice at once (same process: the lock is counted,
     * so check the lock file's holder text instead) */
    char lockp[700], holder[512];
    snprintf(lockp, sizeof lockp, "%s/.lm.lock", tmp);
    ef_lock_holder(lockp, holder, sizeof holder);
    char pidtxt[32];
    snprintf(pidtxt, sizeof pidtxt, "pid %ld", (long)getpid());
    assert_non_null(strstr(holder, pidtxt));
    write_at(ef_txn_dir(t), "000001.pts", "new 1");
    write_at(ef_txn_dir(t), "000004.pts", "new 4");
    write_at(ef_txn_dir(t), "kind", "now a file");
    assert_int_equal(ef_txn_commit(t), 0);
    char p[700];
    char *s;
    snprintf(p, sizeof p, "%s/000001.pts", dir);
    assert_string_equal((s = slurp(p)), "new 1");
    free(s);
    snprintf(p, sizeof p, "%s/000002.pts", dir);
    assert_false(ef_is_file(p)); /* stale output the program proves it wrote: removed */
    snprintf(p, sizeof p, "%s/000003.pts", dir);
    assert_string_equal((s = slurp(p)), "hand-made"); /* matches *.pts, but not the program's */
    free(s);
    snprintf(p, sizeof p, "%s/README", dir);
    assert_string_equal((s = slurp(p)), "mine");
    free(s);
    /* the user's edit of 000004.pts and the old folder "kind" went to a dated visible backup */
    DIR *d = opendir(tmp);
    struct dirent *e;
    int backups = 0;
    while ((e = readdir(d)) != NULL)
        if (!strncmp(e->d_name, "lm.backup-", 10)) {
            snprintf(p, sizeof p, "%s/%s/kind/x", tmp, e->d_name);
            assert_true(ef_is_file(p));
            snprintf(p, sizeof p, "%s/%s/000004.pts", tmp, e->d_name);
            assert_string_equal((s = slurp(p)), "edited by hand");
            free(s);
            backups++;
        }
    closedir(d);
    assert_int_equal(backups, 1);
    assert_int_equal(count_leftovers(tmp), 0);
    /* abort leaves the folder alone */
    char *before = snapshot(dir);
    t = ef_txn_begin(dir, owned);
    write_at(ef_txn_dir(t), "000001.pts", "never");
    ef_txn_abort(t);
    char *after = snapshot(dir);
    assert_string_equal(before, after);
    free(before);
    free(after);
    assert_int_equal(count_leftovers(tmp), 0);
    /* a first commit of an absent folder */
    snprintf(p, sizeof p, "%s/fresh", tmp);
    t = ef_txn_begin(p, NULL);
    assert_non_null(t);
    write_at(ef_txn_dir(t), "a", "1");
    assert_int_equal(ef_txn_commit(t), 0);
    snprintf(p, sizeof p, "%s/fresh/a", tmp);
    assert_true(ef_is_file(p));
    /* a name too long to stage beside */
    char longname[700];
    memset(longname, 'n', 250);
    longname[250] = '\0';
    snprintf(p, sizeof p, "%s/%s", tmp, longname);
    assert_null(ef_txn_begin(p, NULL));
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "too long"));
    ef_remove_tree(tmp);
}

/* Two real processes committing the same folder: one may be refused (busy) but the folder is
 * always one complete generation. */
static void test_txn_two_processes(void **state)
{
    (void)state;
    char parent[512], dir[600];
    make_committed("txn-race", parent, dir);
    int busy = 0, ok = 0;
    for (int it = 0; it < 10; it++) {
        char g1[16], g2[16];
        snprintf(g1, sizeof g1, "%d", 100 + it);
        snprintf(g2, sizeof g2, "%d", 200 + it);
        const char *a1[] = {TOOL, "commit", dir, g1, "6", NULL};
        const char *a2[] = {TOOL, "commit", dir, g2, "6", NULL};
        char e1[] = "/tmp/emofap-race1-XXXXXX", e2[] = "/tmp/emofap-race2-XXXXXX";
        close(mkstemp(e1));
        close(mkstemp(e2));
        pid_t p1 = ef_fi_spawn(a1, NULL, e1, -1), p2 = ef_fi_spawn(a2, NULL, e2, -1);
        int s1 = ef_fi_wait(p1), s2 = ef_fi_wait(p2);
        const char *ef[] = {e1, e2};
        int st[] = {s1, s2};
        for (int k = 0; k < 2; k++) {
            if (st[k] == 0) ok++;
            else {
                assert_int_equal(st[k], 2);
                char *m = slurp(ef[k]);
                /* the holder's text may not be written yet in this race: "holder unknown" */
                assert_non_null(strstr(m, "locked by another emofap run"));
                free(m);
                busy++;
            }
            unlink(ef[k]);
        }
        int g = dir_generation(dir, NF);
        assert_true(g == 100 + it || g == 200 + it);
        assert_int_equal(count_leftovers(parent), 0);
    }
    fprintf(stderr, "two committers x10: %d committed, %d refused as busy\n", ok, busy);
    ef_remove_tree(parent);
}

/* ================================================================ locks ===== */

static void test_lock_two_processes(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("lock");
    char dir[600];
    snprintf(dir, sizeof dir, "%s", tmp);
    int pfd[2];
    assert_int_equal(pipe(pfd), 0);
    const char *argv[] = {TOOL, "lock", dir, "20", NULL};
    pid_t holder = ef_fi_spawn(argv, (const char *[]){"EF_FI_NTH=0", NULL}, NULL, pfd[1]);
    close(pfd[1]);
    char buf[16] = "";
    assert_true(read(pfd[0], buf, sizeof buf - 1) > 0);
    assert_non_null(strstr(buf, "locked"));
    /* this process is refused at once, with the holder named */
    double t0 = now_s();
    EfLock *l = ef_lock_dir(dir);
    assert_null(l);
    assert_true(now_s() - t0 < 0.5);
    assert_int_equal(ef_error_code(), EF_ERR_BUSY);
    assert_int_equal(ef_error_exit_code(EF_ERR_BUSY), 2);
    char want[64];
    snprintf(want, sizeof want, "pid %ld", (long)holder);
    assert_non_null(strstr(ef_error_message(), want));
    assert_non_null(strstr(ef_error_message(), "reliability_tool lock"));
    assert_non_null(strstr(ef_error_message(), "started 20"));
    assert_non_null(strstr(ef_error_message(), dir));
    /* and so is a third real process, with exit 2 */
    const char *argv2[] = {TOOL, "lock", dir, "0", NULL};
    char err[2048];
    assert_int_equal(ef_fi_run(argv2, NULL, err, sizeof err), 2);
    assert_non_null(strstr(err, want));
    /* kill -9 the holder: the kernel drops the lock, the stale text blocks nobody */
    kill(holder, SIGKILL);
    ef_fi_wait(holder);
    close(pfd[0]);
    l = ef_lock_dir(dir);
    assert_non_null(l);
    /* re-locking in the same process is counted, not refused */
    EfLock *l2 = ef_lock_dir(dir);
    assert_ptr_equal(l, l2);
    ef_lock_release(l2);
    assert_int_equal(ef_fi_run(argv2, NULL, err, sizeof err), 2); /* still held */
    ef_lock_release(l);
    assert_int_equal(ef_fi_run(argv2, NULL, err, sizeof err), 0);
    /* read-only folder or absent folder: a clear error */
    snprintf(want, sizeof want, "%s/absent", tmp);
    assert_null(ef_lock_dir(want));
    assert_int_equal(ef_error_code(), EF_ERR_NOTFOUND);
    ef_remove_tree(tmp);
}

/* ================================================================ never delete foreign ===== */

static void test_remove_owned(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("owned");
    char lm[600], p[700];
    const char *pats[] = {"*.pts", "*/*.pts", NULL};
    snprintf(lm, sizeof lm, "%s/landmarks", tmp);
    mkdir_p(lm);
    write_at(lm, "000001.pts", "x");
    write_at(lm, "000002.pts", "x");
    snprintf(p, sizeof p, "%s/sub", lm);
    mkdir_p(p);
    write_at(p, "a.pts", "x");
    assert_int_equal(ef_remove_owned(lm, pats), 0);
    assert_false(ef_is_dir(lm));
    /* a foreign file anywhere: refused, nothing removed */
    mkdir_p(lm);
    write_at(lm, "000001.pts", "x");
    snprintf(p, sizeof p, "%s/sub", lm);
    mkdir_p(p);
    write_at(p, "notes.txt", "mine");
    char *before = snapshot(lm);
    assert_int_equal(ef_remove_owned(lm, pats), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "notes.txt"));
    assert_non_null(strstr(ef_error_message(), "did not write"));
    char *after = snapshot(lm);
    assert_string_equal(before, after);
    free(before);
    free(after);
    /* a symlink is not a file the program wrote */
    snprintf(p, sizeof p, "%s/sub/notes.txt", lm);
    unlink(p);
    snprintf(p, sizeof p, "%s/link.pts", lm);
    assert_int_equal(symlink("/etc/passwd", p), 0);
    assert_int_equal(ef_remove_owned(lm, pats), EF_ERR_USAGE);
    assert_true(ef_is_dir(lm));
    /* absent: nothing to do */
    snprintf(p, sizeof p, "%s/none", tmp);
    assert_int_equal(ef_remove_owned(p, pats), 0);
    ef_remove_tree(tmp);
}

/* ================================================================ temporaries ===== */

static int count_prefix(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) != NULL) n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    if (d) closedir(d);
    return n;
}

static void test_atomic_temp_names(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("tmpname");
    char dir[600], p[PATH_MAX + 64];
    snprintf(dir, sizeof dir, "%s/a/b", tmp);
    mkdir_p(dir);
    snprintf(p, sizeof p, "%s/out.txt", dir);
    /* two writers of one target in one process: two distinct hidden temporaries beside it */
    EfAtomicFile *f1 = ef_atomic_open(p), *f2 = ef_atomic_open(p);
    assert_non_null(f1);
    assert_non_null(f2);
    char pre[64];
    snprintf(pre, sizeof pre, ".out.txt.tmp-%ld-", (long)getpid());
    assert_int_equal(count_prefix(dir, pre), 2);
    fputs("one", ef_atomic_stream(f1));
    fputs("two", ef_atomic_stream(f2));
    assert_int_equal(ef_atomic_commit(f1), 0);
    assert_int_equal(ef_atomic_commit(f2), 0);
    char *s = slurp(p);
    assert_string_equal(s, "two");
    free(s);
    assert_int_equal(count_prefix(dir, "."), 2); /* only . and .. */
    /* a 250-byte name: the temporary's name is shortened, still beside the target */
    char name[300];
    memset(name, 'x', 250);
    name[250] = '\0';
    snprintf(p, sizeof p, "%s/%s", dir, name);
    assert_int_equal(ef_write_file_atomic(p, "long", 4), 0);
    assert_true(ef_is_file(p));
    assert_int_equal(count_prefix(dir, "."), 2);
    /* over-long name or path: a clear error, and nothing written in any ancestor */
    memset(name, 'y', 256);
    name[256] = '\0';
    snprintf(p, sizeof p, "%s/%s", dir, name);
    assert_int_equal(ef_write_file_atomic(p, "x", 1), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "longer than 255"));
    size_t n = strlen(dir);
    snprintf(p, sizeof p, "%s", dir);
    while (n < PATH_MAX + 10) {
        p[n++] = '/';
        memset(p + n, 'z', 20);
        n += 20;
        p[n] = '\0';
    }
    assert_int_equal(ef_write_file_atomic(p, "x", 1), EF_ERR_RANGE);
    assert_non_null(strstr(ef_error_message(), "path longer than"));
    snprintf(p, sizeof p, "%s/a", tmp);
    assert_int_equal(count_prefix(p, "."), 2);
    assert_int_equal(count_prefix(tmp, "."), 2);
    ef_remove_tree(tmp);
}

/* ================================================================ pixel cap ===== */

static uint32_t crc32_png(const unsigned char *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

static size_t put_chunk(unsigned char *out, const char *type, const unsigned char *data, uint32_t len)
{
    out[0] = (unsigned char)(len >> 24), out[1] = (unsigned char)(len >> 16), out[2] = (unsigned char)(len >> 8), out[3] = (unsigned char)len;
    memcpy(out + 4, type, 4);
    if (len) memcpy(out + 8, data, len);
    uint32_t c = crc32_png(out + 4, len + 4);
    out[8 + len] = (unsigned char)(c >> 24), out[9 + len] = (unsigned char)(c >> 16), out[10 + len] = (unsigned char)(c >> 8),
    out[11 + len] = (unsigned char)c;
    return 12 + len;
}

/* A valid-looking PNG of a few dozen bytes whose header claims w x h RGB pixels. */
static size_t png_bomb(unsigned char *out, uint32_t w, uint32_t h)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char ihdr[13] = {(unsigned char)(w >> 24), (unsigned char)(w >> 16), (unsigned char)(w >> 8), (unsigned char)w,
                              (unsigned char)(h >> 24), (unsigned char)(h >> 16), (unsigned char)(h >> 8), (unsigned char)h,
                              8, 2, 0, 0, 0};
    /* a zlib stream of one empty stored block (adler32 of nothing = 1) */
    static const unsigned char idat[] = {0x78, 0x01, 0x01, 0x00, 0x00, 0xff, 0xff, 0x00, 0x00, 0x00, 0x01};
    size_t n = 8;
    memcpy(out, sig, 8);
    n += put_chunk(out + n, "IHDR", ihdr, 13);
    n += put_chunk(out + n, "IDAT", idat, sizeof idat);
    n += put_chunk(out + n, "IEND", NULL, 0);
    return n;
}

static void test_pixel_cap_png_bomb(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("bomb");
    char frames[600], bomb[700], corpus[600];
    snprintf(frames, sizeof frames, "%s/frames", tmp);
    mkdir_p(frames);
    snprintf(bomb, sizeof bomb, "%s/000001.png", frames);
    unsigned char buf[128];
    size_t n = png_bomb(buf, 30000, 30000);
    assert_true(n < 100);
    assert_int_equal(ef_write_file_atomic(bomb, buf, n), 0);
    /* the library refuses it before allocating, quickly, naming the file */
    unsetenv("EMOFAP_MAX_PIXELS");
    assert_int_equal(ef_max_pixels(), EF_DEFAULT_MAX_PIXELS);
    double t0 = now_s();
    EfImage *img = ef_image_read(bomb, 3);
    double dt = now_s() - t0;
    assert_null(img);
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    assert_int_equal(ef_error_exit_code(ef_error_code()), 2);
    assert_non_null(strstr(ef_error_message(), bomb));
    assert_non_null(strstr(ef_error_message(), "30000x30000"));
    assert_non_null(strstr(ef_error_message(), "EMOFAP_MAX_PIXELS"));
    fprintf(stderr, "PNG bomb (%zu bytes, 30000x30000) refused in %.1f ms\n", n, dt * 1e3);
    assert_true(dt < 0.5);
    /* 65536^2 as well (the old code ended in bad_alloc) */
    n = png_bomb(buf, 65536, 65536);
    assert_int_equal(ef_write_file_atomic(bomb, buf, n), 0);
    assert_null(ef_image_read(bomb, 1));
    assert_true(ef_error_code() == EF_ERR_RANGE || ef_error_code() == EF_ERR_FORMAT);
    /* the command: import frames refuses it with exit 2, quickly, and writes no corpus */
    n = png_bomb(buf, 30000, 30000);
    assert_int_equal(ef_write_file_atomic(bomb, buf, n), 0);
    snprintf(corpus, sizeof corpus, "%s/corpus", tmp);
    char cmd[2048], err[4096];
    snprintf(cmd, sizeof cmd, "%s import frames %s %s --id S1", EF_EMOFAP_BIN, frames, corpus);
    t0 = now_s();
    int st = ef_test_run(cmd, err, sizeof err);
    dt = now_s() - t0;
    fprintf(stderr, "emofap import frames on the bomb: exit %d in %.2f s: %s", st, dt, err);
    assert_int_equal(st, 2);
    assert_non_null(strstr(err, "000001.png"));
    /* the unfixed command took 6.6 s and 2.8 GB; this is mostly start-up, on a loaded machine */
    assert_true(dt < 15.0);
    assert_false(ef_is_dir(corpus)); /* no partial corpus */
    /* the cap is configurable: a real 20x20 image passes at 400 pixels, not at 399 */
    EfImage *small = ef_image_new(20, 20, 3, EF_PIX_U8);
    char ok[700];
    snprintf(ok, sizeof ok, "%s/small.png", tmp);
    assert_int_equal(ef_image_write(ok, small), 0);
    ef_image_free(small);
    setenv("EMOFAP_MAX_PIXELS", "399", 1);
    assert_null(ef_image_read(ok, 3));
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    setenv("EMOFAP_MAX_PIXELS", "400", 1);
    img = ef_image_read(ok, 3);
    assert_non_null(img);
    ef_image_free(img);
    assert_int_equal(ef_check_pixels("x", 20, 20, 4 * 400 / 400), 0);
    assert_int_equal(ef_check_pixels("x", 20, 20, 5), EF_ERR_RANGE); /* channels count too */
    setenv("EMOFAP_MAX_PIXELS", "garbage", 1);
    assert_int_equal(ef_max_pixels(), EF_DEFAULT_MAX_PIXELS);
    unsetenv("EMOFAP_MAX_PIXELS");
    ef_remove_tree(tmp);
}

/* ================================================================ messages ===== */

static void test_error_keeps_reason(void **state)
{
    (void)state;
    char path[6000];
    memset(path, 'p', sizeof path - 1);
    path[sizeof path - 1] = '\0';
    ef_error_set(EF_ERR_IO, "%s: cannot open: Permission denied", path);
    const char *m = ef_error_message();
    assert_true(strlen(m) < 4096);
    size_t n = strlen(m);
    assert_string_equal(m + n - strlen(": cannot open: Permission denied"), ": cannot open: Permission denied");
    assert_non_null(strstr(m, " ... "));
    assert_true(strncmp(m, "pppp", 4) == 0);
    /* a prefix added on the way up keeps the end too */
    ef_error_prefix("%s", "while importing S1");
    m = ef_error_message();
    assert_true(strncmp(m, "while importing S1: ", 20) == 0);
    assert_non_null(strstr(m, "Permission denied"));
    /* a 2000-byte message is kept whole (the old buffer cut it at 1 KiB) */
    char mid[2001];
    memset(mid, 'q', 2000);
    mid[2000] = '\0';
    ef_error_set(EF_ERR_FORMAT, "%s:3: reason", mid);
    assert_int_equal(strlen(ef_error_message()), 2000 + strlen(":3: reason"));
    ef_error_clear();
}

static void test_corpus_bom(void **state)
{
    (void)state;
    char p[600];
    const char *tmp = ef_test_tmpfile("bom", "corpus.tsv", p, sizeof p);
    ef_test_write(p, "\xEF\xBB\xBFid\temotion\tsplit\tn_frames\nS1\thappy\ttrain\t3\n");
    EfCorpus *c = ef_corpus_open(tmp);
    if (!c) fprintf(stderr, "%s\n", ef_error_message());
    assert_non_null(c);
    assert_int_equal(ef_corpus_count(c), 1);
    ef_corpus_free(c);
    ef_remove_tree(tmp);
}

static void test_model_variance_floor(void **state)
{
    (void)state;
    EfSsdbn *m = ef_ssdbn_new(2, 1, 1, 2, 3, 0, 0);
    assert_non_null(m);
    char *text = NULL;
    size_t len = 0;
    assert_int_equal(ef_ssdbn_to_text(m, &text, &len), 0);
    EfSsdbn *back = NULL;
    assert_int_equal(ef_ssdbn_parse(text, len, "m.ssdbn", &back), 0);
    ef_ssdbn_free(back);
    /* replace the first variance of the first cov line by a denormal */
    char *cov = strstr(text, "\ncov ");
    assert_non_null(cov);
    char *v = cov + 5;
    char *end = strchr(v, ' ');
    char *nl = strchr(v, '\n');
    if (!end || end > nl) end = nl;
    size_t nlen = strlen(text) + 32;
    char *bad = malloc(nlen);
    snprintf(bad, nlen, "%.*s1e-320%s", (int)(v - text), text, end);
    back = NULL;
    assert_int_equal(ef_ssdbn_parse(bad, strlen(bad), "m.ssdbn", &back), EF_ERR_FORMAT);
    assert_null(back);
    assert_non_null(strstr(ef_error_message(), "below the floor"));
    assert_non_null(strstr(ef_error_message(), "m.ssdbn:"));
    free(bad);
    free(text);
    ef_ssdbn_free(m);
}

/* ================================================================ leftovers ===== */

static void test_corpus_leftovers(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("leftovers");
    char c[600], p[800];
    snprintf(c, sizeof c, "%s", tmp);
    ef_test_write(strcat(strcpy(p, c), "/corpus.tsv"), "id\temotion\tsplit\tn_frames\n");
    /* a killed import: a staged new sequence, and the old S2 moved aside while S2 is absent */
    snprintf(p, sizeof p, "%s/seq/.import-abc123/S9/frames", c);
    mkdir_p(p);
    write_at(p, "000001.png", "staged");
    snprintf(p, sizeof p, "%s/seq/.import-abc123/.old-S2/landmarks", c);
    mkdir_p(p);
    write_at(p, "000001.pts", "hand corrected S2");
    /* a killed --force swap of S3 after the new S3 was in place (its row not yet written) */
    snprintf(p, sizeof p, "%s/seq/.import-def456/.old-S3", c);
    mkdir_p(p);
    write_at(p, "notes", "old S3");
    snprintf(p, sizeof p, "%s/seq/S3", c);
    mkdir_p(p);
    write_at(p, "notes", "new S3");
    write_at(p, ".emofap-import", "emofap-import 1\n.import-def456\n");
    /* the import's markers: only its own staging folders are leftovers (core/import_stage.c) */
    snprintf(p, sizeof p, "%s/seq/.import-abc123", c);
    write_at(p, ".emofap-import-stage", "emofap-import-stage 1\n");
    snprintf(p, sizeof p, "%s/seq/.import-def456", c);
    write_at(p, ".emofap-import-stage", "emofap-import-stage 1\n");
    write_at(p, ".emofap-import-rows", "S3\tunknown\ttrain\t1\n");
    /* a txn staging folder and an atomic-write temporary in S1 */
    snprintf(p, sizeof p, "%s/seq/S1/.landmarks.new-1-2/", c);
    mkdir_p(p);
    write_at(p, "000001.pts", "staged");
    snprintf(p, sizeof p, "%s/seq/S1/landmarks", c);
    mkdir_p(p);
    write_at(p, ".000001.pts.tmp-999999999-1-abcdef", "half");
    write_at(p, "000001.pts", "kept");
    char **paths = NULL;
    int n = 0;
    long long bytes = 0;
    assert_int_equal(ef_corpus_leftovers(c, &paths, &n, &bytes), 0);
    for (int i = 0; i < n; i++) fprintf(stderr, "leftover: %s\n", paths[i]);
    assert_int_equal(n, 4);
    assert_true(bytes > 0);
    ef_free_names(paths, n);
    /* a writing run holds the corpus: clean refuses */
    const char *argv[] = {TOOL, "lock", c, "20", NULL};
    int pfd[2];
    assert_int_equal(pipe(pfd), 0);
    pid_t holder = ef_fi_spawn(argv, NULL, NULL, pfd[1]);
    close(pfd[1]);
    char buf[16];
    assert_true(read(pfd[0], buf, sizeof buf) > 0);
    int removed = 0, kept = 0;
    assert_int_equal(ef_corpus_clean_leftovers(c, &removed, &kept), EF_ERR_BUSY);
    kill(holder, SIGKILL);
    ef_fi_wait(holder);
    close(pfd[0]);
    assert_int_equal(ef_corpus_clean_leftovers(c, &removed, &kept), 0);
    fprintf(stderr, "clean: %d removed, %d kept\n", removed, kept);
    assert_int_equal(ef_corpus_leftovers(c, &paths, &n, NULL), 0);
    assert_int_equal(n, 0);
    ef_free_names(paths, n);
    char *s;
    snprintf(p, sizeof p, "%s/seq/S2/landmarks/000001.pts", c);
    assert_string_equal((s = slurp(p)), "hand corrected S2"); /* restored, not hidden */
    free(s);
    /* S3's row never reached corpus.tsv: the import is rolled back. The new S3 leaves (its
     * notes were not written by the import, so they are kept in a dated backup), the old S3
     * comes back */
    snprintf(p, sizeof p, "%s/seq/S3/notes", c);
    assert_string_equal((s = slurp(p)), "old S3");
    free(s);
    snprintf(p, sizeof p, "cd %s && cat backup/S3-*/notes", c);
    FILE *fp = popen(p, "r");
    char got[64] = "";
    assert_non_null(fp);
    if (!fgets(got, sizeof got, fp)) got[0] = '\0';
    pclose(fp);
    assert_string_equal(got, "new S3"); /* kept visible, not deleted */
    snprintf(p, sizeof p, "%s/seq/S1/landmarks/000001.pts", c);
    assert_string_equal((s = slurp(p)), "kept");
    free(s);
    snprintf(p, sizeof p, "%s/seq/S9", c);
    assert_false(ef_is_dir(p));
    ef_remove_tree(tmp);
}


/* ================================================================ the commands, wired ===== */



/* train -o DIR under injected write/fsync/rename faults: DIR is always the old generation
 * (byte-identical, its README kept) or the complete new one, never a mix or less. */
static void test_train_commit_faults(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("wire-train");
    char a[2048], models[700], fresh[700];
    snprintf(models, sizeof models, "%s/models", tmp);
    snprintf(fresh, sizeof fresh, "%s/fresh", tmp);
    snprintf(a, sizeof a, "simulate %s/c --subjects 2 --frames 10:12", tmp);
    assert_int_equal(emofap_sh(a, NULL), 0);
    /* the old generation: 2 states, and a README that is not the program's */
    snprintf(a, sizeof a, "train %s/c -o %s --states 2 --mixtures 1 --iters 2", tmp, models);
    assert_int_equal(emofap_sh(a, NULL), 0);
    write_at(models, "README.txt", "my notes\n");
    char *old = snapshot(models);
    /* the new generation (3 states) made cleanly elsewhere, with the same README */
    snprintf(a, sizeof a, "train %s/c -o %s --states 3 --mixtures 1 --iters 2", tmp, fresh);
    assert_int_equal(emofap_sh(a, NULL), 0);
    write_at(fresh, "README.txt", "my notes\n");
    char *neu = snapshot(fresh);
    assert_string_not_equal(old, neu);
    char cdir[700];
    snprintf(cdir, sizeof cdir, "%s/c", tmp);
    const char *argv[] = {EMOFAP, "train", cdir, "-o", models, "--states", "3", "--mixtures", "1", "--iters", "2", NULL};
    const char *env0[] = {"EF_FI_PATH=*models*", "EF_FI_OPS=write,fsync,rename", NULL};
    char cpath[800];
    snprintf(cpath, sizeof cpath, "%s/copy", tmp);
    long n = 0;
    { /* count on a copy, so that models keeps the old generation */
        snprintf(a, sizeof a, "cp -a %s %s/models.keep", models, tmp);
        assert_int_equal(system(a), 0);
        n = ef_fi_count(argv, env0);
        snprintf(a, sizeof a, "rm -rf %s && mv %s/models.keep %s", models, tmp, models);
        assert_int_equal(system(a), 0);
    }
    assert_true(n > 6);
    int failed = 0, committed = 0;
    const long step = n / 10 > 0 ? n / 10 : 1;
    for (long k = 1; k <= n; k += step) {
        char nth[32];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {"EF_FI_PATH=*models*", "EF_FI_OPS=write,fsync,rename", nth, NULL};
        char err[4096];
        int st = ef_fi_run(argv, env, err, sizeof err);
        /* a failure after the swap is committed, its old entries kept for the next run to merge
         * ("the new files are committed, but merging ... failed"): look after that recovery */
        snprintf(a, sizeof a, "%s recover %s", TOOL, models);
        assert_int_equal(system(a), 0);
        char *now = snapshot(models);
        if (strcmp(now, old) == 0) {
            failed += st != 0;
        } else {
            if (strcmp(now, neu) != 0) fail_msg("fault %ld of %ld: models is neither generation (exit %d: %s)", k, n, st, err);
            committed++;
            /* back to the old generation for the next fault */
            snprintf(a, sizeof a, "train %s/c -o %s --states 2 --mixtures 1 --iters 2", tmp, models);
            assert_int_equal(emofap_sh(a, NULL), 0);
            char *again = snapshot(models);
            assert_string_equal(again, old);
            free(again);
        }
        assert_int_equal(count_leftovers(tmp), 0);
        free(now);
    }
    assert_true(failed > 0);
    free(old);
    free(neu);
    ef_remove_tree(tmp);
}



/* track: two real runs on one sequence (one refused: locked; the other writes every points
 * file); a tracked sequence is skipped and the others tracked; a landmarks/ folder without
 * .pts keeps its other files; a failed --force commit leaves landmarks/ byte-identical. */
static void test_track_wired(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("wire-track");
    char c[700], a[4096], lm1[800], lm2[800];
    make_video_corpus(tmp, c, sizeof c);
    snprintf(lm1, sizeof lm1, "%s/seq/S1/landmarks", c);
    snprintf(lm2, sizeof lm2, "%s/seq/S2/landmarks", c);
    /* 1. two processes: A (slowed) holds S1's lock; B started then is refused */
    const char *argv[] = {EMOFAP, "track", c, "--seq", "S1", NULL};
    char errA[800], errB[800], lockf[800];
    snprintf(errA, sizeof errA, "%s/a.err", tmp);
    snprintf(errB, sizeof errB, "%s/b.err", tmp);
    snprintf(lockf, sizeof lockf, "%s/seq/S1/.lock", c);
    pid_t pa = ef_fi_spawn(argv, (const char *[]){"EF_FI_DELAY_US=40000", "EF_FI_OPS=write,rename", NULL}, errA, -1);
    char want[64], holder[512] = "";
    snprintf(want, sizeof want, "pid %ld,", (long)pa);
    for (int i = 0; i < 600 && !strstr(holder, want); i++) {
        usleep(20000);
        ef_lock_holder(lockf, holder, sizeof holder);
    }
    assert_non_null(strstr(holder, want));
    int sb = ef_fi_wait(ef_fi_spawn(argv, (const char *[]){"EF_FI_NTH=0", NULL}, errB, -1));
    int sa = ef_fi_wait(pa);
    char *eb = slurp(errB), *ea = slurp(errA);
    if (sa != 0 || sb != 2 || !strstr(eb, "locked by another emofap run"))
        fail_msg("A exit %d (%s), B exit %d (%s)", sa, ea, sb, eb);
    free(ea);
    free(eb);
    assert_int_equal(count_ext(lm1, ".pts"), 12);
    /* 2. S1 tracked: skipped, S2 tracked; S2's landmarks/ holds only a note, which is kept */
    mkdir_p(lm2);
    write_at(lm2, "NOTES.txt", "frame 7: the left eyebrow is occluded\n");
    snprintf(a, sizeof a, "track %s", c);
    if (emofap_sh(a, NULL) != 0) fail_msg("%s", g_werr);
    assert_non_null(strstr(g_werr, "S1: skipped"));
    assert_int_equal(count_ext(lm2, ".pts"), 12);
    char p[900];
    snprintf(p, sizeof p, "%s/NOTES.txt", lm2);
    assert_true(ef_is_file(p));
    /* 3. --force under a failed rename of the commit: landmarks/ byte-identical */
    char *before = snapshot(lm2);
    const char *fargv[] = {EMOFAP, "track", c, "--seq", "S2", "--force", NULL};
    const char *cenv[] = {"EF_FI_PATH=*landmarks*", "EF_FI_OPS=rename", NULL};
    snprintf(a, sizeof a, "cp -a %s %s/lm2.keep", lm2, tmp);
    assert_int_equal(system(a), 0);
    long n = ef_fi_count(fargv, cenv);
    snprintf(a, sizeof a, "rm -rf %s %s/seq/S2/landmarks.bak-* && mv %s/lm2.keep %s", lm2, c, tmp, lm2);
    assert_int_equal(system(a), 0);
    assert_true(n >= 12);
    int refused = 0;
    for (long k = n - 3; k <= n; k++) { /* the staging renames' last ones and the swap */
        if (k < 1) continue;
        char nth[32];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {"EF_FI_PATH=*landmarks*", "EF_FI_OPS=rename", nth, NULL};
        char err[4096];
        int st = ef_fi_run(fargv, env, err, sizeof err);
        char *now = snapshot(lm2);
        if (st != 0) {
            refused++;
            if (strcmp(now, before) != 0 && !strstr(err, "committed"))
                fail_msg("fault %ld of %ld: exit %d (%s) and landmarks/ changed", k, n, st, err);
        }
        free(now);
        snprintf(a, sizeof a, "rm -rf %s/seq/S2/landmarks.bak-*", c);
        assert_int_equal(system(a), 0);
    }
    assert_true(refused > 0);
    free(before);
    ef_remove_tree(tmp);
}



/* fapgen, import and info: a mistyped name deletes nothing; a short trace is refused unless
 * --covered-only; the averaged raters are named; no trace = exit 0; coincident points = exit 2
 * naming the file; unknown emotion refused; leftovers reported and cleaned. */
static void test_names_traces_leftovers(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("wire-names");
    char c[700], a[4096], seq[800], out[800], p[900];
    snprintf(c, sizeof c, "%s/c", tmp);
    snprintf(out, sizeof out, "%s/out.txt", tmp);
    make_fapgen_corpus(c);
    snprintf(seq, sizeof seq, "%s/seq/S1", c);
    snprintf(a, sizeof a, "fapgen %s --seq S1", c);
    if (emofap_sh(a, out) != 0) fail_msg("%s", g_werr);
    char *o = slurp(out);
    assert_non_null(strstr(o, "obs.csv from 2 raters, fuse=ewe lag=auto (none): alice 0.00 s, bob 0.00 s"));
    free(o);
    snprintf(p, sizeof p, "%s/obs.csv", seq);
    char *obs0 = slurp(p);
    assert_non_null(obs0);
    /* a mistyped rater: exit 2, the raters that exist listed, obs.csv untouched */
    snprintf(a, sizeof a, "fapgen %s --rater alcie", c);
    assert_int_equal(emofap_sh(a, NULL), 2);
    assert_non_null(strstr(g_werr, "alice, bob"));
    char *obs1 = slurp(p);
    assert_string_equal(obs0, obs1);
    free(obs1);
    /* a trace covering 6 of 12 frames: refused (file, covered, expected), nothing changed */
    write_trace(seq, "carol", 6, 25);
    snprintf(a, sizeof a, "fapgen %s --seq S1", c);
    assert_int_equal(emofap_sh(a, NULL), 2);
    assert_non_null(strstr(g_werr, "trace.carol.csv"));
    assert_non_null(strstr(g_werr, "covers 6 of the sequence's 12 frames"));
    obs1 = slurp(p);
    assert_string_equal(obs0, obs1);
    free(obs1);
    snprintf(a, sizeof a, "fapgen %s --seq S1 --covered-only", c);
    if (emofap_sh(a, NULL) != 0) fail_msg("%s", g_werr);
    EfObs *ob = NULL;
    assert_int_equal(ef_obs_read(p, &ob), 0);
    assert_int_equal(ob->n, 6);
    ef_obs_free(ob);
    free(obs0);
    /* no trace: faps.fap written, exit 0 with a warning; summary says 0 failed */
    snprintf(a, sizeof a, "fapgen %s --seq S2", c);
    if (emofap_sh(a, out) != 0) fail_msg("%s", g_werr);
    assert_non_null(strstr(g_werr, "obs.csv not written"));
    o = slurp(out);
    assert_non_null(strstr(o, "0 failed"));
    free(o);
    /* all-coincident points: exit 2 naming the file */
    EfShape z;
    for (int k = 0; k < EF_SHAPE_N; k++) z.x[k] = z.y[k] = 5;
    snprintf(p, sizeof p, "%s/seq/S2/landmarks/000005.pts", c);
    assert_int_equal(ef_pts_write(p, &z), 0);
    snprintf(a, sizeof a, "fapgen %s --seq S2", c);
    assert_int_equal(emofap_sh(a, NULL), 2);
    assert_non_null(strstr(g_werr, "000005.pts"));
    /* import: an unknown emotion is refused with the known names; a bad rater name explained */
    snprintf(a, sizeof a, "import video %s/sample_data/video/single_face.mp4 %s --id S3 --emotion hapy", EF_SOURCE_DIR, c);
    assert_int_equal(emofap_sh(a, NULL), 2);
    assert_non_null(strstr(g_werr, "happy"));
    assert_non_null(strstr(g_werr, "contempt"));
    snprintf(p, sizeof p, "%s/seq/S3", c);
    assert_false(ef_is_dir(p));
    snprintf(a, sizeof a, "import carma %s/trace.csv %s --id S1 --rater 'B A D'", tmp, c);
    assert_int_equal(emofap_sh(a, NULL), 2);
    assert_non_null(strstr(g_werr, "'B A D'"));
    assert_null(strstr(g_werr, "is required"));
    /* info: a killed import's staging folder is reported; --clean removes it */
    snprintf(p, sizeof p, "%s/seq/.import-abc123/S9/frames", c);
    mkdir_p(p);
    snprintf(p, sizeof p, "%s/seq/.import-abc123", c);
    write_at(p, ".emofap-import-stage", "emofap-import-stage 1\n"); /* the import's marker */
    snprintf(a, sizeof a, "info %s", c);
    assert_int_equal(emofap_sh(a, NULL), 0);
    assert_non_null(strstr(g_werr, ".import-abc123"));
    snprintf(a, sizeof a, "info %s --clean", c);
    assert_int_equal(emofap_sh(a, NULL), 0);
    snprintf(p, sizeof p, "%s/seq/.import-abc123", c);
    assert_false(ef_is_dir(p));
    snprintf(a, sizeof a, "info %s", c);
    assert_int_equal(emofap_sh(a, NULL), 0);
    assert_null(strstr(g_werr, "leftover"));
    ef_remove_tree(tmp);
}

/* ------------------------------------------------------------------ render (issue 15, rel15b) */




/* render -o DIR (PNG frames) goes through core/txn: under injected write/fsync/rename faults
 * DIR is the old render (byte-identical, a hand-made note kept) or the complete new one; a
 * second render into DIR while one runs exits 2 "locked"; kill -9 leaves the old folder and the
 * next run cleans the staging; --force never replaces a folder render did not write. */
static void test_render_folder_commit(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("rel-render");
    char face[1024], pts[1024], fap_old[800], fap_new[800], out[800], keep[800], fresh[800], a[4096];
    const char *av[16];
    snprintf(fap_old, sizeof fap_old, "%s/old.fap", tmp);
    snprintf(fap_new, sizeof fap_new, "%s/new.fap", tmp);
    snprintf(out, sizeof out, "%s/frames", tmp);
    snprintf(keep, sizeof keep, "%s/frames.keep", tmp);
    snprintf(fresh, sizeof fresh, "%s/fresh", tmp);
    if (!render_argv(av, face, pts, fap_old, out, 0)) {
        fprintf(stderr, "skipping: no shared London face (../shared/data)\n");
        skip();
    }
    write_fap(fap_old, 4, 300);
    write_fap(fap_new, 3, 600);
    /* the old generation: 4 frames and a note that is not the program's */
    assert_int_equal(ef_fi_run(av, (const char *[]){"EF_FI_NTH=0", NULL}, NULL, 0), 0);
    write_at(out, "NOTES.txt", "frame 3 looks odd\n");
    snprintf(a, sizeof a, "cp -a %s %s", out, keep);
    assert_int_equal(system(a), 0);
    /* without --force: refused, nothing touched */
    char err[4096];
    assert_int_equal(ef_fi_run(av, NULL, err, sizeof err), 2);
    assert_non_null(strstr(err, "--force"));
    assert_true(same_tree(out, keep));
    /* the new generation made cleanly elsewhere: 3 frames (the old 000004.png is render's own
     * stale output: removed), plus the note carried over */
    render_argv(av, face, pts, fap_new, fresh, 1);
    assert_int_equal(ef_fi_run(av, NULL, NULL, 0), 0);
    write_at(fresh, "NOTES.txt", "frame 3 looks odd\n");
    render_argv(av, face, pts, fap_new, out, 1);
    const char *env0[] = {"EF_FI_PATH=*frames*", "EF_FI_OPS=write,fsync,rename", NULL};
    const long n = ef_fi_count(av, env0);
    assert_true(n > 8);
    assert_true(same_tree(out, fresh)); /* the counting run committed */
    snprintf(a, sizeof a, "rm -rf %s && cp -a %s %s", out, keep, out);
    assert_int_equal(system(a), 0);
    int failed = 0, committed = 0;
    const long step = n / 12 > 0 ? n / 12 : 1;
    for (long k = 1; k <= n; k += step) {
        char nth[32];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {"EF_FI_PATH=*frames*", "EF_FI_OPS=write,fsync,rename", "EF_FI_ERRNO=ENOSPC", nth, NULL};
        int st = ef_fi_run(av, env, err, sizeof err);
        if (same_tree(out, keep)) {
            if (st == 0) fail_msg("fault %ld of %ld: exit 0 but the folder is the old one", k, n);
            failed++;
        } else {
            if (!same_tree(out, fresh)) fail_msg("fault %ld of %ld: the folder is neither generation (exit %d: %s)", k, n, st, err);
            committed++;
            snprintf(a, sizeof a, "rm -rf %s && cp -a %s %s", out, keep, out);
            assert_int_equal(system(a), 0);
        }
        assert_int_equal(count_leftovers(tmp), 0);
    }
    fprintf(stderr, "render -o DIR: %ld counted calls, %d faults left the old folder, %d committed\n", n, failed, committed);
    assert_true(failed > 0);
    /* two renders into one folder: A (slowed) holds the txn lock, B is refused */
    char errA[800], errB[800], lockf[800];
    snprintf(errA, sizeof errA, "%s/a.err", tmp);
    snprintf(errB, sizeof errB, "%s/b.err", tmp);
    snprintf(lockf, sizeof lockf, "%s/.frames.lock", tmp);
    pid_t pa = ef_fi_spawn(av, (const char *[]){"EF_FI_DELAY_US=100000", "EF_FI_PATH=*frames*", NULL}, errA, -1);
    char want[64], holder[512] = "";
    snprintf(want, sizeof want, "pid %ld,", (long)pa);
    for (int i = 0; i < 600 && !strstr(holder, want); i++) {
        usleep(20000);
        ef_lock_holder(lockf, holder, sizeof holder);
    }
    assert_non_null(strstr(holder, want));
    int sb = ef_fi_wait(ef_fi_spawn(av, (const char *[]){"EF_FI_NTH=0", NULL}, errB, -1));
    /* kill -9 A while it writes: the folder stays the old one */
    kill(pa, SIGKILL);
    int sa = ef_fi_wait(pa);
    char *eb = slurp(errB);
    if (sb != 2 || !strstr(eb, "locked by another emofap run")) fail_msg("B exit %d (%s)", sb, eb);
    free(eb);
    assert_int_equal(sa, 128 + SIGKILL);
    assert_true(same_tree(out, keep));
    /* the next run recovers the killed run's staging folder and commits */
    assert_int_equal(ef_fi_run(av, NULL, err, sizeof err), 0);
    assert_true(same_tree(out, fresh));
    assert_int_equal(count_leftovers(tmp), 0);
    /* --force into a folder render did not write (the user's own 000001.png): refused, kept */
    char mine[800];
    snprintf(mine, sizeof mine, "%s/mine", tmp);
    mkdir_p(mine);
    write_at(mine, "000001.png", "not a render\n");
    render_argv(av, face, pts, fap_new, mine, 1);
    assert_int_equal(ef_fi_run(av, NULL, err, sizeof err), 2);
    assert_non_null(strstr(err, "not a folder written by emofap render"));
    char *t = NULL;
    snprintf(a, sizeof a, "%s/000001.png", mine);
    assert_non_null(t = slurp(a));
    assert_string_equal(t, "not a render\n");
    free(t);
    ef_remove_tree(tmp);
}

/* render to an mp4 on a full disk (the shim fails the video's Nth write with ENOSPC, once or
 * for good): exit non-zero, no truncated video under the final name (an earlier video there
 * stays byte-identical), no temporary left. The video writer reports no write error itself:
 * ef_cv_video_writer_close checks the result (adapters/cv.cpp). */
static void test_video_write_faults(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("rel-video");
    char face[1024], pts[1024], fap[800], out[800], keep[800], a[4096], err[4096];
    const char *av[16];
    snprintf(fap, sizeof fap, "%s/in.fap", tmp);
    snprintf(out, sizeof out, "%s/v.mp4", tmp);
    snprintf(keep, sizeof keep, "%s/keep.bin", tmp);
    if (!render_argv(av, face, pts, fap, out, 1)) { /* --force: v.mp4 exists (issue 21: else refused) */
        fprintf(stderr, "skipping: no shared London face (../shared/data)\n");
        skip();
    }
    write_fap(fap, 8, 400);
    /* the earlier video (a different name's bytes are kept to compare with) */
    write_at(tmp, "v.mp4", "an earlier video\n");
    snprintf(a, sizeof a, "cp %s %s", out, keep);
    assert_int_equal(system(a), 0);
    const char *env0[] = {"EF_FI_PATH=*v.mp4*", "EF_FI_OPS=write", NULL};
    const long n = ef_fi_count(av, env0);
    assert_true(n >= 2); /* the encoder's buffered writes (4 for 8 frames of 675 x 675) */
    snprintf(a, sizeof a, "cp %s %s", keep, out);
    assert_int_equal(system(a), 0);
    int runs = 0;
    for (long k = 1; k <= n; k++)
        for (int sticky = 0; sticky <= 1; sticky++) {
            char nth[32];
            snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
            const char *env[] = {"EF_FI_PATH=*v.mp4*", "EF_FI_OPS=write", "EF_FI_ERRNO=ENOSPC", nth,
                                 sticky ? "EF_FI_STICKY=1" : "EF_FI_STICKY=0", NULL};
            int st = ef_fi_run(av, env, err, sizeof err);
            if (st == 0) fail_msg("write %ld of %ld failed (sticky %d): exit 0", k, n, sticky);
            snprintf(a, sizeof a, "cmp -s %s %s", out, keep);
            if (system(a) != 0) fail_msg("write %ld of %ld failed (sticky %d): %s changed (exit %d: %s)", k, n, sticky, out, st, err);
            assert_int_equal(count_leftovers(tmp), 0);
            runs++;
        }
    fprintf(stderr, "render -o v.mp4: %ld counted writes, %d failing runs: all exit non-zero, the old file intact\n", n, runs);
    /* and a clean run replaces it */
    assert_int_equal(ef_fi_run(av, NULL, err, sizeof err), 0);
    snprintf(a, sizeof a, "cmp -s %s %s", out, keep);
    assert_true(system(a) != 0);
    ef_remove_tree(tmp);
}

/* The audit's gaps (rel15b), one run each under injected faults:
 *  - detect -o DIR wrote the points one by one into DIR: a failed write left a mix of old and
 *    new results. Now one txn: DIR is the old state or the new one; earlier results for other
 *    images and a hand-made note are kept.
 *  - score --confusion --out DIR wrote confusion.csv then confusion.png: a failed second write
 *    left a new csv beside an old png. Now one txn: both old or both new.
 *  - import copied PNG frames with fwrite/fclose and no fsync before the sequence's rename.
 *    Now every staged copy is fsynced (counted by the shim), and a failed fsync is an error
 *    that leaves the corpus without the sequence. */
static void test_audit_detect_score_import(void **state)
{
    (void)state;
    const char *tmp = ef_test_tmpdir("rel-audit");
    const char *data = ef_test_shared_data();
    char a[4096], err[4096], det[800], keep[800], fresh[800], img[3][1024];
    if (!data) {
        fprintf(stderr, "skipping: no shared data\n");
        skip();
    }
    const char *ids[3] = {"001_08", "002_08", "003_08"};
    for (int i = 0; i < 3; i++) snprintf(img[i], sizeof img[i], "%s/faces/frl-london/smiling/%s.jpg", data, ids[i]);
    snprintf(det, sizeof det, "%s/det", tmp);
    snprintf(keep, sizeof keep, "%s/det.keep", tmp);
    snprintf(fresh, sizeof fresh, "%s/det.fresh", tmp);
    /* ---- detect: old = faces 1 and 2 + a note; new = faces 1 and 3 (2 carried over) */
    const char *av0[] = {EMOFAP, "detect", img[0], img[1], "-o", det, NULL};
    assert_int_equal(ef_fi_run(av0, NULL, err, sizeof err), 0);
    write_at(det, "NOTES.txt", "checked by hand\n");
    snprintf(a, sizeof a, "cp -a %s %s && cp -a %s %s", det, keep, det, fresh);
    assert_int_equal(system(a), 0);
    const char *av1[] = {EMOFAP, "detect", img[0], img[2], "-o", det, NULL};
    const char *avf[] = {EMOFAP, "detect", img[0], img[2], "-o", fresh, NULL};
    assert_int_equal(ef_fi_run(avf, NULL, err, sizeof err), 0);
    snprintf(a, sizeof a, "%s/002_08.pts", fresh);
    assert_true(ef_is_file(a)); /* the earlier result for another image is kept */
    const char *env0[] = {"EF_FI_PATH=*det*", "EF_FI_OPS=write,fsync,rename", NULL};
    long n = ef_fi_count(av1, env0);
    assert_true(n >= 6);
    assert_true(same_tree(det, fresh));
    int failed = 0;
    for (long k = 1; k <= n; k += n / 12 > 0 ? n / 12 : 1) {
        snprintf(a, sizeof a, "rm -rf %s && cp -a %s %s", det, keep, det);
        assert_int_equal(system(a), 0);
        char nth[32];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {"EF_FI_PATH=*det*", "EF_FI_OPS=write,fsync,rename", nth, NULL};
        int st = ef_fi_run(av1, env, err, sizeof err);
        if (st != 0 && strstr(err, "committed")) { /* after the swap: the next run finishes the merge */
            assert_int_equal(ef_fi_run(av1, NULL, NULL, 0), 0);
            if (!same_tree(det, fresh)) fail_msg("detect, fault %ld: the recovered folder is not the new state", k);
        } else if (same_tree(det, keep)) failed += st != 0;
        else if (!same_tree(det, fresh)) fail_msg("detect, fault %ld of %ld: neither the old nor the new results (exit %d: %s)", k, n, st, err);
        else if (st != 0 && !strstr(err, "committed")) fail_msg("detect, fault %ld: new results but exit %d (%s)", k, st, err);
        assert_int_equal(count_leftovers(tmp), 0);
    }
    fprintf(stderr, "detect -o DIR: %ld counted calls, %d faults left the old results\n", n, failed);
    assert_true(failed > 0);
    /* ---- score --confusion --out DIR: a corpus and models, old = split train, new = split test */
    char c[800], models[800], out[800], outkeep[800], outfresh[800];
    snprintf(c, sizeof c, "%s/c", tmp);
    snprintf(models, sizeof models, "%s/models", tmp);
    snprintf(out, sizeof out, "%s/conf", tmp);
    snprintf(outkeep, sizeof outkeep, "%s/conf.keep", tmp);
    snprintf(outfresh, sizeof outfresh, "%s/conf.fresh", tmp);
    snprintf(a, sizeof a, "simulate %s --subjects 2 --frames 10:12", c);
    assert_int_equal(emofap_sh(a, NULL), 0);
    snprintf(a, sizeof a, "train %s -o %s --states 2 --mixtures 1 --iters 2", c, models);
    assert_int_equal(emofap_sh(a, NULL), 0);
    snprintf(a, sizeof a, "score --confusion %s %s --split train --out %s", c, models, out);
    if (emofap_sh(a, NULL) != 0) fail_msg("%s", g_werr);
    write_at(out, "README.txt", "mine\n");
    snprintf(a, sizeof a, "cp -a %s %s && cp -a %s %s", out, outkeep, out, outfresh);
    assert_int_equal(system(a), 0);
    snprintf(a, sizeof a, "score --confusion %s %s --split all --out %s", c, models, outfresh);
    assert_int_equal(emofap_sh(a, NULL), 0);
    assert_false(same_tree(outkeep, outfresh));
    const char *sv[] = {EMOFAP, "score", "--confusion", c, models, "--split", "all", "--out", out, NULL};
    const char *senv0[] = {"EF_FI_PATH=*conf*", "EF_FI_OPS=write,fsync,rename", NULL}; /* .conf.new-* too */
    n = ef_fi_count(sv, senv0);
    assert_true(n >= 4);
    assert_true(same_tree(out, outfresh));
    failed = 0;
    for (long k = 1; k <= n; k += n / 10 > 0 ? n / 10 : 1) {
        snprintf(a, sizeof a, "rm -rf %s && cp -a %s %s", out, outkeep, out);
        assert_int_equal(system(a), 0);
        char nth[32];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {"EF_FI_PATH=*conf*", "EF_FI_OPS=write,fsync,rename", nth, NULL};
        int st = ef_fi_run(sv, env, err, sizeof err);
        if (st != 0 && strstr(err, "committed")) { /* after the swap: the next run finishes the merge */
            assert_int_equal(ef_fi_run(sv, NULL, NULL, 0), 0);
            if (!same_tree(out, outfresh)) fail_msg("score, fault %ld: the recovered folder is not the new state", k);
        } else if (same_tree(out, outkeep)) failed += st != 0;
        else if (!same_tree(out, outfresh)) fail_msg("score, fault %ld of %ld: a mix of old and new (exit %d: %s)", k, n, st, err);
        assert_int_equal(count_leftovers(tmp), 0);
    }
    fprintf(stderr, "score --out DIR: %ld counted calls, %d faults left the old files\n", n, failed);
    assert_true(failed > 0);
    /* ---- import frames: every staged PNG copy is fsynced; a failed fsync fails the import */
    char frames[800], ic[800], p[1000];
    snprintf(frames, sizeof frames, "%s/frames-in", tmp);
    snprintf(ic, sizeof ic, "%s/ic", tmp);
    mkdir_p(frames);
    EfImage *im = ef_image_new(48, 40, 3, EF_PIX_U8);
    assert_non_null(im);
    for (int f = 1; f <= 5; f++) {
        memset(ef_image_u8(im), 20 * f, 48 * 40 * 3);
        snprintf(p, sizeof p, "%s/f%d.png", frames, f);
        assert_int_equal(ef_image_write(p, im), 0);
    }
    ef_image_free(im);
    const char *iv[] = {EMOFAP, "import", "frames", frames, ic, "--id", "S1", "--emotion", "happy", NULL};
    const char *ienv0[] = {"EF_FI_PATH=*/.import-*.png*", "EF_FI_OPS=fsync", NULL};
    n = ef_fi_count(iv, ienv0);
    fprintf(stderr, "import frames: %ld fsync calls on the 5 staged frames\n", n);
    assert_true(n >= 5);
    snprintf(p, sizeof p, "%s/seq/S1/frames/000005.png", ic);
    assert_true(ef_is_file(p));
    ef_remove_tree(ic);
    const char *ienv[] = {"EF_FI_PATH=*/.import-*.png*", "EF_FI_OPS=fsync", "EF_FI_NTH=3", NULL};
    assert_true(ef_fi_run(iv, ienv, err, sizeof err) != 0);
    snprintf(p, sizeof p, "%s/seq/S1", ic);
    assert_false(ef_is_dir(p));
    ef_remove_tree(tmp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shim_atomic_write),
        cmocka_unit_test(test_image_write_faults),
        cmocka_unit_test(test_txn_fault_each_call),
        cmocka_unit_test(test_fault_loop_catches_naive_writes),
        cmocka_unit_test(test_txn_kill9),
        cmocka_unit_test(test_txn_merge_rules),
        cmocka_unit_test(test_txn_two_processes),
        cmocka_unit_test(test_lock_two_processes),
        cmocka_unit_test(test_remove_owned),
        cmocka_unit_test(test_atomic_temp_names),
        cmocka_unit_test(test_pixel_cap_png_bomb),
        cmocka_unit_test(test_error_keeps_reason),
        cmocka_unit_test(test_corpus_bom),
        cmocka_unit_test(test_model_variance_floor),
        cmocka_unit_test(test_corpus_leftovers),
        cmocka_unit_test(test_train_commit_faults),
        cmocka_unit_test(test_track_wired),
        cmocka_unit_test(test_names_traces_leftovers),
        cmocka_unit_test(test_render_folder_commit),
        cmocka_unit_test(test_video_write_faults),
        cmocka_unit_test(test_audit_detect_score_import),
    };
    if (getenv("EF_TEST_FILTER")) cmocka_set_test_filter(getenv("EF_TEST_FILTER")); /* e.g. test_render* */
    return cmocka_run_group_tests(tests, NULL, NULL);
}
