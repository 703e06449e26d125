/* The evaluation report: index.html, metrics.tsv and the figures, all-or-nothing. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/txn.h"
#include "eval/eval.h"
#include "eval/judge.h"
#include "plot/plot.h"
#include "core/corpus.h"
#include "raters/raters.h"

#define NF EF_OBS_NFAP

/* A growing string for the HTML and TSV outputs. */
typedef struct {
    char *s;
    size_t n, cap;
    int oom;
} Buf;

static void bprintf(Buf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void bprintf(Buf *b, const char *fmt, ...)
{
    if (b->oom) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        const size_t room = b->cap - b->n;
        const int k = vsnprintf(b->s ? b->s + b->n : NULL, b->s ? room : 0, fmt, ap);
        va_end(ap);
        if (k < 0) {
            b->oom = 1;
            return;
        }
        if (b->s && (size_t)k < room) {
            b->n += (size_t)k;
            return;
        }
        size_t nc = b->cap ? b->cap * 2 : 4096;
        while (nc < b->n + (size_t)k + 1) nc *= 2;
        char *p = realloc(b->s, nc);
        if (!p) {
            b->oom = 1;
            return;
        }
        b->s = p;
        b->cap = nc;
    }
}

/* Appends s with &, <, >, " escaped. */
static void bputs_html(Buf *b, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': bprintf(b, "&amp;"); break;
        case '<': bprintf(b, "&lt;"); break;
        case '>': bprintf(b, "&gt;"); break;
        case '"': bprintf(b, "&quot;"); break;
        default: bprintf(b, "%c", *s);
        }
    }
}

int ef_eval_report_check(const char *dir)
{
    if (ef_is_file(dir)) return ef_error_set(EF_ERR_USAGE, "%s: the report folder is a file", dir);
    if (!ef_is_dir(dir)) return 0;
    char **names = NULL;
    int n = 0;
    int rc = ef_list_dir(dir, NULL, &names, &n);
    ef_free_names(names, n);
    if (rc) return rc;
    if (n > 0) return ef_error_set(EF_ERR_USAGE, "%s: the report folder exists and is not empty", dir);
    return 0;
}

/* The traces section: how each model's (E, A) were made (its 'traces' record) and the
 * agreement of the raters of the evaluated split, corpus-wide (raters/raters.h, the table
 * `emofap agree CORPUS --split S` prints). A corpus whose traces cannot be read gets a line
 * saying so, not a failed report. */
static void html_traces(Buf *h, const EfEvalResult *r)
{
    const EfModelSet *ms = r->models;
    bprintf(h, "<h2>Traces</h2>\n<p>How the models' training (E, A) were made from the raters' traces "
               "(<code>fapgen --fuse/--lag</code>, docs/raters.md):");
    for (int i = 0; i < ms->n; i++) {
        const char *t = ef_ssdbn_traces(ms->models[i]);
        bprintf(h, "%s %s: <code>", i ? ";" : "", ms->names[i]);
        bputs_html(h, t[0] ? t : "unrecorded");
        bprintf(h, "</code>");
    }
    bprintf(h, ".</p>\n");
    EfRatersOptions o;
    ef_raters_options_default(&o);
    EfRatersCorpusSummary s;
    EfCorpus *c = ef_corpus_open(r->corpus);
    const int rc = c ? ef_raters_corpus(c, r->split, &o, NULL, NULL, NULL, &s) : ef_error_code();
    ef_corpus_free(c);
    if (rc || s.n_seqs == 0) {
        bprintf(h, "<p>Agreement between raters: %s.</p>\n", rc ? "the traces could not be read" : "no sequence of the split has 2 or more raters");
        return;
    }
    bprintf(h, "<p>Agreement between the raters of the split (%d sequence(s) with 2 or more raters, %d takes, %d failing a "
               "check; median lag %.2f s); means over the sequences weighted by their common frames:</p>\n"
               "<table><tr><th>axis</th><th>lags</th><th>frames</th><th>Pearson r</th><th>CCC</th><th>ICC(A,1)</th>"
               "<th>ICC(A,k)</th><th>alpha</th></tr>\n",
            s.n_seqs, s.n_takes, s.n_warn, s.lag_median_s);
    for (int row = 0; row < 2 * s.n_axes; row++) {
        const EfRatersAgree *a = row & 1 ? &s.after[row / 2] : &s.before[row / 2];
        const double v[5] = {a->pearson, a->ccc, a->icc_a1, a->icc_ak, a->alpha};
        bprintf(h, "<tr><td>%s</td><td>%s</td><td>%d</td>", s.n_axes == 1 ? "rating" : row / 2 ? "activation" : "evaluation",
                row & 1 ? "applied" : "none", a->n);
        for (int q = 0; q < 5; q++) {
            char cell[32];
            ef_eval_format(cell, sizeof cell, v[q], "%.3f");
            bprintf(h, "<td>%s</td>", cell);
        }
        bprintf(h, "</tr>\n");
    }
    bprintf(h, "</table>\n");
}

