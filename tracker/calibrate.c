/* emofap tracker: quality calibration on a video with reference points (tracker.h). */
#include <stdio.h>
#include <stdlib.h>

#include "adapters/cv.h"
#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "tracker/tracker.h"

int ef_tracker_calibrate_videos(EfTracker *t, const char *const *videos, const char *const *ref_dirs, int nv,
                                int *n_used)
{
    int rc = 0, n = 0, cap = 0;
    EfFitInfo *fits = NULL;
    double *nme = NULL;
    EfImage *rgb = NULL;
    EfCvVideo *v = NULL;
    for (int k = 0; k < nv && rc == 0; k++) {
        if (!(v = ef_cv_video_open(videos[k]))) {
            rc = ef_error_code();
            break;
        }
        ef_image_free(rgb);
        if (!(rgb = ef_image_new(ef_cv_video_width(v), ef_cv_video_height(v), 3, EF_PIX_U8))) {
            rc = EF_ERR_NOMEM;
            break;
        }
        EfTrackState st;
        ef_tracker_state_reset(&st);
        for (int frame = 1;; frame++) {
            int r = ef_cv_video_read_rgb(v, ef_image_u8(rgb));
            if (r <= 0) {
                rc = r;
                break;
            }
            EfImage *g = ef_image_to_gray(rgb);
            if (!g) {
                rc = ef_error_code();
                break;
            }
            EfShape s, ref;
            EfFitInfo fi;
            rc = ef_tracker_track(t, g, &st, &s, &fi);
            ef_image_free(g);
            if (rc < 0) break;
            char p[4200];
            snprintf(p, sizeof p, "%s/%06d.pts", ref_dirs[k], frame);
            if (fi.status == EF_TRACK_LOST || !ef_is_file(p)) continue;
            if ((rc = ef_pts_read(p, &ref)) < 0) break;
            if (n == cap) {
                cap = cap ? 2 * cap : 1024;
                EfFitInfo *a = ef_realloc_array(fits, (size_t)cap, sizeof *a);
                double *b = a ? ef_realloc_array(nme, (size_t)cap, sizeof *b) : NULL;
                if (a) fits = a;
                if (b) nme = b;
                if (!a || !b) {
                    rc = EF_ERR_NOMEM;
                    break;
                }
            }
            fits[n] = fi;
            nme[n] = ef_shape_nme(&s, &ref);
            n++;
        }
        if (rc < 0) ef_error_prefix("%s", videos[k]);
        ef_cv_video_close(v);
        v = NULL;
    }
    if (rc == 0) rc = ef_tracker_calibrate(t, fits, nme, n);
    if (n_used) *n_used = n;
    ef_image_free(rgb);
    free(fits);
    free(nme);
    return rc;
}
