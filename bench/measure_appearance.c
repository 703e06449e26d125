/* measure_appearance: what a real smile changes in a face's appearance, from the London
 * neutral / smiling pairs (expression ratio images, Liu, Shan & Zhang 2001), in a canonical
 * face frame (docs/rendering.md, "Appearance").
 *
 *   measure_appearance [DATA_DIR] [OUT_DIR] [MODEL.c]     (defaults ../shared/data, .)
 *
 * Faces: the London "train" set only (position i in the sorted id list with i % 5 in 2..4;
 * scripts/judge_emotions.sh evaluates on i % 5 == 0 and holds out i % 5 == 1). For each pair
 * the neutral (manual .tem -> 68 points) and the smiling photo (dlib's 68 points) are warped
 * piecewise-affinely into a canonical frame (the mean neutral shape, eye centres 80 px apart,
 * 256 x 320), and the log ratio log(smiling / neutral) of each channel is taken there; the
 * mouth and the eyes are masked out (the renderer draws those by geometry and paints the mouth
 * interior). Written: eri_unmasked.png and eri_model.png (the median log ratio of the luma
 * before and after the mask, 128 + 600 log r: darker = the smile darkens the skin there) and
 * eri_<id>.png for the first few faces, and, on stdout,
 * the mean log ratio in named regions of the canonical face (the figures the renderer's smile
 * appearance is calibrated on) with the pairs' FAP 59 (corner lift) median. With MODEL.c it
 * writes the renderer's smile model there (synth/appearance_smile.c: the median ratio image,
 * symmetric, masked, at half resolution). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "adapters/cv.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/stats.h"
#include "core/tem.h"
#include "fapgen/fapgen.h"
#include "synth/render.h"

#define CW 256
#define CH 320
#define NB 8 /* canvas border points */

static const char *g_data = "../shared/data";

/* eye centres of a shape */
static void eye_centres(const EfShape *s, double *rx, double *ry, double *lx, double *ly)
{
    *rx = *ry = *lx = *ly = 0;
    for (int i = 36; i < 42; i++) *rx += s->x[i] / 6, *ry += s->y[i] / 6;
    for (int i = 42; i < 48; i++) *lx += s->x[i] / 6, *ly += s->y[i] / 6;
}

/* similarity that puts the eye centres of s at (88, 120) and (168, 120) */
static void to_canon(const EfShape *s, double A[6])
{
    double rx, ry, lx, ly;
    eye_centres(s, &rx, &ry, &lx, &ly);
    const double dx = lx - rx, dy = ly - ry, d2 = dx * dx + dy * dy;
    const double a = 80.0 * dx / d2, b = 80.0 * dy / d2; /* scale*cos, scale*sin */
    /* x' = a x + b y + tx, y' = -b x + a y + ty */
    A[0] = a, A[1] = b, A[3] = -b, A[4] = a;
    A[2] = 88 - (a * rx + b * ry);
    A[5] = 120 - (-b * rx + a * ry);
}

static void apply(const double A[6], double x, double y, double *ox, double *oy)
{
    *ox = A[0] * x + A[1] * y + A[2];
    *oy = A[3] * x + A[4] * y + A[5];
}

static void invert(const double A[6], double B[6])
{
    const double det = A[0] * A[4] - A[1] * A[3];
    B[0] = A[4] / det, B[1] = -A[1] / det, B[3] = -A[3] / det, B[4] = A[0] / det;
    B[2] = -(B[0] * A[2] + B[1] * A[5]);
    B[5] = -(B[3] * A[2] + B[4] * A[5]);
}

/* bilinear sample of an 8-bit RGB image at (x, y), clamped to the edge */
static void bilinear(const EfImage *img, double x, double y, float *rgb)
{
    const int W = img->width, H = img->height;
    x = fmin(fmax(x, 0), W - 1.001), y = fmin(fmax(y, 0), H - 1.001);
    const int x0 = (int)x, y0 = (int)y;
    const double fx = x - x0, fy = y - y0;
    const uint8_t *p = ef_image_u8(img);
    for (int c = 0; c < 3; c++) {
        const double a = p[((size_t)y0 * W + x0) * 3 + c], b = p[((size_t)y0 * W + x0 + 1) * 3 + c];
        const double d = p[((size_t)(y0 + 1) * W + x0) * 3 + c], e = p[((size_t)(y0 + 1) * W + x0 + 1) * 3 + c];
        rgb[c] = (float)((a * (1 - fx) + b * fx) * (1 - fy) + (d * (1 - fx) + e * fx) * fy);
    }
}

