/* emofap annotator: the landmark-correction mode — the frame with its 68 points along their
 * contours; drag a point and the shape follows through the tracker's pinned refit; occlusion
 * flags; undo/redo; a worst-first queue; copy / interpolate; save (+ sidecar) and the FAPs
 * recomputed by fapgen. The model (points, flags, undo, queue, files) is lmedit.c. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "adapters/gui.h"
#include "annotator/model/lmedit.h"
#include "annotator/shell_internal.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "fapgen/fapgen_corpus.h"
#include "tracker/sequence.h"
#include "tracker/tracker.h"

#define SIDE_W 330.0f
#define HIT_PX 9.0f

/* contours: first, one past last, closed */
static const int k_parts[][3] = {{0, 17, 0}, {17, 22, 0}, {22, 27, 0}, {27, 31, 0}, {31, 36, 0},
                                 {36, 42, 1}, {42, 48, 1}, {48, 60, 1}, {60, 68, 1}};
static const uint32_t k_part_cols[] = {
    EF_GUI_RGBA(120, 200, 255, 255), EF_GUI_RGBA(255, 170, 80, 255), EF_GUI_RGBA(255, 170, 80, 255),
    EF_GUI_RGBA(200, 140, 255, 255), EF_GUI_RGBA(200, 140, 255, 255), EF_GUI_RGBA(110, 230, 140, 255),
    EF_GUI_RGBA(110, 230, 140, 255), EF_GUI_RGBA(255, 100, 120, 255), EF_GUI_RGBA(255, 160, 190, 255)};
#define N_PARTS ((int)(sizeof k_parts / sizeof k_parts[0]))

enum { ACT_NONE = 0, ACT_SAVE, ACT_COPY, ACT_INTERP, ACT_NEXT_WORST, ACT_PREV_WORST, ACT_UNDO, ACT_REDO, ACT_DETECT, ACT_PROP_FWD, ACT_PROP_BACK, ACT_ADAPT, ACT_REFIT, ACT_NEUTRAL };

#define PROP_CHUNK 6         /* frames propagated per displayed frame (progress bar, cancel) */
#define PROP_MIN_QUALITY 0.3 /* propagation stops before a frame fitted worse */

typedef struct {
    EfShell *sh;
    EfLmEdit *ed;
    char **names; /* frame file names without extension (n_frames) */
    const char **player_names; /* the frames' file names (the player's, not owned) */
    int n_names;
    char lm_dir[4096], auto_dir[4096], frames_dir[4096];
    EfTracker *tracker;
    int tracker_failed;
    EfImage *gray; /* the displayed frame, 8-bit gray, for the refit */
    int gray_frame;
    EfFrameView view;
    int sel, hover, drag;
    float drag_mx, drag_my;
    EfLmDrag dg;     /* the drag's live refit (lmedit.h) */
    int fine;        /* 1: move one point alone (no refit) */
    int *queue;      /* frames worst first */
    int queue_pos;
    unsigned long queue_version, autosaved_version;
    double refit_ms, refit_ms_max, refit_ms_sum;
    long n_refits;
    int action;
    char info[256];
    char fap_note[512];
    char load_err[1024]; /* a landmarks file that could not be read: shown until the sequence closes */
    int fap_failed;   /* 1: the last FAP recomputation failed (faps.fap is stale) */
    int neutral_mark; /* the neutral frame marked in meta.txt (file number), 0: none */
    int neutral_used; /* the neutral frame of the last FAP recomputation, 0: unknown */
    /* propagation (re-tracking from the current frame) in chunks of PROP_CHUNK frames */
    int prop_dir, prop_from, prop_at, prop_n; /* 0 = not running; frames 1-based */
    EfSeqFrame *prop_out;
    unsigned char *prop_protect;
    /* adapt + re-track (the 300-VW protocol, locally adapted: tracker/sequence.h), stepped in
     * chunks of PROP_CHUNK frames; the result is applied when it is complete */
    EfRetrack *adapt;             /* while running, else NULL */
    int adapt_nc;
} Lm;

static int part_of(int i)
{
    for (int p = 0; p < N_PARTS; p++)
        if (i >= k_parts[p][0] && i < k_parts[p][1]) return p;
    return 0;
}

static void free_seq(Lm *m)
{
    free(m->prop_out);
    m->prop_out = NULL;
    free(m->prop_protect);
    m->prop_protect = NULL;
    m->prop_dir = 0;
    ef_tracker_retrack_free(m->adapt);
    m->adapt = NULL;
    ef_lmedit_free(m->ed);
    m->ed = NULL;
    ef_free_names(m->names, m->n_names);
    m->names = NULL;
    m->n_names = 0;
    free(m->queue);
    m->queue = NULL;
    free(m->player_names);
    m->player_names = NULL;
    ef_image_free(m->gray);
    m->gray = NULL;
    m->gray_frame = -1;
    m->sel = m->hover = m->drag = -1;
}

static void *create(EfShell *sh)
{
    Lm *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    m->sh = sh;
    m->sel = m->hover = m->drag = -1;
    m->gray_frame = -1;
    ef_frameview_reset(&m->view);
    return m;
}

static void destroy(void *p)
{
    Lm *m = p;
    if (!m) return;
    free_seq(m);
    ef_tracker_free(m->tracker);
    free(m);
}

static void seq_changed(void *p)
{
    Lm *m = p;
    free_seq(m);
    ef_frameview_reset(&m->view);
}

