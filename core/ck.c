#include "core/ck.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/image.h"
#include "core/fsutil.h"
#include "core/textio.h"

#define CK_MAX_BYTES (1u << 20)
#define CK_MAX_COORD 1e7

int ef_ck_landmarks_parse(const char *text, size_t len, const char *path, EfShape *out)
{
    int rc = 0;
    EfLines r;
    char *line, *f[4];
    EfShape s;
    char *buf = ef_malloc(len + 1);
    if (!buf) return EF_ERR_NOMEM;
    memcpy(buf, text, len);
    buf[len] = '\0';
    if ((rc = ef_lines_init(&r, buf, len, path)) != 0) goto done;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        line = ef_lines_next(&r);
        if (!line) {
            rc = i == 0 ? ef_error_set(EF_ERR_FORMAT, "%s:1: empty file, expected %d lines 'x y'", path, EF_SHAPE_N)
                        : ef_error_set(EF_ERR_FORMAT, "%s:%d: file ends after %d of %d points", path, r.line + 1, i,
                                       EF_SHAPE_N);
            goto done;
        }
        int nf = ef_split(line, ' ', f, 4);
        if (nf != 2 || !ef_parse_double(f[0], &s.x[i]) || !ef_parse_double(f[1], &s.y[i])) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected two finite numbers 'x y' for point %d of %d", path,
                              r.line, i + 1, EF_SHAPE_N);
            goto done;
        }
        if (fabs(s.x[i]) > CK_MAX_COORD || fabs(s.y[i]) > CK_MAX_COORD) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: coordinate beyond +-%g", path, r.line, CK_MAX_COORD);
            goto done;
        }
    }
    if ((line = ef_lines_next_nonblank(&r)) != NULL) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: more than %d points (expected exactly %d lines)", path, r.line,
                          EF_SHAPE_N, EF_SHAPE_N);
        goto done;
    }
    *out = s;
done:
    free(buf);
    return rc;
}

EF_PARSED_READ(ef_ck_landmarks_read, ef_ck_landmarks_parse, EfShape, CK_MAX_BYTES)

int ef_ck_emotion_parse(const char *text, size_t len, const char *path, int *code)
{
    int rc = 0;
    EfLines r;
    char *line;
    double v;
    char *buf = ef_lines_copy(&r, text, len, path);
    if (!buf) return ef_error_code();
    if (!(line = ef_lines_first(&r, path, "one emotion code 0..7"))) {
        rc = ef_error_code();
        goto done;
    }
    if (!ef_parse_double(line, &v) || v != floor(v) || v < 0 || v > 7) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: expected one emotion code, a whole number 0..7, got '%s'", path, r.line,
                          ef_trim(line));
        goto done;
    }
    if ((line = ef_lines_next_nonblank(&r)) != NULL) {
        rc = ef_error_set(EF_ERR_FORMAT, "%s:%d: unexpected text after the emotion code", path, r.line);
        goto done;
    }
    *code = (int)v;
done:
    free(buf);
    return rc;
}

EF_PARSED_READ(ef_ck_emotion_read, ef_ck_emotion_parse, int, CK_MAX_BYTES)

static const char *const k_emotions[8] = {"neutral", "anger", "contempt", "disgust", "fear", "happy", "sadness", "surprise"};

const char *ef_ck_emotion_name(int code) { return (code >= 0 && code < 8) ? k_emotions[code] : NULL; }

/* ---- tree scan ---- */

static char *join_dup(const char *a, const char *b)
{
    char p[4096];
    if (ef_path_join(p, sizeof p, a, b) != 0) return NULL;
    return ef_strdup(p);
}

static void free_seq(EfCkSeq *s)
{
    for (int i = 0; i < s->n_frames; i++) {
        if (s->frames) free(s->frames[i]);
        if (s->landmarks) free(s->landmarks[i]);
    }
    free(s->frames);
    free(s->landmarks);
    free(s->emotion_path);
    memset(s, 0, sizeof *s);
}

void ef_ck_free_seqs(EfCkSeq *seqs, int n)
{
    if (!seqs) return;
    for (int i = 0; i < n; i++) free_seq(&seqs[i]);
    free(seqs);
}

