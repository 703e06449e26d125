/* bench_tracker: accuracy (NME) and speed of the ASM/BTSM tracker beside dlib, in one run.
 *
 *   bench_tracker [--model M] [--data DIR] [--fit-mode btsm|clamp] [--quick]
 *
 * 1. Held-out London faces (ids divisible by 5, manual .tem points converted to 68):
 *    NME (outer-eye-corner) of detect+fit, and of dlib's detector+predictor; the same people
 *    smiling against dlib's points for them (BENCH_ONLY=london_smiling runs this block alone).
 * 2. Videos: tracking every frame (each from the previous), NME against dlib's reference
 *    points (video/<name>.dlib68); frames are placed on a 640x490 canvas so that the timing is
 *    at the budget's frame size.
 * Times are per call on one core (CLOCK_PROCESS_CPUTIME_ID is not used: wall clock, single
 * thread; run on an idle machine). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench/benchutil.h"
#include "adapters/cv.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/tem.h"
#include "plot/plot.h"
#include "tracker/tracker.h"
#include "tracker/asm_internal.h" /* ef_asm_calib_features (BENCH_FEATS) */
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

/* Thread CPU time (the machine is shared: wall time under load is meaningless; BENCH_WALL=1 for
 * wall time). Every time in this bench, ours and dlib's, is on this clock. */
static double now_ms(void) { return ef_bench_ms(getenv("BENCH_WALL") ? CLOCK_MONOTONIC : CLOCK_THREAD_CPUTIME_ID); }

/* The gray image dir/name and its 68 points from the .tem beside it, or NULL (skip it). */
static EfImage *read_annotated(const char *dir, const char *name, EfShape *truth)
{
    char img[4200], tem[4200];
    snprintf(img, sizeof img, "%s/%s", dir, name);
    snprintf(tem, sizeof tem, "%s", img);
    strcpy(strrchr(tem, '.'), ".tem");
    if (ef_tem_read_ibug68(tem, truth) < 0) return NULL;
    return ef_image_read(img, 1);
}

static double med(double *v, int n)
{
    if (n == 0) return NAN;
    qsort(v, (size_t)n, sizeof *v, ef_bench_cmp_double);
    return v[n / 2];
}

static double mean(const double *v, int n)
{
    double s = 0;
    for (int i = 0; i < n; i++) s += v[i];
    return n ? s / n : NAN;
}

typedef struct {
    double *v;
    int n, cap;
} Vec;

/* Average ranks (ties share the mean rank) of v[0..n) into r. */
static void ranks(const double *v, int n, double *r)
{
    int *idx = malloc(sizeof(int) * (size_t)n);
    if (!idx) abort();
    for (int i = 0; i < n; i++) idx[i] = i;
    for (int i = 1; i < n; i++) { /* insertion sort by value (n <= a few thousand) */
        int k = idx[i], j = i - 1;
        while (j >= 0 && v[idx[j]] > v[k]) {
            idx[j + 1] = idx[j];
            j--;
        }
        idx[j + 1] = k;
    }
    for (int i = 0; i < n;) {
        int j = i;
        while (j + 1 < n && v[idx[j + 1]] == v[idx[i]]) j++;
        for (int k = i; k <= j; k++) r[idx[k]] = 0.5 * (i + j) + 1;
        i = j + 1;
    }
    free(idx);
}

static double pearson(const double *a, const double *b, int n)
{
    double ma = 0, mb = 0, sab = 0, saa = 0, sbb = 0;
    for (int i = 0; i < n; i++) ma += a[i] / n, mb += b[i] / n;
    for (int i = 0; i < n; i++) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return saa > 0 && sbb > 0 ? sab / sqrt(saa * sbb) : NAN;
}