/* The judge's Table II (eval --judge): the table, the confusion matrices, the grids. */
static void html_judge(Buf *h, const EfEvalResult *r)
{
    const EfEvalJudge *j = r->judge;
    if (!j) return;
    int n_real = 0;
    for (int i = 0; i < j->n; i++) n_real += j->v[i].real;
    bprintf(h, "<h2>Table II by the judge</h2>\n<p>The paper's viewers named the intended emotion of its animations "
               "(Table II); here an independent expression classifier does (face-api's FaceExpressionNet, "
               "<code>emofap judge</code>, docs/judge.md). Every evaluated sequence's synthesized FAPs at its apex (the "
               "frame where its (E, A) is farthest from (0, 0)) are rendered on a neutral face and judged; so are "
               "the FAPs at its onset (the nearest frame, when within %.1f of (0, 0)), which should read neutral. "
               "A sequence with frames is rendered on its own first frame, and its real apex and onset frames "
               "are judged too (<i>real</i>).",
            EF_EVAL_JUDGE_NEUTRAL_EA);
    if (j->n_faces) {
        bprintf(h, " Sequences without frames are rendered on %d face(s):", j->n_faces);
        for (int f = 0; f < j->n_faces; f++) {
            bprintf(h, "%s <code>", f ? "," : "");
            bputs_html(h, j->face_names[f]);
            bprintf(h, "</code>");
        }
        bprintf(h, ".");
    }
    bprintf(h, "</p>\n<table><tr><th>emotion</th><th>synthesized (judge)</th><th>paper, synthesized</th>"
               "<th>real (judge)</th><th>paper, original</th></tr>\n");
    for (int i = 0; i <= EF_JUDGE_NCLASS; i++) {
        const char *name;
        char c[4][48];
        if (ef_eval_judge_row(j, i, &name, c))
            bprintf(h, "<tr><td>%s%s%s</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>\n", i == EF_JUDGE_NCLASS ? "<b>" : "",
                    name, i == EF_JUDGE_NCLASS ? "</b>" : "", c[0], c[1], c[2], c[3]);
    }
    bprintf(h, "</table>\n<p>Neutral: the onsets. Mean: over the emotions present; the paper's over the same ones. "
               "%d image(s) judged", j->n);
    if (j->n_unjudged) bprintf(h, "; %d row(s) of an emotion the judge has no class for", j->n_unjudged);
    if (j->n_failed) bprintf(h, "; %d image(s) could not be judged", j->n_failed);
    bprintf(h, " (every verdict: <a href=\"judge.tsv\">judge.tsv</a>).</p>\n"
               "<img src=\"judge_confusion.png\" alt=\"the judge's confusion matrix, renders\">\n");
    if (n_real) bprintf(h, "<img src=\"judge_confusion_real.png\" alt=\"the judge's confusion matrix, real frames\">\n");
    bprintf(h, "<p>What the judge saw (its 112x112 crops) and what it said: green when it names the intended "
               "emotion, red when not.</p>\n<p><img src=\"judge_grid.png\" alt=\"the judged renders\"></p>\n");
    if (n_real) bprintf(h, "<p><img src=\"judge_grid_real.png\" alt=\"the judged real frames\"></p>\n");
}