/* Loads the sequence's landmarks (and an autosave of unsaved corrections over them). */
static int load_seq(Lm *m)
{
    EfShell *sh = m->sh;
    if (m->ed || !sh->player) return m->ed ? 0 : EF_ERR_NOTFOUND;
    int n = sh->n_frames;
    ef_error_clear(); /* a failure below leaves its own message, or is out of memory */
    m->names = calloc((size_t)n, sizeof *m->names);
    m->queue = calloc((size_t)n, sizeof *m->queue);
    m->player_names = calloc((size_t)n, sizeof *m->player_names);
    if (!m->player_names) goto fail;
    m->ed = ef_lmedit_new(n);
    if (!m->names || !m->queue || !m->ed) goto fail;
    m->n_names = n;
    for (int i = 0; i < n; i++) {
        const char *name = ef_player_name(sh->player, i);
        m->player_names[i] = name;
        const char *slash = strrchr(name, '/');
        m->names[i] = strdup(slash ? slash + 1 : name);
        if (!m->names[i]) goto fail;
        char *dot = strrchr(m->names[i], '.');
        if (dot && dot != m->names[i]) *dot = '\0';
    }
    if (ef_corpus_seq_path(sh->corpus, sh->seq_id, "landmarks", m->lm_dir, sizeof m->lm_dir) ||
        ef_corpus_seq_path(sh->corpus, sh->seq_id, "frames", m->frames_dir, sizeof m->frames_dir))
        goto fail;
    if (strlen(sh->root) + strlen(sh->seq_id) + 24 > sizeof m->auto_dir) {
        ef_error_set(EF_ERR_RANGE, "%s: path too long for the autosave folder", sh->root);
        goto fail;
    }
    memcpy(m->auto_dir, sh->root, strlen(sh->root) + 1);
    strcat(m->auto_dir, "/.emofap/landmarks/");
    strcat(m->auto_dir, sh->seq_id);
    int nread = 0, nrest = 0;
    if (ef_corpus_seq_neutral(sh->corpus, sh->seq_id, &m->neutral_mark)) /* a bad neutral= line */
        ef_shell_say(sh, EF_COL_WARN, "%s", ef_error_message());
    m->load_err[0] = '\0';
    if (ef_lmedit_load_dir(m->ed, m->lm_dir, (const char *const *)m->names, 0, &nread))
        snprintf(m->load_err, sizeof m->load_err, "%s", ef_error_message());
    if (ef_is_dir(m->auto_dir) && ef_lmedit_load_dir(m->ed, m->auto_dir, (const char *const *)m->names, 1, &nrest) == 0 && nrest > 0)
        ef_shell_say(sh, EF_COL_WARN, "%s: restored %d frames of unsaved landmark corrections from the autosave (Ctrl+S saves them)",
                     sh->seq_id, nrest);
    else if (nread == 0)
        ef_shell_say(sh, EF_COL_WARN, "%s has no landmarks yet: run 'emofap track CORPUS --seq %s', or press T to fit a frame",
                     sh->seq_id, sh->seq_id);
    else ef_shell_say(sh, EF_COL_TEXT_DIM, "%s: %d frames with landmarks", sh->seq_id, nread);
    /* said last, so no other message hides it; the side panel keeps showing it */
    if (m->load_err[0]) ef_shell_say(sh, EF_COL_WARN, "cannot read: %s", m->load_err);
    m->autosaved_version = ef_lmedit_version(m->ed);
    m->queue_version = (unsigned long)-1;
    m->queue_pos = -1;
    return 0;
fail:
    /* the plain calloc/strdup above set no message: out of memory */
    if (!ef_error_code()) ef_error_set(EF_ERR_NOMEM, "landmarks: out of memory for %d frames", n);
    ef_shell_say(sh, EF_COL_WARN, "landmarks: %s", ef_error_message());
    free_seq(m);
    return ef_error_code();
}

static void enter(void *p)
{
    Lm *m = p;
    load_seq(m);
    if (!m->tracker && !m->tracker_failed) {
        m->tracker = m->sh->tracker_model[0] ? ef_tracker_load(m->sh->tracker_model) : NULL;
        if (!m->tracker) {
            m->tracker_failed = 1;
            ef_shell_say(m->sh, EF_COL_WARN, "no tracker model (%s): dragging moves single points only",
                         m->sh->tracker_model[0] ? ef_error_message() : "none given");
        }
    }
}

static int unsaved(const void *p)
{
    const Lm *m = p;
    return m->ed && ef_lmedit_n_dirty(m->ed) > 0;
}

static int autosave(void *p)
{
    Lm *m = p;
    if (!m->ed || ef_lmedit_version(m->ed) == m->autosaved_version) return 0;
    /* the autosave mirrors the unsaved frames (none left after undoing everything: removed);
     * its folder is made without going through a link */
    int rc = ef_lmedit_n_dirty(m->ed) ? ef_mkdirs_below(m->sh->root, m->auto_dir + strlen(m->sh->root) + 1) : 0;
    if (!rc) rc = ef_lmedit_autosave_dir(m->ed, m->auto_dir, (const char *const *)m->names, NULL);
    if (rc) {
        ef_shell_say(m->sh, EF_COL_WARN, "landmark autosave failed: %s (the work is still in memory)", ef_error_message());
        return rc;
    }
    m->autosaved_version = ef_lmedit_version(m->ed);
    return 0;
}

/* the landmark file number of shell frame f (1-based; "000012" -> 12), else f */
static int frame_number(const Lm *m, int f)
{
    if (f < 1 || f > m->n_names) return f;
    char *end;
    long v = strtol(m->names[f - 1], &end, 10);
    return *end == '\0' && v >= 1 && v <= 10000000 ? (int)v : f;
}

/* fapgen on the sequence as saved (its neutral: the one marked, else chosen); the note says
 * what happened, in red when faps.fap could not be recomputed (it is then marked stale). */
static void recompute_faps(Lm *m)
{
    EfShell *sh = m->sh;
    EfFapgenOptions o;
    EfFapgenSeqResult res;
    ef_fapgen_options_default(&o);
    memset(&res, 0, sizeof res);
    m->fap_failed = ef_fapgen_corpus_seq(sh->corpus, sh->seq_id, &o, &res) != 0;
    if (!m->fap_failed) {
        snprintf(m->fap_note, sizeof m->fap_note, "FAPs recomputed: faps.fap (%d frames)%s, neutral %s%s", res.n_frames,
                 res.wrote_obs ? " and obs.csv" : "", res.neutral, res.note[0] ? " - " : "");
        m->neutral_used = res.neutral_frame;
    } else {
        snprintf(m->fap_note, sizeof m->fap_note, "FAPs NOT recomputed (faps.fap is stale): %s", ef_error_message());
        m->neutral_used = 0;
    }
    if (res.note[0]) {
        size_t L = strlen(m->fap_note);
        snprintf(m->fap_note + L, sizeof m->fap_note - L, "%s", res.note);
    }
}

