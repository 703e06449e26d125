/* Tests of issue 26, classes 1, 2, 4 and 5: files the user owns are never lost (a command
 * removes or replaces only what it can prove it wrote, the rest is kept or moved to a dated
 * backup that the message names), links and non-regular files are never followed or replaced,
 * stale sidecars leave with their landmarks, mixed frame sizes are refused, the annotator never
 * saves over a frame it could not read, and the messages of the issue. Each case was run
 * against the code before the fix and failed there (docs/reliability.md, "Issue 26"). */
#include "tests/testutil.h"

#include <errno.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#ifdef EF_HAVE_GUI
#include "annotator/shell_internal.h"
#endif
#include "annotator/model/journal.h"
#include "annotator/model/lmedit.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/lmflags.h"
#include "core/lock.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/trace.h"
#include "tests/faultinject.h"
#include "tests/reltest.h"
#include "tests/testface.h"

/* "emofap ARGS" (printf-formatted) with stdout dropped: its exit status, stderr in g_werr. */
#define run(...) emofap_run(NULL, __VA_ARGS__)

static int exists(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int exists(const char *fmt, ...)
{
    char p[4096];
    EF_TEST_FORMAT_ARGS(p, fmt);
    struct stat st;
    return lstat(p, &st) == 0;
}

/* The text of file dir/rel ("" if absent); static buffer. */
static const char *text_of(const char *dir, const char *rel)
{
    static char buf[8192];
    char p[4096];
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    char *t = slurp(p);
    snprintf(buf, sizeof buf, "%s", t ? t : "");
    free(t);
    ef_error_clear();
    return buf;
}

/* The one entry of dir whose name starts with prefix, into out; 0 if none or several. */
static int find_one(const char *dir, const char *prefix, char *out, size_t outsz)
{
    DIR *d = opendir(dir);
    int n = 0;
    for (struct dirent *e; d && (e = readdir(d)) != NULL;)
        if (!strncmp(e->d_name, prefix, strlen(prefix))) {
            snprintf(out, outsz, "%s/%s", dir, e->d_name);
            n++;
        }
    if (d) closedir(d);
    return n == 1;
}

/* A folder of n tiny PNG frames (w x h) for import frames. */
static void make_frames(const char *dir, int n, int w, int h)
{
    mkdir_p(dir);
    for (int i = 1; i <= n; i++) {
        char cmd[1200];
        snprintf(cmd, sizeof cmd, "convert -size %dx%d xc:'gray%d' %s/f%02d.png", w, h, 10 + 10 * i, dir, i);
        assert_int_equal(system(cmd), 0);
    }
}

/* Two 12-frame sequences S1, S2 with synthetic landmarks and traces alice/bob on S1: fapgen
 * writes faps.fap + obs.csv for S1 (faps.fap only for S2). */

/* ================================================================ 1. what it did not write ===== */

/* import --force replaced the whole sequence folder: traces, hand-corrected landmarks and notes
 * were gone. Now the import removes only what its manifest proves it wrote. */
EF_TEST(test_import_force_keeps_user_files)
{
    const char *tmp = ef_test_tmpdir("own-import");
    char fr[700], c[700], seq[800], bak[1200];
    snprintf(fr, sizeof fr, "%s/fr", tmp);
    snprintf(c, sizeof c, "%s/c", tmp);
    snprintf(seq, sizeof seq, "%s/seq/S1", c);
    make_frames(fr, 3, 40, 30);
    if (run("import frames %s %s --id S1", fr, c) != 0) fail_msg("%s", g_werr);
    write_at(seq, "notes.txt", "the subject blinks at frame 2\n");
    write_at(seq, "trace.alice.csv", "frame,time,evaluation,activation\n1,0,0.1,0.2\n");
    write_at(seq, "landmarks/000002.pts", "version: 1\nn_points: 68\n{\n}\n"); /* hand-made */
    if (run("import frames %s %s --id S1 --force", fr, c) != 0) fail_msg("%s", g_werr);
    char bdir[800];
    snprintf(bdir, sizeof bdir, "%s/backup", c);
    if (!find_one(bdir, "S1-", bak, sizeof bak)) fail_msg("no backup of S1 in %s (stderr: %s)", bdir, g_werr);
    assert_non_null(strstr(g_werr, bak)); /* the message says where */
    assert_string_equal(text_of(bak, "notes.txt"), "the subject blinks at frame 2\n");
    assert_string_equal(text_of(bak, "trace.alice.csv"), "frame,time,evaluation,activation\n1,0,0.1,0.2\n");
    assert_true(exists("%s/landmarks/000002.pts", bak));
    assert_false(exists("%s/frames", bak)); /* the import's own frames: removed, not kept */
    assert_false(exists("%s/notes.txt", seq));
    assert_true(exists("%s/frames/000003.png", seq));
    ef_remove_tree(tmp);
}

/* `import --id .import-ABCDEF` was accepted and `info --clean` then deleted that sequence as a
 * leftover; a hidden folder of that name that emofap did not make is not a leftover either. */
EF_TEST(test_staging_names)
{
    const char *tmp = ef_test_tmpdir("own-staging");
    char fr[700], c[700], p[900];
    snprintf(fr, sizeof fr, "%s/fr", tmp);
    snprintf(c, sizeof c, "%s/c", tmp);
    make_frames(fr, 2, 40, 30);
    assert_int_equal(run("import frames %s %s --id S1", fr, c), 0);
    assert_int_equal(run("import frames %s %s --id .import-ABCDEF", fr, c), 2);
    assert_non_null(strstr(g_werr, "not starting with '.'"));
    assert_false(exists("%s/seq/.import-ABCDEF", c));
    snprintf(p, sizeof p, "%s/seq/.import-QWERTY", c); /* the user's own hidden folder */
    mkdir_p(p);
    write_at(p, "mine.txt", "not emofap's\n");
    assert_int_equal(run("info %s --clean", c), 0);
    assert_string_equal(text_of(p, "mine.txt"), "not emofap's\n");
    /* and corpus.tsv naming a hidden id is refused with its line */
    ef_test_writef("id\temotion\tsplit\tn_frames\n.import-ABCDEF\tunknown\ttrain\t2\n", "%s/corpus.tsv", c);
    assert_int_equal(run("info %s", c), 2);
    assert_non_null(strstr(g_werr, "corpus.tsv:2"));
    ef_remove_tree(tmp);
}

/* train -o DIR deleted a model the user had trained separately into DIR (it matched *.ssdbn). */
EF_TEST(test_train_keeps_user_model)
{
    const char *tmp = ef_test_tmpdir("own-train");
    char models[700], p[900];
    snprintf(models, sizeof models, "%s/models", tmp);
    assert_int_equal(run("simulate %s/c --subjects 2 --frames 10:12", tmp), 0);
    if (run("train %s/c -o %s --states 2 --mixtures 1 --iters 2", tmp, models) != 0) fail_msg("%s", g_werr);
    /* the user's own model of an emotion the corpus does not train, and an edited one */
    char *happy = slurp(strcat(strcpy(p, models), "/happy.ssdbn"));
    assert_non_null(happy);
    write_at(models, "contempt.ssdbn", happy);
    write_at(models, "happy.ssdbn", happy); /* rewritten: no longer what train wrote */
    free(happy);
    if (run("train %s/c -o %s --states 2 --mixtures 1 --iters 2", tmp, models) != 0) fail_msg("%s", g_werr);
    assert_true(exists("%s/contempt.ssdbn", models)); /* kept: train did not write it */
    char bak[1200];
    if (!find_one(tmp, "models.backup-", bak, sizeof bak)) fail_msg("no backup of the edited model: %s", g_werr);
    assert_true(exists("%s/happy.ssdbn", bak));
    assert_non_null(strstr(g_werr, bak));
    ef_remove_tree(tmp);
}

/* render --force deleted the user's PNGs whose names matched the frame pattern. */
EF_TEST(test_render_force_keeps_user_pngs)
{
    const char *tmp = ef_test_tmpdir("own-render");
    char fap[700], out[700], face[1024], pts[1024], cmd[4096];
    snprintf(fap, sizeof fap, "%s/in.fap", tmp);
    snprintf(out, sizeof out, "%s/out", tmp);
    const char *av[16];
    if (!render_argv(av, face, pts, fap, out, 0)) {
        skip(); /* the shared faces are absent */
        return;
    }
    write_fap(fap, 4, 40);
    assert_int_equal(ef_fi_run(av, (const char *[]){"EF_FI_NTH=0", NULL}, g_werr, sizeof g_werr), 0);
    assert_true(exists("%s/000004.png", out));
    snprintf(cmd, sizeof cmd, "cp %s/000001.png %s/000099_mine.png && convert -size 8x8 xc:red %s/000002.png", out, out, out);
    assert_int_equal(system(cmd), 0);
    write_fap(fap, 3, 30);
    render_argv(av, face, pts, fap, out, 1);
    if (ef_fi_run(av, (const char *[]){"EF_FI_NTH=0", NULL}, g_werr, sizeof g_werr) != 0) fail_msg("%s", g_werr);
    assert_true(exists("%s/000099_mine.png", out)); /* matched [0-9]{6}*.png, but not render's */
    assert_false(exists("%s/000004.png", out));     /* render's own stale frame: removed */
    char bak[1200];
    if (!find_one(tmp, "out.backup-", bak, sizeof bak)) fail_msg("no backup of the edited frame: %s", g_werr);
    assert_true(exists("%s/000002.png", bak));
    ef_remove_tree(tmp);
}

/* ================================================================ 2. links and odd files ===== */

/* A lock file that is a symbolic link (or a hard link) was opened and truncated: the file it
 * named got the lock text. Per-sequence, corpus, and txn (models, landmarks) locks. */
EF_TEST(test_locks_refuse_links)
{
    const char *tmp = ef_test_tmpdir("own-locks");
    char c[700], victim[700], p[900], fr[700];
    snprintf(victim, sizeof victim, "%s/victim.txt", tmp);
    snprintf(fr, sizeof fr, "%s/fr", tmp);
    ef_test_write(victim, "precious\n");
    make_fapgen_corpus(tmp, c, sizeof c);
    /* the sequence lock */
    snprintf(p, sizeof p, "%s/seq/S1/.lock", c);
    assert_int_equal(symlink(victim, p), 0);
    assert_int_equal(run("fapgen %s --seq S1", c), 2);
    assert_non_null(strstr(g_werr, p));
    assert_non_null(strstr(g_werr, "symbolic link"));
    assert_string_equal(text_of(tmp, "victim.txt"), "precious\n");
    assert_false(exists("%s/seq/S1/faps.fap", c));
    unlink(p);
    assert_int_equal(link(victim, p), 0); /* a hard link to another file */
    assert_int_equal(run("fapgen %s --seq S1", c), 2);
    assert_non_null(strstr(g_werr, "hard link"));
    assert_string_equal(text_of(tmp, "victim.txt"), "precious\n");
    unlink(p);
    /* the corpus lock */
    make_frames(fr, 2, 40, 30);
    snprintf(p, sizeof p, "%s/.lock", c);
    assert_int_equal(symlink(victim, p), 0);
    assert_int_equal(run("import frames %s %s --id S3", fr, c), 2);
    assert_non_null(strstr(g_werr, p));
    assert_string_equal(text_of(tmp, "victim.txt"), "precious\n");
    assert_false(exists("%s/seq/S3", c));
    unlink(p);
    /* the txn lock of train -o DIR */
    assert_int_equal(run("simulate %s/sim --subjects 2 --frames 10:12", tmp), 0);
    snprintf(p, sizeof p, "%s/.models.lock", tmp);
    assert_int_equal(symlink(victim, p), 0);
    assert_int_equal(run("train %s/sim -o %s/models --states 2 --mixtures 1 --iters 1", tmp, tmp), 2);
    assert_non_null(strstr(g_werr, ".models.lock"));
    assert_string_equal(text_of(tmp, "victim.txt"), "precious\n");
    assert_false(exists("%s/models", tmp));
    /* a FIFO as the lock: refused at once (it is not waited on) */
    unlink(p);
    assert_int_equal(mkfifo(p, 0644), 0);
    assert_int_equal(run("train %s/sim -o %s/models --states 2 --mixtures 1 --iters 1", tmp, tmp), 2);
    assert_non_null(strstr(g_werr, "not a regular file"));
    ef_remove_tree(tmp);
}

/* A sequence folder (or seq/) that is a symbolic link was written through, outside the corpus. */
EF_TEST(test_no_write_through_linked_folders)
{
    const char *tmp = ef_test_tmpdir("own-linkdirs");
    char c[700], outside[700], p[900], q[900];
    snprintf(outside, sizeof outside, "%s/outside", tmp);
    make_fapgen_corpus(tmp, c, sizeof c);
    /* seq/S1 -> outside/S1 */
    mkdir_p(outside);
    snprintf(p, sizeof p, "%s/seq/S1", c);
    snprintf(q, sizeof q, "%s/S1", outside);
    assert_int_equal(rename(p, q), 0);
    assert_int_equal(symlink(q, p), 0);
    assert_int_equal(run("fapgen %s --seq S1", c), 2);
    assert_non_null(strstr(g_werr, "symbolic link"));
    assert_false(exists("%s/faps.fap", q));
    assert_false(exists("%s/.lock", q));
    unlink(p);
    assert_int_equal(rename(q, p), 0);
    /* seq/ -> outside/seq */
    snprintf(p, sizeof p, "%s/seq", c);
    snprintf(q, sizeof q, "%s/seq", outside);
    assert_int_equal(rename(p, q), 0);
    assert_int_equal(symlink(q, p), 0);
    assert_int_equal(run("fapgen %s --seq S2", c), 2);
    assert_non_null(strstr(g_werr, "symbolic link"));
    assert_false(exists("%s/S2/faps.fap", q));
    /* a target file that is a link: not written through, not replaced */
    unlink(p);
    assert_int_equal(rename(q, p), 0);
    char victim[700];
    snprintf(victim, sizeof victim, "%s/victim.fap", tmp);
    ef_test_write(victim, "precious\n");
    snprintf(p, sizeof p, "%s/seq/S2/faps.fap", c);
    assert_int_equal(symlink(victim, p), 0);
    assert_int_equal(run("fapgen %s --seq S2", c), 2);
    assert_non_null(strstr(g_werr, "faps.fap: is a symbolic link"));
    assert_string_equal(text_of(tmp, "victim.fap"), "precious\n");
    struct stat st;
    assert_int_equal(lstat(p, &st), 0);
    assert_true(S_ISLNK(st.st_mode)); /* the user's link is still a link */
    ef_remove_tree(tmp);
}

/* A .emofap that is a symbolic link received the annotator's autosave. */
EF_TEST(test_autosave_refuses_linked_emofap)
{
    const char *tmp = ef_test_tmpdir("own-emofap");
    char root[700], elsewhere[700], p[900];
    snprintf(root, sizeof root, "%s/c", tmp);
    snprintf(elsewhere, sizeof elsewhere, "%s/elsewhere", tmp);
    mkdir_p(root);
    mkdir_p(elsewhere);
    snprintf(p, sizeof p, "%s/.emofap", root);
    assert_int_equal(symlink(elsewhere, p), 0);
    EfTrace *t = ef_trace_new(2);
    assert_non_null(t);
    for (int i = 0; i < 2; i++) t->frame[i] = i + 1, t->time[i] = i * 0.04;
    assert_int_equal(ef_journal_save(root, "S1", "alice", t), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "symbolic link"));
    EfJournalSession s = {0};
    snprintf(s.seq, sizeof s.seq, "S1");
    assert_int_equal(ef_journal_write_session(root, &s), EF_ERR_USAGE);
    ef_trace_free(t);
    assert_false(exists("%s/autosave", elsewhere));
    assert_false(exists("%s/session.txt", elsewhere));
    ef_remove_tree(tmp);
}

