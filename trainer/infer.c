/* SS_DBN inference kernels: emissions, log-domain forward-backward, Viterbi, mixture posteriors
 * (N-best paths: nbest.c). Plain arrays in, caller-owned arrays out; no I/O. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "trainer/ssdbn_internal.h"

static inline double lae(double a, double b)
{
    if (a < b) {
        double t = a;
        a = b;
        b = t;
    }
    if (b == -INFINITY) return a;
    return a + log1p(exp(b - a));
}

/* log(e^a + e^b + e^c) with one log (the chain that goes back has three predecessors). */
static inline double lae3(double a, double b, double c)
{
    double mx = a > b ? a : b;
    if (c > mx) mx = c;
    if (mx == -INFINITY) return mx;
    /* the largest term is exp(0) = 1: two exponentials for the other two */
    double s = 1.0, d;
    int skipped = 0;
    if ((d = a - mx) > -700.0 && (d < 0 || skipped++)) s += ef_ssdbn_exp(d);
    if ((d = b - mx) > -700.0 && (d < 0 || skipped++)) s += ef_ssdbn_exp(d);
    if ((d = c - mx) > -700.0 && (d < 0 || skipped++)) s += ef_ssdbn_exp(d);
    return mx + log(s);
}


/* q[g] = sum_d ((x_d - mu_dg) * iv_dg)^2 for NG = 8 or 16 Gaussians of the transposed layout
 * (row stride G) in 8-lane vectors whose sums stay in registers over d (the loop over a run-time
 * G stored and reloaded each sum per dimension: a chain through memory); the same operations in
 * the same order as diag_quad_n, so the same bits. */
typedef double EfV8d __attribute__((vector_size(64)));
static inline __attribute__((always_inline)) void diag_quad(const double *restrict xt, const double *restrict mt,
                                                            const double *restrict it, int D, int G, const int NG,
                                                            double *restrict q)
{
    EfV8d a0 = {0}, a1 = {0};
    for (int d = 0; d < D; d++) {
        const EfV8d xd = {xt[d], xt[d], xt[d], xt[d], xt[d], xt[d], xt[d], xt[d]};
        const double *mu = mt + (size_t)d * G, *iv = it + (size_t)d * G;
        EfV8d m0, i0;
        __builtin_memcpy(&m0, mu, sizeof m0);
        __builtin_memcpy(&i0, iv, sizeof i0);
        const EfV8d z0 = (xd - m0) * i0;
        a0 += z0 * z0;
        if (NG == 16) {
            EfV8d m1, i1;
            __builtin_memcpy(&m1, mu + 8, sizeof m1);
            __builtin_memcpy(&i1, iv + 8, sizeof i1);
            const EfV8d z1 = (xd - m1) * i1;
            a1 += z1 * z1;
        }
    }
    __builtin_memcpy(q, &a0, sizeof a0);
    if (NG == 16) __builtin_memcpy(q + 8, &a1, sizeof a1);
}

/* diag_quad for any n Gaussians (the sums in memory) */
static inline __attribute__((always_inline)) void diag_quad_n(const double *restrict xt, const double *restrict mt,
                                                              const double *restrict it, int D, int G, int n,
                                                              double *restrict q)
{
    for (int g = 0; g < n; g++) q[g] = 0.0;
    for (int d = 0; d < D; d++) {
        const double xd = xt[d];
        const double *mu = mt + (size_t)d * G, *iv = it + (size_t)d * G;
        for (int g = 0; g < n; g++) {
            const double z = (xd - mu[g]) * iv[g];
            q[g] += z * z;
        }
    }
}

