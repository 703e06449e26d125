/* emofap annotator: the landmark-correction model (see lmedit.h). */
#define _POSIX_C_SOURCE 200809L
#include "annotator/lmedit.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/pts.h"
#include "tracker/tracker.h"

#define UNDO_MAX 256

typedef struct {
    EfShape shape;
    unsigned char flags[EF_SHAPE_N];
    unsigned char has, dirty;
} Frame;

typedef struct {
    int lo, hi;
    Frame *saved; /* hi - lo + 1 frames */
} Step;

struct EfLmEdit {
    int n;
    Frame *fr;
    double *quality;
    Step undo[UNDO_MAX], redo[UNDO_MAX];
    int n_undo, n_redo;
    unsigned long version;
};

EfLmEdit *ef_lmedit_new(int n_frames)
{
    if (n_frames < 1 || n_frames > 10000000) {
        ef_error_set(EF_ERR_RANGE, "landmark editor: %d frames", n_frames);
        return NULL;
    }
    EfLmEdit *e = calloc(1, sizeof *e);
    if (!e) goto fail;
    e->n = n_frames;
    e->fr = calloc((size_t)n_frames, sizeof *e->fr);
    e->quality = malloc(sizeof(double) * (size_t)n_frames);
    if (!e->fr || !e->quality) goto fail;
    for (int i = 0; i < n_frames; i++) e->quality[i] = -1;
    return e;
fail:
    ef_lmedit_free(e);
    ef_error_set(EF_ERR_NOMEM, "landmark editor: no memory");
    return NULL;
}

static void clear_steps(Step *s, int *n)
{
    for (int i = 0; i < *n; i++) free(s[i].saved);
    *n = 0;
}

void ef_lmedit_free(EfLmEdit *e)
{
    if (!e) return;
    clear_steps(e->undo, &e->n_undo);
    clear_steps(e->redo, &e->n_redo);
    free(e->fr);
    free(e->quality);
    free(e);
}

int ef_lmedit_frames(const EfLmEdit *e) { return e->n; }
static int ok(const EfLmEdit *e, int f) { return f >= 1 && f <= e->n; }
int ef_lmedit_has(const EfLmEdit *e, int f) { return ok(e, f) && e->fr[f - 1].has; }
const EfShape *ef_lmedit_shape(const EfLmEdit *e, int f) { return ok(e, f) ? &e->fr[f - 1].shape : NULL; }
const unsigned char *ef_lmedit_flags(const EfLmEdit *e, int f) { return ok(e, f) ? e->fr[f - 1].flags : NULL; }
double ef_lmedit_quality(const EfLmEdit *e, int f) { return ok(e, f) ? e->quality[f - 1] : -1; }
void ef_lmedit_set_quality(EfLmEdit *e, int f, double q)
{
    if (ok(e, f)) e->quality[f - 1] = q;
}
unsigned long ef_lmedit_version(const EfLmEdit *e) { return e->version; }
int ef_lmedit_dirty(const EfLmEdit *e, int f) { return ok(e, f) && e->fr[f - 1].dirty; }
int ef_lmedit_can_undo(const EfLmEdit *e) { return e->n_undo > 0; }
int ef_lmedit_can_redo(const EfLmEdit *e) { return e->n_redo > 0; }

int ef_lmedit_n_dirty(const EfLmEdit *e)
{
    int k = 0;
    for (int i = 0; i < e->n; i++) k += e->fr[i].dirty;
    return k;
}

void ef_lmedit_mark_saved(EfLmEdit *e)
{
    for (int i = 0; i < e->n; i++) e->fr[i].dirty = 0;
    e->version++;
}

int ef_lmedit_corrected(const EfLmEdit *e, int f)
{
    if (!ef_lmedit_has(e, f)) return 0;
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (e->fr[f - 1].flags[i] & EF_LM_CORRECTED) return 1;
    return 0;
}

int ef_lmedit_set(EfLmEdit *e, int f, const EfShape *s, const unsigned char *flags)
{
    if (!ok(e, f)) return ef_error_set(EF_ERR_RANGE, "landmark editor: frame %d of %d", f, e->n);
    Frame *fr = &e->fr[f - 1];
    fr->shape = *s;
    if (flags) memcpy(fr->flags, flags, EF_SHAPE_N);
    fr->has = 1;
    fr->dirty = 1;
    e->version++;
    return 0;
}

int ef_lmedit_move(EfLmEdit *e, int f, int i, double x, double y)
{
    if (!ef_lmedit_has(e, f) || i < 0 || i >= EF_SHAPE_N) return ef_error_set(EF_ERR_RANGE, "landmark editor: point %d of frame %d", i, f);
    e->fr[f - 1].shape.x[i] = x;
    e->fr[f - 1].shape.y[i] = y;
    e->fr[f - 1].dirty = 1;
    e->version++;
    return 0;
}

