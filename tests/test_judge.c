/* Tests of the expression judge (eval/judge.h): the network against the tfjs reference's
 * logits on the 23 shared crops (both kernels), the manifest parser's errors, the crop. */
#include "testutil.h"

#include <math.h>

#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/tem.h"
#include "adapters/cv.h"
#include "eval/judge.h"
#include "eval/judge_internal.h"

#define SHIPPED_MANIFEST EF_SOURCE_DIR "/sample_data/" EF_DATA_JUDGE_MANIFEST

/* One row of reference_{logits,probs}.tsv. */
typedef struct {
    char crop[128];
    double v[EF_JUDGE_NCLASS];
} RefRow;

/* Reads a reference table (header: crop + the 7 class names in the network's order). */
static int read_ref(const char *path, RefRow *rows, int cap)
{
    char *text = ef_read_file(path, 1 << 20, NULL);
    assert_non_null(text);
    int n = 0, line = 0;
    char *save = NULL;
    for (char *l = strtok_r(text, "\n", &save); l; l = strtok_r(NULL, "\n", &save), line++) {
        if (line == 0) {
            /* the header names the classes in our order */
            char *s2 = NULL, *tok = strtok_r(l, "\t", &s2);
            assert_string_equal(tok, "crop");
            for (int c = 0; c < EF_JUDGE_NCLASS; c++) {
                tok = strtok_r(NULL, "\t", &s2);
                assert_non_null(tok);
                assert_string_equal(tok, ef_judge_class_name(c));
            }
            continue;
        }
        assert_true(n < cap);
        char *s2 = NULL, *tok = strtok_r(l, "\t", &s2);
        snprintf(rows[n].crop, sizeof rows[n].crop, "%s", tok);
        for (int c = 0; c < EF_JUDGE_NCLASS; c++) {
            tok = strtok_r(NULL, "\t", &s2);
            assert_non_null(tok);
            rows[n].v[c] = strtod(tok, NULL);
        }
        n++;
    }
    free(text);
    return n;
}

static void load_crop(const char *data, const char *name, uint8_t *rgb)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/judge/crops/%s", data, name);
    EfImage *im = ef_image_read(path, 3);
    if (!im) fail_msg("%s", ef_error_message());
    assert_int_equal(im->width, EF_JUDGE_SIZE);
    assert_int_equal(im->height, EF_JUDGE_SIZE);
    memcpy(rgb, ef_image_u8(im), EF_JUDGE_CROP_BYTES);
    ef_image_free(im);
}

/* Every logit of every reference crop within 1e-3 of the tfjs reference (and every probability
 * within 1e-4), with the kernel the CPU picks and with the plain one. */
static void check_reference(EfJudge *j, const char *data, const char *label)
{
    RefRow lg[64], pr[64];
    char path[4096];
    snprintf(path, sizeof path, "%s/judge/reference_logits.tsv", data);
    const int n = read_ref(path, lg, 64);
    snprintf(path, sizeof path, "%s/judge/reference_probs.tsv", data);
    assert_int_equal(read_ref(path, pr, 64), n);
    assert_int_equal(n, 23);
    double worst = 0, worst_p = 0;
    uint8_t *rgb = malloc(EF_JUDGE_CROP_BYTES);
    assert_non_null(rgb);
    for (int i = 0; i < n; i++) {
        assert_string_equal(lg[i].crop, pr[i].crop);
        load_crop(data, lg[i].crop, rgb);
        float l[EF_JUDGE_NCLASS], p[EF_JUDGE_NCLASS];
        assert_int_equal(ef_judge_run(j, rgb, l, p), 0);
        for (int c = 0; c < EF_JUDGE_NCLASS; c++) {
            const double d = fabs(l[c] - lg[i].v[c]), dp = fabs(p[c] - pr[i].v[c]);
            if (d > worst) worst = d;
            if (dp > worst_p) worst_p = dp;
            if (d > 1e-3) fail_msg("%s %s: %s logit %.5f, reference %.5f", label, lg[i].crop, ef_judge_class_name(c), l[c], lg[i].v[c]);
            if (dp > 1e-4) fail_msg("%s %s: %s probability %.6f, reference %.6f", label, lg[i].crop, ef_judge_class_name(c), p[c], pr[i].v[c]);
        }
    }
    free(rgb);
    fprintf(stderr, "judge %s (%s kernel): largest logit difference %.2e, probability %.2e over %d crops\n", label,
            ef_judge_kernel_name(j), worst, worst_p, n);
}

