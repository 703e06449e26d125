/* emofap cli: subcommand entry points and shared helpers.
 * Each subcommand is int ef_cli_<name>(int argc, char **argv) with argv[0] = the subcommand
 * name; it returns the process exit code (0 ok, 2 usage/input error, 1 internal error). */
#ifndef EF_CLI_H
#define EF_CLI_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

int ef_cli_import(int argc, char **argv);
int ef_cli_info(int argc, char **argv);
int ef_cli_train(int argc, char **argv);
int ef_cli_score(int argc, char **argv);
int ef_cli_train_tracker(int argc, char **argv);
int ef_cli_track(int argc, char **argv);
/* track --adapt on the sequences ids of c with the model file and EfAdaptParams' prior and
 * horizon (prior < 0 / horizon < 0: the defaults; cmd_track_adapt.c); exit code. */
struct EfCorpus;
int ef_cli_track_adapt(const struct EfCorpus *c, const char **ids, int n_ids, const char *model, int use_dlib,
                       double prior, int horizon);
int ef_cli_detect(int argc, char **argv);
int ef_cli_fapgen(int argc, char **argv);
int ef_cli_fapmap(int argc, char **argv);
int ef_cli_synth(int argc, char **argv);
int ef_cli_render(int argc, char **argv);
int ef_cli_eval(int argc, char **argv);
int ef_cli_judge(int argc, char **argv);
int ef_cli_gui(int argc, char **argv);
int ef_cli_agree(int argc, char **argv);
int ef_cli_simulate(int argc, char **argv);

/* Prints "emofap <cmd>: <message>" for the current error to stderr and returns its exit code. */
int ef_cli_fail(const char *cmd);
/* Prints "emofap <cmd>: <formatted message>" and "Try 'emofap <cmd> --help'." and returns 2. */
int ef_cli_usage_error(const char *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The tracker options detect and track share: the --backend choices ("asm", "dlib"; NULL-
 * terminated), the help note of a binary built without dlib, the default --model (model
 * itself, else the data folder's EF_DATA_TRACKER_MODEL written into buf), and the check that
 * --backend dlib can run (0, or the usage error printed and 2). */
extern const char *const ef_cli_backends[];
#ifdef EF_HAVE_DLIB
#define EF_CLI_NO_DLIB_NOTE ""
#else
#define EF_CLI_NO_DLIB_NOTE " (not built in this binary)"
#endif
const char *ef_cli_tracker_model(const char *model, char *buf, size_t cap);
int ef_cli_check_dlib(const char *cmd, int use_dlib);

/* The trace options agree and fapgen share, filling an EfRatersOptions (raters/raters.h):
 * --lag auto|none|face|raters|SECONDS, --fuse mean|ewe|dba, --measure pearson|mi.
 * EF_CLI_RATERS_OPTIONS(o, lag_help, fuse_help) expands to their three option-table entries
 * (cli/opt.h), o an EfRatersOptions *. The parsers take that pointer as dest. */
int ef_cli_parse_lag(const char *v, void *dest);
int ef_cli_parse_fuse(const char *v, void *dest);
int ef_cli_parse_measure(const char *v, void *dest);
#define EF_CLI_RATERS_OPTIONS(o, lag_help, fuse_help)                              \
    EF_OPTION_CUSTOM("--lag", 0, (o), "L", ef_cli_parse_lag, lag_help),            \
    EF_OPTION_CUSTOM("--fuse", 0, (o), "F", ef_cli_parse_fuse, fuse_help),         \
    EF_OPTION_CUSTOM("--measure", 0, (o), "M", ef_cli_parse_measure,               \
                     "how the lag is found: pearson (correlation, default) or mi\n" \
                     "(mutual information)")

/* The project's data folder (default models, sample traces, the sample clip): a thin wrapper
 * of ef_data_dir() (core/datadir.h: $EMOFAP_DATA, then P/share/emofap next to the installed
 * binary, then the source tree's sample_data). Static storage. */
const char *ef_cli_sample_data_dir(void);

#ifdef __cplusplus
}
#endif
#endif
