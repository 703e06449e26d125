/* Internal to trainer/: the diagonal E-step kernel (estep.c's docs: the same statistics as the
 * general path up to rounding), included once per instruction set by estep_diag_v4.c,
 * estep_diag_v3.c and estep_diag_base.c, which define EF_ESTEP_DIAG (the function's name) and
 * are compiled with -march=x86-64-v4 / -march=x86-64-v3 / the default. FMA contraction is on
 * (-ffp-contract=fast) where the instruction set has it. */
#include <math.h>
#include <string.h>
#if defined(__AVX__)
#include <immintrin.h>
#endif

#include "core/error.h"
#include "trainer/estep_internal.h"

#ifndef EF_ESTEP_DIAG
#error "define EF_ESTEP_DIAG (estep_diag_*.c)"
#endif

/* The kernel takes two frames at a time in vectors of 8 doubles (GCC/clang vector extensions:
 * one AVX-512 register in the x86-64-v4 clone, two AVX2 registers in the v3 clone, four SSE2
 * ones otherwise): lanes 0-3 hold frame t, lanes 4-7 frame t + 1. Within a half, a stream's
 * Gaussians are laid out mixture-major with the states in the lanes: vector v = j * nb + b
 * holds mixture j of states 4b..4b+3 (nb = ceil(S / 4)); padding lanes have a finite -1e300
 * constant, so they stay finite and weigh 0. Per-state maxima and sums over the mixtures are
 * then elementwise vector operations, and nothing crosses lanes but the two frames' inputs.
 * (Two mixtures per vector instead of two frames was tried: its half swaps compile poorly with
 * GCC 12; docs/model.md, "EM cost".) */
typedef double vd __attribute__((vector_size(64)));
typedef long long vl __attribute__((vector_size(64)));
typedef unsigned long long vu __attribute__((vector_size(64)));
typedef double vd4 __attribute__((vector_size(32)));
typedef long long vl4 __attribute__((vector_size(32)));
#define VW 8
#define VMAX (EF_SSDBN_MAX_STATES * EF_SSDBN_MAX_MIX / 4) /* vectors of one stream, at most */
#define EF_INLINE static inline __attribute__((always_inline))

/* broadcasts written as shuffles (GCC 12 builds {x, x, ...} lane by lane) */
#if defined(__clang__)
EF_INLINE vd vset(double x) { return __builtin_shufflevector((vd){x}, (vd){x}, 0, 0, 0, 0, 0, 0, 0, 0); }
EF_INLINE vd vpair(double a, double b) { return __builtin_shufflevector((vd){a, b}, (vd){a, b}, 0, 0, 0, 0, 1, 1, 1, 1); }
EF_INLINE vu uset(unsigned long long x) { return __builtin_shufflevector((vu){x}, (vu){x}, 0, 0, 0, 0, 0, 0, 0, 0); }
EF_INLINE vd4 vset4(double x) { return __builtin_shufflevector((vd4){x}, (vd4){x}, 0, 0, 0, 0); }
#define VSHR(v) __builtin_shufflevector((v), (vd4){0}, 4, 0, 1, 2) /* {0, v0, v1, v2} */
#define VSHL(v) __builtin_shufflevector((v), (vd4){0}, 1, 2, 3, 4) /* {v1, v2, v3, 0} */
#else
EF_INLINE vd vset(double x) { return __builtin_shuffle((vd){x}, (vl){0}); }
EF_INLINE vd vpair(double a, double b) { return __builtin_shuffle((vd){a, b}, (vl){0, 0, 0, 0, 1, 1, 1, 1}); }
EF_INLINE vu uset(unsigned long long x) { return __builtin_shuffle((vu){x}, (vl){0}); }
EF_INLINE vd4 vset4(double x) { return __builtin_shuffle((vd4){x}, (vl4){0}); }
#define VSHR(v) __builtin_shuffle((v), (vd4){0}, (vl4){4, 0, 1, 2})
#define VSHL(v) __builtin_shuffle((v), (vd4){0}, (vl4){1, 2, 3, 4})
#endif
/* Selects, maxima and "any lane set": with AVX / AVX-512 one instruction each (the portable
 * forms cost three to eight there), portable elsewhere. vmax(a, b) = a > b ? a : b, as MAXPD. */