int ef_lmedit_flag(EfLmEdit *e, int f, int i, unsigned char set, unsigned char clear)
{
    if (!ef_lmedit_has(e, f) || i < 0 || i >= EF_SHAPE_N) return ef_error_set(EF_ERR_RANGE, "landmark editor: point %d of frame %d", i, f);
    unsigned char *p = &e->fr[f - 1].flags[i];
    *p = (unsigned char)((*p & ~clear) | set);
    e->fr[f - 1].dirty = 1;
    e->version++;
    return 0;
}

static int push(Step *stack, int *n, int lo, int hi, const Frame *src)
{
    Frame *saved = malloc(sizeof *saved * (size_t)(hi - lo + 1));
    if (!saved) return ef_error_set(EF_ERR_NOMEM, "landmark editor: no memory for undo");
    memcpy(saved, src, sizeof *saved * (size_t)(hi - lo + 1));
    if (*n == UNDO_MAX) { /* drop the oldest */
        free(stack[0].saved);
        memmove(stack, stack + 1, sizeof *stack * (UNDO_MAX - 1));
        (*n)--;
    }
    stack[*n].lo = lo;
    stack[*n].hi = hi;
    stack[*n].saved = saved;
    (*n)++;
    return 0;
}

int ef_lmedit_checkpoint(EfLmEdit *e, int lo, int hi)
{
    if (!ok(e, lo) || !ok(e, hi) || hi < lo) return ef_error_set(EF_ERR_RANGE, "landmark editor: frames %d-%d of %d", lo, hi, e->n);
    clear_steps(e->redo, &e->n_redo);
    return push(e->undo, &e->n_undo, lo, hi, &e->fr[lo - 1]);
}

/* Pops a step from `from`, swaps its frames with the current ones, pushes it onto `to`. */
static int swap_step(EfLmEdit *e, Step *from, int *nf, Step *to, int *nt, int *frame)
{
    if (*nf == 0) return ef_error_set(EF_ERR_RANGE, "nothing to undo or redo");
    Step s = from[--(*nf)];
    for (int f = s.lo; f <= s.hi; f++) {
        Frame t = e->fr[f - 1];
        e->fr[f - 1] = s.saved[f - s.lo];
        e->fr[f - 1].dirty = 1;
        s.saved[f - s.lo] = t;
    }
    if (*nt == UNDO_MAX) {
        free(to[0].saved);
        memmove(to, to + 1, sizeof *to * (UNDO_MAX - 1));
        (*nt)--;
    }
    to[(*nt)++] = s;
    if (frame) *frame = s.lo;
    e->version++;
    return 0;
}

int ef_lmedit_undo(EfLmEdit *e, int *frame) { return swap_step(e, e->undo, &e->n_undo, e->redo, &e->n_redo, frame); }
int ef_lmedit_redo(EfLmEdit *e, int *frame) { return swap_step(e, e->redo, &e->n_redo, e->undo, &e->n_undo, frame); }

int ef_lmedit_copy_prev(EfLmEdit *e, int f)
{
    if (!ef_lmedit_has(e, f - 1) || !ok(e, f)) return ef_error_set(EF_ERR_RANGE, "frame %d has no previous shape to copy", f);
    int rc = ef_lmedit_checkpoint(e, f, f);
    if (rc) return rc;
    unsigned char none[EF_SHAPE_N] = {0};
    return ef_lmedit_set(e, f, &e->fr[f - 2].shape, none);
}

int ef_lmedit_interpolate(EfLmEdit *e, int lo, int hi)
{
    if (!ef_lmedit_has(e, lo) || !ef_lmedit_has(e, hi) || hi <= lo + 1)
        return ef_error_set(EF_ERR_RANGE, "interpolation needs two frames with shapes and a frame between them (got %d and %d)", lo, hi);
    int rc = ef_lmedit_checkpoint(e, lo + 1, hi - 1);
    if (rc) return rc;
    const Frame *a = &e->fr[lo - 1], *b = &e->fr[hi - 1];
    for (int f = lo + 1; f < hi; f++) {
        double t = (double)(f - lo) / (hi - lo);
        EfShape s;
        unsigned char fl[EF_SHAPE_N];
        for (int i = 0; i < EF_SHAPE_N; i++) {
            s.x[i] = (1 - t) * a->shape.x[i] + t * b->shape.x[i];
            s.y[i] = (1 - t) * a->shape.y[i] + t * b->shape.y[i];
            fl[i] = (unsigned char)(a->flags[i] & b->flags[i] & EF_LM_OCCLUDED);
        }
        ef_lmedit_set(e, f, &s, fl);
    }
    return hi - lo - 1;
}

int ef_lmedit_prev_corrected(const EfLmEdit *e, int f)
{
    for (int g = f - 1; g >= 1; g--)
        if (ef_lmedit_corrected(e, g)) return g;
    return 0;
}

int ef_lmedit_next_corrected(const EfLmEdit *e, int f)
{
    for (int g = f + 1; g <= e->n; g++)
        if (ef_lmedit_corrected(e, g)) return g;
    return 0;
}