static void html_tables(Buf *h, const EfEvalResult *r)
{
    const EfModelSet *ms = r->models;
    const int NM = ms->n;
    const int online = r->opts.online_lag >= 0;
    bprintf(h, "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>emofap eval</title>\n"
               "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}"
               "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}"
               "td:first-child{text-align:left}</style></head><body>\n");
    bprintf(h, "<h1>emofap eval</h1>\n<p>Corpus <code>");
    bputs_html(h, r->corpus);
    bprintf(h, "</code>, models <code>");
    bputs_html(h, r->modeldir);
    bprintf(h, "</code>, split <b>%s</b>: %d sequence(s) (%d skipped); method <b>%s</b>, at most %d EM "
               "iteration(s).</p>\n",
            r->split, ef_eval_n_sequences(r), r->n_skip, online ? "online (fixed lag)" : ef_eval_method_name(r),
            online ? 0 : r->opts.synth.max_iters);
    if (r->n_crossing)
        bprintf(h, "<p>%d sequence(s) cross emotions: each was synthesized through the model of each stretch and is "
                   "evaluated per segment (%d emotion segment(s), rows <code>id@first-last</code> of metrics.tsv; "
                   "%ld neutral frame(s) not scored; %d row(s) in all).</p>\n", r->n_crossing, r->n_segments, r->neutral_frames, r->n_used);
    bprintf(h, "<h2>Per emotion</h2>\n<table><tr><th>emotion</th><th>sequences</th><th>frames</th>"
               "<th>RMSE (FAPU)</th><th>mean Pearson r</th><th>smoothness estimated</th>"
               "<th>smoothness extracted</th></tr>\n");
    for (int i = 0; i <= NM; i++) {
        const char *name;
        char c[4][32];
        if (ef_eval_emotion_row(r, i, &name, c))
            bprintf(h, "<tr><td>%s</td><td>%d</td><td>%ld</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>\n", name,
                    r->acc[i].n_seq, r->acc[i].frames, c[0], c[1], c[2], c[3]);
    }
    bprintf(h, "</table>\n<h2>Per FAP (all emotions)</h2>\n<table><tr><th>FAP</th><th>RMSE (FAPU)</th>"
               "<th>mean Pearson r</th></tr>\n");
    for (int k = 0; k < NF; k++) {
        char r1[32], r2[32];
        ef_eval_fap_cells(r, k, r1, r2);
        bprintf(h, "<tr><td>%d</td><td>%s</td><td>%s</td></tr>\n", ef_obs_fap_ids[k], r1, r2);
    }
    for (int pass = 0; pass < 2; pass++) { /* the full emotion x FAP breakdown */
        bprintf(h, "</table>\n<h2>%s per emotion and FAP</h2>\n<table><tr><th>emotion</th>",
                pass ? "Mean Pearson r" : "RMSE (FAPU)");
        for (int k = 0; k < NF; k++) bprintf(h, "<th>FAP %d</th>", ef_obs_fap_ids[k]);
        bprintf(h, "</tr>\n");
        for (int i = 0; i < NM; i++) {
            if (r->acc[i].n_seq == 0) continue;
            bprintf(h, "<tr><td>%s</td>", ms->names[i]);
            for (int k = 0; k < NF; k++) {
                char v[32];
                ef_eval_format(v, sizeof v, pass ? ef_eval_acc_r(&r->acc[i], k) : ef_eval_acc_rmse(&r->acc[i], k),
                        pass ? "%.3f" : "%.2f");
                bprintf(h, "<td>%s</td>", v);
            }
            bprintf(h, "</tr>\n");
        }
    }
    double cs, cx, ce;
    ef_eval_rates(r, &cs, &cx, &ce);
    bprintf(h, "</table>\n<h2>Recognition of the synthesized FAP sequences</h2>\n<p>Each sequence's "
               "synthesized FAPs classified by the emotion models on the FAP stream alone: <b>%.1f%%</b> "
               "(%d/%d); the extracted FAPs: %.1f%%; the (E, A) stream alone: %.1f%%.</p>\n"
               "<img src=\"confusion.png\" alt=\"confusion matrix\">\n",
            100.0 * cs, (int)lround(cs * r->n_used), r->n_used, 100.0 * cx, 100.0 * ce);
    html_judge(h, r);
    html_traces(h, r);
    bprintf(h, "<h2>Estimated vs extracted FAPs</h2>\n");
    for (int i = 0; i < NM; i++)
        if (r->example[i] >= 0 && r->ex_est[i])
            bprintf(h, "<h3>%s: %s</h3>\n<img src=\"curves_%s.png\" alt=\"FAP curves\">\n", ms->names[i],
                    r->seqs[r->example[i]].id, ms->names[i]);
    bprintf(h, "<p>Per-sequence figures: <a href=\"metrics.tsv\">metrics.tsv</a>. Smoothness is the mean "
               "squared second difference in FAPU<sup>2</sup>, averaged over the 12 FAPs.</p>\n</body></html>\n");
}