#if defined(__AVX512F__) && defined(__AVX512DQ__)
EF_INLINE vd vsel(vl m, vd a, vd b) { return (vd)_mm512_mask_blend_pd(_mm512_movepi64_mask((__m512i)m), (__m512d)b, (__m512d)a); }
EF_INLINE vd vmax(vd a, vd b) { return (vd)_mm512_max_pd((__m512d)a, (__m512d)b); }
#else
EF_INLINE vd vsel(vl m, vd a, vd b) { return (vd)(((vl)a & m) | ((vl)b & ~m)); }
EF_INLINE vd vmax(vd a, vd b) { return vsel(a > b, a, b); }
#endif
EF_INLINE vd vand(vl m, vd a) { return (vd)((vl)a & m); } /* m ? a : 0 */
#if defined(__AVX__)
EF_INLINE vd4 vsel4(vl4 m, vd4 a, vd4 b) { return (vd4)_mm256_blendv_pd((__m256d)b, (__m256d)a, (__m256d)m); }
EF_INLINE int vany(vl4 m) { return _mm256_movemask_pd((__m256d)m) != 0; }
EF_INLINE int vall(vl4 m) { return _mm256_movemask_pd((__m256d)m) == 15; }
#else
EF_INLINE vd4 vsel4(vl4 m, vd4 a, vd4 b) { return (vd4)(((vl4)a & m) | ((vl4)b & ~m)); }
EF_INLINE int vany(vl4 m) { return (m[0] | m[1] | m[2] | m[3]) != 0; }
EF_INLINE int vall(vl4 m) { return (m[0] & m[1] & m[2] & m[3]) != 0; }
#endif

/* ef_ssdbn_exp on 8 lanes (the same operations; with FMA where the clone has it). */
EF_INLINE vd vexp(vd x)
{
    const vd magic = vset(6755399441055744.0);
    vd kd = x * vset(1.4426950408889634074) + magic;
    vd k = kd - magic;
    vd r = x - k * vset(6.93147180369123816490e-01) - k * vset(1.90821492927058770002e-10);
    vd p = vset(1.0 / 6227020800.0);
    p = p * r + vset(1.0 / 479001600.0);
    p = p * r + vset(1.0 / 39916800.0);
    p = p * r + vset(1.0 / 3628800.0);
    p = p * r + vset(1.0 / 362880.0);
    p = p * r + vset(1.0 / 40320.0);
    p = p * r + vset(1.0 / 5040.0);
    p = p * r + vset(1.0 / 720.0);
    p = p * r + vset(1.0 / 120.0);
    p = p * r + vset(1.0 / 24.0);
    p = p * r + vset(1.0 / 6.0);
    p = p * r + vset(0.5);
    p = p * r + vset(1.0);
    p = p * r + vset(1.0);
    vu bits = ((vu)kd - uset(0x4338000000000000ull) + uset(1023ull)) << 52;
    return p * (vd)bits;
}

/* One stream at two frames xa, xb: the within-state responsibilities r (nv vectors) and, per
 * state block, the largest mixture log-likelihood mx and sum_j exp(l_j - mx) (the state
 * log-likelihood is mx + log(sum)): the arithmetic of ef_ssdbn_stream_eval. M, NB and D are
 * compile-time constants for the default model (see diag_stream), so the loops unroll. */
