/* emofap eval: evaluation of synthesis on held-out sequences (the harness under `emofap eval`
 * and the GUI's review mode). For every sequence of a split that has seq/<id>/obs.csv and a
 * model for its emotion, its 12 FAPs are synthesized from its own (E, A) trace with its
 * emotion's model and compared with the extracted FAPs: RMSE and Pearson r per emotion and
 * per FAP, smoothness, and the recognition of the synthesized sequences by the emotion models
 * on the FAP stream alone (next to the extracted FAPs and the (E, A) stream alone) — the
 * automatic counterpart of the paper's Table II. A sequence whose curve crosses emotions (its
 * segments, synth/segment.h, hold two emotions or more) is synthesized through the model of
 * each stretch and evaluated per emotion segment, each segment under the emotion of its
 * model, whatever the sequence's label (its neutral frames are counted, not scored). The
 * report is an HTML page with its figures (plot/), written all-or-nothing.
 *
 *     EfEvalOpts o;  ef_eval_opts_default(&o);
 *     EfEvalResult *r = NULL;
 *     if (ef_eval_run(corpus, modeldir, &o, &r) == 0) { ef_eval_print(r, stdout); ef_eval_write_report(r, dir); }
 *     ef_eval_result_free(r);
 */
#ifndef EF_EVAL_EVAL_H
#define EF_EVAL_EVAL_H

#include <stdio.h>

#include "core/obs.h"
#include "synth/synth.h"
#include "trainer/modelset.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    const char *split;  /* "test" (default), "train" or "all" */
    EfSynthOpts synth;  /* the offline estimator (ef_synth_opts_default) */
    int online_lag;     /* >= 0: the causal fixed-lag estimator instead (EF_SYNTH_DEFAULT_LOCAL_ITERS local EM steps
                           per frame); -1 (default): offline */
    int keep_curves;    /* 1: keep one sequence's curves per emotion (needed by ef_eval_write_report); default 1 */
} EfEvalOpts;

void ef_eval_opts_default(EfEvalOpts *o);

/* Pooled metrics of a group of sequences (one emotion, or all). */
typedef struct {
    int n_seq;
    long frames;
    double sse[EF_OBS_NFAP];  /* pooled squared error per FAP */
    double rsum[EF_OBS_NFAP]; /* sum of per-sequence Pearson r */
    int rn[EF_OBS_NFAP];
    double smooth_est, smooth_ext; /* sums over sequences of the mean over FAPs */
    int smooth_n;
} EfEvalAcc;

/* Adds one sequence: est[t*12 + k] and ext[t*ext_stride + k], t < T. */
void ef_eval_acc_add(EfEvalAcc *a, const double *est, const double *ext, int ext_stride, int T);
/* RMSE (FAPU) pooled over frames, of FAP k (k < 0: over all FAPs); NAN without frames. */
double ef_eval_acc_rmse(const EfEvalAcc *a, int k);
/* Mean per-sequence Pearson r of FAP k (k < 0: over all FAPs); NAN when none is defined. */
double ef_eval_acc_r(const EfEvalAcc *a, int k);
/* Mean smoothness (mean squared second difference, FAPU^2) of the estimated / extracted FAPs. */
double ef_eval_acc_smooth(const EfEvalAcc *a, int extracted);

/* One evaluated sequence (the report's metrics.tsv row). */
typedef struct {
    char id[128];
    int model;              /* its emotion's index in models */
    int frames;
    double rmse, pearson, smooth_est, smooth_ext;
    int class_synth, class_ext, class_e; /* recognised model index, -1: none */
    /* for the judge (eval --judge): the sequence, the row's first frame in it (0-based), and
     * the row's apex and onset: the frames (0-based, in the sequence) where its (E, A) curve is
     * farthest from / nearest to (0, 0) (the first of equal ones), that distance, and the
     * synthesized FAPs there (obs.csv order, FAPU) */
    char seq[128];
    int first;
    int apex, onset;
    double apex_ea, onset_ea;
    double apex_fap[EF_OBS_NFAP], onset_fap[EF_OBS_NFAP];
} EfEvalSeq;

typedef struct EfEvalJudge EfEvalJudge; /* the judge's Table II (below) */

