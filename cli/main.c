/* emofap: the command-line entry point; git-style subcommands. */
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"

#ifndef EMOFAP_VERSION
#define EMOFAP_VERSION "0.0.0"
#endif

typedef struct {
    const char *name;
    int (*fn)(int, char **);
    const char *summary;
} Command;

static const Command k_commands[] = {
    {"import", ef_cli_import, "import CK+ trees, videos, image folders, .tem landmarks"},
    {"info", ef_cli_info, "describe a corpus: sequences, frames, what each has"},
    {"train-tracker", ef_cli_train_tracker, "train the ASM landmark tracker from annotated images"},
    {"detect", ef_cli_detect, "find the 68 landmarks in single images"},
    {"track", ef_cli_track, "track landmarks through a corpus' sequences"},
    {"fapgen", ef_cli_fapgen, "landmarks -> the 12 MPEG-4 FAPs (faps.fap) and obs.csv"},
    {"fapmap", ef_cli_fapmap, "learn the FAP -> 68-point mapping used for rendering"},
    {"train", ef_cli_train, "train one SS_DBN per emotion"},
    {"score", ef_cli_score, "score observation files under SS_DBN models; confusion matrix"},
    {"synth", ef_cli_synth, "synthesize FAPs from an (E, A) curve"},
    {"render", ef_cli_render, "animate a face image with a FAP file"},
    {"eval", ef_cli_eval, "evaluate synthesis on held-out sequences (RMSE, correlation, report)"},
    {"simulate", ef_cli_simulate, "write a simulated corpus (obs, traces, FAPs) to try the pipeline"},
    {"agree", ef_cli_agree, "inter-rater agreement of traces (Pearson, CCC, ICC)"},
    {"gui", ef_cli_gui, "open the annotator workstation"},
};

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: emofap <command> [options]   (emofap <command> --help for each)\n"
            "\n"
            "Emotion-driven MPEG-4 facial animation from annotated face video.\n"
            "\n"
            "commands:\n");
    for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++)
        fprintf(fp, "  %-14s %s\n", k_commands[i].name, k_commands[i].summary);
    fprintf(fp,
            "\n"
            "options:\n"
            "  -h, --help     this help\n"
            "  --version      print the version\n"
            "\n"
            "Exit codes: 0 ok, 2 bad usage or bad input, 1 internal error.\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "help")) {
        if (argc >= 3 && strcmp(argv[1], "help") == 0) {
            char *sub[] = {argv[2], "--help", NULL};
            for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++)
                if (!strcmp(argv[2], k_commands[i].name)) return k_commands[i].fn(2, sub);
        }
        usage(stdout);
        return 0;
    }
    if (!strcmp(argv[1], "--version")) {
        printf("emofap %s\n", EMOFAP_VERSION);
        return 0;
    }
    for (size_t i = 0; i < sizeof k_commands / sizeof k_commands[0]; i++)
        if (!strcmp(argv[1], k_commands[i].name)) return k_commands[i].fn(argc - 1, argv + 1);
    fprintf(stderr, "emofap: '%s' is not a command. See 'emofap --help'.\n", argv[1]);
    return 2;
}
