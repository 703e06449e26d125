/* Tests of issue 26, class 3: multi-file results are one commit or carry a pair record that
 * readers check, and a kill at every step of each writer (tests/faultinject.c, EF_FI_KILL: a
 * SIGKILL just before the Nth file-system call, N = 1 .. all of a clean run; for import the
 * calls that change names or durability, STEP_OPS below) leaves a
 * consistent state: import (corpus.tsv and seq/ agree after the next run or `info --clean`,
 * nothing the user wrote is lost, the re-run is not blocked, `info` names an interrupted
 * import), fapgen and synth (faps.fap + obs.csv and .fap + --obs: both old, both new, or a
 * mixed pair that the readers refuse), train -o DIR and track (the old folder or the new). */
#include "tests/testutil.h"

#include <dirent.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fapobs.h"
#include "core/fsutil.h"
#include "core/import.h"
#include "core/leftovers.h"
#include "core/pts.h"
#include "core/shape.h"
#include "tests/faultinject.h"
#include "tests/reltest.h"
#include "tests/testface.h"

/* The calls a kill is put before: every file-system call of the writer (ALL_OPS), or the
 * calls that change which names exist or make a file durable (STEP_OPS: the states a reader
 * or a recovery can see; a kill before a write or close in between leaves the same names, a
 * temporary partly written, which is what the kill before its fsync leaves). */
#define ALL_OPS "EF_FI_OPS=write,fsync,rename,close,mkdir,unlink"
#define STEP_OPS "EF_FI_OPS=fsync,rename,mkdir,unlink"

/* Runs argv under the shim, killed before its nth counted call of ops (0: a clean run). */
static int run_killed_ops(const char *const argv[], const char *path_pattern, const char *ops, long nth, char *err, size_t errsz)
{
    char n[32], p[600];
    snprintf(n, sizeof n, "EF_FI_NTH=%ld", nth);
    snprintf(p, sizeof p, "EF_FI_PATH=%s", path_pattern);
    const char *env[] = {n, p, "EF_FI_KILL=1", ops, NULL};
    return ef_fi_run(argv, env, err, errsz);
}

static int run_killed(const char *const argv[], const char *path_pattern, long nth, char *err, size_t errsz)
{
    return run_killed_ops(argv, path_pattern, ALL_OPS, nth, err, errsz);
}

static long count_calls_ops(const char *const argv[], const char *path_pattern, const char *ops)
{
    char p[600];
    snprintf(p, sizeof p, "EF_FI_PATH=%s", path_pattern);
    const char *env[] = {p, ops, NULL};
    return ef_fi_count(argv, env);
}

static long count_calls(const char *const argv[], const char *path_pattern)
{
    return count_calls_ops(argv, path_pattern, ALL_OPS);
}

