/* emofap raters: reading a sequence's traces and face, trace files, the corpus (raters.h). */
#include "raters/raters.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "core/stats.h"

#define MAX_TRACES 256
#define TRACE_FILE_MAX (256u << 20)

void ef_raters_face_intensity(const double *fap12, int n, double *out)
{
    for (int t = 0; t < n; t++) {
        const double *v = fap12 + (size_t)t * EF_OBS_NFAP;
        double s = 0;
        for (int q = 0; q < EF_OBS_NFAP; q++) {
            if (ef_obs_fap_ids[q] == 19 || ef_obs_fap_ids[q] == 21) continue; /* eyelids: blinks */
            s += v[q] * v[q];
        }
        out[t] = isfinite(s) ? sqrt(s) : NAN;
    }
}

int ef_raters_seq_face(const EfCorpus *c, const char *id, int n_frames, double **face)
{
    *face = NULL;
    char path[4096];
    int rc = ef_corpus_seq_path(c, id, "faps.fap", path, sizeof path);
    if (rc) return rc;
    if (!ef_is_file(path)) return 0;
    EfFapSeq *fs = NULL;
    if ((rc = ef_fap_read(path, &fs)) != 0) return rc;
    double *rows = ef_malloc_array((size_t)(n_frames > 0 ? n_frames : 1), EF_OBS_NFAP * sizeof(double));
    double *f = ef_malloc_array((size_t)(n_frames > 0 ? n_frames : 1), sizeof *f);
    if (!rows || !f) {
        rc = EF_ERR_NOMEM;
        goto done;
    }
    for (int t = 0; t < n_frames; t++) { /* NAN: a FAP the file does not have, a frame past its end */
        double *v = rows + (size_t)t * EF_OBS_NFAP;
        if (t < fs->n_frames) ef_fap_get12_or(fs, t, NAN, v);
        else
            for (int q = 0; q < EF_OBS_NFAP; q++) v[q] = NAN;
    }
    ef_raters_face_intensity(rows, n_frames, f);
    *face = f;
    f = NULL;
done:
    ef_fap_free(fs);
    free(rows);
    free(f);
    return rc;
}

/* The grid's length for traces at fps: at least n_min, and every trace's last time. */
static int grid_length(const EfTrace *const *tr, int k, double fps, int n_min)
{
    double n = n_min;
    for (int j = 0; j < k; j++)
        if (tr[j]->n > 0) n = fmax(n, floor(tr[j]->time[tr[j]->n - 1] * fps + 1e-6) + 1);
    return n > 10000000 ? 10000000 : (int)n;
}

int ef_raters_seq(const EfCorpus *c, const char *id, const char *extra_rater, const EfTrace *extra,
                  const EfRatersOptions *o, EfRatersResult **out)
{
    *out = NULL;
    char dir[4096], **raters = NULL;
    int nr = 0, k = 0, rc = 0, idx = ef_corpus_lookup(c, id);
    EfTrace *owned[MAX_TRACES] = {NULL};
    const EfTrace *tr[MAX_TRACES];
    const char *names[MAX_TRACES];
    double *face = NULL;
    if (idx < 0) return idx; /* the message names the nearest ids */
    if ((rc = ef_corpus_seq_path(c, id, NULL, dir, sizeof dir)) != 0) return rc;
    if ((rc = ef_trace_list_raters(dir, &raters, &nr)) != 0) return rc;
    int have_extra = 0;
    for (int i = 0; i < nr && k < MAX_TRACES; i++) {
        names[k] = raters[i];
        if (extra && extra_rater && !strcmp(raters[i], extra_rater)) {
            tr[k++] = extra;
            have_extra = 1;
            continue;
        }
        char fn[128], path[4096];
        if ((rc = ef_trace_file_name(raters[i], fn, sizeof fn)) != 0 || (rc = ef_path_join(path, sizeof path, dir, fn)) != 0 ||
            (rc = ef_trace_read(path, &owned[k])) != 0)
            goto done;
        tr[k] = owned[k];
        k++;
    }
    if (extra && extra_rater && !have_extra && k < MAX_TRACES) {
        names[k] = extra_rater;
        tr[k++] = extra;
    }
    if (k == 0) {
        rc = ef_error_set(EF_ERR_NOTFOUND, "%s: no trace.<rater>.csv", dir);
        goto done;
    }
    const double fps = ef_corpus_seq_fps(c, id);
    const int n = grid_length(tr, k, fps, ef_corpus_seq(c, idx)->n_frames);
    if ((rc = ef_raters_seq_face(c, id, n, &face)) != 0) goto done;
    rc = ef_raters_analyse(tr, names, k, 2, fps, n, face, o, out);
    if (rc) ef_error_prefix("%s", id);
done:
    for (int j = 0; j < k; j++) ef_trace_free(owned[j]);
    ef_free_names(raters, nr);
    free(face);
    return rc;
}

