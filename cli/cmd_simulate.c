/* emofap simulate: parse the options, call ef_trainer_sim_corpus (trainer/simulate.h, where
 * the model and its calibration live; sources in docs/simulate.md), print a summary. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/fsutil.h"
#include "trainer/simulate.h"

static void usage(FILE *fp)
{
    fprintf(fp,
            "usage: emofap simulate CORPUS [--subjects N] [--frames MIN:MAX] [--seed S] [--fps F]\n"
            "                              [--test-fraction X] [--force]\n"
            "\n"
            "Writes a SIMULATED corpus: N subjects x 6 emotions (happy surprise fear anger disgust\n"
            "sadness), each a neutral-to-apex sequence with obs.csv, trace.sim.csv and faps.fap.\n"
            "Happy is calibrated on real smiles (London pairs, single_face), the others on published\n"
            "FAP profiles (docs/simulate.md); use it to try training, scoring and synthesis\n"
            "without real data. No frames or landmarks are made.\n"
            "\n"
            "options:\n"
            "  --subjects N        number of simulated subjects (default 12, 1..1000)\n"
            "  --frames MIN:MAX    sequence length range in frames (default 30:50)\n"
            "  --seed S            random seed (default 1); the same seed gives the same corpus\n"
            "  --fps F             frame rate written to meta.txt (default 25)\n"
            "  --test-fraction X   share of subjects in the test split (default 0.25)\n"
            "  --force             write into an existing non-empty CORPUS folder\n");
}

int ef_cli_simulate(int argc, char **argv)
{
    const char *cmd = "simulate";
    const char *root = NULL;
    long subjects = 12, seed = 1, fmin = 30, fmax = 50;
    double fps = 25, test_fraction = 0.25;
    int force = 0;
    if (ef_cli_wants_help(argc, argv)) {
        usage(stdout);
        return 0;
    }
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--subjects")) {
            if (!ef_cli_parse_int(cmd, a, v, 1, 1000, &subjects)) return 2;
            i++;
        } else if (!strcmp(a, "--seed")) {
            if (!ef_cli_parse_int(cmd, a, v, 0, 2147483647L, &seed)) return 2;
            i++;
        } else if (!strcmp(a, "--fps")) {
            if (!ef_cli_parse_double(cmd, a, v, 1, 240, &fps)) return 2;
            i++;
        } else if (!strcmp(a, "--test-fraction")) {
            if (!ef_cli_parse_double(cmd, a, v, 0, 1, &test_fraction)) return 2;
            i++;
        } else if (!strcmp(a, "--frames")) {
            if (!v || sscanf(v, "%ld:%ld", &fmin, &fmax) != 2 || fmin < 2 || fmax < fmin || fmax > 100000)
                return ef_cli_usage_error(cmd, "--frames expects MIN:MAX with 2 <= MIN <= MAX, got '%s'", v ? v : "");
            i++;
        } else if (!strcmp(a, "--force")) {
            force = 1;
        } else if (a[0] == '-') {
            return ef_cli_usage_error(cmd, "unknown option '%s'", a);
        } else if (!root) {
            root = a;
        } else {
            return ef_cli_usage_error(cmd, "unexpected argument '%s'", a);
        }
    }
    if (!root) return ef_cli_usage_error(cmd, "missing CORPUS folder");
    if (ef_is_dir(root) && !force) {
        char **names = NULL;
        int n = 0, nd = 0;
        char **dirs = NULL;
        ef_list_dir(root, NULL, &names, &n);
        ef_list_subdirs(root, &dirs, &nd);
        ef_free_names(names, n);
        ef_free_names(dirs, nd);
        if (n + nd > 0) return ef_cli_usage_error(cmd, "%s exists and is not empty (use --force to add to it)", root);
    }
    EfSimParams prm;
    ef_trainer_sim_defaults(&prm);
    prm.subjects = (int)subjects;
    prm.seed = seed;
    prm.frames_min = (int)fmin;
    prm.frames_max = (int)fmax;
    prm.fps = fps;
    prm.test_fraction = test_fraction;
    int nseq = 0, ntest = 0;
    if (ef_trainer_sim_corpus(root, &prm, &nseq, &ntest) != 0) return ef_cli_fail(cmd);
    printf("simulated %d sequences (%ld subjects x 6 emotions; %d in the test split) in %s\n", nseq, subjects, ntest,
           root);
    return 0;
}