EF_TEST(test_reference_logits)
{
    EF_TEST_REQUIRE_DATA(data);
    char mpath[4096];
    snprintf(mpath, sizeof mpath, "%s/judge/face_expression_model-weights_manifest.json", data);
    EfJudge *j = ef_judge_load(mpath);
    if (!j) fail_msg("%s", ef_error_message());
    check_reference(j, data, "shared weights");
    ef_judge_force_generic(j, 1);
    assert_string_equal(ef_judge_kernel_name(j), "generic");
    check_reference(j, data, "shared weights");
    ef_judge_free(j);
    /* the copy shipped in sample_data is the same network */
    j = ef_judge_load(SHIPPED_MANIFEST);
    if (!j) fail_msg("%s", ef_error_message());
    check_reference(j, data, "shipped weights");
    ef_judge_free(j);
}

/* ef_judge_load(NULL) finds the shipped weights through the data folder (the source tree's
 * sample_data from a build tree), and they are byte for byte the shared ones. */
EF_TEST(test_default_weights)
{
    EfJudge *j = ef_judge_load(NULL);
    if (!j) fail_msg("%s", ef_error_message());
    uint8_t *gray = malloc(EF_JUDGE_CROP_BYTES);
    assert_non_null(gray);
    memset(gray, 128, EF_JUDGE_CROP_BYTES);
    float l[EF_JUDGE_NCLASS], p[EF_JUDGE_NCLASS];
    assert_int_equal(ef_judge_run(j, gray, l, p), 0);
    double sum = 0;
    for (int c = 0; c < EF_JUDGE_NCLASS; c++) {
        assert_true(isfinite(l[c]));
        assert_true(p[c] >= 0 && p[c] <= 1);
        sum += p[c];
    }
    assert_true(fabs(sum - 1) < 1e-5);
    assert_int_equal(ef_judge_top(p), ef_judge_top(l));
    free(gray);
    ef_judge_free(j);
    const char *data = ef_test_shared_data();
    if (!data) return;
    char a[4096];
    snprintf(a, sizeof a, "%s/judge/face_expression_model.bin", data);
    size_t la = 0, lb = 0;
    char *x = ef_read_file(a, 1 << 20, &la), *y = ef_read_file(EF_SOURCE_DIR "/sample_data/models/face_expression_model.bin", 1 << 20, &lb);
    assert_non_null(x);
    assert_non_null(y);
    assert_int_equal(la, lb);
    assert_memory_equal(x, y, la);
    free(x);
    free(y);
}

EF_TEST(test_class_names)
{
    assert_string_equal(ef_judge_class_name(EF_JUDGE_NEUTRAL), "neutral");
    assert_string_equal(ef_judge_class_name(EF_JUDGE_SURPRISED), "surprised");
    assert_null(ef_judge_class_name(7));
    assert_null(ef_judge_class_name(-1));
    assert_int_equal(ef_judge_class_of("happiness"), EF_JUDGE_HAPPY);
    assert_int_equal(ef_judge_class_of("Happy"), EF_JUDGE_HAPPY);
    assert_int_equal(ef_judge_class_of("anger"), EF_JUDGE_ANGRY);
    assert_int_equal(ef_judge_class_of("fear"), EF_JUDGE_FEARFUL);
    assert_int_equal(ef_judge_class_of("sadness"), EF_JUDGE_SAD);
    assert_int_equal(ef_judge_class_of("disgust"), EF_JUDGE_DISGUSTED);
    assert_int_equal(ef_judge_class_of("surprise"), EF_JUDGE_SURPRISED);
    assert_int_equal(ef_judge_class_of("contempt"), -1);
    assert_int_equal(ef_judge_class_of(NULL), -1);
}

/* ---- the manifest parser ---- */

static int parse_text(const char *text, EfJudgeManifest *m)
{
    return ef_judge_manifest_parse(text, strlen(text), "m.json", m);
}

static void expect_error(const char *text, const char *needle)
{
    EfJudgeManifest m;
    const int rc = parse_text(text, &m);
    ef_judge_manifest_free(&m);
    if (rc != EF_ERR_FORMAT) fail_msg("expected a format error for %s, got %d", text, rc);
    if (!strstr(ef_error_message(), needle)) fail_msg("the error for %s does not say '%s': %s", text, needle, ef_error_message());
}

