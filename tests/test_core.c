/* Tests for core/: errors, text parsing, file helpers, the 68-point scheme, .pts. */
#include "tests/testutil.h"
#include "tests/testcorpus.h"

#include <ctype.h>
#include <math.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/ck.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/obs.h"
#include "core/trace.h"
#include "core/fsutil.h"
#include "core/pts.h"
#include "core/shape.h"
#include "core/suggest.h"
#include "core/tem.h"
#include "core/textio.h"
#include "core/image.h"
#include "plot/plot.h"

static void test_error_message_and_exit_codes(void **state)
{
    (void)state;
    assert_int_equal(ef_error_set(EF_ERR_FORMAT, "%s:%d: expected %d points", "a.pts", 3, 68), EF_ERR_FORMAT);
    assert_string_equal(ef_error_message(), "a.pts:3: expected 68 points");
    ef_error_prefix("import");
    assert_string_equal(ef_error_message(), "import: a.pts:3: expected 68 points");
    assert_int_equal(ef_error_exit_code(EF_ERR_FORMAT), 2);
    assert_int_equal(ef_error_exit_code(EF_ERR_USAGE), 2);
    assert_int_equal(ef_error_exit_code(EF_ERR_NOMEM), 1);
    assert_int_equal(ef_error_exit_code(EF_ERR_INTERNAL), 1);
    assert_int_equal(ef_error_exit_code(0), 0);
}

static void test_parse_numbers_strict(void **state)
{
    (void)state;
    double d;
    long l;
    assert_true(ef_parse_double(" 1.5e2 ", &d));
    assert_true(d == 150.0);
    assert_false(ef_parse_double("nan", &d));
    assert_false(ef_parse_double("inf", &d));
    assert_false(ef_parse_double("1e999", &d));
    assert_false(ef_parse_double("1.0x", &d));
    assert_false(ef_parse_double("", &d));
    assert_false(ef_parse_double("0x10", &d));
    assert_true(ef_parse_int("-42", &l));
    assert_int_equal(l, -42);
    assert_false(ef_parse_int("4.2", &l));
    assert_false(ef_parse_int("99999999999999999999999", &l));
}

static void test_mirror_table_is_an_involution_that_swaps_sides(void **state)
{
    (void)state;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        int j = ef_shape_mirror(i);
        assert_true(j >= 0 && j < EF_SHAPE_N);
        assert_int_equal(ef_shape_mirror(j), i);
    }
    assert_int_equal(ef_shape_mirror(EF_PT_REYE_OUTER), EF_PT_LEYE_OUTER);
    assert_int_equal(ef_shape_mirror(EF_PT_MOUTH_RCORNER), EF_PT_MOUTH_LCORNER);
    assert_int_equal(ef_shape_mirror(EF_PT_CHIN), EF_PT_CHIN);
    assert_int_equal(ef_shape_mirror(EF_PT_NOSE_BOTTOM), EF_PT_NOSE_BOTTOM);
}

static void test_pts_round_trip_and_errors(void **state)
{
    (void)state;
    const char *dir = ef_test_tmpdir("pts");
    char path[600];
    EfShape s, r;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s.x[i] = 100.125 + i;
        s.y[i] = 200.5 - 0.25 * i;
    }
    snprintf(path, sizeof path, "%s/a.pts", dir);
    assert_int_equal(ef_pts_write(path, &s), 0);
    assert_int_equal(ef_pts_read(path, &r), 0);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        assert_true(fabs(r.x[i] - s.x[i]) < 1e-9);
        assert_true(fabs(r.y[i] - s.y[i]) < 1e-9);
    }
    double *xy;
    int n;
    const char *bad[] = {
        "",                                             /* empty */
        "version: 2\nn_points: 1\n{\n1 2\n}\n",         /* wrong header */
        "version: 1\nn_points: 2\n{\n1 2\n}\n",         /* too few */
        "version: 1\nn_points: 1\n{\n1 2\n3 4\n}\n",    /* too many */
        "version: 1\nn_points: 1\n{\nnan 2\n}\n",       /* NaN */
        "version: 1\nn_points: 1\n{\n1 inf\n}\n",       /* inf */
        "version: 1\nn_points: 1\n{\n1e300 2\n}\n",     /* huge */
        "version: 1\nn_points: 1\n{\n1 2\n",            /* truncated */
        "version: 1\nn_points: -5\n{\n}\n",             /* negative count */
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        int rc = ef_pts_parse(bad[k], strlen(bad[k]), "bad.pts", &xy, &n);
        assert_int_equal(rc, EF_ERR_FORMAT);
        assert_non_null(strstr(ef_error_message(), "bad.pts:"));
    }
    const char garbage[] = "version: 1\n\0\x01\x02";
    assert_int_equal(ef_pts_parse(garbage, sizeof garbage - 1, "bin.pts", &xy, &n), EF_ERR_FORMAT);
    ef_remove_tree(dir);
}