/* Spearman correlation: Pearson of the ranks. */
static double spearman(const double *a, const double *b, int n)
{
    if (n < 3) return NAN;
    double *ra = malloc(sizeof(double) * (size_t)n), *rb = malloc(sizeof(double) * (size_t)n);
    if (!ra || !rb) abort();
    ranks(a, n, ra);
    ranks(b, n, rb);
    double r = pearson(ra, rb, n);
    free(ra);
    free(rb);
    return r;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* How well the quality q finds the frames with the worst real error (-NME in negnme): the AUC of
 * "quality below" between the worst frac of the frames and the rest, and how many of the
 * lowest-quality frac/2 of the frames are among those worst (the correction queue's question:
 * does sorting by quality put the bad frames first). */
static void worst_found(const double *q, const double *negnme, int n, double frac, double *auc, int *hit, int *k)
{
    *auc = NAN, *hit = *k = 0;
    if (n < 20) return;
    double *s = malloc(sizeof(double) * (size_t)n);
    if (!s) abort();
    memcpy(s, negnme, sizeof(double) * (size_t)n);
    qsort(s, (size_t)n, sizeof(double), cmp_double);
    double thr = s[(int)(frac * n)]; /* -NME at or below this: the worst */
    double pairs = 0, wins = 0;
    for (int i = 0; i < n; i++)
        for (int j = 0; negnme[i] <= thr && j < n; j++) {
            if (negnme[j] <= thr) continue; /* (so j != i) */
            pairs++;
            wins += q[i] < q[j] ? 1 : q[i] == q[j] ? 0.5 : 0;
        }
    *auc = pairs > 0 ? wins / pairs : NAN;
    memcpy(s, q, sizeof(double) * (size_t)n);
    qsort(s, (size_t)n, sizeof(double), cmp_double);
    *k = (int)(0.5 * frac * n);
    double qthr = *k > 0 ? s[*k - 1] : -1;
    for (int i = 0, taken = 0; i < n && taken < *k; i++)
        if (q[i] <= qthr) {
            taken++;
            *hit += negnme[i] <= thr;
        }
    free(s);
}

/* AUC of "a value of a[] lies below a value of b[]" (ties count half): 1 = every a below every b. */
static double auc_below(const double *a, int na, const double *b, int nb)
{
    if (na == 0 || nb == 0) return NAN;
    double *sb = malloc(sizeof(double) * (size_t)nb);
    if (!sb) abort();
    memcpy(sb, b, sizeof(double) * (size_t)nb);
    qsort(sb, (size_t)nb, sizeof *sb, ef_bench_cmp_double);
    double wins = 0;
    for (int i = 0; i < na; i++) { /* b values above a[i], and those equal (half) */
        int lo = 0, hi = nb;
        while (lo < hi) {
            int m = (lo + hi) / 2;
            if (sb[m] <= a[i]) lo = m + 1; else hi = m;
        }
        int le = lo;
        lo = 0, hi = nb;
        while (lo < hi) {
            int m = (lo + hi) / 2;
            if (sb[m] < a[i]) lo = m + 1; else hi = m;
        }
        wins += (nb - le) + 0.5 * (le - lo);
    }
    free(sb);
    return wins / ((double)na * nb);
}

/* Eyelid opening: mean of the four lid distances (37-41, 38-40, 43-47, 44-46) over the outer eye-corner distance. */
static double eye_open(const EfShape *s)
{
    static const int p[4][2] = {{37, 41}, {38, 40}, {43, 47}, {44, 46}};
    double d = 0;
    for (int k = 0; k < 4; k++) d += hypot(s->x[p[k][0]] - s->x[p[k][1]], s->y[p[k][0]] - s->y[p[k][1]]) / 4;
    return d / ef_shape_interocular_outer(s);
}

/* Inner-lip opening: |p66 - p62| (0-based inner-lip midpoints) over the outer eye-corner distance. */
static double lip_open(const EfShape *s)
{
    return hypot(s->x[66] - s->x[62], s->y[66] - s->y[62]) / ef_shape_interocular_outer(s);
}

static void push(Vec *a, double x)
{
    if (a->n == a->cap) {
        a->cap = a->cap ? 2 * a->cap : 256;
        a->v = realloc(a->v, sizeof(double) * (size_t)a->cap);
        if (!a->v) abort();
    }
    a->v[a->n++] = x;
}

/* Per-region NME accumulators: jaw, brows, nose, eyes, mouth. */
static const int k_region[][2] = {{0, 17}, {17, 27}, {27, 36}, {36, 48}, {48, 68}};
static const char *k_region_name[] = {"jaw", "brows", "nose", "eyes", "mouth"};

static void add_regions(double *acc, const EfShape *a, const EfShape *ref)
{
    double iod = ef_shape_interocular_outer(ref);
    for (int r = 0; r < 5; r++) {
        double s = 0;
        for (int i = k_region[r][0]; i < k_region[r][1]; i++) s += hypot(a->x[i] - ref->x[i], a->y[i] - ref->y[i]);
        acc[r] += s / (k_region[r][1] - k_region[r][0]) / iod;
    }
}

/* The .jpg names of faces/frl-london/<sub> into dir / *names (free with ef_free_names); -1 after
 * printing the error. */
static int london_list(const char *data, const char *sub, char *dir, size_t dir_size, char ***names, int *n)
{
    snprintf(dir, dir_size, "%s/faces/frl-london/%s", data, sub);
    if (ef_list_dir(dir, ".jpg", names, n) < 0) {
        fprintf(stderr, "%s\n", ef_error_message());
        return -1;
    }
    return 0;
}

/* Per point: the mean offset (x, y) and error of a over the reference r, over the eye distance. */
static void add_offsets(double (*acc)[3], const EfShape *a, const EfShape *r)
{
    double iod = ef_shape_interocular_outer(r);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        acc[i][0] += (a->x[i] - r->x[i]) / iod;
        acc[i][1] += (a->y[i] - r->y[i]) / iod;
        acc[i][2] += hypot(a->x[i] - r->x[i], a->y[i] - r->y[i]) / iod;
    }
}

