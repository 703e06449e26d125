/* New files written into a txn's staging folder (core/fsutil.h "Staging folders"): created in
 * place, without a temporary, a rename or fsyncs of their own — the commit syncs every file in
 * the folder before the swap — and everything else still takes the ordinary atomic path: a
 * target that exists, a path that climbs out of the folder, any other folder, a folder whose
 * txn has committed or aborted. Counted with the fault shim: a 20-file commit makes one fsync
 * per file plus 6 (was three per file) and only the swap's renames (was one per file more). The crash and fault guarantees of such commits are test_reliability's and
 * test_commits'. */
#include "tests/reliability_util.h"

static char *read_all(const char *path)
{
    size_t len = 0;
    return ef_read_file(path, 1 << 20, &len);
}

EF_TEST(test_staged_writes_in_place)
{
    char parent[512], dir[600], p[1200], q[1200];
    snprintf(parent, sizeof parent, "%s", ef_test_tmpdir("txn-staged"));
    snprintf(dir, sizeof dir, "%s/out", parent);
    EfTxn *t = ef_txn_begin(dir, NULL);
    assert_non_null(t);
    const char *st = ef_txn_dir(t);
    snprintf(p, sizeof p, "%s/a.txt", st);
    assert_true(ef_fs_in_staging(p));
    /* in place: the target exists (empty) as soon as it is opened, no temporary beside it */
    EfAtomicFile *f = ef_atomic_open(p);
    assert_non_null(f);
    assert_true(ef_is_file(p));
    fputs("first\n", ef_atomic_stream(f));
    assert_int_equal(ef_atomic_commit(f), 0);
    /* an existing target: the ordinary path (old contents until the commit of the write) */
    f = ef_atomic_open(p);
    assert_non_null(f);
    fputs("second\n", ef_atomic_stream(f));
    char *now = read_all(p);
    assert_string_equal(now, "first\n");
    free(now);
    assert_int_equal(ef_atomic_commit(f), 0);
    now = read_all(p);
    assert_string_equal(now, "second\n");
    free(now);
    /* abort of an in-place write: no file */
    snprintf(q, sizeof q, "%s/b.txt", st);
    f = ef_atomic_open(q);
    assert_non_null(f);
    ef_atomic_abort(f);
    assert_false(ef_is_file(q));
    /* paths that are not plainly inside: ordinary */
    const char *outside[] = {"/../x", "/./x", "//x", "/..", "/."};
    for (size_t i = 0; i < sizeof outside / sizeof *outside; i++) {
        snprintf(q, sizeof q, "%s%s", st, outside[i]);
        if (ef_fs_in_staging(q)) fail_msg("%s counted as inside the staging folder", q);
    }
    assert_false(ef_fs_in_staging(st));
    snprintf(q, sizeof q, "%sx/a.txt", st); /* a sibling whose name starts the same */
    assert_false(ef_fs_in_staging(q));
    assert_false(ef_fs_in_staging(dir));
    /* an ordinary folder: a temporary first, the target only at the commit */
    snprintf(q, sizeof q, "%s/plain.txt", parent);
    f = ef_atomic_open(q);
    assert_non_null(f);
    assert_false(ef_is_file(q));
    assert_int_equal(ef_atomic_commit(f), 0);
    assert_true(ef_is_file(q));
    assert_int_equal(ef_txn_commit(t), 0);
    assert_false(ef_fs_in_staging(p));
    snprintf(q, sizeof q, "%s/a.txt", dir);
    now = read_all(q);
    assert_string_equal(now, "second\n");
    free(now);
    /* an aborted txn's folder is no longer a staging one either */
    t = ef_txn_begin(dir, NULL);
    assert_non_null(t);
    snprintf(p, sizeof p, "%s/c.txt", ef_txn_dir(t));
    assert_true(ef_fs_in_staging(p));
    ef_txn_abort(t);
    assert_false(ef_fs_in_staging(p));
    ef_remove_tree(parent);
}

/* The shim's counts for a commit of 20 files (reliability_tool commit: ef_write_file_atomic
 * into the staging folder, then ef_txn_commit). */
EF_TEST(test_staged_commit_syncs_once_per_file)
{
    enum { NFILES = 20 };
    char parent[512], dir[600], pat[700], nf[16];
    snprintf(parent, sizeof parent, "%s", ef_test_tmpdir("txn-staged-count"));
    snprintf(dir, sizeof dir, "%s/out", parent);
    snprintf(pat, sizeof pat, "EF_FI_PATH=%s*", parent);
    snprintf(nf, sizeof nf, "%d", NFILES);
    const char *argv[] = {TOOL, "commit", dir, "1", nf, NULL};
    const char *fs[] = {pat, "EF_FI_OPS=fsync", NULL}, *rn[] = {pat, "EF_FI_OPS=rename", NULL};
    const long n_fsync = ef_fi_count(argv, fs), n_rename = ef_fi_count(argv, rn);
    fprintf(stderr, "a %d-file commit: %ld fsyncs, %ld renames\n", NFILES, n_fsync, n_rename);
    assert_true(n_fsync >= NFILES);     /* every file synced (by the commit) */
    /* and once: besides them the manifests, the lock, the staging folder and the parent (26
     * here; 66 when each write synced itself too) */
    assert_true(n_fsync <= NFILES + 8);
    assert_true(n_rename <= 6); /* the swap, the old folder aside (4 here; 24 with a rename per file) */
    for (int i = 0; i < NFILES; i++) {
        char p[800];
        snprintf(p, sizeof p, "%s/f%03d.dat", dir, i);
        assert_true(ef_is_file(p));
    }
    ef_remove_tree(parent);
}

EF_TEST_MAIN(test_staged_writes_in_place, test_staged_commit_syncs_once_per_file)