static void test_atomic_write_replaces_only_regular_files(void **state)
{
    (void)state;
    char path[600], fifo[600];
    const char *dir = ef_test_tmpfile("atomic", "a.txt", path, sizeof path);
    assert_int_equal(ef_write_file_atomic(path, "one\n", 4), 0);
    assert_int_equal(ef_write_file_atomic(path, "two!\n", 5), 0);
    size_t len;
    char *t = ef_read_file(path, 100, &len);
    assert_non_null(t);
    assert_int_equal(len, 5);
    assert_memory_equal(t, "two!\n", 5);
    free(t);
    /* a FIFO and a folder are not swapped for a regular file */
    snprintf(fifo, sizeof fifo, "%s/pipe", dir);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    assert_int_equal(ef_write_file_atomic(fifo, "x", 1), EF_ERR_USAGE); /* exit 2, the path named */
    assert_non_null(strstr(ef_error_message(), "not a regular file"));
    struct stat st;
    assert_int_equal(stat(fifo, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_int_equal(ef_write_file_atomic(dir, "x", 1), EF_ERR_USAGE);
    assert_true(ef_is_dir(dir));
    /* no temporary file is left beside them */
    char **names = NULL;
    int n = 0;
    assert_int_equal(ef_list_dir(dir, NULL, &names, &n), 0);
    assert_int_equal(n, 1); /* a.txt (the FIFO is not a regular file) */
    ef_free_names(names, n);
    ef_remove_tree(dir);
}

static void test_pts_reads_ibug_fixtures(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char path[600];
    EfShape s;
    snprintf(path, sizeof path, "%s/landmarks/ibug-pts/einstein.pts", data);
    assert_int_equal(ef_pts_read(path, &s), 0);
    /* the chin is below the nose tip, the subject's left eye on the image right */
    assert_true(s.y[EF_PT_CHIN] > s.y[EF_PT_NOSE_TIP]);
    assert_true(s.x[EF_PT_LEYE_OUTER] > s.x[EF_PT_REYE_OUTER]);
}

/* Every malformed text in bad[] must fail with EF_ERR_FORMAT and a message naming "<path>:". */
typedef int (*ParseFn)(const char *text, size_t len, const char *path);
static void expect_all_rejected(ParseFn fn, const char *const *bad, size_t nbad, const char *path)
{
    char want[256];
    snprintf(want, sizeof want, "%s:", path);
    for (size_t k = 0; k < nbad; k++) {
        int rc = fn(bad[k], strlen(bad[k]), path);
        if (rc != EF_ERR_FORMAT || !strstr(ef_error_message(), want))
            fail_msg("case %zu was not rejected properly (rc %d, message '%s'):\n%s", k, rc, ef_error_message(), bad[k]);
    }
    /* binary garbage */
    const char garbage[] = "abc\0\x01\xff\xfe\n1,2";
    assert_int_equal(fn(garbage, sizeof garbage - 1, path), EF_ERR_FORMAT);
}

static int obs_parse_only(const char *t, size_t n, const char *p)
{
    EfObs *o = NULL;
    int rc = ef_obs_parse(t, n, p, &o);
    ef_obs_free(o);
    return rc;
}

#define OBS_HDR "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61\n"
#define OBS_LHDR "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61,emotion\n"

static void test_obs_parse_valid_and_round_trip(void **state)
{
    (void)state;
    const char *txt = OBS_HDR "1,0.5,-0.25,1,2,3,4,5,6,7,8,9,10,11,12\n"
                      "3,-1,1,0.1,-2e3,0,0,0,0,0,0,0,0,0,-12.5\r\n";
    EfObs *o = NULL;
    assert_int_equal(ef_obs_parse(txt, strlen(txt), "a.csv", &o), 0);
    assert_int_equal(o->n, 2);
    assert_int_equal(o->frame[1], 3);
    assert_true(o->x[0] == 0.5 && o->x[1] == -0.25 && o->x[2] == 1.0 && o->x[13] == 12.0);
    assert_true(o->x[14 + 3] == -2000.0 && o->x[14 + 13] == -12.5);
    assert_int_equal(ef_obs_fap_ids[0], 3);
    assert_int_equal(ef_obs_fap_ids[11], 61);
    ef_obs_free(o);

    /* awkward doubles survive a write/read bit-identically */
    char path[600];
    const char *dir = ef_test_tmpfile("obs", "obs.csv", path, sizeof path);
    EfObs *w = ef_obs_new(5);
    assert_non_null(w);
    assert_int_equal(w->frame[4], 5);
    unsigned s = 12345;
    for (int i = 0; i < 5 * EF_OBS_DIM; i++) {
        s = s * 1103515245u + 12345u;
        double v = ((double)s / 4294967296.0) * 2 - 1;   /* in [-1, 1) */
        w->x[i] = (i % EF_OBS_DIM) < 2 ? v / 3.0 : v * 1234.5678901234567;
    }
    w->x[0] = -0.0;
    w->x[1] = 1.0;
    w->x[2] = 5e-324;   /* smallest subnormal */
    assert_int_equal(ef_obs_write(path, w), 0);
    EfObs *r = NULL;
    assert_int_equal(ef_obs_read(path, &r), 0);
    assert_int_equal(r->n, 5);
    assert_memory_equal(r->frame, w->frame, 5 * sizeof(int));
    assert_memory_equal(r->x, w->x, 5 * EF_OBS_DIM * sizeof(double));
    ef_obs_free(r);
    w->x[0] = 1.5; /* E out of range: refused, nothing written over the good file */
    assert_int_equal(ef_obs_write(path, w), EF_ERR_RANGE);
    assert_int_equal(ef_obs_read(path, &r), 0);
    assert_null(r->label);
    ef_obs_free(r);
    /* the emotion column: written, read back, and the file without it still reads */
    w->x[0] = 0.5;
    assert_int_equal(ef_obs_set_labels(w), 0);
    assert_string_equal(w->label, "neutral");
    snprintf(w->label + 2 * EF_OBS_LABEL, EF_OBS_LABEL, "sadness");
    snprintf(w->label + 4 * EF_OBS_LABEL, EF_OBS_LABEL, "A_b.c-9");
    assert_int_equal(ef_obs_write(path, w), 0);
    assert_int_equal(ef_obs_read(path, &r), 0);
    assert_non_null(r->label);
    assert_memory_equal(r->x, w->x, 5 * EF_OBS_DIM * sizeof(double));
    for (int t = 0; t < 5; t++) assert_string_equal(r->label + t * EF_OBS_LABEL, w->label + t * EF_OBS_LABEL);
    ef_obs_free(r);
    snprintf(w->label + EF_OBS_LABEL, EF_OBS_LABEL, "two words");
    assert_int_equal(ef_obs_write(path, w), EF_ERR_RANGE);
    const char *lab = OBS_LHDR "1,0.5,-0.25,1,2,3,4,5,6,7,8,9,10,11,12,happy\n";
    assert_int_equal(ef_obs_parse(lab, strlen(lab), "l.csv", &r), 0);
    assert_string_equal(r->label, "happy");
    ef_obs_free(r);
    ef_obs_free(w);
    ef_remove_tree(dir);
}

/* ef_obs_read reads a file in blocks of 1 MiB of whole lines (core/obs.c): over a 2.6 MiB
 * table with CRLF line ends, no final newline and rows cut by the block boundaries, the same
 * table as ef_obs_parse of the whole text; an error past the first block names its true line. */
static void test_obs_read_in_blocks(void **state)
{
    (void)state;
    char path[600];
    const char *dir = ef_test_tmpfile("obs-blocks", "big.csv", path, sizeof path);
    const int n = 16000;
    size_t cap = (size_t)n * 400 + 256, len = 0;
    char *text = malloc(cap);
    assert_non_null(text);
    len += (size_t)snprintf(text + len, cap - len,
                            "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,"
                            "fap59,fap61\r\n");
    for (int t = 0; t < n; t++) {
        len += (size_t)snprintf(text + len, cap - len, "%d", t + 1);
        for (int k = 0; k < EF_OBS_DIM; k++)
            len += (size_t)snprintf(text + len, cap - len, ",%.15g", k < 2 ? sin(t * 0.01 + k) : 100.0 * cos(t * 0.003 * (k + 1)));
        if (t + 1 < n) len += (size_t)snprintf(text + len, cap - len, "\r\n");
    }
    assert_true(len > (size_t)5 << 19); /* more than two blocks */
    ef_test_write(path, text);
    EfObs *a = NULL, *b = NULL;
    assert_int_equal(ef_obs_parse(text, len, path, &a), 0);
    assert_int_equal(ef_obs_read(path, &b), 0);
    assert_int_equal(a->n, n);
    assert_int_equal(b->n, n);
    assert_memory_equal(a->frame, b->frame, (size_t)n * sizeof(int));
    assert_memory_equal(a->x, b->x, (size_t)n * EF_OBS_DIM * sizeof(double));
    ef_obs_free(a);
    ef_obs_free(b);
    /* a bad value on line 12001 (past the first block): both name that line */
    char *p = text;
    for (int l = 1; l < 12001; l++) p = strchr(p, '\n') + 1;
    p = strchr(p, ',') + 1;
    *p = 'x';
    ef_test_write(path, text);
    assert_int_equal(ef_obs_read(path, &b), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "big.csv:12001:"));
    assert_int_equal(ef_obs_parse(text, len, path, &a), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "big.csv:12001:"));
    free(text);
    ef_remove_tree(dir);
}

static void test_obs_rejects_malformed(void **state)
{
    (void)state;
    const char *bad[] = {
        "",                                                              /* empty */
        "\n\n",                                                          /* blank only */
        "frame,e,a\n1,0,0\n",                                            /* wrong header */
        OBS_HDR,                                                         /* no rows */
        OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11\n",                       /* 14 columns */
        OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12,13\n",                 /* 16 columns */
        OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,nan\n",                   /* NaN */
        OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,inf\n",                   /* inf */
        OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,1e300\n",                 /* huge */
        OBS_HDR "1,1e400,0,1,2,3,4,5,6,7,8,9,10,11,12\n",                /* overflow */
        OBS_HDR "1,1.5,0,1,2,3,4,5,6,7,8,9,10,11,12\n",                  /* E out of [-1,1] */
        OBS_HDR "1,0,-1.01,1,2,3,4,5,6,7,8,9,10,11,12\n",                /* A out of [-1,1] */
        OBS_HDR "2,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n1,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n", /* decreasing */
        OBS_HDR "1.5,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n",                  /* fractional frame */
        OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n2,0,0,1,2,3,4",       /* truncated */
        OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12x\n",                   /* junk */
        OBS_HDR "1,0,0,,2,3,4,5,6,7,8,9,10,11,12\n",                     /* empty cell */
        OBS_LHDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n",                   /* no label */
        OBS_LHDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12,\n",                  /* empty label */
        OBS_LHDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12,sad face\n",          /* a blank in the label */
        OBS_LHDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12,abcdefghijklmnopqrstuvwxyz0123456\n", /* 32 characters */
        OBS_LHDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12,happy,x\n",           /* 17 columns */
        OBS_LHDR,                                                        /* no rows */
    };
    expect_all_rejected(obs_parse_only, bad, sizeof bad / sizeof bad[0], "bad_obs.csv");
    EfObs *o = NULL;
    const char *t = OBS_HDR "1,0,0,1,2,3,4,5,6,7,8,9,10,11,12\n2,0,0,1,2\n";
    ef_obs_parse(t, strlen(t), "x.csv", &o);
    assert_non_null(strstr(ef_error_message(), "x.csv:3:"));
    assert_null(o);
}

static int fap_parse_only(const char *t, size_t n, const char *p)
{
    EfFapSeq *f = NULL;
    int rc = ef_fap_parse(t, n, p, &f);
    ef_fap_free(f);
    return rc;
}

/* A mask line with the given FAP ids (1-based) set. */
static void mask_line(char *out, const int *ids, int n)
{
    int m[EF_FAP_COUNT] = {0};
    for (int i = 0; i < n; i++) m[ids[i] - 1] = 1;
    out[0] = '\0';
    for (int k = 0; k < EF_FAP_COUNT; k++) strcat(out, k ? (m[k] ? " 1" : " 0") : (m[k] ? "1" : "0"));
}

