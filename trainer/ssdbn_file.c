/* SS_DBN model file ("emofap-ssdbn 1|2", docs/formats.md): print, write, parse, read. */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/textio.h"
#include "trainer/ssdbn_internal.h"

/* smallest variance a model file may hold (values are FAPU or [-1, 1] ratings) */
#define EF_SSDBN_MIN_VARIANCE 1e-10

static const char *k_sname[2] = {"e", "v"};

int ef_ssdbn_print(const EfSsdbn *m, FILE *fp)
{
    fprintf(fp, "emofap-ssdbn %d\n", m->bidir ? 2 : 1); /* 2 only for a chain that goes back */
    fprintf(fp, "emotion %s\n", m->emotion[0] ? m->emotion : "-");
    fprintf(fp, "states %d\n", m->S);
    fprintf(fp, "end_last %d\n", m->end_last);
    fprintf(fp, "deltas %d\n", m->deltas);
    if (m->traces[0]) fprintf(fp, "traces %s\n", m->traces); /* optional: absent in older files */
    for (int k = 0; k < 2; k++)
        fprintf(fp, "stream %s dim %d mixtures %d cov %s weight %.17g\n", k_sname[k], m->D[k], m->M[k],
                m->full[k] ? "full" : "diag", m->w[k]);
    for (int k = 0; k < 2; k++) {
        fprintf(fp, "floor %s", k_sname[k]);
        for (int d = 0; d < m->D[k]; d++) fprintf(fp, " %.17g", m->floor[k][d]);
        fprintf(fp, "\n");
    }
    fprintf(fp, "self_loop");
    for (int s = 0; s < m->S; s++) fprintf(fp, " %.17g", m->aii[s]);
    fprintf(fp, "\n");
    if (m->bidir) {
        fprintf(fp, "down");
        for (int s = 0; s < m->S; s++) fprintf(fp, " %.17g", m->adown[s]);
        fprintf(fp, "\n");
    }
    for (int k = 0; k < 2; k++)
        for (int s = 0; s < m->S; s++)
            for (int j = 0; j < m->M[k]; j++) {
                int g = s * m->M[k] + j;
                size_t C = ef_ssdbn_csize(m, k);
                fprintf(fp, "gaussian %s %d %d logw %.17g\n", k_sname[k], s, j, m->logw[k][g]);
                fprintf(fp, "mean");
                for (int d = 0; d < m->D[k]; d++) fprintf(fp, " %.17g", m->mean[k][(size_t)g * m->D[k] + d]);
                fprintf(fp, "\ncov");
                for (size_t c = 0; c < C; c++) fprintf(fp, " %.17g", m->cov[k][(size_t)g * C + c]);
                fprintf(fp, "\n");
            }
    fprintf(fp, "end\n");
    return ferror(fp) ? ef_error_set(EF_ERR_IO, "ssdbn: write error") : 0;
}

int ef_ssdbn_write(const EfSsdbn *m, const char *path)
{
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    if (ef_ssdbn_print(m, ef_atomic_stream(f)) != 0) {
        ef_atomic_abort(f);
        return ef_error_set(EF_ERR_IO, "%s: write error", path);
    }
    return ef_atomic_commit(f);
}

int ef_ssdbn_to_text(const EfSsdbn *m, char **text, size_t *len)
{
    char *buf = NULL;
    size_t n = 0;
    FILE *fp = open_memstream(&buf, &n);
    if (!fp) return ef_error_set(EF_ERR_NOMEM, "ssdbn: cannot open a memory stream");
    ef_ssdbn_print(m, fp);
    if (fclose(fp) != 0 || !buf) {
        free(buf);
        return ef_error_set(EF_ERR_NOMEM, "ssdbn: out of memory");
    }
    *text = buf;
    if (len) *len = n;
    return 0;
}

/* Strict double: decimal notation, finite; accepts subnormal results (a %.17g round trip). */
int ef_ssdbn_parse_num(const char *s, double *out)
{
    if (!*s) return 0;
    for (const char *p = s; *p; p++)
        if (!(isdigit((unsigned char)*p) || *p == '.' || *p == '-' || *p == '+' || *p == 'e' || *p == 'E')) return 0;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || !isfinite(v)) return 0;
    *out = v;
    return 1;
}

