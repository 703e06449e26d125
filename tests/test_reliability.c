/* Tests of issue 15's mechanisms, one per failure class: all-or-nothing folder commits under
 * injected faults and kill -9 (core/txn.h), locks contended by two real processes
 * (core/lock.h). Removal, temporaries, caps, messages, corpus files and leftovers are in
 * test_reliability_files.c; the commands' commits in test_reliability_commands.c. */
#include "tests/reliability_util.h"

#include <pthread.h>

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

/* A committed folder (make_committed: parent, dir), the fault tool's argv that runs `how`
 * ("commit", "naive") on it at generation gen ("1" at first; a test rewrites it before each
 * run), and pat, the environment entry that limits the faults to what is below parent. */
typedef struct {
    char parent[512], dir[600], gen[16], pat[700];
    const char *argv[6];
} Committed;

static void make_committed_run(const char *tag, const char *how, Committed *c)
{
    make_committed(tag, c->parent, c->dir);
    snprintf(c->gen, sizeof c->gen, "1");
    snprintf(c->pat, sizeof c->pat, "EF_FI_PATH=%s*", c->parent);
    const char *argv[] = {TOOL, how, c->dir, c->gen, "6", NULL};
    memcpy(c->argv, argv, sizeof argv);
}

/* The calls below parent that a clean run of c makes (ef_fi_count), of the kinds ops names
 * ("EF_FI_OPS=rename"; NULL: the shim's default kinds). */
static long count_calls(const Committed *c, const char *ops)
{
    const char *env[] = {c->pat, ops, NULL};
    return ef_fi_count(c->argv, env);
}

/* ================================================================ fault injection ===== */

