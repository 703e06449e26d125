#include "synth/models.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/stats.h"

void ef_synth_modelset_free(EfSynthModelSet *s) { ef_modelset_free(s); }

EfSynthModelSet *ef_synth_modelset_read(const char *dir) { return ef_modelset_read(dir); }

int ef_synth_modelset_find(const EfSynthModelSet *s, const char *name) { return ef_modelset_find(s, name); }

double ef_synth_rmse(const double *x, int sx, const double *y, int sy, int n) { return ef_stats_rmse(x, sx, y, sy, n); }

double ef_synth_pearson(const double *x, int sx, const double *y, int sy, int n)
{
    return ef_stats_pearson(x, sx, y, sy, n);
}

double ef_synth_smoothness(const double *x, int sx, int n) { return ef_stats_smoothness(x, sx, n); }