EF_INLINE void diag_stream_n(const EfDiag *dm, int k, const double *xa, const double *xb, vd *r, vd *mx, vd *sum,
                             const int M, const int NB, const int D)
{
    const int nv = M * NB;
    const vd *cst = (const vd *)dm->cst[k];
    vd q[VMAX];
    for (int v = 0; v < nv; v++) q[v] = vset(0.0);
    for (int d = 0; d < D; d++) {
        const vd xd = vpair(xa[d], xb[d]);
        const vd *mu = (const vd *)dm->mu[k] + (size_t)d * nv, *iv = (const vd *)dm->iv[k] + (size_t)d * nv;
        for (int v = 0; v < nv; v++) {
            const vd z = (xd - mu[v]) * iv[v];
            q[v] += z * z;
        }
    }
    for (int v = 0; v < nv; v++) q[v] = cst[v] - vset(0.5) * q[v];
    for (int b = 0; b < NB; b++) {
        vd mv = q[b];
        for (int j = 1; j < M; j++) mv = vmax(q[j * NB + b], mv);
        mx[b] = mv;
        for (int j = 0; j < M; j++) r[j * NB + b] = vexp(vmax(q[j * NB + b] - mv, vset(-700.0)));
        vd s = r[b];
        for (int j = 1; j < M; j++) s += r[j * NB + b];
        sum[b] = s;
        const vd inv = vset(1.0) / s;
        for (int j = 0; j < M; j++) r[j * NB + b] *= inv;
    }
}

EF_INLINE void diag_stream(const EfDiag *dm, int k, const double *xa, const double *xb, vd *r, vd *mx, vd *sum)
{
    if (dm->M[k] == 4 && dm->nb == 1) { /* the default model: 4 states, 4 mixtures */
        if (dm->D[k] == 2)
            diag_stream_n(dm, k, xa, xb, r, mx, sum, 4, 1, 2);
        else if (dm->D[k] == 12)
            diag_stream_n(dm, k, xa, xb, r, mx, sum, 4, 1, 12);
        else
            diag_stream_n(dm, k, xa, xb, r, mx, sum, 4, 1, dm->D[k]);
    } else
        diag_stream_n(dm, k, xa, xb, r, mx, sum, dm->M[k], dm->nb, dm->D[k]);
}

/* Both streams at frames a and b (b may repeat a): responsibilities re, rv and each frame's
 * state emissions Ea, Eb (S each) relative to exp(*oa), exp(*ob). Returns 1 when a frame has
 * no state with a finite emission (the general path decides). */
EF_INLINE int diag_pair(const EfDiag *dm, const double *xea, const double *xeb, const double *xva, const double *xvb,
                        vd *re, vd *rv, double *Ea, double *Eb, double *oa, double *ob)
{
    const int S = dm->S, nb = dm->nb;
    vd mx[2][EF_SSDBN_MAX_STATES / 4], sm[2][EF_SSDBN_MAX_STATES / 4], z[EF_SSDBN_MAX_STATES / 4];
    diag_stream(dm, 0, xea, xeb, re, mx[0], sm[0]);
    diag_stream(dm, 1, xva, xvb, rv, mx[1], sm[1]);
    for (int b = 0; b < nb; b++) {
        if (dm->unit)
            z[b] = mx[0][b] + mx[1][b]; /* the sums multiply E below */
        else
            for (int l = 0; l < VW; l++)
                z[b][l] = dm->w[0] * (mx[0][b][l] + log(sm[0][b][l])) + dm->w[1] * (mx[1][b][l] + log(sm[1][b][l]));
    }
    double o[2] = {-INFINITY, -INFINITY};
    for (int h = 0; h < 2; h++) {
        if (S == 4) {
            const double *zh = (const double *)&z[0] + 4 * h;
            const double p = zh[0] > zh[1] ? zh[0] : zh[1], c = zh[2] > zh[3] ? zh[2] : zh[3];
            o[h] = p > c ? p : c;
        } else
            for (int s = 0; s < S; s++) o[h] = z[s / 4][4 * h + s % 4] > o[h] ? z[s / 4][4 * h + s % 4] : o[h];
        if (!isfinite(o[h])) return 1;
    }
    const vd ov = vpair(o[0], o[1]);
    for (int b = 0; b < nb; b++) {
        const vd d = z[b] - ov; /* -inf: a state that cannot explain the frame */
        vd e = vand(d > vset(-700.0), vexp(vmax(d, vset(-700.0))));
        if (dm->unit) e *= sm[0][b] * sm[1][b];
        if (S == 4) {
            __builtin_memcpy(Ea, &e, 4 * sizeof(double));
            __builtin_memcpy(Eb, (const double *)&e + 4, 4 * sizeof(double));
        } else
            for (int l = 0; l < 4 && b * 4 + l < S; l++) {
                Ea[b * 4 + l] = e[l];
                Eb[b * 4 + l] = e[4 + l];
            }
    }
    *oa = o[0];
    *ob = o[1];
    return 0;
}

