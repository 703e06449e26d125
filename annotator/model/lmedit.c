/* emofap annotator: the landmark-correction model (see lmedit.h). */
#define _POSIX_C_SOURCE 200809L
#include "annotator/model/lmedit.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/error.h"
#include "core/fsutil.h"
#include "core/pts.h"
#include "tracker/tracker.h"

#define UNDO_MAX 256

/* The fit record of a frame (what its .fit says): the tracker's, a propagated / adapted /
 * detected fit's, or none (copied, interpolated). Compact: it is copied into every undo step. */
typedef struct {
    float quality, cost, shape_d2, error; /* error: predicted NME, < 0 when unknown */
    float conf[EF_SHAPE_N];
    unsigned char status, has;
} Fit;

typedef struct {
    EfShape shape;
    unsigned char flags[EF_SHAPE_N];
    unsigned char has;
    Fit fit;
    unsigned long rev; /* the edit that made this state: the frame is unsaved when it differs from saved_rev */
} Frame;

typedef struct {
    int lo, hi;
    Frame *saved; /* hi - lo + 1 frames */
} Step;

struct EfLmEdit {
    int n;
    Frame *fr;
    unsigned long *saved_rev; /* per frame: the rev of the state on disk */
    unsigned long next_rev;
    unsigned char *unreadable; /* n: the frame's file in unreadable_dir could not be read */
    char unreadable_dir[4096];
    Step undo[UNDO_MAX], redo[UNDO_MAX];
    int n_undo, n_redo;
    unsigned long version;
};

/* A new state of frame f (it becomes unsaved unless undo brings an old state back). */
static void touch(EfLmEdit *e, Frame *fr)
{
    fr->rev = ++e->next_rev;
    e->version++;
}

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
    e->saved_rev = calloc((size_t)n_frames, sizeof *e->saved_rev);
    e->unreadable = calloc((size_t)n_frames, 1);
    if (!e->fr || !e->saved_rev || !e->unreadable) goto fail;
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
    free(e->saved_rev);
    free(e->unreadable);
    free(e);
}

int ef_lmedit_frames(const EfLmEdit *e) { return e->n; }
static int ok(const EfLmEdit *e, int f) { return f >= 1 && f <= e->n; }
int ef_lmedit_has(const EfLmEdit *e, int f) { return ok(e, f) && e->fr[f - 1].has; }
const EfShape *ef_lmedit_shape(const EfLmEdit *e, int f) { return ok(e, f) ? &e->fr[f - 1].shape : NULL; }
const unsigned char *ef_lmedit_flags(const EfLmEdit *e, int f) { return ok(e, f) ? e->fr[f - 1].flags : NULL; }
static int saved_fit(const Frame *fr, EfFitInfo *info);

double ef_lmedit_quality(const EfLmEdit *e, int f)
{
    EfFitInfo fi;
    return ef_lmedit_fit(e, f, &fi) ? fi.quality : -1;
}

void ef_lmedit_set_quality(EfLmEdit *e, int f, double q)
{
    if (!ok(e, f)) return;
    EfFitInfo fi;
    memset(&fi, 0, sizeof fi);
    fi.quality = q;
    fi.nme_hat = -1;
    for (int i = 0; i < EF_SHAPE_N; i++) fi.point_conf[i] = 1;
    ef_lmedit_set_fit(e, f, q < 0 ? NULL : &fi);
}

static void fit_from_info(Fit *d, const EfFitInfo *fi)
{
    memset(d, 0, sizeof *d);
    if (!fi) return;
    d->has = 1;
    d->quality = (float)(fi->quality < 0 ? 0 : fi->quality > 1 ? 1 : fi->quality);
    d->cost = (float)fi->cost;
    d->shape_d2 = (float)fi->shape_d2;
    d->error = (float)fi->nme_hat;
    d->status = (unsigned char)(fi->status >= 0 && fi->status <= EF_TRACK_CORRECTED ? fi->status : EF_TRACK_FIT);
    for (int i = 0; i < EF_SHAPE_N; i++) d->conf[i] = (float)fi->point_conf[i];
}

void ef_lmedit_set_fit(EfLmEdit *e, int f, const EfFitInfo *info)
{
    if (!ok(e, f)) return;
    fit_from_info(&e->fr[f - 1].fit, info);
    touch(e, &e->fr[f - 1]);
}