EF_TEST(test_manifest_parse)
{
    EfJudgeManifest m;
    const char *ok =
        "[{\"paths\": [\"a.bin\", \"sub/b.bin\"],\n"
        "  \"weights\": [{\"name\": \"x\\/y\", \"shape\": [2, 3], \"dtype\": \"float32\"},\n"
        "               {\"name\": \"q\", \"shape\": [4], \"dtype\": \"float32\",\n"
        "                \"quantization\": {\"dtype\": \"uint8\", \"scale\": 0.5, \"min\": -1e-1, \"original_dtype\": null}},\n"
        "               {\"name\": \"s\", \"shape\": [], \"dtype\": \"float32\", \"quantization\": {\"dtype\": \"uint16\", \"scale\": 1, \"min\": 0}}]},\n"
        " {\"paths\": [\"c.bin\"], \"weights\": [{\"name\": \"\\u00e9t\\u00e9\", \"shape\": [1], \"dtype\": \"float32\", \"extra\": [true, false, {}]}]}]\n";
    assert_int_equal(parse_text(ok, &m), 0);
    assert_int_equal(m.n_groups, 2);
    assert_int_equal(m.n_paths, 3);
    assert_string_equal(m.paths[1], "sub/b.bin");
    assert_int_equal(m.n, 4);
    assert_string_equal(m.t[0].name, "x/y");
    assert_int_equal(m.t[0].count, 6);
    assert_int_equal(m.t[1].storage, EF_JUDGE_Q_U8);
    assert_true(m.t[1].scale == 0.5 && m.t[1].min == -0.1);
    assert_int_equal(m.t[1].offset, 24);
    assert_int_equal(m.t[2].storage, EF_JUDGE_Q_U16);
    assert_int_equal(m.t[2].count, 1);
    assert_int_equal(m.t[2].offset, 28);
    assert_int_equal(m.group_bytes[0], 30);
    assert_int_equal(m.group_bytes[1], 4);
    assert_int_equal(m.t[3].group, 1);
    assert_string_equal(m.t[3].name, "\xc3\xa9t\xc3\xa9");
    assert_int_equal(m.t[3].line, 6);
    assert_non_null(ef_judge_manifest_find(&m, "q"));
    assert_null(ef_judge_manifest_find(&m, "nope"));
    ef_judge_manifest_free(&m);

    /* escaped quotes and backslashes inside a string (a string longer than its first quote) */
    assert_int_equal(parse_text("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"q\\\"\\\\\\\"\\u0041\\\"\", \"shape\": [1], \"dtype\": \"float32\"}]}]", &m), 0);
    assert_string_equal(m.t[0].name, "q\"\\\"A\"");
    ef_judge_manifest_free(&m);

    /* JSON errors with line:column */
    expect_error("", "m.json:1:1: expected a JSON value, got the end of the file");
    expect_error("[{\"paths\": [\"a\"],\n \"weights\": [}]", "m.json:2:14: expected a JSON value, got '}'");
    expect_error("[1 2]", "m.json:1:4: expected ',' or ']'");
    expect_error("[\"abc", "closing the string");
    expect_error("[\"a\\qb\"]", "m.json:1:5: expected one of");
    expect_error("[01]", "expected ',' or ']'");
    expect_error("[1.]", "a digit after the decimal point");
    expect_error("[1e400]", "a finite number");
    expect_error("[\"\\ud800\"]", "low surrogate");
    expect_error("[tru]", "expected a JSON value");
    expect_error("[] x", "the end of the file after the JSON value");
    expect_error("[{\"a\" 1}]", "':' after the key");
    expect_error("[{1: 2}]", "starting a key");
    char deep[200];
    memset(deep, '[', 100);
    deep[100] = '\0';
    expect_error(deep, "at most 32 nested");
    /* meaning errors */
    expect_error("{}", "m.json:1:1: expected the manifest: an array of weight groups, got an object");
    expect_error("[]", "at least one weight group");
    expect_error("[{\"weights\": []}]", "expected a \"paths\" field");
    expect_error("[{\"paths\": [], \"weights\": [{\"name\": \"a\", \"shape\": [1], \"dtype\": \"float32\"}]}]", "at least one weight file name");
    expect_error("[{\"paths\": [\"../x.bin\"], \"weights\": []}]", "without '..'");
    expect_error("[{\"paths\": [\"/etc/x.bin\"], \"weights\": []}]", "relative to the manifest");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"shape\": [1], \"dtype\": \"float32\"}]}]", "\"name\" field");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [0], \"dtype\": \"float32\"}]}]", "a size from 1 to");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [1.5], \"dtype\": \"float32\"}]}]", "a size from 1 to");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [1,1,1,1,1], \"dtype\": \"float32\"}]}]", "at most 4 dimensions");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [65536, 65536], \"dtype\": \"float32\"}]}]", "at most");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [1], \"dtype\": \"int32\"}]}]", "expected dtype \"float32\", got \"int32\"");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [1], \"dtype\": \"float32\", \"quantization\": {\"dtype\": \"float16\"}}]}]",
                 "\"uint8\" or \"uint16\", got \"float16\"");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [1], \"dtype\": \"float32\", \"quantization\": {\"dtype\": \"uint8\", \"min\": 0}}]}]",
                 "\"scale\" field");
    expect_error("[{\"paths\": [\"a\"], \"weights\": [{\"name\": \"a\", \"shape\": [1], \"dtype\": \"float32\"},\n{\"name\": \"a\", \"shape\": [1], \"dtype\": \"float32\"}]}]",
                 "m.json:2: tensor 'a' named twice (first on line 1)");
}