EF_SSDBN_HOT void ef_ssdbn_stream_eval(const EfSsdbn *m, int k, const double *x, int T, double *state_ll, double *mix_ll,
                          double *resp)
{
    const int S = m->S, M = m->M[k], D = m->D[k], G = S * M;
    const double *mean = m->mean[k], *li = m->linv[k];
    double cst[EF_SSDBN_MAX_STATES * EF_SSDBN_MAX_MIX];
    double q[EF_SSDBN_MAX_STATES * EF_SSDBN_MAX_MIX];
    for (int g = 0; g < G; g++) cst[g] = m->logw[k][g] + m->lnorm[k][g];
    for (int t = 0; t < T; t++) {
        const double *xt = x + (size_t)t * D;
        if (!m->full[k]) {
            /* all S*M Gaussians at once over the transposed layout: vectorises over g, the sums
             * in registers for 8 or 16 Gaussians (the default model's 4 x 4) */
            const double *mt = m->mt[k], *it = m->it[k];
            if (G == 16)
                diag_quad(xt, mt, it, D, G, 16, q);
            else if (G == 8)
                diag_quad(xt, mt, it, D, G, 8, q);
            else {
                int g0 = 0;
                for (; g0 + 8 <= G; g0 += 8) diag_quad(xt, mt + g0, it + g0, D, G, 8, q + g0);
                if (g0 < G) diag_quad_n(xt, mt + g0, it + g0, D, G, G - g0, q + g0);
            }
        } else {
            for (int g = 0; g < G; g++) {
                const double *mu = mean + (size_t)g * D;
                const double *L = li + (size_t)g * D * D;
                double y[EF_SSDBN_MAX_DIM], qq = 0;
                for (int d = 0; d < D; d++) y[d] = xt[d] - mu[d];
                for (int i = 0; i < D; i++) {
                    const double *row = L + (size_t)i * D;
                    double z = 0;
                    for (int c = 0; c <= i; c++) z += row[c] * y[c];
                    qq += z * z;
                }
                q[g] = qq;
            }
        }
        for (int g = 0; g < G; g++) q[g] = cst[g] - 0.5 * q[g];
        double *r = resp ? resp + (size_t)t * G : NULL;
        if (M == 1) {
            for (int s = 0; s < S; s++) state_ll[(size_t)t * S + s] = q[s];
            if (r)
                for (int s = 0; s < S; s++) r[s] = 1.0;
        } else {
            double mx[EF_SSDBN_MAX_STATES], e[EF_SSDBN_MAX_STATES * EF_SSDBN_MAX_MIX];
            for (int s = 0; s < S; s++) {
                double v = q[s * M];
                for (int j = 1; j < M; j++) v = q[s * M + j] > v ? q[s * M + j] : v;
                mx[s] = v;
                for (int j = 0; j < M; j++) {
                    double d = q[s * M + j] - v;
                    e[s * M + j] = d > -700.0 ? d : -700.0;
                }
            }
            for (int g = 0; g < G; g++) e[g] = ef_ssdbn_exp(e[g]); /* >= exp(-700); one vector loop */
            for (int s = 0; s < S; s++) {
                double sum = 0;
                for (int j = 0; j < M; j++) sum += e[s * M + j];
                state_ll[(size_t)t * S + s] = mx[s] + log(sum);
                if (r) {
                    double inv = 1.0 / sum;
                    for (int j = 0; j < M; j++) r[s * M + j] = e[s * M + j] * inv;
                }
            }
        }
        if (mix_ll) memcpy(mix_ll + (size_t)t * G, q, (size_t)G * sizeof(double));
    }
}

int ef_ssdbn_stream_loglik(const EfSsdbn *m, int stream, const double *x, int T, double *out_state_ll,
                           double *out_mix_ll)
{
    if (!m || (stream != 0 && stream != 1) || T < 1 || !x || !out_state_ll)
        return ef_error_set(EF_ERR_RANGE, "ssdbn: stream_loglik: bad arguments (stream %d, T %d)", stream, T);
    ef_ssdbn_stream_eval(m, stream, x, T, out_state_ll, out_mix_ll, NULL);
    return 0;
}

int ef_ssdbn_stream_resp(const EfSsdbn *m, int stream, const double *x, int T, double *out_state_ll, double *out_resp)
{
    if (!m || (stream != 0 && stream != 1) || T < 1 || !x || !out_state_ll || !out_resp)
        return ef_error_set(EF_ERR_RANGE, "ssdbn: stream_resp: bad arguments (stream %d, T %d)", stream, T);
    ef_ssdbn_stream_eval(m, stream, x, T, out_state_ll, NULL, out_resp);
    return 0;
}

int ef_ssdbn_emission_loglik(const EfSsdbn *m, const double *xe, const double *xv, int T, int use, double *ll)
{
    if (!m || T < 1 || !ll || use < 1 || use > 3 || ((use & 1) && !xe) || ((use & 2) && !xv))
        return ef_error_set(EF_ERR_RANGE, "ssdbn: emission_loglik: bad arguments (use %d, T %d)", use, T);
    const int S = m->S;
    size_t n = (size_t)T * S;
    /* the second stream a block of frames at a time (a long sequence's scratch stays small:
     * init's Viterbi rounds hold one sequence's ll beside the data) */
    const int B = T < EF_SSDBN_LL_BLOCK ? T : EF_SSDBN_LL_BLOCK;
    double *tmp = NULL;
    if (use == 3) {
        tmp = ef_malloc_array((size_t)B * S, sizeof(double));
        if (!tmp) return EF_ERR_NOMEM;
    }
    int first = (use & 1) ? 0 : 1;
    ef_ssdbn_stream_eval(m, first, first ? xv : xe, T, ll, NULL, NULL);
    double w0 = m->w[first];
    for (size_t i = 0; i < n; i++) ll[i] *= w0;
    if (use == 3) {
        const double w1 = m->w[1];
        const int Dv = m->D[1];
        for (int t0 = 0; t0 < T; t0 += B) {
            const int nb = T - t0 < B ? T - t0 : B;
            ef_ssdbn_stream_eval(m, 1, xv + (size_t)t0 * Dv, nb, tmp, NULL, NULL);
            double *l = ll + (size_t)t0 * S;
            for (size_t i = 0; i < (size_t)nb * S; i++) l[i] += w1 * tmp[i];
        }
        free(tmp);
    }
    return 0;
}

