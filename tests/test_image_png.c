/* Tests for the PNG fast path of reading images (adapters/png.c over libdeflate, registered with
 * the OpenImageIO backend; core/image.h ef_image_read / ef_image_read_into): byte for byte what OpenImageIO
 * decodes (ef_oiio_read_u8, the independent decoder) for gray and RGB PNGs read as gray or RGB;
 * the formats it leaves to OpenImageIO (16-bit, alpha, palette, interlaced: written here with
 * libpng) still read as OpenImageIO reads them; a truncated or corrupt PNG fails with the file
 * named; a reused image keeps its pixels' buffer. */
#include "tests/testutil.h"

#include <png.h>

#include "adapters/oiio.h"
#include "adapters/png.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/rng.h"

static uint64_t g_rng = 0x853C49E6748FEA9BULL; /* Marsaglia xorshift64, core/rng.h */
static unsigned rnd(unsigned n) { return (unsigned)(ef_rng_next_xorshift64(&g_rng) % n); }

/* A w x h image of c channels: smooth ramps plus noise (so every PNG filter gets used). */
static EfImage *pattern(int w, int h, int c)
{
    EfImage *img = ef_image_new(w, h, c, EF_PIX_U8);
    assert_non_null(img);
    uint8_t *p = ef_image_u8(img);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int k = 0; k < c; k++) p[(y * w + x) * c + k] = (uint8_t)((x * (k + 1) + y * 3 + (int)rnd(24)) & 255);
    return img;
}

/* What OpenImageIO decodes from path as `channels` channels (caller frees). */
static EfImage *oiio(const char *path, int channels)
{
    int w = 0, h = 0;
    assert_int_equal(ef_oiio_read_size(path, &w, &h), 0);
    EfImage *img = ef_image_new(w, h, channels, EF_PIX_U8);
    assert_non_null(img);
    assert_int_equal(ef_oiio_read_u8(path, w, h, channels, ef_image_u8(img)), 0);
    return img;
}

static void assert_same(const EfImage *a, const EfImage *b, const char *what)
{
    assert_int_equal(a->width, b->width);
    assert_int_equal(a->height, b->height);
    assert_int_equal(a->channels, b->channels);
    if (memcmp(a->data, b->data, (size_t)a->width * a->height * a->channels))
        fail_msg("%s: the pixels differ from OpenImageIO's", what);
}

static int count_alloc(void *ctx, int w, int h, uint8_t **pixels)
{
    (void)w;
    (void)h;
    (void)pixels;
    ++*(int *)ctx;
    return EF_ERR_NOMEM; /* stop there: only whether the reader took the file matters */
}

/* 1 if the fast path takes path (it asks for pixels), 0 if it leaves it to OpenImageIO. */
static int taken(const char *path)
{
    int n = 0;
    const int rc = ef_png_read_fast(path, 1, count_alloc, &n);
    assert_true(rc == 1 || rc == EF_ERR_NOMEM);
    return n > 0 && rc == EF_ERR_NOMEM;
}

EF_TEST(test_png_reads_as_oiio_does)
{
    char path[1024];
    const char *dir = ef_test_tmpfile("png", "f.png", path, sizeof path);
    const int sizes[][2] = {{400, 300}, {1, 1}, {37, 5}};
    for (size_t q = 0; q < sizeof sizes / sizeof *sizes; q++)
        for (int c = 1; c <= 3; c += 2) {
            EfImage *src = pattern(sizes[q][0], sizes[q][1], c);
            assert_int_equal(ef_image_write(path, src), 0); /* OpenImageIO's PNG writer, as import */
            assert_true(taken(path));
            for (int want = 1; want <= 3; want += 2) {
                EfImage *ref = oiio(path, want), *got = ef_image_read(path, want);
                assert_non_null(got);
                assert_same(got, ref, "ef_image_read");
                if (c == want) assert_same(got, src, "the written image");
                /* reused: the same buffer, the same pixels */
                EfImage *keep = got;
                void *data = got->data;
                memset(got->data, 0, (size_t)got->width * got->height * want);
                assert_int_equal(ef_image_read_into(path, want, &got), 0);
                assert_ptr_equal(got, keep);
                assert_ptr_equal(got->data, data);
                assert_same(got, ref, "ef_image_read_into (reused)");
                ef_image_free(got);
                ef_image_free(ref);
            }
            ef_image_free(src);
        }
    ef_remove_tree(dir);
}