static void london(EfTracker *t, const char *data, void *dl)
{
    double reg_ours[5] = {0}, reg_dl[5] = {0}, off_ours[EF_SHAPE_N][3] = {{0}}, off_dl[EF_SHAPE_N][3] = {{0}};
    char dir[4096];
    char **names;
    int n;
    if (london_list(data, "neutral", dir, sizeof dir, &names, &n) < 0) return;
    Vec nme = {0}, nme_box = {0}, nme_dl = {0}, t_det = {0}, t_fit = {0}, t_dl = {0};
    int faces = 0, missed = 0, missed_dl = 0;
    EfCvCascade *cc = ef_cv_cascade_load(EF_TRACKER_DEFAULT_CASCADE);
    for (int i = 0; i < n; i++) {
        long id = strtol(names[i], NULL, 10);
        if (id % 5) continue;
        EfShape truth, s;
        EfImage *g = read_annotated(dir, names[i], &truth);
        if (!g) continue;
        faces++;
        EfRect r[4];
        int nr = 0;
        double t0 = now_ms();
        ef_cv_cascade_detect(cc, ef_image_u8(g), g->width, g->height, 0, r, 4, &nr);
        double t1 = now_ms();
        push(&t_det, t1 - t0);
        if (nr > 0) {
            double box[4] = {r[0].x, r[0].y, r[0].w, r[0].h};
            ef_tracker_shape_from_box(t, box, &s);
            push(&nme_box, ef_shape_nme(&s, &truth));
            EfFitInfo fi;
            t0 = now_ms();
            ef_tracker_fit(t, g, &s, -1, &fi);
            push(&t_fit, now_ms() - t0);
            push(&nme, ef_shape_nme(&s, &truth));
            add_regions(reg_ours, &s, &truth);
            add_offsets(off_ours, &s, &truth);
        } else {
            missed++;
        }
#ifdef EF_HAVE_DLIB
        if (dl) {
            t0 = now_ms();
            int rc = ef_dlib_detect((EfDlib *)dl, ef_image_u8(g), g->width, g->height, &s, NULL);
            push(&t_dl, now_ms() - t0);
            if (rc == 0) {
                push(&nme_dl, ef_shape_nme(&s, &truth));
                add_regions(reg_dl, &s, &truth);
                add_offsets(off_dl, &s, &truth);
            }
            else missed_dl++;
        }
#else
        (void)dl;
#endif
        ef_image_free(g);
    }
    ef_cv_cascade_free(cc);
    ef_free_names(names, n);
    printf("London held-out (ids %% 5 == 0, manual points): %d faces, 675x675\n", faces);
    printf("  ours: box init NME mean %.4f | fitted NME mean %.4f median %.4f (missed %d)\n", mean(nme_box.v, nme_box.n),
           mean(nme.v, nme.n), med(nme.v, nme.n), missed);
    printf("  ours: detection (cascade) median %.2f ms, first fit median %.2f ms\n", med(t_det.v, t_det.n),
           med(t_fit.v, t_fit.n));
    if (nme_dl.n) {
        double ours = mean(nme.v, nme.n), theirs = mean(nme_dl.v, nme_dl.n);
        printf("  dlib: NME mean %.4f median %.4f (missed %d); detect+predict median %.2f ms\n", theirs,
               med(nme_dl.v, nme_dl.n), missed_dl, med(t_dl.v, t_dl.n));
        printf("  ratio ours/dlib NME %.3f (target <= 1.00)\n", ours / theirs);
    }
    printf("  per region (ours%s):", nme_dl.n ? " / dlib = ratio" : "");
    for (int r = 0; r < 5; r++) {
        printf(" %s %.4f", k_region_name[r], nme.n ? reg_ours[r] / nme.n : NAN);
        if (nme_dl.n) printf(" / %.4f = %.2f", reg_dl[r] / nme_dl.n, (reg_ours[r] / nme.n) / (reg_dl[r] / nme_dl.n));
    }
    printf("%s\n", nme_dl.n ? " (targets: each <= 1.00)" : "");
    if (getenv("BENCH_POINTS")) /* per point: mean offset x, y and error over the eye distance, ours and dlib's */
        for (int i = 0; i < EF_SHAPE_N; i++)
            printf("  point %d ours dx %+.4f dy %+.4f err %.4f | dlib dx %+.4f dy %+.4f err %.4f\n", i,
                   off_ours[i][0] / (nme.n ? nme.n : 1), off_ours[i][1] / (nme.n ? nme.n : 1), off_ours[i][2] / (nme.n ? nme.n : 1),
                   off_dl[i][0] / (nme_dl.n ? nme_dl.n : 1), off_dl[i][1] / (nme_dl.n ? nme_dl.n : 1), off_dl[i][2] / (nme_dl.n ? nme_dl.n : 1));
    free(nme.v);
    free(nme_box.v);
    free(nme_dl.v);
    free(t_det.v);
    free(t_fit.v);
    free(t_dl.v);
}

/* The held-out London smiling faces (ids % 5 == 0) against dlib's points for them: the whole
 * detection path (ef_tracker_detect) on other people's expressions, and the inner-lip opening
 * across people (the smiles part the lips from 0.007 to 0.174 of the eye distance), the one
 * person-independent check of the mouth the shared data allows (the videos' open mouths are
 * one man's). */
static void london_smiling(EfTracker *t, const char *data)
{
    char dir[4096];
    char **names;
    int n;
    if (london_list(data, "smiling", dir, sizeof dir, &names, &n) < 0) return;
    Vec nme = {0}, lo = {0}, lr = {0}, eo = {0}, er = {0};
    double reg[5] = {0};
    int missed = 0, skipped = 0;
    for (int i = 0; i < n; i++) {
        if (strtol(names[i], NULL, 10) % 5) continue;
        char img[4200], ref[4400];
        snprintf(img, sizeof img, "%s/%s", dir, names[i]);
        snprintf(ref, sizeof ref, "%s/faces/frl-london/smiling-dlib68/%.*s.pts", data, (int)(strrchr(names[i], '.') - names[i]),
                 names[i]);
        EfShape r, s;
        EfImage *g = ef_image_read(img, 1);
        if (!g || ef_pts_read(ref, &r) < 0) { /* no image or no dlib points: counted, not measured */
            fprintf(stderr, "%s\n", ef_error_message());
            ef_error_clear();
            ef_image_free(g);
            skipped++;
            continue;
        }
        EfFitInfo fi;
        if (ef_tracker_detect(t, g, &s, NULL, &fi) == 0) {
            push(&nme, ef_shape_nme(&s, &r));
            add_regions(reg, &s, &r);
            push(&lo, lip_open(&s));
            push(&lr, lip_open(&r));
            push(&eo, eye_open(&s));
            push(&er, eye_open(&r));
            if (getenv("BENCH_OPEN"))
                printf("SMILE %s lips %.4f %.4f eyes %.4f %.4f nme %.4f\n", names[i], lip_open(&s), lip_open(&r), eye_open(&s),
                       eye_open(&r), ef_shape_nme(&s, &r));
            const char *png = getenv("BENCH_PNG"); /* BENCH_PNG=DIR (no frame list): every face */
            if (png && !strchr(png, ':')) {
                double a[2 * EF_SHAPE_N], b[2 * EF_SHAPE_N];
                for (int k = 0; k < EF_SHAPE_N; k++) {
                    a[2 * k] = s.x[k], a[2 * k + 1] = s.y[k];
                    b[2 * k] = r.x[k], b[2 * k + 1] = r.y[k];
                }
                EfPlotPointSet ps[2] = {{b, EF_SHAPE_N, 1, 0.2, 0.2, 2, 0}, {a, EF_SHAPE_N, 0.1, 1, 0.1, 2, 0}};
                char out[4400], cap[160];
                snprintf(out, sizeof out, "%s/smiling_%.3s.png", png, names[i]);
                snprintf(cap, sizeof cap, "%s: ours green, dlib red; lips %.3f / %.3f", names[i], lip_open(&s), lip_open(&r));
                if (ef_plot_points_png(out, g, ps, 2, cap) < 0) fprintf(stderr, "%s\n", ef_error_message());
            }
        } else {
            ef_error_clear();
            missed++;
        }
        ef_image_free(g);
    }
    ef_free_names(names, n);
    printf("London held-out smiling (ids %% 5 == 0, dlib's points as the reference): %d faces, %d missed, %d without "
           "image or points\n", nme.n, missed, skipped);
    printf("  ours vs dlib: NME mean %.4f median %.4f; per region:", mean(nme.v, nme.n), med(nme.v, nme.n));
    for (int k = 0; k < 5; k++) printf(" %s %.4f", k_region_name[k], nme.n ? reg[k] / nme.n : NAN);
    double lmin = NAN, lmax = NAN;
    for (int k = 0; k < lr.n; k++) lmin = k ? fmin(lmin, lr.v[k]) : lr.v[k], lmax = k ? fmax(lmax, lr.v[k]) : lr.v[k];
    printf("\n  inner-lip opening across the faces, ours vs dlib: Pearson r %.3f (dlib's %.3f-%.3f); eyelid r %.3f\n",
           lo.n > 2 ? pearson(lo.v, lr.v, lo.n) : NAN, lmin, lmax, eo.n > 2 ? pearson(eo.v, er.v, eo.n) : NAN);
    free(nme.v);
    free(lo.v);
    free(lr.v);
    free(eo.v);
    free(er.v);
}

