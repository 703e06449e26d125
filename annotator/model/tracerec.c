/* emofap annotator: per-frame trace recording with undo/redo (see tracerec.h). */
#include "annotator/model/tracerec.h"

#include <stdlib.h>
#include <string.h>

#include "core/error.h"

#define EF_TRACEREC_UNDO 64

typedef struct {
    double *e, *a;
    unsigned char *has;
} Samples;

struct EfTraceRec {
    int n;
    double fps;
    Samples cur;
    Samples undo[EF_TRACEREC_UNDO];
    int n_undo;     /* undo points held in undo[0..n_undo) (oldest first) */
    Samples redo[EF_TRACEREC_UNDO];
    int n_redo;
    unsigned long version;
};

static void samples_free(Samples *s)
{
    free(s->e);
    free(s->a);
    free(s->has);
    memset(s, 0, sizeof *s);
}

static int samples_alloc(Samples *s, int n)
{
    s->e = calloc((size_t)n, sizeof(double));
    s->a = calloc((size_t)n, sizeof(double));
    s->has = calloc((size_t)n, 1);
    if (!s->e || !s->a || !s->has) {
        samples_free(s);
        return ef_error_set(EF_ERR_NOMEM, "trace recording: no memory for %d frames", n);
    }
    return 0;
}

static int samples_copy(Samples *dst, const Samples *src, int n)
{
    int rc = samples_alloc(dst, n);
    if (rc) return rc;
    memcpy(dst->e, src->e, sizeof(double) * (size_t)n);
    memcpy(dst->a, src->a, sizeof(double) * (size_t)n);
    memcpy(dst->has, src->has, (size_t)n);
    return 0;
}

static double clamp1(double v)
{
    if (!(v == v)) return 0.0; /* NaN */
    return v < -1 ? -1 : v > 1 ? 1 : v;
}

EfTraceRec *ef_tracerec_new(int n_frames, double fps)
{
    if (n_frames < 1 || !(fps > 0)) {
        ef_error_set(EF_ERR_RANGE, "trace recording: need >= 1 frame and fps > 0 (got %d, %g)", n_frames, fps);
        return NULL;
    }
    EfTraceRec *r = calloc(1, sizeof *r);
    if (!r) {
        ef_error_set(EF_ERR_NOMEM, "trace recording: no memory");
        return NULL;
    }
    r->n = n_frames;
    r->fps = fps;
    if (samples_alloc(&r->cur, n_frames)) {
        free(r);
        return NULL;
    }
    return r;
}

void ef_tracerec_free(EfTraceRec *r)
{
    if (!r) return;
    samples_free(&r->cur);
    for (int i = 0; i < r->n_undo; i++) samples_free(&r->undo[i]);
    for (int i = 0; i < r->n_redo; i++) samples_free(&r->redo[i]);
    free(r);
}

int ef_tracerec_frames(const EfTraceRec *r) { return r->n; }
double ef_tracerec_fps(const EfTraceRec *r) { return r->fps; }

int ef_tracerec_count(const EfTraceRec *r)
{
    int c = 0;
    for (int i = 0; i < r->n; i++) c += r->cur.has[i] != 0;
    return c;
}

int ef_tracerec_get(const EfTraceRec *r, int frame, double *e, double *a)
{
    if (frame < 1 || frame > r->n || !r->cur.has[frame - 1]) return 0;
    if (e) *e = r->cur.e[frame - 1];
    if (a) *a = r->cur.a[frame - 1];
    return 1;
}

int ef_tracerec_set(EfTraceRec *r, int frame, double e, double a)
{
    if (frame < 1 || frame > r->n) return ef_error_set(EF_ERR_RANGE, "trace recording: frame %d outside 1..%d", frame, r->n);
    r->cur.e[frame - 1] = clamp1(e);
    r->cur.a[frame - 1] = clamp1(a);
    r->cur.has[frame - 1] = 1;
    r->version++;
    return 0;
}

int ef_tracerec_set_span(EfTraceRec *r, int f0, double e0, double a0, int f1, double e1, double a1)
{
    if (f1 <= f0) return ef_tracerec_set(r, f1, e1, a1);
    for (int f = f0 + 1; f <= f1; f++) {
        double t = (double)(f - f0) / (f1 - f0);
        int rc = ef_tracerec_set(r, f, e0 + t * (e1 - e0), a0 + t * (a1 - a0));
        if (rc) return rc;
    }
    return 0;
}

