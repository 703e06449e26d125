/* Internal to trainer/ (not a public header): the SS_DBN model layout and shared helpers. */
#ifndef EF_TRAINER_SSDBN_INTERNAL_H
#define EF_TRAINER_SSDBN_INTERNAL_H

#include <stdio.h>

#include "core/textio.h"
#include "trainer/ssdbn.h"

#define EF_SSDBN_WEIGHT_FLOOR 1e-5   /* mixture weights are floored here and renormalised */
#define EF_SSDBN_LOOP_MIN 1e-6       /* self-loops are kept in [LOOP_MIN, 1 - LOOP_MIN] */
#define EF_SSDBN_ABS_VAR_FLOOR 1e-6  /* absolute variance floor (constant features) */

struct EfSsdbn {
    int S;
    int M[2], D[2], full[2];
    double w[2];
    double *aii;        /* S: stay probability (the last state: 1 - adown[S-1]) */
    double *adown;      /* S: probability of moving back to state i-1 (all 0: the left-to-right chain) */
    int bidir;          /* 1 when some adown > 0 */
    double *logw[2];    /* S*M */
    double *mean[2];    /* S*M*D */
    double *cov[2];     /* S*M*C, C = D or D*D */
    double *prec[2];
    double *chol[2];
    double *linv[2];    /* diag: 1/sd; full: L^{-1} (lower) */
    double *lnorm[2];   /* S*M */
    double *floor[2];   /* D */
    double *mt[2];      /* diag streams: means transposed, D x (S*M), for the vectorised kernel */
    double *it[2];      /* diag streams: 1/sd transposed, D x (S*M) */
    int end_last, deltas;
    char emotion[32];
    char traces[96];    /* how the training (E, A) were made ("fuse=ewe lag=auto"), "" unknown */
};

/* exp(x) for -700 <= x <= 700 (the CALLER clamps) in a form the compiler can vectorise: range
 * reduction by ln 2 and a degree-13 polynomial, error ~2 ulp. Pure C, no -ffast-math. */
static inline double ef_ssdbn_exp(double x)
{
    const double magic = 6755399441055744.0; /* 1.5 * 2^52: rounds to an integer */
    double kd = x * 1.4426950408889634074 + magic;
    double k = kd - magic;
    double r = x - k * 6.93147180369123816490e-01 - k * 1.90821492927058770002e-10;
    double p = 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    /* 2^k from the bits of kd: its low bits hold k (two's complement) */
    unsigned long long kb, mb = 0x4338000000000000ull; /* bits of 1.5 * 2^52 */
    __builtin_memcpy(&kb, &kd, sizeof kb);
    unsigned long long bits = (kb - mb + 1023ull) << 52;
    double scale;
    __builtin_memcpy(&scale, &bits, sizeof scale);
    return p * scale;
}

/* Function multiversioning for the hot kernels (AVX2/FMA where the CPU has it). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(EF_NO_CLONES)
#define EF_SSDBN_HOT __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define EF_SSDBN_HOT
#endif

/* E-step statistics (em.c; written and read by acc_file.c). */
struct EfSsdbnAcc {
    EfSsdbn *m;
    double *occ[2]; /* S*M */
    double *sx[2];  /* S*M*D */
    double *sxx[2]; /* S*M*C (full: upper triangle used, stored as D*D) */
    double *stay;   /* S */
    double *den;    /* S */
    double loglik;
    long frames;
    int seqs, skipped;
};

/* Doubles per covariance of stream k: D*D (full) or D (diagonal). */
static inline size_t ef_ssdbn_csize(const EfSsdbn *m, int k)
{
    return m->full[k] ? (size_t)m->D[k] * m->D[k] : (size_t)m->D[k];
}

/* Zeroed accumulator for m; copy_model: it holds a clone of m (else a->m is NULL and the
 * caller sets it). NULL on no memory. Free with ef_ssdbn_acc_free. */
EfSsdbnAcc *ef_ssdbn_acc_alloc(const EfSsdbn *m, int copy_model);
/* dst += src (accumulators of the same structure m). */
void ef_ssdbn_acc_add_stats(EfSsdbnAcc *dst, const EfSsdbnAcc *src, const EfSsdbn *m);
/* ef_ssdbn_acc_add_seqs without the check of the data (estep.c; the EM loop checks once). */
int ef_ssdbn_estep(EfSsdbnAcc *a, const EfSsdbnSeq *seqs, int n, int threads);
/* The same with the threads' buffers kept between calls (the EM loop's iterations): a context
 * for `threads` threads (NULL on no memory), one E-step into a, free (NULL is fine). */
typedef struct EfEstepCtx EfEstepCtx;
EfEstepCtx *ef_estep_ctx_new(int threads);
int ef_estep_run(EfEstepCtx *c, EfSsdbnAcc *a, const EfSsdbnSeq *seqs, int n);
void ef_estep_ctx_free(EfEstepCtx *c);
/* 0, or EF_ERR_RANGE / EF_ERR_NUMERIC naming the first sequence without data or with a
 * non-finite value. */
int ef_ssdbn_check_finite(const EfSsdbn *m, const EfSsdbnSeq *seqs, int n);
/* Sets Gaussian (k, s, j) after flooring cov (modified); falls back to 10x the floor (with a
 * warning) if it is still not positive definite. */
int ef_ssdbn_set_floored(EfSsdbn *m, int k, int s, int j, const double *mean, double *cov);
/* 1 if s is a valid emotion name ([A-Za-z0-9_.-], at most 31 characters). */
int ef_ssdbn_valid_name(const char *s);

