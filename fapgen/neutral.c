/* emofap fapgen: choosing a sequence's neutral frame (see neutral.h). */
#include "fapgen/neutral.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/stats.h"
#include "fapgen/fapgen.h"

static double dist(const EfShape *s, int a, int b) { return hypot(s->x[a] - s->x[b], s->y[a] - s->y[b]); }

void ef_fapgen_neutral_features(const EfShape *s, double *eye_open, double *mouth_open)
{
    const double wr = dist(s, 36, 39), wl = dist(s, 42, 45), wm = dist(s, 48, 54);
    const double er = (dist(s, 37, 41) + dist(s, 38, 40)) / (2 * wr);
    const double el = (dist(s, 43, 47) + dist(s, 44, 46)) / (2 * wl);
    const double gap = (dist(s, 61, 67) + dist(s, 62, 66) + dist(s, 63, 65)) / 3;
    *eye_open = wr > 1e-9 && wl > 1e-9 && isfinite(er + el) ? fmin(er, el) : NAN;
    *mouth_open = wm > 1e-9 && isfinite(gap) ? gap / wm : NAN;
}

void ef_fapgen_median_shape(const EfShape *s, int k, EfShape *out)
{
    double *v = ef_malloc_array((size_t)k, sizeof *v);
    if (!v || k < 1) { /* out of memory: the first shape */
        free(v);
        if (k >= 1) *out = s[0];
        return;
    }
    for (int i = 0; i < EF_SHAPE_N; i++)
        for (int c = 0; c < 2; c++) {
            for (int j = 0; j < k; j++) v[j] = c ? s[j].y[i] : s[j].x[i];
            const double m = ef_stats_median(v, k);
            if (c) out->y[i] = m;
            else out->x[i] = m;
        }
    free(v);
}

int ef_fapgen_neutral_shape(const EfShape *shapes, int n, const int *nidx, int k, EfFapgenAlign align, EfShape *out)
{
    if (n < 1 || k < 1 || k > EF_FAPGEN_NEUTRAL_MAX_IDX)
        return ef_error_set(EF_ERR_RANGE, "neutral median of %d frames outside 1..%d", k, EF_FAPGEN_NEUTRAL_MAX_IDX);
    for (int j = 0; j < k; j++)
        if (nidx[j] < 0 || nidx[j] >= n) return ef_error_set(EF_ERR_RANGE, "neutral frame index %d outside 0..%d", nidx[j], n - 1);
    if (k == 1) {
        *out = shapes[nidx[0]];
        return 0;
    }
    const EfFapgenAlign a2 = align == EF_FAPGEN_ALIGN_NONE ? EF_FAPGEN_ALIGN_NONE
                           : align == EF_FAPGEN_ALIGN_AFFINE ? EF_FAPGEN_ALIGN_AFFINE : EF_FAPGEN_ALIGN_SIMILARITY;
    EfShape raw[EF_FAPGEN_NEUTRAL_MAX_IDX];
    for (int j = 0; j < k; j++)
        if (ef_fapgen_align(&shapes[nidx[j]], &shapes[nidx[0]], a2, &raw[j])) return ef_error_prefix("frame %d", nidx[j] + 1);
    ef_fapgen_median_shape(raw, k, out);
    return 0;
}

/* the points that show an expression: brows 17-26, eyes 36-47, mouth 48-67 */
static int expressive(int i) { return (i >= 17 && i <= 26) || i >= 36; }

/* an occluded eye, brow or mouth point hides the expression */
static int hides_expression(const unsigned char *occ68)
{
    if (!occ68) return 0;
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (occ68[i] && expressive(i)) return 1;
    return 0;
}

enum { Q_OK, Q_OCCLUDED, Q_TURNED, Q_EYES, Q_MOUTH };

/* Whether shapes[t] qualifies (eye_ref: the sequence's open eye aspect ratio); front gets the
 * frontalised shape. */