int ef_lmedit_fit(const EfLmEdit *e, int f, EfFitInfo *info)
{
    return ok(e, f) && saved_fit(&e->fr[f - 1], info);
}

unsigned long ef_lmedit_version(const EfLmEdit *e) { return e->version; }
static int frame_dirty(const EfLmEdit *e, int i) { return e->fr[i].rev != e->saved_rev[i]; }
int ef_lmedit_dirty(const EfLmEdit *e, int f) { return ok(e, f) && frame_dirty(e, f - 1); }
int ef_lmedit_can_undo(const EfLmEdit *e) { return e->n_undo > 0; }
int ef_lmedit_can_redo(const EfLmEdit *e) { return e->n_redo > 0; }

int ef_lmedit_n_dirty(const EfLmEdit *e)
{
    int k = 0;
    for (int i = 0; i < e->n; i++) k += frame_dirty(e, i);
    return k;
}

void ef_lmedit_mark_saved(EfLmEdit *e)
{
    for (int i = 0; i < e->n; i++) e->saved_rev[i] = e->fr[i].rev;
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
    touch(e, fr);
    return 0;
}

int ef_lmedit_move(EfLmEdit *e, int f, int i, double x, double y)
{
    if (!ef_lmedit_has(e, f) || i < 0 || i >= EF_SHAPE_N) return ef_error_set(EF_ERR_RANGE, "landmark editor: point %d of frame %d", i, f);
    e->fr[f - 1].shape.x[i] = x;
    e->fr[f - 1].shape.y[i] = y;
    touch(e, &e->fr[f - 1]);
    return 0;
}

int ef_lmedit_flag(EfLmEdit *e, int f, int i, unsigned char set, unsigned char clear)
{
    if (!ef_lmedit_has(e, f) || i < 0 || i >= EF_SHAPE_N) return ef_error_set(EF_ERR_RANGE, "landmark editor: point %d of frame %d", i, f);
    unsigned char *p = &e->fr[f - 1].flags[i];
    *p = (unsigned char)((*p & ~clear) | set);
    touch(e, &e->fr[f - 1]);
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
        Frame t = e->fr[f - 1]; /* its rev comes back too: undoing to the saved state is clean */
        e->fr[f - 1] = s.saved[f - s.lo];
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
    memset(&e->fr[f - 1].fit, 0, sizeof(Fit)); /* not a fit: no quality */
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
        memset(&e->fr[f - 1].fit, 0, sizeof(Fit));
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
    double q = ef_lmedit_quality(e, f);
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

int ef_lmedit_drag_begin(EfLmDrag *d, const EfTracker *t, const EfShape *s, const unsigned char *flags, int point,
                         double anchor_iod)
{
    if (point < 0 || point >= EF_SHAPE_N) return ef_error_set(EF_ERR_RANGE, "landmark drag: point %d", point);
    memset(d, 0, sizeof *d);
    d->point = point;
    d->base = *s;
    ef_lmedit_refit_pins(s, flags, point, anchor_iod, d->pin);
    d->fit0 = *s;
    if (t && ef_tracker_refit_pinned(t, NULL, &d->fit0, d->pin, NULL) == 0) d->model = t;
    else ef_error_clear(); /* no model, or a shape it cannot fit: the point moves alone */
    return 0;
}

void ef_lmedit_drag_shape(const EfLmDrag *d, double x, double y, EfShape *out)
{
    *out = d->base;
    out->x[d->point] = x;
    out->y[d->point] = y;
    EfShape r = *out;
    if (!d->model || ef_tracker_refit_pinned(d->model, NULL, &r, d->pin, NULL) != 0) {
        ef_error_clear();
        return;
    }
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (!d->pin[i]) { /* the drag's effect: the refit with the point moved minus the refit without */
            out->x[i] += r.x[i] - d->fit0.x[i];
            out->y[i] += r.y[i] - d->fit0.y[i];
        }
}

int ef_lmedit_refit_point(const EfTracker *t, const EfImage *gray, EfShape *s, int point)
{
    if (point < 0 || point >= EF_SHAPE_N) return ef_error_set(EF_ERR_RANGE, "landmark refit: point %d", point);
    unsigned char pin[EF_SHAPE_N];
    memset(pin, 1, sizeof pin);
    pin[point] = 0;
    EfShape r = *s;
    int rc = ef_tracker_refit_pinned(t, gray, &r, pin, NULL);
    if (rc) return rc;
    s->x[point] = r.x[point];
    s->y[point] = r.y[point];
    return 0;
}

int ef_lmedit_refit_frame(const EfTracker *t, const EfImage *gray, EfShape *s, const unsigned char *flags, EfFitInfo *info,
                          int *n_pins)
{
    unsigned char pin[EF_SHAPE_N];
    int np = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) np += pin[i] = (flags[i] & EF_LM_CORRECTED) != 0;
    if (n_pins) *n_pins = np;
    EfShape r = *s;
    int rc = np ? ef_tracker_refit_pinned(t, gray, &r, pin, info) : ef_tracker_fit(t, gray, &r, 1, info);
    if (rc) return rc;
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (!pin[i]) { /* the pins exactly where the user put them */
            s->x[i] = r.x[i];
            s->y[i] = r.y[i];
        }
    return 0;
}