/* Ctrl+S: the edited frames' .pts + .flags into the corpus, then fapgen on the sequence. */
static int save(void *p)
{
    Lm *m = p;
    EfShell *sh = m->sh;
    if (!m->ed) return 0;
    int n = 0;
    if (ef_lmedit_save_dir(m->ed, m->lm_dir, (const char *const *)m->names, 0, &n)) {
        ef_shell_say(sh, EF_COL_WARN, "cannot save the landmarks: %s. They stay in memory (and in the autosave).", ef_error_message());
        return ef_error_code();
    }
    ef_lmedit_mark_saved(m->ed);
    m->autosaved_version = ef_lmedit_version(m->ed);
    ef_remove_tree(m->auto_dir);
    recompute_faps(m);
    if (sh->seq_idx >= 0 && sh->seq_idx < sh->n_status) ef_corpus_seq_status(sh->corpus, sh->seq_id, &sh->status[sh->seq_idx]);
    ef_shell_say(sh, m->fap_failed ? EF_COL_ERR : EF_COL_OK, "saved %d frames of landmarks into %s. %s", n, m->lm_dir, m->fap_note);
    return 0;
}

/* M: this frame is the sequence's neutral (meta.txt neutral=N, which fapgen uses; M on the
 * marked frame removes the mark), then the FAPs recomputed against it. */
static void mark_neutral(Lm *m)
{
    EfShell *sh = m->sh;
    const int file = frame_number(m, sh->cur);
    const int unmark = m->neutral_mark == file;
    char v[32];
    snprintf(v, sizeof v, "%d", file);
    if (ef_corpus_seq_set_meta(sh->corpus, sh->seq_id, "neutral", unmark ? NULL : v)) {
        ef_shell_say(sh, EF_COL_ERR, "cannot mark the neutral frame: %s", ef_error_message());
        return;
    }
    m->neutral_mark = unmark ? 0 : file;
    recompute_faps(m);
    ef_shell_say(sh, m->fap_failed ? EF_COL_ERR : EF_COL_OK, "%s. %s",
                 unmark ? "neutral mark removed (fapgen chooses one)" : "this frame is the neutral face (meta.txt)", m->fap_note);
}

static void load_gray(Lm *m);

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/* While a point is dragged, the points farther than ANCHOR_IOD outer-eye distances from where it
 * was grabbed are held where they are (anchors, not marked corrected), and the other free
 * points move by the drag's effect on the shape model's pinned refit (ef_lmedit_drag_shape,
 * docs/annotator.md): the drag reshapes its neighbourhood and nothing else. */
#define ANCHOR_IOD 0.6

static void count_refit(Lm *m, double t0)
{
    double ms = now_ms() - t0;
    m->refit_ms = ms;
    m->refit_ms_sum += ms;
    if (ms > m->refit_ms_max) m->refit_ms_max = ms;
    m->n_refits++;
}

/* Unpin (U / right-click) point i of the current frame: it goes where the shape model and the
 * image put it given the 67 others, which stay where they are. */
static void refit_point(Lm *m, int i)
{
    int f = m->sh->cur;
    if (!m->tracker || !ef_lmedit_has(m->ed, f)) return;
    load_gray(m);
    EfShape s = *ef_lmedit_shape(m->ed, f);
    double t0 = now_ms();
    int rc = ef_lmedit_refit_point(m->tracker, m->gray_frame == f ? m->gray : NULL, &s, i);
    count_refit(m, t0);
    if (rc == 0) ef_lmedit_set(m->ed, f, &s, NULL);
}

/* R: the whole frame refitted to the image through its corrected points (one undo step); a
 * frame without corrected points is fitted from its shape as tracking does. */
static void refit_frame(Lm *m)
{
    EfShell *sh = m->sh;
    int f = sh->cur;
    if (!m->tracker || !ef_lmedit_has(m->ed, f)) {
        ef_shell_say(sh, EF_COL_WARN, "refitting needs a tracker model and landmarks on this frame");
        return;
    }
    load_gray(m);
    if (m->gray_frame != f || !m->gray) {
        ef_shell_say(sh, EF_COL_WARN, "frame %d: cannot read the image to refit", f);
        return;
    }
    EfShape s = *ef_lmedit_shape(m->ed, f);
    EfFitInfo info;
    double t0 = now_ms();
    int np = 0, rc = ef_lmedit_refit_frame(m->tracker, m->gray, &s, ef_lmedit_flags(m->ed, f), &info, &np);
    count_refit(m, t0);
    if (rc || ef_lmedit_checkpoint(m->ed, f, f)) {
        ef_shell_say(sh, EF_COL_WARN, "frame %d: %s", f, ef_error_message());
        return;
    }
    ef_lmedit_set(m->ed, f, &s, NULL);
    if (np == 0) ef_lmedit_set_fit(m->ed, f, &info);
    ef_shell_say(sh, EF_COL_OK, "frame %d refitted to the image%s (Ctrl+Z undoes it)", f,
                 np ? " through its corrected points" : "");
}

static void load_gray(Lm *m)
{
    int f = m->sh->cur;
    if (m->gray_frame == f || f < 1 || f > m->n_names) return;
    ef_image_free(m->gray);
    char path[8400];
    snprintf(path, sizeof path, "%s/%s", m->frames_dir, ef_player_name(m->sh->player, f - 1));
    m->gray = ef_image_read(path, 1);
    m->gray_frame = f;
}

static void update_queue(Lm *m)
{
    if (ef_lmedit_version(m->ed) == m->queue_version) return;
    ef_lmedit_queue(m->ed, m->queue);
    m->queue_version = ef_lmedit_version(m->ed);
}

/* The next (dir > 0) / previous worst frame of the queue that is not corrected yet. */
static void go_worst(Lm *m, int dir)
{
    update_queue(m);
    int n = m->n_names;
    for (int k = 1; k <= n; k++) {
        int pos = m->queue_pos + dir * k;
        if (pos < 0 || pos >= n) break;
        int f = m->queue[pos];
        if (ef_lmedit_corrected(m->ed, f) && k < n) continue;
        m->queue_pos = pos;
        ef_shell_go_to(m->sh, f);
        return;
    }
    ef_shell_say(m->sh, EF_COL_TEXT_DIM, "no more frames to correct in that direction of the queue");
}

