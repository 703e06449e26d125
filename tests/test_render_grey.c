/* A grey photo (CK+'s frames, a black-and-white camera) read as RGB renders grey: the colours
 * the renderer paints (the teeth's ivory, the mouth's interior, a smile's flushed cheeks) come
 * out as their luma, what the same expression drawn on the colour photo shows to a grey camera;
 * colour photos keep their colours; zero FAPs give the grey neutral byte for byte. */
#include "tests/fold_util.h" /* k_apex, k_emotion: the judge recipe's six synthesized apexes */

static int chroma(const uint8_t *p) { return (int)fmax(p[0], fmax(p[1], p[2])) - (int)fmin(p[0], fmin(p[1], p[2])); }
static double luma3(const uint8_t *p) { return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]; }

/* The grey copy of img a grey camera would give: every pixel its rounded luma, in 3 channels
 * (channels 3) or one. */
static EfImage *grey_copy(const EfImage *img, int channels)
{
    EfImage *g = ef_image_new(img->width, img->height, channels, EF_PIX_U8);
    assert_non_null(g);
    const uint8_t *s = ef_image_u8(img);
    uint8_t *d = ef_image_u8(g);
    for (size_t i = 0; i < (size_t)img->width * img->height; i++) {
        const uint8_t l = (uint8_t)lround(luma3(s + 3 * i));
        for (int c = 0; c < channels; c++) d[channels * i + c] = l;
    }
    return g;
}

/* On single_face and four London faces (light and dark skin), each apex rendered on the colour
 * photo and on its grey copy: the grey render holds no colour (every pixel's chroma <= 1), its
 * luma is the colour render's where the expression changed the face (mean |difference| under 2
 * grey levels over those pixels), the 1-channel renderer (its own luma code) draws the same
 * picture within rounding, and the colour render keeps its colours. */
static void test_grey_photo_renders_grey(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    static const int k_faces[] = {0, 1, 22, 61, 82};
    EfFapMap *map = default_map();
    LondonFace lf = {.data = data, LONDON_IDS(k_faces)};
    while (london_next(&lf)) {
        EfImage *g3 = grey_copy(lf.img, 3), *g1 = grey_copy(lf.img, 1);
        EfImage *o3 = ef_image_clone(g3), *o1 = ef_image_clone(g1);
        EfSynthRenderer *r3 = ef_synth_renderer_new(g3, &lf.pts), *r1 = ef_synth_renderer_new(g1, &lf.pts);
        assert_non_null(r3);
        assert_non_null(r1);
        const size_t np = (size_t)g3->width * g3->height;
        double zero[12] = {0};
        assert_int_equal(ef_synth_renderer_fap(r3, map, zero, o3, NULL), 0);
        assert_memory_equal(ef_image_u8(o3), ef_image_u8(g3), np * 3);
        for (int e = 0; e < 6; e++) {
            assert_int_equal(ef_synth_renderer_fap(lf.r, map, k_apex[e], lf.out, NULL), 0);
            assert_int_equal(ef_synth_renderer_fap(r3, map, k_apex[e], o3, NULL), 0);
            assert_int_equal(ef_synth_renderer_fap(r1, map, k_apex[e], o1, NULL), 0);
            const uint8_t *c = ef_image_u8(lf.out), *n = ef_image_u8(lf.img), *g = ef_image_u8(o3), *one = ef_image_u8(o1);
            int max_chroma = 0, max_1ch = 0;
            size_t changed = 0;
            double dl = 0, d1 = 0, col = 0;
            for (size_t i = 0; i < np; i++) {
                max_chroma = (int)fmax(max_chroma, chroma(g + 3 * i));
                max_1ch = (int)fmax(max_1ch, abs((int)g[3 * i] - (int)one[i]));
                d1 += abs((int)g[3 * i] - (int)one[i]);
                if (fabs(luma3(c + 3 * i) - luma3(n + 3 * i)) < 8) continue;
                changed++;
                dl += fabs(luma3(c + 3 * i) - g[3 * i]);
                col += chroma(c + 3 * i);
            }
            assert_true(changed > 200);
            fprintf(stderr,
                    "face %3d %-8s: grey render chroma <= %d; |luma(colour render) - grey render| %.2f over the %zu "
                    "pixels the expression changed; 1-channel render: max %d, mean %.3f; colour render's mean chroma "
                    "there %.1f\n",
                    lf.id, k_emotion[e], max_chroma, dl / changed, changed, max_1ch, d1 / np, col / changed);
            assert_true(max_chroma <= 1);
            assert_true(dl / changed < 2.0);
            assert_true(max_1ch <= 3 && d1 / np < 0.05);
            assert_true(col / changed > 8); /* the colour photo's render is not greyed */
        }
        ef_synth_renderer_free(r3), ef_synth_renderer_free(r1);
        ef_image_free(o3), ef_image_free(o1), ef_image_free(g3), ef_image_free(g1);
    }
    assert_int_equal(lf.tested, 5);
    ef_fapmap_free(map);
}

/* A grey photo with a little colour noise in it (a camera's or a codec's: up to 3 levels of
 * chroma) is grey too: zero FAPs give it byte for byte, and nothing the renderer paints has more
 * chroma than the photo's own plus one. One level more of chroma (4) and it is a colour photo:
 * the smile's teeth keep their ivory. */
static void test_noisy_grey_photo(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape pts;
    EfImage *img = load_neutral(data, 1, &pts);
    assert_non_null(img);
    EfFapMap *map = default_map();
    for (int amp = 3; amp <= 4; amp++) {
        EfImage *g = grey_copy(img, 3);
        uint8_t *p = ef_image_u8(g);
        const size_t np = (size_t)g->width * g->height;
        unsigned s = 12345;
        for (size_t i = 0; i < np; i++) { /* a chroma of 0..amp on one channel, never clipped */
            s = s * 1103515245u + 12345u;
            const int k = (int)((s >> 16) % 3), d = (int)((s >> 8) % (unsigned)(amp + 1));
            p[3 * i + k] = (uint8_t)(p[3 * i + k] > 127 ? p[3 * i + k] - d : p[3 * i + k] + d);
        }
        EfImage *o = ef_image_clone(g);
        EfSynthRenderer *r = ef_synth_renderer_new(g, &pts);
        assert_non_null(r);
        double zero[12] = {0};
        assert_int_equal(ef_synth_renderer_fap(r, map, zero, o, NULL), 0);
        assert_memory_equal(ef_image_u8(o), p, np * 3);
        assert_int_equal(ef_synth_renderer_fap(r, map, k_apex[0], o, NULL), 0);
        int max_chroma = 0;
        for (size_t i = 0; i < np; i++) max_chroma = (int)fmax(max_chroma, chroma(ef_image_u8(o) + 3 * i));
        fprintf(stderr, "photo chroma <= %d: the smile's largest chroma %d\n", amp, max_chroma);
        if (amp == 3)
            assert_true(max_chroma <= amp + 1);
        else
            assert_true(max_chroma > 15);
        ef_synth_renderer_free(r);
        ef_image_free(o), ef_image_free(g);
    }
    ef_fapmap_free(map);
    ef_image_free(img);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_grey_photo_renders_grey),
        cmocka_unit_test(test_noisy_grey_photo),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
