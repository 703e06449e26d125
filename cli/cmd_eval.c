/* emofap eval: synthesis on held-out sequences. For every sequence of the split, its FAPs are
 * synthesized from its own (E, A) trace with its emotion's model and compared with the
 * extracted FAPs (seq/<id>/obs.csv): RMSE and Pearson correlation per emotion and per FAP,
 * smoothness, and the recognition rate of the synthesized sequences classified by the
 * emotion models on the FAP stream alone (the automatic counterpart of the paper's Table II). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"
#include "cli/plot.h"
#include "core/alloc.h"
#include "core/corpus.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "core/obs.h"
#include "synth/models.h"
#include "synth/synth.h"

static const char *k_cmd = "eval";

#define NF EF_OBS_NFAP

static void help(void)
{
    printf("usage: emofap eval CORPUS MODELDIR [--split test|train|all] [--method nbest|posterior|mlpg]\n"
           "                   [--nbest N] [--iters K] [--online LAG] [--report DIR]\n"
           "\n"
           "For every sequence of the split that has seq/<id>/obs.csv and a model for its emotion\n"
           "(MODELDIR/<emotion>.ssdbn): synthesizes its 12 FAPs from its own (E, A) trace and compares\n"
           "them with the extracted FAPs. Prints, per emotion and per FAP, the RMSE (FAPU) and the\n"
           "mean per-sequence Pearson correlation; the smoothness (mean squared second difference,\n"
           "FAPU^2) of the estimated and of the extracted FAPs; and the recognition rate of the\n"
           "synthesized FAP sequences classified by the emotion models on the FAP stream alone, next\n"
           "to the same rate for the extracted FAPs and for the (E, A) stream alone.\n"
           "\n"
           "options:\n"
           "  --split S       test (default), train or all\n"
           "  --method M      synthesis method (default posterior; see emofap synth --help)\n"
           "  --nbest N       paths for --method nbest (default 10)\n"
           "  --iters K       EM iterations (default 10)\n"
           "  --online LAG    evaluate the causal fixed-lag estimator instead (see emofap synth\n"
           "                  --help; 3 local mixture EM steps per frame)\n"
           "  --report DIR    also write DIR/index.html with the tables, DIR/metrics.tsv, the\n"
           "                  confusion matrix (confusion.png) and estimated vs extracted FAP curves\n"
           "                  of one sequence per emotion (curves_<emotion>.png); DIR must not exist\n"
           "                  or be empty\n"
           "  -h, --help      this help\n"
           "\n"
           "Exit codes: 0 ok, 2 bad usage or bad input (message names the file), 1 internal error.\n");
}

typedef struct {
    int n_seq;
    long frames;
    double sse[NF];     /* pooled squared error per FAP */
    double rsum[NF];    /* sum of per-sequence Pearson r */
    int rn[NF];
    double smooth_est, smooth_ext; /* sums over sequences of the mean over FAPs */
    int smooth_n;
} Acc;

static void acc_add(Acc *a, const double *est, const double *ext, int T)
{
    a->n_seq++;
    a->frames += T;
    double se = 0, sx = 0;
    int ns = 0;
    for (int k = 0; k < NF; k++) {
        const double r = ef_synth_rmse(est + k, NF, ext + k, EF_OBS_DIM, T);
        a->sse[k] += r * r * T;
        const double p = ef_synth_pearson(est + k, NF, ext + k, EF_OBS_DIM, T);
        if (!isnan(p)) {
            a->rsum[k] += p;
            a->rn[k]++;
        }
        const double s1 = ef_synth_smoothness(est + k, NF, T), s2 = ef_synth_smoothness(ext + k, EF_OBS_DIM, T);
        if (!isnan(s1) && !isnan(s2)) {
            se += s1;
            sx += s2;
            ns++;
        }
    }
    if (ns) {
        a->smooth_est += se / ns;
        a->smooth_ext += sx / ns;
        a->smooth_n++;
    }
}