/* A trace that is a FIFO was taken as missing, and the valid obs.csv was then removed. */
EF_TEST(test_trace_fifo_refused)
{
    const char *tmp = ef_test_tmpdir("own-fifo");
    char c[700], p[900];
    make_fapgen_corpus(tmp, c, sizeof c);
    if (run("fapgen %s --seq S1", c) != 0) fail_msg("%s", g_werr);
    char seq[800];
    snprintf(seq, sizeof seq, "%s/seq/S1", c);
    char *obs = strdup(text_of(seq, "obs.csv"));
    assert_true(strlen(obs) > 100);
    snprintf(p, sizeof p, "%s/trace.alice.csv", seq);
    unlink(p);
    assert_int_equal(mkfifo(p, 0644), 0);
    assert_int_equal(run("fapgen %s --seq S1", c), 2); /* bob's trace is still there */
    assert_non_null(strstr(g_werr, "trace.alice.csv: a trace that is not a regular file (a FIFO)"));
    assert_string_equal(text_of(seq, "obs.csv"), obs);
    free(obs);
    ef_remove_tree(tmp);
}

/* ================================================================ 4. stale state ===== */

/* After track --force the old .flags stayed and marked the tracker's new output as corrected by
 * hand; a frame of another size was tracked without a word. */
EF_TEST(test_track_force_moves_sidecars)
{
    const char *tmp = ef_test_tmpdir("own-track");
    char c[700], lm[800];
    make_video_corpus(tmp, c, sizeof c);
    snprintf(lm, sizeof lm, "%s/seq/S1/landmarks", c);
    if (run("track %s --seq S1", c) != 0) fail_msg("%s", g_werr);
    unsigned char flags[EF_SHAPE_N] = {0};
    flags[30] = EF_LM_CORRECTED;
    char p[900];
    snprintf(p, sizeof p, "%s/000003.flags", lm);
    assert_int_equal(ef_lmflags_write(p, flags), 0);
    if (run("track %s --seq S1 --force", c) != 0) fail_msg("%s", g_werr);
    assert_false(exists("%s/000003.flags", lm)); /* not beside the new tracker output */
    char bak[1200];
    snprintf(p, sizeof p, "%s/seq/S1", c);
    if (!find_one(p, "landmarks.bak-", bak, sizeof bak)) fail_msg("no landmarks backup: %s", g_werr);
    assert_true(exists("%s/000003.flags", bak));
    assert_true(exists("%s/000003.pts", bak));
    /* a frame of another size */
    char cmd[2000];
    snprintf(cmd, sizeof cmd, "convert %s/seq/S2/frames/000005.png -resize 50%% %s/seq/S2/frames/000005.png", c, c);
    assert_int_equal(system(cmd), 0);
    assert_int_equal(run("track %s --seq S2", c), 2);
    assert_non_null(strstr(g_werr, "000005.png"));
    assert_non_null(strstr(g_werr, "one frame size"));
    ef_remove_tree(tmp);
}