static int qualify(const EfShape *s, const unsigned char *occ68, double eye_ref, EfShape *front)
{
    if (hides_expression(occ68)) return Q_OCCLUDED;
    if (ef_fapgen_frontalise(s, front, NULL)) {
        ef_error_clear();
        return Q_TURNED;
    }
    double eye, mouth;
    ef_fapgen_neutral_features(s, &eye, &mouth);
    if (!(eye >= EF_FAPGEN_EYE_OPEN_MIN && eye >= EF_FAPGEN_EYE_OPEN_FRAC * eye_ref)) return Q_EYES;
    if (!(mouth <= EF_FAPGEN_MOUTH_CLOSED_MAX)) return Q_MOUTH;
    EfFapu fu;
    if (ef_fapgen_fapu(front, &fu)) {
        ef_error_clear();
        return Q_EYES; /* the FAPU's own check: eyelids crossed or closed */
    }
    return Q_OK;
}

/* the 90th percentile of the eye aspect ratio over the sequence: its subject's open eyes */
static double open_eye_reference(const EfShape *shapes, int n)
{
    double *v = ef_malloc_array((size_t)n, sizeof *v);
    if (!v) return NAN;
    int m = 0;
    for (int t = 0; t < n; t++) {
        double e, mo;
        ef_fapgen_neutral_features(&shapes[t], &e, &mo);
        if (isfinite(e)) v[m++] = e;
    }
    double r = NAN;
    if (m) {
        qsort(v, (size_t)m, sizeof *v, ef_stats_cmp_double);
        r = v[(int)(0.9 * (m - 1))];
    }
    free(v);
    return r;
}

/* Among the qualifying frames q[0..nq-1] (in time order, frontalised in front[]): score[j] = RMS
 * distance of the expressive points, aligned onto the first, from the coordinate-wise median of
 * the first k of them (the face at rest when the recording starts, robust to a few frames) /
 * eye distance. Returns 0 or an error. */
static int expression_scores(const EfShape *front, const int *q, int nq, int k, double *score)
{
    EfShape *al = ef_malloc_array((size_t)nq, sizeof *al);
    int rc = 0;
    if (!al) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (int j = 0; j < nq; j++)
        if ((rc = ef_fapgen_align(&front[q[j]], &front[q[0]], EF_FAPGEN_ALIGN_SIMILARITY, &al[j])) != 0) goto done;
    EfShape med;
    ef_fapgen_median_shape(al, k < nq ? k : nq, &med);
    double rx, ry, lx, ly;
    ef_shape_eye_centres(&med, &rx, &ry, &lx, &ly);
    const double es = hypot(lx - rx, ly - ry);
    for (int j = 0; j < nq; j++) {
        double ss = 0;
        int c = 0;
        for (int i = 0; i < EF_SHAPE_N; i++)
            if (expressive(i)) {
                ss += pow(al[j].x[i] - med.x[i], 2) + pow(al[j].y[i] - med.y[i], 2);
                c++;
            }
        score[j] = sqrt(ss / c) / (es > 1e-9 ? es : 1);
    }
done:
    free(al);
    return rc;
}

/* counts of the candidates 0..w-1 by reason; q gets the qualifying indices */
static int scan(const EfShape *shapes, const unsigned char *occ, int from, int w, double eye_ref, EfShape *front,
                int *q, EfFapgenNeutral *out)
{
    int nq = 0;
    for (int t = from; t < w; t++) {
        switch (qualify(&shapes[t], occ ? occ + (size_t)t * EF_SHAPE_N : NULL, eye_ref, &front[t])) {
        case Q_OK: q[nq++] = t; break;
        case Q_OCCLUDED: out->n_occluded++; break;
        case Q_TURNED: out->n_turned++; break;
        case Q_EYES: out->n_eyes++; break;
        default: out->n_mouth++; break;
        }
    }
    return nq;
}

