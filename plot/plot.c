/* PNG figures with cairo: line-plot panels, matrices, points on images, side-by-side images. */
#define _POSIX_C_SOURCE 200809L
#include "plot/plot.h"

#include <cairo.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/error.h"
#include "core/tmpname.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Writes the surface to path through a temporary file in the same folder. */
static int write_png_atomic(cairo_surface_t *s, const char *path)
{
    char tmp[4096];
    /* unique per process and call (threads, two figures at once); core/tmpname.h */
    if (ef_check_writable_file(path) != 0 || ef_temp_name(tmp, sizeof tmp, path, "tmp", ".png") != 0)
        return ef_error_code();
    cairo_surface_flush(s);
    if (cairo_surface_write_to_png(s, tmp) != CAIRO_STATUS_SUCCESS) {
        unlink(tmp);
        return ef_error_set(EF_ERR_IO, "%s: cannot write PNG", path);
    }
    { /* cairo closes without telling; the bytes must reach the disk before the rename */
        const int fd = open(tmp, O_RDONLY | O_CLOEXEC);
        const int bad = fd < 0 || fsync(fd) != 0;
        if ((fd >= 0 && close(fd) != 0) || bad) {
            unlink(tmp);
            return ef_error_set(EF_ERR_IO, "%s: cannot sync the PNG to disk", path);
        }
    }
    if (rename(tmp, path) != 0) {
        unlink(tmp);
        return ef_error_set(EF_ERR_IO, "%s: cannot rename PNG into place", path);
    }
    return 0;
}

static void set_font(cairo_t *cr, double size, int bold)
{
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size);
}

/* Text anchored at (x, y): ax, ay in {0, 0.5, 1} = left/centre/right, top/middle/bottom. */
static void text_at(cairo_t *cr, double x, double y, double ax, double ay, const char *s)
{
    cairo_text_extents_t e;
    cairo_text_extents(cr, s, &e);
    cairo_move_to(cr, x - ax * e.width - e.x_bearing, y - ay * e.height - e.y_bearing);
    cairo_show_text(cr, s);
}

/* A "nice" tick step for a range. */
static double nice_step(double range, int target)
{
    double raw = range / (target > 0 ? target : 5);
    double mag = pow(10, floor(log10(raw)));
    double f = raw / mag;
    double nf = f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10;
    return nf * mag;
}

