/* Tests for core's data formats: obs (parse, blocks, malformed), .fap, traces, CARMA ratings. */
#include "tests/core_util.h"

static int obs_parse_only(const char *t, size_t n, const char *p)
{
    EfObs *o = NULL;
    int rc = ef_obs_parse(t, n, p, &o);
    ef_obs_free(o);
    return rc;
}

#define OBS_HDR "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61\n"
#define OBS_LHDR "frame,evaluation,activation,fap3,fap19,fap21,fap31,fap33,fap35,fap37,fap51,fap52,fap53,fap59,fap61,emotion\n"

EF_TEST(test_obs_parse_valid_and_round_trip)
{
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
EF_TEST(test_obs_read_in_blocks)
{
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

EF_TEST(test_obs_rejects_malformed)
{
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

EF_TEST(test_fap_parse_write_round_trip)
{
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

EF_TEST(test_fap_rejects_malformed)
{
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

EF_TEST(test_trace_round_trip_and_resample)
{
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

EF_TEST(test_trace_rejects_malformed)
{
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

EF_TEST(test_carma_parse_import_export)
{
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

EF_TEST(test_carma_reads_real_ratings)
{
    EF_TEST_REQUIRE_DATA(data);
    char pe[600], pa[600];
    ef_test_carma_pair(data, pe, pa, sizeof pe);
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

/* An enum's name table (core/textio.h): each name to its value and back, an unknown or
 * missing name refused with every name listed in the table's order. */
EF_TEST(test_name_table)
{
    enum { RED = 2, GREEN = 0, BLUE = 7 };
    const EfName colours[] = {{"red", RED}, {"green", GREEN}, {"blue", BLUE}};
    int v = -1;
    assert_int_equal(ef_name_parse("blue", colours, 3, "colour", &v), 0);
    assert_int_equal(v, BLUE);
    assert_int_equal(ef_name_parse("green", colours, 3, "colour", &v), 0);
    assert_int_equal(v, GREEN);
    assert_string_equal(ef_name_of(colours, 3, RED), "red");
    assert_string_equal(ef_name_of(colours, 3, 5), "?");
    v = -1;
    assert_int_equal(ef_name_parse("Red", colours, 3, "colour", &v), EF_ERR_USAGE);
    assert_string_equal(ef_error_message(), "unknown colour 'Red' (expected red, green or blue)");
    assert_int_equal(ef_name_parse(NULL, colours, 2, "colour", &v), EF_ERR_USAGE);
    assert_string_equal(ef_error_message(), "unknown colour '' (expected red or green)");
    assert_int_equal(ef_name_parse("x", colours, 1, "colour", &v), EF_ERR_USAGE);
    assert_string_equal(ef_error_message(), "unknown colour 'x' (expected red)");
    assert_int_equal(v, -1);
}

/* The 12 FAPs of a frame (ef_obs_fap_ids' order): the value where the mask is on, else 0
 * (ef_fap_get12) or the caller's missing value (ef_fap_get12_or), read back against the
 * mask and values set by hand. */
EF_TEST(test_fap_get12)
{
    EfFapSeq *f = ef_fap_new(2, 25, "x");
    assert_non_null(f);
    const int t = 1, on = 5; /* FAP ef_obs_fap_ids[5] of frame 1 set, the others off */
    const size_t i = (size_t)t * EF_FAP_COUNT + (size_t)ef_obs_fap_ids[on] - 1;
    f->mask[i] = 1;
    f->value[i] = -37;
    double v0[12], vn[12];
    ef_fap_get12(f, t, v0);
    ef_fap_get12_or(f, t, NAN, vn);
    for (int k = 0; k < 12; k++) {
        assert_true(k == on ? v0[k] == -37 && vn[k] == -37 : v0[k] == 0 && isnan(vn[k]));
    }
    ef_fap_get12_or(f, 0, -1, vn);
    for (int k = 0; k < 12; k++) assert_true(vn[k] == -1);
    ef_fap_free(f);
}

EF_TEST_MAIN(test_obs_parse_valid_and_round_trip, test_obs_rejects_malformed,
             test_obs_read_in_blocks, test_fap_parse_write_round_trip, test_fap_rejects_malformed, test_fap_get12,
             test_trace_round_trip_and_resample, test_trace_rejects_malformed,
             test_carma_parse_import_export, test_carma_reads_real_ratings, test_name_table)