/* The annotator, after one corrupt .pts, loaded no frame after it, and T then Ctrl+S replaced
 * a valid hand-corrected frame (and emptied its flags); now the others load and a save never
 * replaces the file it could not read. */
EF_TEST(test_editor_never_saves_over_unread)
{
    const char *tmp = ef_test_tmpdir("own-lmedit");
    char dir[700], p[900];
    snprintf(dir, sizeof dir, "%s/landmarks", tmp);
    mkdir_p(dir);
    EfShape base;
    ef_test_make_face(&base);
    const char *names[5] = {"000001", "000002", "000003", "000004", "000005"};
    for (int f = 0; f < 5; f++) {
        snprintf(p, sizeof p, "%s/%s.pts", dir, names[f]);
        assert_int_equal(ef_pts_write(p, &base), 0);
    }
    write_at(dir, "000002.pts", "version: 1\nn_points: 68\n{\n1 2\n"); /* cut short */
    unsigned char flags[EF_SHAPE_N] = {0};
    flags[8] = EF_LM_CORRECTED;
    snprintf(p, sizeof p, "%s/000004.flags", dir);
    assert_int_equal(ef_lmflags_write(p, flags), 0);
    EfLmEdit *e = ef_lmedit_new(5);
    int nread = -1;
    assert_int_not_equal(ef_lmedit_load_dir(e, dir, names, 0, &nread), 0);
    assert_non_null(strstr(ef_error_message(), "000002.pts"));
    assert_int_equal(nread, 4);
    assert_true(ef_lmedit_has(e, 4) && ef_lmedit_has(e, 5));
    assert_true(ef_lmedit_corrected(e, 4));
    assert_true(ef_lmedit_unreadable(e, 2));
    /* T on frame 2 (a fit replaces its shape), then Ctrl+S: refused, nothing written */
    assert_int_equal(ef_lmedit_set(e, 2, &base, NULL), 0);
    char *before = snapshot(dir);
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 0, NULL), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "000002.pts: could not be read"));
    char *after = snapshot(dir);
    assert_string_equal(before, after);
    free(before);
    free(after);
    ef_lmedit_free(e);
    ef_remove_tree(tmp);
}