/* Synthetic occlusion (no shared video has one): the mouth and chin (points 48-67 and the jaw
 * 4-12 of the reference shape) are painted over with a hand-like patch: an ellipse of the
 * cheeks' mean gray level with four finger bands (darker seams between them) and shading. */
static int occluded_point(int i) { return (i >= 48 && i <= 67) || (i >= 4 && i <= 12); }

static void occlude(EfImage *img, int w, int h, const EfShape *r, int frame)
{
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (occluded_point(i)) {
            x0 = fmin(x0, r->x[i]);
            x1 = fmax(x1, r->x[i]);
            y0 = fmin(y0, r->y[i]);
            y1 = fmax(y1, r->y[i]);
        }
    uint8_t *px = ef_image_u8(img);
    double skin = 0;
    int ns = 0;
    static const int cheek[] = {2, 3, 13, 14, 31, 35};
    for (size_t k = 0; k < sizeof cheek / sizeof cheek[0]; k++) { /* a little inside the face from these points */
        int cx = (int)(0.7 * r->x[cheek[k]] + 0.3 * r->x[30]), cy = (int)(0.7 * r->y[cheek[k]] + 0.3 * r->y[30]);
        if (cx >= 0 && cy >= 0 && cx < w && cy < h) skin += px[(size_t)cy * w + cx], ns++;
    }
    skin = ns ? skin / ns : 150;
    double mx = 0.5 * (x0 + x1), my = 0.5 * (y0 + y1), ax = 0.62 * (x1 - x0), ay = 0.62 * (y1 - y0);
    unsigned seed = 1234u + (unsigned)frame;
    for (int y = (int)(my - ay); y <= (int)(my + ay); y++)
        for (int x = (int)(mx - ax); x <= (int)(mx + ax); x++) {
            if (x < 0 || y < 0 || x >= w || y >= h) continue;
            double u = (x - mx) / ax, v = (y - my) / ay;
            if (u * u + v * v > 1) continue;
            double band = fmod((v + 1) * 2, 1.0); /* four fingers across the patch */
            double g = skin * (0.95 + 0.1 * u) - (band < 0.08 || band > 0.92 ? 35 : 0);
            seed = seed * 1103515245u + 12345u;
            g += ((seed >> 16) % 9) - 4.0;
            px[(size_t)y * w + x] = (uint8_t)(g < 0 ? 0 : g > 255 ? 255 : g);
        }
}

/* NME over the points not painted over (occluded_point), normalised by the reference's outer
 * eye-corner distance. */
static double nme_visible(const EfShape *s, const EfShape *r)
{
    double sum = 0;
    int n = 0;
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (!occluded_point(i)) {
            sum += hypot(s->x[i] - r->x[i], s->y[i] - r->y[i]);
            n++;
        }
    return sum / n / ef_shape_interocular_outer(r);
}

