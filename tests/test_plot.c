/* Tests for plot/ (plot.h): the figures are read back and checked where the data says ink must be. */
#include "tests/testutil.h"

#include "plot/plot.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"

static int is_red(const uint8_t *p) { return p[0] > 200 && p[1] < 80 && p[2] < 80; }

EF_TEST(test_line_plot_draws_series_where_data_is)
{
    char path[600];
    const char *dir = ef_test_tmpfile("plot", "lines.png", path, sizeof path);
    double y[50];
    for (int i = 0; i < 50; i++) y[i] = 0.25; /* a flat line a quarter of the way up */
    EfPlotSeries se = {NULL, y, 50, 1, 0, 0, "flat", 0};
    EfPlotPanel p = {"t", "frame", "value", 0, 1, &se, 1};
    assert_int_equal(ef_plot_lines_png(path, 400, 200, &p, 1), 0);
    EfImage *img = ef_image_read(path, 3);
    assert_non_null(img);
    assert_int_equal(img->width, 400);
    assert_int_equal(img->height, 200);
    /* count red pixels per row: the line is one narrow band, below the middle */
    int best_row = -1, best = 0;
    for (int r = 0; r < img->height; r++) {
        int c = 0;
        for (int x = 0; x < img->width; x++) c += is_red(ef_image_u8(img) + 3 * ((size_t)r * img->width + x));
        if (c > best) best = c, best_row = r;
    }
    assert_true(best > 200);               /* spans most of the plot width */
    assert_true(best_row > img->height / 2); /* y = 0.25 is in the lower half */
    ef_image_free(img);
    /* bad sizes are refused */
    assert_int_equal(ef_plot_lines_png(path, 10, 10, &p, 1), EF_ERR_RANGE);
    ef_remove_tree(dir);
}

EF_TEST(test_matrix_and_points)
{
    char path[600];
    const char *dir = ef_test_tmpfile("plot", "m.png", path, sizeof path);
    double v[4] = {1, 0, 0.5, 0.5};
    const char *lab[] = {"a", "b"};
    assert_int_equal(ef_plot_matrix_png(path, "m", 2, lab, lab, v, 0, 1, "%.2f", "true", "predicted"), 0);
    EfImage *img = ef_image_read(path, 3);
    assert_non_null(img);
    /* cell (0,0) (value 1) is darker than cell (0,1) (value 0): sample near the cell corners */
    const uint8_t *p00 = ef_image_u8(img) + 3 * ((size_t)(110 + 4) * img->width + 130 + 4);
    const uint8_t *p01 = ef_image_u8(img) + 3 * ((size_t)(110 + 4) * img->width + 130 + 64 + 4);
    assert_true(p00[0] + 0 < p01[0]);
    ef_image_free(img);

    EfImage *base = ef_image_new(50, 40, 3, EF_PIX_U8);
    assert_non_null(base);
    double xy[2] = {20, 10};
    EfPlotPointSet ps = {xy, 1, 1, 0, 0, 3, 0};
    snprintf(path, sizeof path, "%s/p.png", dir);
    assert_int_equal(ef_plot_points_png(path, base, &ps, 1, NULL), 0);
    img = ef_image_read(path, 3);
    assert_non_null(img);
    assert_true(is_red(ef_image_u8(img) + 3 * ((size_t)10 * 50 + 20)));
    assert_false(is_red(ef_image_u8(img) + 3 * ((size_t)30 * 50 + 40)));
    ef_image_free(img);
    ef_image_free(base);
    ef_remove_tree(dir);
}