static int hit(const Lm *m, float mx, float my)
{
    const EfShape *s = ef_lmedit_shape(m->ed, m->sh->cur);
    if (!ef_lmedit_has(m->ed, m->sh->cur) || m->view.scale <= 0) return -1;
    int best = -1;
    float bd = HIT_PX * HIT_PX;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        float dx = m->view.ox + (float)s->x[i] * m->view.scale - mx, dy = m->view.oy + (float)s->y[i] * m->view.scale - my;
        if (dx * dx + dy * dy <= bd) {
            bd = dx * dx + dy * dy;
            best = i;
        }
    }
    return best;
}

static void prop_stop(Lm *m, const char *why)
{
    ef_shell_say(m->sh, EF_COL_OK, "propagated %d frames %s from frame %d; %s (Ctrl+Z undoes it)", m->prop_n,
                 m->prop_dir > 0 ? "forward" : "backward", m->prop_from, why);
    m->prop_dir = 0;
    ef_shell_autosave(m->sh);
}

static void prop_start(Lm *m, int dir)
{
    EfShell *sh = m->sh;
    int f = sh->cur, n = m->n_names;
    if (!m->tracker || !ef_lmedit_has(m->ed, f)) {
        ef_shell_say(sh, EF_COL_WARN, "propagation needs a tracker model and landmarks on this frame");
        return;
    }
    if ((dir > 0 && f >= n) || (dir < 0 && f <= 1)) return;
    if (!m->prop_out) m->prop_out = calloc((size_t)n, sizeof *m->prop_out);
    if (!m->prop_protect) m->prop_protect = calloc((size_t)n, 1);
    if (!m->prop_out || !m->prop_protect) return;
    for (int g = 1; g <= n; g++) m->prop_protect[g - 1] = (unsigned char)ef_lmedit_corrected(m->ed, g);
    if (dir > 0) ef_lmedit_checkpoint(m->ed, f + 1, n);
    else ef_lmedit_checkpoint(m->ed, 1, f - 1);
    m->prop_dir = dir;
    m->prop_from = m->prop_at = f;
    m->prop_n = 0;
}

/* Adapt + re-track (tracker/sequence.h): every frame not corrected by hand re-tracked from the
 * corrected ones with locally adapted models; stepped by adapt_step, applied when complete. */
static void adapt_start(Lm *m)
{
    EfShell *sh = m->sh;
    int n = m->n_names, nc = 0;
    if (!m->tracker) {
        ef_shell_say(sh, EF_COL_WARN, "adapt + re-track needs a tracker model");
        return;
    }
    EfShape *shapes = calloc((size_t)n, sizeof *shapes);
    unsigned char *corr = calloc((size_t)n, 1), *has = calloc((size_t)n, 1);
    if (shapes && corr && has) {
        for (int g = 1; g <= n; g++) {
            if (!(has[g - 1] = (unsigned char)ef_lmedit_has(m->ed, g))) continue;
            shapes[g - 1] = *ef_lmedit_shape(m->ed, g);
            nc += corr[g - 1] = (unsigned char)ef_lmedit_corrected(m->ed, g);
        }
        if (nc == 0) ef_shell_say(sh, EF_COL_WARN, "adapt + re-track needs frames corrected by hand: correct a few first");
        else if (!(m->adapt = ef_tracker_retrack_new(m->tracker, m->frames_dir, (char *const *)m->player_names, n, shapes,
                                                     corr, shapes, has, NULL)))
            ef_shell_say(sh, EF_COL_WARN, "adapt: %s", ef_error_message());
    }
    free(shapes);
    free(corr);
    free(has);
    m->adapt_nc = nc;
    m->prop_n = 0;
}

/* One chunk of adapt + re-track; at the end its frames replace the present ones (one undo step). */
static void adapt_step(Lm *m)
{
    EfShell *sh = m->sh;
    int rc = ef_tracker_retrack_step(m->adapt, PROP_CHUNK);
    ef_tracker_retrack_progress(m->adapt, &m->prop_n, NULL);
    if (rc > 0) return;
    if (rc < 0) {
        ef_shell_say(sh, EF_COL_WARN, "adapt + re-track: %s", ef_error_message());
    } else {
        EfSeqResult res;
        const EfSeqFrame *fr = ef_tracker_retrack_frames(m->adapt, &res);
        unsigned char none[EF_SHAPE_N] = {0};
        ef_lmedit_checkpoint(m->ed, 1, m->n_names);
        for (int g = 1; g <= m->n_names; g++) {
            if (!fr[g - 1].done || !fr[g - 1].has_shape) continue;
            ef_lmedit_set(m->ed, g, &fr[g - 1].shape, none);
            ef_lmedit_set_quality(m->ed, g, fr[g - 1].info.quality);
        }
        m->prop_n = res.n_done;
        ef_shell_say(sh, EF_COL_OK, "adapted the tracker to %d corrected frames, re-tracked %d frames (Ctrl+Z undoes it)",
                     m->adapt_nc, res.n_done);
        ef_shell_autosave(sh);
    }
    ef_tracker_retrack_free(m->adapt);
    m->adapt = NULL;
}

/* One chunk of the propagation: frames prop_at + dir ... tracked from prop_at's shape; frames
 * corrected by hand stop it (they are never overwritten), so does a fit below PROP_MIN_QUALITY. */