/* The state posteriors of frames a and b (NULL: a padding frame, weight 0) in nb vectors. */
EF_INLINE void gamma_pair(const double *ga, const double *gb, int S, int nb, vd *gs)
{
    if (S == 4) {
        __builtin_memcpy(&gs[0], ga, 4 * sizeof(double));
        if (gb)
            __builtin_memcpy((double *)&gs[0] + 4, gb, 4 * sizeof(double));
        else
            for (int l = 4; l < 8; l++) gs[0][l] = 0.0;
        return;
    }
    for (int b = 0; b < nb; b++)
        for (int l = 0; l < 4; l++) {
            const int s = b * 4 + l;
            gs[b][l] = s < S ? ga[s] : 0.0;
            gs[b][4 + l] = s < S && gb ? gb[s] : 0.0;
        }
}

/* p = gamma_s r of a frame pair of one stream, in place over r, 0 below EF_SSDBN_PRUNE (the
 * general path also skips a state with gamma_s below it: the same, as r <= 1). gs: the state
 * posteriors (gamma_pair). */
EF_INLINE void diag_post(const vd *gs, vd *r, const int M, const int NB)
{
    for (int b = 0; b < NB; b++) {
        const vd g = gs[b];
        for (int j = 0; j < M; j++) {
            const vd v = g * r[j * NB + b];
            r[j * NB + b] = vand(v >= vset(EF_SSDBN_PRUNE), v);
        }
    }
}

/* Adds the frame pairs of one stream to the transposed sums (D x nv vectors, each half its
 * frames) from their p (np x NV vectors; a padding frame has p = 0): one dimension at a time
 * over all pairs, the sums in registers (no store per frame). x: T frames of D. */
EF_INLINE void diag_acc_n(const vd *p, const double *x, int T, vd *occ, vd *sx, vd *sxx, const int NV, const int D)
{
    const int np = (T + 1) / 2;
    vd o[VMAX];
    for (int v = 0; v < NV; v++) o[v] = vset(0.0);
    for (int u = 0; u < np; u++)
        for (int v = 0; v < NV; v++) o[v] += p[(size_t)u * NV + v];
    for (int v = 0; v < NV; v++) occ[v] += o[v];
    for (int d = 0; d < D; d++) {
        vd a1[VMAX], a2[VMAX];
        for (int v = 0; v < NV; v++) a1[v] = a2[v] = vset(0.0);
        for (int u = 0; u < np; u++) {
            const double *xa = x + (size_t)2 * u * D;
            const vd xd = vpair(xa[d], 2 * u + 1 < T ? xa[D + d] : xa[d]);
            for (int v = 0; v < NV; v++) {
                const vd px = p[(size_t)u * NV + v] * xd;
                a1[v] += px;
                a2[v] += px * xd;
            }
        }
        for (int v = 0; v < NV; v++) {
            sx[(size_t)d * NV + v] += a1[v];
            sxx[(size_t)d * NV + v] += a2[v];
        }
    }
}

