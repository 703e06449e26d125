/* bench_judge: one face crop through the expression network (eval/judge.h). Budget (DESIGN):
 * <= 5 ms per face on one core. Prints the median CPU time per face (thread CPU time, robust on
 * a shared machine) of the judge's kernel, of its plain (non-AVX2) build, of a straightforward
 * reference written here (one loop nest per TensorFlow op, as a graph executor runs them,
 * accumulating in double), and, when the tfjs reference is installed (EMOFAP_JUDGE_REF, default
 * ../judge-ref beside the source tree: `npm install` of ../shared/tools/judge), of tfjs with its
 * WebAssembly backend on the same crop — each as a ratio against the judge measured in the same
 * run. The straightforward reference also checks the kernel: their logits must agree to 1e-4.
 *   usage: bench_judge [repeats]   (default 200) */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "bench/benchutil.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/rng.h"
#include "core/stats.h"
#include "eval/judge.h"
#include "eval/judge_internal.h"

/* ---- the straightforward reference: TF ops one by one, NHWC, double ---- */

typedef struct {
    int h, w, c;
    double *v;
} Map;

static Map map_new(int h, int w, int c)
{
    Map m = {h, w, c, calloc((size_t)h * w * c, sizeof(double))};
    if (!m.v) abort();
    return m;
}

/* tf.conv2d / tf.depthwiseConv2d with "same" padding: pad_total = max((out-1)*s + k - in, 0),
 * pad_before = pad_total / 2. filt [3][3][cin][cout] (depthwise: [3][3][c], cout = cin). */
static Map ref_conv(const Map *x, const float *filt, int cout, int stride, int depthwise)
{
    const int ho = (x->h + stride - 1) / stride, wo = (x->w + stride - 1) / stride;
    const int pt = ((ho - 1) * stride + 3 - x->h > 0 ? (ho - 1) * stride + 3 - x->h : 0) / 2;
    const int pl = ((wo - 1) * stride + 3 - x->w > 0 ? (wo - 1) * stride + 3 - x->w : 0) / 2;
    Map y = map_new(ho, wo, depthwise ? x->c : cout);
    for (int oy = 0; oy < ho; oy++)
        for (int ox = 0; ox < wo; ox++)
            for (int co = 0; co < y.c; co++) {
                double s = 0;
                for (int ky = 0; ky < 3; ky++)
                    for (int kx = 0; kx < 3; kx++) {
                        const int iy = oy * stride + ky - pt, ix = ox * stride + kx - pl;
                        if (iy < 0 || iy >= x->h || ix < 0 || ix >= x->w) continue;
                        const double *in = x->v + ((size_t)iy * x->w + ix) * x->c;
                        if (depthwise)
                            s += in[co] * filt[(ky * 3 + kx) * x->c + co];
                        else
                            for (int ci = 0; ci < x->c; ci++) s += in[ci] * filt[((ky * 3 + kx) * x->c + ci) * cout + co];
                    }
                y.v[((size_t)oy * wo + ox) * y.c + co] = s;
            }
    return y;
}

static Map ref_pointwise(const Map *x, const float *w, const float *bias, int cout)
{
    Map y = map_new(x->h, x->w, cout);
    for (int p = 0; p < x->h * x->w; p++)
        for (int co = 0; co < cout; co++) {
            double s = 0;
            for (int ci = 0; ci < x->c; ci++) s += x->v[(size_t)p * x->c + ci] * w[(size_t)ci * cout + co];
            y.v[(size_t)p * cout + co] = s + bias[co];
        }
    return y;
}

static Map ref_add(const Map *a, const Map *b)
{
    Map y = map_new(a->h, a->w, a->c);
    for (size_t i = 0; i < (size_t)a->h * a->w * a->c; i++) y.v[i] = a->v[i] + b->v[i];
    return y;
}

static Map ref_relu(Map m)
{
    for (size_t i = 0; i < (size_t)m.h * m.w * m.c; i++) m.v[i] = m.v[i] > 0 ? m.v[i] : 0;
    return m;
}

