/* Library-level tests of the workflows moved out of cli/: corpus training and the model set
 * (trainer/corpus_train.h, trainer/modelset.h), the evaluation harness and its report
 * (eval/eval.h), the core statistics kernels (core/stats.h) and the FAP rounding rule.
 * They call the library directly, not the emofap binary; expected values are computed here
 * independently (closed forms, brute force over the returned curves). */
#include "tests/testutil.h"
#include "tests/testcorpus.h"

#include <math.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "core/stats.h"
#include "eval/eval.h"
#include "synth/segment.h"
#include "trainer/corpus_train.h"
#include "trainer/modelset.h"
#include "trainer/simulate.h"

#define NSEQ 6 /* per emotion: 4 train, 2 test */
#define T 40

/* A two-emotion corpus whose emotions are far apart in both streams. Deterministic. */
static void make_corpus(const char *root)
{
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    const char *emo[2] = {"happy", "sad"};
    for (int e = 0; e < 2; e++)
        for (int i = 0; i < NSEQ; i++) {
            char id[64];
            snprintf(id, sizeof id, "S%03d_%s", i, emo[e]);
            ef_test_corpus_put(c, id, emo[e], i < 4 ? "train" : "test", T);
            assert_int_equal(ef_corpus_make_seq_dirs(c, id), 0);
            EfObs *o = ef_obs_new(T);
            assert_non_null(o);
            const double sg = e ? -1 : 1;
            for (int t = 0; t < T; t++) {
                double *x = o->x + (size_t)t * EF_OBS_DIM;
                x[0] = sg * 0.6 + 0.05 * sin(1.3 * t + i);
                x[1] = sg * 0.3 + 0.05 * cos(0.7 * t + 2 * i);
                for (int k = 0; k < EF_OBS_NFAP; k++)
                    x[2 + k] = sg * (40 + 3 * k) * (0.5 + 0.5 * t / (double)T) + 2 * sin(0.9 * t + k + i);
            }
            char p[1024];
            assert_int_equal(ef_corpus_seq_path(c, id, "obs.csv", p, sizeof p), 0);
            assert_int_equal(ef_obs_write(p, o), 0);
            ef_obs_free(o);
        }
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);
}

typedef struct {
    int calls;
    int n_seqs[4];
    long frames[4];
    char label[4][32];
} Reports;

/* A fresh test corpus (make_corpus) in root, and the path root/models (not made). */
static void corpus_fixture(char root[600], char models[700])
{
    snprintf(root, 600, "%s", ef_test_tmpdir("eval"));
    make_corpus(root);
    snprintf(models, 700, "%s/models", root);
}

static void on_model(void *user, const EfTrainReport *r)
{
    Reports *rp = user;
    if (rp->calls < 4) {
        rp->n_seqs[rp->calls] = r->n_seqs;
        rp->frames[rp->calls] = r->frames;
        snprintf(rp->label[rp->calls], sizeof rp->label[0], "%s", r->label);
    }
    rp->calls++;
}

static EfCorpusTrainOpts small_opts(void)
{
    EfCorpusTrainOpts o;
    ef_corpus_train_opts_default(&o);
    o.train.n_states = 2;
    o.train.n_mix_e = o.train.n_mix_v = 1;
    o.train.max_iters = 5;
    return o;
}

