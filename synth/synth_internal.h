/* Internal to synth/ (not a public header): helpers shared by the offline and online estimators. */
#ifndef EF_SYNTH_SYNTH_INTERNAL_H
#define EF_SYNTH_SYNTH_INTERNAL_H

#include "trainer/ssdbn.h"

/* The v-stream Gaussians of a model with the products P mu and the linear mixture weights
 * precomputed. */
typedef struct {
    const EfSsdbn *m;
    int S, M, dim, full;
    double *pm;  /* S*M*dim: precision * mean */
    double *pp;  /* S*M*(np+dim), np = dim (diagonal) or dim*dim: each component's precision
                  * then its precision * mean, contiguous for ef_synth_accumulate */
    double *c;   /* S*M: mixture weights */
} EfSynthGauss;

/* Fills g for model m (not copied: must outlive g). 0 or EF_ERR_NOMEM. */
int ef_synth_gauss_init(EfSynthGauss *g, const EfSsdbn *m);
void ef_synth_gauss_free(EfSynthGauss *g);
/* One frame's M-step sums for mixture posteriors r (S*M): prec = sum r P (dim, or dim*dim
 * when full), pm = sum r P mu (dim). */
void ef_synth_accumulate(const EfSynthGauss *g, const double *r, double *prec, double *pm);
/* v = prec^-1 pm (prec and pm are overwritten). 0 or EF_ERR_NUMERIC. */
int ef_synth_frame_solve(const EfSynthGauss *g, double *prec, double *pm, double *v);

/* The transitions of a composite of n chains (synth/segment.h): N states, chain c holding
 * states first[c] .. first[c+1]-1, its head first[c]. Within a chain a state stays, moves up
 * (to the next state of its chain) or down; with n > 1 a head's stay is 0 and it moves to
 * each of the n heads (its own included) with probability hub[c]; with n = 1 there is no hub
 * (hub[0] = 0) and the net is the model's bidirectional chain. A sequence starts in a head,
 * each with probability 1/n, and may end anywhere. */
typedef struct {
    int N, n;
    int *chain;                   /* N */
    int *first;                   /* n + 1 */
    double *stay, *up, *down;     /* N */
    double *hub;                  /* n */
} EfSynthNet;

/* Allocates the arrays of a net of N states and n chains (contents unset). 0 or EF_ERR_NOMEM
 * (then nothing is held). Free with ef_synth_net_free. */
int ef_synth_net_alloc(EfSynthNet *net, int N, int n);
/* Copies src into dst (allocated; free with ef_synth_net_free). 0 or EF_ERR_NOMEM. */
int ef_synth_net_copy(EfSynthNet *dst, const EfSynthNet *src);
void ef_synth_net_free(EfSynthNet *net);
/* Doubles of scratch ef_synth_net_fb needs for T frames. */
size_t ef_synth_net_fb_scratch(const EfSynthNet *net, int T);
/* Forward-backward on the net with frame log emissions ll (T x N, -inf = not allowed), scaled
 * (one exp per state and frame; a log-domain pass when a frame's scale underflows).
 * gamma (T x N, may be NULL: forward only) gets the state posteriors, *logp log p(O).
 * scratch: ef_synth_net_fb_scratch doubles. EF_ERR_RANGE when no path is allowed,
 * EF_ERR_NUMERIC for a NaN or +inf emission. */
int ef_synth_net_fb(const EfSynthNet *net, const double *ll, int T, double *gamma, double *logp, double *scratch);

/* The EM of ef_synth_estimate_ws on a prepared model: m is the model EM runs on (already its
 * static marginal for nbest / posterior, already bidirectional when asked); net (NULL: m's own
 * chain through trainer/ssdbn.h) and allow (T x N flags, NULL: every state; only with a net)
 * restrict it. The arguments are checked by the callers. */
int ef_synth_em_run(EfSynthWork *work, const EfSsdbn *m, const EfSynthNet *net, const unsigned char *allow,
                    const double *ea, int T, const EfSynthOpts *o, double *fap, double *logp_iter, EfSynthInfo *info);

/* The online estimator on model m (its static marginal; owned by the estimator from here on,
 * freed with it and on failure) with the transitions net (copied; NULL: m's own chain).
 * ef_synth_online_args_ok checks the arguments (EF_ERR_RANGE set when it returns 0). */
EfSynthOnline *ef_synth_online_new_net(EfSsdbn *m, const EfSynthNet *net, int lag, int local_iters);
int ef_synth_online_args_ok(const void *m, int lag, int local_iters);

/* A second buffer of the workspace (kept between calls, contents not kept when it grows):
 * bytes for the callers of ef_synth_em_run (segment masks, Viterbi back-pointers). NULL on
 * EF_ERR_NOMEM. */
void *ef_synth_work_aux(EfSynthWork *w, size_t bytes);

#endif