/* ================================================================ 5. messages ===== */

/* Traces with a UTF-8 BOM were refused by synth, fapgen and agree (documented as accepted). */
EF_TEST(test_bom_traces)
{
    const char *tmp = ef_test_tmpdir("own-bom");
    char c[700], seq[800], p[900];
    make_fapgen_corpus(tmp, c, sizeof c);
    snprintf(seq, sizeof seq, "%s/seq/S1", c);
    const char *bom_text = "\xEF\xBB\xBF" "frame,time,evaluation,activation\n";
    for (int k = 0; k < 2; k++) {
        snprintf(p, sizeof p, "%s/trace.%s.csv", seq, k ? "bob" : "alice");
        FILE *fp = fopen(p, "w");
        assert_non_null(fp);
        fputs(bom_text, fp);
        for (int f = 1; f <= 12; f++) fprintf(fp, "%d,%.2f,%.2f,%.2f\n", f, (f - 1) / 25.0, 0.03 * f * (k + 1), -0.02 * f);
        fclose(fp);
    }
    if (run("fapgen %s --seq S1", c) != 0) fail_msg("fapgen: %s", g_werr);
    if (run("agree %s --seq S1", c) != 0) fail_msg("agree: %s", g_werr);
    assert_int_equal(run("simulate %s/sim --subjects 2 --frames 10:12", tmp), 0);
    assert_int_equal(run("train %s/sim -o %s/models --states 2 --mixtures 1 --iters 1", tmp, tmp), 0);
    if (run("synth %s/models --emotion happy --trace %s/trace.alice.csv -o %s/a.fap", tmp, seq, tmp) != 0)
        fail_msg("synth: %s", g_werr);
    /* a long --obs name: the temporaries are shortened, never the user's name */
    char obs[600];
    snprintf(obs, sizeof obs, "%s/", tmp);
    while (strlen(obs) - strlen(tmp) - 1 < 240) strcat(obs, "o");
    strcat(obs, ".csv");
    if (run("synth %s/models --emotion happy --trace %s/trace.alice.csv -o %s/a.fap --obs %s --force", tmp, seq, tmp, obs) != 0)
        fail_msg("synth --obs (a %zu-byte name): %s", strlen(strrchr(obs, '/') + 1), g_werr);
    assert_true(ef_is_file(obs));
    ef_remove_tree(tmp);
}

