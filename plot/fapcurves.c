/* FAP curves: the eval report's stacked comparison and render's in-memory curve strip. */
#include "plot/plot.h"

#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/obs.h"

#define NF EF_OBS_NFAP

int ef_plot_fap_compare_png(const char *path, const char *title, const double *est, int est_stride,
                            const double *ext, int ext_stride, int T, int width, int panel_h)
{
    if (T < 1) return ef_error_set(EF_ERR_RANGE, "%s: no frames to plot", path);
    EfPlotPanel panels[NF];
    EfPlotSeries series[2 * NF];
    char titles[NF][200];
    double *cols = ef_malloc_array((size_t)2 * NF * T, sizeof *cols);
    if (!cols) return EF_ERR_NOMEM;
    for (int k = 0; k < NF; k++) {
        double *ye = cols + (size_t)(2 * k) * T, *yx = cols + (size_t)(2 * k + 1) * T;
        double lo = INFINITY, hi = -INFINITY;
        for (int t = 0; t < T; t++) {
            ye[t] = est[(size_t)t * est_stride + k];
            yx[t] = ext[(size_t)t * ext_stride + k];
            lo = fmin(lo, fmin(ye[t], yx[t]));
            hi = fmax(hi, fmax(ye[t], yx[t]));
        }
        /* the legend (first panel only) sits top-left: headroom above the data so it never
         * hides a curve */
        if (!(hi - lo >= 1)) lo -= 0.5, hi += 0.5;
        const double span = hi - lo;
        series[2 * k] = (EfPlotSeries){NULL, ye, T, 0.85, 0.1, 0.1, k == 0 ? "estimated" : NULL, 0};
        series[2 * k + 1] = (EfPlotSeries){NULL, yx, T, 0.1, 0.3, 0.9, k == 0 ? "extracted" : NULL, 1};
        snprintf(titles[k], sizeof titles[k], "%.180s: FAP %d", title ? title : "", ef_obs_fap_ids[k]);
        panels[k] = (EfPlotPanel){titles[k], k == NF - 1 ? "frame" : NULL, "FAPU", lo - 0.05 * span,
                                  hi + (k == 0 ? 0.45 : 0.05) * span, series + 2 * k, 2};
    }
    const int rc = ef_plot_lines_png(path, width, panel_h, panels, NF);
    free(cols);
    return rc;
}

struct EfPlotFapCurves {
    int w, h;
    int cols, rows;
    double px0[NF], pw; /* plot x origin of each panel and plot width */
    double py0[NF], ph;
    int n_frames;
    uint8_t *rgb; /* w*h*3 static picture */
};

static const char *const k_fap_names[NF] = {"open_jaw",          "close_t_l_eyelid",  "close_b_l_eyelid",
                                            "raise_l_i_eyebrow", "raise_l_m_eyebrow", "raise_l_o_eyebrow",
                                            "squeeze_l_eyebrow", "lower_t_midlip_o",  "raise_b_midlip_o",
                                            "stretch_l_cornerlip_o", "raise_l_cornerlip_o", "stretch_l_nose"};

static void curves_draw(EfPlotFapCurves *c, cairo_t *cr, const EfFapSeq *est, const EfFapSeq *orig)
{
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    const double cw = (double)c->w / c->cols, ch = (double)c->h / c->rows;
    const int T = c->n_frames;
    c->pw = cw - 50;
    c->ph = ch - 34;
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    for (int k = 0; k < NF; k++) {
        const int col = k % c->cols, row = k / c->cols;
        const double x0 = col * cw + 40, y0 = row * ch + 18;
        c->px0[k] = x0;
        c->py0[k] = y0;
        double lo = 0, hi = 0, v[NF];
        for (int s = 0; s < 2; s++) {
            const EfFapSeq *f = s ? orig : est;
            for (int t = 0; f && t < f->n_frames; t++) {
                ef_fap_get12(f, t, v);
                lo = fmin(lo, v[k]);
                hi = fmax(hi, v[k]);
            }
        }
        if (hi - lo < 1) hi += 0.5, lo -= 0.5;
        const double pad = 0.05 * (hi - lo);
        lo -= pad;
        hi += pad;
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_font_size(cr, 11);
        char lab[96];
        snprintf(lab, sizeof lab, "FAP %d %s", ef_obs_fap_ids[k], k_fap_names[k]);
        cairo_move_to(cr, x0, y0 - 5);
        cairo_show_text(cr, lab);
        cairo_set_font_size(cr, 9);
        snprintf(lab, sizeof lab, "%.0f", hi);
        cairo_move_to(cr, x0 - 36, y0 + 8);
        cairo_show_text(cr, lab);
        snprintf(lab, sizeof lab, "%.0f", lo);
        cairo_move_to(cr, x0 - 36, y0 + c->ph);
        cairo_show_text(cr, lab);
        cairo_set_line_width(cr, 1);
        cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
        cairo_rectangle(cr, x0 + 0.5, y0 + 0.5, c->pw, c->ph);
        cairo_stroke(cr);
        if (lo < 0 && hi > 0) { /* zero line */
            const double yz = y0 + c->ph * hi / (hi - lo);
            cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
            cairo_move_to(cr, x0, yz);
            cairo_line_to(cr, x0 + c->pw, yz);
            cairo_stroke(cr);
        }
        for (int s = 1; s >= 0; s--) {
            const EfFapSeq *f = s ? orig : est;
            if (!f || f->n_frames < 1) continue;
            if (s) cairo_set_source_rgb(cr, 0.1, 0.3, 0.9);
            else cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
            cairo_set_line_width(cr, s ? 1.2 : 1.6);
            for (int t = 0; t < f->n_frames; t++) {
                ef_fap_get12(f, t, v);
                const double x = x0 + c->pw * (T > 1 ? (double)t / (T - 1) : 0.5);
                const double y = y0 + c->ph * (hi - v[k]) / (hi - lo);
                if (t == 0) cairo_move_to(cr, x, y);
                else cairo_line_to(cr, x, y);
            }
            cairo_stroke(cr);
        }
    }
    cairo_set_font_size(cr, 11); /* legend */
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_move_to(cr, c->w - 250, c->h - 4);
    cairo_show_text(cr, "estimated");
    if (orig) {
        cairo_set_source_rgb(cr, 0.1, 0.3, 0.9);
        cairo_move_to(cr, c->w - 160, c->h - 4);
        cairo_show_text(cr, "original (extracted)");
    }
}