int ef_ssdbn_no_path(const EfSsdbn *m, int T)
{
    return ef_error_set(EF_ERR_RANGE,
                        "ssdbn: a sequence of %d frames cannot end in the last of %d states (shorter than the model)",
                        T, m->S);
}

/* The one rule of both forward-backward passes (the log-domain fb_core and the scaled
 * ef_ssdbn_fb_scaled) for a frame log emission that is not finite: -inf is an emission of probability 0
 * (the state cannot explain the frame; a frame no state explains is a zero likelihood), while
 * NaN or +inf is a bug upstream (NaN data, a broken model) and refused with EF_ERR_NUMERIC
 * naming the frame and state. Refusing is the safe choice: before this rule the scaled pass
 * took a NaN beside a finite maximum as probability 0 and went on, and the log-domain pass
 * spread it through alpha into a NaN log p ("zero likelihood"), so the same sequence gave a
 * posterior or an error depending on which pass ran. */
static int check_emissions(const double *ll, int T, int S)
{
    const size_t n = (size_t)T * S;
    for (size_t i = 0; i < n; i++)
        if (isnan(ll[i]) || ll[i] == INFINITY)
            return ef_error_set(EF_ERR_NUMERIC, "ssdbn: the emission log-likelihood of frame %zu, state %zu is %s",
                                i / (size_t)S, i % (size_t)S, isnan(ll[i]) ? "NaN" : "+inf");
    return 0;
}

int ef_ssdbn_check_emissions(const double *ll, int T, int S) { return check_emissions(ll, T, S); }

void ef_ssdbn_fb_log_init(const EfSsdbn *m, EfFbLog *c)
{
    const int S = m->S;
    c->S = S;
    c->bidir = m->bidir;
    c->end_last = m->end_last;
    for (int i = 0; i < S; i++) {
        c->la[i] = (i == S - 1) ? 0.0 : log(m->aii[i]);
        c->lb[i] = (i == S - 1) ? -INFINITY : log1p(-m->aii[i]);
        c->lc[i] = -INFINITY;
    }
    if (m->bidir) /* log down probability (the chain that goes back) */
        for (int i = 0; i < S; i++) {
            c->la[i] = log(m->aii[i]);
            c->lb[i] = i == S - 1 ? -INFINITY : log(1.0 - m->aii[i] - m->adown[i]);
            c->lc[i] = m->adown[i] > 0 ? log(m->adown[i]) : -INFINITY;
        }
}

/* The steps are functions of their own (not inlined into a caller), so that every caller
 * (fb_core, the E-step's blocked pass) runs the same instructions: the same bits. */
__attribute__((noinline)) void ef_ssdbn_fb_alpha_first(const EfFbLog *c, const double *l, double *a)
{
    for (int j = 0; j < c->S; j++) a[j] = -INFINITY;
    a[0] = l[0];
}

__attribute__((noinline)) void ef_ssdbn_fb_alpha_step(const EfFbLog *c, const double *ap, const double *l, double *a)
{
    const int S = c->S;
    const double *la = c->la, *lb = c->lb, *lc = c->lc;
    if (c->bidir) {
        for (int j = 0; j < S; j++)
            a[j] = lae3(ap[j] + la[j], j > 0 ? ap[j - 1] + lb[j - 1] : -INFINITY,
                        j < S - 1 ? ap[j + 1] + lc[j + 1] : -INFINITY) + l[j];
        return;
    }
    a[0] = ap[0] + la[0] + l[0];
    for (int j = 1; j < S; j++) a[j] = lae(ap[j] + la[j], ap[j - 1] + lb[j - 1]) + l[j];
}

__attribute__((noinline)) int ef_ssdbn_fb_logp(const EfFbLog *c, const double *aT, double *logp)
{
    double lp;
    if (c->end_last)
        lp = aT[c->S - 1];
    else {
        lp = -INFINITY;
        for (int j = 0; j < c->S; j++) lp = lae(lp, aT[j]);
    }
    if (!(lp > -INFINITY) || isnan(lp))
        return ef_error_set(EF_ERR_RANGE, "ssdbn: the sequence has zero likelihood under the model");
    *logp = lp;
    return 0;
}