int ef_fapgen_neutral_choose(const EfShape *shapes, const int *frames, int n, const unsigned char *occ, double fps,
                             int k, EfFapgenNeutral *out)
{
    if (!shapes || !frames || !out || n < 1 || k < 1 || k > EF_FAPGEN_NEUTRAL_MAX_IDX || !(fps > 0))
        return ef_error_set(EF_ERR_RANGE, "ef_fapgen_neutral_choose: bad arguments (n %d, k %d, fps %g)", n, k, fps);
    memset(out, 0, sizeof *out);
    int w = (int)ceil(EF_FAPGEN_NEUTRAL_SECONDS * fps);
    if (w < EF_FAPGEN_NEUTRAL_MIN_WINDOW) w = EF_FAPGEN_NEUTRAL_MIN_WINDOW;
    if (w > n) w = n;
    EfShape *front = ef_malloc_array((size_t)n, sizeof *front);
    int *q = ef_malloc_array((size_t)n, sizeof *q);
    double *score = ef_malloc_array((size_t)n, sizeof *score);
    int rc = 0, widened = 0;
    if (!front || !q || !score) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    const double eye_ref = open_eye_reference(shapes, n);
    int nq = scan(shapes, occ, 0, w, eye_ref, front, q, out);
    out->window = w;
    char why[192];
    snprintf(why, sizeof why, "eyes not open in %d, mouth open in %d, eye/brow/mouth points occluded in %d, head "
             "turned too far in %d", out->n_eyes, out->n_mouth, out->n_occluded, out->n_turned);
    int from = 0;
    if (nq == 0 && w < n) { /* none among the first frames: the first stretch as long after them */
        widened = 1;
        EfFapgenNeutral later = *out;
        for (from = w; from < n && nq == 0; from++)
            if (qualify(&shapes[from], occ ? occ + (size_t)from * EF_SHAPE_N : NULL, eye_ref, &front[from]) == Q_OK) break;
        if (from < n) {
            const int to = from + w < n ? from + w : n;
            nq = scan(shapes, occ, from, to, eye_ref, front, q, &later);
            out->window = to;
        }
    }
    if (nq == 0) {
        if (widened) { /* the counts over every frame */
            out->n_eyes = out->n_mouth = out->n_occluded = out->n_turned = 0;
            scan(shapes, occ, 0, n, eye_ref, front, q, out);
            snprintf(why, sizeof why, "eyes not open in %d, mouth open in %d, eye/brow/mouth points occluded in %d, "
                     "head turned too far in %d", out->n_eyes, out->n_mouth, out->n_occluded, out->n_turned);
        }
        out->window = n;
        rc = ef_error_set(EF_ERR_FORMAT, "no frame qualifies as the neutral face (eyes open, mouth closed) among "
                          "its %d landmark frames: %s; mark one (emofap fapgen --neutral N, or M in the GUI's "
                          "landmarks mode, Shift+M in its review mode)", n, why);
        goto done;
    }
    out->n_ok = nq;
    if ((rc = expression_scores(front, q, nq, k, score)) != 0) goto done;
    /* the k least expressive, best first (selection: k is small) */
    const int m = k < nq ? k : nq;
    for (int a = 0; a < m; a++) {
        int best = a; /* ties: the earlier frame */
        for (int j = a + 1; j < nq; j++)
            if (score[j] < score[best] || (score[j] == score[best] && q[j] < q[best])) best = j;
        double ts = score[a];
        score[a] = score[best];
        score[best] = ts;
        int tq = q[a];
        q[a] = q[best];
        q[best] = tq;
        out->idx[a] = q[a];
    }
    out->n_idx = m;
    int L = snprintf(out->text, sizeof out->text, "frame %d: eyes open, mouth closed, least expression of the %d "
                     "such frame%s among frames %d-%d", frames[q[0]], nq, nq == 1 ? "" : "s", frames[widened ? from : 0],
                     frames[out->window - 1]);
    if (widened && L > 0 && (size_t)L < sizeof out->text)
        L += snprintf(out->text + L, sizeof out->text - (size_t)L, " (none of the first %d qualifies: %s)", w, why);
    if (m > 1 && L > 0 && (size_t)L < sizeof out->text) {
        L += snprintf(out->text + L, sizeof out->text - (size_t)L, "; the median of %d frames:", m);
        for (int a = 0; a < m && L > 0 && (size_t)L < sizeof out->text; a++)
            L += snprintf(out->text + L, sizeof out->text - (size_t)L, "%s %d", a ? "," : "", frames[out->idx[a]]);
    }
done:
    free(front);
    free(q);
    free(score);
    return rc;
}
