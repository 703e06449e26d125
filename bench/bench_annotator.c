/* bench_annotator: playback speed of the annotator's trace mode, and of its landmarks mode with
 * the 68-point overlay; the landmarks mode's pinned refit while dragging (docs/annotator.md).
 * Makes a 60-frame 640x490 PNG corpus in a temporary folder and runs
 * `emofap gui CORPUS --seq B1 --bench 600` under Xvfb twice: llvmpipe threaded (wall-clock
 * fps) and LP_NUM_THREADS=0 (the main thread's CPU per frame includes the rendering), then prints
 * each CPU cost as a ratio of the 60 fps budget (16.7 ms). Needs xvfb-run; skips without it.
 * With ../shared/data: imports and tracks video/single_face.mp4 (640x360), times
 * ef_tracker_refit_pinned as the landmarks mode calls it during a drag (the dragged point,
 * anchors beyond 0.6 eye distances) on its frames and on the same frames padded to 640x490,
 * beside the global refit (only the dragged point pinned); then the landmarks mode's
 * --bench beside the trace mode's on that sequence, in the same run. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/benchutil.h"
#include "core/datadir.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "core/stats.h"
#include "annotator/model/lmedit.h"
#include "tracker/tracker.h"
#include <math.h>
#include <time.h>

static int run(const char *cmd, double *cpu_ms, double *dec_ms, double *fps)
{
    char line[512];
    FILE *fp = popen(cmd, "r");
    if (!fp) return -1;
    while (fgets(line, sizeof line, fp)) {
        fputs(line, stdout);
        const char *p;
        if ((p = strstr(line, "=> "))) sscanf(p, "=> %lf", fps);
        if ((p = strstr(line, "per frame (")) && (p = strstr(p, "mean "))) sscanf(p, "mean %lf", cpu_ms);
        if ((p = strstr(line, "frames; decoded ")) && (p = strchr(p, '('))) sscanf(p, "(%lf", dec_ms);
    }
    return pclose(fp);
}


/* CPU time of this thread: the refit's cost on one core, not the machine's load */
static double now_ms(void) { return ef_bench_ms(CLOCK_THREAD_CPUTIME_ID); }

static void report(const char *what, double *t, int n)
{
    double sum = 0;
    for (int i = 0; i < n; i++) sum += t[i];
    qsort(t, (size_t)n, sizeof *t, ef_stats_cmp_double);
    printf("  %-44s n %4d  mean %6.2f ms  median %6.2f  p95 %6.2f  max %6.2f  (%.2f x the 16 ms budget at p95)\n", what, n,
           sum / n, t[n / 2], t[(int)(n * 0.95)], t[n - 1], t[(int)(n * 0.95)] / 16.0);
}

/* Drags 4 points (mouth corner, chin, nose tip, inner brow) by 1.5 px steps (8 steps) on every
 * 6th frame, refitting after each step as the GUI does. pad: frames padded to 640x490. */
static int bench_refit(const char *corpus, const char *model)
{
    EfTracker *t = ef_tracker_load(model);
    if (!t) return -1;
    enum { MAXN = 4096 };
    static double ta[MAXN], tg[MAXN], tp[MAXN];
    int na = 0, ng = 0, np = 0;
    const int pts[4] = {48, 8, 30, 22};
    for (int f = 1; f <= 72; f += 6) {
        char path[1200];
        snprintf(path, sizeof path, "%s/seq/sf/frames/%06d.png", corpus, f);
        EfImage *g = ef_image_read(path, 1);
        EfShape s0;
        snprintf(path, sizeof path, "%s/seq/sf/landmarks/%06d.pts", corpus, f);
        if (!g || ef_pts_read(path, &s0)) {
            ef_image_free(g);
            continue;
        }
        EfImage *pad = ef_image_new(640, 490, 1, EF_PIX_U8);
        if (pad && g->width <= 640 && g->height <= 490)
            for (int y = 0; y < g->height; y++) memcpy(ef_image_u8(pad) + (size_t)y * 640, ef_image_u8(g) + (size_t)y * g->width, (size_t)g->width);
        for (int k = 0; k < 4; k++)
            for (int mode = 0; mode < 3; mode++) {
                EfShape s = s0;
                unsigned char fl[EF_SHAPE_N] = {0}, pin[EF_SHAPE_N];
                fl[pts[k]] = EF_LM_CORRECTED;
                for (int step = 1; step <= 8; step++) {
                    s.x[pts[k]] = s0.x[pts[k]] + 1.5 * step;
                    s.y[pts[k]] = s0.y[pts[k]] + 1.0 * step;
                    if (mode == 1) memcpy(pin, fl, sizeof pin);
                    else ef_lmedit_refit_pins(&s, fl, pts[k], 0.6, pin);
                    double t0 = now_ms();
                    ef_tracker_refit_pinned(t, mode == 2 ? pad : g, &s, pin, NULL);
                    double ms = now_ms() - t0;
                    if (mode == 0 && na < MAXN) ta[na++] = ms;
                    if (mode == 1 && ng < MAXN) tg[ng++] = ms;
                    if (mode == 2 && np < MAXN) tp[np++] = ms;
                }
            }
        ef_image_free(pad);
        ef_image_free(g);
    }
    ef_tracker_free(t);
    if (!na) return -1;
    printf("== pinned refit while dragging (single_face.mp4, 12 frames x 4 points x 8 steps, thread CPU time)\n");
    report("as the GUI calls it (drag + anchors), 640x360", ta, na);
    report("same, frames padded to 640x490", tp, np);
    report("global (only the dragged point pinned)", tg, ng);
    return 0;
}