/* The face (img, points s) warped into the canonical frame whose points are canon: float
 * RGB CW x CH. The canvas corners/edges map through the face's eye similarity. */
static float *warp_to_canon(const EfImage *img, const EfShape *s, const EfShape *canon, const int *tris, int nt)
{
    double src[2 * (EF_SHAPE_N + NB)], dst[2 * (EF_SHAPE_N + NB)];
    double A[6], B[6];
    to_canon(s, A);
    invert(A, B);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        src[2 * i] = s->x[i], src[2 * i + 1] = s->y[i];
        dst[2 * i] = canon->x[i], dst[2 * i + 1] = canon->y[i];
    }
    const double bx[NB] = {0, CW / 2.0, CW - 1, CW - 1, CW - 1, CW / 2.0, 0, 0};
    const double by[NB] = {0, 0, 0, CH / 2.0, CH - 1, CH - 1, CH - 1, CH / 2.0};
    for (int k = 0; k < NB; k++) {
        dst[2 * (EF_SHAPE_N + k)] = bx[k], dst[2 * (EF_SHAPE_N + k) + 1] = by[k];
        apply(B, bx[k], by[k], &src[2 * (EF_SHAPE_N + k)], &src[2 * (EF_SHAPE_N + k) + 1]);
    }
    float *mx = malloc(sizeof(float) * CW * CH), *my = malloc(sizeof(float) * CW * CH);
    float *f = malloc(sizeof(float) * CW * CH * 3);
    if (!mx || !my || !f) exit(1);
    ef_synth_warp_maps(src, dst, tris, nt, CW, CH, mx, my);
    for (int i = 0; i < CW * CH; i++) bilinear(img, mx[i], my[i], f + 3 * i);
    free(mx), free(my);
    return f;
}

/* in the polygon of points idx[0..n-1] of s (even-odd), grown by r px about its centroid */
static int in_poly(const EfShape *s, const int *idx, int n, double r, double px, double py)
{
    double cx = 0, cy = 0;
    for (int k = 0; k < n; k++) cx += s->x[idx[k]] / n, cy += s->y[idx[k]] / n;
    int inside = 0;
    for (int i = 0, j = n - 1; i < n; j = i++) {
        double xi = s->x[idx[i]], yi = s->y[idx[i]], xj = s->x[idx[j]], yj = s->y[idx[j]];
        double di = hypot(xi - cx, yi - cy), dj = hypot(xj - cx, yj - cy);
        xi = cx + (xi - cx) * (di + r) / fmax(di, 1e-9), yi = cy + (yi - cy) * (di + r) / fmax(di, 1e-9);
        xj = cx + (xj - cx) * (dj + r) / fmax(dj, 1e-9), yj = cy + (yj - cy) * (dj + r) / fmax(dj, 1e-9);
        if ((yi > py) != (yj > py) && px < (xj - xi) * (py - yi) / (yj - yi) + xi) inside = !inside;
    }
    return inside;
}

static int cmpf(const void *a, const void *b)
{
    const float x = *(const float *)a, y = *(const float *)b;
    return (x > y) - (x < y);
}

static void write_luma(const char *path, const float *v, double gain)
{
    EfImage *im = ef_image_new(CW, CH, 1, EF_PIX_U8);
    if (!im) exit(1);
    for (int i = 0; i < CW * CH; i++) ef_image_u8(im)[i] = (uint8_t)fmin(255, fmax(0, lround(128 + gain * v[i])));
    if (ef_image_write(path, im)) fprintf(stderr, "%s\n", ef_error_message());
    ef_image_free(im);
}