static double acc_rmse(const Acc *a, int k) /* k < 0: over all FAPs */
{
    if (a->frames == 0) return NAN;
    if (k >= 0) return sqrt(a->sse[k] / a->frames);
    double s = 0;
    for (int i = 0; i < NF; i++) s += a->sse[i];
    return sqrt(s / (a->frames * (double)NF));
}

static double acc_r(const Acc *a, int k)
{
    if (k >= 0) return a->rn[k] ? a->rsum[k] / a->rn[k] : NAN;
    double s = 0;
    int n = 0;
    for (int i = 0; i < NF; i++) {
        s += a->rsum[i];
        n += a->rn[i];
    }
    return n ? s / n : NAN;
}

/* FAP-stream-only classification of a static FAP sequence (deltas appended per model). */
static int classify_v(const EfSynthModelSet *ms, const double *v, int stride, int T, double *work)
{
    int best = -1;
    double bl = -INFINITY;
    for (int i = 0; i < ms->n; i++) {
        const EfSsdbn *m = ms->models[i];
        double *st = work;                      /* T x 12 contiguous */
        double *xv = work + (size_t)T * NF;     /* T x 36 */
        for (int t = 0; t < T; t++) memcpy(st + (size_t)t * NF, v + (size_t)t * stride, NF * sizeof(double));
        const double *x = st;
        if (ef_ssdbn_deltas(m)) {
            ef_ssdbn_append_deltas(st, T, NF, xv);
            x = xv;
        }
        double lp;
        if (ef_ssdbn_loglik(m, NULL, x, T, EF_SSDBN_USE_V, &lp) != 0 || !isfinite(lp)) {
            ef_error_clear();
            continue;
        }
        if (lp > bl) {
            bl = lp;
            best = i;
        }
    }
    return best;
}

/* The causal fixed-lag estimate of a whole sequence (3 local EM steps per frame). */
static int online_estimate(const EfSsdbn *m, int lag, const double *ea, int T, double *est)
{
    EfSynthOnline *on = ef_synth_online_new(m, lag, 3);
    if (!on) return ef_error_code() ? ef_error_code() : EF_ERR_NOMEM;
    int f, r = 0;
    double v[NF];
    for (int t = 0; t < T && r >= 0; t++) {
        r = ef_synth_online_push(on, ea + 2 * t, v, &f);
        if (r == 1) memcpy(est + (size_t)f * NF, v, sizeof v);
    }
    while (r >= 0 && (r = ef_synth_online_flush(on, v, &f)) == 1) memcpy(est + (size_t)f * NF, v, sizeof v);
    ef_synth_online_free(on);
    return r < 0 ? r : 0;
}

static void fmt_num(char *buf, size_t n, double v, const char *fmt)
{
    if (isnan(v)) snprintf(buf, n, "-");
    else snprintf(buf, n, fmt, v);
}

static int write_text(const char *path, const char *text)
{
    return ef_write_file_atomic(path, text, strlen(text));
}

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