typedef struct {
    char corpus[1024], modeldir[1024], split[16];
    EfEvalOpts opts;
    EfModelSet *models;     /* owned */
    int n_used, n_skip;
    EfEvalAcc *acc;         /* models->n + 1 entries: per model, then all */
    double *conf, *conf_ext, *conf_e; /* models->n^2 row-major: true x recognised (synthesized / extracted / E-stream) */
    EfEvalSeq *seqs;        /* n_used rows: a sequence, or one emotion segment of a sequence whose curve
                               crosses emotions (id "<id>@<first>-<last>", 1-based frames) */
    int cap_seqs;
    int n_crossing;         /* sequences evaluated per segment */
    int n_segments;         /* their emotion segments (rows) */
    long neutral_frames;    /* their neutral frames (not scored) */
    /* per model: the first evaluated sequence (index into seqs, -1: none) and its curves
     * (T x 12 estimated, T x 12 extracted) when opts.keep_curves */
    int *example;
    double **ex_est, **ex_ext;
    EfEvalJudge *judge;     /* owned; NULL until ef_eval_judge (eval --judge) */
} EfEvalResult;

/* Runs the evaluation. *out (caller frees with ef_eval_result_free) on success. Errors:
 * the corpus / model readers' (naming the file), EF_ERR_FORMAT (a model whose FAP stream is
 * not 12 FAPs), EF_ERR_NOTFOUND (no sequence of the split has obs.csv and a model). A
 * sequence the estimator cannot handle is skipped with a warning (counted in n_skip). */
int ef_eval_run(const char *corpus, const char *modeldir, const EfEvalOpts *o, EfEvalResult **out);
void ef_eval_result_free(EfEvalResult *r);

/* The corpus sequences evaluated: n_used counts rows, and a sequence that crosses emotions
 * gives one row per emotion segment. */
int ef_eval_n_sequences(const EfEvalResult *r);

/* Recognition rates (0..1) over the used sequences: synthesized, extracted, E-stream. */
void ef_eval_rates(const EfEvalResult *r, double *synth, double *extracted, double *e_stream);

/* A table cell: v with fmt ("%.2f"), or "-" for NAN. */
void ef_eval_format(char *buf, size_t n, double v, const char *fmt);

/* The four cells of a group's row: RMSE (%.2f), mean r, smoothness estimated, extracted (%.3f). */
void ef_eval_acc_cells(const EfEvalAcc *a, char cells[4][32]);
/* The rows the text tables and the HTML report share. Row i (0..n models - 1, n = all
 * emotions) of the per-emotion table: its name and ef_eval_acc_cells; 0 for an empty row
 * (no sequence), which is not printed. The per-FAP row of FAP index k (all emotions): RMSE
 * ("%.2f") and mean r ("%.3f"). */
int ef_eval_emotion_row(const EfEvalResult *r, int i, const char **name, char cells[4][32]);
void ef_eval_fap_cells(const EfEvalResult *r, int k, char rmse[32], char mean_r[32]);

/* The offline method that ran (static string): opts.synth.method, EF_SYNTH_METHOD_AUTO resolved
 * by the models (mlpg when every model has delta features, posterior when none has, "auto"
 * for a mix). */
const char *ef_eval_method_name(const EfEvalResult *r);

/* The text tables `emofap eval` prints: per emotion, per FAP, recognition and confusion. */
void ef_eval_print(const EfEvalResult *r, FILE *fp);

/* 0 if dir can receive a report (absent, or an empty folder), else EF_ERR_USAGE naming it. */
int ef_eval_report_check(const char *dir);
/* Writes dir/index.html (the tables), dir/metrics.tsv (one row per sequence),
 * dir/confusion.png and dir/curves_<emotion>.png (estimated vs extracted FAPs of one sequence
 * per emotion; needs opts.keep_curves); with r->judge, the Table II section, judge.tsv (one
 * row per judged image), judge_confusion.png (and judge_confusion_real.png) and
 * judge_grid.png (the renders' crops with their verdicts). All-or-nothing: built in a temporary folder beside
 * dir and renamed into place; dir must be absent or empty. */
int ef_eval_write_report(const EfEvalResult *r, const char *dir);

/* ---- the judge's Table II (eval --judge; eval/judge_eval.c, docs/judge.md) ----
 * The automatic counterpart of the paper's Table II, asked of an independent expression
 * classifier (eval/judge.h) instead of viewers: for every evaluated row (sequence or emotion
 * segment) whose emotion the judge has a class for, its synthesized FAPs at the row's apex (the
 * frame where its (E, A) curve is farthest from (0, 0)) are rendered (synth/render.h, the
 * default FAP map and appearance) and judged; so are the synthesized FAPs at its onset (the
 * nearest frame, when within EF_EVAL_JUDGE_NEUTRAL_EA of (0, 0)), which should read neutral.
 * The faces: a sequence with frames (frames/ + landmarks/000001.pts) is rendered on its own
 * neutral (first) frame and its real apex and first frames are judged too (with their
 * landmarks); a sequence without frames is rendered on each of the given faces, by default
 * the neutral faces of the corpus' sequences that have frames (the first
 * EF_EVAL_JUDGE_DEFAULT_FACES in corpus order). */