static void test_fap_parse_write_round_trip(void **state)
{
    (void)state;
    char m1[200], m2[200], m0[200], txt[2000];
    int ids1[] = {3, 19, 61};
    int ids2[] = {68};
    mask_line(m1, ids1, 3);
    mask_line(m2, ids2, 1);
    mask_line(m0, NULL, 0);
    snprintf(txt, sizeof txt, "# written by hand\n2.1 happy_01 25 3\n%s\n0 120 -45 7\n%s\n1 -100000\n%s\n2\n", m1, m2, m0);
    EfFapSeq *f = NULL;
    assert_int_equal(ef_fap_parse(txt, strlen(txt), "a.fap", &f), 0);
    assert_string_equal(f->name, "happy_01");
    assert_true(f->fps == 25.0);
    assert_int_equal(f->n_frames, 3);
    assert_int_equal(f->mask[2], 1);
    assert_int_equal(f->value[2], 120);
    assert_int_equal(f->value[18], -45);
    assert_int_equal(f->value[60], 7);
    assert_int_equal(f->mask[0], 0);
    assert_int_equal(f->value[68 + 67], -100000);
    for (int k = 0; k < 68; k++) assert_int_equal(f->mask[2 * 68 + k], 0);

    /* what we write is, byte for byte, the Xface/Greta layout */
    char path[600];
    const char *dir = ef_test_tmpfile("fap", "faps.fap", path, sizeof path);
    assert_int_equal(ef_fap_write(path, f), 0);
    size_t len;
    char *back = ef_read_file(path, 1 << 20, &len);
    char want[2000];
    snprintf(want, sizeof want, "2.1 happy_01 25 3\n%s\n0 120 -45 7\n%s\n1 -100000\n%s\n2\n", m1, m2, m0);
    assert_string_equal(back, want);
    free(back);
    EfFapSeq *g = NULL;
    assert_int_equal(ef_fap_read(path, &g), 0);
    assert_memory_equal(g->mask, f->mask, 3 * 68);
    assert_memory_equal(g->value, f->value, 3 * 68 * sizeof(int));
    ef_fap_free(g);
    ef_fap_free(f);

    /* a non-integral fps round-trips too; names with blanks are made one word */
    EfFapSeq *h = ef_fap_new(1, 29.97, "my seq");
    assert_non_null(h);
    assert_string_equal(h->name, "my_seq");
    h->mask[2] = 1;
    h->value[2] = -3;
    assert_int_equal(ef_fap_write(path, h), 0);
    assert_int_equal(ef_fap_read(path, &g), 0);
    assert_true(g->fps == 29.97);
    assert_int_equal(g->value[2], -3);
    ef_fap_free(g);
    h->value[2] = 200000; /* beyond +-100000: refused */
    assert_int_equal(ef_fap_write(path, h), EF_ERR_RANGE);
    h->value[2] = 0;
    h->mask[0] = 1;       /* viseme: refused */
    assert_int_equal(ef_fap_write(path, h), EF_ERR_RANGE);
    ef_fap_free(h);
    ef_remove_tree(dir);
}

static void test_fap_rejects_malformed(void **state)
{
    (void)state;
    static char b[20][1200];
    char m1[200], m0[200];
    int ids[] = {3, 5};
    mask_line(m1, ids, 2);
    mask_line(m0, NULL, 0);
    int k = 0;
    snprintf(b[k++], 1200, "%s", "");                                         /* empty */
    snprintf(b[k++], 1200, "2.0 x 25 1\n%s\n0\n", m0);                        /* wrong version */
    snprintf(b[k++], 1200, "2.1 x 25\n%s\n0\n", m0);                          /* header fields */
    snprintf(b[k++], 1200, "2.1 x nan 1\n%s\n0\n", m0);                       /* NaN fps */
    snprintf(b[k++], 1200, "2.1 x 25 2\n%s\n0 1 2\n", m1);                    /* truncated: 1 of 2 frames */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n", m1);                           /* mask without values */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s 0\n0\n", m0);                      /* 69 flags */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0 1\n", m1);                      /* too few values */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0 1 2 3\n", m1);                  /* too many values */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0 1 2.5\n", m1);                  /* not an integer */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0 1 999999\n", m1);               /* huge */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0 1 inf\n", m1);                  /* inf */
    snprintf(b[k++], 1200, "2.1 x 25 2\n%s\n0\n%s\n5\n", m0, m0);             /* frame jump */
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0\n%s\n1\n", m0, m0);             /* more frames than header */
    snprintf(b[k++], 1200, "2.1 x 25 99999999\n%s\n0\n", m0);                 /* absurd frame count */
    int hl[] = {1};
    char mh[200];
    mask_line(mh, hl, 1);
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0 1\n", mh);                     /* high-level FAP 1 */
    m0[0] = '2';
    snprintf(b[k++], 1200, "2.1 x 25 1\n%s\n0\n", m0);                        /* flag not 0/1 */
    const char *bad[20];
    for (int i = 0; i < k; i++) bad[i] = b[i];
    expect_all_rejected(fap_parse_only, bad, (size_t)k, "bad.fap");
}

static int trace_parse_only(const char *t, size_t n, const char *p)
{
    EfTrace *tr = NULL;
    int rc = ef_trace_parse(t, n, p, &tr);
    ef_trace_free(tr);
    return rc;
}

static void test_trace_round_trip_and_resample(void **state)
{
    (void)state;
    const char *txt = "frame,time,evaluation,activation\n1,0,0,1\n2,0.5,1,-1\n4,1.5,-1,0\n";
    EfTrace *t = NULL;
    assert_int_equal(ef_trace_parse(txt, strlen(txt), "t.csv", &t), 0);
    assert_int_equal(t->n, 3);
    assert_int_equal(t->frame[2], 4);
    assert_true(t->time[2] == 1.5 && t->e[1] == 1.0 && t->a[1] == -1.0);

    /* resample at 4 fps onto 8 frames: times 0, .25, ..., 1.75; hand-computed values */
    EfTrace *r = NULL;
    assert_int_equal(ef_trace_resample(t, 4.0, 8, &r), 0);
    const double we[8] = {0, 0.5, 1, 0.5, 0, -0.5, -1, -1};
    const double wa[8] = {1, 0, -1, -0.75, -0.5, -0.25, 0, 0};
    for (int f = 0; f < 8; f++) {
        assert_int_equal(r->frame[f], f + 1);
        assert_true(fabs(r->time[f] - 0.25 * f) < 1e-15);
        if (fabs(r->e[f] - we[f]) > 1e-12 || fabs(r->a[f] - wa[f]) > 1e-12)
            fail_msg("frame %d: got (%g, %g), want (%g, %g)", f + 1, r->e[f], r->a[f], we[f], wa[f]);
    }
    ef_trace_free(r);
    assert_int_equal(ef_trace_resample(t, 0, 8, &r), EF_ERR_RANGE);
    assert_null(r);
    /* frame 3 is missing (frames 1, 2, 4): filled halfway between frames 2 and 4 */
    int added = -1;
    assert_int_equal(ef_trace_fill_gaps(t, &r, &added), 0);
    assert_int_equal(added, 1);
    assert_int_equal(r->n, 4);
    for (int f = 0; f < 4; f++) assert_int_equal(r->frame[f], f + 1);
    assert_true(r->time[2] == 1.0 && r->e[2] == 0.0 && r->a[2] == -0.5);
    assert_true(r->time[3] == 1.5 && r->e[3] == -1.0 && r->a[3] == 0.0 && r->e[1] == 1.0);
    ef_trace_free(r);
    r = NULL;

    char path[600];
    const char *dir = ef_test_tmpfile("trace", "trace.r1.csv", path, sizeof path);
    EfTrace *w = ef_trace_new(50);
    for (int i = 0; i < 50; i++) {
        w->frame[i] = i + 1;
        w->time[i] = i / 29.97;
        w->e[i] = sin(i * 0.37) / 1.0000001;
        w->a[i] = cos(i * 0.11) / 3.0;
    }
    assert_int_equal(ef_trace_write(path, w), 0);
    EfTrace *b = NULL;
    assert_int_equal(ef_trace_read(path, &b), 0);
    assert_int_equal(b->n, 50);
    assert_memory_equal(b->frame, w->frame, 50 * sizeof(int));
    assert_memory_equal(b->time, w->time, 50 * sizeof(double));
    assert_memory_equal(b->e, w->e, 50 * sizeof(double));
    assert_memory_equal(b->a, w->a, 50 * sizeof(double));
    ef_trace_free(b);
    ef_trace_free(w);
    ef_trace_free(r);
    ef_trace_free(t);
    ef_remove_tree(dir);
}

static void test_trace_rejects_malformed(void **state)
{
    (void)state;
    const char *H = "frame,time,evaluation,activation\n";
    static char b[16][256];
    const char *rows[] = {
        NULL,                  /* empty file */
        "",                    /* header only */
        "1,0,0\n",             /* 3 columns */
        "1,0,0,0,0\n",         /* 5 columns */
        "1,0,nan,0\n",         /* NaN */
        "1,0,0,inf\n",         /* inf */
        "1,1e308,0,0\n",       /* huge time */
        "1,0,1.5,0\n",         /* out of [-1,1] */
        "0,0,0,0\n",           /* frame 0 */
        "2,0,0,0\n1,1,0,0\n",  /* decreasing frames */
        "1,1,0,0\n2,0.5,0,0\n",/* time backwards */
        "1,0,0,0\n2,0.1,0",    /* truncated */
        "1,-1,0,0\n",          /* negative time */
    };
    int k = 0;
    snprintf(b[k++], 256, "%s", "");
    snprintf(b[k++], 256, "frame;time;evaluation;activation\n1;0;0;0\n"); /* wrong header */
    for (size_t i = 1; i < sizeof rows / sizeof rows[0]; i++) snprintf(b[k++], 256, "%s%s", H, rows[i]);
    const char *bad[16];
    for (int i = 0; i < k; i++) bad[i] = b[i];
    expect_all_rejected(trace_parse_only, bad, (size_t)k, "bad_trace.csv");
}

static int carma_parse_only(const char *t, size_t n, const char *p)
{
    double *s = NULL, *v = NULL;
    int cnt;
    int rc = ef_carma_parse(t, n, p, &s, &v, &cnt);
    free(s);
    free(v);
    return rc;
}

