/* emofap annotator: the expression judge's verdict (eval/judge.h) on the review mode's panes,
 * computed off the UI thread. The owner posts a pane's image with its 68 points: the 112x112
 * crop is cut at once (a fraction of a millisecond; the image is not kept), the network runs on
 * the judge's worker thread (1.4 ms a face), and the owner polls for the newest verdict of each
 * pane. A post replaces the pane's pending one, so a playing video never queues work. GL-free.
 *
 *     EfReviewJudge *j = ef_review_judge_new(NULL);
 *     ef_review_judge_post(j, pane, frame, img, &shape);        // when the pane shows a new image
 *     EfReviewVerdict v;  if (ef_review_judge_poll(j, pane, &v)) ... v.label, v.p ...
 *
 * Threads: one worker owned by the handle; every function is for the one owner thread. */
#ifndef EF_ANNOTATOR_REVIEW_JUDGE_H
#define EF_ANNOTATOR_REVIEW_JUDGE_H

#include "core/image.h"
#include "core/shape.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EF_REVIEW_JUDGE_PANES 4 /* original, synthesized, extracted, live */

typedef struct EfReviewJudge EfReviewJudge;

typedef struct {
    int valid;     /* 1: a verdict; 0: none yet, or the pane's image could not be judged (error) */
    long tag;      /* the tag it was posted with (e.g. the frame) */
    int label;     /* EF_JUDGE_* of the top class */
    float p;       /* its probability */
    float probs[7];
    char error[160]; /* why not (valid 0 after a failed post) */
} EfReviewVerdict;

/* Loads the judge (manifest NULL: the installed weights, eval/judge.h) and starts its worker.
 * NULL with the message set (the weights' errors, EF_ERR_NOMEM, EF_ERR_INTERNAL). */
EfReviewJudge *ef_review_judge_new(const char *manifest);
/* Stops and joins the worker. Accepts NULL. */
void ef_review_judge_free(EfReviewJudge *j);
/* Posts pane's image (8-bit, 1 or 3 channels) with the face's points s under tag: the crop is
 * cut now, the network runs on the worker. A failed crop (points outside the image, a face
 * too small) gives the pane a verdict with valid 0 and the reason. Returns 0 or EF_ERR_USAGE
 * (bad pane). */
int ef_review_judge_post(EfReviewJudge *j, int pane, long tag, const EfImage *img, const EfShape *s);
/* Forgets pane's verdict and its pending post (the pane shows nothing to judge). */
void ef_review_judge_clear(EfReviewJudge *j, int pane);
/* The newest verdict of pane into *out: 1 when it changed since the last poll of that pane,
 * else 0 (*out still filled). Never blocks for long (a mutex). */
int ef_review_judge_poll(EfReviewJudge *j, int pane, EfReviewVerdict *out);
/* Waits until no post is pending or running (tests). 0, or EF_ERR_RANGE on timeout. */
int ef_review_judge_wait(EfReviewJudge *j, int timeout_ms);
/* Judgments run by the worker so far. */
long ef_review_judge_count(const EfReviewJudge *j);

#ifdef __cplusplus
}
#endif
#endif