/* Reads the next non-blank line, splits on blanks; key must match fields[0]. */
static int next_fields(EfLines *r, const char *path, const char *key, char **f, int max, int *nf)
{
    char *line = ef_lines_next_nonblank(r);
    if (!line) return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '%s', got end of file", path, r->line + 1, key);
    int n = ef_split(line, ' ', f, max);
    if (n < 1 || strcmp(f[0], key) != 0)
        return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '%s', got '%.40s'", path, r->line, key, n ? f[0] : "");
    if (n > max) return ef_error_set(EF_ERR_FORMAT, "%s:%d: too many fields on a '%s' line", path, r->line, key);
    *nf = n;
    return 0;
}

static int want_int(const char *path, int line, const char *s, const char *what, long lo, long hi, int *out)
{
    long v;
    if (!ef_parse_int(s, &v) || v < lo || v > hi)
        return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected %s in %ld..%ld, got '%.40s'", path, line, what, lo, hi, s);
    *out = (int)v;
    return 0;
}

static int want_nums(const char *path, int line, char **f, int nf, int first, int count, const char *what,
                     double *out)
{
    if (nf - first != count)
        return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected %d %s values, got %d", path, line, count, what, nf - first);
    for (int i = 0; i < count; i++)
        if (!ef_ssdbn_parse_num(f[first + i], &out[i]))
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a finite number for %s, got '%.40s'", path, line,
                                what, f[first + i]);
    return 0;
}

#define MAXF (EF_SSDBN_MAX_DIM * EF_SSDBN_MAX_DIM + 8)