static void prop_step(Lm *m)
{
    EfShell *sh = m->sh;
    EfSeqParams p;
    EfSeqResult res;
    ef_tracker_seq_params_default(&p);
    EfShape start = *ef_lmedit_shape(m->ed, m->prop_at);
    p.start = m->prop_at - 1;
    p.start_shape = &start;
    p.direction = m->prop_dir;
    p.count = PROP_CHUNK;
    p.min_quality = PROP_MIN_QUALITY;
    p.protect = m->prop_protect;
    if (ef_tracker_seq_track(m->tracker, m->frames_dir, (char *const *)m->player_names, m->n_names, &p, m->prop_out, &res)) {
        ef_shell_say(sh, EF_COL_WARN, "propagation: %s", ef_error_message());
        m->prop_dir = 0;
        return;
    }
    int last = m->prop_at;
    for (int k = 1; k <= PROP_CHUNK; k++) {
        int g = m->prop_at + k * m->prop_dir;
        if (g < 1 || g > m->n_names || !m->prop_out[g - 1].done) break;
        if (m->prop_out[g - 1].has_shape) {
            unsigned char none[EF_SHAPE_N] = {0};
            ef_lmedit_set(m->ed, g, &m->prop_out[g - 1].shape, none);
            ef_lmedit_set_fit(m->ed, g, &m->prop_out[g - 1].info); /* saved as its .fit */
            m->prop_out[g - 1].done = 0;
            m->prop_n++;
            last = g;
        }
    }
    m->prop_at = last;
    ef_shell_go_to(sh, last);
    if (res.stop == EF_SEQ_PROTECTED) prop_stop(m, "stopped before a frame corrected by hand");
    else if (res.stop == EF_SEQ_QUALITY) prop_stop(m, "stopped where the fit quality drops");
    else if (res.stop == EF_SEQ_CANCELLED || res.n_done < PROP_CHUNK || last == 1 || last == m->n_names) prop_stop(m, "reached the end");
}

static void run_action(Lm *m)
{
    EfShell *sh = m->sh;
    int act = m->action, f = sh->cur, g = 0;
    m->action = ACT_NONE;
    if (act == ACT_SAVE) save(m);
    else if (act == ACT_NEXT_WORST) go_worst(m, 1);
    else if (act == ACT_PROP_FWD) prop_start(m, 1);
    else if (act == ACT_PROP_BACK) prop_start(m, -1);
    else if (act == ACT_ADAPT) adapt_start(m);
    else if (act == ACT_REFIT) refit_frame(m);
    else if (act == ACT_NEUTRAL) mark_neutral(m);
    else if (act == ACT_PREV_WORST) go_worst(m, -1);
    else if (act == ACT_UNDO) {
        if (ef_lmedit_undo(m->ed, &g) == 0) {
            ef_shell_go_to(sh, g);
            ef_shell_say(sh, EF_COL_TEXT_DIM, "undone (frame %d)", g);
        }
    } else if (act == ACT_REDO) {
        if (ef_lmedit_redo(m->ed, &g) == 0) {
            ef_shell_go_to(sh, g);
            ef_shell_say(sh, EF_COL_TEXT_DIM, "redone (frame %d)", g);
        }
    } else if (act == ACT_COPY) {
        if (ef_lmedit_copy_prev(m->ed, f) == 0) ef_shell_say(sh, EF_COL_OK, "frame %d: copied frame %d's shape (Ctrl+Z undoes it)", f, f - 1);
        else ef_shell_say(sh, EF_COL_WARN, "%s", ef_error_message());
    } else if (act == ACT_INTERP) {
        int lo = ef_lmedit_corrected(m->ed, f) ? f : ef_lmedit_prev_corrected(m->ed, f), hi = ef_lmedit_next_corrected(m->ed, f);
        int k = lo && hi ? ef_lmedit_interpolate(m->ed, lo, hi) : -1;
        if (k > 0) ef_shell_say(sh, EF_COL_OK, "interpolated frames %d-%d between the corrected frames %d and %d", lo + 1, hi - 1, lo, hi);
        else ef_shell_say(sh, EF_COL_WARN, "interpolation needs a corrected frame before (or at) this one and one after it");
    } else if (act == ACT_DETECT) {
        EfShape s;
        EfFitInfo info;
        load_gray(m);
        if (!m->tracker || !m->gray) ef_shell_say(sh, EF_COL_WARN, "no tracker model or frame image");
        else if (ef_lmedit_checkpoint(m->ed, f, f) == 0 && ef_tracker_detect(m->tracker, m->gray, &s, NULL, &info) == 0) {
            unsigned char none[EF_SHAPE_N] = {0};
            ef_lmedit_set(m->ed, f, &s, none);
            ef_lmedit_set_fit(m->ed, f, &info);
            ef_shell_say(sh, EF_COL_OK, "frame %d: detected and fitted (Ctrl+Z undoes it)", f);
        } else ef_shell_say(sh, EF_COL_WARN, "frame %d: %s", f, ef_error_message());
    }
}

static void update(void *p, double dt)
{
    Lm *m = p;
    EfShell *sh = m->sh;
    (void)dt;
    if (!m->ed && load_seq(m)) return;
    if (m->adapt) { /* adapt + re-track: one chunk per displayed frame, Escape cancels (nothing changed) */
        if (ef_gui_key_pressed(EF_GUI_KEY_ESCAPE, 0)) {
            ef_tracker_retrack_free(m->adapt);
            m->adapt = NULL;
            ef_shell_say(sh, EF_COL_TEXT_DIM, "adapt + re-track cancelled: nothing changed");
        } else {
            adapt_step(m);
        }
        return;
    }
    if (m->prop_dir) { /* propagating: one chunk per displayed frame, Escape cancels */
        if (ef_gui_key_pressed(EF_GUI_KEY_ESCAPE, 0)) prop_stop(m, "cancelled");
        else prop_step(m);
        return;
    }
    run_action(m);
    if (sh->bench_frames > 0) ef_shell_go_to(sh, sh->cur % sh->n_frames + 1); /* --bench: every frame with its overlay */
    int f = sh->cur;
    float mx, my;
    ef_gui_mouse_pos(&mx, &my);
    m->hover = m->view.hovered ? hit(m, mx, my) : -1;
    if (m->drag < 0 && m->view.hovered && ef_gui_mouse_clicked(0) && m->hover >= 0) {
        m->drag = m->sel = m->hover;
        m->drag_mx = mx;
        m->drag_my = my;
        ef_lmedit_checkpoint(m->ed, f, f);
        ef_lmedit_drag_begin(&m->dg, m->fine ? NULL : m->tracker, ef_lmedit_shape(m->ed, f), ef_lmedit_flags(m->ed, f), m->drag,
                             ANCHOR_IOD);
    }
    if (m->drag >= 0) {
        if (!ef_gui_mouse_down(0)) {
            m->drag = -1;
            ef_shell_autosave(sh);
        } else if ((mx != m->drag_mx || my != m->drag_my) && m->view.scale > 0) {
            const EfShape *s = ef_lmedit_shape(m->ed, f);
            /* move by the mouse's displacement (a grab off the point's centre does not jump) */
            double x = s->x[m->drag] + (mx - m->drag_mx) / m->view.scale, y = s->y[m->drag] + (my - m->drag_my) / m->view.scale;
            m->drag_mx = mx;
            m->drag_my = my;
            EfShape out;
            double t0 = now_ms();
            ef_lmedit_drag_shape(&m->dg, x, y, &out);
            if (m->dg.model) count_refit(m, t0);
            ef_lmedit_set(m->ed, f, &out, NULL);
            ef_lmedit_flag(m->ed, f, m->drag, EF_LM_CORRECTED, 0);
        }
    }
    if (m->view.hovered && ef_gui_mouse_clicked(1) && m->hover >= 0) { /* right-click: unpin */
        ef_lmedit_checkpoint(m->ed, f, f);
        ef_lmedit_flag(m->ed, f, m->hover, 0, EF_LM_CORRECTED);
        m->sel = m->hover;
        if (!m->fine) refit_point(m, m->hover);
    }
}

