/* emofap plots: PNG figures drawn with cairo (line plots, matrices, points on images).
 * Used by the commands that write reports (score --confusion, eval --report, tracker docs).
 * Every function writes its PNG atomically and returns 0 or an EF_ERR_* code. */
#ifndef EF_CLI_PLOT_H
#define EF_CLI_PLOT_H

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

#ifdef __cplusplus
}
#endif
#endif