EF_TEST(test_corpus_train_and_modelset)
{
    char root[600], models[700], p[1024], q[1024];
    corpus_fixture(root, models);
    EfCorpusTrainOpts o = small_opts();
    Reports rp = {0};
    o.on_model = on_model;
    o.user = &rp;
    int n = -1;
    assert_int_equal(ef_corpus_train(root, models, &o, &n), 0);
    assert_int_equal(n, 2);
    assert_int_equal(rp.calls, 2); /* emotion order, 4 training sequences of 40 frames each */
    assert_string_equal(rp.label[0], "happy");
    assert_string_equal(rp.label[1], "sad");
    assert_int_equal(rp.n_seqs[0], 4);
    assert_int_equal(rp.frames[1], 4 * T);
    assert_int_equal(ef_modelset_path(models, "happy", p, sizeof p), 0);
    assert_true(ef_is_file(p));

    EfModelSet *ms = ef_modelset_read(models);
    assert_non_null(ms);
    assert_int_equal(ms->n, 2);
    assert_string_equal(ms->names[0], "happy");
    assert_int_equal(ef_modelset_find(ms, "sad"), 1);
    assert_int_equal(ef_modelset_find(ms, "anger"), -1);
    /* the one "no model" message names the file it looked for and the nearest model */
    assert_int_equal(ef_modelset_lookup(ms, "M", "sad"), 1);
    assert_int_equal(ef_modelset_lookup(ms, "M", "happpy"), EF_ERR_NOTFOUND);
    assert_string_equal(ef_error_message(), "M: no model 'happpy' (M/happpy.ssdbn; nearest: happy)");
    assert_int_equal(ef_modelset_lookup(ms, "M", "anger"), EF_ERR_NOTFOUND);
    assert_non_null(strstr(ef_error_message(), "(M/anger.ssdbn; models: happy, sad)"));
    /* every test sequence is recognised: both streams, and the FAP stream alone */
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    int tested = 0;
    for (int i = 0; i < ef_corpus_count(c); i++) {
        const EfCorpusSeq *s = ef_corpus_seq(c, i);
        if (strcmp(s->split, "test")) continue;
        EfObs *ob = NULL;
        assert_int_equal(ef_corpus_seq_path(c, s->id, "obs.csv", p, sizeof p), 0);
        assert_int_equal(ef_obs_read(p, &ob), 0);
        double ll[2];
        int best = -2;
        assert_int_equal(ef_modelset_score_obs(ms, ob, p, EF_SSDBN_USE_EV, ll, &best), 0);
        assert_int_equal(best, ef_modelset_find(ms, s->emotion));
        assert_true(ll[best] > ll[1 - best]);
        assert_int_equal(ef_modelset_classify_fap(ms, ob->x + 2, EF_OBS_DIM, ob->n), best);
        ef_obs_free(ob);
        tested++;
    }
    assert_int_equal(tested, 4);
    /* the same classification as a confusion of the split: the 4 on the diagonal */
    EfModelSetConfusion cm;
    assert_int_equal(ef_modelset_confusion(ms, c, "test", EF_SSDBN_USE_EV, NULL, NULL, &cm), 0);
    assert_int_equal(cm.used, tested);
    assert_int_equal(cm.conf[0 * 3 + 0] + cm.conf[1 * 3 + 1], tested);
    assert_int_equal(cm.rows[0] + cm.rows[1], tested);
    assert_int_equal(cm.no_model + cm.no_obs, 0);
    ef_modelset_confusion_free(&cm);
    assert_int_equal(ef_modelset_confusion(ms, c, "nosuchsplit", EF_SSDBN_USE_EV, NULL, NULL, &cm), EF_ERR_NOTFOUND);
    assert_null(cm.conf);
    ef_corpus_free(c);

    /* the naming rule: the recorded emotion wins over the file name ... */
    snprintf(q, sizeof q, "%s/renamed", root);
    assert_int_equal(ef_mkdirs(q), 0);
    EfSsdbn *m = NULL;
    assert_int_equal(ef_ssdbn_read(ms->paths[0], &m), 0);
    snprintf(q, sizeof q, "%s/renamed/whatever.ssdbn", root);
    assert_int_equal(ef_ssdbn_write(m, q), 0);
    EfModelSet *one = ef_modelset_read(q); /* a single file is a set of one */
    assert_non_null(one);
    assert_int_equal(one->n, 1);
    assert_string_equal(one->names[0], "happy");
    ef_modelset_free(one);
    /* ... two models of one emotion in a folder are refused, naming the file */
    snprintf(q, sizeof q, "%s/renamed/zz.ssdbn", root);
    assert_int_equal(ef_ssdbn_write(m, q), 0);
    snprintf(q, sizeof q, "%s/renamed", root);
    assert_null(ef_modelset_read(q));
    assert_int_equal(ef_error_code(), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "zz.ssdbn"));
    /* ... and a model without an emotion is named by its file */
    char nm[64];
    assert_int_equal(ef_ssdbn_set_emotion(m, ""), 0);
    assert_int_equal(ef_modelset_name("/x/y/fear.ssdbn", m, nm, sizeof nm), 0);
    assert_string_equal(nm, "fear");
    ef_ssdbn_free(m);
    ef_modelset_free(ms);

    /* all-or-nothing: a bad obs.csv fails before any training and leaves no output */
    ef_test_writef("frame,evaluation,activation\n1,0,0\n", "%s/seq/S001_sad/obs.csv", root);
    snprintf(q, sizeof q, "%s/models2", root);
    ef_test_assert_nothing_made(ef_corpus_train(root, q, &o, &n), "S001_sad/obs.csv", q);
    ef_remove_tree(root);
}