double ef_lmedit_badness(const EfLmEdit *e, int f)
{
    if (!ef_lmedit_has(e, f)) return 2;
    double q = e->quality[f - 1];
    double bad = 1 - (q < 0 ? 0.5 : q);
    if (ef_lmedit_has(e, f - 1)) {
        const EfShape *s = &e->fr[f - 1].shape, *p = &e->fr[f - 2].shape;
        double iod = hypot(s->x[EF_PT_LEYE_OUTER] - s->x[EF_PT_REYE_OUTER], s->y[EF_PT_LEYE_OUTER] - s->y[EF_PT_REYE_OUTER]);
        double d = 0;
        for (int i = 0; i < EF_SHAPE_N; i++) d += hypot(s->x[i] - p->x[i], s->y[i] - p->y[i]);
        double jump = iod > 1e-9 ? d / EF_SHAPE_N / iod : 0;
        if (jump / 0.25 > bad) bad = jump / 0.25;
    }
    return bad;
}

static const EfLmEdit *g_sort; /* qsort has no context argument in C11 */
static double *g_bad;
static int cmp_bad(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    double bx = g_bad[x - 1], by = g_bad[y - 1];
    if (bx != by) return bx > by ? -1 : 1;
    return x - y;
}

void ef_lmedit_queue(const EfLmEdit *e, int *order)
{
    double *bad = malloc(sizeof(double) * (size_t)e->n);
    for (int f = 1; f <= e->n; f++) order[f - 1] = f;
    if (!bad) return; /* frame order */
    for (int f = 1; f <= e->n; f++) bad[f - 1] = ef_lmedit_badness(e, f);
    g_sort = e;
    g_bad = bad;
    qsort(order, (size_t)e->n, sizeof *order, cmp_bad);
    g_sort = NULL;
    g_bad = NULL;
    free(bad);
}

int ef_lmedit_refit_pins(const EfShape *s, const unsigned char *flags, int dragged, double anchor_iod, unsigned char *pin)
{
    int k = 0;
    double iod = hypot(s->x[EF_PT_LEYE_OUTER] - s->x[EF_PT_REYE_OUTER], s->y[EF_PT_LEYE_OUTER] - s->y[EF_PT_REYE_OUTER]);
    for (int i = 0; i < EF_SHAPE_N; i++) {
        pin[i] = (unsigned char)((flags[i] & EF_LM_CORRECTED) != 0 || i == dragged);
        if (dragged >= 0 && dragged < EF_SHAPE_N && hypot(s->x[i] - s->x[dragged], s->y[i] - s->y[dragged]) > anchor_iod * iod) pin[i] = 1;
        k += pin[i];
    }
    return k;
}

int ef_lmedit_load_dir(EfLmEdit *e, const char *dir, const char *const *names, int mark_dirty, int *n_read)
{
    char path[4096];
    int k = 0;
    for (int f = 1; f <= e->n; f++) {
        Frame *fr = &e->fr[f - 1];
        snprintf(path, sizeof path, "%s/%s.pts", dir, names[f - 1]);
        if (ef_is_file(path)) {
            if (ef_pts_read(path, &fr->shape)) return ef_error_code();
            fr->has = 1;
            fr->dirty = (unsigned char)(mark_dirty != 0);
            memset(fr->flags, 0, EF_SHAPE_N);
            k++;
            snprintf(path, sizeof path, "%s/%s.flags", dir, names[f - 1]);
            if (ef_is_file(path)) {
                size_t len = 0;
                char *text = ef_read_file(path, 1 << 16, &len);
                if (!text) return ef_error_code();
                int rc = ef_lmflags_parse(text, len, path, fr->flags);
                free(text);
                if (rc) return rc;
            }
        }
        snprintf(path, sizeof path, "%s/%s.fit", dir, names[f - 1]);
        EfFitInfo info;
        if (ef_is_file(path) && ef_tracker_fit_read(path, &info) == 0) e->quality[f - 1] = info.quality;
    }
    e->version++;
    if (n_read) *n_read = k;
    return 0;
}

int ef_lmedit_save_dir(const EfLmEdit *e, const char *dir, const char *const *names, int all, int *n_written)
{
    char path[4096];
    int k = 0;
    if (ef_mkdirs(dir)) return ef_error_code();
    for (int f = 1; f <= e->n; f++) {
        const Frame *fr = &e->fr[f - 1];
        if (!fr->has || !(all || fr->dirty)) continue;
        snprintf(path, sizeof path, "%s/%s.pts", dir, names[f - 1]);
        if (ef_pts_write(path, &fr->shape)) return ef_error_code();
        snprintf(path, sizeof path, "%s/%s.flags", dir, names[f - 1]);
        if (ef_lmflags_write(path, fr->flags)) return ef_error_code();
        k++;
    }
    if (n_written) *n_written = k;
    return 0;
}
