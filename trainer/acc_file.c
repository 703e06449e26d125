/* SS_DBN accumulator files ("emofap-ssdbn-acc 1", docs/formats.md): write, parse, read. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "trainer/ssdbn_internal.h"

int ef_ssdbn_acc_write(const EfSsdbnAcc *a, const char *path)
{
    EfAtomicFile *f = ef_atomic_open(path);
    if (!f) return ef_error_code();
    FILE *fp = ef_atomic_stream(f);
    const EfSsdbn *m = a->m;
    fprintf(fp, "emofap-ssdbn-acc 1\n");
    ef_ssdbn_print(m, fp);
    fprintf(fp, "totals %.17g %ld %d %d\n", a->loglik, a->frames, a->seqs, a->skipped);
    fprintf(fp, "stay");
    for (int s = 0; s < m->S; s++) fprintf(fp, " %.17g", a->stay[s]);
    fprintf(fp, "\nden");
    for (int s = 0; s < m->S; s++) fprintf(fp, " %.17g", a->den[s]);
    fprintf(fp, "\n");
    for (int k = 0; k < 2; k++)
        for (int g = 0; g < m->S * m->M[k]; g++) {
            fprintf(fp, "occ %s %d %d %.17g\nsx", k ? "v" : "e", g / m->M[k], g % m->M[k], a->occ[k][g]);
            for (int d = 0; d < m->D[k]; d++) fprintf(fp, " %.17g", a->sx[k][(size_t)g * m->D[k] + d]);
            fprintf(fp, "\nsxx");
            for (size_t c = 0; c < ef_ssdbn_csize(m, k); c++)
                fprintf(fp, " %.17g", a->sxx[k][(size_t)g * ef_ssdbn_csize(m, k) + c]);
            fprintf(fp, "\n");
        }
    fprintf(fp, "end\n");
    if (ferror(fp)) {
        ef_atomic_abort(f);
        return ef_error_set(EF_ERR_IO, "%s: write error", path);
    }
    return ef_atomic_commit(f);
}

static int read_vals(EfLines *r, const char *path, const char *key, int first_extra, int count, double *out,
                     char **f, int maxf)
{
    char *line = ef_lines_next_nonblank(r);
    if (!line) return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '%s', got end of file", path, r->line + 1, key);
    int nf = ef_split(line, ' ', f, maxf);
    if (nf < 1 || strcmp(f[0], key))
        return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected '%s'", path, r->line, key);
    if (nf != 1 + first_extra + count)
        return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected %d values after '%s', got %d", path, r->line,
                            first_extra + count, key, nf - 1);
    for (int i = 0; i < count; i++)
        if (!ef_ssdbn_parse_num(f[1 + first_extra + i], &out[i]))
            return ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a finite number, got '%.40s'", path, r->line,
                                f[1 + first_extra + i]);
    return 0;
}

EF_PARSED_READ_NEW(ef_ssdbn_acc_read, ef_ssdbn_acc_parse, EfSsdbnAcc, (size_t)512 << 20)

int ef_ssdbn_acc_parse(const char *data, size_t len, const char *path, EfSsdbnAcc **out)
{
    int rc = 0;
    char *text = NULL, **f = NULL;
    EfSsdbn *m = NULL;
    EfSsdbnAcc *a = NULL;
    EfLines r;
    const int maxf = EF_SSDBN_MAX_DIM * EF_SSDBN_MAX_DIM + 8;
    *out = NULL;
    if (!(text = ef_malloc(len + 1))) return EF_ERR_NOMEM;
    memcpy(text, data, len);
    text[len] = '\0';
    if (!(f = ef_malloc_array((size_t)maxf + 1, sizeof(char *)))) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    if ((rc = ef_lines_init(&r, text, len, path))) goto done;
    char *line = ef_lines_next_nonblank(&r);
    if (!line || strcmp(ef_trim(line), "emofap-ssdbn-acc 1") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'emofap-ssdbn-acc 1'", path, r.line);
        goto done;
    }
    if ((rc = ef_ssdbn_parse_lines(&r, path, &m))) goto done;
    if (!(a = ef_ssdbn_acc_alloc(m, 0))) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    a->m = m;
    m = NULL;
    line = ef_lines_next_nonblank(&r);
    int nf = line ? ef_split(line, ' ', f, maxf) : 0;
    long fr, sq, sk;
    if (nf != 5 || strcmp(f[0], "totals") || !ef_ssdbn_parse_num(f[1], &a->loglik) || !ef_parse_int(f[2], &fr) ||
        !ef_parse_int(f[3], &sq) || !ef_parse_int(f[4], &sk) || fr < 0 || sq < 0 || sk < 0 || sq > 1000000000L ||
        sk > 1000000000L) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'totals LOGLIK FRAMES SEQS SKIPPED'", path, r.line);
        goto done;
    }
    a->frames = fr;
    a->seqs = (int)sq;
    a->skipped = (int)sk;
    const EfSsdbn *am = a->m;
    if ((rc = read_vals(&r, path, "stay", 0, am->S, a->stay, f, maxf))) goto done;
    if ((rc = read_vals(&r, path, "den", 0, am->S, a->den, f, maxf))) goto done;
    for (int k = 0; k < 2; k++)
        for (int g = 0; g < am->S * am->M[k]; g++) {
            double o;
            line = ef_lines_next_nonblank(&r);
            nf = line ? ef_split(line, ' ', f, maxf) : 0;
            char ws[16], wj[16];
            snprintf(ws, sizeof ws, "%d", g / am->M[k]);
            snprintf(wj, sizeof wj, "%d", g % am->M[k]);
            if (nf != 5 || strcmp(f[0], "occ") || strcmp(f[1], k ? "v" : "e") || strcmp(f[2], ws) ||
                strcmp(f[3], wj) || !ef_ssdbn_parse_num(f[4], &o) || o < 0) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'occ %s %s %s OCC'", path, r.line, k ? "v" : "e", ws,
                                  wj);
                goto done;
            }
            a->occ[k][g] = o;
            if ((rc = read_vals(&r, path, "sx", 0, am->D[k], a->sx[k] + (size_t)g * am->D[k], f, maxf))) goto done;
            if ((rc = read_vals(&r, path, "sxx", 0, (int)ef_ssdbn_csize(am, k),
                                a->sxx[k] + (size_t)g * ef_ssdbn_csize(am, k), f, maxf)))
                goto done;
        }
    line = ef_lines_next_nonblank(&r);
    if (!line || strcmp(ef_trim(line), "end") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected 'end'", path, r.line);
        goto done;
    }
    if (ef_lines_next_nonblank(&r)) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: unexpected text after 'end'", path, r.line);
        goto done;
    }
done:
    free(text);
    free(f);
    ef_ssdbn_free(m);
    if (rc) {
        ef_ssdbn_acc_free(a);
        return rc;
    }
    *out = a;
    return 0;
}
