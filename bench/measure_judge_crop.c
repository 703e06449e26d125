/* measure_judge_crop: the judge's crop rule from the 68 points (eval/judge.h) against the face
 * box face-api's own detector gives (the box the shared reference crops were cut from), on real
 * faces with landmarks. Input: a table (bench/judge_crop_boxes.sh writes it) of
 *     group  image  points(.pts or .tem)  x  y  w  h        (the detector's box, pixels)
 * Prints, per group: the detector box's margins beyond the landmarks (the medians the rule's
 * constants come from: left / right in jaw widths, top / bottom in brow-to-chin heights), then
 * the rule's square box against the detector's square box (centre offsets and side ratio as a
 * fraction of the side, IoU), and the judge's verdicts on the two crops (the largest
 * probability difference per face, the share with the same top class).
 *   usage: measure_judge_crop TABLE.tsv [--rule K DX DY] [--list] [--png DIR]
 *   (--rule: other constants to try; --list: the faces whose top class differs; --png: write both crops of every face side by side) */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/benchutil.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/stats.h"
#include "core/tem.h"
#include "eval/judge.h"
#include "eval/judge_internal.h"

#define MAXG 16
#define MAXN 4096

typedef struct {
    char name[64];
    int n;
    double *ks, *kx, *ky;           /* the detector's square box in the rule's terms */
    double *dx, *dy, *ds, *iou, *dp; /* rule vs detector */
    int same_top, n_judged;
} Group;

static double pct(double *v, int n, double q)
{
    if (n == 0) return NAN;
    qsort(v, (size_t)n, sizeof *v, ef_stats_cmp_double);
    int k = (int)floor(q * (n - 1) + 0.5);
    return v[k];
}

static double iou(const EfJudgeBox *a, const EfJudgeBox *b)
{
    const double ax0 = a->cx - a->side / 2, ax1 = a->cx + a->side / 2, ay0 = a->cy - a->side / 2, ay1 = a->cy + a->side / 2;
    const double bx0 = b->cx - b->side / 2, bx1 = b->cx + b->side / 2, by0 = b->cy - b->side / 2, by1 = b->cy + b->side / 2;
    const double iw = fmin(ax1, bx1) - fmax(ax0, bx0), ih = fmin(ay1, by1) - fmax(ay0, by0);
    if (iw <= 0 || ih <= 0) return 0;
    const double in = iw * ih;
    return in / (a->side * a->side + b->side * b->side - in);
}

static Group *group_of(Group *g, int *ng, const char *name)
{
    for (int i = 0; i < *ng; i++)
        if (strcmp(g[i].name, name) == 0) return &g[i];
    if (*ng == MAXG) return NULL;
    Group *n = &g[(*ng)++];
    memset(n, 0, sizeof *n);
    snprintf(n->name, sizeof n->name, "%s", name);
    double **arr[] = {&n->ks, &n->kx, &n->ky, &n->dx, &n->dy, &n->ds, &n->iou, &n->dp};
    for (size_t k = 0; k < sizeof arr / sizeof arr[0]; k++)
        if (!(*arr[k] = calloc(MAXN, sizeof(double)))) abort();
    return n;
}