/* A copy of the shared manifest (or its weights) changed, loaded: the error says what. */
static void expect_load_error(const char *dir, const char *manifest_text, const char *needle)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/m.json", dir);
    ef_test_write(path, manifest_text);
    EfJudge *j = ef_judge_load(path);
    if (j) fail_msg("loaded a bad manifest (expected '%s')", needle);
    if (!strstr(ef_error_message(), needle)) fail_msg("the error does not say '%s': %s", needle, ef_error_message());
}

static char *replace_once(const char *text, const char *from, const char *to)
{
    const char *at = strstr(text, from);
    assert_non_null(at);
    char *out = malloc(strlen(text) + strlen(to) + 1);
    assert_non_null(out);
    sprintf(out, "%.*s%s%s", (int)(at - text), text, to, at + strlen(from));
    return out;
}

EF_TEST(test_load_errors)
{
    EF_TEST_REQUIRE_DATA(data);
    char src[4096], bin[4096];
    snprintf(src, sizeof src, "%s/judge/face_expression_model-weights_manifest.json", data);
    char *text = ef_read_file(src, 1 << 20, NULL);
    assert_non_null(text);
    const char *dir = ef_test_tmpdir("judge-load");
    /* no weight file beside it */
    expect_load_error(dir, text, "face_expression_model.bin: cannot open");
    /* a truncated weight file */
    size_t blen = 0;
    snprintf(bin, sizeof bin, "%s/judge/face_expression_model.bin", data);
    char *b = ef_read_file(bin, 1 << 20, &blen);
    assert_non_null(b);
    char path[4096];
    snprintf(path, sizeof path, "%s/face_expression_model.bin", dir);
    assert_int_equal(ef_write_file_atomic(path, b, blen - 10), 0);
    expect_load_error(dir, text, "its weight files hold 329458");
    assert_int_equal(ef_write_file_atomic(path, b, blen), 0);
    /* the unchanged copy loads */
    snprintf(path, sizeof path, "%s/m.json", dir);
    ef_test_write(path, text);
    EfJudge *j = ef_judge_load(path);
    if (!j) fail_msg("%s", ef_error_message());
    ef_judge_free(j);
    /* a wrong shape, a missing tensor */
    char *t2 = replace_once(text, "\"fc/weights\",\"shape\":[256,7]", "\"fc/weights\",\"shape\":[7,256]");
    expect_load_error(dir, t2, "tensor 'fc/weights': expected shape [256,7], got [7,256]");
    free(t2);
    t2 = replace_once(text, "\"dense2/conv1/bias\"", "\"dense2/conv1/bia\"");
    expect_load_error(dir, t2, "no tensor 'dense2/conv1/bias'");
    free(t2);
    /* a quantization that makes the weights non-finite */
    t2 = replace_once(text, "\"scale\":0.0057930146946626555", "\"scale\":1e308");
    expect_load_error(dir, t2, "tensor 'dense0/conv0/filters': value");
    free(t2);
    /* a JSON error names the line and column */
    t2 = replace_once(text, "\"fc/bias\"", "\"fc/bias\"}");
    expect_load_error(dir, t2, "m.json:");
    free(t2);
    /* an absent manifest */
    snprintf(path, sizeof path, "%s/none.json", dir);
    assert_null(ef_judge_load(path));
    assert_int_equal(ef_error_code(), EF_ERR_NOTFOUND);
    free(b);
    free(text);
    ef_remove_tree(dir);
}


/* ---- the crop ---- */