#define EF_EVAL_JUDGE_NEUTRAL_EA 0.1
#define EF_EVAL_JUDGE_DEFAULT_FACES 4
#define EF_EVAL_JUDGE_MAX_FACES 256

typedef struct {
    /* faces for the sequences without frames, each a corpus sequence id (its neutral frame),
     * an image file (its 68 points beside it: same name with .pts, else .tem) or a folder (its
     * images that have points beside them, sorted); none: the default above */
    const char *const *faces;
    int n_faces;
    const char *manifest;  /* the judge's weights (NULL: installed, eval/judge.h) */
    const char *fapmap;    /* the FAP -> landmark map (NULL: <data>/models/default.fapmap when present, else direct; "none": direct) */
    int appearance;        /* EfSynthAppearance (synth/render.h); default EF_SYNTH_APPEARANCE_FULL */
} EfEvalJudgeOpts;

void ef_eval_judge_opts_default(EfEvalJudgeOpts *o);

/* One judged image. */
typedef struct {
    int row;            /* index into EfEvalResult.seqs */
    int face;           /* index into the judge's faces; -1: the sequence's own frames */
    int real;           /* 1: a real frame of the sequence; 0: a render of synthesized FAPs */
    int frame;          /* the frame of the sequence (1-based) */
    int intended;       /* judge class (EF_JUDGE_*): the row's emotion at the apex, neutral at the onset */
    int top;            /* the judge's label */
    float probs[7];     /* its probabilities, EF_JUDGE_* order */
    unsigned char *crop; /* the 112x112 RGB crop it saw (EF_JUDGE_CROP_BYTES; owned) */
} EfEvalVerdict;

struct EfEvalJudge {
    EfEvalVerdict *v;   /* n verdicts (owned) */
    int n, cap;
    char (*face_names)[256]; /* n_faces display names (owned) */
    int n_faces;
    int n_unjudged;     /* rows whose emotion the judge has no class for (e.g. contempt) */
    int n_failed;       /* renders or frames that could not be judged (warned) */
    /* counts[real][intended * 7 + label] (ef_eval_judge_tally) */
    double counts[2][49];
};

/* Renders and judges (above) and attaches the result to r->judge (replacing one). Progress on
 * stderr. Errors: EF_ERR_NOTFOUND / EF_ERR_FORMAT naming the file (the weights, a face, its
 * points, the map); EF_ERR_USAGE when rows without frames have no face to be rendered on (the
 * corpus has no sequence with frames and no face is given) or a face is neither a sequence,
 * an image nor a folder with faces. A render or a frame that fails is warned and counted. */
int ef_eval_judge(EfEvalResult *r, const EfEvalJudgeOpts *o);
/* The checks ef_eval_judge makes before its work, cheaply, for a front end to make before a
 * long evaluation: the weights load, the map reads, every given face names a sequence of the
 * corpus, an image with points beside it or a folder. 0 or the error ef_eval_judge would give. */
int ef_eval_judge_check(const char *corpus, const EfEvalJudgeOpts *o);
void ef_eval_judge_free(EfEvalJudge *j);

/* The counting: counts[real][intended * 7 + top] over the n verdicts (zeroed first). */
void ef_eval_judge_tally(const EfEvalVerdict *v, int n, double counts[2][49]);
/* Table II's cell of class c: the share (0..1) of real (1) or synthesized (0) images intended
 * as c that the judge labels c, and their number (*n); NAN when there are none. */
double ef_eval_judge_rate(const EfEvalJudge *j, int real, int c, int *n);
/* The paper's Table II (Wu et al.): the share (0..1) of viewers naming the intended emotion of
 * its synthesized (real 0) or original (real 1) animations, for judge class c; NAN for
 * neutral (not in the table). */
double ef_eval_paper_rate(int real, int c);
/* Row i of Table II: i = 0..5 the six emotions (happy, sad, angry, fearful, disgusted,
 * surprised), 6 neutral (the onsets), 7 the mean over the emotions present (the paper's over
 * the same ones). cells: synthesized "%.1f%% (k/n)" or "-", the paper's, real, the paper's.
 * Returns 0 past the last row. */
int ef_eval_judge_row(const EfEvalJudge *j, int i, const char **name, char cells[4][48]);
/* The text Table II (ef_eval_print prints it when r->judge is set). */
void ef_eval_judge_print(const EfEvalResult *r, FILE *fp);

#ifdef __cplusplus
}
#endif
#endif