#define CARMA_HDR "Filename,Lower Label,Upper Label,Minimum Value,Midpoint Value,Maximum Value,Number of Steps,Second,Rating\n"

static void test_carma_parse_import_export(void **state)
{
    (void)state;
    const char *txt = CARMA_HDR "clip.avi,lo,hi,-100,0,100,9,1,50\n"
                      "clip.avi,lo,hi,-100,0,100,9,2,-100\nclip.avi,lo,hi,-100,0,100,9,3,0\n";
    double *s = NULL, *v = NULL;
    int n = 0;
    assert_int_equal(ef_carma_parse(txt, strlen(txt), "c.csv", &s, &v, &n), 0);
    assert_int_equal(n, 3);
    assert_true(s[0] == 1 && s[2] == 3);
    assert_true(v[0] == 0.5 && v[1] == -1.0 && v[2] == 0.0);
    free(s);
    free(v);

    const char *bad[] = {
        "",
        "Filename,Rating\nx,1\n",
        CARMA_HDR,
        CARMA_HDR "a,lo,hi,-100,0,100,9,1\n",
        CARMA_HDR "a,lo,hi,-100,0,100,9,1,nan\n",
        CARMA_HDR "a,lo,hi,-100,0,100,9,1,inf\n",
        CARMA_HDR "a,lo,hi,-100,0,100,9,1,1e300\n",
        CARMA_HDR "a,lo,hi,-100,0,100,9,1,150\n",
        CARMA_HDR "a,lo,hi,100,0,-100,9,1,0\n",
        CARMA_HDR "a,lo,hi,-100,0,100,9,2,0\na,lo,hi,-100,0,100,9,1,0\n",
        CARMA_HDR "a,lo,hi,-100,0,100,9,1,0\na,lo,hi,-10,0,10,9,2,0\n",
        CARMA_HDR "a,lo,hi,-100,0,100,9,1,0\na,lo,hi,-100,0,1",
    };
    expect_all_rejected(carma_parse_only, bad, sizeof bad / sizeof bad[0], "bad_carma.csv");

    /* import at 2 fps: frames at t = 0, .5, 1, ..., 3; hold before second 1, interpolate after */
    const char *dir = ef_test_tmpdir("carma");
    char pe[600], pa[600], px[600];
    snprintf(pe, sizeof pe, "%s/e.csv", dir);
    snprintf(pa, sizeof pa, "%s/a.csv", dir);
    snprintf(px, sizeof px, "%s/x.csv", dir);
    ef_test_write(pe, txt);
    EfTrace *t = NULL;
    assert_int_equal(ef_carma_import(pe, NULL, 2.0, &t), 0);
    assert_int_equal(t->n, 7);
    const double we[7] = {0.5, 0.5, 0.5, -0.25, -1, -0.5, 0};
    for (int f = 0; f < 7; f++) {
        assert_true(fabs(t->e[f] - we[f]) < 1e-12);
        assert_true(t->a[f] == 0.0);
    }
    /* export: second k = mean of samples in [k-1, k): (.5+.5)/2, (.5-.25)/2, (-1-.5+0)/3 */
    assert_int_equal(ef_carma_export(px, t, 0, "clip.avi"), 0);
    assert_int_equal(carma_parse_only("", 0, "x"), EF_ERR_FORMAT);
    size_t len;
    char *back = ef_read_file(px, 1 << 20, &len);
    assert_int_equal(ef_carma_parse(back, len, px, &s, &v, &n), 0);
    assert_int_equal(n, 3);
    assert_true(fabs(v[0] - 0.5) < 1e-12 && fabs(v[1] - 0.125) < 1e-12 && fabs(v[2] + 0.5) < 1e-12);
    assert_non_null(strstr(back, "clip.avi,very negative,very positive,-100,0,100,9,1,50\n"));
    free(back);
    free(s);
    free(v);
    ef_trace_free(t);
    assert_int_equal(ef_carma_import(NULL, NULL, 25, &t), EF_ERR_USAGE);
    ef_test_write(pa, CARMA_HDR "a,lo,hi,-100,0,100,9,1,nan\n");
    assert_int_equal(ef_carma_import(pe, pa, 25, &t), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "a.csv:2:"));
    ef_remove_tree(dir);
}

static void test_carma_reads_real_ratings(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char pe[600], pa[600];
    snprintf(pe, sizeof pe, "%s/traces/carma/2F10_08_AP.csv", data);
    snprintf(pa, sizeof pa, "%s/traces/carma/2F10_08_JG.csv", data);
    size_t len;
    char *text = ef_read_file(pe, 1 << 20, &len);
    assert_non_null(text);
    double *s, *v;
    int n;
    assert_int_equal(ef_carma_parse(text, len, pe, &s, &v, &n), 0);
    free(text);
    assert_int_equal(n, 42);  /* 43 lines, one header */
    assert_true(s[0] == 1.0 && s[41] == 42.0);
    assert_true(fabs(v[0] - 0.078010475) < 1e-12);   /* first rating 7.8010475 on -100..100 */
    EfTrace *t = NULL;
    assert_int_equal(ef_carma_import(pe, pa, 25, &t), 0);
    assert_int_equal(t->n, 42 * 25 + 1);
    assert_true(fabs(t->e[25] - v[0]) < 1e-12);       /* t = 1 s lands on second 1 */
    free(s);
    free(v);
    ef_trace_free(t);
}

static int corpus_parse_only(const char *t, size_t n, const char *p)
{
    EfCorpus *c = NULL;
    int rc = ef_corpus_parse_tsv(t, n, p, &c);
    ef_corpus_free(c);
    return rc;
}

/* The optimal-string-alignment distance by its recursive definition (an independent
 * computation: from the front, memoised), case-insensitive like ef_suggest_distance. */
static int osa_rec(const char *a, int la, const char *b, int lb, int memo[8][8])
{
    if (la == 0) return lb;
    if (lb == 0) return la;
    if (memo[la][lb] >= 0) return memo[la][lb];
    const int ca = tolower((unsigned char)a[la - 1]), cb = tolower((unsigned char)b[lb - 1]);
    int v = osa_rec(a, la - 1, b, lb - 1, memo) + (ca != cb);
    int w = osa_rec(a, la - 1, b, lb, memo) + 1;
    if (w < v) v = w;
    w = osa_rec(a, la, b, lb - 1, memo) + 1;
    if (w < v) v = w;
    if (la > 1 && lb > 1 && ca == tolower((unsigned char)b[lb - 2]) && tolower((unsigned char)a[la - 2]) == cb) {
        w = osa_rec(a, la - 2, b, lb - 2, memo) + 1;
        if (w < v) v = w;
    }
    return memo[la][lb] = v;
}

/* The names a "no sequence / no model" message offers (core/suggest.h): the distance against
 * its recursive definition on 2000 random pairs; the nearest (typos, prefixes, ties in order,
 * at most 3), every name of a short list, a count for a long one, none. */
static void test_suggest(void **state)
{
    (void)state;
    assert_int_equal(ef_suggest_distance("kitten", "sitting"), 3);
    assert_int_equal(ef_suggest_distance("ca", "ac"), 1);
    assert_int_equal(ef_suggest_distance("Happy", "happy"), 0);
    assert_int_equal(ef_suggest_distance("", "abc"), 3);
    unsigned seed = 7;
    for (int k = 0; k < 2000; k++) {
        char a[8], b[8];
        int la = (int)((seed = seed * 1103515245u + 12345u) >> 16) % 7, lb = (int)((seed = seed * 1103515245u + 12345u) >> 16) % 7;
        for (int i = 0; i < la; i++) a[i] = "abC"[((seed = seed * 1103515245u + 12345u) >> 16) % 3];
        for (int i = 0; i < lb; i++) b[i] = "aBc"[((seed = seed * 1103515245u + 12345u) >> 16) % 3];
        a[la] = b[lb] = '\0';
        int memo[8][8];
        memset(memo, -1, sizeof memo);
        assert_int_equal(ef_suggest_distance(a, b), osa_rec(a, la, b, lb, memo));
    }
    char out[256];
    const char *models[] = {"anger", "happy", "sadness", "surprise"};
    ef_suggest("happpy", models, 4, "models", out, sizeof out);
    assert_string_equal(out, "nearest: happy");
    ef_suggest("xyz", models, 4, "models", out, sizeof out);
    assert_string_equal(out, "models: anger, happy, sadness, surprise");
    const char *seqs[] = {"S010_001", "S005_002", "S005_001", "S005_010", "S005_011", "hv1", "hvv2", "a", "b", "c"};
    ef_suggest("S005", seqs, 10, "sequences", out, sizeof out); /* prefixes, in order, at most 3 */
    assert_string_equal(out, "nearest: S005_002, S005_001, S005_010");
    ef_suggest("hvv", seqs, 10, "sequences", out, sizeof out); /* hv1 and hvv2 1 away; a/b/c 3 */
    assert_string_equal(out, "nearest: hv1, hvv2");
    ef_suggest("zzzzzz", seqs, 10, "sequences", out, sizeof out);
    assert_string_equal(out, "10 sequences, none close");
    ef_suggest("x", NULL, 0, "sequences", out, sizeof out);
    assert_string_equal(out, "no sequences");
    char small[16];
    ef_suggest("xyz", models, 4, "models", small, sizeof small); /* truncated, still a string */
    assert_string_equal(small, "models: ange...");
}