EF_INLINE void diag_acc(const EfDiag *dm, int k, const vd *p, const double *x, int T, EfEstepWork *w)
{
    vd *occ = (vd *)w->tocc[k], *sx = (vd *)w->tsx[k], *sxx = (vd *)w->tsxx[k];
    if (dm->nv[k] == 4) {
        if (dm->D[k] == 2)
            diag_acc_n(p, x, T, occ, sx, sxx, 4, 2);
        else if (dm->D[k] == 12)
            diag_acc_n(p, x, T, occ, sx, sxx, 4, 12);
        else
            diag_acc_n(p, x, T, occ, sx, sxx, 4, dm->D[k]);
    } else
        diag_acc_n(p, x, T, occ, sx, sxx, dm->nv[k], dm->D[k]);
}

/* The scaled forward-backward of ef_ssdbn_fb_scaled (infer.c: the same recursions, error
 * bounds and hand-over rules, from emissions E relative to exp(off)) for the 4-state
 * left-to-right chain, the 4 states in the lanes of one vector. */
#define FB_MAX_BETA 1e250
#define FB_SUB_ERR 5e-324 /* the spacing of subnormals */
#define FB_DBL_MIN 2.2250738585072014e-308
EF_INLINE double hsum(vd4 v) { return (v[0] + v[2]) + (v[1] + v[3]); }
/* the sums of the lanes of a and of b at once */
#if defined(__AVX__)
EF_INLINE void hsum2(vd4 a, vd4 b, double *sa, double *sb)
{
    const __m256d x = _mm256_add_pd(_mm256_permute2f128_pd((__m256d)a, (__m256d)b, 0x20),
                                    _mm256_permute2f128_pd((__m256d)a, (__m256d)b, 0x31)); /* a0+a2 a1+a3 b0+b2 b1+b3 */
    const __m256d h = _mm256_hadd_pd(x, x);                                                  /* sa sa sb sb */
    *sa = _mm256_cvtsd_f64(h);
    *sb = _mm_cvtsd_f64(_mm256_extractf128_pd(h, 1));
}
#else
EF_INLINE void hsum2(vd4 a, vd4 b, double *sa, double *sb)
{
    *sa = hsum(a);
    *sb = hsum(b);
}
#endif

/* Returns 0, or 1 (an underflow could matter: hand over to the log domain). log p into *logp;
 * gamma (T x 4) the state posteriors, stay_acc += the stay posteriors; work: 5T doubles.
 * Unlike ef_ssdbn_fb_scaled, the forward variables are scaled only when their sum leaves
 * [2^-200, 2^200] (the scale factor of the other frames is 1): the division then leaves the
 * chain of dependent operations from frame to frame. And the error bounds are carried only from
 * the first frame that has an error to bound (a cut emission of a state with mass, or a variable
 * gone subnormal): until then they are exactly 0, as a state the chain cannot have reached yet
 * (state j before frame j; in the backward pass, a state that cannot reach the end in time) is
 * an exact 0 and no error. So most sequences pay for no bound at all; the checks and the rules
 * of handing over are those of every frame all the same (a factor common to a frame's states
 * is no error: infer.c). */