/* render blamed the .fap ("frame 0: neutral shape ...") for a degenerate .pts. */
EF_TEST(test_render_blames_the_pts)
{
    EF_TEST_REQUIRE_DATA(data);
    const char *tmp = ef_test_tmpdir("own-blame");
    char fap[700], pts[700];
    snprintf(fap, sizeof fap, "%s/in.fap", tmp);
    snprintf(pts, sizeof pts, "%s/flat.pts", tmp);
    write_fap(fap, 3, 20);
    EfShape s;
    for (int k = 0; k < EF_SHAPE_N; k++) s.x[k] = 100, s.y[k] = 120;
    assert_int_equal(ef_pts_write(pts, &s), 0);
    assert_int_equal(run("render --face %s/faces/frl-london/smiling/001_08.jpg --landmarks %s --fap %s -o %s/o.mp4 --map none",
                         data, pts, fap, tmp), 2);
    if (!strstr(g_werr, "flat.pts: not usable as the neutral face")) fail_msg("%s", g_werr);
    assert_null(strstr(g_werr, "in.fap"));
    ef_remove_tree(tmp);
}

/* info listed a running track's staging folder as a leftover (and --clean would touch it). */
EF_TEST(test_info_skips_live_staging)
{
    const char *tmp = ef_test_tmpdir("own-live");
    char c[700], errp[800], p[900];
    make_video_corpus(tmp, c, sizeof c);
    snprintf(errp, sizeof errp, "%s/track.err", tmp);
    const char *argv[] = {EMOFAP, "track", c, "--seq", "S1", NULL};
    /* slowed at every write into the landmarks staging, so it is caught while it writes */
    pid_t pid = ef_fi_spawn(argv, (const char *[]){"EF_FI_DELAY_US=150000", "EF_FI_OPS=write,rename",
                                                     "EF_FI_PATH=*landmarks.new-*", NULL}, errp, -1);
    char stage[1200] = "";
    snprintf(p, sizeof p, "%s/seq/S1", c);
    for (int i = 0; i < 1500 && !find_one(p, ".landmarks.new-", stage, sizeof stage); i++) usleep(20000);
    if (!stage[0]) {
        kill(pid, SIGKILL);
        ef_fi_wait(pid);
        fail_msg("track never staged its landmarks");
    }
    assert_int_equal(run("info %s", c), 0);
    if (strstr(g_werr, ".landmarks.new-")) fail_msg("a live staging folder listed as a leftover: %s", g_werr);
    assert_int_equal(run("info %s --clean", c), 0);
    assert_true(exists("%s", stage)); /* untouched while track runs */
    kill(pid, SIGKILL);
    ef_fi_wait(pid);
    /* killed: now it is a leftover, and listed */
    assert_int_equal(run("info %s", c), 0);
    assert_non_null(strstr(g_werr, ".landmarks.new-"));
    ef_remove_tree(tmp);
}