static void video(EfTracker *t, const char *data, const char *name, void *dl, int max_frames)
{
    char path[4096], ref[4200];
    snprintf(path, sizeof path, "%s/video/%s.mp4", data, name);
    EfCvVideo *v = ef_cv_video_open(path);
    if (!v) {
        fprintf(stderr, "%s\n", ef_error_message());
        return;
    }
    int w = ef_cv_video_width(v), h = ef_cv_video_height(v);
    int cw = w > 640 ? w : 640, ch = h > 490 ? h : 490;
    EfImage *rgb = ef_image_new(w, h, 3, EF_PIX_U8), *canvas = ef_image_new(cw, ch, 1, EF_PIX_U8);
    Vec nme = {0}, t_tr = {0}, nme_dl = {0}, t_dl = {0}, t_dldet = {0}, qv = {0}, negv = {0}, lo = {0}, lr = {0};
    Vec eo = {0}, er = {0};
    Vec nme_occ = {0}, c_occ = {0}, c_vis = {0}; /* occluded frames: NME of the visible points; confidences */
    int occ0 = 0, occ1 = 0;
    if (getenv("BENCH_OCCLUDE")) sscanf(getenv("BENCH_OCCLUDE"), "%d-%d", &occ0, &occ1); /* frames F0-F1 */
    double vreg[5] = {0}, perr[EF_SHAPE_N] = {0}, pdx[EF_SHAPE_N] = {0}, pdy[EF_SHAPE_N] = {0};
    int n_sat = 0, lost_ref = 0;
    int frame = 0, redet = 0, lost = 0, have = 0;
    double worst = 0, cmax = 0, d2max = 0, qsum = 0;
    int worst_f = 0;
    EfShape s;
    EfTrackState st;
    ef_tracker_state_reset(&st);
    double dbox[4];
    while (ef_cv_video_read_rgb(v, ef_image_u8(rgb)) == 1) {
        frame++;
        if (max_frames > 0 && frame > max_frames) break;
        EfImage *g = ef_image_to_gray(rgb);
        for (int y = 0; y < h; y++) memcpy(ef_image_u8(canvas) + (size_t)y * cw, ef_image_u8(g) + (size_t)y * w, (size_t)w);
        ef_image_free(g);
        int occl = occ1 > 0 && frame >= occ0 && frame <= occ1;
        if (occl) {
            snprintf(ref, sizeof ref, "%s/video/%s.dlib68/%06d.pts", data, name, frame);
            EfShape r0;
            if (ef_pts_read(ref, &r0) == 0) occlude(canvas, cw, ch, &r0, frame);
            else occl = 0;
        }
        EfFitInfo fi;
        double t0 = now_ms();
        ef_tracker_track(t, canvas, &st, &s, &fi);
        double dt = now_ms() - t0;
        if (fi.status == EF_TRACK_FIT) push(&t_tr, dt);
        if (fi.status != EF_TRACK_LOST) {
            cmax = fmax(cmax, fi.cost);
            d2max = fmax(d2max, fi.shape_d2);
            qsum += fi.quality;
        }
        if (fi.status == EF_TRACK_REDETECTED) redet++;
        if (fi.status == EF_TRACK_LOST) lost++;
        have = fi.status != EF_TRACK_LOST;
        snprintf(ref, sizeof ref, "%s/video/%s.dlib68/%06d.pts", data, name, frame);
        EfShape r;
        if (ef_pts_read(ref, &r) == 0) {
            if (!have) lost_ref++;
            if (have) {
                double e = ef_shape_nme(&s, &r);
                if (occl) {
                    push(&nme_occ, nme_visible(&s, &r));
                    for (int i = 0; i < EF_SHAPE_N; i++) push(occluded_point(i) ? &c_occ : &c_vis, fi.point_conf[i]);
                }
                if (getenv("BENCH_PCONF")) /* per point: painted over in this frame? its cost and confidence */
                    for (int i = 0; i < EF_SHAPE_N; i++)
                        printf("PCONF %s %d %d %d %.5f %.5f\n", name, frame, i, occl && occluded_point(i), fi.point_cost[i],
                               fi.point_conf[i]);
                push(&nme, e);
                push(&qv, fi.quality);
                push(&negv, -e);
                n_sat += fi.quality >= 0.9995;
                add_regions(vreg, &s, &r);
                for (int i = 0; i < EF_SHAPE_N; i++) {
                    double iod = ef_shape_interocular_outer(&r);
                    perr[i] += hypot(s.x[i] - r.x[i], s.y[i] - r.y[i]) / iod;
                    pdx[i] += (s.x[i] - r.x[i]) / iod;
                    pdy[i] += (s.y[i] - r.y[i]) / iod;
                }
                push(&lo, lip_open(&s));
                push(&lr, lip_open(&r));
                push(&eo, eye_open(&s));
                push(&er, eye_open(&r));
                if (strstr(name, "cap13") && frame >= 96 && frame <= 106)
                    printf("  %s frame %d: eye opening ours %.3f dlib %.3f\n", name, frame, eye_open(&s), eye_open(&r));
                const char *png = getenv("BENCH_PNG"); /* BENCH_PNG=DIR:F1,F2,..: ours (green) and dlib (red) */
                if (png && strchr(png, ':')) {
                    char want[32];
                    snprintf(want, sizeof want, ",%d,", frame);
                    char list[512];
                    snprintf(list, sizeof list, ",%s,", strchr(png, ':') + 1);
                    if (strstr(list, want)) {
                        double a[2 * EF_SHAPE_N], b[2 * EF_SHAPE_N];
                        for (int i = 0; i < EF_SHAPE_N; i++) {
                            a[2 * i] = s.x[i];
                            a[2 * i + 1] = s.y[i];
                            b[2 * i] = r.x[i];
                            b[2 * i + 1] = r.y[i];
                        }
                        EfPlotPointSet ps[2] = {{b, EF_SHAPE_N, 1, 0.2, 0.2, 1.5, 0}, {a, EF_SHAPE_N, 0.1, 1, 0.1, 1.5, 0}};
                        char out[4400], cap[128];
                        snprintf(out, sizeof out, "%.*s/%s_%06d.png", (int)(strchr(png, ':') - png), png, name, frame);
                        snprintf(cap, sizeof cap, "%s %d: ours green, dlib red; lips %.3f / %.3f eyes %.3f / %.3f", name,
                                 frame, lip_open(&s), lip_open(&r), eye_open(&s), eye_open(&r));
                        EfImage *crop = ef_image_new(w, h, 1, EF_PIX_U8);
                        for (int y = 0; y < h; y++)
                            memcpy(ef_image_u8(crop) + (size_t)y * w, ef_image_u8(canvas) + (size_t)y * cw, (size_t)w);
                        if (ef_plot_points_png(out, crop, ps, 2, cap) < 0) fprintf(stderr, "%s\n", ef_error_message());
                        ef_image_free(crop);
                    }
                }
                if (getenv("BENCH_FEATS")) { /* per frame: NME, the quality's calibration features, nme_hat
                                              * (bench/quality_cv.py reads these lines) */
                    double cf[EF_ASM_CAL_D];
                    ef_asm_calib_features(t, &fi, cf);
                    printf("FEAT %s %d %d %.6f", name, frame, fi.status, e);
                    for (int k = 0; k < EF_ASM_CAL_D; k++) printf(" %.6g", cf[k]);
                    double jm = 0; /* the jaw sub-model's move (RMS, over the eye distance) */
                    for (int i = 0; fi.have_global_jaw && i < 17; i++)
                        jm += (pow(s.x[i] - fi.global_jaw[2 * i], 2) + pow(s.y[i] - fi.global_jaw[2 * i + 1], 2)) / 17;
                    printf(" %.6g %.6g", fi.part_d2[3], sqrt(jm) / ef_shape_interocular_outer(&s));
                    double lw = hypot(s.x[30] - s.x[2], s.y[30] - s.y[2]), rw = hypot(s.x[14] - s.x[30], s.y[14] - s.y[30]);
                    printf(" %.6g %.6g", fabs(lw - rw) / (lw + rw), 80.0 / ef_shape_interocular_outer(&s)); /* yaw, 1/size */
                    printf(" %.6f\n", fi.nme_hat);
                }
                if (getenv("BENCH_REGIONS")) { /* per frame: NME per region (jaw brows nose eyes mouth) */
                    double rg[5] = {0};
                    add_regions(rg, &s, &r);
                    printf("REG %s %d %.5f %.5f %.5f %.5f %.5f %.5f\n", name, frame, e, rg[0], rg[1], rg[2], rg[3], rg[4]);
                }
                if (getenv("BENCH_OPEN")) /* per frame: lip and eye openings, ours and dlib's */
                    printf("OPEN %s %d %.5f %.5f %.5f %.5f\n", name, frame, lip_open(&s), lip_open(&r), eye_open(&s), eye_open(&r));
                if (getenv("BENCH_TRACE")) printf("  %s %d nme %.4f cost %.3f d2 %.3f st %d nh %.4f\n", name, frame, e, fi.cost, fi.shape_d2, fi.status, fi.nme_hat);
                if (e > worst) {
                    worst = e;
                    worst_f = frame;
                }
            }
#ifdef EF_HAVE_DLIB
            if (dl) {
                EfShape ds;
                t0 = now_ms();
                int rc = ef_dlib_detect((EfDlib *)dl, ef_image_u8(canvas), cw, ch, &ds, dbox);
                double t1 = now_ms();
                if (rc == 0) {
                    push(&t_dldet, t1 - t0);
                    ef_dlib_predict((EfDlib *)dl, ef_image_u8(canvas), cw, ch, dbox, &ds);
                    push(&t_dl, now_ms() - t1);
                    push(&nme_dl, ef_shape_nme(&ds, &r));
                }
            }
#else
            (void)dl;
            (void)dbox;
#endif
        }
    }
    printf("video %s (%dx%d on a %dx%d canvas): %d frames, %d re-detections, %d lost\n", name, w, h, cw, ch, frame,
           redet, lost);
    printf("  ours vs dlib reference: NME mean %.4f, worst %.4f (frame %d); tracked frame median %.3f ms, mean %.3f ms (CPU)\n",
           mean(nme.v, nme.n), worst, worst_f, med(t_tr.v, t_tr.n), mean(t_tr.v, t_tr.n));
    printf("  fit cost max %.3f, shape_d2 max %.3f, mean quality %.3f\n", cmax, d2max, qsum / (frame > 0 ? frame : 1));
    printf("  quality vs -NME: Spearman %.3f (target >= 0.5), %d of %d frames at quality 1.000\n",
           spearman(qv.v, negv.v, qv.n), n_sat, qv.n);
    {
        double auc;
        int hit, k;
        worst_found(qv.v, negv.v, qv.n, 0.10, &auc, &hit, &k);
        printf("  quality finds the worst 10%% of the frames: AUC %.3f (in-sample; target >= 0.9 held out: bench/quality_cv.py); of the %d lowest-quality frames %d are among them\n",
               auc, k, hit);
    }
    printf("  inner-lip opening (|p66-p62| / eye distance) ours vs dlib: Pearson r %.3f (target >= 0.8)\n",
           pearson(lo.v, lr.v, lo.n));
    {
        double *e = malloc(sizeof(double) * (size_t)(nme.n ? nme.n : 1));
        if (!e) abort();
        memcpy(e, nme.v, sizeof(double) * (size_t)nme.n);
        qsort(e, (size_t)nme.n, sizeof *e, ef_bench_cmp_double);
        int over = 0;
        for (int i = 0; i < nme.n; i++) over += e[i] > 0.15;
        printf("  NME vs dlib median %.4f p95 %.4f (targets <= 0.030, <= 0.060); frames lost %d; tracked frames above "
               "0.15: %d (target 0)\n",
               nme.n ? e[nme.n / 2] : NAN, nme.n ? e[(int)(0.95 * (nme.n - 1))] : NAN, lost_ref, over);
        free(e);
    }
    if (getenv("BENCH_LIPS") && !strcmp(getenv("BENCH_LIPS"), name))
        for (int i = 0; i < lo.n; i++) printf("  lip %d %.4f %.4f\n", i + 1, lo.v[i], lr.v[i]);
    printf("  eyelid opening ours vs dlib: Pearson r %.3f\n", pearson(eo.v, er.v, eo.n));
    if (getenv("BENCH_POINTS")) /* per-point mean error and mean offset (x, y) over the eye distance */
        for (int i = 0; i < EF_SHAPE_N; i++)
            printf("  point %d err %.4f dx %+.4f dy %+.4f\n", i, perr[i] / nme.n, pdx[i] / nme.n, pdy[i] / nme.n);
    if (nme_occ.n) {
        double *e = malloc(sizeof(double) * (size_t)nme_occ.n);
        if (!e) abort();
        memcpy(e, nme_occ.v, sizeof(double) * (size_t)nme_occ.n);
        qsort(e, (size_t)nme_occ.n, sizeof *e, ef_bench_cmp_double);
        printf("  occluded frames %d-%d (mouth and chin painted over): %d tracked, NME of the %d visible points vs dlib "
               "(unoccluded frame) mean %.4f median %.4f max %.4f\n",
               occ0, occ1, nme_occ.n, c_vis.n / nme_occ.n, mean(nme_occ.v, nme_occ.n), e[nme_occ.n / 2], e[nme_occ.n - 1]);
        printf("  per-point confidence in those frames: covered points mean %.2f, visible %.2f; AUC (a covered point "
               "below a visible one) %.3f\n",
               mean(c_occ.v, c_occ.n), mean(c_vis.v, c_vis.n), auc_below(c_occ.v, c_occ.n, c_vis.v, c_vis.n));
        free(e);
    }
    free(nme_occ.v);
    free(c_occ.v);
    free(c_vis.v);
    printf("  per region NME vs dlib:");
    for (int r = 0; r < 5; r++) printf(" %s %.4f", k_region_name[r], nme.n ? vreg[r] / nme.n : NAN);
    printf("\n");
    free(eo.v);
    free(er.v);
    free(qv.v);
    free(negv.v);
    free(lo.v);
    free(lr.v);
    if (t_dl.n)
        printf("  dlib: HOG detection median %.2f ms, shape predictor median %.3f ms per frame (NME vs its own reference %.4f)\n",
               med(t_dldet.v, t_dldet.n), med(t_dl.v, t_dl.n), mean(nme_dl.v, nme_dl.n));
    free(nme.v);
    free(t_tr.v);
    free(nme_dl.v);
    free(t_dl.v);
    free(t_dldet.v);
    ef_image_free(rgb);
    ef_image_free(canvas);
    ef_cv_video_close(v);
}