EF_TEST(test_eval_run_and_report)
{
    char root[600], models[700], rep[700], p[1024];
    corpus_fixture(root, models);
    EfCorpusTrainOpts to = small_opts();
    assert_int_equal(ef_corpus_train(root, models, &to, NULL), 0);

    EfEvalOpts o;
    ef_eval_opts_default(&o);
    EfEvalResult *r = NULL;
    assert_int_equal(ef_eval_run(root, models, &o, &r), 0);
    assert_int_equal(r->n_used, 4);
    assert_int_equal(r->n_skip, 0);
    const int NM = r->models->n;
    assert_int_equal(r->acc[NM].n_seq, 4);
    assert_int_equal(r->acc[NM].frames, 4 * T);
    double cs, cx, ce;
    ef_eval_rates(r, &cs, &cx, &ce);
    assert_true(cx == 1.0 && ce == 1.0); /* separable by construction */
    assert_true(cs >= 0.75);
    /* the per-sequence figures recomputed by brute force from the kept curves */
    for (int mi = 0; mi < NM; mi++) {
        const int qi = r->example[mi];
        assert_true(qi >= 0);
        const EfEvalSeq *q = &r->seqs[qi];
        double sse = 0;
        for (int t = 0; t < q->frames; t++)
            for (int k = 0; k < EF_OBS_NFAP; k++) {
                const double d = r->ex_est[mi][t * EF_OBS_NFAP + k] - r->ex_ext[mi][t * EF_OBS_NFAP + k];
                sse += d * d;
            }
        /* per-sequence RMSE is the root of the mean over FAPs of each FAP's mean square */
        assert_true(fabs(q->rmse - sqrt(sse / (q->frames * (double)EF_OBS_NFAP))) < 1e-9);
        assert_int_equal(q->class_ext, mi);
    }
    /* the report, then a second one into the same folder is refused */
    snprintf(rep, sizeof rep, "%s/report", root);
    assert_int_equal(ef_eval_write_report(r, rep), 0);
    const char *files[] = {"index.html", "metrics.tsv", "confusion.png", "curves_happy.png", "curves_sad.png"};
    for (int i = 0; i < 5; i++) {
        snprintf(p, sizeof p, "%s/%s", rep, files[i]);
        assert_true(ef_is_file(p));
    }
    /* the traces section: the models' record and the raters' agreement (none here: one rater) */
    snprintf(p, sizeof p, "%s/index.html", rep);
    {
        size_t hl = 0;
        char *html = ef_read_file(p, 1 << 22, &hl);
        assert_non_null(html);
        assert_non_null(strstr(html, "<h2>Traces</h2>"));
        assert_non_null(strstr(html, "happy: <code>unrecorded</code>"));
        assert_non_null(strstr(html, "no sequence of the split has 2 or more raters"));
        free(html);
    }
    assert_int_equal(ef_eval_write_report(r, rep), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "not empty"));
    ef_eval_result_free(r);
    /* no model for the corpus' emotions: nothing to evaluate */
    snprintf(p, sizeof p, "%s/nomodels", root);
    assert_int_equal(ef_eval_run(root, p, &o, &r), EF_ERR_NOTFOUND);
    assert_null(r);
    ef_remove_tree(root);
}

/* A sequence whose curve crosses emotions (sad onset and offset, neutral, happy onset and
 * offset, from the simulator's kernel, labelled "session": no model of that name) is evaluated
 * per segment: one row per emotion segment, under its segment's model, with the frames of the
 * segmentation computed here; the simulated onsets (one emotion each) stay whole. */
