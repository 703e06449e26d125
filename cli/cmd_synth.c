/* emofap synth: placeholder until the module that provides it lands. */
#include <stdio.h>

#include "cli/cli.h"

int ef_cli_synth(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "emofap synth: not built yet in this version\n");
    return 1;
}
