/* Helpers shared by the reliability tests (test_reliability.c, test_ownership.c,
 * test_commits.c): folder snapshots, small files, the emofap binary through the shell, and the
 * small corpora they run it on. Header-only (static inline), like testutil.h. */
#ifndef EF_TESTS_RELTEST_H
#define EF_TESTS_RELTEST_H

#include "tests/testutil.h"

/* test paths are short temporary folders; the fixed buffers are sized for them */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wformat-truncation"
#endif

#include <dirent.h>
#include <math.h>
#include <sys/stat.h>
#include <time.h>

#include "core/fap.h"
#include "core/fsutil.h"
#include "core/pts.h"
#include "tests/testface.h"

#define EMOFAP EF_EMOFAP_BIN

static inline void mkdir_p(const char *p) { assert_int_equal(ef_mkdirs(p), 0); }

/* ---- a byte-exact snapshot of a folder tree: "rel\n<len>\n<bytes>" per entry, sorted ---- */
typedef struct {
    char **v;
    int n;
} Snap;

static inline double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}
static inline void write_at(const char *dir, const char *rel, const char *text)
{
    char p[4096];
    snprintf(p, sizeof p, "%s/%s", dir, rel);
    ef_test_write(p, text);
}
/* Writes text at root/rel, making the folders of rel first (a fixture tree, a file a line). */
static inline void make_file(const char *root, const char *rel, const char *text)
{
    char p[4096];
    snprintf(p, sizeof p, "%s/%s", root, rel);
    char *slash = strrchr(p, '/');
    *slash = '\0';
    mkdir_p(p);
    *slash = '/';
    ef_test_write(p, text);
}
static inline char *slurp(const char *path)
{
    char *t = ef_read_file(path, 1 << 24, NULL);
    return t;
}
static inline void snap_walk(const char *root, const char *rel, Snap *s)
{
    char p[4096];
    snprintf(p, sizeof p, "%s%s%s", root, rel[0] ? "/" : "", rel);
    DIR *d = opendir(p);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        if (!strcmp(e->d_name, ".emofap-written")) continue; /* times of the files: not content */
        char r2[4096], full[4096];
        snprintf(r2, sizeof r2, "%s%s%s", rel, rel[0] ? "/" : "", e->d_name);
        snprintf(full, sizeof full, "%s/%s", root, r2);
        struct stat st;
        if (lstat(full, &st) != 0) continue;
        char *entry;
        if (S_ISDIR(st.st_mode)) {
            entry = malloc(strlen(r2) + 8);
            sprintf(entry, "%s/\n", r2);
            snap_walk(root, r2, s);
        } else {
            char *t = slurp(full);
            if (!t) t = strdup("<unreadable>");
            entry = malloc(strlen(r2) + strlen(t) + 32);
            sprintf(entry, "%s\n%zu\n%s", r2, strlen(t), t);
            free(t);
        }
        s->v = realloc(s->v, (size_t)(s->n + 1) * sizeof *s->v);
        s->v[s->n++] = entry;
    }
    closedir(d);
}
static inline int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }
static inline char *snapshot(const char *root)
{
    Snap s = {0};
    snap_walk(root, "", &s);
    if (s.n) qsort(s.v, (size_t)s.n, sizeof *s.v, cmp_str);
    size_t len = 1;
    for (int i = 0; i < s.n; i++) len += strlen(s.v[i]) + 1;
    char *out = calloc(1, len), *q = out;
    for (int i = 0; i < s.n; i++) {
        q += sprintf(q, "%s\x1e", s.v[i]);
        free(s.v[i]);
    }
    free(s.v);
    return out;
}
/* Hidden entries in parent other than lock files (leftovers of a commit). */
static inline int count_leftovers(const char *parent)
{
    DIR *d = opendir(parent);
    int n = 0;
    struct dirent *e;
    while (d && (e = readdir(d)) != NULL) {
        size_t l = strlen(e->d_name);
        if (e->d_name[0] != '.' || !strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        if (l > 5 && !strcmp(e->d_name + l - 5, ".lock")) continue;
        fprintf(stderr, "leftover: %s/%s\n", parent, e->d_name);
        n++;
    }
    if (d) closedir(d);
    return n;
}
/* Runs "emofap ARGS" through the shell (stdout to out, may be NULL); its stderr into g_werr. */
static char g_werr[32768];
static inline int emofap_sh(const char *args, const char *out)
{
    char cmd[6000];
    snprintf(cmd, sizeof cmd, "%s %s >%s", EMOFAP, args, out ? out : "/dev/null");
    return ef_test_run(cmd, g_werr, sizeof g_werr);
}
/* emofap_sh of the printf-formatted arguments ("emofap ARGS", stdout to out, may be NULL). */
static inline int emofap_run(const char *out, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static inline int emofap_run(const char *out, const char *fmt, ...)
{
    char args[6000];
    EF_TEST_FORMAT_ARGS(args, fmt);
    return emofap_sh(args, out);
}
static inline int count_ext(const char *dir, const char *ext)
{
    char **names = NULL;
    int n = 0;
    if (!ef_is_dir(dir) || ef_list_dir(dir, ext, &names, &n) != 0) return 0;
    ef_free_names(names, n);
    return n;
}
/* A corpus with two 12-frame sequences of the sample clip: S1 and S2 (same frames). */
static inline void make_video_corpus(const char *tmp, char *c, size_t csz)
{
    char a[4096];
    snprintf(c, csz, "%s/c", tmp);
    snprintf(a, sizeof a, "import video %s/sample_data/video/single_face.mp4 %s --id S1 --emotion happy", EF_SOURCE_DIR, c);
    assert_int_equal(emofap_sh(a, NULL), 0);
    snprintf(a, sizeof a,
             "cd %s && find seq/S1/frames -name '*.png' | sort | tail -n +13 | xargs rm -f && cp -a seq/S1 seq/S2 && "
             "printf 'id\\temotion\\tsplit\\tn_frames\\nS1\\thappy\\ttrain\\t12\\nS2\\thappy\\ttrain\\t12\\n' > corpus.tsv",
             c);
    assert_int_equal(system(a), 0);
}
static inline void write_trace(const char *dir, const char *rater, int n, double fps)
{
    char p[900];
    snprintf(p, sizeof p, "%s/trace.%s.csv", dir, rater);
    FILE *fp = fopen(p, "w");
    assert_non_null(fp);
    fprintf(fp, "frame,time,evaluation,activation\n");
    for (int f = 1; f <= n; f++) fprintf(fp, "%d,%.4f,%.3f,%.3f\n", f, (f - 1) / fps, 0.02 * f, -0.01 * f);
    fclose(fp);
}
/* A 12-frame sequence with landmarks (shapes of make_shape-like faces) made without a tracker. */
static inline void make_lm_corpus(const char *c)
{
    char p[900];
    mkdir_p(c);
    snprintf(p, sizeof p, "%s/corpus.tsv", c);
    ef_test_write(p, "id\temotion\tsplit\tn_frames\nS1\thappy\ttrain\t12\nS2\thappy\ttrain\t12\n");
    for (int s = 1; s <= 2; s++) {
        snprintf(p, sizeof p, "%s/seq/S%d/landmarks", c, s);
        mkdir_p(p);
        snprintf(p, sizeof p, "%s/seq/S%d/meta.txt", c, s);
        ef_test_write(p, "fps=25\n");
    }
}
/* make_lm_corpus at c = TMP/c (csz bytes) with landmarks: 12 frames of a face whose mouth
 * opens, S1 with traces of two raters (alice, bob). */
static inline void make_fapgen_corpus(const char *tmp, char *c, size_t csz)
{
    char p[900];
    snprintf(c, csz, "%s/c", tmp);
    make_lm_corpus(c);
    EfShape base;
    ef_test_make_face(&base);
    for (int s = 1; s <= 2; s++)
        for (int f = 1; f <= 12; f++) {
            EfShape sh = base;
            for (int k = 0; k < EF_SHAPE_N; k++) {
                sh.x[k] = 200 + 2 * sh.x[k];
                sh.y[k] = 200 + 2 * sh.y[k] + (k >= 48 ? 0.3 * f : 0);
            }
            snprintf(p, sizeof p, "%s/seq/S%d/landmarks/%06d.pts", c, s, f);
            assert_int_equal(ef_pts_write(p, &sh), 0);
        }
    snprintf(p, sizeof p, "%s/seq/S1", c);
    write_trace(p, "alice", 12, 25);
    write_trace(p, "bob", 12, 25);
}
/* 1 if the trees a and b hold the same entries with the same bytes (binary-safe, unlike
 * snapshot(), which stops at a NUL). */
static inline int same_tree(const char *a, const char *b)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "diff -r -x .emofap-written '%s' '%s' >/dev/null 2>&1", a, b);
    return system(cmd) == 0;
}
/* A FAP file of n frames that moves the 12 FAPs by amp. */
static inline void write_fap(const char *path, int n, double amp)
{
    EfFapSeq *f = ef_fap_new(n, 25, "rel");
    assert_non_null(f);
    for (int t = 0; t < n; t++) {
        double v[12];
        for (int k = 0; k < 12; k++) v[k] = amp * sin(0.7 * t + k) * (k % 3 ? 1 : -1);
        ef_fap_set12(f, t, v);
    }
    assert_int_equal(ef_fap_write(path, f), 0);
    ef_fap_free(f);
}

