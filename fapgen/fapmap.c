/* emofap fapgen: FAP -> 68-point mapping (ridge least squares) and its model file. */
#include "fapgen/fapmap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/linalg.h"
#include "core/textio.h"
#include "fapgen/fapgen.h"

struct EfFapMap {
    double w[EF_FAPMAP_NFAP * EF_FAPMAP_NOUT]; /* w[k*136 + j] */
    double ridge;
    int train_frames;
    double train_rmse;
};

/* The training arguments both trainers take: frames to learn from and a usable ridge. */
static int train_args_ok(int n, const double *fap12, const double *disp, double ridge)
{
    if (n < 1 || !fap12 || !disp) {
        ef_error_set(EF_ERR_RANGE, "fapmap: no training frames");
        return 0;
    }
    if (!(ridge >= 0) || !isfinite(ridge)) {
        ef_error_set(EF_ERR_RANGE, "fapmap: ridge must be >= 0, got %g", ridge);
        return 0;
    }
    return 1;
}

/* The end of either fit: the ridge and the frame count it was made with, its training RMSE over
 * the n rows (FAPU) and the check that every coefficient is finite (else EF_ERR_NUMERIC, set). */
static int finish_fit(EfFapMap *m, double ridge, int frames, int n, const double *fap12, const double *disp)
{
    m->ridge = ridge;
    m->train_frames = frames;
    double ss = 0;
    for (int r = 0; r < n; r++) {
        double d[EF_FAPMAP_NOUT];
        ef_fapmap_apply_canonical(m, fap12 + (size_t)r * EF_FAPMAP_NFAP, d);
        for (int j = 0; j < EF_FAPMAP_NOUT; j++) {
            const double e = d[j] - disp[(size_t)r * EF_FAPMAP_NOUT + j];
            ss += e * e;
        }
    }
    m->train_rmse = sqrt(ss / ((double)n * EF_FAPMAP_NOUT));
    for (int i = 0; i < EF_FAPMAP_NFAP * EF_FAPMAP_NOUT; i++)
        if (!isfinite(m->w[i])) return ef_error_set(EF_ERR_NUMERIC, "fapmap: non-finite coefficients (try a larger --ridge)");
    return 0;
}

/* The original least squares (bit-identical to the maps made before the options existed). */
static EfFapMap *train_plain(int n, const double *fap12, const double *disp, double ridge)
{
    if (!train_args_ok(n, fap12, disp, ridge)) return NULL;
    EfFapMap *m = ef_calloc(1, sizeof *m);
    if (!m) return NULL;
    /* Ridge is relative to the mean diagonal of F^T F so that it does not depend on the
     * size of the FAP values or on the number of frames. */
    double diag = 0;
    for (int r = 0; r < n; r++)
        for (int k = 0; k < EF_FAPMAP_NFAP; k++) diag += fap12[(size_t)r * EF_FAPMAP_NFAP + k] * fap12[(size_t)r * EF_FAPMAP_NFAP + k];
    diag /= EF_FAPMAP_NFAP;
    double lam = ridge * diag;
    if (ridge > 0 && !(lam > 0)) lam = ridge; /* all-zero FAPs: keep the system solvable */
    int rc = ef_linalg_lstsq(n, EF_FAPMAP_NFAP, fap12, EF_FAPMAP_NOUT, disp, lam, m->w);
    if (rc) {
        ef_error_prefix("fapmap: least squares failed (try a larger --ridge)");
        free(m);
        return NULL;
    }
    if (finish_fit(m, ridge, n, n, fap12, disp)) {
        free(m);
        return NULL;
    }
    return m;
}

/* Face region of point p for the regional mask: 0 jaw, 1 brows, 2 nose, 3 eyes, 4 mouth. */
static int region_of(int p)
{
    if (p < EF_RBROW_BEGIN) return 0;
    if (p < EF_NOSE_BRIDGE_BEGIN) return 1;
    if (p < EF_REYE_BEGIN) return 2;
    if (p < EF_MOUTH_OUTER_BEGIN) return 3;
    return 4;
}