/* The fuzz seeds: rows with each of the five filters (None, Sub, Up, Average, Paeth), gray and
 * RGB (OpenImageIO's encoder writes nearly only Paeth); taken, and decoded as OpenImageIO does. */
EF_TEST(test_every_filter_reads_as_oiio_does)
{
    const char *names[] = {"gray_filters.png", "rgb_filters.png"};
    for (int i = 0; i < 2; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/tests/fuzz/seeds/png/%s", EF_SOURCE_DIR, names[i]);
        assert_true(taken(path));
        for (int want = 1; want <= 3; want += 2) {
            EfImage *ref = oiio(path, want), *got = ef_image_read(path, want);
            assert_non_null(got);
            assert_same(got, ref, names[i]);
            ef_image_free(got);
            ef_image_free(ref);
        }
    }
}

/* A PNG written by libpng directly: w x h, color type / bit depth / interlace as given, rows
 * filtered with one of `filters` (PNG_FILTER_* bits; 0: libpng's default choice). */
static void write_png_filtered(const char *path, int w, int h, int color, int depth, int interlace, int filters)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    assert_non_null(info);
    if (setjmp(png_jmpbuf(png))) fail_msg("libpng could not write %s", path);
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, color, interlace, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if (filters) png_set_filter(png, 0, filters);
    png_color pal[4] = {{0, 0, 0}, {255, 0, 0}, {0, 255, 0}, {10, 20, 250}};
    if (color == PNG_COLOR_TYPE_PALETTE) png_set_PLTE(png, info, pal, 4);
    png_write_info(png, info);
    const int ch = color == PNG_COLOR_TYPE_RGB_ALPHA ? 4 : color == PNG_COLOR_TYPE_RGB ? 3 : color == PNG_COLOR_TYPE_GRAY_ALPHA ? 2 : 1;
    const size_t rowbytes = (size_t)w * ch * (depth / 8 ? depth / 8 : 1);
    unsigned char *row = malloc(rowbytes);
    assert_non_null(row);
    const int passes = png_set_interlace_handling(png);
    for (int p = 0; p < passes; p++)
        for (int y = 0; y < h; y++) {
            for (size_t i = 0; i < rowbytes; i++) row[i] = color == PNG_COLOR_TYPE_PALETTE ? (unsigned char)(rnd(4) * (depth == 8)) : (unsigned char)rnd(256);
            png_write_row(png, row);
        }
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    free(row);
    fclose(f);
}

static void write_png(const char *path, int w, int h, int color, int depth, int interlace)
{
    write_png_filtered(path, w, h, color, depth, interlace, 0);
}

/* RGB rows all Paeth (the fast path unfilters them two rows at a time, with a byte read and
 * written back past each row) and Paeth mixed with the other filters, at sizes that leave an
 * odd last row, one-pixel rows and columns: decoded as OpenImageIO decodes them. */
EF_TEST(test_paeth_rows_read_as_oiio_does)
{
    char path[1024];
    const char *dir = ef_test_tmpfile("png", "p.png", path, sizeof path);
    const int sizes[][2] = {{1, 1}, {1, 2}, {2, 1}, {1, 7}, {2, 2}, {3, 5}, {17, 4}, {64, 3}, {5, 9}, {400, 11}};
    const int filters[] = {PNG_FILTER_PAETH, PNG_FILTER_PAETH | PNG_FILTER_SUB, PNG_FILTER_PAETH | PNG_FILTER_UP,
                           PNG_ALL_FILTERS};
    for (size_t q = 0; q < sizeof sizes / sizeof *sizes; q++)
        for (size_t f = 0; f < sizeof filters / sizeof *filters; f++) {
            write_png_filtered(path, sizes[q][0], sizes[q][1], PNG_COLOR_TYPE_RGB, 8, PNG_INTERLACE_NONE, filters[f]);
            assert_true(taken(path));
            for (int want = 1; want <= 3; want += 2) {
                EfImage *ref = oiio(path, want), *got = ef_image_read(path, want);
                assert_non_null(got);
                if (memcmp(got->data, ref->data, (size_t)got->width * got->height * want))
                    fail_msg("%dx%d, filters %#x, %d channels: the pixels differ from OpenImageIO's", sizes[q][0],
                             sizes[q][1], (unsigned)filters[f], want);
                ef_image_free(got);
                ef_image_free(ref);
            }
        }
    ef_remove_tree(dir);
}