static Map ref_sepconv(const Map *x, const EfJudgeConv *c, int stride)
{
    Map d = ref_conv(x, c->dw, 0, stride, 1);
    Map y = ref_pointwise(&d, c->pw, c->bias, c->cout);
    free(d.v);
    return y;
}

static void ref_forward(const EfJudgeNet *net, const uint8_t *rgb, double *logits)
{
    static const double mean[3] = {122.782, 117.001, 104.298};
    Map x = map_new(EF_JUDGE_SIZE, EF_JUDGE_SIZE, 3);
    for (int i = 0; i < EF_JUDGE_SIZE * EF_JUDGE_SIZE * 3; i++) x.v[i] = (rgb[i] - mean[i % 3]) / 255.0;
    for (int blk = 0; blk < EF_JUDGE_NBLOCK; blk++) {
        const EfJudgeConv *cv = net->conv[blk];
        Map o1;
        if (blk == 0) {
            o1 = ref_conv(&x, cv[0].pw, cv[0].cout, 2, 0);
            for (int p = 0; p < o1.h * o1.w; p++)
                for (int c = 0; c < o1.c; c++) o1.v[(size_t)p * o1.c + c] += cv[0].bias[c];
        } else {
            o1 = ref_sepconv(&x, &cv[0], 2);
        }
        o1 = ref_relu(o1);
        Map o2 = ref_sepconv(&o1, &cv[1], 1);
        Map in3 = ref_relu(ref_add(&o1, &o2));
        Map o3 = ref_sepconv(&in3, &cv[2], 1);
        Map s23 = ref_add(&o2, &o3);
        Map in4 = ref_relu(ref_add(&o1, &s23));
        Map o4 = ref_sepconv(&in4, &cv[3], 1);
        Map s34 = ref_add(&o3, &o4), s234 = ref_add(&o2, &s34);
        Map out = ref_relu(ref_add(&o1, &s234));
        Map *tmp[] = {&x, &o1, &o2, &in3, &o3, &s23, &in4, &o4, &s34, &s234};
        for (size_t i = 0; i < sizeof tmp / sizeof tmp[0]; i++) free(tmp[i]->v);
        x = out;
    }
    double feat[256] = {0};
    for (int p = 0; p < 49; p++)
        for (int c = 0; c < 256; c++) feat[c] += x.v[p * 256 + c] / 49.0;
    for (int j = 0; j < EF_JUDGE_NCLASS; j++) {
        double v = net->fc_b[j];
        for (int c = 0; c < 256; c++) v += feat[c] * net->fc_w[c * EF_JUDGE_NCLASS + j];
        logits[j] = v;
    }
    free(x.v);
}

/* ---- timing ---- */

static double thread_ms(void) { return ef_bench_ms(CLOCK_THREAD_CPUTIME_ID); }

static double median_judge(EfJudge *j, const uint8_t *rgb, int reps)
{
    double *t = malloc(sizeof(double) * (size_t)reps);
    float l[EF_JUDGE_NCLASS];
    if (!t) abort();
    ef_judge_run(j, rgb, l, NULL); /* warm-up */
    for (int r = 0; r < reps; r++) {
        const double t0 = thread_ms();
        ef_judge_run(j, rgb, l, NULL);
        t[r] = thread_ms() - t0;
    }
    qsort(t, (size_t)reps, sizeof *t, ef_stats_cmp_double);
    const double m = t[reps / 2];
    free(t);
    return m;
}

