/* emofap annotator: the workstation window (see app.h). */
#define _POSIX_C_SOURCE 200809L
#include "annotator/app.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "adapters/gui.h"
#include "annotator/agreement.h"
#include "annotator/browse.h"
#include "annotator/disc.h"
#include "annotator/journal.h"
#include "annotator/player.h"
#include "annotator/tracerec.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/log.h"
#include "core/trace.h"

enum { MODE_BROWSE = 0, MODE_TRACE = 1, MODE_AGREE = 2 };
static const char *k_mode_names[] = {"browse", "trace", "agree"};

#define COUNTDOWN_S 1.0
#define MAX_AGREE 8

static const uint32_t k_rater_cols[MAX_AGREE] = {
    EF_GUI_RGBA(90, 170, 255, 255), EF_GUI_RGBA(255, 150, 60, 255), EF_GUI_RGBA(120, 220, 120, 255),
    EF_GUI_RGBA(230, 90, 200, 255), EF_GUI_RGBA(240, 230, 90, 255), EF_GUI_RGBA(160, 160, 160, 255),
    EF_GUI_RGBA(90, 230, 230, 255), EF_GUI_RGBA(255, 90, 90, 255)};
#define COL_TEXT_DIM EF_GUI_RGBA(170, 170, 180, 255)
#define COL_WARN EF_GUI_RGBA(255, 190, 70, 255)
#define COL_OK EF_GUI_RGBA(120, 220, 120, 255)
#define COL_E EF_GUI_RGBA(90, 170, 255, 255)
#define COL_A EF_GUI_RGBA(255, 150, 60, 255)

typedef struct {
    /* corpus */
    EfCorpus *corpus;
    char root[4096];
    char open_path[1024];
    EfSeqStatus *status;
    int n_status;
    int sel;
    char filter[128];
    /* rater */
    char rater[64];
    char rater_edit[64];
    int mode;
    /* current sequence */
    int seq_idx;
    char seq_id[128];
    double fps;
    int n_frames;
    EfPlayer *player;
    unsigned tex;
    int tex_frame, tex_w, tex_h;
    long dropped;
    EfTraceRec *rec;
    unsigned long saved_version, journaled_version;
    int cur; /* 1-based */
    double play_pos;
    int playing;
    double countdown;
    int in_take, last_rec_frame;
    double last_e, last_a;
    int range_lo, range_hi, retrace;
    float speed;
    double cur_e, cur_a;
    int cursor_live;
    /* frame view */
    float zoom, pan_x, pan_y;
    /* CARMA */
    char carma_e[1024], carma_a[1024];
    /* agreement */
    int agree_k, agree_n;
    char agree_raters[MAX_AGREE][80];
    EfTrace *agree_tr[MAX_AGREE];
    EfAgreeStats agree_stats[2];
    int agree_ok;
    char agree_msg[256];
    /* ui state */
    int show_help;
    double autosave_s, last_autosave;
    char autosave_err[512]; /* the last autosave failure, said once until it changes */
    char message[512];
    uint32_t message_col;
    double message_time;
    int restore_pending, quit_pending, quit;
    EfJournalEntry *restore;
    int n_restore;
    /* hooks */
    int fixed_dt;
    char shot_dir[4096];
    int shots, want_shot;
    char status_path[4096];
    char last_status[1024];
    int bench_frames;
    double clock;
    /* disc geometry of the last frame (for tests) */
    float disc_cx, disc_cy, disc_r;
} App;

/* ------------------------------------------------------------------ helpers */