EF_TEST(test_other_pngs_are_left_to_oiio)
{
    char path[1024];
    const char *dir = ef_test_tmpfile("png", "o.png", path, sizeof path);
    const struct {
        int color, depth, interlace;
    } kinds[] = {{PNG_COLOR_TYPE_RGB, 16, PNG_INTERLACE_NONE},        {PNG_COLOR_TYPE_GRAY, 16, PNG_INTERLACE_NONE},
                 {PNG_COLOR_TYPE_RGB_ALPHA, 8, PNG_INTERLACE_NONE},  {PNG_COLOR_TYPE_GRAY_ALPHA, 8, PNG_INTERLACE_NONE},
                 {PNG_COLOR_TYPE_PALETTE, 8, PNG_INTERLACE_NONE},    {PNG_COLOR_TYPE_RGB, 8, PNG_INTERLACE_ADAM7},
                 {PNG_COLOR_TYPE_GRAY, 4, PNG_INTERLACE_NONE}};
    for (size_t q = 0; q < sizeof kinds / sizeof *kinds; q++) {
        write_png(path, 23, 17, kinds[q].color, kinds[q].depth, kinds[q].interlace);
        if (taken(path)) fail_msg("kind %zu was taken by the fast path", q);
        for (int want = 1; want <= 3; want += 2) {
            EfImage *ref = oiio(path, want), *got = ef_image_read(path, want);
            assert_non_null(got);
            assert_same(got, ref, "a format left to OpenImageIO");
            ef_image_free(got);
            ef_image_free(ref);
        }
    }
    /* the 8-bit gray and RGB ones libpng writes are taken, and read as OpenImageIO reads them */
    write_png(path, 23, 17, PNG_COLOR_TYPE_GRAY, 8, PNG_INTERLACE_NONE);
    assert_true(taken(path));
    write_png(path, 23, 17, PNG_COLOR_TYPE_RGB, 8, PNG_INTERLACE_NONE);
    assert_true(taken(path));
    EfImage *ref = oiio(path, 1), *got = ef_image_read(path, 1);
    assert_same(got, ref, "libpng's RGB as gray");
    ef_image_free(got);
    ef_image_free(ref);
    ef_remove_tree(dir);
}

EF_TEST(test_broken_png_fails_naming_the_file)
{
    char path[1024];
    const char *dir = ef_test_tmpfile("png", "b.png", path, sizeof path);
    EfImage *src = pattern(64, 48, 3);
    assert_int_equal(ef_image_write(path, src), 0);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    unsigned char buf[1 << 16];
    const size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    assert_true(n > 200);
    /* truncated in the pixel data; then one byte of it changed (a CRC / zlib error) */
    for (int mode = 0; mode < 2; mode++) {
        f = fopen(path, "wb");
        assert_non_null(f);
        if (mode == 0) fwrite(buf, 1, n / 2, f);
        else {
            buf[n / 2] ^= 0x5a;
            fwrite(buf, 1, n, f);
        }
        fclose(f);
        ef_error_clear();
        EfImage *img = ef_image_read(path, 1);
        if (img) fail_msg("mode %d: a broken PNG was read", mode);
        assert_non_null(strstr(ef_error_message(), path));
    }
    ef_image_free(src);
    ef_remove_tree(dir);
}

EF_TEST_MAIN(test_png_reads_as_oiio_does, test_every_filter_reads_as_oiio_does,
             test_paeth_rows_read_as_oiio_does, test_other_pngs_are_left_to_oiio,
             test_broken_png_fails_naming_the_file)