__attribute__((noinline)) void ef_ssdbn_fb_beta_last(const EfFbLog *c, double *b)
{
    for (int j = 0; j < c->S; j++) b[j] = (!c->end_last || j == c->S - 1) ? 0.0 : -INFINITY;
}

__attribute__((noinline)) void ef_ssdbn_fb_beta_step(const EfFbLog *c, const double *bn, const double *l, double *b)
{
    const int S = c->S;
    const double *la = c->la, *lb = c->lb, *lc = c->lc;
    if (c->bidir) {
        for (int i = 0; i < S; i++)
            b[i] = lae3(la[i] + l[i] + bn[i], i < S - 1 ? lb[i] + l[i + 1] + bn[i + 1] : -INFINITY,
                        i > 0 ? lc[i] + l[i - 1] + bn[i - 1] : -INFINITY);
        return;
    }
    b[S - 1] = la[S - 1] + l[S - 1] + bn[S - 1];
    for (int i = 0; i < S - 1; i++) b[i] = lae(la[i] + l[i] + bn[i], lb[i] + l[i + 1] + bn[i + 1]);
}

int ef_ssdbn_fb_core(const EfSsdbn *m, const double *ll, int T, double *alpha, double *beta, double *logp)
{
    const int S = m->S;
    if (T < 1) return ef_error_set(EF_ERR_RANGE, "ssdbn: empty sequence");
    const int bad = check_emissions(ll, T, S);
    if (bad) return bad;
    if (m->end_last && T < S) return ef_ssdbn_no_path(m, T);
    EfFbLog c;
    ef_ssdbn_fb_log_init(m, &c);
    ef_ssdbn_fb_alpha_first(&c, ll, alpha);
    for (int t = 1; t < T; t++)
        ef_ssdbn_fb_alpha_step(&c, alpha + (size_t)(t - 1) * S, ll + (size_t)t * S, alpha + (size_t)t * S);
    double lp;
    const int rc = ef_ssdbn_fb_logp(&c, alpha + (size_t)(T - 1) * S, &lp);
    if (rc) return rc;
    if (logp) *logp = lp;
    if (!beta) return 0;
    ef_ssdbn_fb_beta_last(&c, beta + (size_t)(T - 1) * S);
    for (int t = T - 2; t >= 0; t--)
        ef_ssdbn_fb_beta_step(&c, beta + (size_t)(t + 1) * S, ll + (size_t)(t + 1) * S, beta + (size_t)t * S);
    return 0;
}

void ef_ssdbn_gamma(int S, int T, const double *alpha, const double *beta, double *gamma, double *lnorm)
{
    for (int t = 0; t < T; t++) {
        const double *a = alpha + (size_t)t * S, *b = beta + (size_t)t * S;
        double *g = gamma + (size_t)t * S;
        double mx = -INFINITY;
        for (int s = 0; s < S; s++) {
            g[s] = a[s] + b[s];
            if (g[s] > mx) mx = g[s];
        }
        double sum = 0;
        for (int s = 0; s < S; s++) {
            double v = g[s] - mx;
            g[s] = v > -700.0 ? ef_ssdbn_exp(v) : 0.0; /* exp(-700) ~ 1e-304: negligible */
            sum += g[s];
        }
        double inv = 1.0 / sum;
        for (int s = 0; s < S; s++) g[s] *= inv;
        if (lnorm) lnorm[t] = mx + log(sum);
    }
}

/* The transition probabilities of the banded chain: stay[i] (i -> i), up[i] (i -> i+1),
 * down[i] (i -> i-1); the same numbers fb_core takes the logs of. */
static void chain_probs(const EfSsdbn *m, double *stay, double *up, double *down)
{
    const int S = m->S;
    for (int i = 0; i < S; i++) {
        if (m->bidir) {
            stay[i] = m->aii[i];
            up[i] = i == S - 1 ? 0.0 : 1.0 - m->aii[i] - m->adown[i];
            down[i] = m->adown[i] > 0 ? m->adown[i] : 0.0;
        } else {
            stay[i] = i == S - 1 ? 1.0 : m->aii[i];
            up[i] = i == S - 1 ? 0.0 : 1.0 - m->aii[i]; /* fb_core: log1p(-a) */
            down[i] = 0.0;
        }
    }
}

int ef_ssdbn_fb_log_domain = 0;
long ef_ssdbn_fb_fallbacks = 0;

