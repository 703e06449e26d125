/* bench_annotator: playback speed of the annotator's trace mode (docs/annotator.md).
 * Makes a 60-frame 640x490 PNG corpus in a temporary folder and runs
 * `emofap gui CORPUS --seq B1 --bench 600` under Xvfb twice: llvmpipe threaded (wall-clock
 * fps) and LP_NUM_THREADS=0 (the main thread's CPU per frame includes the rendering), then prints
 * each CPU cost as a ratio of the 60 fps budget (16.7 ms). Needs xvfb-run; skips without it. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"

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
    ef_remove_tree(root);
    return 0;
fail:
    fprintf(stderr, "bench_annotator: %s\n", ef_error_message());
    ef_corpus_free(c);
    ef_remove_tree(root);
    return 1;
}
