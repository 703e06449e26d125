/* The export of a rendered sequence (synth/export.h): panes side by side, PNGs and video,
 * all or nothing. */
#include "tests/render_util.h"

/* ---------------------------------------------------------------- export (synth/export.h) */

static int count_png(const char *dir)
{
    char **names = NULL;
    int n = 0;
    if (ef_list_dir(dir, ".png", &names, &n) != 0) return -1;
    ef_free_names(names, n);
    return n;
}

static int cancel_at_2(void *ctx, int done, int total)
{
    (void)total;
    *(int *)ctx = done;
    return done >= 2;
}

/* One export of a London face (675 x 675: odd, so the video pads): original | face | second
 * face, as PNGs and a video at once. Each pane is checked against the computation it stands
 * for (the renderer on that frame's FAPs, the original letterboxed into the pane); the video
 * reads back with every frame at the even size; the folder is marked; the refusals, --force,
 * a cancel and a failing original leave nothing behind and the targets as they were. */
static void test_export_side_by_side(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfImage *img = NULL;
    EfShape pts;
    EfSynthRenderer *r = london_renderer(data, 1, &img, &pts);
    if (!r) skip();
    const int W = img->width, H = img->height, n = 4;
    assert_true(W % 2 == 1 && H % 2 == 1);
    char dir[600], odir[700], png[700], mp4[700], p[800];
    snprintf(dir, sizeof dir, "%s", ef_test_tmpdir("export"));
    snprintf(odir, sizeof odir, "%s/orig", dir);
    snprintf(png, sizeof png, "%s/frames", dir);
    snprintf(mp4, sizeof mp4, "%s/out.mp4", dir);
    /* two 4:3 originals (a horizontal ramp, then flat) for four frames: the last repeats */
    assert_int_equal(mkdir(odir, 0755), 0);
    EfImage *o[2] = {ef_image_new(200, 150, 3, EF_PIX_U8), ef_image_new(200, 150, 3, EF_PIX_U8)};
    for (int y = 0; y < 150; y++)
        for (int x = 0; x < 200; x++)
            for (int c = 0; c < 3; c++) {
                ef_image_u8(o[0])[(y * 200 + x) * 3 + c] = (uint8_t)x;
                ef_image_u8(o[1])[(y * 200 + x) * 3 + c] = (uint8_t)(c == 1 ? 200 : 60);
            }
    char *names[2] = {"a.png", "b.png"};
    for (int i = 0; i < 2; i++) {
        snprintf(p, sizeof p, "%s/%s", odir, names[i]);
        assert_int_equal(ef_image_write(p, o[i]), 0);
    }
    double fap[4 * 12] = {0}, right[4 * 12] = {0};
    for (int t = 0; t < n; t++) {
        fap[t * 12 + 0] = 150.0 * t;  /* open_jaw */
        fap[t * 12 + 10] = 80.0 * t;  /* raise_l_cornerlip_o */
        right[t * 12 + 3] = 60.0 * t; /* raise_l_i_eyebrow */
    }
    int last = 0;
    EfSynthExport x = {.neutral = img, .renderer = r, .fap = fap, .fap_right = right, .n = n, .orig_dir = odir,
                       .orig_names = names, .n_orig = 2, .png_dir = png, .video = mp4, .fps = 10, .source = "test",
                       .ctx = &last};
    assert_int_equal(ef_synth_export(&x), 0);
    int w, h, vw, vh;
    ef_synth_export_size(&x, 0, &w, &h);
    ef_synth_export_size(&x, 1, &vw, &vh);
    assert_int_equal(w, 3 * W);
    assert_int_equal(h, H);
    assert_int_equal(vw, 3 * W + 1);
    assert_int_equal(vh, H + 1);
    assert_int_equal(count_png(png), n);
    snprintf(p, sizeof p, "%s/.emofap-render", png);
    assert_true(ef_is_file(p));
    /* frame 3 (t = 2): the panes are what they stand for */
    snprintf(p, sizeof p, "%s/000003.png", png);
    EfImage *f3 = ef_image_read(p, 3), *face = ef_image_clone(img), *fit = ef_image_clone(img);
    assert_true(f3 && face && fit);
    assert_int_equal(f3->width, w);
    assert_int_equal(f3->height, h);
    assert_int_equal(ef_cv_resize_fit(ef_image_u8(o[1]), 200, 150, 3, ef_image_u8(fit), W, H, 24), 0);
    long diff[3] = {0, 0, 0};
    for (int pane = 0; pane < 3; pane++) {
        if (pane) assert_int_equal(ef_synth_renderer_fap(r, NULL, (pane == 1 ? fap : right) + 2 * 12, face, NULL), 0);
        const EfImage *want = pane ? face : fit;
        for (int y = 0; y < H; y++)
            diff[pane] += memcmp(ef_image_u8(f3) + ((size_t)y * w + (size_t)pane * W) * 3, ef_image_u8(want) + (size_t)y * W * 3,
                                 (size_t)W * 3) != 0;
    }
    assert_int_equal(diff[0] + diff[1] + diff[2], 0);
    /* letterboxed: 200 x 150 into 675 x 675 is 675 x 506, the background 24 above it */
    assert_int_equal(ef_image_u8(f3)[(10 * w + W / 2) * 3], 24);
    assert_int_equal(ef_image_u8(f3)[((H / 2) * w + W / 2) * 3 + 1], 200);
    /* the second face is not the first (its FAPs differ) */
    long differ = 0;
    for (int y = 0; y < H; y++)
        differ += memcmp(ef_image_u8(f3) + ((size_t)y * w + W) * 3, ef_image_u8(f3) + ((size_t)y * w + 2 * W) * 3, (size_t)W * 3) != 0;
    assert_true(differ > 10);
    /* the video: every frame at the even size */
    EfCvVideo *v = ef_cv_video_open(mp4);
    assert_non_null(v);
    assert_int_equal(ef_cv_video_width(v), vw);
    assert_int_equal(ef_cv_video_height(v), vh);
    uint8_t *buf = malloc((size_t)vw * vh * 3);
    int frames = 0;
    while (ef_cv_video_read_rgb(v, buf) == 1) frames++;
    assert_int_equal(frames, n);
    free(buf);
    ef_cv_video_close(v);
    assert_int_equal(ef_test_export_temporaries(dir), 0);

    /* a folder with the user's own file: refused, untouched; --force on an exported folder
     * replaces its frames (two now) and keeps a note the user put there */
    char foreign[700];
    snprintf(foreign, sizeof foreign, "%s/mine", dir);
    assert_int_equal(mkdir(foreign, 0755), 0);
    snprintf(p, sizeof p, "%s/notes.txt", foreign);
    ef_test_write(p, "mine\n");
    EfSynthExport y = x;
    y.video = NULL, y.png_dir = foreign;
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE);
    assert_int_equal(count_png(foreign), 0);
    assert_true(ef_is_file(p));
    snprintf(p, sizeof p, "%s/keep.txt", png);
    ef_test_write(p, "keep\n");
    y.png_dir = png, y.n = 2;
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE); /* exported, but no force */
    assert_int_equal(count_png(png), n);
    y.force = 1;
    assert_int_equal(ef_synth_export(&y), 0);
    assert_int_equal(count_png(png), 2);
    assert_true(ef_is_file(p));

    /* a cancel after frame 2, and an original that cannot be read at frame 2: nothing is made,
     * the video that was there stays as it was */
    char cpng[700], cmp4[700];
    snprintf(cpng, sizeof cpng, "%s/cancelled", dir);
    snprintf(cmp4, sizeof cmp4, "%s/cancelled.mp4", dir);
    y = x;
    y.png_dir = cpng, y.video = cmp4, y.progress = cancel_at_2;
    ef_test_assert_nothing_made(ef_synth_export(&y), "cancelled", cpng);
    assert_int_equal(last, 2);
    assert_false(ef_is_file(cmp4));
    char *bad_names[2] = {"a.png", "missing.png"};
    y = x;
    y.png_dir = NULL; /* an existing video without force: refused before anything is rendered */
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "exists (--force replaces it)"));
    y.png_dir = cpng, y.video = mp4, y.orig_names = bad_names, y.force = 1;
    long before = 0;
    FILE *fp = fopen(mp4, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    before = ftell(fp);
    fclose(fp);
    ef_test_assert_nothing_made(ef_synth_export(&y), "missing.png", cpng);
    fp = fopen(mp4, "rb");
    fseek(fp, 0, SEEK_END);
    assert_int_equal(ftell(fp), before);
    fclose(fp);
    assert_int_equal(ef_test_export_temporaries(dir), 0);
    /* nothing to write */
    y = x;
    y.png_dir = y.video = NULL;
    assert_int_equal(ef_synth_export(&y), EF_ERR_USAGE);

    ef_image_free(f3);
    ef_image_free(face);
    ef_image_free(fit);
    ef_image_free(o[0]);
    ef_image_free(o[1]);
    ef_synth_renderer_free(r);
    ef_image_free(img);
    ef_remove_tree(dir);
}

