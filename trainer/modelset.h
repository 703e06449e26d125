/* emofap trainer: the model set — a folder of emotion models (MODELDIR/<emotion>.ssdbn, as
 * ef_corpus_train writes them) or one model file — and the classifier over it.
 *
 * The ONE naming rule (score, eval, synth and the GUI all use it): a model's name is the
 * emotion recorded in the model file ("emotion NAME"), or, when the file records none, the
 * file name without its extension. Two models with the same name in one set are an error.
 * A model read into a set must have the dimensions of observation files: 2 (E, A) + 12 FAPs
 * (or 2 + 36 with deltas). */
#ifndef EF_TRAINER_MODELSET_H
#define EF_TRAINER_MODELSET_H

#include <stddef.h>

#include "core/corpus.h"
#include "core/obs.h"
#include "trainer/ssdbn.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EF_MODELSET_MAX 64 /* models in one set */

typedef struct {
    int n;
    char **names;     /* n model names (the naming rule above), in file-name order */
    EfSsdbn **models; /* n models */
    char **paths;     /* n file paths the models were read from */
} EfModelSet;

/* The naming rule: writes the name of model m read from path into out (size sz). 0, or
 * EF_ERR_RANGE when it does not fit. */
int ef_modelset_name(const char *path, const EfSsdbn *m, char *out, size_t sz);

/* The file a corpus training writes for emotion: dir/<emotion>.ssdbn. 0 or EF_ERR_RANGE. */
int ef_modelset_path(const char *dir, const char *emotion, char *out, size_t sz);

/* Reads every *.ssdbn of the folder path (sorted by file name), or the single model file
 * path. NULL with EF_ERR_NOTFOUND (no such folder/file, no model in the folder), the
 * reader's error (naming file:line), EF_ERR_FORMAT (dimensions, a second model with the
 * same name) or EF_ERR_RANGE (more than EF_MODELSET_MAX). Caller frees with ef_modelset_free. */
EfModelSet *ef_modelset_read(const char *path);
/* The same, except that a folder's model file that does not read or does not fit the set (a
 * parse error, wrong dimensions, a second model of one name) is left out with a warning giving
 * its error (file:line); NULL with the first such error's code when no file reads. For a caller
 * that needs one model of the set (`synth --emotion NAME`): one broken file of another
 * emotion does not stop it. */
EfModelSet *ef_modelset_read_lenient(const char *path);
void ef_modelset_free(EfModelSet *s);
/* Index of the model named name, or -1. */
int ef_modelset_find(const EfModelSet *s, const char *name);
/* Index of the model named name, or EF_ERR_NOTFOUND with the one message for a model that is
 * not there: "DIR: no model 'NAME' (DIR/NAME.ssdbn; nearest: ...)" (dir: the folder the set
 * was read from, as the user gave it; the names core/suggest.h offers). */
int ef_modelset_lookup(const EfModelSet *s, const char *dir, const char *name);

/* Log-likelihood of an observation table under every model of the set (streams: use =
 * EF_SSDBN_USE_E / V / EV). ll (caller-owned, s->n entries) gets -INFINITY where a model
 * cannot score it (fewer frames than its states when it must end in the last one: a warning
 * naming label is logged). *best = argmax, -1 if none is finite. 0, or EF_ERR_NOMEM. */
int ef_modelset_score_obs(const EfModelSet *s, const EfObs *o, const char *label, int use, double *ll, int *best);
/* The same for frames first..last (0-based, inclusive) of o alone: one stretch of a curve that
 * crosses emotions (core/obs.h ef_obs_label_runs). */
int ef_modelset_score_frames(const EfModelSet *s, const EfObs *o, int first, int last, const char *label, int use,
                             double *ll, int *best);

/* The recognition of a corpus split by the set (`emofap score --confusion`): every sequence of
 * split ("all": every one) whose emotion names a model and that has obs.csv is classified by
 * ef_modelset_score_obs (streams use). conf[i * (n + 1) + j] counts the sequences of model i
 * recognised as model j (j == n: none scores finitely), rows[i] those of model i. */
typedef struct {
    int n;          /* models */
    long *conf;     /* n x (n + 1) */
    long *rows;     /* n */
    int used;       /* sequences classified */
    int no_model;   /* of the split, skipped: their emotion names no model */
    int no_obs;     /* of the split, skipped: no obs.csv */
} EfModelSetConfusion;
/* Fills *out (free with ef_modelset_confusion_free; freed on error). progress (may be NULL)
 * is called after each sequence of the corpus with how many are done and the total. Returns 0,
 * EF_ERR_NOTFOUND when no sequence of the split could be classified (naming the corpus), or
 * the error of a file (an obs.csv that does not read names file:line). */
int ef_modelset_confusion(const EfModelSet *s, const EfCorpus *c, const char *split, int use,
                          void (*progress)(void *ctx, int done, int total), void *ctx, EfModelSetConfusion *out);
void ef_modelset_confusion_free(EfModelSetConfusion *m);

/* Classifies a static 12-FAP sequence (v[t*stride + k], t < T) on the FAP stream alone
 * (deltas appended for models that have them). Returns the index of the best model, or -1
 * when no model gives a finite log-likelihood (or out of memory). */
int ef_modelset_classify_fap(const EfModelSet *s, const double *v, int stride, int T);

#ifdef __cplusplus
}
#endif
#endif