/* Reads one frame's .pts (+ .flags) from dir into fr (fr unchanged on an error). */
static int load_frame(Frame *fr, const char *dir, const char *name)
{
    char path[4096];
    EfShape sh;
    unsigned char flags[EF_SHAPE_N] = {0};
    snprintf(path, sizeof path, "%s/%s.pts", dir, name);
    if (ef_pts_read(path, &sh)) return ef_error_code();
    snprintf(path, sizeof path, "%s/%s.flags", dir, name);
    if (ef_is_file(path)) {
        size_t len = 0;
        char *text = ef_read_file(path, 1 << 16, &len);
        if (!text) return ef_error_code();
        int rc = ef_lmflags_parse(text, len, path, flags);
        free(text);
        if (rc) return rc;
    }
    fr->shape = sh;
    memcpy(fr->flags, flags, EF_SHAPE_N);
    fr->has = 1;
    memset(&fr->fit, 0, sizeof fr->fit); /* a shape without a .fit has no known quality */
    return 0;
}

int ef_lmedit_load_dir(EfLmEdit *e, const char *dir, const char *const *names, int mark_dirty, int *n_read)
{
    char path[4096], first[2048] = "";
    int k = 0, bad = 0, code = 0;
    for (int f = 1; f <= e->n; f++) {
        Frame *fr = &e->fr[f - 1];
        int loaded = 0;
        snprintf(path, sizeof path, "%s/%s.pts", dir, names[f - 1]);
        if (ef_is_file(path)) {
            /* a bad file spoils its frame only: the others still load, and the frame is marked
             * so that a save never replaces a file the editor could not read */
            if (load_frame(fr, dir, names[f - 1]) != 0) {
                if (!bad++) {
                    code = ef_error_code();
                    snprintf(first, sizeof first, "%s", ef_error_message());
                }
                if (!mark_dirty) {
                    e->unreadable[f - 1] = 1;
                    snprintf(e->unreadable_dir, sizeof e->unreadable_dir, "%s", dir);
                }
                continue;
            }
            loaded = 1;
            k++;
        }
        snprintf(path, sizeof path, "%s/%s.fit", dir, names[f - 1]);
        EfFitInfo info;
        if (ef_is_file(path)) {
            if (ef_tracker_fit_read(path, &info) == 0) {
                fit_from_info(&fr->fit, &info);
                loaded = 1;
            } else {
                ef_error_clear(); /* an unreadable .fit: quality unknown (the queue's 0.5) */
            }
        }
        if (loaded) {
            fr->rev = ++e->next_rev;
            if (!mark_dirty) e->saved_rev[f - 1] = fr->rev;
        }
    }
    e->version++;
    if (n_read) *n_read = k;
    if (bad)
        return ef_error_set(code ? code : EF_ERR_FORMAT, "%s%s", first,
                            bad > 1 ? " (and more landmark files could not be read; the other frames are loaded)"
                                    : " (the other frames are loaded)");
    return 0;
}

int ef_lmedit_unreadable(const EfLmEdit *e, int f) { return ok(e, f) && e->unreadable[f - 1]; }

/* The .fit of a frame as saved: "corrected" (quality 1) when a point is corrected by hand,
 * else the frame's fit record; 0 when it has none (copied, interpolated). */