static void draw_panel(cairo_t *cr, double x0, double y0, double w, double h, const EfPlotPanel *p)
{
    const double ml = 64, mr = 16, mt = p->title ? 28 : 12, mb = p->xlabel ? 40 : 26;
    double px = x0 + ml, py = y0 + mt, pw = w - ml - mr, ph = h - mt - mb;
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    for (int s = 0; s < p->nseries; s++) {
        const EfPlotSeries *se = &p->series[s];
        for (int i = 0; i < se->n; i++) {
            double xv = se->x ? se->x[i] : i, yv = se->y[i];
            if (!isfinite(xv) || !isfinite(yv)) continue;
            if (xv < xmin) xmin = xv;
            if (xv > xmax) xmax = xv;
            if (yv < ymin) ymin = yv;
            if (yv > ymax) ymax = yv;
        }
    }
    if (!(xmin <= xmax)) xmin = 0, xmax = 1;
    if (!(ymin <= ymax)) ymin = 0, ymax = 1;
    if (p->ymin != 0 || p->ymax != 0) ymin = p->ymin, ymax = p->ymax;
    if (xmax - xmin < 1e-12) xmax = xmin + 1;
    if (ymax - ymin < 1e-12) ymin -= 0.5, ymax += 0.5;
    else if (p->ymin == 0 && p->ymax == 0) {
        double pad = 0.05 * (ymax - ymin);
        ymin -= pad;
        ymax += pad;
    }
    /* frame and grid */
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_rectangle(cr, px, py, pw, ph);
    cairo_fill(cr);
    set_font(cr, 11, 0);
    double ys = nice_step(ymax - ymin, 5), xs = nice_step(xmax - xmin, 8);
    char buf[64];
    cairo_set_line_width(cr, 1);
    for (double v = ceil(ymin / ys) * ys; v <= ymax + 1e-9 * ys; v += ys) {
        double yy = py + ph - (v - ymin) / (ymax - ymin) * ph;
        cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
        cairo_move_to(cr, px, yy);
        cairo_line_to(cr, px + pw, yy);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
        snprintf(buf, sizeof buf, "%g", fabs(v) < 1e-12 * ys ? 0.0 : v);
        text_at(cr, px - 6, yy, 1, 0.5, buf);
    }
    for (double v = ceil(xmin / xs) * xs; v <= xmax + 1e-9 * xs; v += xs) {
        double xx = px + (v - xmin) / (xmax - xmin) * pw;
        cairo_set_source_rgb(cr, 0.92, 0.92, 0.92);
        cairo_move_to(cr, xx, py);
        cairo_line_to(cr, xx, py + ph);
        cairo_stroke(cr);
        cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
        snprintf(buf, sizeof buf, "%g", fabs(v) < 1e-12 * xs ? 0.0 : v);
        text_at(cr, xx, py + ph + 4, 0.5, 0, buf);
    }
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_rectangle(cr, px, py, pw, ph);
    cairo_stroke(cr);
    /* series */
    cairo_save(cr);
    cairo_rectangle(cr, px, py, pw, ph);
    cairo_clip(cr);
    cairo_set_line_width(cr, 1.6);
    for (int s = 0; s < p->nseries; s++) {
        const EfPlotSeries *se = &p->series[s];
        double dash[] = {6, 4};
        cairo_set_dash(cr, dash, se->dashed ? 2 : 0, 0);
        cairo_set_source_rgb(cr, se->r, se->g, se->b);
        int pen = 0;
        for (int i = 0; i < se->n; i++) {
            double xv = se->x ? se->x[i] : i, yv = se->y[i];
            if (!isfinite(xv) || !isfinite(yv)) {
                pen = 0;
                continue;
            }
            double xx = px + (xv - xmin) / (xmax - xmin) * pw;
            double yy = py + ph - (yv - ymin) / (ymax - ymin) * ph;
            if (pen) cairo_line_to(cr, xx, yy);
            else cairo_move_to(cr, xx, yy);
            pen = 1;
        }
        if (se->n == 1 && pen) cairo_rel_line_to(cr, 0.5, 0);
        cairo_stroke(cr);
    }
    cairo_restore(cr);
    cairo_set_dash(cr, NULL, 0, 0);
    /* legend */
    double lx = px + 8, ly = py + 8;
    set_font(cr, 11, 0);
    for (int s = 0; s < p->nseries; s++) {
        const EfPlotSeries *se = &p->series[s];
        if (!se->label) continue;
        cairo_text_extents_t e;
        cairo_text_extents(cr, se->label, &e);
        cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
        cairo_rectangle(cr, lx - 3, ly - 2, 28 + e.x_advance + 6, 16);
        cairo_fill(cr);
        cairo_set_source_rgb(cr, se->r, se->g, se->b);
        double dash[] = {6, 4};
        cairo_set_dash(cr, dash, se->dashed ? 2 : 0, 0);
        cairo_set_line_width(cr, 2);
        cairo_move_to(cr, lx, ly + 6);
        cairo_line_to(cr, lx + 22, ly + 6);
        cairo_stroke(cr);
        cairo_set_dash(cr, NULL, 0, 0);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        text_at(cr, lx + 28, ly + 6, 0, 0.5, se->label);
        lx += 28 + e.x_advance + 18;
    }
    /* labels */
    cairo_set_source_rgb(cr, 0.05, 0.05, 0.05);
    if (p->title) {
        set_font(cr, 13, 1);
        text_at(cr, px + pw / 2, y0 + 6, 0.5, 0, p->title);
    }
    set_font(cr, 11, 0);
    if (p->xlabel) text_at(cr, px + pw / 2, y0 + h - 6, 0.5, 1, p->xlabel);
    if (p->ylabel) {
        cairo_save(cr);
        cairo_translate(cr, x0 + 12, py + ph / 2);
        cairo_rotate(cr, -M_PI / 2);
        text_at(cr, 0, 0, 0.5, 0.5, p->ylabel);
        cairo_restore(cr);
    }
}

int ef_plot_lines_png(const char *path, int width, int panel_h, const EfPlotPanel *panels, int npanels)
{
    if (width < 100 || panel_h < 60 || npanels < 1 || npanels > 64)
        return ef_error_set(EF_ERR_RANGE, "%s: bad plot size %dx%d with %d panels", path, width, panel_h, npanels);
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, panel_h * npanels);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
    cairo_paint(cr);
    for (int i = 0; i < npanels; i++) draw_panel(cr, 0, (double)i * panel_h, width, panel_h, &panels[i]);
    int rc = cairo_status(cr) == CAIRO_STATUS_SUCCESS ? write_png_atomic(s, path)
                                                      : ef_error_set(EF_ERR_INTERNAL, "%s: cairo drawing failed", path);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    return rc;
}

