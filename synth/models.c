#include "synth/models.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"

void ef_synth_modelset_free(EfSynthModelSet *s)
{
    if (!s) return;
    for (int i = 0; i < s->n; i++) {
        free(s->names ? s->names[i] : NULL);
        ef_ssdbn_free(s->models ? s->models[i] : NULL);
    }
    free(s->names);
    free(s->models);
    free(s);
}

EfSynthModelSet *ef_synth_modelset_read(const char *dir)
{
    if (!ef_is_dir(dir)) {
        ef_error_set(EF_ERR_NOTFOUND, "%s: no such model folder", dir);
        return NULL;
    }
    char **files = NULL;
    int nf = 0;
    if (ef_list_dir(dir, ".ssdbn", &files, &nf) != 0) return NULL;
    if (nf == 0) {
        ef_free_names(files, nf);
        ef_error_set(EF_ERR_NOTFOUND, "%s: no model files (*.ssdbn) in this folder", dir);
        return NULL;
    }
    EfSynthModelSet *s = ef_calloc(1, sizeof *s);
    if (s) {
        s->names = ef_calloc((size_t)nf, sizeof *s->names);
        s->models = ef_calloc((size_t)nf, sizeof *s->models);
    }
    if (!s || !s->names || !s->models) goto fail;
    for (int i = 0; i < nf; i++) {
        char path[4096];
        if (ef_path_join(path, sizeof path, dir, files[i]) != 0) goto fail;
        const size_t len = strlen(files[i]) - strlen(".ssdbn");
        s->names[i] = ef_malloc(len + 1);
        if (!s->names[i]) goto fail;
        memcpy(s->names[i], files[i], len);
        s->names[i][len] = '\0';
        s->n = i + 1;
        if (ef_ssdbn_read(path, &s->models[i]) != 0) goto fail;
    }
    ef_free_names(files, nf);
    return s;
fail:
    ef_free_names(files, nf);
    ef_synth_modelset_free(s);
    return NULL;
}

int ef_synth_modelset_find(const EfSynthModelSet *s, const char *name)
{
    for (int i = 0; i < s->n; i++)
        if (!strcmp(s->names[i], name)) return i;
    return -1;
}

double ef_synth_rmse(const double *x, int sx, const double *y, int sy, int n)
{
    if (n < 1) return 0;
    double s = 0;
    for (int i = 0; i < n; i++) {
        const double d = x[(size_t)i * sx] - y[(size_t)i * sy];
        s += d * d;
    }
    return sqrt(s / n);
}

double ef_synth_pearson(const double *x, int sx, const double *y, int sy, int n)
{
    if (n < 2) return NAN;
    double mx = 0, my = 0;
    for (int i = 0; i < n; i++) {
        mx += x[(size_t)i * sx];
        my += y[(size_t)i * sy];
    }
    mx /= n;
    my /= n;
    double sxy = 0, sxx = 0, syy = 0;
    for (int i = 0; i < n; i++) {
        const double a = x[(size_t)i * sx] - mx, b = y[(size_t)i * sy] - my;
        sxy += a * b;
        sxx += a * a;
        syy += b * b;
    }
    if (!(sxx > 1e-300) || !(syy > 1e-300)) return NAN;
    return sxy / sqrt(sxx * syy);
}

double ef_synth_smoothness(const double *x, int sx, int n)
{
    if (n < 3) return NAN;
    double s = 0;
    for (int t = 1; t < n - 1; t++) {
        const double d = x[(size_t)(t + 1) * sx] - 2 * x[(size_t)t * sx] + x[(size_t)(t - 1) * sx];
        s += d * d;
    }
    return s / (n - 2);
}