EF_INLINE int fb_chain4_n(const EfSsdbn *m, const double *E, double offs, double cut_err, int T, double *gamma,
                          double *stay_acc, double *logp, double *work, const int BD)
{
    const vd4 zero = vset4(0.0), cut = vset4(cut_err), dmin = vset4(FB_DBL_MIN), sub = vset4(FB_SUB_ERR);
    const double *a = m->aii, *dw = m->adown;
    /* stay, i -> i+1, i -> i-1 (BD: the chain that goes back; the numbers of infer.c's chain_probs) */
    const vd4 st = {a[0], a[1], a[2], BD ? a[3] : 1.0};
    const vd4 up = BD ? (vd4){1.0 - a[0] - dw[0], 1.0 - a[1] - dw[1], 1.0 - a[2] - dw[2], 0.0}
                      : (vd4){1.0 - a[0], 1.0 - a[1], 1.0 - a[2], 0.0};
    const vd4 dn = BD ? (vd4){0.0, dw[1], dw[2], dw[3]} : zero;
    const vd4 inu = VSHR(up), ind = VSHL(dn); /* into j from j-1, from j+1 */
    const vl4 lane = {0, 1, 2, 3};
    double *EA = work, *ics = work + (size_t)T * 4; /* the bounds; 1 / the scale factor of each frame */
    vd4 cur = zero, ea = zero;
    /* log p = sum of log(scale) + off_t, the scales multiplied while the product stays in 2^+-500 */
    double lp = 0.0, prod = 1.0;
    int t0 = T; /* the first frame whose forward bound is not 0 */
    for (int t = 0; t < T; t++) {
        vd4 e, nxt, en = zero, v = zero, w = zero;
        __builtin_memcpy(&e, E + (size_t)t * 4, sizeof e);
        if (t == 0)
            nxt = (vd4){e[0], 0.0, 0.0, 0.0};
        else {
            v = cur * st + VSHR(cur) * inu;
            if (BD) v += VSHL(cur) * ind;
            nxt = v * e;
        }
        const vl4 reach = (vl4)(lane <= (vl4){t, t, t, t}); /* state j is reachable from frame j on */
        if (t0 == T && t > 0 && vany((e <= zero) & (v > zero))) t0 = t; /* a cut emission with mass */
        if (t0 < T) {
            if (t > 0) {
                w = ea * st + VSHR(ea) * inu;
                if (BD) w += VSHL(ea) * ind;
                en = vsel4(e > zero, w * e, (v + w) * cut);
            }
        }
        double c, ec;
        hsum2(nxt, en, &c, &ec); /* en is 0 while no bound is carried */
        if (!(c > 0) || !isfinite(c) || !(ec <= 1e-17 * c)) return 1;
        double inv = 1.0;
        if (c < 0x1p-200 || c > 0x1p200) {
            inv = 1.0 / c;
            if (prod >= 0x1p-500 && prod <= 0x1p500)
                prod *= c;
            else {
                lp += log(prod);
                prod = c;
            }
        }
        ics[t] = inv;
        cur = nxt * vset4(inv);
        const vl4 low = (vl4)(cur < dmin) & reach;
        if (t0 == T && vany(low)) t0 = t; /* a reachable variable gone subnormal */
        if (t0 < T) {
            ea = en * vset4(inv) + vsel4(low, sub, zero);
            __builtin_memcpy(EA + (size_t)t * 4, &ea, sizeof ea);
        }
        __builtin_memcpy(gamma + (size_t)t * 4, &cur, sizeof cur);
    }
    lp += log(prod) + offs;
    if (m->end_last) {
        const double K = cur[3];
        if (!(K > 0) || !(ea[3] <= 1e-17 * K)) return 1;
        lp += log(K);
    } else
        lp += log(hsum(cur));
    if (!isfinite(lp)) return 1;
    *logp = lp;
    vd4 b = m->end_last ? (vd4){0.0, 0.0, 0.0, 1.0} : vset4(1.0), eb = zero, xacc = zero;
    int bounded = 0; /* the backward bounds are not 0 */
    for (int t = T - 1; t >= 0; t--) {
        vd4 g, ga = zero, xs = zero;
        __builtin_memcpy(&g, gamma + (size_t)t * 4, sizeof g);
        if (t >= t0) __builtin_memcpy(&ga, EA + (size_t)t * 4, sizeof ga);
        if (t < T - 1) {
            vd4 e;
            __builtin_memcpy(&e, E + (size_t)(t + 1) * 4, sizeof e);
            const vd4 inv = vset4(ics[t + 1]), bn = b; /* bn: beta_{t+1} */
            const vd4 f = e * bn;
            if (!bounded && vany((e <= zero) & (bn > zero))) bounded = 1; /* a cut emission with mass */
            vd4 v = st * f + up * VSHL(f);
            if (BD) v += dn * VSHR(f);
            b = v * inv;
            /* state i can reach the last state from frame t when 3 - i <= T - 1 - t */
            const long long left = T - 1 - t;
            vl4 reach = {-1, -1, -1, -1};
            if (m->end_last) reach = (vl4)((vl4){3, 3, 3, 3} - lane <= (vl4){left, left, left, left});
            const vl4 low = (vl4)(b < dmin) & reach;
            if (!bounded && vany(low)) bounded = 1;
            if (bounded) {
                const vd4 ef = vsel4(e > zero, e * eb, (bn + eb) * cut);
                vd4 w = st * ef + up * VSHL(ef);
                if (BD) w += dn * VSHR(ef);
                eb = w * inv + vsel4(low, sub, zero);
            }
            if (!vall((vl4)(b <= vset4(FB_MAX_BETA)))) return 1; /* also for NaN */
            xs = g * st * f * inv;
        }
        double err, sum;
        hsum2(ga * b + g * eb, g * b, &err, &sum); /* ga, eb are 0 while no bound is carried */
        g *= b;
        if (!(sum > 0) || !isfinite(sum) || !(err <= 1e-16 * sum)) return 1;
        const vd4 inv = vset4(1.0 / sum);
        g *= inv;
        __builtin_memcpy(gamma + (size_t)t * 4, &g, sizeof g);
        if (t < T - 1) xacc += xs * inv;
    }
    if (stay_acc)
        for (int i = 0; i < 4; i++) stay_acc[i] += xacc[i];
    if (t0 < T || bounded) __atomic_add_fetch(&ef_estep_bounded, 1, __ATOMIC_RELAXED);
    return 0;
}