EF_TEST(test_eval_per_segment)
{
    char root[600], models[700], p[1024];
    snprintf(root, sizeof root, "%s", ef_test_tmpdir("eval-seg"));
    snprintf(models, sizeof models, "%s/models", root);
    EfSimParams sp;
    ef_trainer_sim_defaults(&sp);
    sp.subjects = 6;
    int n_seq = 0, n_test = 0;
    assert_int_equal(ef_trainer_sim_corpus(root, &sp, &n_seq, &n_test), 0);
    EfCorpusTrainOpts to;
    ef_corpus_train_opts_default(&to);
    assert_int_equal(ef_corpus_train(root, models, &to, NULL), 0);
    /* the session: 40-frame onsets, each followed by its reverse, 40 neutral frames between */
    const EfSimProto *pr;
    const int np = ef_trainer_sim_prototypes(&pr);
    int sad = -1, happy = -1;
    for (int i = 0; i < np; i++) {
        if (!strcmp(pr[i].name, "sadness")) sad = i;
        if (!strcmp(pr[i].name, "happy")) happy = i;
    }
    assert_true(sad >= 0 && happy >= 0);
    enum { L = 40, TS = 5 * L };
    EfSimRng rng;
    ef_trainer_sim_seed(&rng, 3);
    double on[L * EF_OBS_DIM];
    EfObs *o = ef_obs_new(TS);
    assert_non_null(o);
    for (int part = 0; part < 2; part++) {
        assert_int_equal(ef_trainer_sim_sequence(&rng, &pr[part ? happy : sad], L, on), 0);
        double *x = o->x + (size_t)(part ? 3 * L : 0) * EF_OBS_DIM;
        for (int t = 0; t < L; t++) { /* the onset, then the same frames backwards */
            memcpy(x + (size_t)t * EF_OBS_DIM, on + (size_t)t * EF_OBS_DIM, sizeof(double) * EF_OBS_DIM);
            memcpy(x + (size_t)(2 * L - 1 - t) * EF_OBS_DIM, on + (size_t)t * EF_OBS_DIM, sizeof(double) * EF_OBS_DIM);
        }
    }
    for (int t = 2 * L; t < 3 * L; t++) /* neutral: the first frame of the happy onset */
        memcpy(o->x + (size_t)t * EF_OBS_DIM, o->x + (size_t)3 * L * EF_OBS_DIM, sizeof(double) * EF_OBS_DIM);
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    ef_test_corpus_put(c, "session", "session", "test", TS);
    assert_int_equal(ef_corpus_make_seq_dirs(c, "session"), 0);
    assert_int_equal(ef_corpus_seq_path(c, "session", "obs.csv", p, sizeof p), 0);
    assert_int_equal(ef_obs_write(p, o), 0);
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);

    EfEvalOpts eo;
    ef_eval_opts_default(&eo);
    EfEvalResult *r = NULL;
    assert_int_equal(ef_eval_run(root, models, &eo, &r), 0);
    const EfModelSet *ms = r->models;
    assert_int_equal(r->n_crossing, 1);
    assert_int_equal(r->n_skip, 0);
    assert_int_equal(r->n_used, n_test + r->n_segments);
    /* the segments, independently: the composite's segmentation of the session's curve */
    double ea[2 * TS];
    for (int t = 0; t < TS; t++) ea[2 * t] = o->x[t * EF_OBS_DIM], ea[2 * t + 1] = o->x[t * EF_OBS_DIM + 1];
    EfSynthSet *set = ef_synth_set_new((const EfSsdbn *const *)ms->models, NULL, ms->n);
    EfSynthSeg seg[TS];
    int ns = 0;
    assert_int_equal(ef_synth_segment(NULL, set, ea, TS, (int)lround(EF_SYNTH_MIN_SECONDS * 25), seg, &ns), 0);
    ef_synth_set_free(set);
    int rows = 0;
    long neutral = 0;
    for (int i = 0; i < ns; i++) {
        if (seg[i].model == EF_SYNTH_NEUTRAL) {
            neutral += seg[i].last - seg[i].first + 1;
            continue;
        }
        char id[64];
        snprintf(id, sizeof id, "session@%d-%d", seg[i].first + 1, seg[i].last + 1);
        const EfEvalSeq *q = NULL;
        for (int k = 0; k < r->n_used; k++)
            if (!strcmp(r->seqs[k].id, id)) q = &r->seqs[k];
        if (!q) fail_msg("no row %s", id);
        assert_int_equal(q->model, seg[i].model);
        assert_int_equal(q->frames, seg[i].last - seg[i].first + 1);
        fprintf(stderr, "segment row %s: %s, RMSE %.1f, r %.2f, FAP-stream class %s\n", id, ms->names[q->model], q->rmse,
                q->pearson, q->class_synth >= 0 ? ms->names[q->class_synth] : "none");
        rows++;
    }
    assert_int_equal(rows, r->n_segments);
    assert_int_equal(r->neutral_frames, neutral);
    /* the two stretches are the session's sadness and happiness */
    int saw_sad = 0, saw_happy = 0;
    for (int k = 0; k < r->n_used; k++)
        if (!strncmp(r->seqs[k].id, "session@", 8)) {
            saw_sad += !strcmp(ms->names[r->seqs[k].model], "sadness");
            saw_happy += !strcmp(ms->names[r->seqs[k].model], "happy");
        }
    assert_int_equal(saw_sad, 1);
    assert_int_equal(saw_happy, 1);
    char txt[4096] = "";
    FILE *mf = fmemopen(txt, sizeof txt - 1, "w");
    ef_eval_print(r, mf);
    fclose(mf);
    assert_non_null(strstr(txt, "1 sequence(s) cross emotions: evaluated per segment (2 emotion segment(s)"));
    /* the header counts the corpus' sequences (the test split's n_test + the session), not the rows */
    char head[96];
    snprintf(head, sizeof head, "eval: %d sequence(s) of split 'test'", n_test + 1);
    assert_non_null(strstr(txt, head));
    assert_int_equal(ef_eval_n_sequences(r), n_test + 1);
    ef_eval_result_free(r);
    ef_obs_free(o);
    ef_remove_tree(root);
}

