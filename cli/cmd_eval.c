/* emofap eval: synthesis on held-out sequences (eval/eval.h): parse, run, print, report. */
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "eval/eval.h"

static const char k_about[] =
    "For every sequence of the split that has seq/<id>/obs.csv and a model for its emotion\n"
    "(MODELDIR/<emotion>.ssdbn): synthesizes its 12 FAPs from its own (E, A) trace and compares\n"
    "them with the extracted FAPs. Prints, per emotion and per FAP, the RMSE (FAPU) and the\n"
    "mean per-sequence Pearson correlation; the smoothness (mean squared second difference,\n"
    "FAPU^2) of the estimated and of the extracted FAPs; and the recognition rate of the\n"
    "synthesized FAP sequences classified by the emotion models on the FAP stream alone, next\n"
    "to the same rate for the extracted FAPs and for the (E, A) stream alone.\n";

static const char *const k_splits[] = {"test", "train", "all", NULL};

static int parse_method(const char *v, void *dest) { return ef_synth_method_parse(v, (EfSynthMethod *)dest); }

int ef_cli_eval(int argc, char **argv)
{
    const char *cmd = "eval", *report = NULL;
    EfEvalOpts o;
    ef_eval_opts_default(&o);
    int split = 0, seen_method = 0, seen_nbest = 0, seen_iters = 0, seen_online = 0;
    long nbest = o.synth.n_best, iters = o.synth.max_iters, online = -1;
    EfOpt opts[] = {
        EF_OPTION_CHOICE("--split", 0, &split, "S", k_splits, "test (default), train or all"),
        EF_OPTION_CUSTOM("--method", 0, &o.synth.method, "M", parse_method,
                         "synthesis method (default posterior; see emofap synth --help)"),
        EF_OPTION_INT("--nbest", 0, &nbest, "N", 1, 100000, "paths for --method nbest (default 10)"),
        EF_OPTION_INT("--iters", 0, &iters, "K", 0, 1000, "EM iterations (default 10)"),
        EF_OPTION_INT("--online", 0, &online, "LAG", 0, 100000,
                      "evaluate the causal fixed-lag estimator instead (see emofap synth\n"
                      "--help; 3 local mixture EM steps per frame)"),
        EF_OPTION_STRING("--report", 0, &report, "DIR",
                         "also write DIR/index.html with the tables, DIR/metrics.tsv, the\n"
                         "confusion matrix (confusion.png) and estimated vs extracted FAP curves\n"
                         "of one sequence per emotion (curves_<emotion>.png); DIR must not exist\n"
                         "or be empty"),
    };
    opts[1].seen = &seen_method;
    opts[2].seen = &seen_nbest;
    opts[3].seen = &seen_iters;
    opts[4].seen = &seen_online;
    const char *pos[2];
    EfOptList positional = {pos, 0, 2};
    const EfOptSpec spec = {.cmd = cmd, .usage = "CORPUS MODELDIR [options]", .about = k_about, .opts = opts,
                            .n_opts = (int)(sizeof opts / sizeof opts[0]), .positional = &positional, .pos_names = "CORPUS MODELDIR", .min_pos = 2,
                            .epilog = "Exit codes: 0 ok, 2 bad usage or bad input (message names the file), 1 internal error.\n"};
    int rc = ef_opt_parse(&spec, argc, argv);
    if (rc != EF_OPT_CONTINUE) return rc;
    if (seen_online && (seen_method || seen_nbest || seen_iters))
        return ef_cli_usage_error(cmd, "%s is for the offline estimator; --online uses its own fixed-lag posterior",
                                  seen_iters ? "--iters" : seen_nbest ? "--nbest" : "--method");
    if (report && ef_is_file(report)) return ef_cli_usage_error(cmd, "--report: '%s' is a file", report);
    o.split = k_splits[split];
    o.synth.n_best = (int)nbest;
    o.synth.max_iters = (int)iters;
    o.online_lag = (int)online;
    o.keep_curves = report != NULL;
    if (report && ef_eval_report_check(report) != 0) return ef_cli_fail(cmd);
    EfEvalResult *r = NULL;
    if (ef_eval_run(pos[0], pos[1], &o, &r) != 0) return ef_cli_fail(cmd);
    ef_eval_print(r, stdout);
    rc = 0;
    if (report) {
        if (ef_eval_write_report(r, report) != 0) {
            fflush(stdout);
            rc = ef_cli_fail(cmd);
        } else {
            printf("report: %s/index.html\n", report);
        }
    }
    ef_eval_result_free(r);
    return rc;
}