/* The two chains, each its own function (its own register allocation makes it faster). */
static __attribute__((noinline)) int fb_chain4(const EfSsdbn *m, const double *E, double offs, double cut_err,
                                               int T, double *gamma, double *stay_acc, double *logp, double *work)
{
    return fb_chain4_n(m, E, offs, cut_err, T, gamma, stay_acc, logp, work, 0);
}
static __attribute__((noinline)) int fb_chain4_bd(const EfSsdbn *m, const double *E, double offs, double cut_err,
                                                  int T, double *gamma, double *stay_acc, double *logp, double *work)
{
    return fb_chain4_n(m, E, offs, cut_err, T, gamma, stay_acc, logp, work, 1);
}

/* fb_chain4 for ef_ssdbn_fb_scaled (infer.c: the posteriors of the 4-state chain from log
 * emissions, turned into E and offs there); stay_acc may be NULL. */
#define EF_CAT_(a, b) a##b
#define EF_CAT(a, b) EF_CAT_(a, b)
int EF_CAT(EF_ESTEP_DIAG, _fb4)(const EfSsdbn *m, const double *E, double offs, double cut_err, int T, double *gamma,
                                double *stay_acc, double *logp, double *work)
{
    return m->bidir ? fb_chain4_bd(m, E, offs, cut_err, T, gamma, stay_acc, logp, work)
                    : fb_chain4(m, E, offs, cut_err, T, gamma, stay_acc, logp, work);
}

/* E-step of one sequence on the diagonal path. Returns 0, 1 (nothing added: run the general
 * path) or an error. */