/* A box of the image's own size at scale 1 copies it exactly; gray is replicated to RGB. */
EF_TEST(test_crop_identity)
{
    EfImage *g = ef_image_new(EF_JUDGE_SIZE, EF_JUDGE_SIZE, 1, EF_PIX_U8);
    assert_non_null(g);
    for (int i = 0; i < EF_JUDGE_SIZE * EF_JUDGE_SIZE; i++) ef_image_u8(g)[i] = (uint8_t)(i * 7 + i / 112);
    uint8_t *out = malloc(EF_JUDGE_CROP_BYTES);
    assert_non_null(out);
    const EfJudgeBox b = {55.5, 55.5, 112};
    assert_int_equal(ef_judge_crop(g, &b, out), 0);
    for (int i = 0; i < EF_JUDGE_SIZE * EF_JUDGE_SIZE; i++)
        for (int c = 0; c < 3; c++) assert_int_equal(out[i * 3 + c], ef_image_u8(g)[i]);
    /* a shift by a whole pixel shifts the copy; outside the image the edge repeats */
    const EfJudgeBox b2 = {56.5, 55.5, 112};
    assert_int_equal(ef_judge_crop(g, &b2, out), 0);
    for (int y = 0; y < EF_JUDGE_SIZE; y++) {
        for (int x = 0; x < EF_JUDGE_SIZE - 1; x++) assert_int_equal(out[(y * 112 + x) * 3], ef_image_u8(g)[y * 112 + x + 1]);
        assert_int_equal(out[(y * 112 + 111) * 3], ef_image_u8(g)[y * 112 + 111]);
    }
    /* bad boxes and images */
    const EfJudgeBox bad = {0, 0, 0.5}, nan_box = {NAN, 0, 100};
    assert_int_equal(ef_judge_crop(g, &bad, out), EF_ERR_USAGE);
    assert_int_equal(ef_judge_crop(g, &nan_box, out), EF_ERR_USAGE);
    EfImage *f = ef_image_new(8, 8, 1, EF_PIX_F32);
    assert_int_equal(ef_judge_crop(f, &b, out), EF_ERR_USAGE);
    ef_image_free(f);
    ef_image_free(g);
    free(out);
}

/* Shrinking filters: a one-pixel checkerboard shrunk 4x is mid-gray (a plain bilinear sample
 * would give black or white), a constant stays constant, a ramp stays a ramp. */
EF_TEST(test_crop_antialias)
{
    const int n = 448;
    EfImage *im = ef_image_new(n, n, 3, EF_PIX_U8);
    assert_non_null(im);
    for (int y = 0; y < n; y++)
        for (int x = 0; x < n; x++)
            for (int c = 0; c < 3; c++) ef_image_u8(im)[(y * n + x) * 3 + c] = c == 0 ? ((x + y) % 2 ? 255 : 0) : c == 1 ? 90 : (uint8_t)(x * 255 / (n - 1));
    uint8_t *out = malloc(EF_JUDGE_CROP_BYTES);
    assert_non_null(out);
    const EfJudgeBox b = {(n - 1) / 2.0, (n - 1) / 2.0, n};
    assert_int_equal(ef_judge_crop(im, &b, out), 0);
    for (int y = 1; y < EF_JUDGE_SIZE - 1; y++)
        for (int x = 1; x < EF_JUDGE_SIZE - 1; x++) {
            const uint8_t *p = out + (y * EF_JUDGE_SIZE + x) * 3;
            assert_in_range(p[0], 120, 135);
            assert_int_equal(p[1], 90);
            const double want = ((x + 0.5) * 4 - 0.5) * 255 / (n - 1);
            assert_true(fabs(p[2] - want) <= 1.0);
        }
    ef_image_free(im);
    free(out);
}

/* The detector's box (recorded from face-api's SSD MobileNet, bench/judge_boxes.js) made square
 * and resampled by ef_judge_crop reproduces the shared reference crops of the London faces
 * (cut that way by the reference's maker) to a fraction of a gray level, and their logits; a
 * third of a pixel off (the unrounded box) is already about twice that difference. */
static const struct {
    const char *img, *crop, *pts;
    double box[4];
} k_ref_faces[] = {
    {"neutral/001_03.jpg", "london_neutral_001_03.png", "neutral/001_03.tem", {214.08, 205.17, 226.99, 283.12}},
    {"neutral/002_03.jpg", "london_neutral_002_03.png", "neutral/002_03.tem", {222.09, 192.88, 251.04, 295.70}},
    {"neutral/003_03.jpg", "london_neutral_003_03.png", "neutral/003_03.tem", {222.84, 208.62, 220.29, 260.28}},
    {"neutral/004_03.jpg", "london_neutral_004_03.png", "neutral/004_03.tem", {218.19, 167.88, 206.96, 273.34}},
    {"smiling/001_08.jpg", "london_smiling_001_08.png", "smiling-dlib68/001_08.pts", {225.66, 247.25, 232.37, 274.57}},
    {"smiling/002_08.jpg", "london_smiling_002_08.png", "smiling-dlib68/002_08.pts", {222.96, 229.30, 240.55, 290.97}},
    {"smiling/003_08.jpg", "london_smiling_003_08.png", "smiling-dlib68/003_08.pts", {219.07, 214.91, 221.67, 278.21}},
    {"smiling/004_08.jpg", "london_smiling_004_08.png", "smiling-dlib68/004_08.pts", {215.04, 190.68, 218.65, 273.54}},
};

