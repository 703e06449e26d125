/* Helpers shared by the tracker's tests (tests/test_tracker*.c; header-only). */
#ifndef EF_TESTS_TRACKER_UTIL_H
#define EF_TESTS_TRACKER_UTIL_H

#include "tests/testutil.h"
#include "tests/testcorpus.h"

#include <math.h>

#include "adapters/cv.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/linalg.h"
#include "core/lmflags.h"
#include "core/pts.h"
#include "core/tem.h"
#include "tracker/refine_internal.h"
#include "tracker/sequence.h"
#include "tracker/shapemodel_internal.h"
#include "tracker/tracker.h"
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

#define MODEL EF_SOURCE_DIR "/sample_data/models/tracker.efasm"

static inline double urand(unsigned *s)
{
    *s = *s * 1103515245u + 12345u;
    return ((*s >> 8) & 0xffffff) / (double)0x1000000;
}

static inline EfTracker *load_model(void)
{
    EfTracker *t = ef_tracker_load(MODEL);
    if (!t) fprintf(stderr, "%s\n", ef_error_message());
    assert_non_null(t);
    return t;
}

/* The held-out London neutral faces (ids divisible by 5) as names without ".jpg" (NNN_03), in
 * *ids (free with ef_free_names(*ids, n)); returns n. */
static inline int london_heldout(const char *data, char ***ids)
{
    char dir[1024], **names = NULL;
    int nn = 0, n = 0;
    snprintf(dir, sizeof dir, "%s/faces/frl-london/neutral", data);
    assert_int_equal(ef_list_dir(dir, ".jpg", &names, &nn), 0);
    for (int k = 0; k < nn; k++) {
        if (strtol(names[k], NULL, 10) % 5) {
            free(names[k]);
            continue;
        }
        names[k][strlen(names[k]) - 4] = 0;
        names[n++] = names[k];
    }
    *ids = names;
    return n;
}

/* A held-out London face (id divisible by 5) and its manual points. */
static inline EfImage *london_face(const char *data, const char *id, EfShape *truth)
{
    char img[1024], tem[1024];
    snprintf(img, sizeof img, "%s/faces/frl-london/neutral/%s.jpg", data, id);
    snprintf(tem, sizeof tem, "%s/faces/frl-london/neutral/%s.tem", data, id);
    assert_int_equal(ef_tem_read_ibug68(tem, truth), 0);
    EfImage *g = ef_image_read(img, 1);
    assert_non_null(g);
    return g;
}

/* The shared video data/video/name, opened, and *rgb a frame buffer of its size (caller frees
 * both). */
static inline EfCvVideo *open_clip(const char *data, const char *name, EfImage **rgb)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/video/%s", data, name);
    EfCvVideo *v = ef_cv_video_open(path);
    assert_non_null(v);
    *rgb = ef_image_new(ef_cv_video_width(v), ef_cv_video_height(v), 3, EF_PIX_U8);
    assert_non_null(*rgb);
    return v;
}

/* The next frame of the clip open in v (rgb: its frame buffer) as a gray image (caller frees;
 * NULL at the end), and dlib's reference points of that frame (data/video/<clip>.dlib68/, frame
 * 1-based) into ref. */
static inline EfImage *clip_frame(EfCvVideo *v, EfImage *rgb, const char *data, const char *clip, int frame, EfShape *ref)
{
    if (ef_cv_video_read_rgb(v, ef_image_u8(rgb)) != 1) return NULL;
    char path[1024];
    snprintf(path, sizeof path, "%s/video/%s.dlib68/%06d.pts", data, clip, frame);
    assert_int_equal(ef_pts_read(path, ref), 0);
    EfImage *g = ef_image_to_gray(rgb);
    assert_non_null(g);
    return g;
}

/* Tracks the gray frame g (freed here) with st; 1 if the face was not lost. */
static inline int track_frame(EfTracker *t, EfImage *g, EfTrackState *st, EfShape *s, EfFitInfo *fi)
{
    assert_int_equal(ef_tracker_track(t, g, st, s, fi), 0);
    ef_image_free(g);
    return fi->status != EF_TRACK_LOST;
}

#endif