static void sh(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void sh(const char *fmt, ...)
{
    char cmd[8192];
    EF_TEST_FORMAT_ARGS(cmd, fmt);
    if (system(cmd) != 0) fail_msg("failed: %s", cmd);
}

/* The file at dir/rel as a string (NULL if absent). */
static char *file_at(const char *dir, const char *rel)
{
    char p[4096];
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    char *t = slurp(p);
    ef_error_clear();
    return t;
}

static int same_str(const char *a, const char *b) { return a && b && !strcmp(a, b); }

/* 1 and its path in out if dir holds an entry whose name starts with prefix. */
static int find_one_prefix(const char *dir, const char *prefix, char *out, size_t outsz)
{
    DIR *d = opendir(dir);
    int found = 0;
    for (struct dirent *e; d && !found && (e = readdir(d)) != NULL;)
        if (!strncmp(e->d_name, prefix, strlen(prefix))) {
            snprintf(out, outsz, "%s/%s", dir, e->d_name);
            found = 1;
        }
    if (d) closedir(d);
    return found;
}

/* ================================================================ import ===== */

/* corpus.tsv and seq/ agree: every row has its folder with n_frames frames, every visible
 * folder in seq/ has a row; the user's notes of S1 are in seq/S1 or in a backup. */
static void check_corpus(const char *c, long step, int notes)
{
    EfCorpus *k = ef_corpus_open(c);
    if (!k) fail_msg("kill at %ld: corpus.tsv unreadable: %s", step, ef_error_message());
    char seq[800], p[900];
    snprintf(seq, sizeof seq, "%s/seq", c);
    char **ids = NULL;
    int n = 0;
    assert_int_equal(ef_list_subdirs(seq, &ids, &n), 0);
    if (n != ef_corpus_count(k)) fail_msg("kill at %ld: %d folders in seq/, %d rows", step, n, ef_corpus_count(k));
    for (int i = 0; i < ef_corpus_count(k); i++) {
        const EfCorpusSeq *s = ef_corpus_seq(k, i);
        snprintf(p, sizeof p, "%s/%s/frames", seq, s->id);
        if (count_ext(p, ".png") != s->n_frames)
            fail_msg("kill at %ld: %s has %d frames, corpus.tsv says %d", step, s->id, count_ext(p, ".png"), s->n_frames);
    }
    ef_free_names(ids, n);
    ef_corpus_free(k);
    if (!notes) return;
    snprintf(p, sizeof p, "cd %s && { cat seq/S1/notes.txt 2>/dev/null; cat backup/S1-*/notes.txt 2>/dev/null; } | grep -c mine",
             c);
    FILE *fp = popen(p, "r");
    int hits = 0;
    if (fp && fscanf(fp, "%d", &hits) != 1) hits = 0;
    if (fp) pclose(fp);
    if (hits != 1) fail_msg("kill at %ld: the user's notes of S1 found %d times (1 expected)", step, hits);
}

/* An import killed at each step: S1 replaced (--force) and S2 added in one CK-like run is
 * replaced by two runs here (frames imports are one sequence each): --force of S1, then S2. */
EF_TEST(test_import_killed_at_each_step)
{
    const char *tmp = ef_test_tmpdir("commit-import");
    char fr[700], fr2[700], c[700], keep[700], err[4096];
    snprintf(fr, sizeof fr, "%s/fr", tmp);
    snprintf(fr2, sizeof fr2, "%s/fr2", tmp);
    snprintf(c, sizeof c, "%s/c", tmp);
    snprintf(keep, sizeof keep, "%s/keep", tmp);
    mkdir_p(fr);
    mkdir_p(fr2);
    for (int i = 1; i <= 2; i++) sh("convert -size 24x16 xc:gray%d %s/f%d.png", 20 * i, fr, i);
    for (int i = 1; i <= 3; i++) sh("convert -size 24x16 xc:gray%d %s/g%d.png", 15 * i, fr2, i);
    char a[4096];
    snprintf(a, sizeof a, "import frames %s %s --id S1", fr, c);
    assert_int_equal(emofap_sh(a, NULL), 0);
    write_at(c, "seq/S1/notes.txt", "mine\n");
    sh("cp -a %s %s", c, keep);
    const char *force[] = {EMOFAP, "import", "frames", fr2, c, "--id", "S1", "--force", NULL};
    const char *add[] = {EMOFAP, "import", "frames", fr2, c, "--id", "S2", NULL};
    const char *const *runs[2] = {force, add};
    char pat[800];
    snprintf(pat, sizeof pat, "%s/*", c);
    int listed = 0, kills = 0;
    for (int r = 0; r < 2; r++) {
        const long n = count_calls_ops(runs[r], pat, STEP_OPS);
        if (n < 8) fail_msg("import: %ld calls counted", n);
        sh("rm -rf %s && cp -a %s %s", c, keep, c);
        for (long k = 1; k <= n; k++) {
            const int st = run_killed_ops(runs[r], pat, STEP_OPS, k, err, sizeof err);
            kills += st == 128 + SIGKILL;
            char stage[1200], seqd[800];
            snprintf(seqd, sizeof seqd, "%s/seq", c);
            /* info names an interrupted import while its staging is there (asked once: every
             * emofap start costs seconds on the loaded test machine) */
            if (!listed && find_one_prefix(seqd, ".import-", stage, sizeof stage)) {
                assert_int_equal(emofap_run(NULL, "info %s", c), 0);
                if (!strstr(g_werr, "an interrupted import")) fail_msg("kill at %ld: info does not name %s: %s", k, stage, g_werr);
                listed = 1;
            }
            /* recovered by info --clean (odd steps) or by the re-run itself (even steps), which
             * is never blocked: --force for S1, and S2 is free again unless it had committed.
             * In this process (ef_corpus_clean_leftovers, ef_import_frames: what `info --clean`
             * and `import frames` call), through the binary every 16th step */
            const int cli = k % 16 == 1;
            if (k % 2) {
                snprintf(a, sizeof a, "info %s --clean", c);
                if (cli ? emofap_sh(a, NULL) != 0 : ef_corpus_clean_leftovers(c, NULL, NULL) != 0)
                    fail_msg("kill at %ld: info --clean: %s", k, cli ? g_werr : ef_error_message());
                check_corpus(c, k, 1);
            }
            char cmd[4096];
            snprintf(cmd, sizeof cmd, "import frames %s %s --id %s%s", fr2, c, r ? "S2" : "S1", r ? "" : " --force");
            EfImportOpts o;
            EfImportReport rep;
            ef_import_opts_default(&o);
            o.id = r ? "S2" : "S1";
            o.force = !r;
            const int rc = cli ? emofap_sh(cmd, NULL) : ef_import_frames(fr2, c, &o, &rep);
            const char *why = cli ? g_werr : ef_error_message();
            if (rc != 0 && !(r == 1 && strstr(why, "already exists"))) fail_msg("kill at %ld: the re-run failed: %s", k, why);
            ef_error_clear();
            check_corpus(c, k, 1);
            sh("rm -rf %s && cp -a %s %s", c, keep, c);
        }
    }
    /* the first import, which creates the corpus: killed at each step, the re-run works */
    char c2[700];
    snprintf(c2, sizeof c2, "%s/c2", tmp);
    const char *create[] = {EMOFAP, "import", "frames", fr, c2, "--id", "S5", NULL};
    snprintf(pat, sizeof pat, "%s*", c2);
    const long nc = count_calls_ops(create, pat, STEP_OPS);
    assert_true(nc > 5);
    for (long k = 1; k <= nc; k++) {
        sh("rm -rf %s", c2);
        kills += run_killed_ops(create, pat, STEP_OPS, k, err, sizeof err) == 128 + SIGKILL;
        /* (when the kill came after corpus.tsv was written, the re-run completes that import and
         * then finds S5 there) */
        EfImportOpts o;
        EfImportReport rep;
        ef_import_opts_default(&o);
        o.id = "S5";
        if (ef_import_frames(fr, c2, &o, &rep) != 0 && !strstr(ef_error_message(), "already exists"))
            fail_msg("first import killed at %ld: the re-run failed: %s", k, ef_error_message());
        ef_error_clear();
        check_corpus(c2, k, 0);
    }
    fprintf(stderr, "import: %d runs killed at every step (each fsync, rename, mkdir, unlink); info named an interrupted import: %s\n",
            kills, listed ? "yes" : "no");
    assert_true(kills > 20);
    assert_true(listed > 0);
    ef_remove_tree(tmp);
}

/* ================================================================ pairs ===== */

/* fap and obs (and rec, fapgen's obs.fusion, when not NULL) are all old or all new, or the
 * pair check refuses them. */
static void check_result(const char *fap, const char *obs, const char *rec, char *const olds[3], char *const news[3],
                         long step)
{
    const char *path[3] = {fap, obs, rec};
    int n_old = 0, n_new = 0, n = 0;
    for (int i = 0; i < 3; i++) {
        if (!path[i]) continue;
        char *t = slurp(path[i]);
        ef_error_clear();
        const int o = same_str(t, olds[i]), w = same_str(t, news[i]);
        if (!o && !w) fail_msg("kill at %ld: %s is neither the old nor the new one", step, path[i]);
        n_old += o;
        n_new += w;
        n++;
        free(t);
    }
    const int consistent = n_old == n || n_new == n;
    const int ok = ef_fapobs_check(fap, obs) == 0;
    ef_error_clear();
    if (consistent != ok) fail_msg("kill at %ld: result %s, but the check says %s", step, consistent ? "consistent" : "mixed", ok ? "ok" : "refused");
}

static void check_pair(const char *fap, const char *obs, char *f_old, char *o_old, char *f_new, char *o_new, long step)
{
    char *olds[3] = {f_old, o_old, NULL}, *news[3] = {f_new, o_new, NULL};
    check_result(fap, obs, NULL, olds, news, step);
}

EF_TEST(test_fapgen_pair_killed_at_each_step)
{
    const char *tmp = ef_test_tmpdir("commit-fapgen");
    char c[700], seq[800], a[4096], err[4096];
    snprintf(c, sizeof c, "%s/c", tmp);
    make_lm_corpus(c);
    EfShape base;
    ef_test_make_face(&base);
    for (int f = 1; f <= 12; f++) {
        EfShape s = base;
        for (int k = 0; k < EF_SHAPE_N; k++) s.x[k] = 200 + 2 * s.x[k], s.y[k] = 200 + 2 * s.y[k] + (k >= 48 ? 0.4 * f : 0);
        char p[900];
        snprintf(p, sizeof p, "%s/seq/S1/landmarks/%06d.pts", c, f);
        assert_int_equal(ef_pts_write(p, &s), 0);
    }
    snprintf(seq, sizeof seq, "%s/seq/S1", c);
    write_trace(seq, "alice", 12, 25);
    if (emofap_run(NULL, "fapgen %s --seq S1", c) != 0) fail_msg("%s", g_werr);
    char *olds[3] = {file_at(seq, "faps.fap"), file_at(seq, "obs.csv"), file_at(seq, "obs.fusion")};
    assert_non_null(olds[2]);
    /* the new run: another trace and another neutral frame: the three files change */
    write_trace(seq, "bob", 12, 25);
    sh("cp %s/faps.fap %s/obs.csv %s/obs.fusion %s/", seq, seq, seq, tmp);
    if (emofap_run(NULL, "fapgen %s --seq S1 --neutral 2", c) != 0) fail_msg("%s", g_werr);
    char *news[3] = {file_at(seq, "faps.fap"), file_at(seq, "obs.csv"), file_at(seq, "obs.fusion")};
    for (int i = 0; i < 3; i++) assert_false(same_str(olds[i], news[i]));
    const char *argv[] = {EMOFAP, "fapgen", c, "--seq", "S1", "--neutral", "2", NULL};
    char pat[900];
    snprintf(pat, sizeof pat, "%s/*", seq);
    sh("cp %s/faps.fap %s/obs.csv %s/obs.fusion %s/", tmp, tmp, tmp, seq);
    const long n = count_calls(argv, pat);
    assert_true(n > 6);
    char fp[900], op[900], rp[900];
    snprintf(fp, sizeof fp, "%s/faps.fap", seq);
    snprintf(op, sizeof op, "%s/obs.csv", seq);
    snprintf(rp, sizeof rp, "%s/obs.fusion", seq);
    int mixed = 0;
    for (long k = 1; k <= n; k++) {
        sh("cp %s/faps.fap %s/obs.csv %s/obs.fusion %s/", tmp, tmp, tmp, seq);
        run_killed(argv, pat, k, err, sizeof err);
        check_result(fp, op, rp, olds, news, k);
        if (ef_fapobs_check(fp, op) != 0) {
            mixed++;
            /* train refuses the mixed pair and says what to do */
            snprintf(a, sizeof a, "train %s -o %s/m --states 2 --mixtures 1 --iters 1", c, tmp);
            if (emofap_sh(a, NULL) != 2 || !strstr(g_werr, "run emofap fapgen")) fail_msg("train on a mixed pair: %s", g_werr);
            /* info --clean does not remove what tells: the pair is still refused afterwards */
            assert_int_equal(emofap_run(NULL, "info %s --clean", c), 0);
            assert_int_not_equal(ef_fapobs_check(fp, op), 0);
        }
        ef_error_clear();
        /* the next run repairs it */
        snprintf(a, sizeof a, "fapgen %s --seq S1 --neutral 2", c);
        if (emofap_sh(a, NULL) != 0) fail_msg("kill at %ld: the next fapgen: %s", k, g_werr);
        check_result(fp, op, rp, olds, news, k);
        assert_int_equal(ef_fapobs_check(fp, op), 0);
    }
    fprintf(stderr, "fapgen: %ld kill points, %d left a mixed result (refused by the readers)\n", n, mixed);
    assert_true(mixed > 1); /* the kills between the three renames were hit */
    for (int i = 0; i < 3; i++) {
        free(olds[i]);
        free(news[i]);
    }
    ef_remove_tree(tmp);
}

EF_TEST(test_synth_pair_killed_at_each_step)
{
    const char *tmp = ef_test_tmpdir("commit-synth");
    char a[4096], err[4096], out[700], obs[700], tr[900];
    assert_int_equal(emofap_run(NULL, "simulate %s/sim --subjects 2 --frames 10:12", tmp), 0);
    assert_int_equal(emofap_run(NULL, "train %s/sim -o %s/models --states 2 --mixtures 1 --iters 1", tmp, tmp), 0);
    snprintf(tr, sizeof tr, "%s/sample_data/traces/new_curve.csv", EF_SOURCE_DIR);
    snprintf(out, sizeof out, "%s/o/a.fap", tmp);
    snprintf(obs, sizeof obs, "%s/o/a.csv", tmp);
    snprintf(a, sizeof a, "%s/o", tmp);
    mkdir_p(a);
    if (emofap_run(NULL, "synth %s/models --emotion happy --trace %s -o %s --obs %s", tmp, tr, out, obs) != 0)
        fail_msg("%s", g_werr);
    char *f_old = slurp(out), *o_old = slurp(obs);
    sh("cp %s %s %s/", out, obs, tmp);
    if (emofap_run(NULL, "synth %s/models --emotion sadness --trace %s -o %s --obs %s --force", tmp, tr, out, obs) != 0)
        fail_msg("%s", g_werr);
    char *f_new = slurp(out), *o_new = slurp(obs);
    char models[800];
    snprintf(models, sizeof models, "%s/models", tmp);
    const char *argv[] = {EMOFAP, "synth", models, "--emotion", "sadness", "--trace", tr, "-o", out, "--obs", obs, "--force", NULL};
    char pat[800];
    snprintf(pat, sizeof pat, "%s/o/*", tmp);
    sh("cp %s/a.fap %s/a.csv %s/o/", tmp, tmp, tmp);
    const long n = count_calls(argv, pat);
    assert_true(n > 4);
    int mixed = 0;
    for (long k = 1; k <= n; k++) {
        sh("cp %s/a.fap %s/a.csv %s/o/", tmp, tmp, tmp);
        run_killed(argv, pat, k, err, sizeof err);
        check_pair(out, obs, f_old, o_old, f_new, o_new, k);
        mixed += ef_fapobs_check(out, obs) != 0;
        ef_error_clear();
    }
    fprintf(stderr, "synth: %ld kill points, %d left a mixed pair (the .fap's record refuses it)\n", n, mixed);
    assert_true(mixed > 0);
    free(f_old);
    free(o_old);
    free(f_new);
    free(o_new);
    ef_remove_tree(tmp);
}

/* ================================================================ folders ===== */

/* Which generation dir holds once the recovery the next commit into it runs first is done
 * (reliability_tool recover: ef_txn_recover, without training or tracking): 0 the snapshot
 * old, 1 neu, -1 neither. */
static int recovered_generation(const char *dir, const char *old, const char *neu)
{
    sh("%s recover %s >/dev/null 2>&1", EF_RELIABILITY_TOOL, dir);
    char *now = snapshot(dir);
    const int g = !strcmp(now, old) ? 0 : !strcmp(now, neu) ? 1 : -1;
    free(now);
    return g;
}

/* train -o DIR and track --force killed at every 2nd / 8th step (their commits are the txn's,
 * whose every step test_reliability's loops hit already): the folder is the old generation or the new one, with the user's notes, once the
 * next run (which recovers first) has looked at it. */
EF_TEST(test_folders_killed_at_each_step)
{
    const char *tmp = ef_test_tmpdir("commit-folders");
    char a[4096], err[4096], models[700], fresh[700];
    snprintf(models, sizeof models, "%s/models", tmp);
    snprintf(fresh, sizeof fresh, "%s/fresh", tmp);
    char *old, *neu;
    make_two_generations(tmp, models, fresh, 1, &old, &neu);
    char cdir[700], keep[800];
    snprintf(cdir, sizeof cdir, "%s/c", tmp);
    snprintf(keep, sizeof keep, "%s/models.keep", tmp);
    sh("cp -a %s %s", models, keep);
    const char *argv[] = {EMOFAP, "train", cdir, "-o", models, "--states", "3", "--mixtures", "1", "--iters", "1", NULL};
    char pat[800];
    snprintf(pat, sizeof pat, "%s/*models*", tmp);
    const long n = count_calls(argv, pat);
    assert_true(n > 10);
    int older = 0, newer = 0;
    for (long k = 1; k <= n; k += 2) { /* every other step: train's steps repeat per model file */
        sh("rm -rf %s && cp -a %s %s", models, keep, models);
        run_killed(argv, pat, k, err, sizeof err);
        const int g = recovered_generation(models, old, neu);
        if (g < 0) fail_msg("train killed at %ld of %ld: models is neither generation", k, n);
        if (g == 0) older++;
        else newer++;
        sh("rm -rf %s/models.backup-* %s/.models.*", tmp, tmp);
    }
    fprintf(stderr, "train -o: %ld kill points (every 2nd hit): %d old, %d new generation\n", n, older, newer);
    assert_true(older > 0 && newer > 0);
    free(old);
    free(neu);
    /* track --force on a real clip */
    char c[700], lm[800], lmkeep[800];
    make_video_corpus(tmp, c, sizeof c);
    snprintf(a, sizeof a, "track %s --seq S1", c);
    assert_int_equal(emofap_sh(a, NULL), 0);
    snprintf(lm, sizeof lm, "%s/seq/S1/landmarks", c);
    snprintf(lmkeep, sizeof lmkeep, "%s/lm.keep", tmp);
    write_at(lm, "NOTES.txt", "frame 7: occluded\n");
    char *lm_old = snapshot(lm);
    sh("cp -a %s %s", lm, lmkeep);
    const char *targv[] = {EMOFAP, "track", c, "--seq", "S1", "--force", "--smooth", "0.5", NULL};
    snprintf(pat, sizeof pat, "%s/seq/S1/*landmarks*", c);
    const long nt = count_calls(targv, pat);
    char *lm_new = snapshot(lm);
    assert_string_not_equal(lm_old, lm_new);
    int t_old = 0, t_new = 0;
    for (long k = 1; k <= nt; k += 8) {
        sh("rm -rf %s %s/seq/S1/landmarks.bak-* %s/seq/S1/.landmarks.* && cp -a %s %s", lm, c, c, lmkeep, lm);
        run_killed(targv, pat, k, err, sizeof err);
        const int g = recovered_generation(lm, lm_old, lm_new);
        if (g < 0) fail_msg("track killed at %ld of %ld: landmarks/ is neither the old nor the new tracking", k, nt);
        if (g == 0) t_old++;
        else t_new++;
    }
    fprintf(stderr, "track --force: %ld kill points (every 8th hit): %d old, %d new\n", nt, t_old, t_new);
    assert_true(t_old > 0);
    free(lm_old);
    free(lm_new);
    ef_remove_tree(tmp);
}

EF_TEST_MAIN(test_import_killed_at_each_step, test_fapgen_pair_killed_at_each_step,
             test_synth_pair_killed_at_each_step, test_folders_killed_at_each_step)