int ef_cli_eval(int argc, char **argv)
{
    if (ef_cli_wants_help(argc, argv)) {
        help();
        return 0;
    }
    const char *root = NULL, *mdir = NULL, *split = "test", *report = NULL;
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    long online = -1;
    const char *offline_opt = NULL; /* --method/--nbest/--iters: meaningless with --online */
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--split") || !strcmp(a, "--method") || !strcmp(a, "--nbest") || !strcmp(a, "--iters") ||
            !strcmp(a, "--report") || !strcmp(a, "--online")) {
            if (!v) return ef_cli_usage_error(k_cmd, "%s needs a value", a);
            i++;
            long n;
            if (!strcmp(a, "--method") || !strcmp(a, "--nbest") || !strcmp(a, "--iters")) offline_opt = a;
            if (!strcmp(a, "--split")) {
                if (strcmp(v, "test") && strcmp(v, "train") && strcmp(v, "all"))
                    return ef_cli_usage_error(k_cmd, "--split expects test, train or all, got '%s'", v);
                split = v;
            } else if (!strcmp(a, "--method")) {
                if (ef_synth_method_parse(v, &o.method)) return ef_cli_usage_error(k_cmd, "--method: %s", ef_error_message());
            } else if (!strcmp(a, "--nbest")) {
                if (!ef_cli_parse_int(k_cmd, a, v, 1, 100000, &n)) return 2;
                o.n_best = (int)n;
            } else if (!strcmp(a, "--iters")) {
                if (!ef_cli_parse_int(k_cmd, a, v, 0, 1000, &n)) return 2;
                o.max_iters = (int)n;
            } else if (!strcmp(a, "--online")) {
                if (!ef_cli_parse_int(k_cmd, a, v, 0, 100000, &online)) return 2;
            } else {
                report = v;
            }
        } else if (a[0] == '-' && a[1]) {
            return ef_cli_usage_error(k_cmd, "unknown option '%s'", a);
        } else if (!root) {
            root = a;
        } else if (!mdir) {
            mdir = a;
        } else {
            return ef_cli_usage_error(k_cmd, "unexpected argument '%s'", a);
        }
    }
    if (!root) return ef_cli_usage_error(k_cmd, "missing CORPUS");
    if (!mdir) return ef_cli_usage_error(k_cmd, "missing MODELDIR");
    if (online >= 0 && offline_opt)
        return ef_cli_usage_error(k_cmd, "%s is for the offline estimator; --online uses its own fixed-lag posterior",
                                  offline_opt);
    if (report && ef_is_file(report)) return ef_cli_usage_error(k_cmd, "--report: '%s' is a file", report);

    int exit_code = 0, made_dir = 0;
    EfCorpus *c = NULL;
    EfSynthModelSet *ms = NULL;
    Acc *acc = NULL;       /* per model + 1 (all) */
    double *conf = NULL, *conf_ext = NULL, *conf_e = NULL;
    int *example = NULL;   /* per model: index of the sequence plotted */
    EfObs *ob = NULL;
    double *ea = NULL, *est = NULL, *work = NULL;
    char tmp[4096] = "";
    Buf html = {0}, tsv = {0};
    EfSynthWork *work_ws = NULL;
    int n_used = 0, n_skip = 0;

    work_ws = ef_synth_work_new();
    if (!work_ws) goto fail;
    c = ef_corpus_open(root);
    if (!c) goto fail;
    ms = ef_synth_modelset_read(mdir);
    if (!ms) goto fail;
    const int NM = ms->n;
    for (int i = 0; i < NM; i++)
        if (ef_synth_static_dim(ms->models[i]) != NF) {
            ef_error_set(EF_ERR_FORMAT, "%s/%s.ssdbn: the v stream has %d FAPs, expected %d", mdir, ms->names[i],
                         ef_synth_static_dim(ms->models[i]), NF);
            goto fail;
        }
    acc = ef_calloc((size_t)NM + 1, sizeof *acc);
    conf = ef_calloc((size_t)NM * NM, sizeof *conf);
    conf_ext = ef_calloc((size_t)NM * NM, sizeof *conf_ext);
    conf_e = ef_calloc((size_t)NM * NM, sizeof *conf_e);
    example = ef_malloc_array((size_t)NM, sizeof *example);
    if (!acc || !conf || !conf_ext || !conf_e || !example) goto fail;
    for (int i = 0; i < NM; i++) example[i] = -1;
    if (report) {
        if (ef_is_dir(report)) {
            char **names = NULL;
            int n = 0;
            if (ef_list_dir(report, NULL, &names, &n) != 0) goto fail;
            ef_free_names(names, n);
            if (n > 0) {
                ef_error_set(EF_ERR_USAGE, "%s: the report folder exists and is not empty", report);
                goto fail;
            }
        }
        const int n = snprintf(tmp, sizeof tmp, "%.4000s.partial-%ld", report, (long)getpid());
        if (n < 0 || (size_t)n >= sizeof tmp || ef_mkdirs(tmp) != 0) {
            tmp[0] = '\0';
            goto fail;
        }
        made_dir = 1;
        bprintf(&tsv, "id\temotion\tframes\trmse\tpearson\tsmooth_est\tsmooth_ext\tclass_synth\tclass_extracted\n");
    }

    const int ns = ef_corpus_count(c);
    ef_progress_begin("eval", ns);
    for (int si = 0; si < ns; si++) {
        const EfCorpusSeq *s = ef_corpus_seq(c, si);
        ef_progress_step(si + 1);
        if (strcmp(split, "all") && strcmp(s->split, split)) continue;
        const int mi = ef_synth_modelset_find(ms, s->emotion);
        char path[4096];
        if (ef_corpus_seq_path(c, s->id, "obs.csv", path, sizeof path) != 0) goto fail;
        if (mi < 0 || !ef_is_file(path)) {
            ef_log_warn("%s: skipped: %s", s->id, mi < 0 ? "no model for its emotion" : "no obs.csv");
            n_skip++;
            continue;
        }
        ef_obs_free(ob);
        ob = NULL;
        if (ef_obs_read(path, &ob) != 0) goto fail;
        const int T = ob->n;
        free(ea);
        free(est);
        free(work);
        ea = ef_malloc_array((size_t)T * 2, sizeof *ea);
        est = ef_malloc_array((size_t)T * NF, sizeof *est);
        work = ef_malloc_array((size_t)T * 4 * NF, sizeof *work);
        if (!ea || !est || !work) goto fail;
        for (int t = 0; t < T; t++) {
            ea[2 * t] = ob->x[(size_t)t * EF_OBS_DIM];
            ea[2 * t + 1] = ob->x[(size_t)t * EF_OBS_DIM + 1];
        }
        if (online >= 0 ? online_estimate(ms->models[mi], (int)online, ea, T, est) != 0
                        : ef_synth_estimate_ws(work_ws, ms->models[mi], ea, T, &o, est, NULL, NULL) != 0) {
            ef_log_warn("%s: skipped: %s", s->id, ef_error_message());
            ef_error_clear();
            n_skip++;
            continue;
        }
        const double *ext = ob->x + 2;
        acc_add(&acc[mi], est, ext, T);
        acc_add(&acc[NM], est, ext, T);
        const int cs = classify_v(ms, est, NF, T, work);
        const int cx = classify_v(ms, ext, EF_OBS_DIM, T, work);
        const int ce = ef_synth_pick_model((const EfSsdbn *const *)ms->models, NM, ea, T, NULL);
        if (ce < 0) ef_error_clear();
        if (cs >= 0) conf[mi * NM + cs] += 1;
        if (cx >= 0) conf_ext[mi * NM + cx] += 1;
        if (ce >= 0) conf_e[mi * NM + ce] += 1;
        n_used++;
        if (report) {
            double rm = 0, pr = 0, s1 = 0, s2 = 0;
            int pn = 0;
            for (int k = 0; k < NF; k++) {
                const double r = ef_synth_rmse(est + k, NF, ext + k, EF_OBS_DIM, T);
                rm += r * r;
                const double p = ef_synth_pearson(est + k, NF, ext + k, EF_OBS_DIM, T);
                if (!isnan(p)) pr += p, pn++;
                const double a1 = ef_synth_smoothness(est + k, NF, T), a2 = ef_synth_smoothness(ext + k, EF_OBS_DIM, T);
                s1 += isnan(a1) ? 0 : a1 / NF;
                s2 += isnan(a2) ? 0 : a2 / NF;
            }
            bprintf(&tsv, "%s\t%s\t%d\t%.4f\t%.4f\t%.4f\t%.4f\t%s\t%s\n", s->id, s->emotion, T, sqrt(rm / NF),
                    pn ? pr / pn : NAN, s1, s2, cs >= 0 ? ms->names[cs] : "-", cx >= 0 ? ms->names[cx] : "-");
            if (example[mi] < 0) {
                example[mi] = si;
                /* curves of this sequence: one panel per FAP */
                EfPlotPanel panels[NF];
                EfPlotSeries series[2 * NF];
                double *cols = ef_malloc_array((size_t)2 * NF * T, sizeof *cols);
                if (!cols) goto fail;
                char titles[NF][200];
                for (int k = 0; k < NF; k++) {
                    double *ye = cols + (size_t)(2 * k) * T, *yx = cols + (size_t)(2 * k + 1) * T;
                    for (int t = 0; t < T; t++) {
                        ye[t] = est[(size_t)t * NF + k];
                        yx[t] = ext[(size_t)t * EF_OBS_DIM + k];
                    }
                    /* the legend (first panel only) sits top-left: leave headroom above the data
                     * so it never hides a curve */
                    double lo = INFINITY, hi = -INFINITY;
                    for (int t = 0; t < T; t++) {
                        lo = fmin(lo, fmin(ye[t], yx[t]));
                        hi = fmax(hi, fmax(ye[t], yx[t]));
                    }
                    if (!(hi - lo >= 1)) lo -= 0.5, hi += 0.5;
                    const double span = hi - lo;
                    series[2 * k] = (EfPlotSeries){NULL, ye, T, 0.85, 0.1, 0.1, k == 0 ? "estimated" : NULL, 0};
                    series[2 * k + 1] = (EfPlotSeries){NULL, yx, T, 0.1, 0.3, 0.9, k == 0 ? "extracted" : NULL, 1};
                    snprintf(titles[k], sizeof titles[k], "%s (%s): FAP %d", s->id, s->emotion, ef_obs_fap_ids[k]);
                    panels[k] = (EfPlotPanel){titles[k], k == NF - 1 ? "frame" : NULL, "FAPU", lo - 0.05 * span,
                                              hi + (k == 0 ? 0.45 : 0.05) * span, series + 2 * k, 2};
                }
                char png[4096];
                snprintf(png, sizeof png, "%.3900s/curves_%.60s.png", tmp, ms->names[mi]);
                const int rc = ef_plot_lines_png(png, 720, 130, panels, NF);
                free(cols);
                if (rc) goto fail;
            }
        }
    }
    ef_progress_end();
    if (n_used == 0) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no sequence of split '%s' has obs.csv and a model in %s", root, split, mdir);
        goto fail;
    }

    /* ---- tables on stdout (and in the report) */
    double correct = 0, correct_ext = 0, correct_e = 0;
    for (int i = 0; i < NM; i++) {
        correct += conf[i * NM + i];
        correct_ext += conf_ext[i * NM + i];
        correct_e += conf_e[i * NM + i];
    }
    if (online >= 0)
        printf("eval: %d sequence(s) of split '%s' (%d skipped), online, lag %ld frames\n", n_used, split, n_skip, online);
    else
        printf("eval: %d sequence(s) of split '%s' (%d skipped), method %s, %d iteration(s) max\n", n_used, split,
               n_skip, ef_synth_method_name(o.method), o.max_iters);
    printf("%-10s %4s %7s %10s %8s %12s %12s\n", "emotion", "seqs", "frames", "RMSE FAPU", "mean r", "smooth est",
           "smooth extr");
    if (report) {
        bprintf(&html, "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>emofap eval</title>\n"
                       "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;margin:1em 0}"
                       "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}"
                       "td:first-child{text-align:left}</style></head><body>\n");
        bprintf(&html, "<h1>emofap eval</h1>\n<p>Corpus <code>");
        bputs_html(&html, root);
        bprintf(&html, "</code>, models <code>");
        bputs_html(&html, mdir);
        bprintf(&html, "</code>, split <b>%s</b>: %d sequence(s) (%d skipped); method <b>%s</b>, at most %d EM "
                       "iteration(s).</p>\n",
                split, n_used, n_skip, online >= 0 ? "online (fixed lag)" : ef_synth_method_name(o.method),
                online >= 0 ? 0 : o.max_iters);
        bprintf(&html, "<h2>Per emotion</h2>\n<table><tr><th>emotion</th><th>sequences</th><th>frames</th>"
                       "<th>RMSE (FAPU)</th><th>mean Pearson r</th><th>smoothness estimated</th>"
                       "<th>smoothness extracted</th></tr>\n");
    }
    for (int i = 0; i <= NM; i++) {
        const Acc *a = &acc[i];
        if (a->n_seq == 0) continue;
        const char *name = i < NM ? ms->names[i] : "all";
        char r1[32], r2[32], s1[32], s2[32];
        fmt_num(r1, sizeof r1, acc_rmse(a, -1), "%.2f");
        fmt_num(r2, sizeof r2, acc_r(a, -1), "%.3f");
        fmt_num(s1, sizeof s1, a->smooth_n ? a->smooth_est / a->smooth_n : NAN, "%.3f");
        fmt_num(s2, sizeof s2, a->smooth_n ? a->smooth_ext / a->smooth_n : NAN, "%.3f");
        printf("%-10s %4d %7ld %10s %8s %12s %12s\n", name, a->n_seq, a->frames, r1, r2, s1, s2);
        if (report)
            bprintf(&html, "<tr><td>%s</td><td>%d</td><td>%ld</td><td>%s</td><td>%s</td><td>%s</td><td>%s</td></tr>\n",
                    name, a->n_seq, a->frames, r1, r2, s1, s2);
    }
    printf("\n%-6s %10s %8s   (all emotions)\n", "FAP", "RMSE FAPU", "mean r");
    if (report)
        bprintf(&html, "</table>\n<h2>Per FAP (all emotions)</h2>\n<table><tr><th>FAP</th><th>RMSE (FAPU)</th>"
                       "<th>mean Pearson r</th></tr>\n");
    for (int k = 0; k < NF; k++) {
        char r1[32], r2[32];
        fmt_num(r1, sizeof r1, acc_rmse(&acc[NM], k), "%.2f");
        fmt_num(r2, sizeof r2, acc_r(&acc[NM], k), "%.3f");
        printf("%-6d %10s %8s\n", ef_obs_fap_ids[k], r1, r2);
        if (report) bprintf(&html, "<tr><td>%d</td><td>%s</td><td>%s</td></tr>\n", ef_obs_fap_ids[k], r1, r2);
    }
    if (report) {
        /* the full emotion x FAP breakdown */
        for (int pass = 0; pass < 2; pass++) {
            bprintf(&html, "</table>\n<h2>%s per emotion and FAP</h2>\n<table><tr><th>emotion</th>",
                    pass ? "Mean Pearson r" : "RMSE (FAPU)");
            for (int k = 0; k < NF; k++) bprintf(&html, "<th>FAP %d</th>", ef_obs_fap_ids[k]);
            bprintf(&html, "</tr>\n");
            for (int i = 0; i < NM; i++) {
                if (acc[i].n_seq == 0) continue;
                bprintf(&html, "<tr><td>%s</td>", ms->names[i]);
                for (int k = 0; k < NF; k++) {
                    char v[32];
                    fmt_num(v, sizeof v, pass ? acc_r(&acc[i], k) : acc_rmse(&acc[i], k), pass ? "%.3f" : "%.2f");
                    bprintf(&html, "<td>%s</td>", v);
                }
                bprintf(&html, "</tr>\n");
            }
        }
    }
    printf("\nrecognition on the FAP stream alone: synthesized %.1f%% (%d/%d), extracted %.1f%%; "
           "on the (E, A) stream alone: %.1f%%\n",
           100.0 * correct / n_used, (int)correct, n_used, 100.0 * correct_ext / n_used, 100.0 * correct_e / n_used);
    printf("confusion (rows: true emotion, columns: class of the synthesized FAPs)\n%-10s", "");
    for (int j = 0; j < NM; j++) printf(" %8.8s", ms->names[j]);
    printf("\n");
    for (int i = 0; i < NM; i++) {
        printf("%-10s", ms->names[i]);
        for (int j = 0; j < NM; j++) printf(" %8d", (int)conf[i * NM + j]);
        printf("\n");
    }
    if (report) {
        bprintf(&html, "</table>\n<h2>Recognition of the synthesized FAP sequences</h2>\n<p>Each sequence's "
                       "synthesized FAPs classified by the emotion models on the FAP stream alone: <b>%.1f%%</b> "
                       "(%d/%d); the extracted FAPs: %.1f%%; the (E, A) stream alone: %.1f%%.</p>\n"
                       "<img src=\"confusion.png\" alt=\"confusion matrix\">\n",
                100.0 * correct / n_used, (int)correct, n_used, 100.0 * correct_ext / n_used,
                100.0 * correct_e / n_used);
        /* row-normalised confusion for the figure */
        double *norm = ef_malloc_array((size_t)NM * NM, sizeof *norm);
        if (!norm) goto fail;
        for (int i = 0; i < NM; i++) {
            double s = 0;
            for (int j = 0; j < NM; j++) s += conf[i * NM + j];
            for (int j = 0; j < NM; j++) norm[i * NM + j] = s > 0 ? conf[i * NM + j] / s : 0;
        }
        char png[4096];
        snprintf(png, sizeof png, "%.4000s/confusion.png", tmp);
        const int rc = ef_plot_matrix_png(png, "synthesized FAPs classified on the FAP stream", NM,
                                          (const char *const *)ms->names, (const char *const *)ms->names, norm, 0, 1,
                                          "%.2f", "true emotion", "recognised");
        free(norm);
        if (rc) goto fail;
        bprintf(&html, "<h2>Estimated vs extracted FAPs</h2>\n");
        for (int i = 0; i < NM; i++)
            if (example[i] >= 0)
                bprintf(&html, "<h3>%s: %s</h3>\n<img src=\"curves_%s.png\" alt=\"FAP curves\">\n", ms->names[i],
                        ef_corpus_seq(c, example[i])->id, ms->names[i]);
        bprintf(&html, "<p>Per-sequence figures: <a href=\"metrics.tsv\">metrics.tsv</a>. Smoothness is the mean "
                       "squared second difference in FAPU<sup>2</sup>, averaged over the 12 FAPs.</p>\n</body></html>\n");
        if (html.oom || tsv.oom) {
            ef_error_set(EF_ERR_NOMEM, "eval: out of memory writing the report");
            goto fail;
        }
        char p[4096];
        snprintf(p, sizeof p, "%.4000s/index.html", tmp);
        if (write_text(p, html.s) != 0) goto fail;
        snprintf(p, sizeof p, "%.4000s/metrics.tsv", tmp);
        if (write_text(p, tsv.s) != 0) goto fail;
        if (ef_is_dir(report) && rmdir(report) != 0) {
            ef_error_set(EF_ERR_IO, "%s: cannot replace the empty report folder", report);
            goto fail;
        }
        if (rename(tmp, report) != 0) {
            ef_error_set(EF_ERR_IO, "%s: cannot rename the finished report into place", report);
            goto fail;
        }
        made_dir = 0;
        printf("report: %s/index.html\n", report);
    }
    goto done;
fail:
    ef_progress_end();
    exit_code = ef_cli_fail(k_cmd);
    if (made_dir) ef_remove_tree(tmp);
done:
    ef_synth_work_free(work_ws);
    free(html.s);
    free(tsv.s);
    ef_obs_free(ob);
    free(ea);
    free(est);
    free(work);
    free(acc);
    free(conf);
    free(conf_ext);
    free(conf_e);
    free(example);
    ef_synth_modelset_free(ms);
    ef_corpus_free(c);
    return exit_code;
}