/* Scaled (probability-domain) forward-backward on the banded chain (Rabiner's scaling): per
 * frame the emissions are e_t = exp(ll_t - max_s ll_t) (cut to 0 below exp(-700)) and the
 * forward variables are normalised to sum 1 (scale c_t); the backward variables use the same
 * scale factors. One exp per state and frame and one log per frame, where the log-domain pass
 * (fb_core) spends one log and one or two exps per state, frame and pass.
 * What the log domain never loses, this pass can: a variable cut to 0 or gone subnormal
 * (a state the data has left far behind) that later grows back (the data returns to it, or a
 * forced end needs it). So every variable carries a bound on its absolute error beyond the
 * ordinary rounding — from the cut (<= 1e-304 of its mass) and from subnormals (<= 5e-324 per
 * operation) — propagated through the same sums and scalings. The pass returns 1 (the caller
 * then runs the log-domain pass) when a bound could matter: the error of a scale factor above
 * 1e-17 of it (log p off by more than 1e-17 per frame), of the forced end's variable above
 * 1e-17 of it, of a frame's unnormalised posteriors above 1e-16 of their sum, or a backward
 * variable above 1e250. So the result never rests on an underflow.
 * The error of a scale factor c_t is not carried into alpha_t: it scales every state of frame t
 * alike, and a common factor cancels in alpha_{t+1} (normalised again), in every posterior
 * (normalised per frame, the backward pass using the same c_t) and enters log p once, through
 * c_t itself (checked above). Carrying it made the bounds double every frame (a handover after
 * ~1000 frames of any sequence).
 * gamma may be NULL (log p only: a forward pass without storage).
 * The emissions come as log emissions ll (T x S), or already as probabilities relative to a
 * per-frame offset: E (T x S) with off (T), ll_t(j) = log E_t(j) + off_t, an E of 0 standing for
 * a cut emission of at most cut_err (relative to exp(off_t)); the EM's E-step computes them so
 * without a log per state (trainer/estep.c). stay (may be NULL; needs gamma) accumulates
 * sum_t xi_t(i, i), the posterior of staying in state i from frame t to t+1, each term covered
 * by the bound of frame t (it is a part of alpha_t(i) beta_t(i)).
 * work: 2*T*S + T doubles (ll) or T*S + T (E) when gamma is set. Returns 0, 1 (use the log
 * domain) or an error (no allowed path). */
#define FB_MAX_BETA 1e250
#define FB_CUT_ERR 1e-304  /* exp(-700) = 9.86e-305 bounds what the cut drops */
#define FB_SUB_ERR 5e-324  /* the spacing of subnormals */
#define FB_DBL_MIN 2.2250738585072014e-308
/* The body of ef_ssdbn_fb_scaled for S states (a compile-time constant for the default model,
 * so the state loops unroll) on a chain that goes back (bidir) or not. The state loops are
 * branch-free over arrays padded by one 0 on each side (an added 0 changes no sum). */
