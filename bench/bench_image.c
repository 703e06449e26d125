/* bench_image: reading PNG frames as `emofap track` does (ef_image_read_into, gray, one reused
 * image: the libdeflate fast path of adapters/png.c) against its peer in the same run, the
 * OpenImageIO backend (ef_oiio_read_size + ef_oiio_read_u8 into a new image per frame, what
 * every frame cost before). The frames: the first N of a shared video written as PNG by
 * ef_image_write (OpenImageIO's encoder, as import writes them). Checks both decode the same
 * bytes. Prints the median CPU time per frame of each over R alternating rounds, and the ratio.
 *   usage: bench_image [N [R [VIDEO]]]   (defaults 200, 5, ../shared/data/video/cap13_edit2.mp4) */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "adapters/cv.h"
#include "adapters/oiio.h"
#include "bench/benchutil.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/stats.h"

static double cpu_ms(void) { return ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID); }

int main(int argc, char **argv)
{
    const int n_want = argc > 1 ? atoi(argv[1]) : 200, rounds = argc > 2 ? atoi(argv[2]) : 5;
    const char *video = argc > 3 ? argv[3] : EF_SHARED_DATA "/video/cap13_edit2.mp4";
    if (n_want < 1 || rounds < 1) {
        fprintf(stderr, "usage: bench_image [N [R [VIDEO]]]\n");
        return 2;
    }
    EfCvVideo *v = ef_cv_video_open(video);
    if (!v) {
        fprintf(stderr, "bench_image: %s (skipped)\n", ef_error_message());
        return 0;
    }
    const int w = ef_cv_video_width(v), h = ef_cv_video_height(v);
    char dir[] = "/tmp/emofap-bench-image-XXXXXX", path[4200];
    if (!mkdtemp(dir)) return 1;
    EfImage *rgb = ef_image_new(w, h, 3, EF_PIX_U8);
    int n = 0, rc = 0;
    while (rgb && n < n_want && ef_cv_video_read_rgb(v, ef_image_u8(rgb)) == 1) {
        snprintf(path, sizeof path, "%s/%06d.png", dir, n + 1);
        if (ef_image_write(path, rgb) != 0) break;
        n++;
    }
    ef_cv_video_close(v);
    ef_image_free(rgb);
    if (n == 0) {
        fprintf(stderr, "bench_image: no frames from %s\n", video);
        ef_remove_tree(dir);
        return 1;
    }
    double *tf = calloc((size_t)rounds, sizeof *tf), *to = calloc((size_t)rounds, sizeof *to);
    EfImage *g = NULL;
    unsigned long sum_fast = 0, sum_oiio = 0; /* both decode the same bytes */
    for (int r = 0; r < rounds && tf && to && !rc; r++) {
        double t0 = cpu_ms();
        for (int i = 0; i < n && !rc; i++) {
            snprintf(path, sizeof path, "%s/%06d.png", dir, i + 1);
            rc = ef_image_read_into(path, 1, &g);
            if (!rc && r == 0)
                for (int k = 0; k < w * h; k++) sum_fast += ef_image_u8(g)[k] * (unsigned long)(k % 251 + 1);
        }
        tf[r] = (cpu_ms() - t0) / n;
        t0 = cpu_ms();
        for (int i = 0; i < n && !rc; i++) {
            snprintf(path, sizeof path, "%s/%06d.png", dir, i + 1);
            int ww = 0, hh = 0;
            rc = ef_oiio_read_size(path, &ww, &hh);
            EfImage *o = rc ? NULL : ef_image_new(ww, hh, 1, EF_PIX_U8);
            if (!rc && !o) rc = EF_ERR_NOMEM;
            if (!rc) rc = ef_oiio_read_u8(path, ww, hh, 1, ef_image_u8(o));
            if (!rc && r == 0)
                for (int k = 0; k < w * h; k++) sum_oiio += ef_image_u8(o)[k] * (unsigned long)(k % 251 + 1);
            ef_image_free(o);
        }
        to[r] = (cpu_ms() - t0) / n;
    }
    if (!rc && tf && to) {
        qsort(tf, (size_t)rounds, sizeof *tf, ef_stats_cmp_double);
        qsort(to, (size_t)rounds, sizeof *to, ef_stats_cmp_double);
        printf("bench_image: %d PNG frames %dx%d (OpenImageIO's encoder), read as gray; median of %d rounds, CPU time\n",
               n, w, h, rounds);
        printf("  libdeflate fast path (ef_image_read_into, reused image)  %.3f ms per frame\n", tf[rounds / 2]);
        printf("  peer: OpenImageIO (read_size + read_u8, new image)       %.3f ms per frame   x%.2f of the fast path%s\n",
               to[rounds / 2], to[rounds / 2] / tf[rounds / 2], sum_fast == sum_oiio ? "" : "   PIXELS DIFFER");
        if (sum_fast != sum_oiio) rc = 1;
    } else if (rc) {
        fprintf(stderr, "bench_image: %s\n", ef_error_message());
    }
    free(tf);
    free(to);
    ef_image_free(g);
    ef_remove_tree(dir);
    return rc ? 1 : 0;
}