EF_TEST(test_crop_reproduces_reference)
{
    EF_TEST_REQUIRE_DATA(data);
    EfJudge *j = ef_judge_load(NULL);
    assert_non_null(j);
    uint8_t *ours = malloc(EF_JUDGE_CROP_BYTES), *ref = malloc(EF_JUDGE_CROP_BYTES);
    assert_non_null(ours);
    assert_non_null(ref);
    for (size_t i = 0; i < sizeof k_ref_faces / sizeof k_ref_faces[0]; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/faces/frl-london/%s", data, k_ref_faces[i].img);
        EfImage *im = ef_image_read(path, 3);
        if (!im) fail_msg("%s", ef_error_message());
        /* the reference crops were cut from the box rounded to whole pixels (as judge.js prints
         * it), the square's corner rounded too (half to even, as Python's round() does) */
        double d[4];
        for (int k = 0; k < 4; k++) d[k] = round(k_ref_faces[i].box[k]);
        const double side = d[2] > d[3] ? d[2] : d[3];
        const double left = nearbyint(d[0] + (d[2] - side) / 2), top = nearbyint(d[1] + (d[3] - side) / 2);
        const EfJudgeBox b = {left + side / 2 - 0.5, top + side / 2 - 0.5, side};
        assert_int_equal(ef_judge_crop(im, &b, ours), 0);
        load_crop(data, k_ref_faces[i].crop, ref);
        double mae = 0;
        for (int k = 0; k < EF_JUDGE_CROP_BYTES; k++) mae += abs((int)ours[k] - (int)ref[k]);
        mae /= EF_JUDGE_CROP_BYTES;
        float lo[EF_JUDGE_NCLASS], lr[EF_JUDGE_NCLASS];
        ef_judge_run(j, ours, lo, NULL);
        ef_judge_run(j, ref, lr, NULL);
        double dl = 0;
        for (int c = 0; c < EF_JUDGE_NCLASS; c++) dl = fmax(dl, fabs(lo[c] - lr[c]));
        fprintf(stderr, "crop %s: mean |difference| %.3f gray levels, largest logit difference %.3f\n", k_ref_faces[i].crop, mae, dl);
        /* smiling 001_08's crop was cut from a box about a pixel off the one recorded here (the
         * best box found by search still differs by 0.7 gray levels): a looser bound */
        const int loose = strcmp(k_ref_faces[i].crop, "london_smiling_001_08.png") == 0;
        if (mae > (loose ? 2.0 : 0.3)) fail_msg("%s: our crop differs from the reference crop by %.3f gray levels", k_ref_faces[i].crop, mae);
        if (dl > (loose ? 0.6 : 0.15)) fail_msg("%s: logits differ by %.3f", k_ref_faces[i].crop, dl);
        ef_image_free(im);
    }
    free(ours);
    free(ref);
    ef_judge_free(j);
}

/* The landmark rule on the reference faces: the box overlaps the detector's (IoU >= 0.8) and
 * the verdict on our crop names the same class as the reference crop's, for the London faces
 * and the shipped clip's frames 1, 30, 50 (dlib's points, the shared ones). */
static double box_iou(const EfJudgeBox *a, const EfJudgeBox *b)
{
    const double iw = fmin(a->cx + a->side / 2, b->cx + b->side / 2) - fmax(a->cx - a->side / 2, b->cx - b->side / 2);
    const double ih = fmin(a->cy + a->side / 2, b->cy + b->side / 2) - fmax(a->cy - a->side / 2, b->cy - b->side / 2);
    if (iw <= 0 || ih <= 0) return 0;
    return iw * ih / (a->side * a->side + b->side * b->side - iw * ih);
}