int main(int argc, char **argv)
{
    if (argc > 1) g_data = argv[1];
    const char *out = argc > 2 ? argv[2] : ".";
    const char *model = argc > 3 ? argv[3] : NULL;
    char dir[1024], path[1100];
    snprintf(dir, sizeof dir, "%s/faces/frl-london/neutral", g_data);
    char **names = NULL;
    int nn = 0;
    if (ef_list_dir(dir, ".tem", &names, &nn) != 0) {
        fprintf(stderr, "measure_appearance: %s\n", ef_error_message());
        return 2;
    }
    int ids[200], nid = 0;
    for (int i = 0; i < nn && nid < 200; i++) {
        int id;
        char tail[16];
        if (sscanf(names[i], "%d_03.%15s", &id, tail) == 2 && !strcmp(tail, "tem")) ids[nid++] = id;
    }
    ef_free_names(names, nn);
    /* the train set: position % 5 in 2..4 */
    EfShape neu[200], smi[200];
    int use[200], nu = 0;
    for (int i = 0; i < nid; i++) {
        if (i % 5 < 2) continue;
        snprintf(path, sizeof path, "%s/%03d_03.tem", dir, ids[i]);
        EfShape n, s;
        if (ef_tem_read_ibug68(path, &n)) continue;
        snprintf(path, sizeof path, "%s/faces/frl-london/smiling-dlib68/%03d_08.pts", g_data, ids[i]);
        if (ef_pts_read(path, &s)) continue;
        neu[nu] = n, smi[nu] = s, use[nu++] = ids[i];
    }
    ef_error_clear();
    fprintf(stderr, "measure_appearance: %d training pairs\n", nu);
    /* canonical shape: mean of the similarity-aligned neutral shapes */
    EfShape canon;
    memset(&canon, 0, sizeof canon);
    for (int f = 0; f < nu; f++) {
        double A[6];
        to_canon(&neu[f], A);
        for (int i = 0; i < EF_SHAPE_N; i++) {
            double x, y;
            apply(A, neu[f].x[i], neu[f].y[i], &x, &y);
            canon.x[i] += x / nu, canon.y[i] += y / nu;
        }
    }
    double cxy[2 * (EF_SHAPE_N + NB)];
    for (int i = 0; i < EF_SHAPE_N; i++) cxy[2 * i] = canon.x[i], cxy[2 * i + 1] = canon.y[i];
    const double bx[NB] = {0, CW / 2.0, CW - 1, CW - 1, CW - 1, CW / 2.0, 0, 0};
    const double by[NB] = {0, 0, 0, CH / 2.0, CH - 1, CH - 1, CH - 1, CH / 2.0};
    for (int k = 0; k < NB; k++) cxy[2 * (EF_SHAPE_N + k)] = bx[k], cxy[2 * (EF_SHAPE_N + k) + 1] = by[k];
    int tris[3 * 4 * (EF_SHAPE_N + NB)], nt = 0;
    if (ef_cv_delaunay(cxy, EF_SHAPE_N + NB, CW, CH, tris, 4 * (EF_SHAPE_N + NB), &nt) != 0) return 1;
    /* drop the triangles inside the mouth opening (inner lips): their ratio is teeth vs lips */
    /* per face and channel the log ratio in the canonical frame, less its median over the
     * forehead (a smile does not change the forehead: what is left there is the two photos'
     * exposure) */
    float *all = malloc(sizeof(float) * CW * CH * 3 * (size_t)nu);
    double fap59[200];
    if (!all) return 1;
    for (int f = 0; f < nu; f++) {
        snprintf(path, sizeof path, "%s/%03d_03.jpg", dir, use[f]);
        EfImage *a = ef_image_read(path, 3);
        snprintf(path, sizeof path, "%s/faces/frl-london/smiling/%03d_08.jpg", g_data, use[f]);
        EfImage *b = ef_image_read(path, 3);
        if (!a || !b) {
            fprintf(stderr, "measure_appearance: %s\n", ef_error_message());
            return 2;
        }
        float *fa = warp_to_canon(a, &neu[f], &canon, tris, nt), *fb = warp_to_canon(b, &smi[f], &canon, tris, nt);
        for (int c = 0; c < 3; c++) {
            float ref[64 * 40];
            int nr = 0;
            for (int y = 50; y < 90; y++)
                for (int x = 96; x < 160; x++) {
                    const int i = y * CW + x;
                    ref[nr++] = (float)log((fb[3 * i + c] + 4.0) / (fa[3 * i + c] + 4.0));
                }
            qsort(ref, nr, sizeof(float), cmpf);
            const double off = ref[nr / 2];
            for (int i = 0; i < CW * CH; i++)
                all[((size_t)i * 3 + c) * nu + f] = (float)(log((fb[3 * i + c] + 4.0) / (fa[3 * i + c] + 4.0)) - off);
        }
        if (f < 6) {
            float *v = malloc(sizeof(float) * CW * CH);
            for (int i = 0; i < CW * CH; i++)
                v[i] = (all[((size_t)i * 3) * nu + f] + all[((size_t)i * 3 + 1) * nu + f] + all[((size_t)i * 3 + 2) * nu + f]) / 3;
            snprintf(path, sizeof path, "%s/eri_%03d.png", out, use[f]);
            write_luma(path, v, 400);
            free(v);
        }
        EfFapu fu;
        double vals[EF_FAP_COUNT], f12[12];
        unsigned char vmask[EF_FAP_COUNT];
        ef_fapgen_fapu(&neu[f], &fu);
        EfShape al;
        ef_fapgen_align(&smi[f], &neu[f], EF_FAPGEN_ALIGN_SIMILARITY, &al);
        ef_fapgen_measure(&neu[f], &fu, &al, vals, vmask);
        ef_fapgen_select12(vals, f12);
        fap59[f] = f12[10];
        free(fa), free(fb);
        ef_image_free(a), ef_image_free(b);
    }
    /* the per-pixel median over the faces, each channel; then symmetric (the mean with its
     * mirror image about the canonical midline x = 128: the renderer splits it by side) */
    float *med = malloc(sizeof(float) * CW * CH * 3), *sym = malloc(sizeof(float) * CW * CH * 3);
    if (!med || !sym) return 1;
    /* each face's ratio scaled to the median smile (FAP 59 ref / its own), over the pairs that
     * smile at least half as much as the median: a weak smile's ratio is mostly noise */
    double f59s[200];
    memcpy(f59s, fap59, sizeof(double) * nu);
    const double ref59 = ef_stats_median(f59s, nu);
    const char *mode = getenv("ERI_MODE") ? getenv("ERI_MODE") : "scaled";
    float *col = malloc(sizeof(float) * nu);
    for (size_t i = 0; i < (size_t)CW * CH * 3; i++) {
        int k = 0;
        for (int f = 0; f < nu; f++) {
            if (!strcmp(mode, "median")) col[k++] = all[i * nu + f];
            else if (fap59[f] > 0.5 * ref59) col[k++] = (float)(all[i * nu + f] * ref59 / fap59[f]);
        }
        qsort(col, k, sizeof(float), cmpf);
        med[i] = k % 2 ? col[k / 2] : 0.5f * (col[k / 2 - 1] + col[k / 2]);
    }
    free(col);
    for (int y = 0; y < CH; y++)
        for (int x = 0; x < CW; x++) {
            const int xm = 2 * 128 - x;
            for (int c = 0; c < 3; c++)
                sym[(y * CW + x) * 3 + c] =
                    xm >= 0 && xm < CW ? 0.5f * (med[(y * CW + x) * 3 + c] + med[(y * CW + xm) * 3 + c]) : med[(y * CW + x) * 3 + c];
        }
    /* where the ratio is the smile's and not the two annotation styles' misalignment (manual
     * neutral points vs dlib's smiling ones shift the brows, the nostrils, the lids and the
     * jaw line): the cheeks, the nasolabial folds, under the eyes and their outer corners,
     * around the mouth; not the lips, the eyes, the brows, the nose or the face's outline.
     * A 0/1 mask, feathered by a 9 px box blur twice. */
    float *mask = calloc((size_t)CW * CH, sizeof(float)), *tmp = calloc((size_t)CW * CH, sizeof(float));
    if (!mask || !tmp) return 1;
    static const int mouth[12] = {48, 49, 50, 51, 52, 53, 54, 55, 56, 57, 58, 59};
    static const int reye[6] = {36, 37, 38, 39, 40, 41}, leye[6] = {42, 43, 44, 45, 46, 47};
    static const int jaw[17] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16};
    static const int nose[7] = {27, 31, 32, 33, 34, 35, 27};
    static const int nosew[6] = {31, 32, 33, 34, 35, 30};
    const double brow_y = 0.5 * (canon.y[19] + canon.y[24]);
    for (int y = 0; y < CH; y++)
        for (int x = 0; x < CW; x++) {
            int in = in_poly(&canon, jaw, 17, -10, x, y) && y > brow_y + 14;
            in = in && !in_poly(&canon, mouth, 12, 2, x, y) && !in_poly(&canon, reye, 6, 4, x, y) && !in_poly(&canon, leye, 6, 4, x, y);
            in = in && !in_poly(&canon, nose, 7, 5, x, y) && !in_poly(&canon, nosew, 6, 7, x, y);
            for (int p = 31; p <= 35 && in; p++) in = hypot(x - canon.x[p], y - canon.y[p]) > 9;
            in = in && y < canon.y[8] - 10;
            mask[y * CW + x] = (float)in;
        }
    for (int pass = 0; pass < 2; pass++) {
        for (int y = 0; y < CH; y++)
            for (int x = 0; x < CW; x++) {
                double s = 0;
                int n = 0;
                for (int d = -4; d <= 4; d++)
                    if (x + d >= 0 && x + d < CW) s += mask[y * CW + x + d], n++;
                tmp[y * CW + x] = (float)(s / n);
            }
        for (int y = 0; y < CH; y++)
            for (int x = 0; x < CW; x++) {
                double s = 0;
                int n = 0;
                for (int d = -4; d <= 4; d++)
                    if (y + d >= 0 && y + d < CH) s += tmp[(y + d) * CW + x], n++;
                mask[y * CW + x] = (float)(s / n);
            }
    }
    /* smoothed (3x3 binomial twice: sigma ~1 px at 80 px between the eyes) and masked */
    for (int pass = 0; pass < 2; pass++) {
        memcpy(med, sym, sizeof(float) * CW * CH * 3);
        for (int y = 1; y < CH - 1; y++)
            for (int x = 1; x < CW - 1; x++)
                for (int c = 0; c < 3; c++) {
                    double v = 0;
                    static const double k[3] = {0.25, 0.5, 0.25};
                    for (int dy = -1; dy <= 1; dy++)
                        for (int dx = -1; dx <= 1; dx++) v += k[dy + 1] * k[dx + 1] * med[((y + dy) * CW + x + dx) * 3 + c];
                    sym[(y * CW + x) * 3 + c] = (float)v;
                }
    }
    float *lm = malloc(sizeof(float) * CW * CH);
    for (int i = 0; i < CW * CH; i++) lm[i] = (sym[3 * i] + sym[3 * i + 1] + sym[3 * i + 2]) / 3;
    snprintf(path, sizeof path, "%s/eri_unmasked.png", out);
    write_luma(path, lm, 600);
    for (int i = 0; i < CW * CH; i++) {
        for (int c = 0; c < 3; c++) sym[3 * i + c] *= mask[i];
        lm[i] = (sym[3 * i] + sym[3 * i + 1] + sym[3 * i + 2]) / 3;
    }
    snprintf(path, sizeof path, "%s/eri_model.png", out);
    write_luma(path, lm, 600);
    const double f59 = ef_stats_median(fap59, nu);
    printf("measure_appearance: %d training pairs, canonical frame %dx%d (eye centres 80 px apart), FAP 59 median %.1f\n",
           nu, CW, CH, f59);
    /* the figures in docs/rendering.md: mean log ratio of the luma in named regions (canonical
     * pixels, both sides) */
    {
        static const struct { const char *name; int a, b; double fa, ox, oy, r; } reg[] = {
            {"nasolabial fold (nose wing -> lip corner, 2/3 down, 6 px out)", 31, 48, 0.66, -6, 0, 4},
            {"cheek apex (below the outer eye, nose-wing height)", 41, 2, 0.45, 0, -4, 6},
            {"under the lower lid (8 px below)", 40, 41, 0.5, 0, 8, 3},
            {"outer eye corner (crow's feet, 8 px out)", 36, 36, 0, -8, 0, 3},
            {"below the lip corner (6 px down)", 48, 48, 0, 0, 8, 3},
            {"mid cheek (lip corner -> jaw, half way)", 48, 3, 0.5, 0, 0, 6},
        };
        for (size_t k = 0; k < sizeof reg / sizeof reg[0]; k++) {
            double sum[3] = {0}, n = 0;
            for (int side = 0; side < 2; side++) {
                const int a = side ? ef_shape_mirror(reg[k].a) : reg[k].a, b = side ? ef_shape_mirror(reg[k].b) : reg[k].b;
                const double cx = canon.x[a] + reg[k].fa * (canon.x[b] - canon.x[a]) + (side ? -reg[k].ox : reg[k].ox);
                const double cy = canon.y[a] + reg[k].fa * (canon.y[b] - canon.y[a]) + reg[k].oy;
                for (int y = (int)(cy - reg[k].r); y <= (int)(cy + reg[k].r); y++)
                    for (int x = (int)(cx - reg[k].r); x <= (int)(cx + reg[k].r); x++) {
                        if (hypot(x - cx, y - cy) > reg[k].r || x < 0 || y < 0 || x >= CW || y >= CH) continue;
                        for (int c = 0; c < 3; c++) sum[c] += sym[(y * CW + x) * 3 + c];
                        n++;
                    }
            }
            printf("  %-64s  R %+.3f  G %+.3f  B %+.3f  (luma x %.3f)\n", reg[k].name, sum[0] / n, sum[1] / n, sum[2] / n,
                   exp((sum[0] + sum[1] + sum[2]) / (3 * n)));
        }
    }
    /* --model: the renderer's smile appearance, at half resolution, as C source */
    if (model) {
        enum { MW = CW / 2, MH = CH / 2 };
        const double scale = 400;
        FILE *fo = fopen(model, "w");
        if (!fo) {
            fprintf(stderr, "measure_appearance: cannot write %s\n", model);
            return 2;
        }
        fprintf(fo, "/* GENERATED by bench/measure_appearance --model (do not edit): the smile's expression ratio\n"
                    " * image for the renderer (synth/appearance.c, docs/rendering.md). Learned from %d neutral /\n"
                    " * smiling pairs of the Face Research Lab London Set (DeBruine, L. & Jones, B. (2017), CC BY 4.0,\n"
                    " * doi:10.6084/m9.figshare.5047666.v5; see sample_data/models/ATTRIBUTION.md): the per-pixel\n"
                    " * median of log(smiling / neutral) in a canonical face frame, symmetric, masked to the skin a\n"
                    " * smile changes, %dx%d, x %.0f. */\n", nu, MW, MH, scale);
        fprintf(fo, "#include \"synth/appearance_smile.h\"\n\n");
        fprintf(fo, "static const double k_pts[2 * 68] = {\n");
        for (int i = 0; i < EF_SHAPE_N; i++) fprintf(fo, "    %.3f, %.3f,\n", canon.x[i] / 2, canon.y[i] / 2);
        fprintf(fo, "};\n\nstatic const int k_tris[] = {\n");
        for (int t = 0; t < nt; t++) fprintf(fo, "    %d, %d, %d,\n", tris[3 * t], tris[3 * t + 1], tris[3 * t + 2]);
        fprintf(fo, "};\n\nstatic const signed char k_logr[%d * %d * 3] = {\n", MW, MH);
        for (int y = 0; y < MH; y++) {
            fprintf(fo, "   ");
            for (int x = 0; x < MW; x++)
                for (int c = 0; c < 3; c++) {
                    double v = 0;
                    for (int dy = 0; dy < 2; dy++)
                        for (int dx = 0; dx < 2; dx++) v += sym[((2 * y + dy) * CW + 2 * x + dx) * 3 + c] / 4;
                    const long q = lround(fmax(-127, fmin(127, v * scale)));
                    fprintf(fo, " %ld,", q);
                }
            fprintf(fo, "\n");
        }
        fprintf(fo, "};\n\nstatic const EfSmileEri k_model = {%d, %d, k_pts, k_tris, %d, k_logr, %.1f, %.1f, %d};\n\n", MW, MH, nt,
                scale, f59, nu);
        fprintf(fo, "const EfSmileEri *ef_appearance_smile(void) { return &k_model; }\n");
        if (fclose(fo) != 0) return 2;
        printf("measure_appearance: wrote %s\n", model);
    }
    free(all), free(med), free(sym), free(mask), free(tmp), free(lm);
    return 0;
}