static inline __attribute__((always_inline)) int fb_scaled_n(const EfSsdbn *m, const double *ll, const double *Ein,
                                                             const double *off, double cut_err, int T, double *gamma,
                                                             double *stay_acc, double *logp, double *work, const int S,
                                                             const int bidir)
{
    double stay[EF_SSDBN_MAX_STATES], up[EF_SSDBN_MAX_STATES], down[EF_SSDBN_MAX_STATES];
    double inu[EF_SSDBN_MAX_STATES], ind[EF_SSDBN_MAX_STATES]; /* into j: from j-1 (up), from j+1 (down) */
    double curp[EF_SSDBN_MAX_STATES + 2] = {0}, eap[EF_SSDBN_MAX_STATES + 2] = {0}; /* alpha, bound; padded */
    double nxt[EF_SSDBN_MAX_STATES], et[EF_SSDBN_MAX_STATES], en[EF_SSDBN_MAX_STATES];
    double *cur = curp + 1, *ea = eap + 1;
    if (m->end_last && T < S) return ef_ssdbn_no_path(m, T);
    if (ll) {
        const int bad = check_emissions(ll, T, S); /* NaN / +inf: refused as fb_core refuses them */
        if (bad) return bad;
    }
    const double cut = ll ? FB_CUT_ERR : cut_err;
    chain_probs(m, stay, up, down);
    for (int j = 0; j < S; j++) {
        inu[j] = j > 0 ? up[j - 1] : 0.0;
        ind[j] = j < S - 1 ? down[j + 1] : 0.0;
    }
    double *Ew = gamma && ll ? work : NULL;                          /* T x S scaled emissions, from ll */
    const double *E = Ein ? Ein : Ew;
    double *EA = gamma ? work + (size_t)(ll ? T : 0) * S : NULL;      /* T x S error bounds of alpha */
    double *cs = gamma ? work + (size_t)(ll ? 2 : 1) * T * S : NULL;  /* T: the scale factors */
    /* log p = sum_t (log c_t + off_t): the c_t are multiplied while the product stays within
     * 2^+-500 and a log is taken only when it would leave that range (one log per sequence,
     * in practice) */
    double lp = 0.0, prod = 1.0, offs = 0.0;
    for (int t = 0; t < T; t++) {
        double mx;
        const double *e;
        if (Ein) {
            mx = off[t];
            e = Ein + (size_t)t * S;
        } else {
            const double *l = ll + (size_t)t * S;
            mx = l[0];
            for (int j = 1; j < S; j++) mx = l[j] > mx ? l[j] : mx;
            double *ew = Ew ? Ew + (size_t)t * S : et;
            for (int j = 0; j < S; j++) {
                const double d = l[j] - mx;
                ew[j] = d > -700.0 ? ef_ssdbn_exp(d) : 0.0;
            }
            e = ew;
        }
        if (!isfinite(mx)) return 1;
        if (t == 0) {
            for (int j = 0; j < S; j++) nxt[j] = en[j] = 0.0;
            nxt[0] = e[0];
        } else {
            for (int j = 0; j < S; j++) {
                double v = cur[j] * stay[j] + cur[j - 1] * inu[j], w = ea[j] * stay[j] + ea[j - 1] * inu[j];
                if (bidir) v += cur[j + 1] * ind[j], w += ea[j + 1] * ind[j];
                nxt[j] = v * e[j];
                en[j] = e[j] > 0 ? w * e[j] : (v + w) * cut;
            }
        }
        double c = 0.0, ec = 0.0;
        for (int j = 0; j < S; j++) c += nxt[j], ec += en[j];
        if (!(c > 0) || !isfinite(c) || !(ec <= 1e-17 * c)) return 1;
        const double inv = 1.0 / c;
        if (c >= 0x1p-500 && c <= 0x1p500 && prod >= 0x1p-500 && prod <= 0x1p500)
            prod *= c;
        else {
            lp += log(prod);
            prod = c;
        }
        offs += mx;
        if (cs) cs[t] = c;
        for (int j = 0; j < S; j++) {
            cur[j] = nxt[j] * inv;
            ea[j] = en[j] * inv + (cur[j] < FB_DBL_MIN ? FB_SUB_ERR : 0.0);
        }
        if (gamma) {
            memcpy(gamma + (size_t)t * S, cur, (size_t)S * sizeof *cur);
            memcpy(EA + (size_t)t * S, ea, (size_t)S * sizeof *ea);
        }
    }
    lp += log(prod) + offs;
    if (m->end_last) {
        const double K = cur[S - 1];
        if (!(K > 0) || !(ea[S - 1] <= 1e-17 * K)) return 1;
        lp += log(K);
    }
    if (!isfinite(lp)) return 1;
    if (logp) *logp = lp;
    if (!gamma) return 0;
    /* backward: beta_t(i) = sum_j a_ij e_{t+1}(j) beta_{t+1}(j) / c_{t+1}, with its error bound;
     * gamma_t = alpha_t .* beta_t normalised per frame (in place over alpha); the stay term of
     * frame t is alpha_t(i) a_ii e_{t+1}(i) beta_{t+1}(i) / c_{t+1}, normalised as gamma_t */
    double b[EF_SSDBN_MAX_STATES], eb[EF_SSDBN_MAX_STATES];
    double fp[EF_SSDBN_MAX_STATES + 2] = {0}, efp[EF_SSDBN_MAX_STATES + 2] = {0};
    double *f = fp + 1, *ef = efp + 1;
    double xs[EF_SSDBN_MAX_STATES] = {0}, xacc[EF_SSDBN_MAX_STATES];
    for (int i = 0; i < S; i++) {
        b[i] = !m->end_last || i == S - 1 ? 1.0 : 0.0;
        eb[i] = 0.0;
        xacc[i] = 0.0;
    }
    for (int t = T - 1; t >= 0; t--) {
        double *g = gamma + (size_t)t * S, sum = 0.0, err = 0.0;
        if (t < T - 1) {
            const double *e = E + (size_t)(t + 1) * S;
            const double inv = 1.0 / cs[t + 1];
            for (int j = 0; j < S; j++) {
                f[j] = e[j] * b[j];
                ef[j] = e[j] > 0 ? e[j] * eb[j] : (b[j] + eb[j]) * cut;
            }
            double bmax = 0.0;
            for (int i = 0; i < S; i++) { /* up[S-1] = 0; down[0] = 0 */
                double v = stay[i] * f[i] + up[i] * f[i + 1], w = stay[i] * ef[i] + up[i] * ef[i + 1];
                if (bidir) v += down[i] * f[i - 1], w += down[i] * ef[i - 1];
                b[i] = v * inv;
                eb[i] = w * inv + (b[i] < FB_DBL_MIN ? FB_SUB_ERR : 0.0);
                bmax = b[i] > bmax ? b[i] : bmax;
            }
            if (!(bmax <= FB_MAX_BETA)) return 1;
            if (stay_acc)
                for (int i = 0; i < S; i++) xs[i] = g[i] * stay[i] * f[i] * inv;
        }
        const double *ga = EA + (size_t)t * S;
        for (int i = 0; i < S; i++) {
            err += ga[i] * b[i] + g[i] * eb[i];
            g[i] *= b[i];
            sum += g[i];
        }
        if (!(sum > 0) || !isfinite(sum) || !(err <= 1e-16 * sum)) return 1;
        const double inv = 1.0 / sum;
        for (int i = 0; i < S; i++) g[i] *= inv;
        if (stay_acc && t < T - 1)
            for (int i = 0; i < S; i++) xacc[i] += xs[i] * inv;
    }
    if (stay_acc)
        for (int i = 0; i < S; i++) stay_acc[i] += xacc[i];
    return 0;
}