#ifdef EF_HAVE_GUI
/* The top bar said "autosaved 0 s ago" while every autosave failed: a mode's failed autosave (the
 * landmarks') set no error, and the time of the last attempt counted as the last autosave. The
 * bar reads sh->autosave_err and sh->last_autosave (annotator/app.c). */
static int fake_autosave_rc;
static int fake_autosave(void *m)
{
    (void)m;
    return fake_autosave_rc ? ef_error_set(fake_autosave_rc, "/ro/.emofap/landmarks/S1: Read-only file system") : 0;
}

EF_TEST(test_top_bar_autosave_truth)
{
    static EfMode fake = {.name = "fake", .autosave = fake_autosave};
    EfShell *sh = calloc(1, sizeof *sh);
    assert_non_null(sh);
    int st = 1;
    sh->modes[EF_MODE_LANDMARKS] = &fake;
    sh->mode_state[EF_MODE_LANDMARKS] = &st;
    sh->clock = 10;
    assert_int_equal(ef_shell_autosave(sh), 0);
    assert_true(sh->last_autosave == 10);
    assert_string_equal(sh->autosave_err, "");
    fake_autosave_rc = EF_ERR_IO;
    sh->clock = 20;
    assert_int_equal(ef_shell_autosave(sh), EF_ERR_IO);
    assert_true(sh->last_autosave == 10); /* not "0 s ago" */
    assert_non_null(strstr(sh->autosave_err, "Read-only")); /* the bar says FAILED */
    fake_autosave_rc = 0;
    sh->clock = 30;
    assert_int_equal(ef_shell_autosave(sh), 0);
    assert_true(sh->last_autosave == 30);
    assert_string_equal(sh->autosave_err, "");
    free(sh);
}
#endif

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_import_force_keeps_user_files),
        cmocka_unit_test(test_staging_names),
        cmocka_unit_test(test_train_keeps_user_model),
        cmocka_unit_test(test_render_force_keeps_user_pngs),
        cmocka_unit_test(test_locks_refuse_links),
        cmocka_unit_test(test_no_write_through_linked_folders),
        cmocka_unit_test(test_autosave_refuses_linked_emofap),
        cmocka_unit_test(test_trace_fifo_refused),
        cmocka_unit_test(test_track_force_moves_sidecars),
        cmocka_unit_test(test_editor_never_saves_over_unread),
        cmocka_unit_test(test_bom_traces),
        cmocka_unit_test(test_render_blames_the_pts),
        cmocka_unit_test(test_info_skips_live_staging),
#ifdef EF_HAVE_GUI
        cmocka_unit_test(test_top_bar_autosave_truth),
#endif
    };
    return EF_TEST_RUN(tests, NULL, NULL);
}