int EF_ESTEP_DIAG(const EfSsdbn *m, const EfDiag *dm, const EfSsdbnSeq *q, EfEstepWork *w, EfSsdbnAcc *a)
{
    const int S = m->S, T = q->T, nve = dm->nv[0], nvv = dm->nv[1], De = dm->D[0], Dv = dm->D[1], nb = dm->nb;
    const int keep = T <= EF_ESTEP_KEEP_MAX, np = (T + 1) / 2;
    if (m->end_last && T < S) return 1; /* the general path refuses it */
    int rc = ef_estep_reserve(w, m, T, 0);
    if (rc) return rc;
    vd re[VMAX], rv[VMAX];
    /* the 4-state chain needs only the sum of the offsets (no array of them: docs/model.md, "EM
     * memory") */
    const int chain4 = S == 4 && !m->bidir;
    double *E = w->E.p, *off = w->off.p, *gam = w->gam.p, Ed[EF_SSDBN_MAX_STATES], od[2], offs = 0.0;
    vd *resp[2] = {(vd *)w->resp[0].p, (vd *)w->resp[1].p};
    double lp, stay[EF_SSDBN_MAX_STATES] = {0};
    for (int u = 0; u < np; u++) { /* frames 2u and 2u + 1 (the last repeated when T is odd) */
        const int ta = 2 * u, tb = 2 * u + 1 < T ? 2 * u + 1 : 2 * u;
        vd *pe = keep ? resp[0] + (size_t)u * nve : re, *pv = keep ? resp[1] + (size_t)u * nvv : rv;
        if (diag_pair(dm, q->xe + (size_t)ta * De, q->xe + (size_t)tb * De, q->xv + (size_t)ta * Dv,
                      q->xv + (size_t)tb * Dv, pe, pv, E + (size_t)ta * S, tb > ta ? E + (size_t)tb * S : Ed,
                      chain4 ? &od[0] : off + ta, chain4 || tb == ta ? &od[1] : off + tb))
            return 1; /* (an offset is finite when diag_pair returns 0) */
        if (chain4) offs += tb > ta ? od[0] + od[1] : od[0];
    }
    if (chain4) /* the 4-state chain, its states in one vector */
        rc = fb_chain4(m, E, offs, dm->cut_err, T, gam, stay, &lp, w->fbw.p);
    else
        rc = ef_ssdbn_fb_scaled(m, NULL, E, off, dm->cut_err, T, gam, stay, &lp, w->fbw.p);
    if (rc == 1) return 1;
    if (rc) { /* no allowed path: skipped, as the general path skips it */
        a->skipped++;
        ef_error_clear();
        return 0;
    }
    double den[EF_SSDBN_MAX_STATES] = {0};
    for (int t = 0; t + 1 < T; t++)
        for (int i = 0; i < S - 1; i++) den[i] += gam[(size_t)t * S + i];
    for (int i = 0; i < S - 1; i++) a->den[i] += den[i];
    for (int i = 0; i < S - 1; i++) a->stay[i] += stay[i];
    vd gs[EF_SSDBN_MAX_STATES / 4];
    if (keep) { /* p = gamma r over the kept responsibilities, then the sums one dimension at a time */
        for (int u = 0; u < np; u++) {
            gamma_pair(gam + (size_t)2 * u * S, 2 * u + 1 < T ? gam + (size_t)(2 * u + 1) * S : NULL, S, nb, gs);
            diag_post(gs, resp[0] + (size_t)u * nve, dm->M[0], nb);
            diag_post(gs, resp[1] + (size_t)u * nvv, dm->M[1], nb);
        }
        diag_acc(dm, 0, resp[0], q->xe, T, w);
        diag_acc(dm, 1, resp[1], q->xv, T, w);
    } else { /* a long sequence: its responsibilities again, a pair at a time */
        for (int u = 0; u < np; u++) {
            const int ta = 2 * u, tb = 2 * u + 1 < T ? 2 * u + 1 : 2 * u, n2 = tb > ta ? 2 : 1;
            double E1[2][EF_SSDBN_MAX_STATES], o1[2];
            diag_pair(dm, q->xe + (size_t)ta * De, q->xe + (size_t)tb * De, q->xv + (size_t)ta * Dv,
                      q->xv + (size_t)tb * Dv, re, rv, E1[0], E1[1], &o1[0], &o1[1]); /* finite: it was before */
            gamma_pair(gam + (size_t)ta * S, tb > ta ? gam + (size_t)tb * S : NULL, S, nb, gs);
            diag_post(gs, re, dm->M[0], nb);
            diag_post(gs, rv, dm->M[1], nb);
            diag_acc(dm, 0, re, q->xe + (size_t)ta * De, n2, w);
            diag_acc(dm, 1, rv, q->xv + (size_t)ta * Dv, n2, w);
        }
    }
    w->used = 1;
    a->loglik += lp;
    a->frames += T;
    a->seqs++;
    return 0;
}

