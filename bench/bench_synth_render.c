/* bench_synth_render: rendering one frame (direct FAP map, warp maps + cv::remap) on a
 * 675x675 London face. Separate from bench_synth because it links OpenImageIO, under which
 * valgrind cannot run.   usage: bench_synth_render [repeats]  (default 50) */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "bench/benchutil.h"
#include "core/error.h"
#include "core/image.h"
#include "core/pts.h"
#include "synth/render.h"

static double now_ms(void) { return ef_bench_ms(CLOCK_PROCESS_CPUTIME_ID); }

int main(int argc, char **argv)
{
    int reps = argc > 1 ? atoi(argv[1]) : 50;
    if (reps < 1) reps = 1;
    double *times = malloc(sizeof(double) * reps);
    if (!times) return 1;
    /* rendering one frame (direct map) on a 675x675 London face, when the data is there */
    {
        const char *data = getenv("EF_SHARED_DATA");
        char ip[1024], pp[1024];
        snprintf(ip, sizeof ip, "%s/faces/frl-london/smiling/001_08.jpg", data ? data : EF_SHARED_DATA_DIR);
        snprintf(pp, sizeof pp, "%s/faces/frl-london/smiling-dlib68/001_08.pts", data ? data : EF_SHARED_DATA_DIR);
        EfShape sh;
        EfImage *img = ef_pts_read(pp, &sh) == 0 ? ef_image_read(ip, 3) : NULL;
        if (img) {
            EfSynthRenderer *rr = ef_synth_renderer_new(img, &sh);
            EfImage *o = ef_image_clone(img);
            double f12[12] = {200, 0, 0, 50, 50, 50, 0, 0, 0, 100, 100, 0};
            for (int i = 0; rr && o && i < reps; i++) {
                double t0 = now_ms();
                if (ef_synth_renderer_fap(rr, NULL, f12, o, NULL) != 0) return 1;
                times[i] = now_ms() - t0;
            }
            qsort(times, reps, sizeof *times, ef_bench_cmp_double);
            printf("bench_synth_render: render one %dx%d frame (warp maps + remap): %.2f ms\n", img->width, img->height, times[reps / 2]);
            ef_synth_renderer_free(rr);
            ef_image_free(o);
            ef_image_free(img);
        } else {
            printf("bench_synth_render: render: skipped (no shared data)\n");
            ef_error_clear();
        }
    }
    free(times);
    return 0;
}