static void bench_landmarks(const char *root)
{
    char video[2048], cmd[8192], model[4096];
    const char *data = getenv("EF_SHARED_DATA");
    snprintf(video, sizeof video, "%s/video/single_face.mp4", data && *data ? data : EF_SHARED_DATA);
    if (!ef_is_file(video)) {
        printf("bench_annotator: landmarks part skipped (%s not found)\n", video);
        return;
    }
    snprintf(cmd, sizeof cmd, "%s import video '%s' '%s/lm' --id sf --emotion happy >/dev/null 2>&1 && %s track '%s/lm' --seq sf >/dev/null 2>&1",
             EF_EMOFAP_BIN, video, root, EF_EMOFAP_BIN, root);
    if (system(cmd) != 0) {
        printf("bench_annotator: landmarks part skipped (import/track failed)\n");
        return;
    }
    snprintf(model, sizeof model, "%s/sample_data/" EF_DATA_TRACKER_MODEL, EF_SOURCE_DIR);
    char lm[1024];
    snprintf(lm, sizeof lm, "%s/lm", root);
    if (bench_refit(lm, model)) printf("bench_annotator: refit part failed: %s\n", ef_error_message());
    double c[2] = {0}, d = 0, fps[2] = {0};
    const char *modes[2] = {"trace", "landmarks"};
    for (int m = 0; m < 2; m++) {
        printf("== %s mode on single_face (640x360), LP_NUM_THREADS=0\n", modes[m]);
        snprintf(cmd, sizeof cmd, "LP_NUM_THREADS=0 xvfb-run -a -s '-screen 0 1280x800x24' %s gui %s/lm --seq sf --mode %s --rater bench --bench 600 2>/dev/null",
                 EF_EMOFAP_BIN, root, modes[m]);
        run(cmd, &c[m], &d, &fps[m]);
    }
    printf("\nlandmarks mode with the overlay: %.2f ms main-thread CPU per displayed frame (GUI + rendering) = %.2f x the 60 fps budget;"
           " trace mode on the same clip %.2f ms (ratio %.2f)\n", c[1], c[1] / (1000.0 / 60), c[0], c[0] > 0 ? c[1] / c[0] : 0);
}

int main(void)
{
    if (system("command -v xvfb-run >/dev/null 2>&1") != 0) {
        printf("bench_annotator: skipped (xvfb-run is not installed)\n");
        return 0;
    }
    char root[] = "/tmp/emofap-bench-annotator-XXXXXX";
    if (!mkdtemp(root)) return 1;
    EfCorpus *c = ef_corpus_create(root);
    EfCorpusSeq s = {"B1", "happy", "train", 60};
    char dir[4096], path[4200], cmd[8192];
    if (!c || ef_corpus_put(c, &s) || ef_corpus_make_seq_dirs(c, "B1") || ef_corpus_save(c)) goto fail;
    ef_corpus_seq_path(c, "B1", "frames", dir, sizeof dir);
    EfImage *img = ef_image_new(640, 490, 3, EF_PIX_U8);
    if (!img) goto fail;
    for (int f = 1; f <= 60; f++) { /* textured frames so that PNG decoding costs what a face does */
        uint8_t *p = ef_image_u8(img);
        unsigned r = 12345u * (unsigned)f;
        for (int i = 0; i < 640 * 490 * 3; i++) {
            r = r * 1103515245u + 12345u;
            p[i] = (uint8_t)(((i / 3) % 640 + f * 7 + (int)((r >> 24) & 15)) & 255);
        }
        snprintf(path, sizeof path, "%s/%06d.png", dir, f);
        if (ef_image_write(path, img)) {
            ef_image_free(img);
            goto fail;
        }
    }
    ef_image_free(img);
    ef_corpus_free(c);
    c = NULL;
    double cpu0 = 0, dec0 = 0, fps0 = 0, cpu1 = 0, dec1 = 0, fps1 = 0;
    printf("== llvmpipe threaded (wall-clock fps)\n");
    snprintf(cmd, sizeof cmd, "xvfb-run -a -s '-screen 0 1280x800x24' %s gui %s --seq B1 --rater bench --bench 600 2>/dev/null", EF_EMOFAP_BIN, root);
    run(cmd, &cpu0, &dec0, &fps0);
    printf("== LP_NUM_THREADS=0 (rendering on the main thread: its CPU time is the whole GUI cost)\n");
    snprintf(cmd, sizeof cmd, "LP_NUM_THREADS=0 xvfb-run -a -s '-screen 0 1280x800x24' %s gui %s --seq B1 --rater bench --bench 600 2>/dev/null", EF_EMOFAP_BIN, root);
    run(cmd, &cpu1, &dec1, &fps1);
    printf("\nper displayed frame, as a fraction of the 60 fps budget (16.7 ms):\n");
    printf("  GUI + software rendering (one core)   %.2f ms = %.2f x budget\n", cpu1, cpu1 / (1000.0 / 60));
    printf("  PNG decode ahead (worker thread)      %.2f ms = %.2f x budget\n", dec1, dec1 / (1000.0 / 60));
    printf("  wall-clock, threaded llvmpipe         %.1f fps (%.2f x 60 fps; depends on the machine's load)\n", fps0, fps0 / 60);
    printf("\n");
    bench_landmarks(root);
    ef_remove_tree(root);
    return 0;
fail:
    fprintf(stderr, "bench_annotator: %s\n", ef_error_message());
    ef_corpus_free(c);
    ef_remove_tree(root);
    return 1;
}