/* Detection side by side: the tracker's detector (ef_tracker_detect: dlib HOG or the cascade,
 * then the fit and the validator's check), the Haar cascade alone and dlib's HOG alone, on
 * (a) all 102 London neutral faces (a hit = a face whose centre is within half an eye distance
 * of the manual points' centre) and (b) faceless images: every 25th frame of each video with
 * the face (dlib's points' box grown by 40%) painted flat gray; any detection there is false. */
static void detection(EfTracker *t, const char *data, int quick)
{
    EfCvCascade *cc = ef_cv_cascade_load(EF_TRACKER_DEFAULT_CASCADE);
#ifdef EF_HAVE_DLIB
    EfDlibHog *hog = ef_dlib_hog_new();
#endif
    int n = 0, hit[3] = {0}, nf = 0, fp[3] = {0};
    Vec tm[3] = {{0}};
    char dir[4096];
    snprintf(dir, sizeof dir, "%s/faces/frl-london/neutral", data);
    char **names;
    int nn;
    if (ef_list_dir(dir, ".jpg", &names, &nn) < 0) return;
    for (int i = 0; i < nn; i++) {
        EfShape truth, s;
        EfImage *g = read_annotated(dir, names[i], &truth);
        if (!g) continue;
        n++;
        double cx = 0, cy = 0, iod = ef_shape_interocular_outer(&truth);
        for (int k = 0; k < EF_SHAPE_N; k++) cx += truth.x[k] / EF_SHAPE_N, cy += truth.y[k] / EF_SHAPE_N;
        double t0 = now_ms();
        if (ef_tracker_detect(t, g, &s, NULL, NULL) == 0) {
            double sx = 0, sy = 0;
            for (int k = 0; k < EF_SHAPE_N; k++) sx += s.x[k] / EF_SHAPE_N, sy += s.y[k] / EF_SHAPE_N;
            hit[0] += hypot(sx - cx, sy - cy) < 0.5 * iod;
        }
        push(&tm[0], now_ms() - t0);
        EfRect r[4];
        int nr = 0;
        t0 = now_ms();
        ef_cv_cascade_detect(cc, ef_image_u8(g), g->width, g->height, 0, r, 4, &nr);
        push(&tm[1], now_ms() - t0);
        for (int k = 0; k < nr; k++)
            if (fabs(r[k].x + r[k].w / 2 - cx) < 0.5 * iod && fabs(r[k].y + r[k].h / 2 - cy) < 0.7 * iod) {
                hit[1]++;
                break;
            }
#ifdef EF_HAVE_DLIB
        double bx[16];
        t0 = now_ms();
        ef_dlib_hog_detect(hog, ef_image_u8(g), g->width, g->height, NULL, 0, bx, NULL, 4, &nr);
        push(&tm[2], now_ms() - t0);
        for (int k = 0; k < nr; k++)
            if (fabs(bx[4 * k] + bx[4 * k + 2] / 2 - cx) < 0.5 * iod && fabs(bx[4 * k + 1] + bx[4 * k + 3] / 2 - cy) < 0.7 * iod) {
                hit[2]++;
                break;
            }
#endif
        ef_image_free(g);
        ef_error_clear();
    }
    ef_free_names(names, nn);
    static const char *vids[] = {"single_face", "cap12_edit", "cap13_edit2"};
    for (int vi = 0; vi < (quick ? 1 : 3); vi++) {
        char path[4096], ref[4200];
        snprintf(path, sizeof path, "%s/video/%s.mp4", data, vids[vi]);
        EfCvVideo *v = ef_cv_video_open(path);
        if (!v) continue;
        int w = ef_cv_video_width(v), h = ef_cv_video_height(v);
        EfImage *rgb = ef_image_new(w, h, 3, EF_PIX_U8);
        for (int frame = 1; ef_cv_video_read_rgb(v, ef_image_u8(rgb)) == 1; frame++) {
            if ((frame - 1) % 25) continue;
            EfShape r, s;
            snprintf(ref, sizeof ref, "%s/video/%s.dlib68/%06d.pts", data, vids[vi], frame);
            if (ef_pts_read(ref, &r) < 0) continue;
            EfImage *g = ef_image_to_gray(rgb);
            double x0, y0, x1, y1;
            ef_shape_bbox(&r, &x0, &y0, &x1, &y1);
            double mx = 0.4 * (x1 - x0), my = 0.4 * (y1 - y0);
            for (int y = (int)fmax(0, y0 - 2 * my); y < (int)fmin(h, y1 + my); y++)
                for (int x = (int)fmax(0, x0 - mx); x < (int)fmin(w, x1 + mx); x++) ef_image_u8(g)[(size_t)y * w + x] = 128;
            nf++;
            fp[0] += ef_tracker_detect(t, g, &s, NULL, NULL) == 0;
            EfRect rr[4];
            int nr = 0;
            ef_cv_cascade_detect(cc, ef_image_u8(g), w, h, 0, rr, 4, &nr);
            fp[1] += nr > 0;
#ifdef EF_HAVE_DLIB
            double bx[16];
            ef_dlib_hog_detect(hog, ef_image_u8(g), w, h, NULL, 0, bx, NULL, 4, &nr);
            fp[2] += nr > 0;
#endif
            ef_image_free(g);
            ef_error_clear();
        }
        ef_image_free(rgb);
        ef_cv_video_close(v);
    }
    printf("detection: London neutral %d faces (675x675) found / faceless video frames with a false face (of %d)\n", n, nf);
    printf("  ours (%s + fit + validator): %d / %d, median %.1f ms\n", ef_tracker_detector_name(t), hit[0], fp[0],
           med(tm[0].v, tm[0].n));
    printf("  Haar cascade alone:            %d / %d, median %.1f ms\n", hit[1], fp[1], med(tm[1].v, tm[1].n));
#ifdef EF_HAVE_DLIB
    printf("  dlib HOG alone:                %d / %d, median %.1f ms\n", hit[2], fp[2], med(tm[2].v, tm[2].n));
    ef_dlib_hog_free(hog);
#endif
    for (int k = 0; k < 3; k++) free(tm[k].v);
    ef_cv_cascade_free(cc);
}

