/* Tests for core's corpus (core/corpus.h): lookup and selection, a sequence's status, create /
 * put / save / open, the split fraction, malformed files. */
#include "tests/core_util.h"

static int corpus_parse_only(const char *t, size_t n, const char *p)
{
    EfCorpus *c = NULL;
    int rc = ef_corpus_parse_tsv(t, n, p, &c);
    ef_corpus_free(c);
    return rc;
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
EF_TEST(test_corpus_lookup_select)
{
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
EF_TEST(test_corpus_seq_status)
{
    char root[600], p[800];
    const char *ids[] = {"a", "b"};
    EfCorpus *c = new_corpus("corpus-status", root, sizeof root, ids, 2);
    assert_int_equal(ef_corpus_make_seq_dirs(c, "a"), 0);
    EfImage *img = ef_image_new(4, 4, 3, EF_PIX_U8);
    for (int i = 1; i <= 2; i++) {
        snprintf(p, sizeof p, "%s/seq/a/frames/%06d.png", root, i);
        assert_int_equal(ef_image_write(p, img), 0);
        ef_test_writef("x\n", "%s/seq/a/landmarks/%06d.pts", root, i);
    }
    ef_image_free(img);
    const char *files[] = {"frames/notes.txt", "trace.zed.csv", "trace.amy.csv", "faps.fap", "meta.txt"};
    const char *text[] = {"n\n", "x\n", "x\n", "x\n", "fps=12.5\n"};
    for (int i = 0; i < 5; i++) ef_test_writef(text[i], "%s/seq/a/%s", root, files[i]);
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

EF_TEST(test_corpus_create_put_save_open)
{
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

EF_TEST(test_corpus_split_fraction_is_roughly_honoured)
{
    int ntest = 0;
    char id[32];
    for (int s = 0; s < 1000; s++) {
        snprintf(id, sizeof id, "S%03d_001", s);
        ntest += ef_corpus_subject_is_test(id, 0.2);
    }
    /* a hash that spreads subjects gives ~200 of 1000; a broken one gives 0 or 1000 */
    assert_in_range(ntest, 150, 250);
}

EF_TEST(test_corpus_rejects_malformed)
{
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

EF_TEST_MAIN(test_corpus_create_put_save_open, test_corpus_lookup_select, test_corpus_seq_status,
             test_corpus_split_fraction_is_roughly_honoured, test_corpus_rejects_malformed)