/* The shim counts and fails what it is told to: a clean count, then each call in turn. */
EF_TEST(test_shim_atomic_write)
{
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
EF_TEST(test_image_write_faults)
{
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
EF_TEST(test_txn_fault_each_call)
{
    Committed c;
    make_committed_run("txn-fault", "commit", &c);
    long n = count_calls(&c, NULL);
    /* the count run committed generation 1 */
    assert_int_equal(dir_generation(c.dir, NF), 1);
    assert_true(n > 2 * NF);
    int gen = 1, before_swap = 0, after_swap = 0;
    /* pass 0: each call once; 1: a disk that stays broken from every 5th call on; 2: renames
     * only, sticky (the swap's second rename and the rename back both fail) */
    snprintf(c.gen, sizeof c.gen, "%d", gen + 1);
    long n_ren = count_calls(&c, "EF_FI_OPS=rename");
    gen++; /* that count run committed too */
    assert_int_equal(dir_generation(c.dir, NF), gen);
    assert_true(n_ren >= 2); /* the swap's two (files in the staging folder are written in place: core/fsutil.h) */
    for (int pass = 0; pass < 3; pass++) {
        int sticky = pass > 0;
        long nk = pass == 2 ? n_ren : n;
        for (long k = 1; k <= nk; k += pass == 1 ? 5 : 1) {
            char *before = snapshot(c.dir);
            snprintf(c.gen, sizeof c.gen, "%d", gen + 1);
            char nth[32], err[4096];
            snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
            const char *env[] = {c.pat, nth, sticky ? "EF_FI_STICKY=1" : "EF_FI_STICKY=0",
                                 pass == 2 ? "EF_FI_OPS=rename" : "EF_FI_OPS=write,fsync,rename,close", "EF_FI_ERRNO=EIO", NULL};
            int st = ef_fi_run(c.argv, env, err, sizeof err);
            if (st != 0) assert_int_equal(st, 2);
            if (st != 0 && !strstr(err, "committed")) {
                /* failed before the swap: byte-identical previous state, nothing left over
                 * (when even the rename back failed, the message says so and the recovery
                 * restores it) */
                if (strstr(err, "restored by the next run")) assert_int_equal(ef_txn_recover(c.dir, NULL), 0);
                char *after = snapshot(c.dir);
                if (strcmp(before, after) != 0) fprintf(stderr, "k=%ld pass=%d: %s\n", k, pass, err);
                assert_string_equal(before, after);
                free(after);
                assert_int_equal(count_leftovers(c.parent), 0);
                before_swap++;
            } else {
                /* committed (maybe with a failed merge, finished by the recovery) */
                EfTxnReport rep;
                assert_int_equal(ef_txn_recover(c.dir, &rep), 0);
                gen++;
                after_swap++;
            }
            assert_int_equal(dir_generation(c.dir, NF), gen);
            char p[700];
            snprintf(p, sizeof p, "%s/notes.txt", c.dir);
            char *t = slurp(p);
            assert_non_null(t);
            assert_string_equal(t, "hand-written notes\n");
            free(t);
            snprintf(p, sizeof p, "%s/hand/corrected.pts", c.dir);
            assert_true(ef_is_file(p));
            assert_int_equal(count_leftovers(c.parent), 0);
            free(before);
        }
    }
    fprintf(stderr, "txn faults: %ld counted calls, %d failed before the swap, %d committed\n", n, before_swap, after_swap);
    assert_true(before_swap > 2 * NF);
    ef_remove_tree(c.parent);
}

/* The same fault loop catches the class in the naive way of writing several files (one by one,
 * removing on failure what this run wrote: train -o before ef_txn): previous files are lost. */
EF_TEST(test_fault_loop_catches_naive_writes)
{
    Committed c;
    make_committed_run("naive", "naive", &c);
    long n = count_calls(&c, NULL);
    assert_true(n > NF);
    int gen = 1, broken = 0;
    for (long k = 1; k <= n; k++) {
        snprintf(c.gen, sizeof c.gen, "%d", gen + 1);
        char nth[32];
        snprintf(nth, sizeof nth, "EF_FI_NTH=%ld", k);
        const char *env[] = {c.pat, nth, NULL};
        int st = ef_fi_run(c.argv, env, NULL, 0);
        int g = dir_generation(c.dir, NF);
        if (st == 0) gen++;
        else if (g != gen) broken++; /* a failed run changed or destroyed the previous state */
        /* back to a complete generation for the next round (the same run, without faults) */
        assert_int_equal(ef_fi_run(c.argv, NULL, NULL, 0), 0);
        gen++;
    }
    fprintf(stderr, "naive multi-file write: %d of %ld injected faults left a mixed or lost previous state\n", broken, n);
    assert_true(broken > 0);
    ef_remove_tree(c.parent);
}

/* kill -9 at random points of a commit, a few dozen times: after recovery the folder is the
 * previous or the new generation, complete, with the hand-made files, and nothing left over. */
EF_TEST(test_txn_kill9)
{
    Committed c;
    make_committed_run("txn-kill", "commit", &c);
    /* a slow disk (1 ms per file-system call) so that a kill at a uniformly random time of
     * the commit's own work lands between any two of its calls, the renames included */
    const char *env[] = {"EF_FI_NTH=0", "EF_FI_DELAY_US=1000", NULL};
    int pfd[2];
    char line[16];
    /* duration of one clean commit, from "begun" to its exit (generation 1) */
    assert_int_equal(pipe(pfd), 0);
    pid_t pid = ef_fi_spawn(c.argv, env, "/dev/null", pfd[1]);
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
        snprintf(c.gen, sizeof c.gen, "%d", gen + 1);
        assert_int_equal(pipe(pfd), 0);
        pid = ef_fi_spawn(c.argv, env, "/dev/null", pfd[1]);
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
        assert_int_equal(ef_txn_recover(c.dir, &rep), 0);
        forward += rep.rolled_forward;
        back += rep.rolled_back + rep.restored;
        int g = dir_generation(c.dir, NF);
        assert_true(g == gen || g == gen + 1);
        gen = g;
        char p[700];
        snprintf(p, sizeof p, "%s/notes.txt", c.dir);
        assert_true(ef_is_file(p));
        snprintf(p, sizeof p, "%s/hand/corrected.pts", c.dir);
        assert_true(ef_is_file(p));
        assert_int_equal(count_leftovers(c.parent), 0);
    }
    fprintf(stderr, "kill -9: %d killed, %d finished; recovery rolled %d forward, %d back (one commit %.1f ms)\n", killed,
            finished, forward, back, dur * 1e3);
    assert_true(killed > 0 && back > 0);
    ef_remove_tree(c.parent);
}

/* Stale files the program owns go; files it does not own stay; a name that changes kind is
 * kept as a visible backup; a second commit of the same folder waits for the first's lock. */
EF_TEST(test_txn_merge_rules)
{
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
EF_TEST(test_txn_two_processes)
{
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

/* The txn's lock file is removed when each txn ends (ef_lock_release_remove) and yet never held
 * by two runs: 4 processes x 40 txns on one folder, each proving it is alone by a marker made with
 * O_EXCL while it holds the txn; a run that opened the file just before its removal must lock the
 * new one (ef_lock_file re-checks), never fail on it ("hard link", a removed file has 0 links)
 * nor share it. At the end no lock file is left. */
EF_TEST(test_txn_lock_removed_never_shared)
{
    const char *tmp = ef_test_tmpdir("txn-lockrm");
    char dir[600], mark[600], lockf[600];
    snprintf(dir, sizeof dir, "%s/out", tmp);
    snprintf(mark, sizeof mark, "%s/holder", tmp);
    snprintf(lockf, sizeof lockf, "%s/.out.lock", tmp);
    enum { NP = 4, IT = 40 };
    pid_t kids[NP];
    for (int p = 0; p < NP; p++) {
        if ((kids[p] = fork()) == 0) {
            int got = 0, bad = 0;
            while (got < IT && bad == 0) {
                EfTxn *t = ef_txn_begin(dir, NULL);
                if (!t) {
                    if (ef_error_code() != EF_ERR_BUSY) {
                        fprintf(stderr, "child %d: %s\n", p, ef_error_message());
                        bad = 1;
                    }
                    ef_error_clear();
                    usleep(200);
                    continue;
                }
                const int fd = open(mark, O_CREAT | O_EXCL | O_WRONLY, 0644);
                if (fd < 0) {
                    fprintf(stderr, "child %d: another run holds the txn too\n", p);
                    bad = 1;
                } else {
                    close(fd);
                    usleep(100);
                    unlink(mark);
                }
                if (ef_txn_commit(t) != 0) bad = 1;
                got++;
            }
            _exit(bad);
        }
        assert_true(kids[p] > 0);
    }
    for (int p = 0; p < NP; p++) assert_int_equal(ef_fi_wait(kids[p]), 0);
    assert_false(ef_path_kind(lockf));
    assert_int_equal(count_leftovers(tmp), 0);
    ef_remove_tree(tmp);
}

/* ================================================================ locks ===== */

EF_TEST(test_lock_two_processes)
{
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

/* The re-check after flock (is the lock file still at its path? lstat) failing for a reason
 * other than ENOENT says nothing about the file: the lock is refused with EF_ERR_IO (exit 2)
 * naming the lock file and the reason, at once, not retried as "removed" (session-15 cold review:
 * on main's lock.c a single failed lstat was retried and the lock taken, the error unseen, and a
 * lasting one gave up after 100 tries as "the lock file keeps being replaced"). Both re-checks:
 * the lock free (after our flock), and held by another process (after its EWOULDBLOCK: the
 * message then says so, the more useful fact for the user).
 * The failure is made by the shim (EF_FI_OPS=lstat): a real one between ef_lock_file's open and
 * its lstat (a folder of the path replaced by a file, ENOTDIR; an I/O error) needs another process
 * to win a race at that instant, and open already walked the same path, so no fixed path (too long,
 * a loop, a component that is a file) fails the lstat alone; EACCES would not happen as root. */
EF_TEST(test_lock_recheck_error_reported)
{
    const char *dir = ef_test_tmpdir("lock-recheck");
    char lockf[700], pat[720];
    snprintf(lockf, sizeof lockf, "%s/.lock", dir);
    snprintf(pat, sizeof pat, "EF_FI_PATH=%s", lockf);
    const char *argv[] = {TOOL, "lock", dir, "0", NULL};
    /* the shim sees the one re-check of a clean run, so the failures below are that lstat */
    assert_int_equal(ef_fi_count(argv, (const char *[]){"EF_FI_OPS=lstat", pat, NULL}), 1);
    const char *names[] = {"EIO", "ENOTDIR"};
    const int codes[] = {EIO, ENOTDIR};
    for (int k = 0; k < 2; k++) {
        char eno[32], want[900], want_busy[900], err[4096];
        snprintf(eno, sizeof eno, "EF_FI_ERRNO=%s", names[k]);
        snprintf(want, sizeof want, "reliability_tool: %s: cannot check that the lock file is still in place: %s\n", lockf,
                 strerror(codes[k]));
        snprintf(want_busy, sizeof want_busy,
                 "reliability_tool: %s: cannot check that the lock file is still in place (it is locked by another "
                 "emofap run): %s\n",
                 lockf, strerror(codes[k]));
        /* free: the first lstat fails (a later one would succeed: main's retry took the lock) */
        const char *env1[] = {"EF_FI_OPS=lstat", pat, "EF_FI_NTH=1", eno, NULL};
        assert_int_equal(ef_fi_run(argv, env1, err, sizeof err), 2);
        assert_non_null(strstr(err, want));
        /* nothing is left held: a clean run locks at once */
        assert_int_equal(ef_fi_run(argv, NULL, err, sizeof err), 0);
        /* held by this process: the other's flock fails, then its re-check (every lstat fails:
         * main retried 100 times, then "keeps being replaced") */
        EfLock *l = ef_lock_dir(dir);
        assert_non_null(l);
        const char *env2[] = {"EF_FI_OPS=lstat", pat, "EF_FI_NTH=1", "EF_FI_STICKY=1", eno, NULL};
        assert_int_equal(ef_fi_run(argv, env2, err, sizeof err), 2);
        assert_non_null(strstr(err, want_busy));
        /* without the fault: "locked by another emofap run", naming this process */
        assert_int_equal(ef_fi_run(argv, NULL, err, sizeof err), 2);
        assert_non_null(strstr(err, "locked by another emofap run"));
        ef_lock_release(l);
    }
    ef_remove_tree(dir);
}

/* Threads of one process taking and releasing one lock file (ef_lock_file, ef_lock_release and
 * ef_lock_release_remove) never find it "locked by another emofap run": the last release unlinks
 * and unlocks under the process's lock-table mutex (before session 15 it left the table first,
 * and a thread that then opened the file found it still flock'ed by its own process: on main's
 * lock.c 1-21 refusals in each of 8 runs), nor a removed file that another thread locks for the
 * moment it takes to see it removed. 8 threads x 40000 lock/release, half of them removing the file. */
#define LOCK_RACE_N 40000
typedef struct {
    const char *path;
    int remove, busy, other;
    char msg[256];
} LockRace;

static void *lock_race(void *arg)
{
    LockRace *r = arg;
    for (int k = 0; k < LOCK_RACE_N; k++) {
        EfLock *l = ef_lock_file(r->path, NULL);
        if (!l) {
            *(ef_error_code() == EF_ERR_BUSY ? &r->busy : &r->other) += 1;
            snprintf(r->msg, sizeof r->msg, "%s", ef_error_message());
            ef_error_clear();
            continue;
        }
        if (r->remove && (k & 1)) ef_lock_release_remove(l);
        else ef_lock_release(l);
    }
    return NULL;
}

EF_TEST(test_lock_threads_one_process)
{
    const char *tmp = ef_test_tmpdir("lock-threads");
    char path[600];
    snprintf(path, sizeof path, "%s/.out.lock", tmp);
    enum { NT = 8 };
    pthread_t th[NT];
    LockRace r[NT];
    for (int k = 0; k < NT; k++) {
        r[k] = (LockRace){path, k & 1, 0, 0, ""};
        assert_int_equal(pthread_create(&th[k], NULL, lock_race, &r[k]), 0);
    }
    int busy = 0, other = 0;
    for (int k = 0; k < NT; k++) {
        assert_int_equal(pthread_join(th[k], NULL), 0);
        busy += r[k].busy;
        other += r[k].other;
        if (r[k].msg[0]) fprintf(stderr, "thread %d: %d busy, %d other; last: %s\n", k, r[k].busy, r[k].other, r[k].msg);
    }
    fprintf(stderr, "lock threads: %d x %d lock/release, %d refused as busy, %d other errors\n", NT, LOCK_RACE_N, busy,
            other);
    assert_int_equal(busy, 0);
    assert_int_equal(other, 0);
    ef_remove_tree(tmp);
}

EF_TEST_MAIN(test_shim_atomic_write, test_image_write_faults, test_txn_fault_each_call,
             test_fault_loop_catches_naive_writes, test_txn_kill9, test_txn_merge_rules,
             test_txn_two_processes, test_txn_lock_removed_never_shared, test_lock_two_processes,
             test_lock_recheck_error_reported, test_lock_threads_one_process)