/* A new corpus in a fresh folder (root, cap bytes) holding the n ids (happy, train, 3 frames). */
static EfCorpus *new_corpus(const char *tag, char *root, size_t cap, const char *const *ids, int n)
{
    snprintf(root, cap, "%s/c", ef_test_tmpdir(tag));
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    for (int i = 0; i < n; i++) ef_test_corpus_put(c, ids[i], "happy", "train", 3);
    return c;
}

/* The one "no sequence" message and the selection of sequences (core/corpus.h). */
static void test_corpus_lookup_select(void **state)
{
    (void)state;
    char root[600];
    const char *ids[] = {"hv1", "hvv2", "S005_001"};
    EfCorpus *c = new_corpus("corpus-sel", root, sizeof root, ids, 3);
    assert_int_equal(ef_corpus_lookup(c, "hvv2"), ef_corpus_find(c, "hvv2"));
    assert_int_equal(ef_corpus_lookup(c, "hvv"), EF_ERR_NOTFOUND);
    char want[800];
    snprintf(want, sizeof want, "%s: no sequence 'hvv' in corpus.tsv (nearest: hv1, hvv2)", root);
    assert_string_equal(ef_error_message(), want);
    int *idx = NULL, n = -1;
    assert_int_equal(ef_corpus_select(c, NULL, 0, &idx, &n), 0); /* all, in corpus order */
    assert_int_equal(n, 3);
    for (int i = 0; i < 3; i++) assert_int_equal(idx[i], i);
    free(idx);
    const char *given[] = {"S005_001", "hv1", "S005_001"};
    assert_int_equal(ef_corpus_select(c, given, 3, &idx, &n), 0); /* given order, repeat once */
    assert_int_equal(n, 2);
    assert_int_equal(idx[0], ef_corpus_find(c, "S005_001"));
    assert_int_equal(idx[1], ef_corpus_find(c, "hv1"));
    free(idx);
    const char *typo[] = {"hv1", "S005_01"};
    assert_int_equal(ef_corpus_select(c, typo, 2, &idx, &n), EF_ERR_NOTFOUND);
    assert_null(idx);
    assert_int_equal(n, 0);
    assert_non_null(strstr(ef_error_message(), "'S005_01' in corpus.tsv (nearest: S005_001)"));
    ef_corpus_free(c);
    ef_remove_tree(root);
}

/* What a sequence has on disk (ef_corpus_seq_status, for info and the browser): image files
 * (not notes) in frames/, .pts in landmarks/, the raters sorted, faps/obs, fps from meta.txt;
 * a sequence without a folder has nothing. */
static void test_corpus_seq_status(void **state)
{
    (void)state;
    char root[600], p[800];
    const char *ids[] = {"a", "b"};
    EfCorpus *c = new_corpus("corpus-status", root, sizeof root, ids, 2);
    assert_int_equal(ef_corpus_make_seq_dirs(c, "a"), 0);
    EfImage *img = ef_image_new(4, 4, 3, EF_PIX_U8);
    for (int i = 1; i <= 2; i++) {
        snprintf(p, sizeof p, "%s/seq/a/frames/%06d.png", root, i);
        assert_int_equal(ef_image_write(p, img), 0);
        snprintf(p, sizeof p, "%s/seq/a/landmarks/%06d.pts", root, i);
        ef_test_write(p, "x\n");
    }
    ef_image_free(img);
    const char *files[] = {"frames/notes.txt", "trace.zed.csv", "trace.amy.csv", "faps.fap", "meta.txt"};
    const char *text[] = {"n\n", "x\n", "x\n", "x\n", "fps=12.5\n"};
    for (int i = 0; i < 5; i++) {
        snprintf(p, sizeof p, "%s/seq/a/%s", root, files[i]);
        ef_test_write(p, text[i]);
    }
    EfCorpusSeqStatus st;
    assert_int_equal(ef_corpus_seq_status(c, "a", &st), 0);
    assert_int_equal(st.n_frames_on_disk, 2);
    assert_int_equal(st.n_landmarks, 2);
    assert_int_equal(st.n_raters, 2);
    assert_string_equal(st.raters[0], "amy");
    assert_string_equal(st.raters[1], "zed");
    assert_true(st.has_faps && !st.has_obs);
    assert_true(st.fps == 12.5);
    assert_int_equal(ef_corpus_seq_status(c, "b", &st), 0); /* no folder */
    assert_true(st.n_frames_on_disk == 0 && st.n_landmarks == 0 && st.n_raters == 0 && !st.has_faps && st.fps == 25);
    ef_corpus_free(c);
    ef_remove_tree(root);
}

static void test_corpus_create_put_save_open(void **state)
{
    (void)state;
    const char *dir = ef_test_tmpdir("corpus");
    char root[600], p[700];
    snprintf(root, sizeof root, "%s/c", dir);
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    assert_int_equal(ef_corpus_count(c), 0);
    EfCorpusSeq s = {"S010_002", "happy", "train", 20};
    assert_int_equal(ef_corpus_put(c, &s), 0);
    EfCorpusSeq s2 = {"S005_001", "unknown", "train", 11};
    assert_int_equal(ef_corpus_put(c, &s2), 0);
    EfCorpusSeq s3 = {"S005_002", "disgust", "train", 7};
    assert_int_equal(ef_corpus_put(c, &s3), 0);
    s.n_frames = 21;
    assert_int_equal(ef_corpus_put(c, &s), 0);      /* replace */
    assert_int_equal(ef_corpus_count(c), 3);
    EfCorpusSeq bad = {"a/b", "happy", "train", 1};
    assert_int_equal(ef_corpus_put(c, &bad), EF_ERR_RANGE);
    EfCorpusSeq bad2 = {"ok", "Happy", "train", 1};
    assert_int_equal(ef_corpus_put(c, &bad2), EF_ERR_RANGE);
    assert_int_equal(ef_corpus_find(c, "S005_001"), 0);
    assert_int_equal(ef_corpus_find(c, "S010_002"), 2);
    assert_int_equal(ef_corpus_find(c, "nope"), -1);
    assert_int_equal(ef_corpus_make_seq_dirs(c, "S005_001"), 0);
    assert_int_equal(ef_corpus_seq_path(c, "S005_001", "frames", p, sizeof p), 0);
    assert_true(ef_is_dir(p));
    assert_true(ef_corpus_seq_fps(c, "S005_001") == 25.0);
    assert_int_equal(ef_corpus_seq_path(c, "S005_001", "meta.txt", p, sizeof p), 0);
    ef_test_write(p, "source=x.mp4\nfps=29.97\n");
    assert_true(ef_corpus_seq_fps(c, "S005_001") == 29.97);

    /* the split hash: FNV-1a 32 of "S005" computed independently:
     * FNV-1a("a") = 0xe40c292c (the published test vector) */
    assert_int_equal(ef_corpus_fnv1a32("a", 1), 0xe40c292cu);
    assert_int_equal(ef_corpus_fnv1a32("", 0), 0x811c9dc5u);
    ef_corpus_split_by_subject(c, 0.5);
    assert_string_equal(ef_corpus_seq(c, 0)->split, ef_corpus_seq(c, 1)->split); /* same subject S005 */
    ef_corpus_split_by_subject(c, 0.0);
    for (int i = 0; i < 3; i++) assert_string_equal(ef_corpus_seq(c, i)->split, "train");
    ef_corpus_split_by_subject(c, 1.0);
    for (int i = 0; i < 3; i++) assert_string_equal(ef_corpus_seq(c, i)->split, "test");
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);

    c = ef_corpus_open(root);
    assert_non_null(c);
    assert_int_equal(ef_corpus_count(c), 3);
    assert_string_equal(ef_corpus_seq(c, 2)->id, "S010_002");
    assert_int_equal(ef_corpus_seq(c, 2)->n_frames, 21);
    assert_string_equal(ef_corpus_seq(c, 1)->emotion, "disgust");
    assert_int_equal(ef_corpus_remove(c, "S005_002"), 0);
    assert_int_equal(ef_corpus_remove(c, "S005_002"), EF_ERR_NOTFOUND);
    assert_int_equal(ef_corpus_count(c), 2);
    ef_corpus_free(c);
    snprintf(p, sizeof p, "%s/c/corpus.tsv", dir);
    size_t len;
    char *txt = ef_read_file(p, 1 << 20, &len);
    assert_string_equal(txt, "id\temotion\tsplit\tn_frames\nS005_001\tunknown\ttest\t11\nS005_002\tdisgust\ttest\t7\n"
                             "S010_002\thappy\ttest\t21\n");
    free(txt);
    snprintf(p, sizeof p, "%s/none", dir);
    assert_null(ef_corpus_open(p));
    assert_int_equal(ef_error_code(), EF_ERR_NOTFOUND);
    ef_remove_tree(dir);
}