EF_TEST(test_metrics_closed_forms)
{
    /* est = ext + 2 everywhere, ext a line in t: RMSE 2, r 1 (where defined), smoothness 0 */
    double est[T * EF_OBS_NFAP], ext[T * EF_OBS_DIM];
    for (int t = 0; t < T; t++)
        for (int k = 0; k < EF_OBS_NFAP; k++) {
            ext[t * EF_OBS_DIM + k] = k * t;
            est[t * EF_OBS_NFAP + k] = k * t + 2;
        }
    EfEvalAcc a = {0};
    ef_eval_acc_add(&a, est, ext, EF_OBS_DIM, T);
    assert_true(fabs(ef_eval_acc_rmse(&a, -1) - 2) < 1e-12);
    assert_true(isnan(ef_eval_acc_r(&a, 0)));          /* FAP 0 is constant */
    assert_true(fabs(ef_eval_acc_r(&a, 3) - 1) < 1e-12);
    assert_true(fabs(ef_eval_acc_r(&a, -1) - 1) < 1e-12); /* the mean over defined ones */
    assert_true(fabs(ef_eval_acc_smooth(&a, 0)) < 1e-12);
    EfEvalAcc empty = {0};
    assert_true(isnan(ef_eval_acc_rmse(&empty, -1)));
    /* core/stats: Pearson against the textbook formula on a small hand case */
    const double x[4] = {1, 2, 3, 5}, y[8] = {2, 0, 1, 0, 5, 0, 4, 0};
    /* means 2.75 and 3; centred x: -1.75 -0.75 0.25 2.25, y: -1 -2 2 1 */
    const double sxy = 1.75 + 1.5 + 0.5 + 2.25, sxx = 3.0625 + 0.5625 + 0.0625 + 5.0625, syy = 10;
    assert_true(fabs(ef_stats_pearson(x, 1, y, 2, 4) - sxy / sqrt(sxx * syy)) < 1e-12);
    assert_true(isnan(ef_stats_pearson(x, 1, y + 1, 2, 4)));
    assert_true(fabs(ef_stats_smoothness(x, 1, 4) - (0 + 1) / 2.0) < 1e-12);
    /* the FAP rounding rule: halves away from zero, clamped, NaN -> 0 */
    assert_int_equal(ef_fap_quantize(2.5), 3);
    assert_int_equal(ef_fap_quantize(-2.5), -3);
    assert_int_equal(ef_fap_quantize(1e12), EF_FAP_MAX_ABS);
    assert_int_equal(ef_fap_quantize(-1e12), -EF_FAP_MAX_ABS);
    assert_int_equal(ef_fap_quantize(NAN), 0);
    EfFapSeq *f = ef_fap_new(2, 25, "x");
    assert_non_null(f);
    double v[EF_OBS_NFAP], back[EF_OBS_NFAP];
    for (int k = 0; k < EF_OBS_NFAP; k++) v[k] = k - 5.4;
    ef_fap_set12(f, 1, v);
    ef_fap_get12(f, 1, back);
    for (int k = 0; k < EF_OBS_NFAP; k++) assert_true(back[k] == (double)lround(v[k]));
    ef_fap_get12(f, 0, back); /* masked off: 0 */
    assert_true(back[5] == 0);
    assert_int_equal(f->mask[1 * EF_FAP_COUNT + 3 - 1], 1); /* FAP 3 of frame 1 */
    ef_fap_free(f);
}

EF_TEST_MAIN(test_metrics_closed_forms, test_corpus_train_and_modelset, test_eval_run_and_report,
             test_eval_per_segment)
