/* emofap synth: a folder of emotion models (MODELDIR/<emotion>.ssdbn, as `emofap train`
 * writes them) and the evaluation metrics — aliases of the one implementation each:
 * trainer/modelset.h (one model-naming rule) and core/stats.h. */
#ifndef EF_SYNTH_MODELS_H
#define EF_SYNTH_MODELS_H

#include "trainer/modelset.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef EfModelSet EfSynthModelSet; /* names: the naming rule of trainer/modelset.h */

/* Reads every *.ssdbn file of dir. NULL with EF_ERR_NOTFOUND (no folder / no model in it)
 * or the reader's error (naming file:line). Caller frees with ef_synth_modelset_free. */
EfSynthModelSet *ef_synth_modelset_read(const char *dir);
void ef_synth_modelset_free(EfSynthModelSet *s);
/* Index of the model named name, or -1. */
int ef_synth_modelset_find(const EfSynthModelSet *s, const char *name);

/* ---- metrics: ef_stats_rmse / ef_stats_pearson / ef_stats_smoothness (core/stats.h) ---- */
double ef_synth_rmse(const double *x, int sx, const double *y, int sy, int n);
double ef_synth_pearson(const double *x, int sx, const double *y, int sy, int n);
double ef_synth_smoothness(const double *x, int sx, int n);

#ifdef __cplusplus
}
#endif
#endif