EfPlotFapCurves *ef_plot_fap_curves_new(int w, int h, int cols, int rows, const EfFapSeq *est, const EfFapSeq *orig)
{
    if (!est || w < 64 || h < 64 || w > 16384 || h > 16384 || cols < 1 || rows < 1 || cols * rows < NF) {
        ef_error_set(EF_ERR_RANGE, "FAP curves: bad size %dx%d in %dx%d panels", w, h, cols, rows);
        return NULL;
    }
    EfPlotFapCurves *c = ef_calloc(1, sizeof *c);
    cairo_surface_t *sf = NULL;
    cairo_t *cr = NULL;
    if (!c) return NULL;
    c->w = w, c->h = h, c->cols = cols, c->rows = rows, c->n_frames = est->n_frames;
    c->rgb = ef_malloc_array((size_t)w * h, 3);
    if (!c->rgb) goto fail;
    sf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
    if (cairo_surface_status(sf) != CAIRO_STATUS_SUCCESS) {
        ef_error_set(EF_ERR_NOMEM, "FAP curves: cannot create a %dx%d cairo surface", w, h);
        goto fail;
    }
    cr = cairo_create(sf);
    curves_draw(c, cr, est, orig);
    cairo_surface_flush(sf);
    const unsigned char *d = cairo_image_surface_get_data(sf);
    const int stride = cairo_image_surface_get_stride(sf);
    for (int y = 0; y < h; y++) {
        const uint32_t *row = (const uint32_t *)(const void *)(d + (size_t)y * stride);
        for (int x = 0; x < w; x++) {
            uint8_t *o = c->rgb + ((size_t)y * w + x) * 3;
            o[0] = (uint8_t)(row[x] >> 16);
            o[1] = (uint8_t)(row[x] >> 8);
            o[2] = (uint8_t)row[x];
        }
    }
    cairo_destroy(cr);
    cairo_surface_destroy(sf);
    return c;
fail:
    if (cr) cairo_destroy(cr);
    if (sf) cairo_surface_destroy(sf);
    ef_plot_fap_curves_free(c);
    return NULL;
}

void ef_plot_fap_curves_free(EfPlotFapCurves *c)
{
    if (!c) return;
    free(c->rgb);
    free(c);
}

void ef_plot_fap_curves_blit(const EfPlotFapCurves *c, int t, uint8_t *dst, int dst_w, int y_off)
{
    for (int y = 0; y < c->h; y++)
        memcpy(dst + ((size_t)(y + y_off) * dst_w) * 3, c->rgb + (size_t)y * c->w * 3, (size_t)c->w * 3);
    const int T = c->n_frames;
    for (int k = 0; k < NF; k++) {
        const int x = (int)lround(c->px0[k] + c->pw * (T > 1 ? (double)t / (T - 1) : 0.5));
        if (x < 0 || x >= c->w) continue;
        for (int y = (int)c->py0[k]; y <= (int)(c->py0[k] + c->ph); y++) {
            uint8_t *p = dst + ((size_t)(y + y_off) * dst_w + x) * 3;
            p[0] = 20, p[1] = 150, p[2] = 40;
        }
    }
}

int ef_plot_fap_curves_height(const EfPlotFapCurves *c) { return c ? c->h : 0; }

int ef_plot_compose_panes(EfImage *canvas, const EfImage *const *panes, int n, const EfPlotFapCurves *curves,
                          int t)
{
    if (n < 1) return ef_error_set(EF_ERR_RANGE, "side by side: no panes");
    const int W = panes[0]->width, H = panes[0]->height, CW = n * W;
    int ok = canvas->channels == 3 && canvas->width == CW && canvas->height == H + (curves ? curves->h : 0) &&
             (!curves || curves->w <= CW);
    for (int i = 0; i < n && ok; i++) ok = panes[i]->width == W && panes[i]->height == H && panes[i]->channels == 3;
    if (!ok)
        return ef_error_set(EF_ERR_RANGE, "side by side: a %dx%d canvas does not hold %d %dx%d frames%s",
                            canvas->width, canvas->height, n, W, H, curves ? " and the curves" : "");
    uint8_t *cd = ef_image_u8(canvas);
    for (int y = 0; y < H; y++)
        for (int i = 0; i < n; i++)
            memcpy(cd + ((size_t)y * CW + (size_t)i * W) * 3, ef_image_u8(panes[i]) + (size_t)y * W * 3, (size_t)W * 3);
    if (curves) ef_plot_fap_curves_blit(curves, t, cd, CW, H);
    return 0;
}