static void check_rule_face(EfJudge *j, const char *data, const EfImage *im, const EfShape *s, const char *crop, const double *d)
{
    EfJudgeBox ours;
    assert_int_equal(ef_judge_box_from_shape(s, &ours), 0);
    const EfJudgeBox det = {d[0] + d[2] / 2 - 0.5, d[1] + d[3] / 2 - 0.5, d[2] > d[3] ? d[2] : d[3]};
    const double iou = box_iou(&ours, &det);
    uint8_t *rgb = malloc(EF_JUDGE_CROP_BYTES);
    assert_non_null(rgb);
    float po[EF_JUDGE_NCLASS], pr[EF_JUDGE_NCLASS];
    assert_int_equal(ef_judge_face(j, im, s, NULL, po), 0);
    load_crop(data, crop, rgb);
    ef_judge_run(j, rgb, NULL, pr);
    fprintf(stderr, "rule %s: IoU %.3f with the detector's box; ours %s %.3f, reference crop %s %.3f\n", crop, iou,
            ef_judge_class_name(ef_judge_top(po)), po[ef_judge_top(po)], ef_judge_class_name(ef_judge_top(pr)), pr[ef_judge_top(pr)]);
    if (iou < 0.8) fail_msg("%s: IoU %.3f", crop, iou);
    if (ef_judge_top(po) != ef_judge_top(pr)) fail_msg("%s: our crop reads %s, the reference's %s", crop, ef_judge_class_name(ef_judge_top(po)), ef_judge_class_name(ef_judge_top(pr)));
    free(rgb);
}

EF_TEST(test_rule_on_reference_faces)
{
    EF_TEST_REQUIRE_DATA(data);
    EfJudge *j = ef_judge_load(NULL);
    assert_non_null(j);
    char path[4096];
    for (size_t i = 0; i < sizeof k_ref_faces / sizeof k_ref_faces[0]; i++) {
        EfShape s;
        snprintf(path, sizeof path, "%s/faces/frl-london/%s", data, k_ref_faces[i].pts);
        assert_int_equal(ef_name_has_suffix(path, ".tem") ? ef_tem_read_ibug68(path, &s) : ef_pts_read(path, &s), 0);
        snprintf(path, sizeof path, "%s/faces/frl-london/%s", data, k_ref_faces[i].img);
        EfImage *im = ef_image_read(path, 3);
        assert_non_null(im);
        check_rule_face(j, data, im, &s, k_ref_faces[i].crop, k_ref_faces[i].box);
        ef_image_free(im);
    }
    static const struct {
        int frame;
        const char *crop;
        double box[4];
    } clip[] = {{1, "single_face_f001.png", {215.74, 85.95, 152.91, 218.49}},
                {30, "single_face_f030.png", {219.15, 88.53, 152.00, 206.27}},
                {50, "single_face_f050.png", {217.98, 83.43, 154.27, 204.52}}};
    snprintf(path, sizeof path, "%s/video/single_face.mp4", data);
    EfCvVideo *v = ef_cv_video_open(path);
    if (!v) fail_msg("%s", ef_error_message());
    EfImage *im = ef_image_new(ef_cv_video_width(v), ef_cv_video_height(v), 3, EF_PIX_U8);
    assert_non_null(im);
    int f = 0;
    for (size_t i = 0; i < sizeof clip / sizeof clip[0]; i++) {
        while (f < clip[i].frame) {
            assert_int_equal(ef_cv_video_read_rgb(v, ef_image_u8(im)), 1);
            f++;
        }
        EfShape s;
        snprintf(path, sizeof path, "%s/video/single_face.dlib68/%06d.pts", data, clip[i].frame);
        assert_int_equal(ef_pts_read(path, &s), 0);
        check_rule_face(j, data, im, &s, clip[i].crop, clip[i].box);
    }
    ef_image_free(im);
    ef_cv_video_close(v);
    ef_judge_free(j);
}

/* The rule is equivariant (a face moved and scaled gives the box moved and scaled), and refuses
 * a degenerate or non-finite face. */
EF_TEST(test_rule_equivariant)
{
    EfShape s, t;
    for (int i = 0; i < EF_SHAPE_N; i++) { /* an oval "face": jaw below, brows above */
        const double a = 2 * M_PI * i / EF_SHAPE_N;
        s.x[i] = 100 + 40 * cos(a);
        s.y[i] = 120 + 50 * sin(a);
    }
    EfJudgeBox b, c;
    assert_int_equal(ef_judge_box_from_shape(&s, &b), 0);
    for (int i = 0; i < EF_SHAPE_N; i++) t.x[i] = 2 * s.x[i] + 30, t.y[i] = 2 * s.y[i] - 7;
    assert_int_equal(ef_judge_box_from_shape(&t, &c), 0);
    assert_true(fabs(c.side - 2 * b.side) < 1e-9);
    assert_true(fabs(c.cx - (2 * b.cx + 30)) < 1e-9);
    assert_true(fabs(c.cy - (2 * b.cy - 7)) < 1e-9);
    for (int i = 0; i < EF_SHAPE_N; i++) t.x[i] = 100 + 0.01 * i, t.y[i] = 100;
    assert_int_equal(ef_judge_box_from_shape(&t, &c), EF_ERR_RANGE);
    s.x[5] = NAN;
    assert_int_equal(ef_judge_box_from_shape(&s, &c), EF_ERR_RANGE);
}