/* Copies every parameter of src into dst (same structure). */
void ef_ssdbn_copy_params(EfSsdbn *dst, const EfSsdbn *src);
/* Model text to a stream / from lines (used by the accumulator file too). */
int ef_ssdbn_print(const EfSsdbn *m, FILE *fp);
int ef_ssdbn_parse_lines(EfLines *r, const char *path, EfSsdbn **out);
int ef_ssdbn_parse_num(const char *s, double *out);

/* One stream's emissions: state_ll (T*S, unweighted), mix_ll (T*S*M incl. log weights, or
 * NULL), resp (T*S*M within-state mixture responsibilities, or NULL). */
void ef_ssdbn_stream_eval(const EfSsdbn *m, int k, const double *x, int T, double *state_ll, double *mix_ll,
                          double *resp);
/* 1: ef_ssdbn_forward_backward_ll always takes the log-domain pass (fb_core + gamma) instead of
 * the scaled one; for the tests and benchmarks that compare the two. Not thread-safe to change
 * while another thread runs inference. */
extern int ef_ssdbn_fb_log_domain;
/* EF_ERR_RANGE naming a sequence too short to end in the last state (T < S, end_last). */
int ef_ssdbn_no_path(const EfSsdbn *m, int T);
/* 0: ef_ssdbn_nbest_ll merges every token (no bound), for the tests and benchmarks that compare
 * the two (not thread-safe to change while nbest runs); ef_ssdbn_nbest_tokens counts the tokens
 * its merges kept (atomically). */
extern int ef_ssdbn_nbest_prune;
extern long ef_ssdbn_nbest_tokens;
/* How many times the scaled pass handed over to the log domain (precision), for tests. */
extern long ef_ssdbn_fb_fallbacks;
/* How many sequences the E-step's 4-state kernel finished with error bounds carried (a cut
 * emission with mass, or a variable gone subnormal; trainer/estep_diag.h), for tests. */
extern long ef_estep_bounded;
/* Log forward/backward into alpha, beta (T*S each; beta may be NULL). Returns 0, EF_ERR_RANGE
 * (no path, zero likelihood) or EF_ERR_NUMERIC (an emission NaN or +inf; -inf is probability 0). */
int ef_ssdbn_fb_core(const EfSsdbn *m, const double *ll, int T, double *alpha, double *beta, double *logp);
/* fb_core's recursions a frame at a time (for a pass over a sequence in blocks; the same
 * instructions as fb_core, so the same bits): the log transition probabilities, alpha of frame
 * 0 from its log emissions l, alpha of a frame from the previous one, log p from the last
 * frame's alpha (EF_ERR_RANGE on zero likelihood), beta of the last frame, beta of frame t from
 * beta of t + 1 and the log emissions l of t + 1. ef_ssdbn_check_emissions: fb_core's test of T
 * frames of log emissions (0 or EF_ERR_NUMERIC). */
typedef struct {
    int S, bidir, end_last;
    double la[EF_SSDBN_MAX_STATES], lb[EF_SSDBN_MAX_STATES], lc[EF_SSDBN_MAX_STATES]; /* stay, up, down */
} EfFbLog;
void ef_ssdbn_fb_log_init(const EfSsdbn *m, EfFbLog *c);
void ef_ssdbn_fb_alpha_first(const EfFbLog *c, const double *l, double *a);
void ef_ssdbn_fb_alpha_step(const EfFbLog *c, const double *ap, const double *l, double *a);
int ef_ssdbn_fb_logp(const EfFbLog *c, const double *aT, double *logp);
void ef_ssdbn_fb_beta_last(const EfFbLog *c, double *b);
void ef_ssdbn_fb_beta_step(const EfFbLog *c, const double *bn, const double *l, double *b);
int ef_ssdbn_check_emissions(const double *ll, int T, int S);
/* ef_ssdbn_emission_loglik evaluates its second stream this many frames at a time. */
#define EF_SSDBN_LL_BLOCK 1024
/* The scaled forward-backward (infer.c, its comment has the rules): from log emissions ll, or
 * from emissions E relative to exp(off[t]) with cut_err the bound of a cut (0) one; gamma (or
 * NULL: log p only), stay (or NULL) += the stay posteriors sum_t xi_t(i, i). Returns 0, 1 (an
 * underflow could matter: use the log domain) or an error (no allowed path; NaN/+inf in ll). */
int ef_ssdbn_fb_scaled(const EfSsdbn *m, const double *ll, const double *E, const double *off, double cut_err, int T,
                       double *gamma, double *stay, double *logp, double *work);
/* The scaled forward-backward of the 4-state left-to-right chain, its states in one vector
 * (trainer/estep_diag.h, the build for this CPU): emissions E (T x 4) relative to exp(off_t),
 * offs = sum_t off_t, cut_err the bound of a cut (0) emission; gamma (T x 4, required) the
 * posteriors, stay (or NULL) += the stay posteriors, log p; work 5T doubles. The same rules as
 * ef_ssdbn_fb_scaled: 0, or 1 (hand over to the log domain). */
int ef_estep_fb4(const EfSsdbn *m, const double *E, double offs, double cut_err, int T, double *gamma, double *stay,
                 double *logp, double *work);
/* State posteriors from log alpha/beta, normalised per frame (exact sum 1 even when rounding
 * over 1e5 frames moves alpha+beta-logp); lnorm[t] (may be NULL) = log sum_s alpha+beta,
 * log p(O) up to rounding. gamma may alias neither alpha nor beta. */
void ef_ssdbn_gamma(int S, int T, const double *alpha, const double *beta, double *gamma, double *lnorm);

#endif