static int saved_fit(const Frame *fr, EfFitInfo *info)
{
    int corrected = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) corrected |= fr->flags[i] & EF_LM_CORRECTED;
    if (!corrected && !fr->fit.has) return 0;
    memset(info, 0, sizeof *info);
    info->nme_hat = info->val_score = -1;
    for (int i = 0; i < EF_SHAPE_N; i++) info->point_conf[i] = fr->fit.has ? fr->fit.conf[i] : 1;
    if (fr->fit.has) {
        info->quality = fr->fit.quality;
        info->cost = fr->fit.cost;
        info->shape_d2 = fr->fit.shape_d2;
        info->nme_hat = fr->fit.error;
        info->status = fr->fit.status;
    }
    if (corrected) {
        info->quality = 1;
        info->nme_hat = -1;
        info->status = EF_TRACK_CORRECTED;
        for (int i = 0; i < EF_SHAPE_N; i++)
            if (fr->flags[i] & EF_LM_CORRECTED) info->point_conf[i] = 1;
    }
    return 1;
}

static int write_frame(const Frame *fr, const char *dir, const char *name)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s.pts", dir, name);
    if (ef_pts_write(path, &fr->shape)) return ef_error_code();
    snprintf(path, sizeof path, "%s/%s.flags", dir, name);
    if (ef_lmflags_write(path, fr->flags)) return ef_error_code();
    snprintf(path, sizeof path, "%s/%s.fit", dir, name);
    EfFitInfo info;
    if (saved_fit(fr, &info)) return ef_tracker_fit_write(path, &info);
    if (ef_is_file(path) && remove(path) != 0) /* the tracker's .fit of a shape it did not make */
        return ef_error_set(EF_ERR_IO, "%s: cannot remove the outdated fit: %s", path, strerror(errno));
    return 0;
}

/* Removes name.pts / .flags / .fit from dir where present. */
static int remove_frame(const char *dir, const char *name)
{
    static const char *const ext[] = {".pts", ".flags", ".fit"};
    char path[4096];
    for (int x = 0; x < 3; x++) {
        snprintf(path, sizeof path, "%s/%s%s", dir, name, ext[x]);
        if (ef_is_file(path) && remove(path) != 0) return ef_error_set(EF_ERR_IO, "%s: cannot remove: %s", path, strerror(errno));
    }
    return 0;
}

int ef_lmedit_save_dir(const EfLmEdit *e, const char *dir, const char *const *names, int all, int *n_written)
{
    int k = 0;
    for (int f = 1; f <= e->n; f++) { /* before anything is written or removed */
        const int touched = frame_dirty(e, f - 1) || (all && e->fr[f - 1].has);
        if (touched && e->unreadable[f - 1] && !strcmp(dir, e->unreadable_dir))
            return ef_error_set(EF_ERR_USAGE, "%s/%s.pts: could not be read when the sequence was opened, so it is not "
                                "replaced (it may hold hand corrections): fix or move the file, then open the sequence "
                                "again; nothing was saved", dir, names[f - 1]);
    }
    if (ef_mkdirs(dir)) return ef_error_code();
    for (int f = 1; f <= e->n; f++) {
        const Frame *fr = &e->fr[f - 1];
        if (!fr->has && frame_dirty(e, f - 1)) { /* undone back to no shape: what this session wrote goes */
            int rc = remove_frame(dir, names[f - 1]);
            if (rc) return rc;
            continue;
        }
        if (!fr->has || !(all || frame_dirty(e, f - 1))) continue;
        int rc = write_frame(fr, dir, names[f - 1]);
        if (rc) return rc;
        k++;
    }
    if (n_written) *n_written = k;
    return 0;
}

int ef_lmedit_autosave_dir(const EfLmEdit *e, const char *dir, const char *const *names, int *n_written)
{
    int k = 0;
    if (ef_lmedit_n_dirty(e) == 0) {
        if (n_written) *n_written = 0;
        return ef_is_dir(dir) ? ef_remove_tree(dir) : 0;
    }
    int rc = ef_lmedit_save_dir(e, dir, names, 0, &k);
    if (rc) return rc;
    for (int f = 1; f <= e->n; f++) /* an autosave holds the unsaved frames only */
        if (!frame_dirty(e, f - 1) && (rc = remove_frame(dir, names[f - 1])) != 0) return rc;
    if (n_written) *n_written = k;
    return 0;
}
