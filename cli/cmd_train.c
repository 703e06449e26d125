/* emofap train: placeholder until the module that provides it lands. */
#include <stdio.h>

#include "cli/cli.h"

int ef_cli_train(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "emofap train: not built yet in this version\n");
    return 1;
}