/* A CARMA export as a one-axis trace: sample i at its Second, frame i + 1. */
static int read_carma(const char *path, EfTrace **out)
{
    size_t len = 0;
    double *sec = NULL, *val = NULL;
    int n = 0, rc = 0;
    *out = NULL;
    char *text = ef_read_file(path, TRACE_FILE_MAX, &len);
    if (!text) return ef_error_code();
    rc = ef_carma_parse(text, len, path, &sec, &val, &n);
    free(text);
    if (rc) return rc;
    EfTrace *t = ef_trace_new(n);
    if (!t) {
        rc = ef_error_code();
        goto done;
    }
    for (int i = 0; i < n; i++) {
        t->frame[i] = i + 1;
        t->time[i] = sec[i];
        t->e[i] = val[i];
        t->a[i] = 0;
    }
    *out = t;
done:
    free(sec);
    free(val);
    return rc;
}

static int file_is_carma(const char *path, int *carma)
{
    size_t len = 0;
    char *text = ef_read_file(path, TRACE_FILE_MAX, &len);
    if (!text) return ef_error_code();
    *carma = strncmp(text, "Filename,", 9) == 0;
    free(text);
    return 0;
}

/* The rate of a trace's time column: (frames spanned) / (seconds spanned); 0 if unknown. */
static double trace_fps(const EfTrace *t)
{
    if (t->n < 2) return 0;
    const double dt = t->time[t->n - 1] - t->time[0];
    const double df = t->frame[t->n - 1] - t->frame[0];
    return dt > 0 && df > 0 ? df / dt : 0;
}

int ef_raters_files(const char *const *paths, int k, const EfRatersOptions *o, EfRatersResult **out)
{
    *out = NULL;
    if (k < 1 || k > MAX_TRACES) return ef_error_set(EF_ERR_USAGE, "%d trace files (1..%d)", k, MAX_TRACES);
    EfTrace *tr[MAX_TRACES] = {NULL};
    const char *names[MAX_TRACES];
    int rc = 0, carma = 0;
    for (int j = 0; j < k; j++) {
        int cj = 0;
        if ((rc = file_is_carma(paths[j], &cj)) != 0) goto done;
        if (j == 0) carma = cj;
        else if (cj != carma) {
            rc = ef_error_set(EF_ERR_USAGE, "%s is %s but %s is not: do not mix CARMA and trace CSVs", paths[j],
                              cj ? "a CARMA file" : "a trace CSV", paths[0]);
            goto done;
        }
        if ((rc = carma ? read_carma(paths[j], &tr[j]) : ef_trace_read(paths[j], &tr[j])) != 0) goto done;
        if (tr[j]->n < 1) {
            rc = ef_error_set(EF_ERR_FORMAT, "%s: no samples", paths[j]);
            goto done;
        }
        const char *b = strrchr(paths[j], '/');
        names[j] = b ? b + 1 : paths[j];
    }
    double fps = 1.0;
    if (!carma) {
        fps = 0;
        for (int j = 0; j < k && !(fps > 0); j++) fps = trace_fps(tr[j]);
        if (!(fps > 0 && fps <= 1000)) fps = 25.0;
    }
    const int n = grid_length((const EfTrace *const *)tr, k, fps, 1);
    rc = ef_raters_analyse((const EfTrace *const *)tr, names, k, carma ? 1 : 2, fps, n, NULL, o, out);
done:
    for (int j = 0; j < k; j++) ef_trace_free(tr[j]);
    return rc;
}