EF_SSDBN_HOT int ef_ssdbn_fb_scaled(const EfSsdbn *m, const double *ll, const double *Ein, const double *off,
                                    double cut_err, int T, double *gamma, double *stay_acc, double *logp, double *work)
{
    if (m->S == 4 && ll && gamma && (m->bidir || T >= 4)) {
        /* the default model's posteriors (either chain): the E-step's vectorised chain
         * (estep_diag.h) on the emissions relative to each frame's largest */
        const int bad = check_emissions(ll, T, 4);
        if (bad) return bad;
        double offs = 0.0, *E = work;
        for (int t = 0; t < T; t++) {
            const double *l = ll + (size_t)t * 4;
            double mx = l[0] > l[1] ? l[0] : l[1], m2 = l[2] > l[3] ? l[2] : l[3];
            mx = mx > m2 ? mx : m2;
            if (!isfinite(mx)) return 1;
            offs += mx;
            for (int j = 0; j < 4; j++) {
                const double d = l[j] - mx;
                E[(size_t)t * 4 + j] = d > -700.0 ? ef_ssdbn_exp(d) : 0.0;
            }
        }
        return ef_estep_fb4(m, E, offs, FB_CUT_ERR, T, gamma, stay_acc, logp, work + (size_t)T * 4);
    }
    if (m->S == 4 && !m->bidir) /* the default model */
        return fb_scaled_n(m, ll, Ein, off, cut_err, T, gamma, stay_acc, logp, work, 4, 0);
    if (!m->bidir) return fb_scaled_n(m, ll, Ein, off, cut_err, T, gamma, stay_acc, logp, work, m->S, 0);
    return fb_scaled_n(m, ll, Ein, off, cut_err, T, gamma, stay_acc, logp, work, m->S, 1);
}

int ef_ssdbn_forward_backward_ll(const EfSsdbn *m, const double *ll, int T, double *gamma, double *logp)
{
    if (!m || !ll || T < 1) return ef_error_set(EF_ERR_RANGE, "ssdbn: forward_backward: bad arguments (T %d)", T);
    const int S = m->S;
    size_t n = (size_t)T * S;
    double *alpha = NULL, *beta = NULL;
    int rc = 0;
    double lp = 0;
    if (!ef_ssdbn_fb_log_domain) {
        double *w = gamma ? ef_malloc_array(2 * n + (size_t)T, sizeof(double)) : NULL;
        if (gamma && !w) return EF_ERR_NOMEM;
        rc = ef_ssdbn_fb_scaled(m, ll, NULL, NULL, 0.0, T, gamma, NULL, logp, w);
        free(w);
        if (rc != 1) return rc;
        rc = 0;
        __atomic_add_fetch(&ef_ssdbn_fb_fallbacks, 1, __ATOMIC_RELAXED);
    }
    alpha = ef_malloc_array(n, sizeof(double));
    beta = gamma ? ef_malloc_array(n, sizeof(double)) : NULL;
    if (!alpha || (gamma && !beta)) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    if ((rc = ef_ssdbn_fb_core(m, ll, T, alpha, beta, &lp))) goto done;
    if (gamma) ef_ssdbn_gamma(S, T, alpha, beta, gamma, NULL);
    if (logp) *logp = lp;
done:
    free(alpha);
    free(beta);
    return rc;
}

