/* bench_synth_render: rendering one frame (direct FAP map, warp maps + cv::remap) on a
 * 675x675 London face, and on single_face.mp4's 640x360 neutral with and without the
 * appearance layer (CPU time per frame, medians; the geometry-only render is the peer in the
 * same run; budget: online estimate + render <= 8 ms per 640x360 frame, DESIGN.md).
 * Separate from bench_synth because it links OpenImageIO, under which valgrind cannot run.
 *   usage: bench_synth_render [repeats]  (default 50) */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "bench/benchutil.h"
#include "core/error.h"
#include "core/image.h"
#include "adapters/cv.h"
#include "core/pts.h"
#include "core/stats.h"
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
            qsort(times, reps, sizeof *times, ef_stats_cmp_double);
            printf("bench_synth_render: render one %dx%d frame (warp maps + remap): %.2f ms\n", img->width, img->height, times[reps / 2]);
            ef_synth_renderer_free(rr);
            ef_image_free(o);
            ef_image_free(img);
        } else {
            printf("bench_synth_render: render: skipped (no shared data)\n");
            ef_error_clear();
        }
    }
    /* single_face.mp4's first frame, dlib's points of it (shared data), a smile and a surprise
     * alternating so every frame changes */
    {
        const char *data = getenv("EF_SHARED_DATA");
        char pp[1024];
        snprintf(pp, sizeof pp, "%s/video/single_face.dlib68/000001.pts", data ? data : EF_SHARED_DATA_DIR);
        EfShape sh;
        EfCvVideo *v = ef_pts_read(pp, &sh) == 0 ? ef_cv_video_open(EF_SOURCE_DIR "/sample_data/video/single_face.mp4") : NULL;
        EfImage *img = v ? ef_image_new(ef_cv_video_width(v), ef_cv_video_height(v), 3, EF_PIX_U8) : NULL;
        if (img && ef_cv_video_read_rgb(v, ef_image_u8(img)) == 1) {
            const double f[2][12] = {{212, 238, -19.5, -18, -47, -52.5, -3, -276, -364, 263, 387, 65},
                                     {328, -265, -102, 87.5, 166.5, 146.5, -18.5, -83.5, -468, 4, -133.5, 0}};
            double med[2];
            for (int mode = 0; mode < 2; mode++) {
                EfSynthRenderer *rr = ef_synth_renderer_new(img, &sh);
                EfImage *o = ef_image_clone(img);
                if (!rr || !o || ef_synth_renderer_set_appearance(rr, mode ? EF_SYNTH_APPEARANCE_NONE : EF_SYNTH_APPEARANCE_FULL))
                    return 1;
                for (int i = 0; i < reps; i++) {
                    double t0 = now_ms();
                    if (ef_synth_renderer_fap(rr, NULL, f[i & 1], o, NULL) != 0) return 1;
                    times[i] = now_ms() - t0;
                }
                qsort(times, reps, sizeof *times, ef_stats_cmp_double);
                med[mode] = times[reps / 2];
                ef_synth_renderer_free(rr);
                ef_image_free(o);
            }
            double t0 = now_ms();
            EfSynthRenderer *rr = ef_synth_renderer_new(img, &sh);
            const double setup = now_ms() - t0;
            ef_synth_renderer_free(rr);
            printf("bench_synth_render: single_face %dx%d: render with appearance %.2f ms, geometry only %.2f ms (ratio %.2f); "
                   "renderer setup (mesh + appearance fields) %.2f ms\n",
                   img->width, img->height, med[0], med[1], med[0] / med[1], setup);
        } else {
            printf("bench_synth_render: single_face: skipped (no shared data)\n");
            ef_error_clear();
        }
        ef_image_free(img);
        ef_cv_video_close(v);
    }
    free(times);
    return 0;
}
