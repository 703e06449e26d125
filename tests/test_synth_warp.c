/* Tests for synth's warp and direct map: the affine closed form, FAPs through the map and
 * back through fapgen, zero FAPs reproduce the face, one moved point stays local. */
#include "tests/synth_util.h"

/* ---------------------------------------------------------------- rendering */

/* The warp maps of a globally affine displacement are that affine map's inverse everywhere
 * inside the mesh (independent closed form). */
EF_TEST(test_warp_maps_affine_closed_form)
{
    const int W = 40, H = 30;
    /* a 3x3 grid of points covering the image, two triangles per cell */
    double src[18], dst[18];
    int tris[8 * 3], nt = 0;
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 3; i++) {
            src[2 * (j * 3 + i)] = i * (W - 1) / 2.0;
            src[2 * (j * 3 + i) + 1] = j * (H - 1) / 2.0;
        }
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            int a = j * 3 + i, b = a + 1, c = a + 3, d = a + 4;
            tris[3 * nt] = a, tris[3 * nt + 1] = b, tris[3 * nt + 2] = d, nt++;
            tris[3 * nt] = a, tris[3 * nt + 1] = d, tris[3 * nt + 2] = c, nt++;
        }
    /* dst = A src + t, A = [[1.1, 0.05], [-0.03, 0.95]], t = (0.7, -0.4) (stays mostly inside) */
    const double A[4] = {0.9, 0.05, -0.03, 0.95}, tx = 0.7, ty = 0.4;
    for (int i = 0; i < 9; i++) {
        dst[2 * i] = A[0] * src[2 * i] + A[1] * src[2 * i + 1] + tx;
        dst[2 * i + 1] = A[2] * src[2 * i] + A[3] * src[2 * i + 1] + ty;
    }
    float *mx = malloc(sizeof(float) * W * H), *my = malloc(sizeof(float) * W * H);
    ef_synth_warp_maps(src, dst, tris, nt, W, H, mx, my);
    const double det = A[0] * A[3] - A[1] * A[2];
    int inside = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            /* expected: A^-1 (p - t) */
            const double px = x - tx, py = y - ty;
            const double ex = (A[3] * px - A[1] * py) / det, ey = (-A[2] * px + A[0] * py) / det;
            if (ex < 0 || ey < 0 || ex > W - 1 || ey > H - 1) continue; /* outside the mesh */
            inside++;
            assert_true(fabs(mx[y * W + x] - ex) < 1e-4);
            assert_true(fabs(my[y * W + x] - ey) < 1e-4);
        }
    assert_true(inside > W * H / 2);
    /* a wild target vertex far outside the image (huge FAPs): the part of the triangle inside
     * the image is still warped (the bounding box is clamped before the int conversion) */
    const double s3[6] = {3, 0, 1e12 + 3, 0, 3, 10}, d3[6] = {0, 0, 1e12, 0, 0, 10};
    const int t3[3] = {0, 1, 2};
    ef_synth_warp_maps(s3, d3, t3, 1, W, H, mx, my);
    assert_true(fabs(mx[1 * W + 2] - 5.0) < 1e-3); /* pixel (2, 1) is inside: src = dst + (3, 0) */
    assert_true(fabs(my[1 * W + 2] - 1.0) < 1e-3);
    assert_true(fabs(mx[20 * W + 2] - 2.0) < 1e-6); /* (2, 20) is outside: identity */
    free(mx);
    free(my);
}

/* The direct FAP -> points map inverts fapgen's measurement: measuring the rendered shape
 * gives the FAPs back (fapgen's own code, an independent computation). */
EF_TEST(test_direct_fap_map_round_trips_through_fapgen)
{
    g_rng = 0xe4281fe26a272bddull; /* its draws of the one-file order (synth_util.h) */
    EF_TEST_REQUIRE_DATA(data);
    char path[1024];
    snprintf(path, sizeof path, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data);
    EfShape neutral, moved;
    assert_int_equal(ef_pts_read(path, &neutral), 0);
    double fap12[12];
    for (int k = 0; k < 12; k++) fap12[k] = 40.0 * (urand() - 0.5) + (k == 0 ? 200 : 0);
    assert_int_equal(ef_synth_fap_to_shape(NULL, &neutral, fap12, &moved), 0);
    EfFapu fu;
    assert_int_equal(ef_fapgen_fapu(&neutral, &fu), 0);
    double values[EF_FAP_COUNT], got[12];
    assert_int_equal(ef_fapgen_frame(&neutral, &fu, &moved, EF_FAPGEN_ALIGN_SIMILARITY, values, NULL), 0);
    ef_fapgen_select12(values, got);
    for (int k = 0; k < 12; k++) assert_true(fabs(got[k] - fap12[k]) < 1e-6);
    /* the mirrored right-side partner moves too (FAP 53 -> 54: right mouth corner x) */
    ef_fapgen_frame(&neutral, &fu, &moved, EF_FAPGEN_ALIGN_SIMILARITY, values, NULL);
    assert_true(fabs(values[54 - 1] - fap12[9]) < 1e-6);
}

/* A renderer on London face 001 smiling (its dlib points into *pts, the image into *img:
 * the caller frees both). */
static EfSynthRenderer *smiling_face_renderer(const char *data, EfShape *pts, EfImage **img)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data);
    assert_int_equal(ef_pts_read(path, pts), 0);
    snprintf(path, sizeof path, "%s/faces/frl-london/smiling/001_08.jpg", data);
    *img = ef_image_read(path, 3);
    assert_non_null(*img);
    EfSynthRenderer *r = ef_synth_renderer_new(*img, pts);
    assert_non_null(r);
    return r;
}