static int write_figures(const EfEvalResult *r, const char *tmp)
{
    const EfModelSet *ms = r->models;
    const int NM = ms->n;
    char png[4096];
    for (int i = 0; i < NM; i++) {
        if (r->example[i] < 0 || !r->ex_est[i]) continue;
        const EfEvalSeq *q = &r->seqs[r->example[i]];
        char title[256];
        snprintf(title, sizeof title, "%.150s (%.60s)", q->id, ms->names[i]);
        snprintf(png, sizeof png, "%.3900s/curves_%.60s.png", tmp, ms->names[i]);
        int rc = ef_plot_fap_compare_png(png, title, r->ex_est[i], NF, r->ex_ext[i], NF, q->frames, 720, 130);
        if (rc) return rc;
    }
    double *norm = ef_malloc_array((size_t)NM * NM, sizeof *norm); /* row-normalised confusion */
    if (!norm) return EF_ERR_NOMEM;
    for (int i = 0; i < NM; i++) {
        double s = 0;
        for (int j = 0; j < NM; j++) s += r->conf[i * NM + j];
        for (int j = 0; j < NM; j++) norm[i * NM + j] = s > 0 ? r->conf[i * NM + j] / s : 0;
    }
    snprintf(png, sizeof png, "%.4000s/confusion.png", tmp);
    const int rc = ef_plot_matrix_png(png, "synthesized FAPs classified on the FAP stream", NM,
                                      (const char *const *)ms->names, (const char *const *)ms->names, norm, 0, 1,
                                      "%.2f", "true emotion", "recognised");
    free(norm);
    return rc;
}

/* judge_confusion[_real].png and judge_grid[_real].png: rows the intended class (judge order). */
static int write_judge_figures(const EfEvalJudge *j, const char *tmp)
{
    enum { NC = EF_JUDGE_NCLASS };
    const char *names[NC];
    for (int c = 0; c < NC; c++) names[c] = ef_judge_class_name(c);
    EfImage *imgs = ef_calloc((size_t)j->n + 1, sizeof *imgs);
    EfPlotCell *cells = ef_calloc((size_t)j->n + 1, sizeof *cells);
    char (*caps)[40] = ef_calloc((size_t)j->n + 1, sizeof *caps);
    int rc = imgs && cells && caps ? 0 : ef_error_set(EF_ERR_NOMEM, "eval: out of memory drawing the judge's figures");
    for (int real = 0; real < 2 && !rc; real++) {
        double norm[NC * NC];
        int any = 0;
        for (int c = 0; c < NC; c++) {
            double s = 0;
            for (int k = 0; k < NC; k++) s += j->counts[real][c * NC + k];
            for (int k = 0; k < NC; k++) norm[c * NC + k] = s > 0 ? j->counts[real][c * NC + k] / s : 0;
            any |= s > 0;
        }
        if (!any && real) break;
        char png[4096];
        snprintf(png, sizeof png, "%.4000s/judge_confusion%s.png", tmp, real ? "_real" : "");
        rc = ef_plot_matrix_png(png, real ? "the judge on the real frames (rows: share of each intended class)"
                                          : "the judge on the renders (rows: share of each intended class)",
                                NC, names, names, norm, 0, 1, "%.2f", "intended", "judged");
        int n = 0;
        for (int i = 0; i < j->n && !rc; i++) {
            const EfEvalVerdict *v = &j->v[i];
            if (v->real != real) continue;
            imgs[n] = (EfImage){.width = EF_JUDGE_SIZE, .height = EF_JUDGE_SIZE, .channels = 3, .type = EF_PIX_U8, .data = v->crop};
            snprintf(caps[n], sizeof caps[n], "%.20s %.2f", ef_judge_class_name(v->top), v->probs[v->top]);
            cells[n] = (EfPlotCell){.img = &imgs[n], .caption = caps[n], .row = v->intended, .mark = v->top == v->intended ? 1 : 2};
            n++;
        }
        snprintf(png, sizeof png, "%.4000s/judge_grid%s.png", tmp, real ? "_real" : "");
        if (!rc) rc = ef_plot_grid_png(png, real ? "real frames (apex and onset) by intended emotion: the judge's label and p"
                                                 : "renders of the synthesized apex and onset by intended emotion: the judge's label and p",
                                       NC, names, cells, n, 16);
    }
    free(imgs);
    free(cells);
    free(caps);
    return rc;
}