int ef_plot_matrix_png(const char *path, const char *title, int n, const char *const *row_labels,
                       const char *const *col_labels, const double *values, double vmin, double vmax,
                       const char *fmt, const char *row_axis, const char *col_axis)
{
    if (n < 1 || n > 64) return ef_error_set(EF_ERR_RANGE, "%s: bad matrix size %d", path, n);
    const int cell = 64, left = 130, top = 110, pad = 20;
    int W = left + n * cell + pad, H = top + n * cell + pad + 10;
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    double span = vmax - vmin > 1e-12 ? vmax - vmin : 1;
    char buf[64];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j < n; j++) {
            double v = values[i * n + j];
            double t = isfinite(v) ? (v - vmin) / span : 0;
            if (t < 0) t = 0;
            if (t > 1) t = 1;
            /* white -> deep blue */
            cairo_set_source_rgb(cr, 1 - 0.85 * t, 1 - 0.6 * t, 1 - 0.2 * t);
            cairo_rectangle(cr, left + j * cell, top + i * cell, cell, cell);
            cairo_fill(cr);
            cairo_set_source_rgb(cr, t > 0.55 ? 1 : 0.1, t > 0.55 ? 1 : 0.1, t > 0.55 ? 1 : 0.1);
            set_font(cr, 13, i == j);
            snprintf(buf, sizeof buf, fmt ? fmt : "%.2f", v);
            text_at(cr, left + j * cell + cell / 2.0, top + i * cell + cell / 2.0, 0.5, 0.5, buf);
        }
    }
    cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
    cairo_set_line_width(cr, 1);
    cairo_rectangle(cr, left, top, n * cell, n * cell);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    set_font(cr, 12, 0);
    for (int i = 0; i < n; i++) {
        if (row_labels && row_labels[i]) text_at(cr, left - 8, top + i * cell + cell / 2.0, 1, 0.5, row_labels[i]);
        if (col_labels && col_labels[i]) {
            cairo_save(cr);
            cairo_translate(cr, left + i * cell + cell / 2.0, top - 8);
            cairo_rotate(cr, -M_PI / 4);
            text_at(cr, 0, 0, 0, 0.5, col_labels[i]);
            cairo_restore(cr);
        }
    }
    set_font(cr, 12, 1);
    if (title) text_at(cr, W / 2.0, 8, 0.5, 0, title);
    set_font(cr, 11, 0);
    if (col_axis) text_at(cr, left + n * cell / 2.0, 30, 0.5, 0, col_axis);
    if (row_axis) {
        cairo_save(cr);
        cairo_translate(cr, 14, top + n * cell / 2.0);
        cairo_rotate(cr, -M_PI / 2);
        text_at(cr, 0, 0, 0.5, 0.5, row_axis);
        cairo_restore(cr);
    }
    int rc = write_png_atomic(s, path);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    return rc;
}

/* Copies an 8-bit gray/RGB image into a cairo RGB24 surface at (ox, oy). */
static void blit_image(cairo_surface_t *s, const EfImage *img, int ox, int oy)
{
    unsigned char *d = cairo_image_surface_get_data(s);
    int stride = cairo_image_surface_get_stride(s);
    int W = cairo_image_surface_get_width(s), H = cairo_image_surface_get_height(s);
    const uint8_t *p = ef_image_u8(img);
    cairo_surface_flush(s);
    for (int y = 0; y < img->height && y + oy < H; y++) {
        uint32_t *row = (uint32_t *)(d + (size_t)(y + oy) * stride);
        for (int x = 0; x < img->width && x + ox < W; x++) {
            const uint8_t *q = p + ((size_t)y * img->width + x) * img->channels;
            uint8_t r = q[0], g = img->channels == 3 ? q[1] : q[0], b = img->channels == 3 ? q[2] : q[0];
            row[x + ox] = 0xff000000u | ((uint32_t)r << 16) | ((uint32_t)g << 8) | b;
        }
    }
    cairo_surface_mark_dirty(s);
}

int ef_plot_points_png(const char *path, const EfImage *img, const EfPlotPointSet *sets, int nsets, const char *caption)
{
    if (!img || img->type != EF_PIX_U8) return ef_error_set(EF_ERR_INTERNAL, "%s: need an 8-bit image", path);
    int cap_h = caption ? 24 : 0;
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, img->width, img->height + cap_h);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    blit_image(s, img, 0, 0);
    char buf[16];
    for (int k = 0; k < nsets; k++) {
        const EfPlotPointSet *ps = &sets[k];
        for (int i = 0; i < ps->n; i++) {
            double x = ps->xy[2 * i], y = ps->xy[2 * i + 1];
            if (!isfinite(x) || !isfinite(y)) continue;
            cairo_set_source_rgb(cr, ps->r, ps->g, ps->b);
            cairo_arc(cr, x, y, ps->radius > 0 ? ps->radius : 2, 0, 2 * M_PI);
            cairo_fill(cr);
            if (ps->number_points) {
                set_font(cr, 9, 0);
                snprintf(buf, sizeof buf, "%d", i);
                text_at(cr, x + 3, y - 3, 0, 1, buf);
            }
        }
    }
    if (caption) {
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        set_font(cr, 12, 0);
        text_at(cr, 6, img->height + cap_h / 2.0, 0, 0.5, caption);
    }
    int rc = write_png_atomic(s, path);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    return rc;
}