static void say(App *app, uint32_t col, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static void say(App *app, uint32_t col, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(app->message, sizeof app->message, fmt, ap);
    va_end(ap);
    app->message_col = col;
    app->message_time = app->clock;
    ef_log_info("%s", app->message);
}

static int unsaved(const App *app)
{
    return app->rec && ef_tracerec_version(app->rec) != app->saved_version;
}

static void trace_path(const App *app, const char *seq, const char *rater, char *out, size_t sz)
{
    char name[128];
    snprintf(name, sizeof name, "trace.%s.csv", rater);
    if (ef_corpus_seq_path(app->corpus, seq, name, out, sz)) out[0] = '\0';
}

static void refresh_status(App *app)
{
    free(app->status);
    app->status = NULL;
    app->n_status = 0;
    if (!app->corpus) return;
    int n = ef_corpus_count(app->corpus);
    app->status = calloc((size_t)(n ? n : 1), sizeof *app->status);
    if (!app->status) return;
    for (int i = 0; i < n; i++) ef_browse_seq_status(app->corpus, ef_corpus_seq(app->corpus, i)->id, &app->status[i]);
    app->n_status = n;
}

static void write_session(App *app)
{
    if (!app->corpus) return;
    EfJournalSession s;
    memset(&s, 0, sizeof s);
    snprintf(s.seq, sizeof s.seq, "%s", app->seq_id);
    snprintf(s.rater, sizeof s.rater, "%s", app->rater);
    snprintf(s.mode, sizeof s.mode, "%s", k_mode_names[app->mode]);
    s.frame = app->cur;
    if (ef_journal_write_session(app->root, &s)) ef_log_warn("session: %s", ef_error_message());
}

/* Writes the unsaved recording to the journal (autosave). */
static int autosave(App *app)
{
    app->last_autosave = app->clock;
    if (!app->rec || !unsaved(app) || ef_tracerec_version(app->rec) == app->journaled_version) return 0;
    EfTrace *t = NULL;
    int rc = ef_tracerec_to_trace(app->rec, &t);
    if (!rc) rc = ef_journal_save(app->root, app->seq_id, app->rater, t);
    ef_trace_free(t);
    if (rc) {
        /* retried every period (the folder may become writable), but said once: repeating it
         * would hide a "cannot save" message the rater needs to read */
        if (strcmp(app->autosave_err, ef_error_message()) != 0) {
            snprintf(app->autosave_err, sizeof app->autosave_err, "%s", ef_error_message());
            say(app, COL_WARN, "autosave failed: %s (the work is still in memory)", app->autosave_err);
        }
        return rc;
    }
    app->autosave_err[0] = '\0';
    app->journaled_version = ef_tracerec_version(app->rec);
    write_session(app);
    return 0;
}

static int save_current(App *app)
{
    if (!app->rec) return 0;
    char path[4096];
    EfTrace *t = NULL;
    trace_path(app, app->seq_id, app->rater, path, sizeof path);
    int rc = ef_tracerec_to_trace(app->rec, &t);
    if (!rc) rc = ef_trace_write(path, t);
    int rows = t ? t->n : 0;
    ef_trace_free(t);
    if (rc) {
        say(app, COL_WARN, "cannot save: %s. The trace stays in memory: make the folder writable and press Ctrl+S again.",
            ef_error_message());
        return rc;
    }
    ef_journal_remove(app->root, app->seq_id, app->rater);
    app->saved_version = app->journaled_version = ef_tracerec_version(app->rec);
    if (app->seq_idx >= 0 && app->seq_idx < app->n_status)
        ef_browse_seq_status(app->corpus, app->seq_id, &app->status[app->seq_idx]);
    say(app, COL_OK, "saved %d frames to %s", rows, path);
    return 0;
}

/* Saves every journal entry (other sequences' unsaved work) into the corpus. */
static int save_all(App *app)
{
    int rc = save_current(app);
    EfJournalEntry *e = NULL;
    int n = 0;
    if (ef_journal_list(app->root, &e, &n)) return ef_error_code();
    for (int i = 0; i < n; i++) {
        EfTrace *t = NULL;
        char path[4096];
        if (ef_journal_load(app->root, e[i].seq, e[i].rater, &t)) {
            rc = ef_error_code();
            continue;
        }
        trace_path(app, e[i].seq, e[i].rater, path, sizeof path);
        if (path[0] && ef_trace_write(path, t) == 0) ef_journal_remove(app->root, e[i].seq, e[i].rater);
        else rc = EF_ERR_IO;
        ef_trace_free(t);
    }
    free(e);
    refresh_status(app);
    return rc;
}

static void close_seq(App *app)
{
    if (app->rec && unsaved(app)) autosave(app);
    ef_player_free(app->player);
    app->player = NULL;
    ef_tracerec_free(app->rec);
    app->rec = NULL;
    app->playing = 0;
    app->countdown = 0;
    app->in_take = 0;
    app->tex_frame = -1;
}

static int open_seq(App *app, int idx)
{
    if (!app->corpus || idx < 0 || idx >= ef_corpus_count(app->corpus)) return EF_ERR_RANGE;
    close_seq(app);
    const EfCorpusSeq *s = ef_corpus_seq(app->corpus, idx);
    char frames[4096];
    app->seq_idx = idx;
    app->sel = idx;
    snprintf(app->seq_id, sizeof app->seq_id, "%s", s->id);
    app->fps = ef_corpus_seq_fps(app->corpus, s->id);
    if (!(app->fps > 0)) app->fps = 25;
    if (ef_corpus_seq_path(app->corpus, s->id, "frames", frames, sizeof frames)) return ef_error_code();
    app->player = ef_player_new(frames, 24);
    if (!app->player) {
        say(app, COL_WARN, "cannot open %s: %s", s->id, ef_error_message());
        app->seq_id[0] = '\0';
        app->seq_idx = -1;
        return EF_ERR_NOTFOUND;
    }
    app->n_frames = ef_player_count(app->player);
    app->rec = ef_tracerec_new(app->n_frames, app->fps);
    if (!app->rec) return ef_error_code();
    app->saved_version = ef_tracerec_version(app->rec);
    EfTrace *t = NULL;
    char path[4096];
    if (ef_journal_load(app->root, app->seq_id, app->rater, &t) == 0) {
        ef_tracerec_load(app->rec, t);
        app->journaled_version = ef_tracerec_version(app->rec);
        say(app, COL_WARN, "%s: restored %d unsaved frames of %s from the autosave (Ctrl+S saves them)", s->id, t->n, app->rater);
    } else {
        trace_path(app, app->seq_id, app->rater, path, sizeof path);
        if (path[0] && ef_is_file(path)) {
            if (ef_trace_read(path, &t) == 0) {
                ef_tracerec_load(app->rec, t);
                say(app, COL_TEXT_DIM, "%s: loaded %s's trace (%d frames)", s->id, app->rater, t->n);
            } else {
                say(app, COL_WARN, "%s", ef_error_message());
            }
        }
        app->saved_version = app->journaled_version = ef_tracerec_version(app->rec);
    }
    ef_trace_free(t);
    app->cur = 1;
    app->play_pos = 0;
    app->range_lo = 1;
    app->range_hi = app->n_frames;
    app->retrace = 0;
    app->zoom = 1;
    app->pan_x = app->pan_y = 0.5f;
    app->dropped = 0;
    ef_player_seek(app->player, 0, 1);
    write_session(app);
    return 0;
}

static void set_mode(App *app, int mode)
{
    if (mode == app->mode) return;
    autosave(app);
    if (mode != MODE_BROWSE && !app->rec) {
        if (app->sel >= 0 && app->corpus && app->sel < ef_corpus_count(app->corpus)) open_seq(app, app->sel);
        if (!app->rec) {
            say(app, COL_WARN, "choose a sequence first (click a row in the browser)");
            return;
        }
    }
    app->playing = 0;
    app->countdown = 0;
    app->in_take = 0;
    app->mode = mode;
    write_session(app);
}

static int open_corpus(App *app, const char *path_in)
{
    char path[1024]; /* path_in may be app->open_path, which is rewritten below */
    snprintf(path, sizeof path, "%s", path_in);
    EfCorpus *c = ef_corpus_open(path);
    if (!c) {
        say(app, COL_WARN, "cannot open corpus: %s", ef_error_message());
        return ef_error_code();
    }
    close_seq(app);
    ef_corpus_free(app->corpus);
    app->corpus = c;
    snprintf(app->root, sizeof app->root, "%s", path);
    snprintf(app->open_path, sizeof app->open_path, "%s", path);
    app->seq_idx = -1;
    app->seq_id[0] = '\0';
    app->sel = ef_corpus_count(c) > 0 ? 0 : -1;
    refresh_status(app);
    free(app->restore);
    app->restore = NULL;
    app->n_restore = 0;
    if (ef_journal_list(app->root, &app->restore, &app->n_restore) == 0 && app->n_restore > 0) app->restore_pending = 1;
    char title[4200];
    snprintf(title, sizeof title, "emofap annotator - %s", path);
    ef_gui_set_title(title);
    say(app, COL_TEXT_DIM, "opened %s: %d sequences", path, ef_corpus_count(c));
    return 0;
}

static void write_status(App *app)
{
    if (!app->status_path[0]) return;
    char text[1024], recv[64] = "rec=none\n";
    double re, ra;
    if (app->rec && ef_tracerec_get(app->rec, app->cur, &re, &ra)) snprintf(recv, sizeof recv, "rec=%.3f %.3f\n", re, ra);
    snprintf(text, sizeof text,
             "%smode=%s\nseq=%s\nrater=%s\nframe=%d\nn_frames=%d\nplaying=%d\ncountdown=%d\nrecorded=%d\nunsaved=%d\n"
             "journaled=%d\nmodal=%s\nhelp=%d\nshots=%d\ndisc_cx=%.1f\ndisc_cy=%.1f\ndisc_r=%.1f\nzoom=%.3f\nagree_n=%d\nspeed=%.1f\nrange=%d %d\n",
             recv, k_mode_names[app->mode], app->seq_id, app->rater, app->cur, app->n_frames, app->playing,
             app->countdown > 0, app->rec ? ef_tracerec_count(app->rec) : 0, unsaved(app),
             app->rec && ef_tracerec_version(app->rec) == app->journaled_version && unsaved(app),
             app->restore_pending ? "restore" : app->quit_pending ? "quit" : "none", app->show_help, app->shots,
             app->disc_cx, app->disc_cy, app->disc_r, app->zoom, app->agree_ok ? app->agree_n : 0, app->speed,
             app->range_lo, app->range_hi);
    if (!strcmp(text, app->last_status)) return;
    snprintf(app->last_status, sizeof app->last_status, "%s", text);
    char tmp[4200];
    snprintf(tmp, sizeof tmp, "%s.tmp", app->status_path);
    FILE *fp = fopen(tmp, "wb");
    if (!fp) return;
    fputs(text, fp);
    fclose(fp);
    rename(tmp, app->status_path);
}

/* ------------------------------------------------------------------ agreement */

static void agree_clear(App *app)
{
    for (int i = 0; i < app->agree_k; i++) ef_trace_free(app->agree_tr[i]);
    app->agree_k = 0;
    app->agree_ok = 0;
    app->agree_n = 0;
}

static void agree_compute(App *app)
{
    agree_clear(app);
    app->agree_msg[0] = '\0';
    if (!app->rec || app->seq_idx < 0) return;
    EfSeqStatus st;
    ef_browse_seq_status(app->corpus, app->seq_id, &st);
    int have_self = 0;
    for (int i = 0; i < st.n_raters && app->agree_k < MAX_AGREE; i++) {
        EfTrace *t = NULL;
        if (!strcmp(st.raters[i], app->rater)) {
            if (ef_tracerec_to_trace(app->rec, &t)) continue; /* current, possibly unsaved */
            have_self = 1;
        } else {
            char path[4096];
            trace_path(app, app->seq_id, st.raters[i], path, sizeof path);
            if (ef_trace_read(path, &t)) {
                snprintf(app->agree_msg, sizeof app->agree_msg, "%s", ef_error_message());
                continue;
            }
        }
        snprintf(app->agree_raters[app->agree_k], 80, "%s", st.raters[i]);
        app->agree_tr[app->agree_k++] = t;
    }
    if (!have_self && ef_tracerec_count(app->rec) > 0 && app->agree_k < MAX_AGREE) {
        EfTrace *t = NULL;
        if (ef_tracerec_to_trace(app->rec, &t) == 0) {
            snprintf(app->agree_raters[app->agree_k], 80, "%s (unsaved)", app->rater);
            app->agree_tr[app->agree_k++] = t;
        }
    }
    if (app->agree_k < 2) {
        snprintf(app->agree_msg, sizeof app->agree_msg,
                 "Agreement needs traces of this sequence by 2 or more raters (found %d). "
                 "Trace it under another rater name, or import CARMA files.", app->agree_k);
        return;
    }
    /* align on the frames every rater has */
    int n = app->n_frames, k = app->agree_k;
    double *buf = calloc((size_t)n * (size_t)(2 * k), sizeof(double));
    unsigned char *cnt = calloc((size_t)n, 1);
    if (!buf || !cnt) goto done;
    for (int j = 0; j < k; j++) {
        const EfTrace *t = app->agree_tr[j];
        for (int i = 0; i < t->n; i++) {
            int f = t->frame[i];
            if (f < 1 || f > n) continue;
            buf[(size_t)(f - 1) * 2 * k + j] = t->e[i];
            buf[(size_t)(f - 1) * 2 * k + k + j] = t->a[i];
            if (cnt[f - 1] == j) cnt[f - 1]++;
        }
    }
    int m = 0;
    for (int f = 0; f < n; f++)
        if (cnt[f] == k) {
            memmove(&buf[(size_t)m * 2 * k], &buf[(size_t)f * 2 * k], sizeof(double) * 2 * (size_t)k);
            m++;
        }
    if (m < 2) {
        snprintf(app->agree_msg, sizeof app->agree_msg, "the raters' traces share only %d frames", m);
        goto done;
    }
    for (int axis = 0; axis < 2; axis++) {
        double *series[MAX_AGREE];
        double *col = malloc(sizeof(double) * (size_t)m * k);
        if (!col) goto done;
        for (int j = 0; j < k; j++) {
            series[j] = col + (size_t)j * m;
            for (int i = 0; i < m; i++) series[j][i] = buf[(size_t)i * 2 * k + axis * k + j];
        }
        ef_agree_stats((const double *const *)series, m, k, NULL, &app->agree_stats[axis]);
        free(col);
    }
    app->agree_n = m;
    app->agree_ok = 1;
done:
    free(buf);
    free(cnt);
}

/* ------------------------------------------------------------------ playback */

static void start_take(App *app)
{
    ef_tracerec_checkpoint(app->rec);
    app->in_take = 1;
    app->last_rec_frame = 0;
    app->playing = 1;
    app->play_pos = app->cur - 1;
}

static void toggle_play(App *app)
{
    if (!app->rec) return;
    if (app->playing || app->countdown > 0) {
        app->playing = 0;
        app->countdown = 0;
        app->in_take = 0;
        autosave(app);
        return;
    }
    int hi = app->retrace ? app->range_hi : app->n_frames;
    if (app->cur >= hi) app->cur = app->retrace ? app->range_lo : 1; /* at the end: from the start */
    app->countdown = COUNTDOWN_S;
}

static void go_to(App *app, int f)
{
    if (!app->rec) return;
    if (f < 1) f = 1;
    if (f > app->n_frames) f = app->n_frames;
    app->cur = f;
    app->play_pos = f - 1;
}

static void restart(App *app)
{
    app->playing = 0;
    app->countdown = 0;
    app->in_take = 0;
    app->retrace = 0;
    go_to(app, 1);
}

static void retrace_range(App *app)
{
    if (!app->rec) return;
    if (app->range_lo < 1) app->range_lo = 1;
    if (app->range_hi > app->n_frames) app->range_hi = app->n_frames;
    if (app->range_hi < app->range_lo) {
        int t = app->range_lo;
        app->range_lo = app->range_hi;
        app->range_hi = t;
    }
    app->playing = 0;
    app->retrace = 1;
    go_to(app, app->range_lo);
    app->countdown = COUNTDOWN_S;
    say(app, COL_TEXT_DIM, "re-tracing frames %d-%d: follow the video from the start of the range", app->range_lo, app->range_hi);
}

static void advance(App *app, double dt)
{
    if (!app->rec) return;
    if (app->countdown > 0) {
        app->countdown -= dt;
        if (app->countdown <= 0) {
            app->countdown = 0;
            start_take(app);
            ef_tracerec_set(app->rec, app->cur, app->cur_e, app->cur_a);
            app->last_rec_frame = app->cur;
            app->last_e = app->cur_e;
            app->last_a = app->cur_a;
        }
        return;
    }
    if (!app->playing) return;
    int hi = app->retrace ? app->range_hi : app->n_frames;
    if (app->fixed_dt) app->play_pos += app->speed;
    else app->play_pos += dt * app->fps * app->speed;
    int f = (int)floor(app->play_pos) + 1;
    int done = 0;
    if (f >= hi) {
        f = hi;
        done = 1;
    }
    if (f > app->last_rec_frame) {
        ef_tracerec_set_span(app->rec, app->last_rec_frame, app->last_e, app->last_a, f, app->cur_e, app->cur_a);
        app->last_rec_frame = f;
        app->last_e = app->cur_e;
        app->last_a = app->cur_a;
    }
    app->cur = f;
    if (done) {
        app->playing = 0;
        app->in_take = 0;
        if (app->retrace) say(app, COL_OK, "re-traced frames %d-%d (Ctrl+Z undoes it)", app->range_lo, app->range_hi);
        else say(app, COL_OK, "end of the sequence: %d of %d frames traced. Ctrl+S saves.", ef_tracerec_count(app->rec), app->n_frames);
        app->retrace = 0;
        autosave(app);
    }
}

static void update_texture(App *app)
{
    if (!app->player) return;
    int want = app->cur - 1;
    ef_player_seek(app->player, want, 1);
    if (app->tex_frame == want) return;
    const EfImage *img = app->fixed_dt || app->tex_frame < 0 ? ef_player_acquire_wait(app->player, want, 2000)
                                                             : ef_player_acquire(app->player, want);
    if (!img) {
        app->dropped++;
        return;
    }
    if (ef_gui_texture_upload(&app->tex, img->width, img->height, img->channels, ef_image_u8(img)) == 0) {
        app->tex_frame = want;
        app->tex_w = img->width;
        app->tex_h = img->height;
    }
    ef_player_release(app->player, img);
}

/* ------------------------------------------------------------------ drawing */

static void draw_series(App *app, const char *label, int axis, float x, float y, float w, float h)
{
    ef_gui_draw_rect_filled(x, y, x + w, y + h, EF_GUI_RGBA(30, 30, 36, 255));
    ef_gui_draw_line(x, y + h / 2, x + w, y + h / 2, EF_GUI_RGBA(80, 80, 90, 255), 1);
    int n = app->n_frames;
    float fx = n > 1 ? w / (float)(n - 1) : w;
    if (app->retrace || app->range_lo > 1 || app->range_hi < n)
        ef_gui_draw_rect_filled(x + (app->range_lo - 1) * fx, y, x + (app->range_hi - 1) * fx, y + h, EF_GUI_RGBA(80, 80, 40, 120));
    float *pts = malloc(sizeof(float) * 2 * (size_t)(n + 1));
    if (pts) {
        int k = 0;
        for (int f = 1; f <= n + 1; f++) {
            double e, a;
            int has = f <= n && ef_tracerec_get(app->rec, f, &e, &a);
            if (has) {
                double v = axis == 0 ? e : a;
                pts[2 * k] = x + (f - 1) * fx;
                pts[2 * k + 1] = y + h / 2 - (float)v * (h / 2 - 2);
                k++;
            }
            if (!has || f == n + 1) {
                if (k == 1) ef_gui_draw_circle_filled(pts[0], pts[1], 1.5f, axis ? COL_A : COL_E);
                ef_gui_draw_polyline(pts, k, axis ? COL_A : COL_E, 2);
                k = 0;
            }
        }
        free(pts);
    }
    float cx = x + (app->cur - 1) * fx;
    ef_gui_draw_line(cx, y, cx, y + h, EF_GUI_RGBA(255, 255, 255, 200), 1);
    ef_gui_draw_text(x + 4, y + 2, axis ? COL_A : COL_E, label);
    ef_gui_draw_text(x + w - 18, y + 1, COL_TEXT_DIM, "+1");
    ef_gui_draw_text(x + w - 18, y + h - 15, COL_TEXT_DIM, "-1");
}

static void draw_frame_view(App *app, float x, float y, float w, float h)
{
    ef_gui_set_cursor_screen_pos(x, y);
    ef_gui_invisible_button("##frameview", w, h);
    int hovered = ef_gui_item_hovered(), active = ef_gui_item_active();
    if (app->tex && app->tex_w > 0) {
        float iw = (float)app->tex_w, ih = (float)app->tex_h;
        float s = fminf(w / iw, h / ih);
        float dw = iw * s, dh = ih * s, dx = x + (w - dw) / 2, dy = y + (h - dh) / 2;
        float mx, my;
        ef_gui_mouse_pos(&mx, &my);
        if (hovered) {
            float wheel = ef_gui_mouse_wheel();
            if (wheel != 0) {
                float z0 = app->zoom, z1 = z0 * powf(1.2f, wheel);
                if (z1 < 1) z1 = 1;
                if (z1 > 16) z1 = 16;
                float fu = (mx - dx) / dw, fv = (my - dy) / dh;
                float u = app->pan_x - 0.5f / z0 + fu / z0, v = app->pan_y - 0.5f / z0 + fv / z0;
                app->pan_x = u - fu / z1 + 0.5f / z1;
                app->pan_y = v - fv / z1 + 0.5f / z1;
                app->zoom = z1;
            }
        }
        if (active) {
            float ddx, ddy;
            ef_gui_mouse_delta(&ddx, &ddy);
            app->pan_x -= ddx / dw / app->zoom;
            app->pan_y -= ddy / dh / app->zoom;
        }
        float half = 0.5f / app->zoom;
        if (app->pan_x < half) app->pan_x = half;
        if (app->pan_x > 1 - half) app->pan_x = 1 - half;
        if (app->pan_y < half) app->pan_y = half;
        if (app->pan_y > 1 - half) app->pan_y = 1 - half;
        ef_gui_draw_image(app->tex, dx, dy, dx + dw, dy + dh, app->pan_x - half, app->pan_y - half, app->pan_x + half, app->pan_y + half);
    } else {
        ef_gui_draw_text(x + 10, y + 10, COL_TEXT_DIM, "decoding...");
    }
    char info[256];
    snprintf(info, sizeof info, " %s  frame %d / %d  t = %.2f s  %.1f fps x %.1f%s%s ", app->seq_id, app->cur, app->n_frames,
             (app->cur - 1) / app->fps, app->fps, app->speed, app->zoom > 1.001f ? "  zoom" : "",
             app->playing ? "  PLAYING" : app->countdown > 0 ? "  get ready" : "  paused");
    float tw, th;
    ef_gui_calc_text_size(info, &tw, &th);
    ef_gui_draw_rect_filled(x, y, x + tw, y + th + 4, EF_GUI_RGBA(0, 0, 0, 170));
    ef_gui_draw_text(x, y + 2, app->playing ? COL_OK : EF_GUI_RGBA(255, 255, 255, 255), info);
    if (app->playing) ef_gui_draw_circle_filled(x + w - 14, y + 14, 7, EF_GUI_RGBA(230, 40, 40, 255));
}

static void draw_disc(App *app, float x, float y, float w, float h)
{
    float r = fminf(w - 160, h - 120) / 2;
    if (r < 40) r = 40;
    float cx = x + w / 2, cy = y + h / 2;
    app->disc_cx = cx;
    app->disc_cy = cy;
    app->disc_r = r;
    ef_gui_set_cursor_screen_pos(x, y);
    ef_gui_invisible_button("##disc", w, h);
    /* quadrant tints */
    for (int q = 0; q < 4; q++) {
        double e = (q == 0 || q == 3) ? 0.5 : -0.5, a = q < 2 ? 0.5 : -0.5;
        uint8_t cr, cg, cb;
        ef_disc_colour(e, a, &cr, &cg, &cb);
        float px, py;
        ef_disc_to_screen(cx, cy, r, e * 0.85, a * 0.85, &px, &py);
        ef_gui_draw_circle_filled(px, py, r * 0.36f, EF_GUI_RGBA(cr, cg, cb, 28));
    }
    ef_gui_draw_circle(cx, cy, r, EF_GUI_RGBA(200, 200, 210, 255), 2);
    ef_gui_draw_circle(cx, cy, r * 0.5f, EF_GUI_RGBA(90, 90, 100, 255), 1);
    ef_gui_draw_line(cx - r, cy, cx + r, cy, EF_GUI_RGBA(120, 120, 130, 255), 1);
    ef_gui_draw_line(cx, cy - r, cx, cy + r, EF_GUI_RGBA(120, 120, 130, 255), 1);
    float tw, th;
    const char *lab[4] = {"very active", "very passive", "very\nnegative", "very\npositive"};
    ef_gui_calc_text_size(lab[0], &tw, &th);
    ef_gui_draw_text(cx - tw / 2, cy - r - th - 6, EF_GUI_RGBA(255, 255, 255, 255), lab[0]);
    ef_gui_calc_text_size(lab[1], &tw, &th);
    ef_gui_draw_text(cx - tw / 2, cy + r + 6, EF_GUI_RGBA(255, 255, 255, 255), lab[1]);
    ef_gui_calc_text_size(lab[2], &tw, &th);
    ef_gui_draw_text(cx - r - tw - 8 < x ? x + 2 : cx - r - tw - 8, cy - th / 2, EF_GUI_RGBA(255, 255, 255, 255), lab[2]);
    ef_gui_draw_text(cx + r + 8, cy - th / 2, EF_GUI_RGBA(255, 255, 255, 255), lab[3]);
    int nw;
    const EfDiscWord *words = ef_disc_words(&nw);
    for (int i = 0; i < nw; i++) {
        float px, py;
        ef_disc_to_screen(cx, cy, r, words[i].e, words[i].a, &px, &py);
        ef_gui_calc_text_size(words[i].word, &tw, &th);
        ef_gui_draw_circle_filled(px, py, 2, EF_GUI_RGBA(170, 170, 180, 255));
        ef_gui_draw_text(px - tw / 2, py + 2, EF_GUI_RGBA(190, 190, 200, 230), words[i].word);
    }
    ef_gui_draw_text(x + 6, y + 4, COL_TEXT_DIM, "Evaluation: left = negative, right = positive");
    ef_gui_draw_text(x + 6, y + 4 + th, COL_TEXT_DIM, "Activation: up = active, down = passive");
    /* recorded curve */
    if (app->rec) {
        int n = app->n_frames;
        float prev_x = 0, prev_y = 0;
        int have_prev = 0;
        for (int f = 1; f <= n; f++) {
            double e, a;
            if (!ef_tracerec_get(app->rec, f, &e, &a)) {
                have_prev = 0;
                continue;
            }
            float px, py;
            uint8_t cr, cg, cb;
            ef_disc_to_screen(cx, cy, r, e, a, &px, &py);
            ef_disc_colour(e, a, &cr, &cg, &cb);
            if (have_prev) ef_gui_draw_line(prev_x, prev_y, px, py, EF_GUI_RGBA(cr, cg, cb, 160), 2);
            prev_x = px;
            prev_y = py;
            have_prev = 1;
        }
        double e, a;
        if (ef_tracerec_get(app->rec, app->cur, &e, &a)) {
            float px, py;
            ef_disc_to_screen(cx, cy, r, e, a, &px, &py);
            ef_gui_draw_circle(px, py, 6, EF_GUI_RGBA(255, 255, 255, 200), 1.5f);
        }
    }
    /* live cursor */
    float mx, my;
    ef_gui_mouse_pos(&mx, &my);
    if (mx > -1e6f && !app->playing) ef_disc_from_screen(cx, cy, r, mx, my, &app->cur_e, &app->cur_a);
    float px, py;
    uint8_t cr, cg, cb;
    ef_disc_to_screen(cx, cy, r, app->cur_e, app->cur_a, &px, &py);
    ef_disc_colour(app->cur_e, app->cur_a, &cr, &cg, &cb);
    ef_gui_draw_circle_filled(px, py, 11, EF_GUI_RGBA(cr, cg, cb, 255));
    ef_gui_draw_circle(px, py, 11, EF_GUI_RGBA(0, 0, 0, 255), 2);
    char v[128];
    snprintf(v, sizeof v, "E %+.2f  A %+.2f  (%s)", app->cur_e, app->cur_a, ef_disc_quadrant(app->cur_e, app->cur_a));
    ef_gui_calc_text_size(v, &tw, &th);
    ef_gui_draw_text(cx - tw / 2, cy + r + 8 + th, EF_GUI_RGBA(cr, cg, cb, 255), v);
    int all_done = app->rec && ef_tracerec_count(app->rec) >= app->n_frames;
    const char *hint = app->countdown > 0 ? ""
                       : app->playing ? "Recording: follow the emotion you see with the mouse. Space pauses."
                       : all_done     ? (unsaved(app) ? "Every frame is traced: Ctrl+S saves. Space traces over it again."
                                                      : "Every frame is traced and saved. Space traces again; [ ] and R re-trace a range.")
                                      : "Put the mouse on the disc, then press Space to start tracing.";
    ef_gui_calc_text_size(hint, &tw, &th);
    ef_gui_draw_text(cx - tw / 2, y + h - th - 4, app->playing ? COL_OK : COL_WARN, hint);
    if (app->countdown > 0) {
        char c[16];
        snprintf(c, sizeof c, "%d", (int)ceil(app->countdown / (COUNTDOWN_S / 3)));
        ef_gui_draw_circle_filled(cx, cy, 50, EF_GUI_RGBA(0, 0, 0, 180));
        ef_gui_draw_text_sized(cx - 16, cy - 32, 64, EF_GUI_RGBA(255, 255, 255, 255), c);
        ef_gui_draw_text(cx - 40, cy + 54, EF_GUI_RGBA(255, 255, 255, 255), "get ready...");
    }
}

static void draw_trace_mode(App *app, float x0, float y0, float W, float H)
{
    float lw = floorf(W * 0.54f);
    if (ef_gui_begin_window("Video##trace", x0, y0, lw, H, EF_GUI_WIN_PANEL | EF_GUI_WIN_NO_SCROLLBAR)) {
        float cx, cy, aw, ah;
        ef_gui_cursor_screen_pos(&cx, &cy);
        ef_gui_content_avail(&aw, &ah);
        float vh = ah - 250;
        if (app->tex_w > 0) {
            float ideal = aw * app->tex_h / app->tex_w;
            if (ideal < vh) vh = ideal;
        }
        if (vh < 120) vh = 120;
        draw_frame_view(app, cx, cy, aw, vh);
        draw_series(app, "Evaluation (E)", 0, cx, cy + vh + 6, aw, 56);
        draw_series(app, "Activation (A)", 1, cx, cy + vh + 66, aw, 56);
        ef_gui_set_cursor_screen_pos(cx, cy + vh + 128);
        if (ef_gui_button("|< Restart", 0, 0)) restart(app);
        ef_gui_tooltip("Home: back to frame 1 (the trace is kept)");
        ef_gui_same_line(-1);
        if (ef_gui_button("< Step", 0, 0)) go_to(app, app->cur - 1);
        ef_gui_tooltip("Left arrow");
        ef_gui_same_line(-1);
        if (ef_gui_button_colored(app->playing || app->countdown > 0 ? "Pause (Space)" : "Trace (Space)",
                                  app->playing ? EF_GUI_RGBA(150, 40, 40, 255) : EF_GUI_RGBA(40, 120, 60, 255), 130, 0))
            toggle_play(app);
        ef_gui_same_line(-1);
        if (ef_gui_button("Step >", 0, 0)) go_to(app, app->cur + 1);
        ef_gui_tooltip("Right arrow");
        ef_gui_same_line(-1);
        ef_gui_push_item_width(150);
        ef_gui_slider_float("speed", &app->speed, 0.1f, 2.0f, "%.1fx");
        ef_gui_pop_item_width();
        ef_gui_tooltip("- and + keys; Cohn-Kanade clips are short: try 0.3x");
        int f = app->cur;
        ef_gui_push_item_width(aw - 90);
        if (ef_gui_slider_int("frame", &f, 1, app->n_frames, "frame %d")) go_to(app, f);
        ef_gui_pop_item_width();
        ef_gui_text("Range: frames");
        ef_gui_same_line(-1);
        ef_gui_push_item_width(90);
        ef_gui_input_int("##lo", &app->range_lo);
        ef_gui_same_line(-1);
        ef_gui_text("to");
        ef_gui_same_line(-1);
        ef_gui_input_int("##hi", &app->range_hi);
        ef_gui_pop_item_width();
        if (app->range_lo < 1) app->range_lo = 1;
        if (app->range_hi > app->n_frames) app->range_hi = app->n_frames;
        ef_gui_same_line(-1);
        if (ef_gui_button("Re-trace range (R)", 0, 0)) retrace_range(app);
        ef_gui_tooltip("[ and ] set the range start/end to the current frame");
        ef_gui_same_line(-1);
        if (ef_gui_button("Undo", 0, 0) && ef_tracerec_can_undo(app->rec)) ef_tracerec_undo(app->rec);
        ef_gui_tooltip("Ctrl+Z");
        ef_gui_same_line(-1);
        if (ef_gui_button("Redo", 0, 0) && ef_tracerec_can_redo(app->rec)) ef_tracerec_redo(app->rec);
        ef_gui_tooltip("Ctrl+Y");
        ef_gui_text("Traced %d of %d frames%s", ef_tracerec_count(app->rec), app->n_frames,
                    unsaved(app) ? "  -  unsaved (Ctrl+S saves)" : "  -  saved");
        ef_gui_push_item_width(aw * 0.32f);
        ef_gui_input_text_hint("##carma_e", "CARMA file: evaluation", app->carma_e, sizeof app->carma_e);
        ef_gui_tooltip("CARMA CSV for evaluation (import) - empty: 0");
        ef_gui_same_line(-1);
        ef_gui_input_text_hint("##carma_a", "CARMA file: activation", app->carma_a, sizeof app->carma_a);
        ef_gui_tooltip("CARMA CSV for activation (import) - empty: 0");
        ef_gui_pop_item_width();
        ef_gui_same_line(-1);
        if (ef_gui_button("Import CARMA", 0, 0)) {
            EfTrace *t = NULL;
            if (!app->carma_e[0] && !app->carma_a[0]) say(app, COL_WARN, "type the CARMA file paths (evaluation, activation) first");
            else if (ef_carma_import(app->carma_e[0] ? app->carma_e : NULL, app->carma_a[0] ? app->carma_a : NULL, app->fps, &t) == 0) {
                ef_tracerec_checkpoint(app->rec);
                ef_tracerec_load(app->rec, t);
                say(app, COL_OK, "imported %d CARMA samples (Ctrl+Z undoes it)", t->n);
            } else {
                say(app, COL_WARN, "CARMA import: %s", ef_error_message());
            }
            ef_trace_free(t);
        }
        ef_gui_same_line(-1);
        if (ef_gui_button("Export CARMA", 0, 0)) {
            EfTrace *t = NULL;
            char pe[4096], pa[4096], ne[128], na[128];
            snprintf(ne, sizeof ne, "carma.%s.evaluation.csv", app->rater);
            snprintf(na, sizeof na, "carma.%s.activation.csv", app->rater);
            int rc = ef_corpus_seq_path(app->corpus, app->seq_id, ne, pe, sizeof pe);
            if (!rc) rc = ef_corpus_seq_path(app->corpus, app->seq_id, na, pa, sizeof pa);
            if (!rc) rc = ef_tracerec_to_trace(app->rec, &t);
            if (!rc) rc = ef_carma_export(pe, t, 0, app->seq_id);
            if (!rc) rc = ef_carma_export(pa, t, 1, app->seq_id);
            if (rc) say(app, COL_WARN, "CARMA export: %s", ef_error_message());
            else say(app, COL_OK, "exported %s and %s", pe, pa);
            ef_trace_free(t);
        }
    }
    ef_gui_end_window();
    if (ef_gui_begin_window("Emotion disc (Feeltrace)##disc", x0 + lw, y0, W - lw, H, EF_GUI_WIN_PANEL | EF_GUI_WIN_NO_SCROLLBAR)) {
        float cx, cy, aw, ah;
        ef_gui_cursor_screen_pos(&cx, &cy);
        ef_gui_content_avail(&aw, &ah);
        draw_disc(app, cx, cy, aw, ah);
    }
    ef_gui_end_window();
}

static void draw_browse_mode(App *app, float x0, float y0, float W, float H)
{
    float lw = floorf(W * 0.62f);
    if (ef_gui_begin_window("Sequences##browse", x0, y0, lw, H, EF_GUI_WIN_PANEL)) {
        ef_gui_push_item_width(lw * 0.55f);
        ef_gui_text("Corpus folder");
        ef_gui_same_line(-1);
        if (ef_gui_input_text_enter("##corpus", app->open_path, sizeof app->open_path) && app->open_path[0]) open_corpus(app, app->open_path);
        ef_gui_pop_item_width();
        ef_gui_same_line(-1);
        if (ef_gui_button("Open corpus", 0, 0)) open_corpus(app, app->open_path);
        ef_gui_tooltip("Type a corpus folder (with corpus.tsv), then Enter or this button");
        if (!app->corpus) {
            ef_gui_text_colored(COL_WARN, "No corpus open. Type the path of a corpus folder above (made by 'emofap import').");
        } else {
            ef_gui_push_item_width(lw * 0.55f);
            ef_gui_input_text_hint("##filter", "filter: words of id, emotion, split, rater; traced / untraced", app->filter, sizeof app->filter);
            ef_gui_pop_item_width();
            ef_gui_tooltip("words matched against id, emotion, split, rater; 'traced' / 'untraced'");
            float aw, ah;
            ef_gui_content_avail(&aw, &ah);
            if (ef_gui_begin_table("seqs", 8, aw, ah - 4)) {
                ef_gui_table_setup_column("sequence", 0);
                ef_gui_table_setup_column("emotion", 80);
                ef_gui_table_setup_column("split", 50);
                ef_gui_table_setup_column("frames", 55);
                ef_gui_table_setup_column("fps", 40);
                ef_gui_table_setup_column("traced by", 0);
                ef_gui_table_setup_column("landmarks", 75);
                ef_gui_table_setup_column("FAPs", 40);
                ef_gui_table_headers_row();
                int n = ef_corpus_count(app->corpus);
                for (int i = 0; i < n && i < app->n_status; i++) {
                    const EfCorpusSeq *s = ef_corpus_seq(app->corpus, i);
                    const EfSeqStatus *st = &app->status[i];
                    if (!ef_browse_matches(s, st, app->filter)) continue;
                    ef_gui_push_id(i);
                    ef_gui_table_next_row();
                    ef_gui_table_next_column();
                    if (ef_gui_selectable(s->id, i == app->sel, 1)) {
                        if (i == app->sel) { /* second click: open */
                            open_seq(app, i);
                            set_mode(app, MODE_TRACE);
                        }
                        app->sel = i;
                    }
                    ef_gui_table_next_column();
                    ef_gui_text("%s", s->emotion);
                    ef_gui_table_next_column();
                    ef_gui_text("%s", s->split);
                    ef_gui_table_next_column();
                    ef_gui_text("%d", st->n_frames_on_disk);
                    ef_gui_table_next_column();
                    ef_gui_text("%.0f", st->fps);
                    ef_gui_table_next_column();
                    if (st->n_raters == 0) ef_gui_text_colored(COL_TEXT_DIM, "-");
                    else {
                        char list[512] = "";
                        for (int r = 0; r < st->n_raters; r++) {
                            size_t L = strlen(list);
                            snprintf(list + L, sizeof list - L, "%s%s", r ? ", " : "", st->raters[r]);
                        }
                        ef_gui_text("%s", list);
                    }
                    ef_gui_table_next_column();
                    if (st->n_landmarks) ef_gui_text("%d/%d", st->n_landmarks, st->n_frames_on_disk);
                    else ef_gui_text_colored(COL_TEXT_DIM, "-");
                    ef_gui_table_next_column();
                    ef_gui_text("%s", st->has_faps ? "yes" : "-");
                    ef_gui_pop_id();
                }
                ef_gui_end_table();
            }
        }
    }
    ef_gui_end_window();
    if (ef_gui_begin_window("Selected##sel", x0 + lw, y0, W - lw, H, EF_GUI_WIN_PANEL)) {
        if (app->corpus && app->sel >= 0 && app->sel < ef_corpus_count(app->corpus)) {
            const EfCorpusSeq *s = ef_corpus_seq(app->corpus, app->sel);
            ef_gui_text("%s", s->id);
            ef_gui_text_colored(COL_TEXT_DIM, "%s, %s split, %d frames", s->emotion, s->split, s->n_frames);
            if (ef_gui_button_colored("Trace this sequence (Enter)", EF_GUI_RGBA(40, 120, 60, 255), 0, 0)) {
                if (app->seq_idx != app->sel) open_seq(app, app->sel);
                set_mode(app, MODE_TRACE);
            }
            if (ef_gui_button("Agreement of its raters (F4)", 0, 0)) {
                if (app->seq_idx != app->sel) open_seq(app, app->sel);
                set_mode(app, MODE_AGREE);
                agree_compute(app);
            }
            ef_gui_spacing();
            ef_gui_text_wrapped("Up/Down choose a sequence, Enter opens it for tracing. Click a row twice to open it.");
            if (app->seq_idx == app->sel && app->tex) {
                float aw, ah;
                ef_gui_content_avail(&aw, &ah);
                float ih = aw * app->tex_h / (float)(app->tex_w > 0 ? app->tex_w : 1);
                ef_gui_image(app->tex, aw, ih, 0, 0, 1, 1);
            } else if (app->seq_idx != app->sel) {
                ef_gui_text_colored(COL_TEXT_DIM, "(press Enter to open it)");
            }
        }
    }
    ef_gui_end_window();
}

static void draw_curves(App *app, int axis, float x, float y, float w, float h)
{
    ef_gui_draw_rect_filled(x, y, x + w, y + h, EF_GUI_RGBA(30, 30, 36, 255));
    ef_gui_draw_line(x, y + h / 2, x + w, y + h / 2, EF_GUI_RGBA(80, 80, 90, 255), 1);
    int n = app->n_frames;
    float fx = n > 1 ? w / (float)(n - 1) : w;
    for (int j = 0; j < app->agree_k; j++) {
        const EfTrace *t = app->agree_tr[j];
        float *p = malloc(sizeof(float) * 2 * (size_t)(t->n + 1));
        if (!p) continue;
        for (int i = 0; i < t->n; i++) {
            double v = axis ? t->a[i] : t->e[i];
            p[2 * i] = x + (t->frame[i] - 1) * fx;
            p[2 * i + 1] = y + h / 2 - (float)v * (h / 2 - 2);
        }
        ef_gui_draw_polyline(p, t->n, k_rater_cols[j], 2);
        free(p);
    }
    ef_gui_draw_text(x + 4, y + 2, EF_GUI_RGBA(255, 255, 255, 255), axis ? "Activation" : "Evaluation");
}

static void draw_agree_mode(App *app, float x0, float y0, float W, float H)
{
    if (ef_gui_begin_window("Agreement between raters##agree", x0, y0, W, H, EF_GUI_WIN_PANEL)) {
        ef_gui_text("Sequence %s (%d frames). Raters:", app->seq_id, app->n_frames);
        for (int j = 0; j < app->agree_k; j++) {
            ef_gui_same_line(-1);
            ef_gui_text_colored(k_rater_cols[j], "%s", app->agree_raters[j]);
        }
        ef_gui_same_line(-1);
        if (ef_gui_button("Refresh", 0, 0)) agree_compute(app);
        if (app->agree_msg[0]) ef_gui_text_colored(COL_WARN, "%s", app->agree_msg);
        if (app->agree_ok) {
            ef_gui_text("%d frames traced by all %d raters. Pearson and CCC: mean over rater pairs.", app->agree_n, app->agree_k);
            if (ef_gui_begin_table("stats", 4, 520, 0)) {
                ef_gui_table_setup_column("axis", 0);
                ef_gui_table_setup_column("Pearson r", 110);
                ef_gui_table_setup_column("CCC", 110);
                ef_gui_table_setup_column("ICC(A,1)", 110);
                ef_gui_table_headers_row();
                for (int ax = 0; ax < 2; ax++) {
                    ef_gui_table_next_row();
                    ef_gui_table_next_column();
                    ef_gui_text("%s", ax ? "activation" : "evaluation");
                    ef_gui_table_next_column();
                    ef_gui_text("%.3f", app->agree_stats[ax].pearson);
                    ef_gui_table_next_column();
                    ef_gui_text("%.3f", app->agree_stats[ax].ccc);
                    ef_gui_table_next_column();
                    ef_gui_text("%.3f", app->agree_stats[ax].icc);
                }
                ef_gui_end_table();
            }
        }
        float cx, cy, aw, ah;
        ef_gui_cursor_screen_pos(&cx, &cy);
        ef_gui_content_avail(&aw, &ah);
        float ph = (ah - 20) / 2;
        if (ph > 40 && app->agree_k > 0) {
            draw_curves(app, 0, cx, cy + 4, aw, ph);
            draw_curves(app, 1, cx, cy + 12 + ph, aw, ph);
        }
    }
    ef_gui_end_window();
}

static void draw_top_bar(App *app, float W)
{
    if (ef_gui_begin_window("##top", 0, 0, W, 40, EF_GUI_WIN_PANEL | EF_GUI_WIN_NO_SCROLLBAR)) {
        const char *labels[3] = {"Browse (F2)", "Trace (F3)", "Agreement (F4)"};
        for (int m = 0; m < 3; m++) {
            if (m) ef_gui_same_line(-1);
            if (ef_gui_button_colored(labels[m], app->mode == m ? EF_GUI_RGBA(60, 100, 170, 255) : 0, 0, 0)) {
                set_mode(app, m);
                if (m == MODE_AGREE && app->mode == MODE_AGREE) agree_compute(app);
            }
        }
        ef_gui_same_line(24);
        ef_gui_text("rater");
        ef_gui_same_line(-1);
        ef_gui_push_item_width(110);
        int enter = ef_gui_input_text_enter("##rater", app->rater_edit, sizeof app->rater_edit);
        int left = ef_gui_item_deactivated_after_edit();
        ef_gui_pop_item_width();
        ef_gui_tooltip("Your name: traces are saved as seq/<id>/trace.<rater>.csv. Type it and press Enter.");
        if ((enter || left) && strcmp(app->rater_edit, app->rater) != 0) {
            if (!ef_journal_valid_rater(app->rater_edit)) {
                say(app, COL_WARN, "rater names use letters, digits, '_' and '-' only");
                snprintf(app->rater_edit, sizeof app->rater_edit, "%s", app->rater);
            } else {
                int idx = app->seq_idx;
                close_seq(app); /* autosaves the old rater's work */
                snprintf(app->rater, sizeof app->rater, "%s", app->rater_edit);
                if (idx >= 0) open_seq(app, idx);
                say(app, COL_TEXT_DIM, "now tracing as %s", app->rater);
            }
        }
        ef_gui_same_line(-1);
        if (ef_gui_button("Save (Ctrl+S)", 0, 0)) save_current(app);
        ef_gui_same_line(-1);
        if (ef_gui_button("Help (F1)", 0, 0)) app->show_help = !app->show_help;
        ef_gui_same_line(-1);
        if (app->rec && unsaved(app)) {
            double ago = app->clock - app->last_autosave;
            if (app->autosave_err[0])
                ef_gui_text_colored(COL_WARN, "unsaved - autosave FAILED (see the bottom line)");
            else if (ef_tracerec_version(app->rec) == app->journaled_version)
                ef_gui_text_colored(COL_WARN, "unsaved (autosaved %.0f s ago)", ago);
            else
                ef_gui_text_colored(COL_WARN, "unsaved changes");
        } else if (app->rec) {
            ef_gui_text_colored(COL_OK, "all saved");
        }
        if (app->seq_id[0]) {
            ef_gui_same_line(-1);
            ef_gui_text_colored(COL_TEXT_DIM, "| %s", app->seq_id);
        }
    }
    ef_gui_end_window();
}

static void draw_status_bar(App *app, float W, float H)
{
    if (ef_gui_begin_window("##statusbar", 0, H - 28, W, 28, EF_GUI_WIN_PANEL | EF_GUI_WIN_NO_SCROLLBAR)) {
        if (app->message[0] && app->clock - app->message_time < 12) ef_gui_text_colored(app->message_col, "%s", app->message);
        else if (app->mode == MODE_TRACE)
            ef_gui_text_colored(COL_TEXT_DIM, "Space trace/pause   Left/Right step   Home restart   -/+ speed   R re-trace range   Ctrl+Z undo   Ctrl+S save   F1 all shortcuts");
        else
            ef_gui_text_colored(COL_TEXT_DIM, "Up/Down choose   Enter trace   F3 trace   F4 agreement   Ctrl+S save   Ctrl+Q quit   F1 all shortcuts");
    }
    ef_gui_end_window();
}

static void draw_help(App *app, float W, float H)
{
    static const char *rows[][2] = {
        {"F1 or ?", "show / hide this help"},
        {"F2 / F3 / F4", "browse sequences / trace / agreement of raters"},
        {"Up / Down, Enter", "browser: choose a sequence, open it for tracing"},
        {"Space", "trace: start (after a short countdown) / pause"},
        {"Left / Right", "step one frame back / forward (paused)"},
        {"Page Up / Down", "step 10 frames"},
        {"Home", "restart from frame 1 (keeps the trace)"},
        {"- / +", "playback speed 0.1x .. 2x"},
        {"[ / ]", "set the re-trace range start / end to this frame"},
        {"R", "re-trace the range (overwrites only those frames)"},
        {"Ctrl+Z / Ctrl+Y", "undo / redo a take, re-trace or import"},
        {"Mouse wheel, drag", "zoom / pan the video; 0 resets the zoom"},
        {"Ctrl+S", "save trace.<rater>.csv into the corpus"},
        {"Ctrl+Q", "quit (asks when something is unsaved)"},
        {"F12", "screenshot (when EMOFAP_GUI_SCREENSHOT_DIR is set)"},
    };
    float w = 640, h = 372;
    (void)app;
    if (ef_gui_begin_window("Keyboard shortcuts##help", (W - w) / 2, (H - h) / 2, w, h, EF_GUI_WIN_FIXED)) {
        ef_gui_text_colored(COL_WARN, "Keyboard shortcuts - F1, ? or Esc closes this help");
        ef_gui_separator();
        ef_gui_text_wrapped("Tracing: the video plays on the left; move the mouse on the disc on the right so that the "
                            "coloured cursor shows the emotion you perceive - right is positive, up is active. One "
                            "(E, A) sample is recorded for every frame. Work is autosaved every few seconds.");
        ef_gui_spacing();
        if (ef_gui_begin_table("keys", 2, w - 20, 0)) {
            ef_gui_table_setup_column("key", 150);
            ef_gui_table_setup_column("action", 0);
            for (size_t i = 0; i < sizeof rows / sizeof rows[0]; i++) {
                ef_gui_table_next_row();
                ef_gui_table_next_column();
                ef_gui_text_colored(COL_WARN, "%s", rows[i][0]);
                ef_gui_table_next_column();
                ef_gui_text("%s", rows[i][1]);
            }
            ef_gui_end_table();
        }
    }
    ef_gui_end_window();
}

static void draw_modals(App *app)
{
    if (app->restore_pending && !ef_gui_popup_open("Restore unsaved work?")) ef_gui_open_popup("Restore unsaved work?");
    if (ef_gui_begin_modal("Restore unsaved work?")) {
        ef_gui_text("The last session ended without saving. Autosaved work found:");
        for (int i = 0; i < app->n_restore && i < 10; i++) {
            char when[64];
            time_t t = (time_t)app->restore[i].mtime;
            struct tm tmv;
            localtime_r(&t, &tmv);
            strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", &tmv);
            ef_gui_text_colored(COL_WARN, "  %s traced by %s  (autosaved %s)", app->restore[i].seq, app->restore[i].rater, when);
        }
        ef_gui_spacing();
        int restore = ef_gui_button_colored("Restore (Enter)", EF_GUI_RGBA(40, 120, 60, 255), 180, 0) || ef_gui_key_pressed(EF_GUI_KEY_ENTER, 0);
        ef_gui_same_line(-1);
        int discard = ef_gui_button("Discard it (D)", 180, 0) || ef_gui_key_pressed('D', 0);
        if (restore) {
            EfJournalSession s;
            const EfJournalEntry *e = &app->restore[0];
            if (ef_journal_read_session(app->root, &s) == 0)
                for (int i = 0; i < app->n_restore; i++)
                    if (!strcmp(app->restore[i].seq, s.seq) && !strcmp(app->restore[i].rater, s.rater)) e = &app->restore[i];
            close_seq(app);
            snprintf(app->rater, sizeof app->rater, "%s", e->rater);
            snprintf(app->rater_edit, sizeof app->rater_edit, "%s", e->rater);
            int idx = ef_corpus_find(app->corpus, e->seq);
            if (idx >= 0 && open_seq(app, idx) == 0) {
                app->mode = MODE_TRACE;
                if (s.frame > 0 && !strcmp(s.seq, e->seq)) go_to(app, s.frame);
            }
            app->restore_pending = 0;
            ef_gui_close_current_popup();
        } else if (discard) {
            for (int i = 0; i < app->n_restore; i++) ef_journal_remove(app->root, app->restore[i].seq, app->restore[i].rater);
            say(app, COL_TEXT_DIM, "discarded the autosaved work");
            int idx = app->seq_idx;
            if (idx >= 0) { /* reload without the journal */
                app->seq_idx = -1;
                ef_tracerec_free(app->rec);
                app->rec = NULL;
                open_seq(app, idx);
            }
            app->restore_pending = 0;
            ef_gui_close_current_popup();
        }
        ef_gui_end_popup();
    }
    if (app->quit_pending && !ef_gui_popup_open("Unsaved changes")) ef_gui_open_popup("Unsaved changes");
    if (ef_gui_begin_modal("Unsaved changes")) {
        ef_gui_text("Some traces are not saved into the corpus yet.");
        ef_gui_spacing();
        if (ef_gui_button_colored("Save all and quit (S)", EF_GUI_RGBA(40, 120, 60, 255), 0, 0) || ef_gui_key_pressed('S', 0)) {
            if (save_all(app) == 0) app->quit = 1;
            app->quit_pending = 0;
            ef_gui_close_current_popup();
        }
        ef_gui_same_line(-1);
        if (ef_gui_button("Quit, keep as autosave (K)", 0, 0) || ef_gui_key_pressed('K', 0)) {
            /* an autosave that cannot be written (read-only corpus) would lose the work */
            if (autosave(app) == 0) app->quit = 1;
            else say(app, COL_WARN, "not quitting: the autosave cannot be written (%s)", app->autosave_err);
            app->quit_pending = 0;
            ef_gui_close_current_popup();
        }
        ef_gui_same_line(-1);
        if (ef_gui_button("Cancel (Esc)", 0, 0) || ef_gui_key_pressed(EF_GUI_KEY_ESCAPE, 0)) {
            app->quit_pending = 0;
            ef_gui_clear_close_request();
            ef_gui_close_current_popup();
        }
        ef_gui_end_popup();
    }
}

static void request_quit(App *app)
{
    EfJournalEntry *e = NULL;
    int n = 0;
    if (app->corpus) ef_journal_list(app->root, &e, &n);
    free(e);
    if (unsaved(app) || n > 0) app->quit_pending = 1;
    else app->quit = 1;
}

static void handle_keys(App *app)
{
    if (ef_gui_key_pressed(EF_GUI_KEY_F12, 0)) app->want_shot = 1;
    if (ef_gui_want_text_input()) return;
    int ctrl = ef_gui_mods() & EF_GUI_MOD_CTRL;
    if (app->restore_pending || app->quit_pending) return;
    if (ef_gui_key_pressed(EF_GUI_KEY_F1, 0) || ef_gui_char_typed('?')) app->show_help = !app->show_help;
    if (app->show_help && ef_gui_key_pressed(EF_GUI_KEY_ESCAPE, 0)) app->show_help = 0;
    if (ef_gui_key_pressed(EF_GUI_KEY_F2, 0)) set_mode(app, MODE_BROWSE);
    if (ef_gui_key_pressed(EF_GUI_KEY_F3, 0)) set_mode(app, MODE_TRACE);
    if (ef_gui_key_pressed(EF_GUI_KEY_F3 + 1, 0)) {
        set_mode(app, MODE_AGREE);
        if (app->mode == MODE_AGREE) agree_compute(app);
    }
    if (ctrl && ef_gui_key_pressed('S', 0)) save_current(app);
    if (ctrl && ef_gui_key_pressed('Q', 0)) request_quit(app);
    if (ef_gui_close_requested() && !app->quit_pending) request_quit(app);
    if (app->mode == MODE_BROWSE && app->corpus) {
        int n = ef_corpus_count(app->corpus);
        int step = ef_gui_key_pressed(EF_GUI_KEY_DOWN, 1) - ef_gui_key_pressed(EF_GUI_KEY_UP, 1);
        for (int s = app->sel + step; step && s >= 0 && s < n; s += step)
            if (s < app->n_status && ef_browse_matches(ef_corpus_seq(app->corpus, s), &app->status[s], app->filter)) {
                app->sel = s;
                break;
            }
        if (ef_gui_key_pressed(EF_GUI_KEY_ENTER, 0) && app->sel >= 0) {
            if (app->seq_idx != app->sel) open_seq(app, app->sel);
            set_mode(app, MODE_TRACE);
        }
    }
    if (app->mode == MODE_TRACE && app->rec) {
        if (ef_gui_key_pressed(EF_GUI_KEY_SPACE, 0)) toggle_play(app);
        if (!app->playing && app->countdown <= 0) {
            int step = ef_gui_key_pressed(EF_GUI_KEY_RIGHT, 1) - ef_gui_key_pressed(EF_GUI_KEY_LEFT, 1) +
                       10 * (ef_gui_key_pressed(EF_GUI_KEY_PAGE_DOWN, 1) - ef_gui_key_pressed(EF_GUI_KEY_PAGE_UP, 1));
            if (step) go_to(app, app->cur + step);
            if (ef_gui_key_pressed('[', 0)) app->range_lo = app->cur;
            if (ef_gui_key_pressed(']', 0)) app->range_hi = app->cur;
            if (!ctrl && ef_gui_key_pressed('R', 0)) retrace_range(app);
            if (ctrl && ef_gui_key_pressed('Z', 0)) {
                if (ef_tracerec_undo(app->rec) == 0) say(app, COL_TEXT_DIM, "undone");
            }
            if (ctrl && ef_gui_key_pressed('Y', 0)) {
                if (ef_tracerec_redo(app->rec) == 0) say(app, COL_TEXT_DIM, "redone");
            }
        }
        if (ef_gui_key_pressed(EF_GUI_KEY_HOME, 0)) restart(app);
        int ds = ef_gui_key_pressed(EF_GUI_KEY_EQUAL, 1) + ef_gui_key_pressed(EF_GUI_KEY_KP_ADD, 1) -
                 ef_gui_key_pressed(EF_GUI_KEY_MINUS, 1) - ef_gui_key_pressed(EF_GUI_KEY_KP_SUBTRACT, 1);
        if (ds) app->speed = fminf(2.0f, fmaxf(0.1f, roundf((app->speed + 0.1f * ds) * 10) / 10));
        if (ef_gui_key_pressed(EF_GUI_KEY_0, 0)) {
            app->zoom = 1;
            app->pan_x = app->pan_y = 0.5f;
        }
    }
}

static void take_screenshot(App *app, uint8_t *pix, int w, int h)
{
    EfImage *img = ef_image_new(w, h, 3, EF_PIX_U8);
    if (!img) return;
    memcpy(img->data, pix, (size_t)w * h * 3);
    char path[8192];
    snprintf(path, sizeof path, "%s/%03d-%s.png", app->shot_dir, app->shots + 1, k_mode_names[app->mode]);
    if (ef_mkdirs(app->shot_dir) == 0 && ef_image_write(path, img) == 0) {
        app->shots++;
        ef_log_info("screenshot %s", path);
    } else {
        ef_log_warn("screenshot: %s", ef_error_message());
    }
    ef_image_free(img);
}

static double mono_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static double thread_cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void print_bench(App *app, double *ft, double *ct, int n)
{
    if (n < 2) return;
    double sum = 0, csum = 0;
    for (int i = 0; i < n; i++) {
        sum += ft[i];
        csum += ct[i];
    }
    qsort(ft, (size_t)n, sizeof *ft, cmp_double);
    qsort(ct, (size_t)n, sizeof *ct, cmp_double);
    long dec = 0, failed = 0;
    double dms = 0;
    if (app->player) ef_player_stats(app->player, &dec, &dms, &failed);
    printf("frames %d  mean %.2f ms  median %.2f ms  p95 %.2f ms  max %.2f ms  => %.1f fps (mean)\n", n, 1e3 * sum / n,
           1e3 * ft[n / 2], 1e3 * ft[(int)(n * 0.95)], 1e3 * ft[n - 1], n / sum);
    printf("main-thread CPU per frame (GUI + GL rendering when LP_NUM_THREADS=0): mean %.2f ms  median %.2f ms  p95 %.2f ms\n",
           1e3 * csum / n, 1e3 * ct[n / 2], 1e3 * ct[(int)(n * 0.95)]);
    printf("sequence %s %dx%d, %d frames; decoded %ld (%.2f ms CPU each on the worker thread), not ready in time %ld\n",
           app->seq_id, app->tex_w, app->tex_h, app->n_frames, dec, dms, app->dropped);
}

int ef_annotator_run(const EfAnnotatorOptions *opt)
{
    App *app = calloc(1, sizeof *app);
    if (!app) return ef_error_set(EF_ERR_NOMEM, "annotator: no memory");
    int rc = 0;
    double *ft = NULL, *ct = NULL;
    app->seq_idx = app->sel = -1;
    app->speed = 1.0f;
    app->zoom = 1;
    app->pan_x = app->pan_y = 0.5f;
    app->tex_frame = -1;
    app->autosave_s = opt->autosave_seconds > 0 ? opt->autosave_seconds : 3.0;
    const char *user = getenv("USER");
    snprintf(app->rater, sizeof app->rater, "%s", opt->rater ? opt->rater : (user && ef_journal_valid_rater(user)) ? user : "rater1");
    if (!ef_journal_valid_rater(app->rater)) {
        rc = ef_error_set(EF_ERR_USAGE, "rater name '%s': use 1-63 letters, digits, '_' or '-'", app->rater);
        goto done;
    }
    snprintf(app->rater_edit, sizeof app->rater_edit, "%s", app->rater);
    const char *env = getenv("EMOFAP_GUI_FIXED_DT");
    app->fixed_dt = opt->fixed_dt || (env && *env && strcmp(env, "0") != 0);
    env = opt->screenshot_dir ? opt->screenshot_dir : getenv("EMOFAP_GUI_SCREENSHOT_DIR");
    if (env) snprintf(app->shot_dir, sizeof app->shot_dir, "%s", env);
    env = opt->status_path ? opt->status_path : getenv("EMOFAP_GUI_STATUS");
    if (env) snprintf(app->status_path, sizeof app->status_path, "%s", env);
    app->bench_frames = opt->bench_frames;
    if (app->bench_frames > 0) {
        ft = calloc((size_t)app->bench_frames, sizeof *ft);
        ct = calloc((size_t)app->bench_frames, sizeof *ct);
        if (!ft || !ct) {
            rc = ef_error_set(EF_ERR_NOMEM, "annotator: no memory");
            goto done;
        }
    }
    if (opt->corpus) {
        /* check before opening a window, so that a bad path is a clean usage error */
        EfCorpus *c = ef_corpus_open(opt->corpus);
        if (!c) {
            rc = ef_error_code();
            goto done;
        }
        if (opt->seq && ef_corpus_find(c, opt->seq) < 0) {
            rc = ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence '%s' in corpus.tsv", opt->corpus, opt->seq);
            ef_corpus_free(c);
            goto done;
        }
        ef_corpus_free(c);
    } else if (opt->seq) {
        rc = ef_error_set(EF_ERR_USAGE, "--seq needs a corpus");
        goto done;
    }
    int W = opt->width > 0 ? opt->width : 1280, H = opt->height > 0 ? opt->height : 800;
    rc = ef_gui_open("emofap annotator", W, H, 1.0f);
    if (rc) goto done;
    if (opt->corpus) {
        if (open_corpus(app, opt->corpus) != 0) {
            rc = ef_error_code();
            goto done;
        }
        if (opt->seq) {
            int idx = ef_corpus_find(app->corpus, opt->seq);
            if (open_seq(app, idx) != 0) {
                rc = ef_error_code();
                goto done;
            }
            app->mode = MODE_TRACE;
        }
        if (opt->mode && !strcmp(opt->mode, "agree") && app->rec) {
            app->mode = MODE_AGREE;
            agree_compute(app);
        } else if (opt->mode && !strcmp(opt->mode, "browse")) {
            app->mode = MODE_BROWSE;
        }
    } else {
        say(app, COL_TEXT_DIM, "type a corpus folder in the box at the top left and press Enter");
    }
    if (app->bench_frames > 0) {
        if (!app->rec) {
            rc = ef_error_set(EF_ERR_USAGE, "--bench needs --seq");
            goto done;
        }
        app->restore_pending = 0;
        app->fixed_dt = 1;
        app->playing = 1;
        app->in_take = 1;
    }
    double prev = mono_now(), next_deadline = prev;
    int nb = 0;
    while (!app->quit) {
        double t0 = mono_now(), c0 = thread_cpu_now();
        double dt = app->fixed_dt ? 1.0 / 60.0 : t0 - prev;
        if (dt > 0.1) dt = 0.1;
        prev = t0;
        app->clock += dt;
        ef_gui_begin_frame();
        int gw, gh;
        ef_gui_window_size(&gw, &gh);
        float fw = (float)gw, fh = (float)gh;
        handle_keys(app);
        if (app->mode == MODE_TRACE) {
            /* sample the cursor for this displayed frame: the disc geometry of the last frame */
            if (app->disc_r > 0) {
                float mx, my;
                ef_gui_mouse_pos(&mx, &my);
                if (mx > -1e6f) ef_disc_from_screen(app->disc_cx, app->disc_cy, app->disc_r, mx, my, &app->cur_e, &app->cur_a);
            }
            advance(app, dt);
            if (app->bench_frames > 0 && !app->playing) {
                app->cur = 1;
                app->play_pos = 0;
                app->playing = 1;
                app->last_rec_frame = 0;
            }
        }
        update_texture(app);
        draw_top_bar(app, fw);
        float mh = fh - 40 - 28;
        if (app->mode == MODE_TRACE && app->rec) draw_trace_mode(app, 0, 40, fw, mh);
        else if (app->mode == MODE_AGREE && app->rec) draw_agree_mode(app, 0, 40, fw, mh);
        else draw_browse_mode(app, 0, 40, fw, mh);
        draw_status_bar(app, fw, fh);
        if (app->show_help) draw_help(app, fw, fh);
        draw_modals(app);
        if (app->corpus && app->clock - app->last_autosave >= app->autosave_s) autosave(app);
        uint8_t *pix = NULL;
        int pw = 0, ph = 0;
        int shot = app->want_shot && app->shot_dir[0];
        ef_gui_end_frame(shot ? &pix : NULL, &pw, &ph);
        if (pix) take_screenshot(app, pix, pw, ph);
        free(pix);
        app->want_shot = 0;
        write_status(app);
        if (app->bench_frames > 0) {
            double t1 = mono_now();
            if (nb > 0) {
                ft[nb - 1] = t1 - t0;
                ct[nb - 1] = thread_cpu_now() - c0;
            }
            if (++nb > app->bench_frames) break;
            continue;
        }
        /* pace to 60 displayed frames per second (no vsync under Xvfb) */
        next_deadline += 1.0 / 60.0;
        double now = mono_now();
        if (next_deadline < now - 0.05) next_deadline = now;
        if (next_deadline > now) {
            double s = next_deadline - now;
            struct timespec ts = {(time_t)s, (long)((s - (time_t)s) * 1e9)};
            nanosleep(&ts, NULL);
        }
    }
    if (app->bench_frames > 0) {
        print_bench(app, ft, ct, nb - 1);
        /* benchmark playback must not leave an autosave behind */
        if (app->rec) ef_journal_remove(app->root, app->seq_id, app->rater);
        app->saved_version = app->rec ? ef_tracerec_version(app->rec) : 0;
    }
done:
    if (app->rec && unsaved(app)) autosave(app);
    write_session(app);
    agree_clear(app);
    close_seq(app);
    if (app->tex) ef_gui_texture_free(app->tex);
    ef_gui_close();
    ef_corpus_free(app->corpus);
    free(app->status);
    free(app->restore);
    free(ft);
    free(ct);
    free(app);
    return rc;
}