static void draw_overlay(Lm *m)
{
    EfShell *sh = m->sh;
    int f = sh->cur;
    const EfFrameView *v = &m->view;
    if (!ef_lmedit_has(m->ed, f) || v->scale <= 0) return;
    const EfShape *s = ef_lmedit_shape(m->ed, f);
    const unsigned char *fl = ef_lmedit_flags(m->ed, f);
    float px[EF_SHAPE_N], py[EF_SHAPE_N], line[2 * (EF_SHAPE_N + 1)];
    for (int i = 0; i < EF_SHAPE_N; i++) {
        px[i] = v->ox + (float)s->x[i] * v->scale;
        py[i] = v->oy + (float)s->y[i] * v->scale;
    }
    ef_gui_push_clip(v->x0, v->y0, v->x1, v->y1);
    for (int p = 0; p < N_PARTS; p++) {
        int k = 0;
        for (int i = k_parts[p][0]; i < k_parts[p][1]; i++) {
            line[2 * k] = px[i];
            line[2 * k + 1] = py[i];
            k++;
        }
        if (k_parts[p][2]) {
            line[2 * k] = px[k_parts[p][0]];
            line[2 * k + 1] = py[k_parts[p][0]];
            k++;
        }
        ef_gui_draw_polyline(line, k, (k_part_cols[p] & 0x00ffffffu) | 0xb0000000u, 1.5f);
    }
    float r = 3.5f;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        uint32_t col = k_part_cols[part_of(i)];
        if (fl[i] & EF_LM_OCCLUDED) { /* hollow grey with a cross */
            ef_gui_draw_circle(px[i], py[i], r + 1, EF_GUI_RGBA(200, 200, 200, 255), 1.5f);
            ef_gui_draw_line(px[i] - r, py[i] - r, px[i] + r, py[i] + r, EF_GUI_RGBA(200, 200, 200, 255), 1.5f);
        } else if (fl[i] & EF_LM_CORRECTED) { /* pinned: a filled square with a black rim */
            ef_gui_draw_rect_filled(px[i] - r - 1, py[i] - r - 1, px[i] + r + 1, py[i] + r + 1, EF_GUI_RGBA(0, 0, 0, 255));
            ef_gui_draw_rect_filled(px[i] - r, py[i] - r, px[i] + r, py[i] + r, EF_GUI_RGBA(255, 240, 60, 255));
        } else {
            ef_gui_draw_circle_filled(px[i], py[i], r, col);
        }
        if (i == m->sel) ef_gui_draw_circle(px[i], py[i], r + 4, EF_GUI_RGBA(255, 255, 255, 255), 2);
        else if (i == m->hover) ef_gui_draw_circle(px[i], py[i], r + 3, EF_GUI_RGBA(255, 255, 255, 160), 1);
    }
    if (m->hover >= 0) {
        int i = m->hover;
        snprintf(m->info, sizeof m->info, " %d (iBUG %d)  %s%s%s ", i, i + 1, ef_shape_point_name(i), fl[i] & EF_LM_CORRECTED ? "  pinned" : "",
                 fl[i] & EF_LM_OCCLUDED ? "  occluded" : "");
        float tw, th;
        ef_gui_calc_text_size(m->info, &tw, &th);
        ef_gui_draw_rect_filled(px[i] + 10, py[i] - th - 10, px[i] + 10 + tw, py[i] - 8, EF_GUI_RGBA(0, 0, 0, 200));
        ef_gui_draw_text(px[i] + 10, py[i] - th - 9, EF_GUI_RGBA(255, 255, 255, 255), m->info);
    }
    ef_gui_pop_clip();
}