int main(int argc, char **argv)
{
    const char *model = EF_SOURCE_DIR "/sample_data/models/tracker.efasm", *data = EF_SHARED_DATA, *mode = NULL;
    int quick = 0, no_dlib = 0, no_refine = 0, robust = -1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--model") && i + 1 < argc) model = argv[++i];
        else if (!strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
        else if (!strcmp(argv[i], "--fit-mode") && i + 1 < argc) mode = argv[++i];
        else if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--no-dlib")) no_dlib = 1;
        else if (!strcmp(argv[i], "--no-refine")) no_refine = 1;
        else if (!strcmp(argv[i], "--robust")) robust = 1;
        else if (!strcmp(argv[i], "--no-robust")) robust = 0;
        else {
            fprintf(stderr, "usage: bench_tracker [--model M] [--data DIR] [--fit-mode btsm|clamp] [--quick] [--no-dlib] [--no-refine] [--robust|--no-robust]\n");
            return 2;
        }
    }
    EfTracker *t = ef_tracker_load(model);
    if (!t || ef_tracker_set_cascade(t, getenv("BENCH_CASCADE")) < 0) {
        fprintf(stderr, "bench_tracker: %s\n", ef_error_message());
        return 1;
    }
    if (no_refine) ef_tracker_set_refine(t, 0);
    if (robust >= 0) ef_tracker_set_robust(t, robust);
    printf("robust point weights: %s\n", ef_tracker_robust(t) ? "on" : "off");
    printf("mouth / eye refinement: %s\n", !ef_tracker_has_refine(t) ? "none in the model" : no_refine ? "off" : "on");
    if (mode) ef_tracker_set_fit_mode(t, strcmp(mode, "clamp") ? EF_FIT_BTSM : EF_FIT_CLAMP);
    printf("model %s, fit mode %s, %d modes\n", model, ef_tracker_fit_mode(t) == EF_FIT_CLAMP ? "clamp" : "btsm",
           ef_tracker_n_modes(t));
    void *dl = NULL;
#ifdef EF_HAVE_DLIB
    if (!no_dlib) {
        dl = ef_dlib_new(NULL);
        if (!dl) fprintf(stderr, "bench_tracker: dlib unavailable: %s\n", ef_error_message());
    }
#else
    (void)no_dlib;
    printf("(built without dlib: no reference timings)\n");
#endif
    printf("detector: %s\n", ef_tracker_detector_name(t));
    const char *only = getenv("BENCH_ONLY"); /* one video, london or london_smiling only (for a quick look) */
    if (only && !strcmp(only, "london_smiling")) {
        london_smiling(t, data);
        quick = 1;
    } else if (only && !strcmp(only, "london")) {
        london(t, data, dl);
        quick = 1;
    } else if (only) {
        video(t, data, only, dl, 0);
        quick = 1;
    } else {
        detection(t, data, quick);
        london(t, data, dl);
        london_smiling(t, data);
        video(t, data, "single_face", dl, 0);
    }
    if (!quick) {
        video(t, data, "cap12_edit", dl, 0);
        video(t, data, "cap13_edit2", dl, 0);
    }
#ifdef EF_HAVE_DLIB
    ef_dlib_free(dl);
#endif
    ef_tracker_free(t);
    return 0;
}