/* ---- emofap judge ---- */

EF_TEST(test_cli_judge)
{
    EF_TEST_REQUIRE_DATA(data);
    char err[8192], out[4096];
    const char *dir = ef_test_tmpdir("judge-cli");
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge --help > %s/help.txt", dir), 0);
    snprintf(out, sizeof out, "%s/help.txt", dir);
    char *help = ef_read_file(out, 1 << 20, NULL);
    assert_non_null(help);
    assert_non_null(strstr(help, "--landmarks DIR|FILE"));
    assert_non_null(strstr(help, "one .pts or .tem file"));
    assert_non_null(strstr(help, "neutral, happy, sad, angry, fearful, disgusted or surprised"));
    free(help);
    /* usage errors */
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge > /dev/null"), 2);
    assert_non_null(strstr(err, "IMAGE"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge x.png --landmarks %s/none > /dev/null", dir), 2);
    assert_non_null(strstr(err, "none: no such folder or file"));
    /* the London smiling face with dlib's points: happy; its crop written */
    snprintf(out, sizeof out, "%s/rows.tsv", dir);
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge %s/faces/frl-london/smiling/002_08.jpg --landmarks %s/faces/frl-london/smiling-dlib68 --crops %s/c > %s",
                                    data, data, dir, out), 0);
    char *rows = ef_read_file(out, 1 << 20, NULL);
    assert_non_null(rows);
    assert_true(strncmp(rows, "image\tneutral\thappy\tsad\tangry\tfearful\tdisgusted\tsurprised\tlabel\n", 62) == 0);
    assert_non_null(strstr(rows, "002_08.jpg\t"));
    assert_non_null(strstr(rows, "\thappy\n"));
    free(rows);
    snprintf(out, sizeof out, "%s/c/002_08.jpg.crop.png", dir);
    EfImage *crop = ef_image_read(out, 3);
    assert_non_null(crop);
    assert_int_equal(crop->width, EF_JUDGE_SIZE);
    ef_image_free(crop);
    /* a missing points file skips that image (exit 2, the path named), the others are judged */
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge %s/faces/frl-london/neutral/003_03.jpg %s/faces/frl-london/smiling/004_08.jpg --landmarks %s/faces/frl-london/smiling-dlib68 > %s/rows2.tsv",
                                    data, data, data, dir), 2);
    assert_non_null(strstr(err, "003_03.pts"));
    assert_non_null(strstr(err, "skipped"));
    snprintf(out, sizeof out, "%s/rows2.tsv", dir);
    rows = ef_read_file(out, 1 << 20, NULL);
    assert_non_null(rows);
    assert_non_null(strstr(rows, "004_08.jpg\t"));
    assert_null(strstr(rows, "003_03.jpg"));
    free(rows);
    /* without points the tracker finds the face: the London neutral face reads neutral */
    snprintf(out, sizeof out, "%s/rows3.tsv", dir);
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge %s/faces/frl-london/neutral/001_03.jpg > %s", data, out), 0);
    rows = ef_read_file(out, 1 << 20, NULL);
    assert_non_null(rows);
    assert_non_null(strstr(rows, "\tneutral\n"));
    free(rows);
    /* a broken weights manifest: exit 2 naming file:line:column */
    snprintf(out, sizeof out, "%s/bad.json", dir);
    ef_test_write(out, "[{\"paths\": [\"x.bin\"],\n \"weights\": [1,]}]");
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge %s/faces/frl-london/neutral/001_03.jpg --weights %s > /dev/null", data, out), 2);
    assert_non_null(strstr(err, "bad.json:2:"));
    ef_remove_tree(dir);
}

EF_TEST_MAIN(test_class_names, test_manifest_parse, test_default_weights, test_reference_logits,
             test_load_errors, test_crop_identity, test_crop_antialias, test_crop_reproduces_reference,
             test_rule_on_reference_faces, test_rule_equivariant, test_cli_judge)