int ef_plot_side_by_side_png(const char *path, const EfImage *const *imgs, int nimgs, const char *const *captions)
{
    if (nimgs < 1) return ef_error_set(EF_ERR_RANGE, "%s: no images", path);
    int W = 0, H = 0;
    for (int i = 0; i < nimgs; i++) {
        if (!imgs[i] || imgs[i]->type != EF_PIX_U8) return ef_error_set(EF_ERR_INTERNAL, "%s: need 8-bit images", path);
        W += imgs[i]->width;
        if (imgs[i]->height > H) H = imgs[i]->height;
    }
    int cap_h = captions ? 24 : 0;
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H + cap_h);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    int ox = 0;
    for (int i = 0; i < nimgs; i++) {
        blit_image(s, imgs[i], ox, 0);
        if (captions && captions[i]) {
            cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
            set_font(cr, 12, 0);
            text_at(cr, ox + imgs[i]->width / 2.0, H + cap_h / 2.0, 0.5, 0.5, captions[i]);
        }
        ox += imgs[i]->width;
    }
    int rc = write_png_atomic(s, path);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    return rc;
}

int ef_plot_grid_png(const char *path, const char *title, int nrows, const char *const *row_labels, const EfPlotCell *cells,
                     int n, int max_cols)
{
    if (nrows < 1 || n < 0 || max_cols < 1) return ef_error_set(EF_ERR_RANGE, "%s: no rows", path);
    int cw = 1, ch = 1, cols = 1;
    for (int i = 0; i < n; i++) {
        if (!cells[i].img || cells[i].img->type != EF_PIX_U8 || cells[i].row < 0 || cells[i].row >= nrows)
            return ef_error_set(EF_ERR_INTERNAL, "%s: cell %d: need an 8-bit image in a row", path, i);
        if (cells[i].img->width > cw) cw = cells[i].img->width;
        if (cells[i].img->height > ch) ch = cells[i].img->height;
    }
    int *in_row = calloc((size_t)nrows, sizeof *in_row);
    if (!in_row) return ef_error_set(EF_ERR_NOMEM, "%s: no memory", path);
    for (int i = 0; i < n; i++) in_row[cells[i].row]++;
    for (int r = 0; r < nrows; r++)
        if (in_row[r] > cols) cols = in_row[r] < max_cols ? in_row[r] : max_cols;
    const int lab_w = 120, cap_h = 16, top = title ? 28 : 4, gap = 4;
    int W = lab_w + cols * (cw + gap);
    const int H = top + nrows * (ch + cap_h + gap);
    if (title && W < 12 + 8 * (int)strlen(title)) W = 12 + 8 * (int)strlen(title); /* the title fits (13 px bold) */
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    if (title) {
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        set_font(cr, 13, 1);
        text_at(cr, 6, 14, 0, 0.5, title);
    }
    int *done = calloc((size_t)nrows, sizeof *done);
    for (int i = 0; done && i < n; i++) {
        const EfPlotCell *c = &cells[i];
        if (done[c->row] >= max_cols) continue;
        const int x = lab_w + done[c->row]++ * (cw + gap), y = top + c->row * (ch + cap_h + gap);
        blit_image(s, c->img, x, y);
        if (c->caption) {
            const double col[3][3] = {{0.1, 0.1, 0.1}, {0.0, 0.5, 0.0}, {0.8, 0.0, 0.0}};
            const int m = c->mark >= 0 && c->mark <= 2 ? c->mark : 0;
            cairo_set_source_rgb(cr, col[m][0], col[m][1], col[m][2]);
            set_font(cr, 10, m == 2);
            text_at(cr, x + cw / 2.0, y + ch + cap_h / 2.0, 0.5, 0.5, c->caption);
        }
    }
    for (int r = 0; r < nrows; r++) {
        char lab[160];
        const int y = top + r * (ch + cap_h + gap);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        set_font(cr, 12, 1);
        text_at(cr, 6, y + ch / 2.0 - 8, 0, 0.5, row_labels && row_labels[r] ? row_labels[r] : "");
        set_font(cr, 10, 0);
        if (in_row[r] > max_cols) snprintf(lab, sizeof lab, "first %d of %d", max_cols, in_row[r]);
        else snprintf(lab, sizeof lab, "%d", in_row[r]);
        text_at(cr, 6, y + ch / 2.0 + 8, 0, 0.5, lab);
    }
    free(done);
    free(in_row);
    int rc = write_png_atomic(s, path);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    return rc;
}