EF_TEST(test_fap_curves_and_side_by_side)
{
    const int T = 20;
    EfFapSeq *est = ef_fap_new(T, 25, "est");
    assert_non_null(est);
    double v[12] = {0};
    for (int t = 0; t < T; t++) {
        v[0] = 10 * t; /* FAP 3 rises */
        ef_fap_set12(est, t, v);
    }
    EfPlotFapCurves *c = ef_plot_fap_curves_new(400, 330, 4, 3, est, NULL);
    assert_non_null(c);
    assert_null(ef_plot_fap_curves_new(10, 10, 4, 3, est, NULL)); /* bad sizes refused */
    assert_int_equal(ef_error_code(), EF_ERR_RANGE);
    /* the side-by-side frame: left | right above the curves, a green cursor at frame t */
    EfImage *l = ef_image_new(200, 100, 3, EF_PIX_U8), *r = ef_image_new(200, 100, 3, EF_PIX_U8);
    EfImage *canvas = ef_image_new(400, 430, 3, EF_PIX_U8);
    assert_true(l && r && canvas);
    memset(ef_image_u8(l), 0, 200 * 100 * 3);
    for (int i = 0; i < 200 * 100; i++) ef_image_u8(l)[3 * i] = 255;      /* red */
    memset(ef_image_u8(r), 0, 200 * 100 * 3);
    for (int i = 0; i < 200 * 100; i++) ef_image_u8(r)[3 * i + 2] = 255;  /* blue */
    const EfImage *panes[2] = {l, r};
    assert_int_equal(ef_plot_compose_panes(canvas, panes, 2, c, T - 1), 0);
    const uint8_t *cd = ef_image_u8(canvas);
    assert_true(is_red(cd + 3 * (50 * 400 + 10)));
    assert_int_equal(cd[3 * (50 * 400 + 300) + 2], 255);
    /* the cursor of the first panel at the last frame: its right edge (x0 40 + plot width 50) */
    int green = 0;
    for (int x = 0; x < 400; x++) {
        const uint8_t *p = cd + 3 * ((size_t)(100 + 40) * 400 + x);
        green += p[0] == 20 && p[1] == 150 && p[2] == 40;
    }
    assert_int_equal(green, 4); /* one cursor per panel column */
    EfImage *small = ef_image_new(300, 430, 3, EF_PIX_U8);
    assert_int_equal(ef_plot_compose_panes(small, panes, 2, c, 0), EF_ERR_RANGE);
    /* three panes, no curves: the third pane at 2W */
    EfImage *wide = ef_image_new(600, 100, 3, EF_PIX_U8);
    const EfImage *three[3] = {l, r, l};
    assert_int_equal(ef_plot_compose_panes(wide, three, 3, NULL, 0), 0);
    assert_true(is_red(ef_image_u8(wide) + 3 * (50 * 600 + 450)));
    assert_int_equal(ef_image_u8(wide)[3 * (50 * 600 + 250) + 2], 255);
    assert_int_equal(ef_plot_compose_panes(wide, three, 2, NULL, 0), EF_ERR_RANGE); /* 2 panes are 400 wide */
    ef_image_free(wide);
    ef_image_free(small);
    ef_image_free(l);
    ef_image_free(r);
    ef_image_free(canvas);
    ef_plot_fap_curves_free(c);
    /* the eval report's stacked comparison: 12 panels */
    char path[600];
    const char *dir = ef_test_tmpfile("plot", "cmp.png", path, sizeof path);
    double e[20 * 12], x[20 * 12];
    for (int i = 0; i < 20 * 12; i++) e[i] = i % 7, x[i] = i % 5;
    assert_int_equal(ef_plot_fap_compare_png(path, "s (happy)", e, 12, x, 12, 20, 300, 80), 0);
    EfImage *img = ef_image_read(path, 3);
    assert_non_null(img);
    assert_int_equal(img->width, 300);
    assert_int_equal(img->height, 12 * 80);
    ef_image_free(img);
    ef_fap_free(est);
    ef_remove_tree(dir);
}

/* The thumbnail grid: each cell where its row and order put it, at most max_cols per row. */
EF_TEST(test_grid_places_cells_by_row)
{
    char path[600];
    const char *dir = ef_test_tmpfile("plot", "grid.png", path, sizeof path);
    EfImage *red = ef_image_new(20, 20, 3, EF_PIX_U8), *blue = ef_image_new(20, 20, 3, EF_PIX_U8);
    assert_non_null(red);
    assert_non_null(blue);
    for (int i = 0; i < 400; i++) ef_image_u8(red)[3 * i] = 255, ef_image_u8(blue)[3 * i + 2] = 255;
    /* row 0: blue, red, blue (3 cells, 2 shown); row 1: red */
    const EfPlotCell cells[4] = {{blue, "b", 0, 1}, {red, "r", 0, 2}, {blue, "b", 0, 0}, {red, "r", 1, 0}};
    const char *rows[2] = {"first", "second"};
    assert_int_equal(ef_plot_grid_png(path, NULL, 2, rows, cells, 4, 2), 0);
    EfImage *img = ef_image_read(path, 3);
    assert_non_null(img);
    /* layout: labels 120 px, slots 20 + 4 wide; top 4, rows 20 + 16 + 4 high */
    assert_int_equal(img->width, 120 + 2 * 24);
    assert_int_equal(img->height, 4 + 2 * 40);
    const uint8_t *b0 = ef_image_u8(img) + 3 * ((size_t)14 * img->width + 130);
    const uint8_t *r0 = ef_image_u8(img) + 3 * ((size_t)14 * img->width + 154);
    const uint8_t *r1 = ef_image_u8(img) + 3 * ((size_t)54 * img->width + 130);
    assert_true(b0[2] > 200 && b0[0] < 50);
    assert_true(is_red(r0));
    assert_true(is_red(r1));
    ef_image_free(img);
    /* with a title: as wide as the title needs, the cells 24 px lower */
    assert_int_equal(ef_plot_grid_png(path, "a title longer than the two cells", 2, rows, cells, 4, 2), 0);
    img = ef_image_read(path, 3);
    assert_non_null(img);
    assert_true(img->width >= 12 + 8 * 33);
    assert_true(is_red(ef_image_u8(img) + 3 * ((size_t)(14 + 24) * img->width + 154)));
    ef_image_free(img);
    /* a cell outside the rows is refused */
    const EfPlotCell bad = {red, "r", 2, 0};
    assert_int_equal(ef_plot_grid_png(path, NULL, 2, rows, &bad, 1, 2), EF_ERR_INTERNAL);
    ef_image_free(red);
    ef_image_free(blue);
    ef_remove_tree(dir);
}

EF_TEST_MAIN(test_line_plot_draws_series_where_data_is, test_matrix_and_points,
             test_fap_curves_and_side_by_side, test_grid_places_cells_by_row)