EF_TEST(test_render_zero_faps_reproduces_the_face)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape pts;
    EfImage *img;
    EfSynthRenderer *r = smiling_face_renderer(data, &pts, &img);
    int nt;
    ef_synth_renderer_triangles(r, &nt);
    assert_true(nt > 100);
    EfImage *out = ef_image_clone(img);
    memset(out->data, 0, (size_t)img->width * img->height * 3);
    double zero[12] = {0};
    assert_int_equal(ef_synth_renderer_fap(r, NULL, zero, out, NULL), 0);
    const uint8_t *a = ef_image_u8(img), *b = ef_image_u8(out);
    int maxd = 0;
    for (size_t i = 0; i < (size_t)img->width * img->height * 3; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        if (d > maxd) maxd = d;
    }
    assert_true(maxd <= 1);
    /* a big jaw opening changes the chin region and not the forehead */
    double open[12] = {0};
    open[0] = 400; /* FAP 3 open_jaw, MNS units */
    EfShape moved;
    assert_int_equal(ef_synth_renderer_fap(r, NULL, open, out, &moved), 0);
    assert_true(moved.y[8] > pts.y[8] + 5);
    char path[1024];
    snprintf(path, sizeof path, "%s/synth-open-jaw.png", ef_test_output_dir());
    assert_int_equal(ef_image_write(path, out), 0);
    long changed_chin = 0, changed_top = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const size_t i = ((size_t)y * img->width + x) * 3;
            const int d = abs(a[i] - b[i]) + abs(a[i + 1] - b[i + 1]) + abs(a[i + 2] - b[i + 2]);
            if (d == 0) continue;
            if (y > pts.y[57] && fabs(x - pts.x[8]) < 60) changed_chin++;
            if (y < pts.y[19] - 20) changed_top++;
        }
    assert_true(changed_chin > 500);
    assert_int_equal(changed_top, 0);
    ef_image_free(out);
    ef_synth_renderer_free(r);

    /* landmarks a little outside the image (the chin 5 px below the bottom edge) still work and
     * zero FAPs still reproduce the image; far outside is refused */
    EfShape low = pts;
    const double dy = img->height - 1 - pts.y[8] + 5;
    for (int i = 0; i < EF_SHAPE_N; i++) low.y[i] += dy;
    r = ef_synth_renderer_new(img, &low);
    assert_non_null(r);
    out = ef_image_clone(img);
    memset(out->data, 0, (size_t)img->width * img->height * 3);
    assert_int_equal(ef_synth_renderer_fap(r, NULL, zero, out, NULL), 0);
    assert_memory_equal(out->data, img->data, (size_t)img->width * img->height * 3);
    ef_synth_renderer_free(r);
    for (int i = 0; i < EF_SHAPE_N; i++) low.y[i] += img->height;
    assert_null(ef_synth_renderer_new(img, &low));
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    ef_image_free(out);
    ef_image_free(img);
}

EF_TEST(test_render_moving_one_point_is_local)
{
    EF_TEST_REQUIRE_DATA(data);
    EfShape pts;
    EfImage *img;
    EfSynthRenderer *r = smiling_face_renderer(data, &pts, &img);
    ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_NONE); /* geometry: the warp's locality */
    const int moved_pt = EF_PT_MOUTH_LCORNER;
    EfShape target = pts;
    target.x[moved_pt] += 6;
    target.y[moved_pt] -= 4;
    EfImage *out = ef_image_clone(img);
    assert_int_equal(ef_synth_renderer_shape(r, &target, out), 0);
    /* the mesh points that moved (the corner and the skin points that follow it), and the
     * reach of their triangles: the farthest vertex of any triangle with a moved vertex */
    int nt;
    const int *tris = ef_synth_renderer_triangles(r, &nt);
    const double *src, *dst;
    ef_synth_renderer_mesh(r, &src, &dst);
    int n_moved = 0;
    double reach = 0;
    for (int t = 0; t < nt; t++) {
        int moves = 0;
        for (int k = 0; k < 3; k++) {
            const int q = tris[3 * t + k];
            moves |= src[2 * q] != dst[2 * q] || src[2 * q + 1] != dst[2 * q + 1];
        }
        if (!moves) continue;
        for (int k = 0; k < 3; k++) {
            const int q = tris[3 * t + k];
            assert_true(q < EF_SYNTH_MOVING_PTS || (src[2 * q] == dst[2 * q] && src[2 * q + 1] == dst[2 * q + 1]));
            reach = fmax(reach, hypot(src[2 * q] - pts.x[moved_pt], src[2 * q + 1] - pts.y[moved_pt]));
        }
    }
    for (int q = 0; q < EF_SYNTH_MESH_PTS; q++) n_moved += src[2 * q] != dst[2 * q] || src[2 * q + 1] != dst[2 * q + 1];
    assert_true(n_moved >= 2 && n_moved <= 8); /* the corner and a few cheek points */
    assert_true(reach < 200);
    const uint8_t *a = ef_image_u8(img), *b = ef_image_u8(out);
    long near_changed = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            const size_t i = ((size_t)y * img->width + x) * 3;
            const int d = abs(a[i] - b[i]) + abs(a[i + 1] - b[i + 1]) + abs(a[i + 2] - b[i + 2]);
            const double dist = hypot(x - pts.x[moved_pt], y - pts.y[moved_pt]);
            if (dist > reach + 1) assert_int_equal(d, 0);
            if (dist < 10 && d > 0) near_changed++;
        }
    assert_true(near_changed > 20);
    ef_image_free(out);
    ef_synth_renderer_free(r);
    ef_image_free(img);
}

EF_TEST_MAIN(test_warp_maps_affine_closed_form, test_direct_fap_map_round_trips_through_fapgen,
             test_render_zero_faps_reproduces_the_face, test_render_moving_one_point_is_local)