static int read_points(const char *path, EfShape *s)
{
    return ef_face68_read(path, s);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: measure_judge_crop TABLE.tsv [--rule K DX DY] [--list] [--png DIR]\n");
        return 2;
    }
    EfJudgeBoxRule rule = ef_judge_box_rule_default;
    const char *png = NULL;
    int list = 0;
    for (int a = 2; a < argc; a++) {
        if (strcmp(argv[a], "--rule") == 0 && a + 3 < argc) {
            rule = (EfJudgeBoxRule){atof(argv[a + 1]), atof(argv[a + 2]), atof(argv[a + 3])};
            a += 3;
        } else if (strcmp(argv[a], "--list") == 0) {
            list = 1;
        } else if (strcmp(argv[a], "--png") == 0 && a + 1 < argc) {
            png = argv[++a];
        } else {
            fprintf(stderr, "measure_judge_crop: unknown argument %s\n", argv[a]);
            return 2;
        }
    }
    FILE *fp = fopen(argv[1], "r");
    if (!fp) {
        perror(argv[1]);
        return 2;
    }
    EfJudge *j = ef_judge_load(NULL);
    if (!j) {
        fprintf(stderr, "measure_judge_crop: %s\n", ef_error_message());
        return 1;
    }
    Group groups[MAXG];
    int ng = 0, lineno = 0, n_bad = 0;
    char line[8192];
    uint8_t *ca = malloc(EF_JUDGE_CROP_BYTES), *cb = malloc(EF_JUDGE_CROP_BYTES);
    EfImage *pair = ef_image_new(2 * EF_JUDGE_SIZE, EF_JUDGE_SIZE, 3, EF_PIX_U8);
    if (!ca || !cb || !pair) return 1;
    while (fgets(line, sizeof line, fp)) {
        lineno++;
        char grp[64], img[4096], pts[4096], xs[32], ys[32], ws[32], hs[32];
        if (line[0] == '#' || sscanf(line, "%63s %4095s %4095s %31s %31s %31s %31s", grp, img, pts, xs, ys, ws, hs) != 7) continue;
        if (xs[0] == '-') continue; /* the detector found no face */
        const double bx = atof(xs), by = atof(ys), bw = atof(ws), bh = atof(hs);
        EfShape s;
        if (read_points(pts, &s) < 0) {
            if (n_bad++ < 3) fprintf(stderr, "%s:%d: %s\n", argv[1], lineno, ef_error_message());
            continue;
        }
        Group *g = group_of(groups, &ng, grp);
        if (!g || g->n == MAXN) continue;
        /* the detector's box made square (corner coordinates -> pixel centres: -0.5), in the
         * rule's terms: side / (W + Hf), centre offsets from the jaw's middle x and the
         * brow-to-chin middle y as fractions of the side */
        double xl = s.x[0], xr = s.x[0], yb = s.y[17], yc = s.y[8];
        for (int i = 0; i < 17; i++) xl = fmin(xl, s.x[i]), xr = fmax(xr, s.x[i]), yc = fmax(yc, s.y[i]);
        for (int i = 17; i < 27; i++) yb = fmin(yb, s.y[i]);
        EfJudgeBox det = {bx + bw / 2 - 0.5, by + bh / 2 - 0.5, fmax(bw, bh)}, ours;
        const int k = g->n++;
        g->ks[k] = det.side / (xr - xl + yc - yb);
        g->kx[k] = (det.cx - 0.5 * (xl + xr)) / det.side;
        g->ky[k] = (det.cy - 0.5 * (yb + yc)) / det.side;
        if (ef_judge_box_from_shape_rule(&s, &rule, &ours) < 0) continue;
        g->dx[k] = (ours.cx - det.cx) / det.side;
        g->dy[k] = (ours.cy - det.cy) / det.side;
        g->ds[k] = ours.side / det.side;
        g->iou[k] = iou(&ours, &det);
        EfImage *im = ef_image_read(img, 3);
        if (!im) {
            if (n_bad++ < 3) fprintf(stderr, "%s:%d: %s\n", argv[1], lineno, ef_error_message());
            continue;
        }
        float pa[EF_JUDGE_NCLASS], pb[EF_JUDGE_NCLASS];
        if (ef_judge_crop(im, &ours, ca) == 0 && ef_judge_crop(im, &det, cb) == 0) {
            ef_judge_run(j, ca, NULL, pa);
            ef_judge_run(j, cb, NULL, pb);
            double d = 0;
            for (int c = 0; c < EF_JUDGE_NCLASS; c++) d = fmax(d, fabs(pa[c] - pb[c]));
            g->dp[g->n_judged++] = d;
            const int ta = ef_judge_top(pa), tb = ef_judge_top(pb);
            g->same_top += ta == tb;
            if (list && ta != tb)
                printf("differs: %s %s: ours %s %.2f (%s %.2f), detector's %s %.2f\n", grp, img, ef_judge_class_name(ta), pa[ta],
                       ef_judge_class_name(tb), pa[tb], ef_judge_class_name(tb), pb[tb]);
            if (png) {
                for (int y = 0; y < EF_JUDGE_SIZE; y++) {
                    memcpy(ef_image_u8(pair) + (size_t)y * 2 * EF_JUDGE_SIZE * 3, ca + (size_t)y * EF_JUDGE_SIZE * 3, EF_JUDGE_SIZE * 3);
                    memcpy(ef_image_u8(pair) + ((size_t)y * 2 + 1) * EF_JUDGE_SIZE * 3, cb + (size_t)y * EF_JUDGE_SIZE * 3, EF_JUDGE_SIZE * 3);
                }
                char out[8192];
                snprintf(out, sizeof out, "%s/%s_%04d.png", png, grp, k);
                ef_image_write(out, pair);
            }
        }
        ef_image_free(im);
    }
    fclose(fp);
    if (n_bad) fprintf(stderr, "measure_judge_crop: %d faces skipped (unreadable image or points)\n", n_bad);
    printf("rule: side = %.3f (W + Hf), centre = jaw middle x %+.3f side, brow-to-chin middle y %+.3f side\n", rule.k_side, rule.dx, rule.dy);
    printf("%-19s %5s | %-20s | %-44s | %-17s\n", "group", "faces", "detector (median)", "rule vs detector (median/p90 of |.|; IoU median)",
           "judge: ours vs det");
    printf("%-19s %5s | %6s %6s %6s | %11s %11s %11s %6s | %8s %6s\n", "", "", "k_side", "dx", "dy", "dx/side", "dy/side",
           "side ratio", "IoU", "max|dp|", "top=");
    for (int i = 0; i < ng; i++) {
        Group *g = &groups[i];
        const int n = g->n;
        double adx[MAXN], ady[MAXN], ads[MAXN];
        for (int k = 0; k < n; k++) adx[k] = fabs(g->dx[k]), ady[k] = fabs(g->dy[k]), ads[k] = fabs(log(g->ds[k]));
        printf("%-19s %5d | %6.3f %+6.3f %+6.3f | %+.3f/%.3f %+.3f/%.3f %.3f/%.3f %6.3f | %.3f/%.2f %5.1f%%\n", g->name, n,
               ef_stats_median(g->ks, n), ef_stats_median(g->kx, n), ef_stats_median(g->ky, n), ef_stats_median(g->dx, n),
               pct(adx, n, 0.9), ef_stats_median(g->dy, n), pct(ady, n, 0.9), ef_stats_median(g->ds, n),
               exp(pct(ads, n, 0.9)), ef_stats_median(g->iou, n), ef_stats_median(g->dp, g->n_judged),
               pct(g->dp, g->n_judged, 0.9), g->n_judged ? 100.0 * g->same_top / g->n_judged : NAN);
    }
    free(ca);
    free(cb);
    ef_image_free(pair);
    ef_judge_free(j);
    return 0;
}
