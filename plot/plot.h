/* emofap plot module: figures drawn with cairo — line plots, matrices (confusion), points on
 * images, FAP curves (estimated vs extracted, like the paper's Fig. 3) and the side-by-side
 * composition of `emofap render`. Used by eval (report), score (confusion), render, the docs
 * and the GUI's review mode. Depends on core only.
 * Every *_png function writes its PNG atomically and returns 0 or an EF_ERR_* code. */
#ifndef EF_PLOT_PLOT_H
#define EF_PLOT_PLOT_H

#include <stdint.h>

#include "core/fap.h"
#include "core/image.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const double *x;     /* n values, or NULL for 0..n-1 */
    const double *y;     /* n values */
    int n;
    double r, g, b;      /* colour, 0..1 */
    const char *label;   /* legend text, or NULL */
    int dashed;          /* 1 for a dashed line */
} EfPlotSeries;

typedef struct {
    const char *title;   /* may be NULL */
    const char *xlabel;  /* may be NULL */
    const char *ylabel;  /* may be NULL */
    double ymin, ymax;   /* both 0: automatic */
    const EfPlotSeries *series;
    int nseries;
} EfPlotPanel;

/* Stacked line-plot panels, one below the other, in one PNG of width x (npanels*panel_h). */
int ef_plot_lines_png(const char *path, int width, int panel_h, const EfPlotPanel *panels, int npanels);

/* A square matrix as a heat map with its values printed in the cells (fmt e.g. "%.2f"),
 * rows and columns labelled. values: n*n row-major; colour scale vmin..vmax. */
int ef_plot_matrix_png(const char *path, const char *title, int n, const char *const *row_labels,
                       const char *const *col_labels, const double *values, double vmin, double vmax,
                       const char *fmt, const char *row_axis, const char *col_axis);

/* The image with points drawn on it (radius in pixels, colour r,g,b), optionally numbered
 * (number_points = 1 labels each point with its index). Several point sets may be drawn:
 * call with sets = array of nsets point arrays (xy interleaved, n[i] points each). */
typedef struct {
    const double *xy;
    int n;
    double r, g, b;
    double radius;
    int number_points;
} EfPlotPointSet;
int ef_plot_points_png(const char *path, const EfImage *img, const EfPlotPointSet *sets, int nsets,
                       const char *caption);

/* Writes an RGB/gray EfImage side by side with others (same height), for comparisons:
 * imgs[0] | imgs[1] | ... with optional captions. */
int ef_plot_side_by_side_png(const char *path, const EfImage *const *imgs, int nimgs, const char *const *captions);

/* A grid of thumbnails in labelled rows (e.g. judged renders by intended emotion): each cell
 * an 8-bit image (drawn at its size in a slot as large as the largest) in row `row`, with a
 * caption under it in black (mark 0), green (1) or red (2). A row shows its first max_cols
 * cells in the order given; its label says how many it has. The figure is wide enough for
 * its title. */
typedef struct {
    const EfImage *img;
    const char *caption;
    int row;
    int mark;
} EfPlotCell;
int ef_plot_grid_png(const char *path, const char *title, int nrows, const char *const *row_labels, const EfPlotCell *cells,
                     int n, int max_cols);

/* ---- FAP curves ---- */

/* The 12 FAPs of one sequence, estimated (red, solid) against extracted (blue, dashed), one
 * panel per FAP stacked in a PNG of width x 12*panel_h, titled "<title>: FAP <id>".
 * est[t*est_stride + k] and ext[t*ext_stride + k] for t < T, k < 12 (core/obs.h order). */
int ef_plot_fap_compare_png(const char *path, const char *title, const double *est, int est_stride,
                            const double *ext, int ext_stride, int T, int width, int panel_h);

/* The 12 FAP curves of a .fap sequence drawn once into memory (cols x rows panels, est red,
 * orig blue, a legend) so that a frame cursor can be blitted cheaply per video frame. */
typedef struct EfPlotFapCurves EfPlotFapCurves;
/* w x h pixels in cols x rows panels (cols*rows >= 12); orig may be NULL. NULL on error
 * (EF_ERR_RANGE for bad sizes, EF_ERR_NOMEM). Caller frees with ef_plot_fap_curves_free. */
EfPlotFapCurves *ef_plot_fap_curves_new(int w, int h, int cols, int rows, const EfFapSeq *est, const EfFapSeq *orig);
void ef_plot_fap_curves_free(EfPlotFapCurves *c);
/* Copies the curves into dst (RGB u8, row stride dst_w pixels >= the curves' width) at row
 * y_off, with a green cursor at frame t of every panel. */
void ef_plot_fap_curves_blit(const EfPlotFapCurves *c, int t, uint8_t *dst, int dst_w, int y_off);

/* The side-by-side frame of a rendered sequence (synth/export.h): canvas (RGB u8, n*W x (H +
 * curves height)) = panes[0] | ... | panes[n-1] (each W x H RGB u8) above the curves with the
 * cursor at frame t (curves may be NULL: canvas is then n*W x H; else at most n*W wide).
 * EF_ERR_RANGE if the sizes do not fit. */
int ef_plot_compose_panes(EfImage *canvas, const EfImage *const *panes, int n, const EfPlotFapCurves *curves,
                          int t);
/* The height of the curves' picture (for the canvas size). */
int ef_plot_fap_curves_height(const EfPlotFapCurves *c);

#ifdef __cplusplus
}
#endif
#endif