int ef_ssdbn_posteriors(const EfSsdbn *m, const double *xe, const double *xv, int T, int use, double *gamma,
                        double *logp)
{
    if (!m || T < 1) return ef_error_set(EF_ERR_RANGE, "ssdbn: posteriors: bad arguments (T %d)", T);
    double *ll = ef_malloc_array((size_t)T * m->S, sizeof(double));
    if (!ll) return EF_ERR_NOMEM;
    int rc = ef_ssdbn_emission_loglik(m, xe, xv, T, use, ll);
    if (!rc) rc = ef_ssdbn_forward_backward_ll(m, ll, T, gamma, logp);
    free(ll);
    return rc;
}

int ef_ssdbn_loglik(const EfSsdbn *m, const double *xe, const double *xv, int T, int use, double *logp)
{
    return ef_ssdbn_posteriors(m, xe, xv, T, use, NULL, logp);
}

/* The end of a Viterbi pass over the final scores cur: the best final state into *best (the
 * last state when the model must end there) and its score into *score (if not NULL).
 * EF_ERR_RANGE when no path has a finite likelihood. */
static int viterbi_end(const EfSsdbn *m, const double *cur, double *score, int *best)
{
    int b = m->S - 1;
    if (!m->end_last)
        for (int j = m->S - 2; j >= 0; j--)
            if (cur[j] > cur[b]) b = j;
    if (!(cur[b] > -INFINITY)) return ef_error_set(EF_ERR_RANGE, "ssdbn: the sequence has zero likelihood under the model");
    if (score) *score = cur[b];
    *best = b;
    return 0;
}

/* Viterbi on a banded chain: each state is entered by staying (la), from the state below (lb,
 * the move up the chain) or from the state above (lc, the move back, -inf on a left-to-right
 * chain). Ties prefer staying, then the state below (deterministic). */
static int viterbi_band(const EfSsdbn *m, const double *la, const double *lb, const double *lc, const double *ll,
                        int T, int *path, double *score)
{
    const int S = m->S;
    signed char *bp = ef_malloc_array((size_t)T * S, 1);
    if (!bp) return EF_ERR_NOMEM;
    double cur[EF_SSDBN_MAX_STATES], nxt[EF_SSDBN_MAX_STATES];
    for (int j = 0; j < S; j++) cur[j] = -INFINITY;
    cur[0] = ll[0];
    memset(bp, 0, (size_t)S);
    for (int t = 1; t < T; t++) {
        const double *l = ll + (size_t)t * S;
        for (int j = 0; j < S; j++) {
            double best = cur[j] + la[j];
            signed char b = 0;
            double up = j > 0 ? cur[j - 1] + lb[j - 1] : -INFINITY;
            double dn = j < S - 1 ? cur[j + 1] + lc[j + 1] : -INFINITY;
            if (up > best) best = up, b = -1;
            if (dn > best) best = dn, b = 1;
            nxt[j] = best + l[j];
            bp[(size_t)t * S + j] = b;
        }
        memcpy(cur, nxt, (size_t)S * sizeof(double));
    }
    int s = m->S - 1;
    const int rc = viterbi_end(m, cur, score, &s);
    if (rc) {
        free(bp);
        return rc;
    }
    for (int t = T - 1; t >= 0; t--) {
        path[t] = s;
        if (t > 0) s += bp[(size_t)t * S + s];
    }
    free(bp);
    return 0;
}

int ef_ssdbn_viterbi_ll(const EfSsdbn *m, const double *ll, int T, int *path, double *score)
{
    if (!m || !ll || T < 1 || !path) return ef_error_set(EF_ERR_RANGE, "ssdbn: viterbi: bad arguments (T %d)", T);
    const int S = m->S;
    if (!m->bidir && m->end_last && T < S) return ef_ssdbn_no_path(m, T);
    EfFbLog c; /* the log transitions of fb_core (left to right, the last state absorbs; or back too) */
    ef_ssdbn_fb_log_init(m, &c);
    return viterbi_band(m, c.la, c.lb, c.lc, ll, T, path, score);
}

int ef_ssdbn_mix_posteriors(const EfSsdbn *m, int stream, const double *x, int T, const double *gamma, double *out)
{
    if (!m || (stream != 0 && stream != 1) || !x || T < 1 || !gamma || !out)
        return ef_error_set(EF_ERR_RANGE, "ssdbn: mix_posteriors: bad arguments (stream %d, T %d)", stream, T);
    const int S = m->S, M = m->M[stream];
    double *sll = ef_malloc_array((size_t)T * S, sizeof(double));
    if (!sll) return EF_ERR_NOMEM;
    ef_ssdbn_stream_eval(m, stream, x, T, sll, NULL, out);
    for (size_t i = 0; i < (size_t)T * S; i++)
        for (int j = 0; j < M; j++) out[i * M + j] *= gamma[i];
    free(sll);
    return 0;
}
