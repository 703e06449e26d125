/* emofap annotator: the browse mode — the corpus' sequences with what has been done on each
 * (traced by whom, landmarks, FAPs), a filter, and the selected sequence's first frame. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "adapters/gui.h"
#include "annotator/model/browse.h"
#include "annotator/shell_internal.h"

enum { ACT_NONE = 0, ACT_OPEN_CORPUS, ACT_OPEN_TRACE, ACT_OPEN_AGREE };

typedef struct {
    EfShell *sh;
    char filter[128];
    int action; /* ACT_*: requested while drawing, done in update */
    char raters[512]; /* scratch for one row's rater list */
} Browse;

static void *create(EfShell *sh)
{
    Browse *m = calloc(1, sizeof *m);
    if (m) m->sh = sh;
    return m;
}

static void destroy(void *p)
{
    free(p);
}

static void open_selected(Browse *m, int mode)
{
    EfShell *sh = m->sh;
    if (sh->sel < 0) return;
    if (sh->seq_idx != sh->sel) ef_shell_open_seq(sh, sh->sel);
    ef_shell_set_mode(sh, mode);
}

static void update(void *p, double dt)
{
    Browse *m = p;
    (void)dt;
    int act = m->action;
    m->action = ACT_NONE;
    if (act == ACT_OPEN_CORPUS && m->sh->open_path[0]) ef_shell_open_corpus(m->sh, m->sh->open_path);
    else if (act == ACT_OPEN_TRACE) open_selected(m, EF_MODE_TRACE);
    else if (act == ACT_OPEN_AGREE) open_selected(m, EF_MODE_AGREE);
}