int ef_fapmap_allowed(int k, int j)
{
    if (k < 0 || k >= EF_FAPMAP_NFAP || j < 0 || j >= EF_FAPMAP_NOUT) return 0;
    const int p = j / 2, r = region_of(p), id = ef_fapgen_fap12_ids[k];
    switch (id) {
    case 3: return r == 0 || r == 4;                     /* the jaw carries the chin and the lower lip */
    case 19: case 21: return r == 3;                     /* the lids */
    case 31: case 33: case 35: case 37: return r == 1;   /* the brows */
    case 51: case 52: case 53: case 59: return r == 4;  /* the lips (the cheeks are the renderer's
                                                          * skin points: the London pairs' outline
                                                          * moves with the annotation style) */
    case 61: return r == 2;                              /* the nose */
    default: return 0;
    }
}

/* Whether point p is on the subject's left (image right) half, iBUG numbering; midline points
 * (ef_shape_mirror(p) == p) are on neither. */
static int subject_left(int p)
{
    if (ef_shape_mirror(p) == p) return 0;
    return (p >= 9 && p <= 16) || (p >= 22 && p <= 26) || p == 34 || p == 35 || (p >= 42 && p <= 47) ||
           (p >= 52 && p <= 56) || (p >= 63 && p <= 65);
}

/* The 12 FAPs of a canonical displacement row (each FAP's points along its axis, its sign;
 * the region units of ef_fapgen_canonical_unit are the FAPs' own units). */
static void faps_of_row(const double *d, double *f12)
{
    for (int k = 0; k < EF_FAPMAP_NFAP; k++) {
        const EfFapDef *def = ef_fapgen_fap_def(ef_fapgen_fap12_ids[k]);
        double v = 0;
        for (int q = 0; q < def->npts; q++) v += d[2 * def->pts[q] + def->axis];
        f12[k] = def->sign * v / def->npts;
    }
}