/* Two generations of `train -o DIR` for the commit tests: TMP/c a simulated corpus (2
 * subjects, 10-12 frames); models the old generation (2 states) and fresh the new one made
 * cleanly elsewhere (3 states, what `train TMP/c -o models --states 3 --mixtures 1 --iters
 * ITERS` makes), each with a README.txt that is not the program's; *old, *neu their
 * snapshots (the caller frees them). */
static inline void make_two_generations(const char *tmp, const char *models, const char *fresh, int iters, char **old, char **neu)
{
    char a[4096];
    snprintf(a, sizeof a, "simulate %s/c --subjects 2 --frames 10:12", tmp);
    assert_int_equal(emofap_sh(a, NULL), 0);
    snprintf(a, sizeof a, "train %s/c -o %s --states 2 --mixtures 1 --iters %d", tmp, models, iters);
    assert_int_equal(emofap_sh(a, NULL), 0);
    write_at(models, "README.txt", "my notes\n");
    *old = snapshot(models);
    snprintf(a, sizeof a, "train %s/c -o %s --states 3 --mixtures 1 --iters %d", tmp, fresh, iters);
    assert_int_equal(emofap_sh(a, NULL), 0);
    write_at(fresh, "README.txt", "my notes\n");
    *neu = snapshot(fresh);
}

/* The render command line for face/pts of the shared data (argv, NULL-ended, into av). */
static inline int render_argv(const char *av[16], char face[1024], char pts[1024], const char *fap, const char *out, int force)
{
    const char *data = ef_test_shared_data();
    if (!data) return 0;
    snprintf(face, 1024, "%s/faces/frl-london/smiling/001_08.jpg", data);
    snprintf(pts, 1024, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data);
    if (!ef_is_file(face) || !ef_is_file(pts)) return 0;
    int i = 0;
    av[i++] = EMOFAP, av[i++] = "render", av[i++] = "--face", av[i++] = face, av[i++] = "--landmarks", av[i++] = pts;
    av[i++] = "--fap", av[i++] = fap, av[i++] = "-o", av[i++] = out, av[i++] = "--map", av[i++] = "none";
    if (force) av[i++] = "--force";
    av[i] = NULL;
    return 1;
}

#endif
