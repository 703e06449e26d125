/* Internal to annotator/model/ (not a public header: the review model, review.h and
 * review_internal.h, uses it; no mode does). Rendering FAPs on a face off the GUI thread — the review mode's
 * render-ahead of playback and the live face's double buffer.
 *
 * One worker thread with its own renderer (synth/render.h) of one neutral face:
 *   - series (0: the estimate, 1: the extracted FAPs; n_frames x 12 each): the frames from the
 *     playhead on (wrapping at the end, as playback loops) are rendered into a cache of slots
 *     (slot = frame mod slots) sized to a memory budget; a frame is rendered once per version
 *     of its series, so a sequence that fits is rendered once however often it plays;
 *   - live: the newest requested FAPs are rendered into the back buffer of a double buffer; a
 *     request that equals the last rendered one renders nothing.
 * The GUI thread never waits for a render: get/take return NULL when the image is not ready.
 * A returned image is pinned (the worker does not write it) until ef_render_ahead_release;
 * one image is pinned at a time. All functions are for the one owner thread. No GL. */
#ifndef EF_ANNOTATOR_RENDER_AHEAD_H
#define EF_ANNOTATOR_RENDER_AHEAD_H

#include <stddef.h>

#include "core/image.h"
#include "core/shape.h"
#include "fapgen/fapmap.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct EfRenderAhead EfRenderAhead;

/* neutral (copied by the renderer) and its 68 points; map borrowed (NULL: the direct map;
 * must outlive a); n_frames >= 1; budget_bytes bounds the cache (at least 2 slots per
 * series). NULL with the message set on error. */
EfRenderAhead *ef_render_ahead_new(const EfImage *neutral, const EfShape *shape, const EfFapMap *map, int n_frames,
                                   size_t budget_bytes);
/* Stops and joins the worker (a render in progress finishes first). Accepts NULL. */
void ef_render_ahead_free(EfRenderAhead *a);
/* Series s (0 or 1) becomes fap (n_frames x 12, copied; NULL: none): its cached frames are
 * dropped. 0 or EF_ERR_NOMEM / EF_ERR_RANGE. */
int ef_render_ahead_set_series(EfRenderAhead *a, int s, const double *fap);
/* Renders series s ahead (on = 1) or not. */
void ef_render_ahead_want(EfRenderAhead *a, int s, int on);
/* The playhead (1-based frame): the worker renders from it on. */
void ef_render_ahead_seek(EfRenderAhead *a, int frame);
/* Frame (1-based) of series s when it is rendered from the current series, pinned; NULL when
 * not (yet). */
const EfImage *ef_render_ahead_get(EfRenderAhead *a, int s, int frame);
/* Asks for fap12 rendered as the live face (replaces a request not yet started). */
void ef_render_ahead_live(EfRenderAhead *a, const double fap12[12]);
/* The live render finished since the last take, pinned, with the FAPs it shows in fap_out
 * (may be NULL); NULL when nothing new. */
const EfImage *ef_render_ahead_live_take(EfRenderAhead *a, double fap_out[12]);
/* Unpins the image returned by get / live_take. */
void ef_render_ahead_release(EfRenderAhead *a);
/* 1 while the worker has work it has not finished (tests). */
int ef_render_ahead_busy(EfRenderAhead *a);

typedef struct {
    int slots;          /* cached frames per series */
    long renders;       /* frames rendered by the worker (series and live) */
    long live_skipped;  /* live requests equal to the last rendered FAPs */
    double cpu_ms;      /* the worker's thread CPU time spent rendering */
} EfRenderAheadStats;
void ef_render_ahead_stats(EfRenderAhead *a, EfRenderAheadStats *st);

#ifdef __cplusplus
}
#endif
#endif
