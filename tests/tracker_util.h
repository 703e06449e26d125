/* Helpers shared by the tracker's tests (tests/test_tracker*.c; header-only). */
#ifndef EF_TESTS_TRACKER_UTIL_H
#define EF_TESTS_TRACKER_UTIL_H

#include "tests/testutil.h"
#include "tests/testcorpus.h"

#include <math.h>
#include <string.h>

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

/* single_face.mp4's first n frames as grey images g[0..n-1] (caller frees each) and dlib's points
 * of them (ref[0..n-1]); returns the frame width, *h the height. */
static inline int single_face_gray(const char *data, int n, EfImage **g, EfShape *ref, int *h)
{
    char p[1024];
    snprintf(p, sizeof p, "%s/video/single_face.mp4", data);
    EfCvVideo *v = ef_cv_video_open(p);
    assert_non_null(v);
    const int w = ef_cv_video_width(v);
    *h = ef_cv_video_height(v);
    EfImage *rgb = ef_image_new(w, *h, 3, EF_PIX_U8);
    assert_non_null(rgb);
    for (int f = 0; f < n; f++) {
        assert_int_equal(ef_cv_video_read_rgb(v, ef_image_u8(rgb)), 1);
        g[f] = ef_image_to_gray(rgb);
        snprintf(p, sizeof p, "%s/video/single_face.dlib68/%06d.pts", data, f + 1);
        assert_int_equal(ef_pts_read(p, &ref[f]), 0);
    }
    ef_image_free(rgb);
    ef_cv_video_close(v);
    return w;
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

/* Mean distance of points lo..hi of a to ref's, over ref's outer eye-corner distance. */
static inline double region_nme(const EfShape *a, const EfShape *ref, int lo, int hi)
{
    double s = 0;
    for (int i = lo; i <= hi; i++) s += hypot(a->x[i] - ref->x[i], a->y[i] - ref->y[i]);
    return s / (hi - lo + 1) / ef_shape_interocular_outer(ref);
}

/* Two trackers of the default model: t[0] as it is, t[1] with a step switched off by
 * set_step(t[1], 0) (ef_tracker_set_brow_pass, _profile_step, _manual_profiles, _jaw_prior). */
static inline void tracker_with_without(EfTracker *t[2], void (*set_step)(EfTracker *, int))
{
    t[0] = load_model(), t[1] = load_model();
    set_step(t[1], 0);
}

/* The held-out London faces (london_heldout: the 16 ids divisible by 5) one at a time, each
 * detected by both trackers of tracker_with_without:
 *     WithWithout w;
 *     with_without_open(&w, data, ef_tracker_set_brow_pass);
 *     while (with_without_next(&w)) { ... w.s[0] (with), w.s[1] (without), w.truth, w.ids[w.k] ... }
 *     ... w.n, w.t[0] ...
 *     with_without_close(&w); */
typedef struct {
    const char *data;
    EfTracker *t[2];
    char **ids;
    int n, k;
    EfShape truth, s[2];
} WithWithout;

static inline void with_without_open(WithWithout *w, const char *data, void (*set_step)(EfTracker *, int))
{
    memset(w, 0, sizeof *w);
    w->data = data, w->k = -1;
    w->n = london_heldout(data, &w->ids);
    tracker_with_without(w->t, set_step);
}

static inline int with_without_next(WithWithout *w)
{
    if (++w->k >= w->n) return 0;
    EfImage *g = london_face(w->data, w->ids[w->k], &w->truth);
    for (int j = 0; j < 2; j++) {
        EfFitInfo fi;
        assert_int_equal(ef_tracker_detect(w->t[j], g, &w->s[j], NULL, &fi), 0);
    }
    ef_image_free(g);
    return 1;
}

static inline void with_without_close(WithWithout *w)
{
    ef_free_names(w->ids, w->n);
    for (int j = 0; j < 2; j++) ef_tracker_free(w->t[j]);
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