EfFapMap *ef_fapmap_train_opts(int n, const double *fap12, const double *disp, double ridge, const EfFapmapTrainOpts *opt)
{
    if (!opt || (!opt->mirror && !opt->regions)) return train_plain(n, fap12, disp, ridge);
    if (!train_args_ok(n, fap12, disp, ridge)) return NULL;
    /* the FAPs of a frame are its FAP points' canonical displacements: check the units agree
     * (mirroring recomputes them from the mirrored displacements) */
    for (int k = 0; k < EF_FAPMAP_NFAP; k++) {
        const EfFapDef *def = ef_fapgen_fap_def(ef_fapgen_fap12_ids[k]);
        if (!def || ef_fapgen_canonical_unit(def->pts[0], def->axis) != def->fapu) {
            ef_error_set(EF_ERR_INTERNAL, "fapmap: FAP %d is not in its region's canonical unit", ef_fapgen_fap12_ids[k]);
            return NULL;
        }
    }
    const int rows = opt->mirror ? 2 * n : n;
    EfFapMap *m = ef_calloc(1, sizeof *m);
    double *G = ef_calloc(EF_FAPMAP_NFAP * EF_FAPMAP_NFAP, sizeof(double));
    double *B = ef_calloc((size_t)EF_FAPMAP_NFAP * EF_FAPMAP_NOUT, sizeof(double));
    if (!m || !G || !B) goto fail;
    /* normal equations over the rows and (with mirror) their mirror images: point i of the
     * mirrored frame moves as point mirror(i) did, its x along the face axis negated; its
     * (left) FAPs are measured on those displacements, i.e. the original's right-side FAPs */
    for (int r = 0; r < rows; r++) {
        const double *f = fap12 + (size_t)(r % n) * EF_FAPMAP_NFAP, *d = disp + (size_t)(r % n) * EF_FAPMAP_NOUT;
        double mf[EF_FAPMAP_NFAP], md[EF_FAPMAP_NOUT];
        if (r >= n) {
            for (int i = 0; i < EF_SHAPE_N; i++) {
                const int q = ef_shape_mirror(i);
                md[2 * i] = -d[2 * q];
                md[2 * i + 1] = d[2 * q + 1];
            }
            faps_of_row(md, mf);
            f = mf, d = md;
        }
        for (int a = 0; a < EF_FAPMAP_NFAP; a++) {
            if (f[a] == 0.0) continue;
            for (int b = 0; b < EF_FAPMAP_NFAP; b++) G[a * EF_FAPMAP_NFAP + b] += f[a] * f[b];
            for (int j = 0; j < EF_FAPMAP_NOUT; j++) B[(size_t)a * EF_FAPMAP_NOUT + j] += f[a] * d[j];
        }
    }
    double diag = 0;
    for (int k = 0; k < EF_FAPMAP_NFAP; k++) diag += G[k * EF_FAPMAP_NFAP + k];
    diag /= EF_FAPMAP_NFAP;
    double lam = ridge * diag;
    if (ridge > 0 && !(lam > 0)) lam = ridge;
    /* each output on its allowed FAPs only (all of them without the regional mask) */
    for (int j = 0; j < EF_FAPMAP_NOUT; j++) {
        int idx[EF_FAPMAP_NFAP], na = 0;
        for (int k = 0; k < EF_FAPMAP_NFAP; k++)
            if (!opt->regions || ef_fapmap_allowed(k, j)) idx[na++] = k;
        if (!na) continue;
        double A[EF_FAPMAP_NFAP * EF_FAPMAP_NFAP], x[EF_FAPMAP_NFAP];
        for (int a = 0; a < na; a++) {
            for (int b = 0; b < na; b++) A[a * na + b] = G[idx[a] * EF_FAPMAP_NFAP + idx[b]] + (a == b ? lam : 0.0);
            x[a] = B[(size_t)idx[a] * EF_FAPMAP_NOUT + j];
        }
        /* a FAP that never moves in the data (all-zero column) with no ridge: keep it at 0 */
        for (int a = 0; a < na; a++)
            if (!(A[a * na + a] > 0)) A[a * na + a] = 1.0;
        if (ef_linalg_cholesky(na, A) != 0 || ef_linalg_cholesky_solve(na, A, 1, x) != 0) {
            ef_error_prefix("fapmap: least squares failed (try a larger --ridge)");
            goto fail;
        }
        for (int a = 0; a < na; a++) m->w[(size_t)idx[a] * EF_FAPMAP_NOUT + j] = x[a];
    }
    /* the 12 FAPs are the left side's and stand for both sides: each right-side point moves as
     * its left partner mirrored, and a midline point does not move sideways */
    if (opt->mirror)
        for (int p = 0; p < EF_SHAPE_N; p++) {
            const int q = ef_shape_mirror(p);
            for (int k = 0; k < EF_FAPMAP_NFAP; k++) {
                double *w = m->w + (size_t)k * EF_FAPMAP_NOUT;
                if (q == p) w[2 * p] = 0.0;
                else if (!subject_left(p)) w[2 * p] = -w[2 * q], w[2 * p + 1] = w[2 * q + 1];
            }
        }
    if (finish_fit(m, ridge, rows, n, fap12, disp)) goto fail;
    free(G), free(B);
    return m;
fail:
    free(G), free(B), free(m);
    return NULL;
}

EfFapMap *ef_fapmap_train(int n, const double *fap12, const double *disp, double ridge)
{
    return train_plain(n, fap12, disp, ridge);
}

void ef_fapmap_free(EfFapMap *m)
{
    free(m);
}

void ef_fapmap_apply_canonical(const EfFapMap *m, const double fap12[EF_FAPMAP_NFAP], double d[EF_FAPMAP_NOUT])
{
    for (int j = 0; j < EF_FAPMAP_NOUT; j++) d[j] = 0.0;
    for (int k = 0; k < EF_FAPMAP_NFAP; k++) {
        double f = fap12[k];
        if (f == 0.0) continue;
        const double *row = m->w + (size_t)k * EF_FAPMAP_NOUT;
        for (int j = 0; j < EF_FAPMAP_NOUT; j++) d[j] += f * row[j];
    }
}