static void test_corpus_split_fraction_is_roughly_honoured(void **state)
{
    (void)state;
    int ntest = 0;
    char id[32];
    for (int s = 0; s < 1000; s++) {
        snprintf(id, sizeof id, "S%03d_001", s);
        ntest += ef_corpus_subject_is_test(id, 0.2);
    }
    /* a hash that spreads subjects gives ~200 of 1000; a broken one gives 0 or 1000 */
    assert_in_range(ntest, 150, 250);
}

static void test_corpus_rejects_malformed(void **state)
{
    (void)state;
    const char *H = "id\temotion\tsplit\tn_frames\n";
    static char b[12][256];
    const char *rows[] = {
        "a\thappy\ttrain\n",             /* 3 columns */
        "a\thappy\ttrain\t1\tx\n",       /* 5 columns */
        "a/b\thappy\ttrain\t1\n",        /* bad id */
        "a\tHAPPY\ttrain\t1\n",          /* bad emotion */
        "a\thappy\tdev\t1\n",            /* bad split */
        "a\thappy\ttrain\t-1\n",         /* negative */
        "a\thappy\ttrain\t1e9\n",        /* not an int */
        "a\thappy\ttrain\t999999999999\n", /* huge */
        "a\thappy\ttrain\t1\na\tsad\ttest\t2\n", /* duplicate */
        "a\thappy\ttr",                  /* truncated */
    };
    int k = 0;
    snprintf(b[k++], 256, "%s", "");
    snprintf(b[k++], 256, "id,emotion,split,n_frames\na,happy,train,1\n");
    for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) snprintf(b[k++], 256, "%s%s", H, rows[i]);
    const char *bad[12];
    for (int i = 0; i < k; i++) bad[i] = b[i];
    expect_all_rejected(corpus_parse_only, bad, (size_t)k, "corpus.tsv");
}

static int tem_parse_only(const char *t, size_t n, const char *p)
{
    double *xy = NULL;
    int cnt;
    int rc = ef_tem_parse(t, n, p, &xy, &cnt);
    free(xy);
    return rc;
}

static void test_tem_parse_valid_and_malformed(void **state)
{
    (void)state;
    const char *ok = "3\n1.5\t2\n3 4.25\n-5\t6e1\n2\n0\n2\n0 1\n";   /* + a contour section */
    double *xy = NULL;
    int n = 0;
    assert_int_equal(ef_tem_parse(ok, strlen(ok), "a.tem", &xy, &n), 0);
    assert_int_equal(n, 3);
    assert_true(xy[0] == 1.5 && xy[1] == 2 && xy[3] == 4.25 && xy[4] == -5 && xy[5] == 60);
    free(xy);
    const char *bad[] = {
        "",                       /* empty */
        "x\n1 2\n",               /* header not a number */
        "0\n",                    /* zero points */
        "-3\n1 2\n",              /* negative count */
        "2.5\n1 2\n3 4\n",        /* fractional count */
        "999999\n1 2\n",          /* huge count */
        "2\n1 2\n",               /* truncated */
        "2\n1 2\n3\n",            /* one column */
        "2\n1 2\n3 4 5\n",        /* three columns */
        "2\n1 2\nnan 4\n",        /* NaN */
        "2\n1 2\n3 -inf\n",       /* inf */
        "2\n1 2\n3 1e300\n",      /* huge */
        "2\n1 2\n\n3 4\n",        /* blank line inside the points */
    };
    expect_all_rejected(tem_parse_only, bad, sizeof bad / sizeof bad[0], "bad.tem");
    /* the converter wants exactly the 189-point template */
    double few[20] = {0};
    EfShape s;
    assert_int_equal(ef_tem_to_ibug68(few, 10, &s), EF_ERR_FORMAT);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_non_null(ef_tem_ibug68_rule(i));
    assert_null(ef_tem_ibug68_rule(68));
}

/* The template's own mean coordinates (FRL-template-points.csv, columns n,name,x,y,sym). */
static int read_template_csv(const char *path, double *xy)
{
    FILE *fp = fopen(path, "r");
    if (!fp) return -1;
    char line[512];
    int n = 0;
    if (!fgets(line, sizeof line, fp)) n = -1;
    while (n >= 0 && fgets(line, sizeof line, fp)) {
        /* the name may contain commas: x and y are the 3rd and 2nd fields from the end */
        char *f[64];
        int k = 0;
        for (char *p = strtok(line, ","); p && k < 64; p = strtok(NULL, ",")) f[k++] = p;
        if (k < 5 || n >= 189) {
            n = -1;
            break;
        }
        xy[2 * n] = atof(f[k - 3]);
        xy[2 * n + 1] = atof(f[k - 2]);
        n++;
    }
    fclose(fp);
    return n;
}

/* Checks that the converted points land where their names say. */
static void check_named_geometry(const EfShape *s, const char *what)
{
    double lx = 0, rx = 0;
    for (int i = 0; i < 6; i++) {
        rx += s->x[EF_REYE_BEGIN + i] / 6;
        lx += s->x[EF_LEYE_BEGIN + i] / 6;
    }
    if (!(lx > rx)) fail_msg("%s: subject's left eye is not on the image right", what);
    /* eye corners in order along x, outer corners outside the inner ones */
    if (!(s->x[36] < s->x[39] && s->x[39] < s->x[42] && s->x[42] < s->x[45])) fail_msg("%s: eye corners out of order", what);
    /* eye region: corners between the brows and the nose tip, eyelids top above bottom */
    for (int i = EF_REYE_BEGIN; i < EF_LEYE_END; i++) {
        int brow = i < EF_LEYE_BEGIN ? EF_RBROW_BEGIN : EF_LBROW_BEGIN;
        /* the middle of each brow is above every point of its eye; its ends (which droop in some
         * faces) above the bottom of the eye */
        double cy = -1e9; /* the lowest point of the eye (face 033's brow tail is at eye level) */
        for (int k = 0; k < 6; k++) {
            double y = s->y[(i < EF_LEYE_BEGIN ? EF_REYE_BEGIN : EF_LEYE_BEGIN) + k];
            if (y > cy) cy = y;
        }
        for (int b = brow + 1; b < brow + 4; b++)
            if (!(s->y[b] < s->y[i])) fail_msg("%s: brow point %d is not above eye point %d", what, b, i);
        if (!(s->y[brow] < cy && s->y[brow + 4] < cy)) fail_msg("%s: brow ends %d/%d not above the bottom of the eye", what, brow, brow + 4);
        if (!(s->y[i] < s->y[EF_PT_NOSE_TIP])) fail_msg("%s: eye point %d is not above the nose tip", what, i);
    }
    const int lid[4][2] = {{37, 41}, {38, 40}, {43, 47}, {44, 46}};
    for (int k = 0; k < 4; k++)
        if (!(s->y[lid[k][0]] < s->y[lid[k][1]])) fail_msg("%s: upper lid %d not above lower lid %d", what, lid[k][0], lid[k][1]);
    /* mouth corners either side of the lip centres */
    const int centres[] = {51, 57, 62, 66};
    for (int k = 0; k < 4; k++)
        if (!(s->x[48] < s->x[centres[k]] && s->x[centres[k]] < s->x[54]))
            fail_msg("%s: lip centre %d not between the mouth corners", what, centres[k]);
    if (!(s->x[48] <= s->x[60] && s->x[64] <= s->x[54])) fail_msg("%s: inner mouth corners outside the outer ones", what);
    /* inner lip lines touch when the mouth is closed: allow 1% of the eye distance of overlap */
    double tol = 0.01 * ef_shape_interocular_outer(s);
    if (!(s->y[51] < s->y[62] && s->y[62] <= s->y[66] + tol && s->y[66] < s->y[57])) fail_msg("%s: lips out of order vertically", what);
    /* nose: bridge top above the tip above the bottom; the wings either side */
    if (!(s->y[27] < s->y[30] && s->y[30] < s->y[33])) fail_msg("%s: nose points out of order", what);
    if (!(s->x[31] < s->x[33] && s->x[33] < s->x[35])) fail_msg("%s: nose wings not either side", what);
    if (!(s->y[33] < s->y[51])) fail_msg("%s: nose bottom not above the upper lip", what);
    /* chin lowest of all; the jaw ends outermost */
    for (int i = 0; i < EF_SHAPE_N; i++) {
        if (i != EF_PT_CHIN && !(s->y[i] < s->y[EF_PT_CHIN])) fail_msg("%s: point %d is below the chin", what, i);
        if (i >= 17 && !(s->x[0] < s->x[i] && s->x[i] < s->x[16])) fail_msg("%s: point %d outside the jaw ends", what, i);
    }
}