/* Fills one sequence from its image folder; lmdir / emodir may not exist. */
static int scan_seq(const char *imgdir, const char *lmdir, const char *emodir, EfCkSeq *s)
{
    int rc = 0;
    char **names = NULL, **lms = NULL, **emos = NULL;
    int nn = 0, nl = 0, ne = 0;
    if ((rc = ef_list_dir(imgdir, NULL, &names, &nn)) != 0) goto done;
    int nimg = 0;
    for (int i = 0; i < nn; i++) nimg += ef_image_is_image_name(names[i]);
    if (nimg == 0) goto done; /* not a sequence */
    if (ef_is_dir(lmdir) && (rc = ef_list_dir(lmdir, "_landmarks.txt", &lms, &nl)) != 0) goto done;
    if (ef_is_dir(emodir)) {
        if ((rc = ef_list_dir(emodir, "_emotion.txt", &emos, &ne)) != 0) goto done;
        if (ne > 1) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s: %d emotion files, expected at most one", emodir, ne);
            goto done;
        }
    }
    s->frames = ef_calloc((size_t)nimg, sizeof *s->frames);
    s->landmarks = ef_calloc((size_t)nimg, sizeof *s->landmarks);
    if (!s->frames || !s->landmarks) { rc = EF_ERR_NOMEM; goto done; }
    for (int i = 0; i < nn; i++) {
        if (!ef_image_is_image_name(names[i])) continue;
        int k = s->n_frames;
        s->frames[k] = join_dup(imgdir, names[i]);
        s->n_frames++;
        if (!s->frames[k]) { rc = ef_error_code() ? ef_error_code() : EF_ERR_NOMEM; goto done; }
        /* S005_001_00000001.png -> S005_001_00000001_landmarks.txt */
        char want[512];
        const char *dot = strrchr(names[i], '.');
        snprintf(want, sizeof want, "%.*s_landmarks.txt", (int)(dot - names[i]), names[i]);
        for (int j = 0; j < nl; j++)
            if (strcmp(lms[j], want) == 0) {
                s->landmarks[k] = join_dup(lmdir, lms[j]);
                if (!s->landmarks[k]) { rc = EF_ERR_NOMEM; goto done; }
                break;
            }
    }
    if (ne == 1 && !(s->emotion_path = join_dup(emodir, emos[0]))) { rc = EF_ERR_NOMEM; goto done; }
done:
    ef_free_names(names, nn);
    ef_free_names(lms, nl);
    ef_free_names(emos, ne);
    return rc;
}

/* out = a/b/c, EF_ERR_RANGE when it does not fit */
static int path3(char *out, size_t outsz, const char *a, const char *b, const char *c)
{
    int w = c ? snprintf(out, outsz, "%s/%s/%s", a, b, c) : snprintf(out, outsz, "%s/%s", a, b);
    if (w < 0 || (size_t)w >= outsz) return ef_error_set(EF_ERR_RANGE, "path too long under %s", a);
    return 0;
}

int ef_ck_scan(const char *root, EfCkSeq **seqs, int *n)
{
    int rc = 0, cnt = 0, cap = 0;
    EfCkSeq *v = NULL;
    char **subs = NULL, **sq = NULL;
    int ns = 0, nq = 0;
    char img[4096], p[4096], lm[4096], emo[4096];
    *seqs = NULL;
    *n = 0;
    if ((rc = ef_path_join(img, sizeof img, root, "cohn-kanade-images")) != 0) return rc;
    if (!ef_is_dir(img))
        return ef_error_set(EF_ERR_NOTFOUND, "%s: not a CK+ tree (expected the folder cohn-kanade-images/)", root);
    if ((rc = ef_list_subdirs(img, &subs, &ns)) != 0) goto done;
    for (int i = 0; i < ns; i++) {
        if ((rc = path3(p, sizeof p, img, subs[i], NULL)) != 0) goto done;
        if ((rc = ef_list_subdirs(p, &sq, &nq)) != 0) goto done;
        for (int j = 0; j < nq; j++) {
            EfCkSeq *nv = ef_grow_array(v, &cap, cnt + 1, sizeof *nv, 64);
            if (!nv) { rc = EF_ERR_NOMEM; goto done; }
            v = nv;
            EfCkSeq *s = &v[cnt];
            memset(s, 0, sizeof *s);
            int w1 = snprintf(s->id, sizeof s->id, "%s_%s", subs[i], sq[j]);
            int w2 = snprintf(s->subject, sizeof s->subject, "%s", subs[i]);
            if (w1 < 0 || (size_t)w1 >= sizeof s->id || w2 < 0 || (size_t)w2 >= sizeof s->subject) {
                rc = ef_error_set(EF_ERR_FORMAT, "%s/%s/%s: subject or sequence name too long", img, subs[i], sq[j]);
                goto done;
            }
            char sd[4096], lr[4096], er[4096];
            if ((rc = path3(sd, sizeof sd, p, sq[j], NULL)) != 0 || (rc = path3(lr, sizeof lr, root, "Landmarks", NULL)) != 0 ||
                (rc = path3(er, sizeof er, root, "Emotion", NULL)) != 0 || (rc = path3(lm, sizeof lm, lr, subs[i], sq[j])) != 0 ||
                (rc = path3(emo, sizeof emo, er, subs[i], sq[j])) != 0)
                goto done;
            rc = scan_seq(sd, lm, emo, s);
            if (rc) {
                free_seq(s);
                goto done;
            }
            if (s->n_frames > 0) cnt++;
            else free_seq(s);
        }
        ef_free_names(sq, nq);
        sq = NULL;
        nq = 0;
    }
    /* subjects and sequences were listed sorted, so ids are sorted */
    *seqs = v;
    *n = cnt;
    v = NULL;
done:
    ef_ck_free_seqs(v, cnt);
    ef_free_names(subs, ns);
    ef_free_names(sq, nq);
    return rc;
}