int ef_ssdbn_parse_lines(EfLines *r, const char *path, EfSsdbn **out)
{
    int rc = 0, nf = 0;
    EfSsdbn *m = NULL;
    char **f = ef_malloc_array(MAXF + 1, sizeof(char *));
    double *vals = ef_malloc_array(MAXF, sizeof(double));
    char emotion[32] = "";
    int S = 0, end_last = 1, deltas = 0, D[2], M[2], full[2], version = 1;
    double w[2];
    *out = NULL;
    if (!f || !vals) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    if ((rc = next_fields(r, path, "emofap-ssdbn", f, MAXF, &nf))) goto done;
    if (nf != 2 || (strcmp(f[1], "1") != 0 && strcmp(f[1], "2") != 0)) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected version 1 or 2 ('emofap-ssdbn 1')", path, r->line);
        goto done;
    }
    version = f[1][0] - '0';
    if ((rc = next_fields(r, path, "emotion", f, MAXF, &nf))) goto done;
    if (nf != 2 || (strcmp(f[1], "-") != 0 && !ef_ssdbn_valid_name(f[1]))) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'emotion NAME' ([A-Za-z0-9_.-], or -)", path, r->line);
        goto done;
    }
    if (strcmp(f[1], "-") != 0) memcpy(emotion, f[1], strlen(f[1]) + 1); /* <= 31 chars: valid_name */
    if ((rc = next_fields(r, path, "states", f, MAXF, &nf))) goto done;
    if (nf != 2) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'states S'", path, r->line);
        goto done;
    }
    if ((rc = want_int(path, r->line, f[1], "states", 1, EF_SSDBN_MAX_STATES, &S))) goto done;
    if ((rc = next_fields(r, path, "end_last", f, MAXF, &nf))) goto done;
    if (nf != 2 || (rc = want_int(path, r->line, f[1], "end_last", 0, 1, &end_last))) {
        if (!rc) rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'end_last 0|1'", path, r->line);
        goto done;
    }
    if ((rc = next_fields(r, path, "deltas", f, MAXF, &nf))) goto done;
    if (nf != 2 || (rc = want_int(path, r->line, f[1], "deltas", 0, 1, &deltas))) {
        if (!rc) rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'deltas 0|1'", path, r->line);
        goto done;
    }
    /* optional 'traces LABEL...' (how the training (E, A) were made), then the streams */
    char *line = ef_lines_next_nonblank(r);
    if (!line) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'stream', got end of file", path, r->line + 1);
        goto done;
    }
    char traces[96] = "";
    if (!strncmp(line, "traces ", 7)) {
        const char *v = ef_trim(line + 7);
        if (strlen(v) >= sizeof traces) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: the traces label is longer than %zu characters", path, r->line, sizeof traces - 1);
            goto done;
        }
        memcpy(traces, v, strlen(v) + 1);
        line = NULL;
    }
    for (int k = 0; k < 2; k++) {
        if (line) {
            nf = ef_split(line, ' ', f, MAXF);
            line = NULL;
            if (nf < 1 || strcmp(f[0], "stream") != 0) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'traces LABEL' or 'stream', got '%.40s'", path, r->line,
                                  nf ? f[0] : "");
                goto done;
            }
        } else if ((rc = next_fields(r, path, "stream", f, MAXF, &nf))) {
            goto done;
        }
        if (nf != 10 || strcmp(f[1], k_sname[k]) || strcmp(f[2], "dim") || strcmp(f[4], "mixtures") ||
            strcmp(f[6], "cov") || strcmp(f[8], "weight")) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'stream %s dim D mixtures M cov diag|full weight W'",
                              path, r->line, k_sname[k]);
            goto done;
        }
        if ((rc = want_int(path, r->line, f[3], "dim", 1, EF_SSDBN_MAX_DIM, &D[k]))) goto done;
        if ((rc = want_int(path, r->line, f[5], "mixtures", 1, EF_SSDBN_MAX_MIX, &M[k]))) goto done;
        if (!strcmp(f[7], "diag"))
            full[k] = 0;
        else if (!strcmp(f[7], "full"))
            full[k] = 1;
        else {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected cov diag or full, got '%.20s'", path, r->line, f[7]);
            goto done;
        }
        if (!ef_ssdbn_parse_num(f[9], &w[k]) || w[k] < 0) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a stream weight >= 0, got '%.40s'", path, r->line, f[9]);
            goto done;
        }
    }
    m = ef_ssdbn_new(S, M[0], M[1], D[0], D[1], full[0], full[1]);
    if (!m) {
        rc = ef_error_code();
        goto done;
    }
    m->w[0] = w[0];
    m->w[1] = w[1];
    m->end_last = end_last;
    memcpy(m->emotion, emotion, sizeof m->emotion); /* ef_ssdbn_valid_name() checked length <= 31 */
    if (traces[0] && ef_ssdbn_set_traces(m, traces) != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s: the traces label: printable characters and single blanks only", path);
        goto done;
    }
    if (deltas && ef_ssdbn_set_deltas(m, 1)) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: deltas 1 needs dim_v divisible by 3, got %d", path, r->line, D[1]);
        goto done;
    }
    for (int k = 0; k < 2; k++) {
        if ((rc = next_fields(r, path, "floor", f, MAXF, &nf))) goto done;
        if (nf < 2 || strcmp(f[1], k_sname[k])) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'floor %s ...'", path, r->line, k_sname[k]);
            goto done;
        }
        if ((rc = want_nums(path, r->line, f, nf, 2, D[k], "floor", vals))) goto done;
        for (int d = 0; d < D[k]; d++)
            if (vals[d] < 0) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: variance floor must be >= 0", path, r->line);
                goto done;
            }
        memcpy(m->floor[k], vals, (size_t)D[k] * sizeof(double));
    }
    if ((rc = next_fields(r, path, "self_loop", f, MAXF, &nf))) goto done;
    if ((rc = want_nums(path, r->line, f, nf, 1, S, "self_loop", vals))) goto done;
    if (version == 1) {
        for (int s = 0; s < S; s++) {
            if (s < S - 1 ? !(vals[s] > 0 && vals[s] < 1) : vals[s] != 1.0) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: self-loop %d must be in (0, 1) (the last one 1), got %.17g",
                                  path, r->line, s, vals[s]);
                goto done;
            }
            m->aii[s] = vals[s];
        }
    } else {
        double stay[EF_SSDBN_MAX_STATES];
        memcpy(stay, vals, (size_t)S * sizeof(double));
        if ((rc = next_fields(r, path, "down", f, MAXF, &nf))) goto done;
        if ((rc = want_nums(path, r->line, f, nf, 1, S, "down", vals))) goto done;
        for (int s = 0; s < S; s++)
            if (ef_ssdbn_set_transitions(m, s, stay[s], vals[s])) {
                rc = ef_error_set(EF_ERR_FORMAT,
                                  "%s:%d: state %d: stay %.17g and down %.17g are not transition probabilities "
                                  "(stay > 0, down >= 0, 0 for state 0, stay + down < 1, = 1 for the last state)",
                                  path, r->line, s, stay[s], vals[s]);
                goto done;
            }
        if (!m->bidir) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: version 2 needs some down probability > 0", path, r->line);
            goto done;
        }
    }
    for (int k = 0; k < 2; k++)
        for (int s = 0; s < S; s++) {
            double lse_max = -INFINITY;
            double lw[EF_SSDBN_MAX_MIX];
            for (int j = 0; j < M[k]; j++) {
                if ((rc = next_fields(r, path, "gaussian", f, MAXF, &nf))) goto done;
                char want_s[16], want_j[16];
                snprintf(want_s, sizeof want_s, "%d", s);
                snprintf(want_j, sizeof want_j, "%d", j);
                if (nf != 6 || strcmp(f[1], k_sname[k]) || strcmp(f[2], want_s) || strcmp(f[3], want_j) ||
                    strcmp(f[4], "logw")) {
                    rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'gaussian %s %d %d logw W'", path, r->line,
                                      k_sname[k], s, j);
                    goto done;
                }
                if (!ef_ssdbn_parse_num(f[5], &lw[j]) || lw[j] > 0) {
                    rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a log weight <= 0, got '%.40s'", path, r->line,
                                      f[5]);
                    goto done;
                }
                if (lw[j] > lse_max) lse_max = lw[j];
                double mean[EF_SSDBN_MAX_DIM];
                if ((rc = next_fields(r, path, "mean", f, MAXF, &nf))) goto done;
                if ((rc = want_nums(path, r->line, f, nf, 1, D[k], "mean", mean))) goto done;
                if ((rc = next_fields(r, path, "cov", f, MAXF, &nf))) goto done;
                int C = full[k] ? D[k] * D[k] : D[k];
                if ((rc = want_nums(path, r->line, f, nf, 1, C, "cov", vals))) goto done;
                /* a variance below EF_SSDBN_MIN_VARIANCE (docs/formats.md) makes a density that
                 * underflows for every observation: refuse it here, not at scoring time */
                for (int a = 0; a < D[k]; a++) {
                    double v = full[k] ? vals[a * D[k] + a] : vals[a];
                    if (!(v >= EF_SSDBN_MIN_VARIANCE)) {
                        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: variance %g of dimension %d is below the floor %g", path,
                                          r->line, v, a + 1, EF_SSDBN_MIN_VARIANCE);
                        goto done;
                    }
                }
                if (full[k]) {
                    for (int a = 0; a < D[k]; a++)
                        for (int b = a + 1; b < D[k]; b++)
                            if (vals[a * D[k] + b] != vals[b * D[k] + a]) {
                                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: covariance is not symmetric", path, r->line);
                                goto done;
                            }
                }
                if (ef_ssdbn_set_gaussian(m, k, s, j, mean, vals) != 0) {
                    rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: covariance is not positive definite", path, r->line);
                    goto done;
                }
                m->logw[k][s * M[k] + j] = lw[j];
            }
            double sum = 0;
            for (int j = 0; j < M[k]; j++) sum += exp(lw[j] - lse_max);
            double lse = lse_max + log(sum);
            if (fabs(lse) > 1e-6) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: mixture weights of stream %s state %d sum to %.17g, not 1",
                                  path, r->line, k_sname[k], s, exp(lse));
                goto done;
            }
        }
    if ((rc = next_fields(r, path, "end", f, MAXF, &nf))) goto done;
    if (nf != 1) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'end'", path, r->line);
        goto done;
    }
done:
    free(f);
    free(vals);
    if (rc) {
        ef_ssdbn_free(m);
        return rc;
    }
    *out = m;
    return 0;
}

int ef_ssdbn_parse(const char *text, size_t len, const char *path, EfSsdbn **out)
{
    int rc = 0;
    char *buf = NULL;
    EfLines r;
    *out = NULL;
    buf = ef_malloc(len + 1);
    if (!buf) return EF_ERR_NOMEM;
    memcpy(buf, text, len);
    buf[len] = '\0';
    if ((rc = ef_lines_init(&r, buf, len, path))) goto done;
    if ((rc = ef_ssdbn_parse_lines(&r, path, out))) goto done;
    if (ef_lines_next_nonblank(&r)) {
        ef_ssdbn_free(*out);
        *out = NULL;
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: unexpected text after 'end'", path, r.line);
    }
done:
    free(buf);
    return rc;
}

EF_PARSED_READ_NEW(ef_ssdbn_read, ef_ssdbn_parse, EfSsdbn, (size_t)256 << 20)