static void draw_side(Lm *m)
{
    EfShell *sh = m->sh;
    int f = sh->cur;
    double q = ef_lmedit_quality(m->ed, f);
    if (m->load_err[0]) {
        ef_gui_text_colored(EF_COL_WARN, "A LANDMARKS FILE COULD NOT BE READ (not saved over):");
        ef_gui_text_wrapped(m->load_err);
    }
    if (ef_lmedit_unreadable(m->ed, f)) ef_gui_text_colored(EF_COL_WARN, "this frame's landmarks file could not be read");
    ef_gui_text("Frame %d / %d", f, sh->n_frames);
    if (q >= 0) ef_gui_text_colored(q < 0.5 ? EF_COL_WARN : EF_COL_OK, "tracker quality %.2f", q);
    else ef_gui_text_colored(EF_COL_TEXT_DIM, "tracker quality: unknown");
    if (!ef_lmedit_has(m->ed, f)) ef_gui_text_colored(EF_COL_WARN, "no landmarks on this frame (C copies, T fits)");
    ef_gui_text("%s", ef_lmedit_corrected(m->ed, f) ? "corrected by hand" : "as tracked");
    ef_gui_separator();
    if (m->sel >= 0) {
        const EfShape *s = ef_lmedit_shape(m->ed, f);
        int mir = ef_shape_mirror(m->sel);
        ef_gui_text("point %d (iBUG %d): %s", m->sel, m->sel + 1, ef_shape_point_name(m->sel));
        ef_gui_text_colored(EF_COL_TEXT_DIM, "mirror %d: %s", mir, ef_shape_point_name(mir));
        if (ef_lmedit_has(m->ed, f)) ef_gui_text("at (%.1f, %.1f)%s%s", s->x[m->sel], s->y[m->sel],
                                                 ef_lmedit_flags(m->ed, f)[m->sel] & EF_LM_CORRECTED ? " pinned" : "",
                                                 ef_lmedit_flags(m->ed, f)[m->sel] & EF_LM_OCCLUDED ? " occluded" : "");
    } else {
        ef_gui_text_colored(EF_COL_TEXT_DIM, "click a point to select it, drag to move it");
    }
    ef_gui_separator();
    ef_gui_checkbox("fine: move one point alone (F)", &m->fine);
    if (m->n_refits) ef_gui_text_colored(EF_COL_TEXT_DIM, "refit %.1f ms (mean %.1f, max %.1f)", m->refit_ms, m->refit_ms_sum / m->n_refits, m->refit_ms_max);
    if (ef_gui_button("Undo (Ctrl+Z)", 0, 0)) m->action = ACT_UNDO;
    ef_gui_same_line(-1);
    if (ef_gui_button("Redo (Ctrl+Y)", 0, 0)) m->action = ACT_REDO;
    if (ef_gui_button("Copy previous (C)", 0, 0)) m->action = ACT_COPY;
    ef_gui_same_line(-1);
    if (ef_gui_button("Interpolate (I)", 0, 0)) m->action = ACT_INTERP;
    if (ef_gui_button("< worst (B)", 0, 0)) m->action = ACT_PREV_WORST;
    ef_gui_same_line(-1);
    if (ef_gui_button("next worst (N) >", 0, 0)) m->action = ACT_NEXT_WORST;
    if (m->prop_dir || m->adapt) {
        char ov[64];
        int total = m->prop_dir > 0 ? m->n_names - m->prop_from : m->prop_from - 1;
        if (m->adapt) ef_tracker_retrack_progress(m->adapt, NULL, &total);
        snprintf(ov, sizeof ov, "%s: %d / %d (Esc)", m->adapt ? "re-tracking (adapted)" : "propagating", m->prop_n, total);
        ef_gui_progress_bar(total > 0 ? (float)m->prop_n / total : 1, -1, 0, ov);
    } else {
        if (ef_gui_button("<< Propagate (Shift+P)", 0, 0)) m->action = ACT_PROP_BACK;
        ef_gui_same_line(-1);
        if (ef_gui_button("Propagate (P) >>", 0, 0)) m->action = ACT_PROP_FWD;
        if (ef_gui_button("Adapt + re-track (A)", 0, 0)) m->action = ACT_ADAPT;
        ef_gui_same_line(-1);
        if (ef_gui_button("Refit frame (R)", 0, 0)) m->action = ACT_REFIT;
        ef_gui_tooltip("Refit this frame to the image through its corrected points (Ctrl+Z undoes it)");
    }
    if (ef_gui_button_colored("Save + FAPs (Ctrl+S)", EF_GUI_RGBA(40, 120, 60, 255), 0, 0)) m->action = ACT_SAVE;
    int nd = ef_lmedit_n_dirty(m->ed);
    if (nd) ef_gui_text_colored(EF_COL_WARN, "%d frame%s edited, unsaved", nd, nd == 1 ? "" : "s");
    else ef_gui_text_colored(EF_COL_TEXT_DIM, "no unsaved landmark edits");
    if (m->fap_note[0]) ef_gui_text_wrapped_colored(m->fap_failed ? EF_COL_ERR : EF_COL_TEXT_DIM, m->fap_note);
    const int here = frame_number(m, f);
    if (ef_gui_button(m->neutral_mark == here ? "Unmark neutral (M)" : "Mark as neutral (M)", 0, 0)) m->action = ACT_NEUTRAL;
    ef_gui_tooltip("The FAPs measure every frame against the neutral face: mark a frame with the eyes open, the mouth "
                   "closed and no expression (else fapgen chooses one)");
    ef_gui_same_line(-1);
    if (m->neutral_mark) ef_gui_text_colored(m->neutral_mark == here ? EF_COL_OK : EF_COL_TEXT_DIM, "neutral: frame %d (marked)", m->neutral_mark);
    else if (m->neutral_used) ef_gui_text_colored(EF_COL_TEXT_DIM, "neutral: frame %d (chosen)", m->neutral_used);
    else ef_gui_text_colored(EF_COL_TEXT_DIM, "neutral: chosen at save");
    ef_gui_separator();
    ef_gui_text("Worst first (quality, jumps):");
    update_queue(m);
    float aw, ah;
    ef_gui_content_avail(&aw, &ah);
    if (ef_gui_begin_table("queue", 3, aw, ah - 4)) {
        ef_gui_table_setup_column("frame", 60);
        ef_gui_table_setup_column("badness", 70);
        ef_gui_table_setup_column("state", 0);
        ef_gui_table_headers_row();
        for (int k = 0; k < m->n_names && k < 200; k++) {
            int g = m->queue[k];
            ef_gui_push_id(g);
            ef_gui_table_next_row();
            ef_gui_table_next_column();
            snprintf(m->info, sizeof m->info, "%d", g);
            if (ef_gui_selectable(m->info, g == f, 1)) {
                ef_shell_go_to(sh, g);
                m->queue_pos = k;
            }
            ef_gui_table_next_column();
            ef_gui_text("%.2f", ef_lmedit_badness(m->ed, g));
            ef_gui_table_next_column();
            if (ef_lmedit_corrected(m->ed, g)) ef_gui_text_colored(EF_COL_OK, "done");
            else if (ef_lmedit_dirty(m->ed, g)) ef_gui_text_colored(EF_COL_WARN, "edited");
            else ef_gui_text_colored(EF_COL_TEXT_DIM, "-");
            ef_gui_pop_id();
        }
        ef_gui_end_table();
    }
}

