#include "core/fap.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/textio.h"
#include "core/obs.h"

#define FAP_MAX_BYTES (256u << 20)
#define FAP_MAX_FRAMES 10000000
#define FAP_MAX_VALUE 100000L
#define FAP_MAX_FPS 1000.0

EfFapSeq *ef_fap_new(int n_frames, double fps, const char *name)
{
    if (n_frames < 0 || n_frames > FAP_MAX_FRAMES) {
        ef_error_set(EF_ERR_RANGE, "ef_fap_new: %d frames out of range 0..%d", n_frames, FAP_MAX_FRAMES);
        return NULL;
    }
    if (!(fps > 0 && fps <= FAP_MAX_FPS)) {
        ef_error_set(EF_ERR_RANGE, "ef_fap_new: fps %g out of range (0, %g]", fps, FAP_MAX_FPS);
        return NULL;
    }
    EfFapSeq *f = ef_calloc(1, sizeof *f);
    if (!f) return NULL;
    size_t cells = (size_t)(n_frames ? n_frames : 1) * EF_FAP_COUNT;
    f->mask = ef_calloc(cells, 1);
    f->value = ef_calloc(cells, sizeof *f->value);
    if (!f->mask || !f->value) {
        ef_fap_free(f);
        return NULL;
    }
    f->n_frames = n_frames;
    f->fps = fps;
    const char *nm = (name && *name) ? name : "emofap";
    size_t k = 0;
    for (; nm[k] && k < sizeof f->name - 1; k++)
        f->name[k] = (isspace((unsigned char)nm[k]) || !isprint((unsigned char)nm[k])) ? '_' : nm[k];
    f->name[k] = '\0';
    return f;
}

void ef_fap_free(EfFapSeq *f)
{
    if (!f) return;
    free(f->mask);
    free(f->value);
    free(f);
}

int ef_fap_parse(const char *text, size_t len, const char *path, EfFapSeq **out)
{
    int rc = 0;
    EfFapSeq *f = NULL;
    EfLines r;
    char *line;
    char *tok[EF_FAP_COUNT + 2];
    long nframes = 0;
    double fps = 0;
    long first = 0;
    char *buf = ef_malloc(len + 1);
    *out = NULL;
    if (!buf) return EF_ERR_NOMEM;
    memcpy(buf, text, len);
    buf[len] = '\0';
    if ((rc = ef_lines_init(&r, buf, len, path)) != 0) goto done;
    line = ef_lines_next_content(&r);
    if (!line) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:1: empty file, expected the header '2.1 name fps nframes'", path);
        goto done;
    }
    if (ef_split(line, ' ', tok, 5) != 4 || strcmp(tok[0], "2.1") != 0) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected the header '2.1 name fps nframes'", path, r.line);
        goto done;
    }
    if (strlen(tok[1]) >= sizeof f->name) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: sequence name longer than %zu characters", path, r.line,
                          sizeof f->name - 1);
        goto done;
    }
    if (!ef_parse_double(tok[2], &fps) || !(fps > 0 && fps <= FAP_MAX_FPS)) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a frame rate in (0, %g], got '%s'", path, r.line,
                          FAP_MAX_FPS, tok[2]);
        goto done;
    }
    if (!ef_parse_int(tok[3], &nframes) || nframes < 1 || nframes > FAP_MAX_FRAMES) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a frame count 1..%d, got '%s'", path, r.line,
                          FAP_MAX_FRAMES, tok[3]);
        goto done;
    }
    /* each frame takes at least two lines of 68+ characters: refuse counts the text cannot hold
     * before allocating */
    if ((size_t)nframes > len / 100 + 1) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: header says %ld frames but the file is only %zu bytes", path,
                          r.line, nframes, len);
        goto done;
    }
    f = ef_fap_new((int)nframes, fps, tok[1]);
    if (!f) { rc = ef_error_code(); goto done; }
    snprintf(f->name, sizeof f->name, "%s", tok[1]);
    for (long t = 0; t < nframes; t++) {
        unsigned char *m = f->mask + t * EF_FAP_COUNT;
        int *v = f->value + t * EF_FAP_COUNT;
        line = ef_lines_next_content(&r);
        if (!line) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: file ends after %ld of %ld frames, expected a mask line", path,
                              r.line + 1, t, nframes);
            goto done;
        }
        int nt = ef_split(line, ' ', tok, EF_FAP_COUNT + 1);
        if (nt != EF_FAP_COUNT) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a mask line of %d flags (0/1) for frame %ld, got %d fields",
                              path, r.line, EF_FAP_COUNT, t, nt);
            goto done;
        }
        int nset = 0;
        for (int k = 0; k < EF_FAP_COUNT; k++) {
            if (strcmp(tok[k], "0") != 0 && strcmp(tok[k], "1") != 0) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: mask flag %d: expected 0 or 1, got '%s'", path, r.line, k + 1,
                                  tok[k]);
                goto done;
            }
            m[k] = tok[k][0] == '1';
            nset += m[k];
        }
        /* FAP 1 (viseme) and 2 (expression) carry several values each in MPEG-4 (selects,
         * intensities, blend): not low-level displacements, and not supported here */
        if (m[0] || m[1]) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: mask sets high-level FAP %d (%s), which emofap does not read; expected 0 for FAPs 1 and 2",
                              path, r.line, m[0] ? 1 : 2, m[0] ? "viseme" : "expression");
            goto done;
        }
        line = ef_lines_next_content(&r);
        if (!line) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: file ends after the mask of frame %ld, expected its values", path,
                              r.line + 1, t);
            goto done;
        }
        char *vt[EF_FAP_COUNT + 2];
        nt = ef_split(line, ' ', vt, EF_FAP_COUNT + 2);
        if (nt != nset + 1) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected the frame number and %d values (one per mask flag set), got %d fields",
                              path, r.line, nset, nt);
            goto done;
        }
        long fr;
        if (!ef_parse_int(vt[0], &fr) || fr < 0 || fr > 2L * FAP_MAX_FRAMES) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected a frame number, got '%s'", path, r.line, vt[0]);
            goto done;
        }
        if (t == 0) first = fr;
        else if (fr != first + t) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected frame number %ld, got %ld", path, r.line, first + t, fr);
            goto done;
        }
        int j = 1;
        for (int k = 0; k < EF_FAP_COUNT; k++) {
            if (!m[k]) continue;
            long val;
            if (!ef_parse_int(vt[j], &val) || val < -FAP_MAX_VALUE || val > FAP_MAX_VALUE) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: FAP %d: expected an integer within +-%ld, got '%s'", path,
                                  r.line, k + 1, FAP_MAX_VALUE, vt[j]);
                goto done;
            }
            v[k] = (int)val;
            j++;
        }
    }
    line = ef_lines_next_content(&r);
    if (line) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: unexpected text after the %ld frames the header announces", path,
                          r.line, nframes);
        goto done;
    }
    *out = f;
    f = NULL;