void ef_tracerec_clear_range(EfTraceRec *r, int lo, int hi)
{
    if (lo < 1) lo = 1;
    if (hi > r->n) hi = r->n;
    for (int f = lo; f <= hi; f++) r->cur.has[f - 1] = 0;
    r->version++;
}

int ef_tracerec_checkpoint(EfTraceRec *r)
{
    if (r->n_undo == EF_TRACEREC_UNDO) {
        samples_free(&r->undo[0]);
        memmove(&r->undo[0], &r->undo[1], sizeof(Samples) * (EF_TRACEREC_UNDO - 1));
        r->n_undo--;
        memset(&r->undo[r->n_undo], 0, sizeof(Samples));
    }
    int rc = samples_copy(&r->undo[r->n_undo], &r->cur, r->n);
    if (rc) return rc;
    r->n_undo++;
    for (int i = 0; i < r->n_redo; i++) samples_free(&r->redo[i]);
    r->n_redo = 0;
    return 0;
}

int ef_tracerec_can_undo(const EfTraceRec *r) { return r->n_undo > 0; }
int ef_tracerec_can_redo(const EfTraceRec *r) { return r->n_redo > 0; }

int ef_tracerec_undo(EfTraceRec *r)
{
    if (!r->n_undo) return ef_error_set(EF_ERR_RANGE, "nothing to undo");
    if (r->n_redo == EF_TRACEREC_UNDO) { /* cannot happen: redo <= undo depth */
        samples_free(&r->redo[0]);
        memmove(&r->redo[0], &r->redo[1], sizeof(Samples) * (EF_TRACEREC_UNDO - 1));
        r->n_redo--;
    }
    r->redo[r->n_redo++] = r->cur;
    r->cur = r->undo[--r->n_undo];
    memset(&r->undo[r->n_undo], 0, sizeof(Samples));
    r->version++;
    return 0;
}

int ef_tracerec_redo(EfTraceRec *r)
{
    if (!r->n_redo) return ef_error_set(EF_ERR_RANGE, "nothing to redo");
    r->undo[r->n_undo++] = r->cur;
    r->cur = r->redo[--r->n_redo];
    memset(&r->redo[r->n_redo], 0, sizeof(Samples));
    r->version++;
    return 0;
}

unsigned long ef_tracerec_version(const EfTraceRec *r) { return r->version; }

int ef_tracerec_to_trace(const EfTraceRec *r, EfTrace **out)
{
    *out = NULL;
    int c = ef_tracerec_count(r);
    EfTrace *t = ef_trace_new(c);
    if (!t) return ef_error_code() ? ef_error_code() : EF_ERR_NOMEM;
    int k = 0;
    for (int f = 1; f <= r->n; f++) {
        if (!r->cur.has[f - 1]) continue;
        t->frame[k] = f;
        t->time[k] = (f - 1) / r->fps;
        t->e[k] = r->cur.e[f - 1];
        t->a[k] = r->cur.a[f - 1];
        k++;
    }
    t->n = k;
    *out = t;
    return 0;
}

int ef_tracerec_load(EfTraceRec *r, const EfTrace *t)
{
    memset(r->cur.has, 0, (size_t)r->n);
    for (int i = 0; i < t->n; i++) {
        int f = t->frame[i];
        if (f < 1 || f > r->n) continue;
        r->cur.e[f - 1] = clamp1(t->e[i]);
        r->cur.a[f - 1] = clamp1(t->a[i]);
        r->cur.has[f - 1] = 1;
    }
    r->version++;
    return 0;
}

int ef_tracerec_import_carma(EfTraceRec *r, const char *eval_path, const char *act_path, int *n_samples)
{
    EfTrace *t = NULL;
    if (!eval_path && !act_path) return ef_error_set(EF_ERR_USAGE, "CARMA import: no file given (evaluation, activation)");
    int rc = ef_carma_import(eval_path, act_path, r->fps, &t);
    if (!rc) rc = ef_tracerec_checkpoint(r);
    if (!rc) rc = ef_tracerec_load(r, t);
    if (!rc && n_samples) *n_samples = t->n;
    ef_trace_free(t);
    return rc;
}

int ef_tracerec_export_carma(const EfTraceRec *r, const char *eval_out, const char *act_out, const char *media_name)
{
    EfTrace *t = NULL;
    int rc = ef_tracerec_to_trace(r, &t);
    if (!rc) rc = ef_carma_export(eval_out, t, 0, media_name);
    if (!rc) rc = ef_carma_export(act_out, t, 1, media_name);
    ef_trace_free(t);
    return rc;
}