/* The tfjs reference's CPU ms per face (process CPU time of runNet, median of runs), or < 0. */
static double tfjs_ms(const char *crop_png, int reps)
{
    const char *ref = getenv("EMOFAP_JUDGE_REF");
    char def[4096], cmd[12288], mod[4200];
    if (!ref || !*ref) {
        snprintf(def, sizeof def, "%s/../judge-ref", EF_SOURCE_DIR);
        ref = def;
    }
    snprintf(mod, sizeof mod, "%s/node_modules/@vladmandic/face-api/package.json", ref);
    if (!crop_png || access(mod, R_OK) != 0) return -1;
    snprintf(cmd, sizeof cmd, "node '%s/bench/judge_tfjs_time.js' '%s' '%s' %d 2>/dev/null", EF_SOURCE_DIR, ref, crop_png, reps);
    FILE *p = popen(cmd, "r");
    double ms = -1;
    if (!p) return -1;
    if (fscanf(p, "%lf", &ms) != 1) ms = -1;
    pclose(p);
    return ms;
}

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 200;
    if (reps < 5) reps = 5;
    EfJudge *j = ef_judge_load(NULL);
    if (!j) {
        fprintf(stderr, "bench_judge: %s\n", ef_error_message());
        return 1;
    }
    /* a real crop when the shared data is there, else noise (the cost does not depend on it) */
    uint8_t *rgb = malloc(EF_JUDGE_CROP_BYTES);
    char crop[4096];
    const char *crop_png = NULL;
    if (!rgb) return 1;
    snprintf(crop, sizeof crop, "%s/../shared/data/judge/crops/single_face_f050.png", EF_SOURCE_DIR);
    EfImage *im = ef_is_file(crop) ? ef_image_read(crop, 3) : NULL;
    if (im && im->width == EF_JUDGE_SIZE && im->height == EF_JUDGE_SIZE) {
        memcpy(rgb, ef_image_u8(im), EF_JUDGE_CROP_BYTES);
        crop_png = crop;
    } else {
        uint64_t s = 0x9E3779B97F4A7C15ULL;
        for (int i = 0; i < EF_JUDGE_CROP_BYTES; i++) rgb[i] = (uint8_t)(ef_rng_next_xorshift64(&s) >> 56);
    }
    ef_image_free(im);
    printf("bench_judge: one 112x112 crop through FaceExpressionNet (%s), median of %d runs, thread CPU ms\n",
           crop_png ? "single_face_f050.png" : "a noise crop", reps);

    /* the kernel against the straightforward reference */
    float l[EF_JUDGE_NCLASS];
    double lr[EF_JUDGE_NCLASS], worst = 0;
    ef_judge_run(j, rgb, l, NULL);
    const double t0 = thread_ms();
    ref_forward(ef_judge_net(j), rgb, lr);
    const double t_ref = thread_ms() - t0;
    for (int c = 0; c < EF_JUDGE_NCLASS; c++)
        if (fabs(l[c] - lr[c]) > worst) worst = fabs(l[c] - lr[c]);

    const char *kname = ef_judge_kernel_name(j);
    const double t_best = median_judge(j, rgb, reps);
    ef_judge_force_generic(j, 1);
    const double t_gen = median_judge(j, rgb, reps);
    ef_judge_force_generic(j, 0);
    const double t_tfjs = tfjs_ms(crop_png, reps);

    printf("  %-34s %8.3f ms  (budget 5 ms: %s)\n", kname[0] == 'a' ? "judge, AVX2+FMA kernel" : "judge, plain kernel", t_best,
           t_best <= 5 ? "within" : "OVER");
    printf("  %-34s %8.3f ms  %6.1fx the judge\n", "judge, plain (non-AVX2) build", t_gen, t_gen / t_best);
    printf("  %-34s %8.3f ms  %6.1fx the judge (one run; logits agree to %.1e)\n", "straightforward reference (double)", t_ref,
           t_ref / t_best, worst);
    if (t_tfjs > 0)
        printf("  %-34s %8.3f ms  %6.1fx the judge (process CPU, all its threads)\n", "tfjs 4.22 wasm (face-api reference)", t_tfjs,
               t_tfjs / t_best);
    else
        printf("  %-34s (not installed: npm install ../shared/tools/judge into ../judge-ref, or set EMOFAP_JUDGE_REF)\n",
               "tfjs reference");
    free(rgb);
    ef_judge_free(j);
    if (worst > 1e-4) {
        fprintf(stderr, "bench_judge: the kernel and the straightforward reference disagree by %.2e\n", worst);
        return 1;
    }
    return 0;
}