int ef_fapmap_apply(const EfFapMap *m, const EfShape *neutral, const double fap12[EF_FAPMAP_NFAP], EfShape *out)
{
    if (!m || !neutral || !fap12 || !out) return ef_error_set(EF_ERR_INTERNAL, "ef_fapmap_apply: NULL argument");
    EfFapu fu;
    int rc = ef_fapgen_fapu(neutral, &fu);
    if (rc) return rc;
    double d[EF_FAPMAP_NOUT];
    ef_fapmap_apply_canonical(m, fap12, d);
    ef_fapgen_from_canonical(neutral, &fu, d, out);
    return 0;
}

double ef_fapmap_coef(const EfFapMap *m, int k, int j)
{
    if (!m || k < 0 || k >= EF_FAPMAP_NFAP || j < 0 || j >= EF_FAPMAP_NOUT) return 0.0;
    return m->w[(size_t)k * EF_FAPMAP_NOUT + j];
}

double ef_fapmap_ridge(const EfFapMap *m)
{
    return m ? m->ridge : 0.0;
}

int ef_fapmap_train_frames(const EfFapMap *m)
{
    return m ? m->train_frames : 0;
}

double ef_fapmap_train_rmse(const EfFapMap *m)
{
    return m ? m->train_rmse : 0.0;
}

/* ---- model file ---- */

#define MAX_FAPMAP_BYTES (4u << 20)

int ef_fapmap_parse(const char *text, size_t len, const char *path, EfFapMap **out)
{
    int rc = 0;
    char *buf = NULL;
    EfFapMap *m = NULL;
    EfLines r;
    char *f[20];
    char *s;
    if (!path) path = "<fapmap>";
    *out = NULL;
    buf = ef_malloc(len + 1);
    if (!buf) return EF_ERR_NOMEM;
    if (len) memcpy(buf, text, len);
    buf[len] = '\0';
    rc = ef_lines_init(&r, buf, len, path);
    if (rc) goto done;
    m = ef_calloc(1, sizeof *m);
    if (!m) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    s = ef_lines_next_content(&r);
    if (!s || ef_split(s, ' ', f, 20) != 2 || strcmp(f[0], "emofap-fapmap") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'emofap-fapmap 1'", path, r.line);
        goto done;
    }
    if (strcmp(f[1], "1") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: unsupported fapmap version '%s' (this build reads 1)", path, r.line, f[1]);
        goto done;
    }
    s = ef_lines_next_content(&r);
    if (!s || ef_split(s, ' ', f, 20) != 1 + EF_FAPMAP_NFAP || strcmp(f[0], "faps") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'faps' and the 12 FAP numbers", path, r.line);
        goto done;
    }
    for (int k = 0; k < EF_FAPMAP_NFAP; k++) {
        long v;
        if (!ef_parse_int(f[1 + k], &v) || v != ef_fapgen_fap12_ids[k]) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected FAP %d in column %d, got '%s'", path, r.line,
                              ef_fapgen_fap12_ids[k], k + 1, f[1 + k]);
            goto done;
        }
    }
    s = ef_lines_next_content(&r);
    if (!s || ef_split(s, ' ', f, 20) != 2 || strcmp(f[0], "ridge") != 0 || !ef_parse_double(f[1], &m->ridge) ||
        m->ridge < 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'ridge <number >= 0>'", path, r.line);
        goto done;
    }
    {
        long nf;
        s = ef_lines_next_content(&r);
        if (!s || ef_split(s, ' ', f, 20) != 2 || strcmp(f[0], "train_frames") != 0 || !ef_parse_int(f[1], &nf) ||
            nf < 0 || nf > 100000000) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'train_frames <count>'", path, r.line);
            goto done;
        }
        m->train_frames = (int)nf;
    }
    s = ef_lines_next_content(&r);
    if (!s || ef_split(s, ' ', f, 20) != 2 || strcmp(f[0], "train_rmse") != 0 || !ef_parse_double(f[1], &m->train_rmse) ||
        m->train_rmse < 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'train_rmse <number >= 0>'", path, r.line);
        goto done;
    }
    for (int j = 0; j < EF_FAPMAP_NOUT; j++) {
        int pt = j / 2, axis = j % 2;
        long v;
        s = ef_lines_next_content(&r);
        if (!s) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'w %d %c' and 12 coefficients, got the end of the file", path,
                              r.line, pt, axis ? 'y' : 'x');
            goto done;
        }
        int nf = ef_split(s, ' ', f, 20);
        if (nf != 3 + EF_FAPMAP_NFAP || strcmp(f[0], "w") != 0 || !ef_parse_int(f[1], &v) || v != pt ||
            strcmp(f[2], axis ? "y" : "x") != 0) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'w %d %c' and 12 coefficients", path, r.line, pt,
                              axis ? 'y' : 'x');
            goto done;
        }
        for (int k = 0; k < EF_FAPMAP_NFAP; k++) {
            double c;
            if (!ef_parse_double(f[3 + k], &c)) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: coefficient %d is not a finite number: '%s'", path, r.line, k + 1,
                                  f[3 + k]);
                goto done;
            }
            m->w[(size_t)k * EF_FAPMAP_NOUT + j] = c;
        }
    }
    s = ef_lines_next_content(&r);
    if (!s || strcmp(s, "end") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'end'", path, r.line);
        goto done;
    }
    if (ef_lines_next_content(&r) != NULL) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: unexpected text after 'end'", path, r.line);
        goto done;
    }
    *out = m;
    m = NULL;