static void draw_table(Browse *m, float lw)
{
    EfShell *sh = m->sh;
    ef_gui_push_item_width(lw * 0.55f);
    ef_gui_input_text_hint("##filter", "filter: words of id, emotion, split, rater; traced / untraced", m->filter, sizeof m->filter);
    ef_gui_pop_item_width();
    ef_gui_tooltip("words matched against id, emotion, split, rater; 'traced' / 'untraced'");
    float aw, ah;
    ef_gui_content_avail(&aw, &ah);
    if (!ef_gui_begin_table("seqs", 8, aw, ah - 4)) return;
    ef_gui_table_setup_column("sequence", 0);
    ef_gui_table_setup_column("emotion", 80);
    ef_gui_table_setup_column("split", 50);
    ef_gui_table_setup_column("frames", 55);
    ef_gui_table_setup_column("fps", 40);
    ef_gui_table_setup_column("traced by", 0);
    ef_gui_table_setup_column("landmarks", 75);
    ef_gui_table_setup_column("FAPs", 40);
    ef_gui_table_headers_row();
    int n = ef_corpus_count(sh->corpus);
    for (int i = 0; i < n && i < sh->n_status; i++) {
        const EfCorpusSeq *s = ef_corpus_seq(sh->corpus, i);
        const EfCorpusSeqStatus *st = &sh->status[i];
        if (!ef_browse_matches(s, st, m->filter)) continue;
        ef_gui_push_id(i);
        ef_gui_table_next_row();
        ef_gui_table_next_column();
        if (ef_gui_selectable(s->id, i == sh->sel, 1)) {
            if (i == sh->sel) m->action = ACT_OPEN_TRACE; /* second click: open */
            sh->sel = i;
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
        if (st->n_raters == 0) ef_gui_text_colored(EF_COL_TEXT_DIM, "-");
        else {
            m->raters[0] = '\0';
            for (int r = 0; r < st->n_raters; r++) {
                size_t L = strlen(m->raters);
                snprintf(m->raters + L, sizeof m->raters - L, "%s%s", r ? ", " : "", st->raters[r]);
            }
            ef_gui_text("%s", m->raters);
        }
        ef_gui_table_next_column();
        if (st->n_landmarks) ef_gui_text("%d/%d", st->n_landmarks, st->n_frames_on_disk);
        else ef_gui_text_colored(EF_COL_TEXT_DIM, "-");
        ef_gui_table_next_column();
        ef_gui_text("%s", st->has_faps ? "yes" : "-");
        ef_gui_pop_id();
    }
    ef_gui_end_table();
}

static void draw(void *p, float x0, float y0, float W, float H)
{
    Browse *m = p;
    EfShell *sh = m->sh;
    float lw = floorf(W * 0.62f);
    if (ef_gui_begin_window("Sequences##browse", x0, y0, lw, H, EF_GUI_WIN_PANEL)) {
        ef_gui_push_item_width(lw * 0.55f);
        ef_gui_text("Corpus folder");
        ef_gui_same_line(-1);
        if (ef_gui_input_text_enter("##corpus", sh->open_path, sizeof sh->open_path) && sh->open_path[0]) m->action = ACT_OPEN_CORPUS;
        ef_gui_pop_item_width();
        ef_gui_same_line(-1);
        if (ef_gui_button("Open corpus", 0, 0)) m->action = ACT_OPEN_CORPUS;
        ef_gui_tooltip("Type a corpus folder (with corpus.tsv), then Enter or this button");
        if (!sh->corpus) ef_gui_text_colored(EF_COL_WARN, "No corpus open. Type the path of a corpus folder above (made by 'emofap import').");
        else draw_table(m, lw);
    }
    ef_gui_end_window();
    if (ef_gui_begin_window("Selected##sel", x0 + lw, y0, W - lw, H, EF_GUI_WIN_PANEL)) {
        if (sh->corpus && sh->sel >= 0 && sh->sel < ef_corpus_count(sh->corpus)) {
            const EfCorpusSeq *s = ef_corpus_seq(sh->corpus, sh->sel);
            ef_gui_text("%s", s->id);
            ef_gui_text_colored(EF_COL_TEXT_DIM, "%s, %s split, %d frames", s->emotion, s->split, s->n_frames);
            if (ef_gui_button_colored("Trace this sequence (Enter)", EF_GUI_RGBA(40, 120, 60, 255), 0, 0)) m->action = ACT_OPEN_TRACE;
            if (ef_gui_button("Agreement of its raters (F4)", 0, 0)) m->action = ACT_OPEN_AGREE;
            ef_gui_spacing();
            ef_gui_text_wrapped("Up/Down choose a sequence, Enter opens it for tracing. Click a row twice to open it.");
            if (sh->seq_idx == sh->sel && sh->tex) {
                float aw, ah;
                ef_gui_content_avail(&aw, &ah);
                float ih = aw * sh->tex_h / (float)(sh->tex_w > 0 ? sh->tex_w : 1);
                ef_gui_image(sh->tex, aw, ih, 0, 0, 1, 1);
            } else if (sh->seq_idx != sh->sel) {
                ef_gui_text_colored(EF_COL_TEXT_DIM, "(press Enter to open it)");
            }
        }
    }
    ef_gui_end_window();
}

static void key(void *p)
{
    Browse *m = p;
    EfShell *sh = m->sh;
    if (!sh->corpus) return;
    int n = ef_corpus_count(sh->corpus);
    int step = ef_gui_key_pressed(EF_GUI_KEY_DOWN, 1) - ef_gui_key_pressed(EF_GUI_KEY_UP, 1);
    for (int s = sh->sel + step; step && s >= 0 && s < n; s += step)
        if (s < sh->n_status && ef_browse_matches(ef_corpus_seq(sh->corpus, s), &sh->status[s], m->filter)) {
            sh->sel = s;
            break;
        }
    if (ef_gui_key_pressed(EF_GUI_KEY_ENTER, 0) && sh->sel >= 0) open_selected(m, EF_MODE_TRACE);
}

static const char *hint(const void *p)
{
    (void)p;
    return "Up/Down choose   Enter trace   F3 trace   F4 agreement   F5 landmarks   Ctrl+S save   Ctrl+Q quit   F1 all shortcuts";
}

const EfMode ef_mode_browse = {
    .name = "browse", .tab = "Browse (F2)", .needs_seq = 0, .create = create, .destroy = destroy,
    .key = key, .update = update, .draw = draw, .hint = hint,
};