done:
    ef_fap_free(f);
    free(buf);
    return rc;
}

EF_PARSED_READ_NEW(ef_fap_read, ef_fap_parse, EfFapSeq, FAP_MAX_BYTES)

int ef_fap_write(const char *path, const EfFapSeq *f) { return ef_fap_write_note(path, f, NULL); }

int ef_fap_write_note(const char *path, const EfFapSeq *f, const char *note)
{
    if (note && strpbrk(note, "\r\n")) return ef_error_set(EF_ERR_RANGE, "%s: a FAP file note is one line", path);
    if (!f || f->n_frames < 1) return ef_error_set(EF_ERR_RANGE, "%s: a FAP file needs at least one frame", path);
    if (!(f->fps > 0 && f->fps <= FAP_MAX_FPS))
        return ef_error_set(EF_ERR_RANGE, "%s: fps %g out of range (0, %g]", path, f->fps, FAP_MAX_FPS);
    if (!f->name[0] || strpbrk(f->name, " \t\r\n"))
        return ef_error_set(EF_ERR_RANGE, "%s: the sequence name must be one non-empty word", path);
    for (int t = 0; t < f->n_frames; t++)
        for (int k = 0; k < EF_FAP_COUNT; k++) {
            size_t i = (size_t)t * EF_FAP_COUNT + k;
            if (k < 2 && f->mask[i])
                return ef_error_set(EF_ERR_RANGE, "%s: frame %d sets high-level FAP %d (viseme/expression), which emofap does not write",
                                    path, t, k + 1);
            if (f->mask[i] > 1)
                return ef_error_set(EF_ERR_RANGE, "%s: frame %d FAP %d: mask %d is not 0/1", path, t, k + 1, f->mask[i]);
            if (f->mask[i] && (f->value[i] < -FAP_MAX_VALUE || f->value[i] > FAP_MAX_VALUE))
                return ef_error_set(EF_ERR_RANGE, "%s: frame %d FAP %d: value %d beyond +-%ld", path, t, k + 1,
                                    f->value[i], FAP_MAX_VALUE);
        }
    EfAtomicFile *af = ef_atomic_open(path);
    if (!af) return ef_error_code();
    FILE *fp = ef_atomic_stream(af);
    /* Xface and Greta read the frame rate as a whole number: write it so when it is one */
    if (f->fps == floor(f->fps)) fprintf(fp, "2.1 %s %d %d\n", f->name, (int)f->fps, f->n_frames);
    else fprintf(fp, "2.1 %s %.17g %d\n", f->name, f->fps, f->n_frames);
    for (int t = 0; t < f->n_frames; t++) {
        const unsigned char *m = f->mask + (size_t)t * EF_FAP_COUNT;
        const int *v = f->value + (size_t)t * EF_FAP_COUNT;
        for (int k = 0; k < EF_FAP_COUNT; k++) fprintf(fp, k ? " %d" : "%d", m[k]);
        fprintf(fp, "\n%d", t);
        for (int k = 0; k < EF_FAP_COUNT; k++)
            if (m[k]) fprintf(fp, " %d", v[k]);
        fputc('\n', fp);
    }
    if (note) fprintf(fp, "# %s\n", note); /* a comment line (Xface skips them), after the frames */
    return ef_atomic_commit(af);
}

double ef_fap_clamp(double v) { return v > EF_FAP_MAX_ABS ? EF_FAP_MAX_ABS : v < -EF_FAP_MAX_ABS ? -EF_FAP_MAX_ABS : v; }

int ef_fap_quantize(double v)
{
    if (isnan(v)) return 0;
    return (int)lround(ef_fap_clamp(v));
}

void ef_fap_get12(const EfFapSeq *f, int t, double out[12]) { ef_fap_get12_or(f, t, 0.0, out); }

void ef_fap_get12_or(const EfFapSeq *f, int t, double missing, double out[12])
{
    for (int k = 0; k < EF_OBS_NFAP; k++) {
        const size_t i = (size_t)t * EF_FAP_COUNT + (size_t)ef_obs_fap_ids[k] - 1;
        out[k] = f->mask[i] ? f->value[i] : missing;
    }
}

void ef_fap_set12(EfFapSeq *f, int t, const double v[12])
{
    for (int k = 0; k < EF_OBS_NFAP; k++) {
        const size_t i = (size_t)t * EF_FAP_COUNT + (size_t)ef_obs_fap_ids[k] - 1;
        f->mask[i] = 1;
        f->value[i] = ef_fap_quantize(v[k]);
    }
}