/* judge.tsv: one row per judged image. */
static void judge_tsv(Buf *b, const EfEvalResult *r)
{
    const EfEvalJudge *j = r->judge;
    bprintf(b, "row\tsequence\tframe\tkind\tface\tintended\tjudged\tp_intended\tp_judged");
    for (int c = 0; c < EF_JUDGE_NCLASS; c++) bprintf(b, "\tp_%s", ef_judge_class_name(c));
    bprintf(b, "\n");
    for (int i = 0; i < j->n; i++) {
        const EfEvalVerdict *v = &j->v[i];
        bprintf(b, "%s\t%s\t%d\t%s\t%s\t%s\t%s\t%.4f\t%.4f", r->seqs[v->row].id, r->seqs[v->row].seq, v->frame,
                v->real ? "real" : "render", v->face >= 0 ? j->face_names[v->face] : "own", ef_judge_class_name(v->intended),
                ef_judge_class_name(v->top), v->probs[v->intended], v->probs[v->top]);
        for (int c = 0; c < EF_JUDGE_NCLASS; c++) bprintf(b, "\t%.4f", v->probs[c]);
        bprintf(b, "\n");
    }
}

int ef_eval_write_report(const EfEvalResult *r, const char *dir)
{
    int rc = ef_eval_report_check(dir);
    if (rc) return rc;
    /* all-or-nothing (core/txn.h): staged in a unique folder beside dir, synced, swapped in */
    static const char *const owned[] = {"*.png", "index.html", "metrics.tsv", "judge.tsv", NULL};
    char p[4096];
    EfTxn *t = ef_txn_begin(dir, owned);
    if (!t) return ef_error_code();
    const char *tmp = ef_txn_dir(t);
    Buf html = {0}, tsv = {0}, jtsv = {0};
    const EfModelSet *ms = r->models;
    bprintf(&tsv, "id\temotion\tframes\trmse\tpearson\tsmooth_est\tsmooth_ext\tclass_synth\tclass_extracted\n");
    for (int i = 0; i < r->n_used; i++) {
        const EfEvalSeq *q = &r->seqs[i];
        bprintf(&tsv, "%s\t%s\t%d\t%.4f\t%.4f\t%.4f\t%.4f\t%s\t%s\n", q->id, ms->names[q->model], q->frames, q->rmse,
                q->pearson, q->smooth_est, q->smooth_ext, q->class_synth >= 0 ? ms->names[q->class_synth] : "-",
                q->class_ext >= 0 ? ms->names[q->class_ext] : "-");
    }
    html_tables(&html, r);
    if (r->judge) judge_tsv(&jtsv, r);
    if (html.oom || tsv.oom || jtsv.oom) {
        rc = ef_error_set(EF_ERR_NOMEM, "eval: out of memory writing the report");
        goto fail;
    }
    if ((rc = write_figures(r, tmp)) != 0) goto fail;
    if (r->judge && (rc = write_judge_figures(r->judge, tmp)) != 0) goto fail;
    snprintf(p, sizeof p, "%.4000s/judge.tsv", tmp);
    if (r->judge && (rc = ef_write_file_atomic(p, jtsv.s, jtsv.n)) != 0) goto fail;
    snprintf(p, sizeof p, "%.4000s/index.html", tmp);
    if ((rc = ef_write_file_atomic(p, html.s, html.n)) != 0) goto fail;
    snprintf(p, sizeof p, "%.4000s/metrics.tsv", tmp);
    if ((rc = ef_write_file_atomic(p, tsv.s, tsv.n)) != 0) goto fail;
    rc = ef_txn_commit(t);
    free(html.s);
    free(tsv.s);
    free(jtsv.s);
    return rc;
fail:
    ef_txn_abort(t);
    free(html.s);
    free(tsv.s);
    free(jtsv.s);
    return rc;
}