static void draw(void *p, float x0, float y0, float W, float H)
{
    Lm *m = p;
    EfShell *sh = m->sh;
    if (!m->ed) return;
    float lw = W - SIDE_W;
    if (ef_gui_begin_window("Landmarks##lmview", x0, y0, lw, H, EF_GUI_WIN_PANEL | EF_GUI_WIN_NO_SCROLLBAR)) {
        float cx, cy, aw, ah;
        ef_gui_cursor_screen_pos(&cx, &cy);
        ef_gui_content_avail(&aw, &ah);
        ef_frameview_draw(sh, &m->view, "##lmframe", cx, cy, aw, ah - 30, m->drag < 0 && m->hover < 0);
        draw_overlay(m);
        ef_gui_set_cursor_screen_pos(cx, cy + ah - 26);
        int f = sh->cur;
        ef_gui_push_item_width(aw - 90);
        if (ef_gui_slider_int("frame", &f, 1, sh->n_frames, "frame %d")) ef_shell_go_to(sh, f);
        ef_gui_pop_item_width();
    }
    ef_gui_end_window();
    if (ef_gui_begin_window("Correction##lmside", x0 + lw, y0, SIDE_W, H, EF_GUI_WIN_PANEL | EF_GUI_WIN_NO_SCROLLBAR)) draw_side(m);
    ef_gui_end_window();
}

static void key(void *p)
{
    Lm *m = p;
    EfShell *sh = m->sh;
    if (!m->ed) return;
    int ctrl = ef_gui_mods() & EF_GUI_MOD_CTRL, shift = ef_gui_mods() & EF_GUI_MOD_SHIFT, f = sh->cur;
    int step = ef_gui_key_pressed(EF_GUI_KEY_RIGHT, 1) - ef_gui_key_pressed(EF_GUI_KEY_LEFT, 1) +
               10 * (ef_gui_key_pressed(EF_GUI_KEY_PAGE_DOWN, 1) - ef_gui_key_pressed(EF_GUI_KEY_PAGE_UP, 1));
    if (step && m->drag < 0) ef_shell_go_to(sh, f + step);
    if (ctrl && ef_gui_key_pressed('Z', 0)) m->action = ACT_UNDO;
    if (ctrl && ef_gui_key_pressed('Y', 0)) m->action = ACT_REDO;
    if (ctrl) return;
    if (ef_gui_key_pressed('N', 0)) m->action = ACT_NEXT_WORST;
    if (ef_gui_key_pressed('B', 0)) m->action = ACT_PREV_WORST;
    if (ef_gui_key_pressed('C', 0)) m->action = ACT_COPY;
    if (ef_gui_key_pressed('I', 0)) m->action = ACT_INTERP;
    if (ef_gui_key_pressed('T', 0)) m->action = ACT_DETECT;
    if (ef_gui_key_pressed('R', 0)) m->action = ACT_REFIT;
    if (ef_gui_key_pressed('A', 0)) m->action = ACT_ADAPT;
    if (ef_gui_key_pressed('P', 0)) m->action = shift ? ACT_PROP_BACK : ACT_PROP_FWD;
    if (ef_gui_key_pressed('F', 0)) m->fine = !m->fine;
    if (ef_gui_key_pressed('M', 0)) m->action = ACT_NEUTRAL;
    if (ef_gui_key_pressed(EF_GUI_KEY_0, 0)) ef_frameview_reset(&m->view);
    if (ef_gui_key_pressed(EF_GUI_KEY_TAB, 1)) m->sel = ((m->sel < 0 ? 0 : m->sel) + (shift ? EF_SHAPE_N - 1 : 1)) % EF_SHAPE_N;
    if (m->sel >= 0 && ef_lmedit_has(m->ed, f)) {
        if (ef_gui_key_pressed('O', 0)) {
            ef_lmedit_checkpoint(m->ed, f, f);
            int occ = ef_lmedit_flags(m->ed, f)[m->sel] & EF_LM_OCCLUDED;
            ef_lmedit_flag(m->ed, f, m->sel, occ ? 0 : EF_LM_OCCLUDED, occ ? EF_LM_OCCLUDED : 0);
            ef_shell_say(sh, EF_COL_TEXT_DIM, "point %d %s", m->sel, occ ? "visible" : "occluded");
        }
        if (ef_gui_key_pressed('U', 0)) {
            ef_lmedit_checkpoint(m->ed, f, f);
            ef_lmedit_flag(m->ed, f, m->sel, 0, EF_LM_CORRECTED);
            if (!m->fine) refit_point(m, m->sel);
        }
    }
}

static const char *hint(const void *p)
{
    (void)p;
    return "drag a point   F fine   O occluded   U unpin   R refit   N/B worst   P propagate   A adapt+re-track   C copy   I interpolate   M neutral   Ctrl+Z undo   Ctrl+S save+FAPs";
}

static void status(const void *p, char *buf, size_t size)
{
    const Lm *m = p;
    int first = m->ed && m->queue && m->queue_version == ef_lmedit_version(m->ed) ? m->queue[0] : 0;
    ef_shell_appendf(buf, size, "lm_loaded=%d\nlm_load_error=%d\nlm_view=%.3f %.3f %.5f\nlm_sel=%d\nlm_drag=%d\nlm_dirty=%d\nlm_fine=%d\nlm_queue_first=%d\nlm_refits=%ld\nlm_autosaved=%d\nlm_prop=%d\nlm_prop_n=%d\nlm_adapt=%d\nlm_neutral_mark=%d\nlm_neutral_used=%d\nlm_fap_failed=%d\n",
             m->ed != NULL, m->load_err[0] != '\0', m->view.ox, m->view.oy, m->view.scale, m->sel, m->drag, m->ed ? ef_lmedit_n_dirty(m->ed) : 0, m->fine,
             first, m->n_refits, m->ed && ef_lmedit_n_dirty(m->ed) > 0 && ef_lmedit_version(m->ed) == m->autosaved_version, m->prop_dir, m->prop_n, m->adapt != NULL, m->neutral_mark, m->neutral_used, m->fap_failed);
}

const EfMode ef_mode_landmarks = {
    .name = "landmarks", .tab = "Landmarks (F5)", .needs_seq = 1, .create = create, .destroy = destroy, .enter = enter,
    .seq_changed = seq_changed, .key = key, .update = update, .draw = draw, .hint = hint, .status = status,
    .unsaved = unsaved, .save = save, .autosave = autosave,
};