/* The FAPs an export animates from a .fap: the 12 of every frame (masked-off ones 0), and a
 * file whose masks set none of them refused by name. */
static void test_export_faps(void **state)
{
    (void)state;
    EfFapSeq *fs = ef_fap_new(3, 25, "t");
    assert_non_null(fs);
    for (int t = 0; t < 3; t++) {
        fs->mask[(size_t)t * EF_FAP_COUNT + 2] = 1; /* FAP 3 */
        fs->value[(size_t)t * EF_FAP_COUNT + 2] = 10 * (t + 1);
        fs->mask[(size_t)t * EF_FAP_COUNT + 5] = 1; /* FAP 6: not one of the 12 */
    }
    double *f = NULL;
    assert_int_equal(ef_synth_export_faps(fs, "t.fap", &f), 0);
    for (int t = 0; t < 3; t++)
        for (int k = 0; k < 12; k++) assert_true(f[t * 12 + k] == (k == 0 ? 10.0 * (t + 1) : 0.0));
    free(f);
    for (int t = 0; t < 3; t++) fs->mask[(size_t)t * EF_FAP_COUNT + 2] = 0;
    assert_int_equal(ef_synth_export_faps(fs, "t.fap", &f), EF_ERR_FORMAT);
    assert_null(f);
    assert_non_null(strstr(ef_error_message(), "t.fap"));
    ef_fap_free(fs);
}

EF_TEST_MAIN(test_export_side_by_side, test_export_faps)