/* Weighted sums of one axis' statistics (NAN left out). */
typedef struct {
    double s[5], w[5];
} StatSum;

static void add_stats(StatSum *ss, const EfRatersAgree *a, double w)
{
    const double v[5] = {a->pearson, a->ccc, a->icc_a1, a->icc_ak, a->alpha};
    for (int i = 0; i < 5; i++)
        if (isfinite(v[i]) && w > 0) {
            ss->s[i] += w * v[i];
            ss->w[i] += w;
        }
}

static void stats_mean(const StatSum *ss, long n, int k, EfRatersAgree *out)
{
    double v[5];
    for (int i = 0; i < 5; i++) v[i] = ss->w[i] > 0 ? ss->s[i] / ss->w[i] : NAN;
    *out = (EfRatersAgree){v[0], v[1], v[2], v[3], v[4], (int)(n > 2147483647L ? 2147483647L : n), k};
}

int ef_raters_corpus(const EfCorpus *c, const char *split, const EfRatersOptions *o,
                     void (*on_seq)(void *user, const char *id, const EfRatersResult *r),
                     int (*on_error)(void *user, const char *id, int rc), void *user, EfRatersCorpusSummary *out)
{
    memset(out, 0, sizeof *out);
    StatSum sb[2], sa[2];
    memset(sb, 0, sizeof sb);
    memset(sa, 0, sizeof sa);
    double *lags = NULL;
    int n_lags = 0, cap = 0, kmax = 0, rc = 0, any2 = 0;
    long nb[2] = {0, 0}, na[2] = {0, 0};
    for (int i = 0; i < ef_corpus_count(c); i++) {
        const EfCorpusSeq *s = ef_corpus_seq(c, i);
        if (split && strcmp(split, "all") != 0 && strcmp(s->split, split) != 0) continue;
        char dir[4096], **raters = NULL;
        int nr = 0;
        if ((rc = ef_corpus_seq_path(c, s->id, NULL, dir, sizeof dir)) != 0 || (rc = ef_trace_list_raters(dir, &raters, &nr)) != 0)
            goto done;
        ef_free_names(raters, nr);
        if (nr < 2) {
            out->n_skipped++;
            continue;
        }
        EfRatersResult *r = NULL;
        if ((rc = ef_raters_seq(c, s->id, NULL, NULL, o, &r)) != 0) {
            if (rc == EF_ERR_NOMEM || !on_error || (rc = on_error(user, s->id, rc)) != 0) goto done;
            out->n_failed++;
            continue;
        }
        if (on_seq) on_seq(user, s->id, r);
        out->n_seqs++;
        out->n_samples += r->n;
        out->n_takes += r->k;
        out->n_warn += r->n_warn;
        if (r->k > kmax) kmax = r->k;
        if (r->n_axes == 2) any2 = 1;
        for (int ax = 0; ax < r->n_axes; ax++) {
            add_stats(&sb[ax], &r->before[ax], r->n_before);
            add_stats(&sa[ax], &r->after[ax], r->n_after);
            nb[ax] += r->n_before;
            na[ax] += r->n_after;
        }
        if (n_lags + r->k > cap) {
            double *nl = ef_grow_array(lags, &cap, n_lags + r->k, sizeof *nl, 64);
            if (!nl) {
                ef_raters_result_free(r);
                rc = EF_ERR_NOMEM;
                goto done;
            }
            lags = nl;
        }
        for (int j = 0; j < r->k; j++) lags[n_lags++] = r->rater[j].lag_s;
        ef_raters_result_free(r);
    }
    out->n_axes = any2 || out->n_seqs == 0 ? 2 : 1;
    for (int ax = 0; ax < 2; ax++) {
        stats_mean(&sb[ax], nb[ax], kmax, &out->before[ax]);
        stats_mean(&sa[ax], na[ax], kmax, &out->after[ax]);
    }
    if (n_lags) out->lag_median_s = ef_stats_median(lags, n_lags);
done:
    free(lags);
    return rc;
}