static void test_tem_to_ibug68_on_template_means(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char path[600];
    double t[2 * 189];
    snprintf(path, sizeof path, "%s/faces/frl-london/FRL-template-points.csv", data);
    assert_int_equal(read_template_csv(path, t), 189);
    EfShape s;
    assert_int_equal(ef_tem_to_ibug68(t, 189, &s), 0);
    check_named_geometry(&s, "template means");
    /* copied points are the template's (eye corners, mouth corners, chin, lip centres) */
    const int copy[][2] = {{36, 18}, {39, 22}, {42, 23}, {45, 27}, {48, 87}, {54, 93}, {8, 129}, {51, 90}, {57, 106}, {33, 55}, {26, 82}};
    for (size_t k = 0; k < sizeof copy / sizeof copy[0]; k++) {
        assert_true(s.x[copy[k][0]] == t[2 * copy[k][1]]);
        assert_true(s.y[copy[k][0]] == t[2 * copy[k][1] + 1]);
    }
    /* interpolated points, recomputed by hand from the rules in docs/formats.md */
    double ix = t[2 * 87] + 0.25 * (0.5 * (t[2 * 94] + t[2 * 99]) - t[2 * 87]);
    assert_true(fabs(s.x[60] - ix) < 1e-9);
    double tipy = 0.5 * (t[2 * 54 + 1] + t[2 * 60 + 1]);
    tipy += 0.25 * (t[2 * 55 + 1] - tipy);
    assert_true(fabs(s.y[30] - tipy) < 1e-9);
    /* arc-length resampling: point 4 is halfway along the image-left jaw polyline */
    const int jaw[] = {109, 185, 110, 186, 111, 125, 126, 127, 128, 129};
    double len = 0, seg[9];
    for (int k = 0; k < 9; k++) {
        seg[k] = hypot(t[2 * jaw[k + 1]] - t[2 * jaw[k]], t[2 * jaw[k + 1] + 1] - t[2 * jaw[k] + 1]);
        len += seg[k];
    }
    double acc = 0;
    int k = 0;
    while (acc + seg[k] < len / 2) acc += seg[k++];
    double w = (len / 2 - acc) / seg[k];
    double hx = t[2 * jaw[k]] + w * (t[2 * jaw[k + 1]] - t[2 * jaw[k]]);
    assert_true(fabs(s.x[4] - hx) < 1e-9);
    /* the subject's left eye uses the template's "right" (image-right) points */
    assert_true(s.x[45] > s.x[42] && s.x[42] > 225.0 && s.x[39] < 225.0);
}

/* Similarity transform of a onto b fitted on the points idx (least squares). */
static void align_similarity(const EfShape *a, const EfShape *b, const int *idx, int m, EfShape *out)
{
    double ax = 0, ay = 0, bx = 0, by = 0;
    for (int k = 0; k < m; k++) {
        ax += a->x[idx[k]] / m;
        ay += a->y[idx[k]] / m;
        bx += b->x[idx[k]] / m;
        by += b->y[idx[k]] / m;
    }
    double sc = 0, ss = 0, nn = 0;
    for (int k = 0; k < m; k++) {
        double x = a->x[idx[k]] - ax, y = a->y[idx[k]] - ay, u = b->x[idx[k]] - bx, v = b->y[idx[k]] - by;
        sc += x * u + y * v;
        ss += x * v - y * u;
        nn += x * x + y * y;
    }
    double c = sc / nn, sn = ss / nn;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        double x = a->x[i] - ax, y = a->y[i] - ay;
        out->x[i] = bx + c * x - sn * y;
        out->y[i] = by + sn * x + c * y;
    }
}

static void test_tem_to_ibug68_on_london_faces(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    char dir[600], path[800];
    snprintf(dir, sizeof dir, "%s/faces/frl-london/neutral", data);
    char **names = NULL;
    int nn = 0;
    assert_int_equal(ef_list_dir(dir, ".tem", &names, &nn), 0);
    assert_true(nn >= 100);
    double sum_err = 0, sum_stable = 0;
    int ncmp = 0, ndrawn = 0;
    const int stable[] = {36, 39, 42, 45, 27, 30, 31, 33, 35};
    for (int f = 0; f < nn; f++) {
        EfShape s, d, al;
        snprintf(path, sizeof path, "%s/%s", dir, names[f]);
        if (ef_tem_read_ibug68(path, &s) != 0) fail_msg("%s", ef_error_message());
        check_named_geometry(&s, names[f]);
        /* loose sanity check against dlib's 68 points on the same person smiling (a different
         * photo and expression): align on eyes and nose, compare */
        char id[16];
        snprintf(id, sizeof id, "%.3s", names[f]);
        snprintf(path, sizeof path, "%s/faces/frl-london/smiling-dlib68/%s_08.pts", data, id);
        if (ef_pts_read(path, &d) == 0) {
            align_similarity(&s, &d, stable, 9, &al);
            double io = ef_shape_interocular_outer(&d), e = 0, es = 0;
            for (int i = 0; i < EF_SHAPE_N; i++) e += hypot(al.x[i] - d.x[i], al.y[i] - d.y[i]) / io / EF_SHAPE_N;
            for (int i = 36; i < 48; i++) es += hypot(al.x[i] - d.x[i], al.y[i] - d.y[i]) / io / 12;
            sum_err += e;
            sum_stable += es;
            ncmp++;
        }
        /* overlays for people to look at: test-output/tem68_NNN.png */
        if (ndrawn < 3) {
            double *xy = NULL;
            int n = 0;
            snprintf(path, sizeof path, "%s/%s", dir, names[f]);
            assert_int_equal(ef_tem_read(path, &xy, &n), 0);
            snprintf(path, sizeof path, "%s/%.6s.jpg", dir, names[f]);
            EfImage *img = ef_image_read(path, 3);
            if (img) {
                double p68[2 * EF_SHAPE_N];
                for (int i = 0; i < EF_SHAPE_N; i++) {
                    p68[2 * i] = s.x[i];
                    p68[2 * i + 1] = s.y[i];
                }
                EfPlotPointSet sets[2] = {{xy, n, 1, 0, 0, 1.5, 0}, {p68, EF_SHAPE_N, 0, 1, 0, 2.0, 1}};
                snprintf(path, sizeof path, "%s/tem68_%s.png", ef_test_output_dir(), id);
                assert_int_equal(ef_plot_points_png(path, img, sets, 2, "red: FRL 189 (.tem), green: converted iBUG 68"), 0);
                ef_image_free(img);
                ndrawn++;
            }
            free(xy);
        }
    }
    ef_free_names(names, nn);
    assert_true(ncmp >= 100);
    /* measured: 0.036 over all 68 points, 0.019 over the eyes (mouth and jaw move with the smile) */
    fprintf(stderr, "tem->68 vs dlib (smiling, aligned on eyes+nose): mean %.4f, eyes %.4f (x outer-eye distance), %d faces\n",
            sum_err / ncmp, sum_stable / ncmp, ncmp);
    assert_true(sum_err / ncmp < 0.06);
    assert_true(sum_stable / ncmp < 0.03);
}

static int ck_lm_parse_only(const char *t, size_t n, const char *p)
{
    EfShape s;
    return ef_ck_landmarks_parse(t, n, p, &s);
}

static int ck_emo_parse_only(const char *t, size_t n, const char *p)
{
    int c;
    return ef_ck_emotion_parse(t, n, p, &c);
}

/* 68 CK+-style lines; line `bad_line` (1-based, 0 = none) replaced by `bad`. */
static char *ck_landmarks_text(int npts, int bad_line, const char *bad)
{
    char *t = malloc(8192);
    t[0] = '\0';
    for (int i = 0; i < npts; i++) {
        char l[128];
        if (i + 1 == bad_line) snprintf(l, sizeof l, "%s\n", bad);
        else snprintf(l, sizeof l, "   %.7e   %.7e\n", 200.0 + i, 150.5 + 2 * i);
        strcat(t, l);
    }
    return t;
}

static void test_ck_landmarks_and_emotion(void **state)
{
    (void)state;
    char *t = ck_landmarks_text(68, 0, NULL);
    EfShape s;
    assert_int_equal(ef_ck_landmarks_parse(t, strlen(t), "a_landmarks.txt", &s), 0);
    assert_true(s.x[0] == 200.0 && s.y[0] == 150.5 && s.x[67] == 267.0 && s.y[67] == 150.5 + 134);
    assert_non_null(strstr(t, "   2.0000000e+02   1.5050000e+02\n"));   /* the CK+ look */
    free(t);
    const char *bads[][2] = {{"nan 1", "NaN"}, {"1 inf", "inf"}, {"1e300 2", "huge"}, {"1 2 3", "3 columns"},
                             {"1", "1 column"}, {"1,2", "comma"}, {"", "blank line"}};
    char *cases[16];
    int k = 0;
    cases[k++] = strdup("");
    cases[k++] = ck_landmarks_text(67, 0, NULL);   /* truncated */
    cases[k++] = ck_landmarks_text(69, 0, NULL);   /* too many */
    for (size_t i = 0; i < sizeof bads / sizeof bads[0]; i++) cases[k++] = ck_landmarks_text(68, 30, bads[i][0]);
    expect_all_rejected(ck_lm_parse_only, (const char *const *)cases, (size_t)k, "S005_001_00000001_landmarks.txt");
    ef_ck_landmarks_parse(cases[k - 1], strlen(cases[k - 1]), "x.txt", &s);
    assert_non_null(strstr(ef_error_message(), "x.txt:30:"));
    for (int i = 0; i < k; i++) free(cases[i]);

    int code = -1;
    const char *e = "   3.0000000e+00\n";
    assert_int_equal(ef_ck_emotion_parse(e, strlen(e), "e.txt", &code), 0);
    assert_int_equal(code, 3);
    assert_string_equal(ef_ck_emotion_name(code), "disgust");
    const char *names[8] = {"neutral", "anger", "contempt", "disgust", "fear", "happy", "sadness", "surprise"};
    for (int c = 0; c < 8; c++) {
        char txt[64];
        snprintf(txt, sizeof txt, "   %.7e\n", (double)c);
        assert_int_equal(ef_ck_emotion_parse(txt, strlen(txt), "e.txt", &code), 0);
        assert_int_equal(code, c);
        assert_string_equal(ef_ck_emotion_name(c), names[c]);
    }
    assert_null(ef_ck_emotion_name(8));
    assert_null(ef_ck_emotion_name(-1));
    const char *ebad[] = {"", "\n \n", "8.0000000e+00\n", "-1\n", "3.5\n", "nan\n", "inf\n", "1e300\n", "3 4\n",
                          "3\n4\n", "happy\n"};
    expect_all_rejected(ck_emo_parse_only, ebad, sizeof ebad / sizeof ebad[0], "S005_001_00000011_emotion.txt");
}