done:
    free(buf);
    free(m);
    return rc;
}

static int parse_fapmap(const char *text, size_t len, const char *path, void *out)
{
    return ef_fapmap_parse(text, len, path, out);
}

int ef_fapmap_read(const char *path, EfFapMap **out)
{
    return ef_read_parsed(path, MAX_FAPMAP_BYTES, parse_fapmap, out);
}

int ef_fapmap_write(const char *path, const EfFapMap *m, const char *note)
{
    if (!m) return ef_error_set(EF_ERR_INTERNAL, "ef_fapmap_write: NULL map");
    EfAtomicFile *af = ef_atomic_open(path);
    if (!af) return ef_error_code();
    FILE *fp = ef_atomic_stream(af);
    fprintf(fp, "emofap-fapmap 1\n");
    if (note) {
        const char *p = note;
        while (*p) {
            const char *e = strchr(p, '\n');
            size_t n = e ? (size_t)(e - p) : strlen(p);
            fprintf(fp, "# %.*s\n", (int)n, p);
            p += n;
            if (*p == '\n') p++;
        }
    }
    fprintf(fp, "faps");
    for (int k = 0; k < EF_FAPMAP_NFAP; k++) fprintf(fp, " %d", ef_fapgen_fap12_ids[k]);
    fprintf(fp, "\nridge %.17g\ntrain_frames %d\ntrain_rmse %.17g\n", m->ridge, m->train_frames, m->train_rmse);
    for (int j = 0; j < EF_FAPMAP_NOUT; j++) {
        fprintf(fp, "w %d %c", j / 2, (j % 2) ? 'y' : 'x');
        for (int k = 0; k < EF_FAPMAP_NFAP; k++) fprintf(fp, " %.17g", m->w[(size_t)k * EF_FAPMAP_NOUT + j]);
        fputc('\n', fp);
    }
    fprintf(fp, "end\n");
    if (ferror(fp)) {
        ef_atomic_abort(af);
        return ef_error_set(EF_ERR_IO, "%s: write failed", path);
    }
    return ef_atomic_commit(af);
}