static void test_ck_scan_tree(void **state)
{
    (void)state;
    const char *dir = ef_test_tmpdir("ckscan");
    char p[800];
    const char *mk[] = {"cohn-kanade-images/S005/001", "cohn-kanade-images/S005/002", "cohn-kanade-images/S010/001",
                        "cohn-kanade-images/S010/003", "Landmarks/S005/001", "Emotion/S005/001"};
    for (size_t i = 0; i < sizeof mk / sizeof mk[0]; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, mk[i]);
        assert_int_equal(ef_mkdirs(p), 0);
    }
    for (int f = 1; f <= 3; f++) {
        snprintf(p, sizeof p, "%s/cohn-kanade-images/S005/001/S005_001_%08d.png", dir, f);
        ef_test_write(p, "x");
        if (f != 2) {
            snprintf(p, sizeof p, "%s/Landmarks/S005/001/S005_001_%08d_landmarks.txt", dir, f);
            ef_test_write(p, "x");
        }
    }
    snprintf(p, sizeof p, "%s/cohn-kanade-images/S005/002/S005_002_00000001.png", dir);
    ef_test_write(p, "x");
    snprintf(p, sizeof p, "%s/cohn-kanade-images/S005/002/.DS_Store", dir);
    ef_test_write(p, "x");
    snprintf(p, sizeof p, "%s/cohn-kanade-images/S010/001/S010_001_00000001.png", dir);
    ef_test_write(p, "x");
    snprintf(p, sizeof p, "%s/Emotion/S005/001/S005_001_00000003_emotion.txt", dir);
    ef_test_write(p, "   5.0000000e+00\n");
    /* S010/003 has no images: not a sequence */
    EfCkSeq *seqs = NULL;
    int n = 0;
    assert_int_equal(ef_ck_scan(dir, &seqs, &n), 0);
    assert_int_equal(n, 3);
    assert_string_equal(seqs[0].id, "S005_001");
    assert_string_equal(seqs[0].subject, "S005");
    assert_int_equal(seqs[0].n_frames, 3);
    assert_non_null(strstr(seqs[0].frames[1], "S005_001_00000002.png"));
    assert_non_null(seqs[0].landmarks[0]);
    assert_null(seqs[0].landmarks[1]);
    assert_non_null(strstr(seqs[0].landmarks[2], "S005_001_00000003_landmarks.txt"));
    assert_non_null(seqs[0].emotion_path);
    assert_string_equal(seqs[1].id, "S005_002");
    assert_int_equal(seqs[1].n_frames, 1);
    assert_null(seqs[1].emotion_path);
    assert_string_equal(seqs[2].id, "S010_001");
    ef_ck_free_seqs(seqs, n);
    /* two emotion files in one sequence: refused */
    snprintf(p, sizeof p, "%s/Emotion/S005/001/S005_001_00000002_emotion.txt", dir);
    ef_test_write(p, "1\n");
    assert_int_equal(ef_ck_scan(dir, &seqs, &n), EF_ERR_FORMAT);
    snprintf(p, sizeof p, "%s/nothing", dir);
    assert_int_equal(ef_ck_scan(p, &seqs, &n), EF_ERR_NOTFOUND);
    ef_remove_tree(dir);
}

/* docs/formats.md carries the same FRL -> iBUG 68 table as the code. */
static void test_tem_rules_documented(void **state)
{
    (void)state;
    size_t len;
    char *doc = ef_read_file(EF_SOURCE_DIR "/docs/formats.md", 1 << 20, &len);
    assert_non_null(doc);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        char row[512];
        snprintf(row, sizeof row, "| %d | `%s` | %s |", i, ef_shape_point_name(i), ef_tem_ibug68_rule(i));
        if (!strstr(doc, row)) fail_msg("docs/formats.md lacks the row: %s", row);
    }
    free(doc);
}

/* The temporaries of killed runs (NAME + PID + ...) go when their process is gone, those of a
 * live process stay; ef_image_list_dir keeps only images (render --side-by-side reads it). */
static void test_dead_partials_and_image_list(void **state)
{
    (void)state;
    const char *d = ef_test_tmpdir("partials");
    pid_t child = fork();
    assert_true(child >= 0);
    if (child == 0) _exit(0);
    int st;
    assert_int_equal(waitpid(child, &st, 0), child); /* its pid is now free: a dead run's */
    char p[1024];
    snprintf(p, sizeof p, "%s/.v.mp4.partial-%ld.mp4", d, (long)child);
    ef_test_write(p, "dead");
    snprintf(p, sizeof p, "%s/.v.mp4.partial-%ld.mp4", d, (long)getppid());
    ef_test_write(p, "alive"); /* the test runner's parent is alive */
    snprintf(p, sizeof p, "%s/.v.mp4.partial-x.mp4", d);
    ef_test_write(p, "not a pid");
    snprintf(p, sizeof p, "%s/v.mp4", d);
    ef_test_write(p, "the user's");
    assert_int_equal(ef_remove_dead_partials(d, ".v.mp4.partial-"), 1);
    snprintf(p, sizeof p, "%s/.v.mp4.partial-%ld.mp4", d, (long)getppid());
    assert_true(ef_is_file(p));
    snprintf(p, sizeof p, "%s/.v.mp4.partial-x.mp4", d);
    assert_true(ef_is_file(p));
    snprintf(p, sizeof p, "%s/v.mp4", d);
    assert_true(ef_is_file(p));
    snprintf(p, sizeof p, "%s/.v.mp4.partial-%ld.mp4", d, (long)child);
    assert_false(ef_is_file(p));
    assert_int_equal(ef_remove_dead_partials("/nonexistent-folder", ".x"), 0);
    /* images only */
    char **names = NULL;
    int n = 0;
    snprintf(p, sizeof p, "%s/000002.png", d);
    ef_test_write(p, "x");
    snprintf(p, sizeof p, "%s/000001.JPG", d);
    ef_test_write(p, "x");
    snprintf(p, sizeof p, "%s/README.txt", d);
    ef_test_write(p, "x");
    assert_int_equal(ef_image_list_dir(d, &names, &n), 0);
    assert_int_equal(n, 2);
    assert_string_equal(names[0], "000001.JPG");
    assert_string_equal(names[1], "000002.png");
    ef_free_names(names, n);
    ef_remove_tree(d);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_error_message_and_exit_codes),
        cmocka_unit_test(test_parse_numbers_strict),
        cmocka_unit_test(test_mirror_table_is_an_involution_that_swaps_sides),
        cmocka_unit_test(test_pts_round_trip_and_errors),
        cmocka_unit_test(test_atomic_write_replaces_only_regular_files),
        cmocka_unit_test(test_pts_reads_ibug_fixtures),
        cmocka_unit_test(test_obs_parse_valid_and_round_trip),
        cmocka_unit_test(test_obs_rejects_malformed),
        cmocka_unit_test(test_obs_read_in_blocks),
        cmocka_unit_test(test_fap_parse_write_round_trip),
        cmocka_unit_test(test_fap_rejects_malformed),
        cmocka_unit_test(test_trace_round_trip_and_resample),
        cmocka_unit_test(test_trace_rejects_malformed),
        cmocka_unit_test(test_carma_parse_import_export),
        cmocka_unit_test(test_carma_reads_real_ratings),
        cmocka_unit_test(test_corpus_create_put_save_open),
        cmocka_unit_test(test_suggest),
        cmocka_unit_test(test_corpus_lookup_select),
        cmocka_unit_test(test_corpus_seq_status),
        cmocka_unit_test(test_corpus_split_fraction_is_roughly_honoured),
        cmocka_unit_test(test_corpus_rejects_malformed),
        cmocka_unit_test(test_tem_parse_valid_and_malformed),
        cmocka_unit_test(test_tem_to_ibug68_on_template_means),
        cmocka_unit_test(test_tem_to_ibug68_on_london_faces),
        cmocka_unit_test(test_tem_rules_documented),
        cmocka_unit_test(test_ck_landmarks_and_emotion),
        cmocka_unit_test(test_ck_scan_tree),
        cmocka_unit_test(test_dead_partials_and_image_list),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
