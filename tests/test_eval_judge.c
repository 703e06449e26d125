/* eval --judge (eval/judge_eval.c): the judge's Table II. The counting against a hand
 * computation; a corpus whose test sequences are real London faces (neutral, then smiling:
 * known labels) whose real apex and onset frames and renders are judged, checked against the
 * judge run directly; sequences without frames rendered on the default and given faces; the
 * errors (no face to render on, a face without points). */
#define _GNU_SOURCE
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"
#include "testcorpus.h"
#include "testjudge.h"

#include "core/error.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "core/pts.h"
#include "core/tem.h"
#include "eval/eval.h"
#include "eval/judge.h"
#include "fapgen/fapmap.h"
#include "synth/render.h"
#include "trainer/corpus_train.h"

#define T 12
#define NLONDON 4
/* London faces: the judge reads their neutral (_03, manual points) neutral and the smiles
 * (_08, dlib's points) happy, except 005's closed-mouth smile, which it reads neutral 1.00
 * (`emofap judge smiling/005_08.jpg --landmarks smiling-dlib68/005_08.pts`): the real
 * column is 3/4, checked below against the same judge run directly */
static const char *const k_london[NLONDON] = {"001", "002", "003", "005"};

/* The counting: 7 verdicts tallied and the Table II cells, by hand. */
EF_TEST(test_tally_by_hand)
{
    EfEvalVerdict v[7];
    memset(v, 0, sizeof v);
    const int spec[7][3] = {/* real, intended, top */
                            {0, EF_JUDGE_HAPPY, EF_JUDGE_HAPPY},     {0, EF_JUDGE_HAPPY, EF_JUDGE_NEUTRAL},
                            {0, EF_JUDGE_HAPPY, EF_JUDGE_HAPPY},     {0, EF_JUDGE_SAD, EF_JUDGE_NEUTRAL},
                            {0, EF_JUDGE_NEUTRAL, EF_JUDGE_NEUTRAL}, {1, EF_JUDGE_HAPPY, EF_JUDGE_HAPPY},
                            {1, EF_JUDGE_SURPRISED, EF_JUDGE_FEARFUL}};
    for (int i = 0; i < 7; i++) v[i].real = spec[i][0], v[i].intended = spec[i][1], v[i].top = spec[i][2];
    EfEvalJudge j;
    memset(&j, 0, sizeof j);
    ef_eval_judge_tally(v, 7, j.counts);
    const int NC = EF_JUDGE_NCLASS;
    assert_true(j.counts[0][EF_JUDGE_HAPPY * NC + EF_JUDGE_HAPPY] == 2);
    assert_true(j.counts[0][EF_JUDGE_HAPPY * NC + EF_JUDGE_NEUTRAL] == 1);
    assert_true(j.counts[1][EF_JUDGE_SURPRISED * NC + EF_JUDGE_FEARFUL] == 1);
    double total = 0;
    for (int k = 0; k < 2 * 49; k++) total += j.counts[k / 49][k % 49];
    assert_true(total == 7);
    int n = 0;
    assert_true(fabs(ef_eval_judge_rate(&j, 0, EF_JUDGE_HAPPY, &n) - 2.0 / 3) < 1e-12 && n == 3);
    assert_true(ef_eval_judge_rate(&j, 0, EF_JUDGE_SAD, &n) == 0 && n == 1);
    assert_true(isnan(ef_eval_judge_rate(&j, 0, EF_JUDGE_ANGRY, &n)) && n == 0);
    assert_true(ef_eval_judge_rate(&j, 1, EF_JUDGE_SURPRISED, &n) == 0 && n == 1);
    const char *name;
    char c[4][48];
    assert_int_equal(ef_eval_judge_row(&j, 0, &name, c), 1); /* happy */
    assert_string_equal(name, "happy");
    assert_string_equal(c[0], "66.7% (2/3)");
    assert_string_equal(c[1], "96.7%");
    assert_string_equal(c[2], "100.0% (1/1)");
    assert_string_equal(c[3], "97.1%");
    assert_int_equal(ef_eval_judge_row(&j, 2, &name, c), 1); /* angry: none */
    assert_string_equal(c[0], "-");
    assert_int_equal(ef_eval_judge_row(&j, 6, &name, c), 1);
    assert_string_equal(name, "neutral");
    assert_string_equal(c[0], "100.0% (1/1)");
    assert_string_equal(c[1], "-");
    /* the mean: synthesized over happy and sad (2/3, 0) against the paper's (96.7, 90);
     * real over happy and surprised (1, 0) against (97.1, 82.8) */
    assert_int_equal(ef_eval_judge_row(&j, 7, &name, c), 1);
    assert_string_equal(name, "mean");
    assert_string_equal(c[0], "33.3%");
    assert_string_equal(c[1], "93.3%"); /* (96.7 + 90) / 2 = 93.35, printed 93.3 (binary 0.9335 is below) */
    assert_string_equal(c[2], "50.0%");
    assert_string_equal(c[3], "90.0%"); /* (97.1 + 82.8) / 2 = 89.95 */
    assert_int_equal(ef_eval_judge_row(&j, 8, &name, c), 0);
    /* the paper's Table II */
    assert_true(fabs(ef_eval_paper_rate(0, EF_JUDGE_FEARFUL) - 0.55) < 1e-12);
    assert_true(fabs(ef_eval_paper_rate(1, EF_JUDGE_SURPRISED) - 0.828) < 1e-12);
    assert_true(isnan(ef_eval_paper_rate(0, EF_JUDGE_NEUTRAL)));
}

static void write_obs(EfCorpus *c, const char *id, double sg, int real_face, int i)
{
    EfObs *o = ef_obs_new(T);
    assert_non_null(o);
    for (int t = 0; t < T; t++) {
        double *x = o->x + (size_t)t * EF_OBS_DIM;
        const double g = real_face ? (t >= T / 2) : 1; /* real faces: neutral, then the smile */
        const double nz = real_face ? 0 : 0.05; /* real faces: the apex is the first smiling frame */
        x[0] = g * (sg * 0.6 + nz * sin(1.3 * t + i));
        x[1] = g * (sg * 0.3 + nz * cos(0.7 * t + 2 * i));
        for (int k = 0; k < EF_OBS_NFAP; k++) x[2 + k] = g * sg * (40 + 3 * k) + 2 * sin(0.9 * t + k + i);
    }
    char p[1024];
    assert_int_equal(ef_corpus_seq_path(c, id, "obs.csv", p, sizeof p), 0);
    assert_int_equal(ef_obs_write(p, o), 0);
    ef_obs_free(o);
}

/* frames 1..T/2 the neutral London face, the rest its smile; their points as .pts */
static void write_frames(EfCorpus *c, const char *id, const char *data, const char *lid)
{
    char neu[1024], smi[1024], ntem[1024], spts[1024], p[1200];
    snprintf(neu, sizeof neu, "%s/faces/frl-london/neutral/%s_03.jpg", data, lid);
    snprintf(ntem, sizeof ntem, "%s/faces/frl-london/neutral/%s_03.tem", data, lid);
    snprintf(smi, sizeof smi, "%s/faces/frl-london/smiling/%s_08.jpg", data, lid);
    snprintf(spts, sizeof spts, "%s/faces/frl-london/smiling-dlib68/%s_08.pts", data, lid);
    EfShape sn, ss;
    assert_int_equal(ef_tem_read_ibug68(ntem, &sn), 0);
    assert_int_equal(ef_pts_read(spts, &ss), 0);
    char dir[1024];
    assert_int_equal(ef_corpus_seq_path(c, id, NULL, dir, sizeof dir), 0);
    for (int t = 0; t < T; t++) {
        const int smile = t >= T / 2;
        snprintf(p, sizeof p, "%s/frames/%06d.jpg", dir, t + 1);
        assert_int_equal(symlink(smile ? smi : neu, p), 0);
        snprintf(p, sizeof p, "%s/landmarks/%06d.pts", dir, t + 1);
        assert_int_equal(ef_pts_write(p, smile ? &ss : &sn), 0);
    }
}

static void add_seq(EfCorpus *c, const char *id, const char *emotion, const char *split, int real_face, int i)
{
    ef_test_corpus_put(c, id, emotion, split, T);
    assert_int_equal(ef_corpus_make_seq_dirs(c, id), 0);
    write_obs(c, id, strcmp(emotion, "sad") ? 1 : -1, real_face, i);
}

/* Training: 6 happy and 6 sad sequences without frames; test: NLONDON happy ones (with data:
 * the London faces, with frames) and 2 sad ones without frames. */
static void make_corpus(const char *root, const char *data)
{
    EfCorpus *c = ef_corpus_create(root);
    assert_non_null(c);
    char id[64];
    for (int i = 0; i < 6; i++) {
        snprintf(id, sizeof id, "S%03d_happy", i);
        add_seq(c, id, "happy", "train", 0, i);
        snprintf(id, sizeof id, "S%03d_sad", i);
        add_seq(c, id, "sad", "train", 0, i);
    }
    for (int i = 0; i < NLONDON; i++) {
        if (data) snprintf(id, sizeof id, "L%s_happy", k_london[i]);
        else snprintf(id, sizeof id, "T%03d_happy", i);
        add_seq(c, id, "happy", "test", data != NULL, i);
        if (data) write_frames(c, id, data, k_london[i]);
    }
    for (int i = 0; i < 2; i++) {
        snprintf(id, sizeof id, "S1%02d_sad", i);
        add_seq(c, id, "sad", "test", 0, i);
    }
    assert_int_equal(ef_corpus_save(c), 0);
    ef_corpus_free(c);
}

/* Trains small models into root/models and evaluates the test split. */
static EfEvalResult *train_and_eval(const char *root)
{
    char models[700];
    snprintf(models, sizeof models, "%s/models", root);
    EfCorpusTrainOpts to; /* small models */
    ef_corpus_train_opts_default(&to);
    to.train.n_states = 2;
    to.train.n_mix_e = to.train.n_mix_v = 1;
    to.train.max_iters = 5;
    assert_int_equal(ef_corpus_train(root, models, &to, NULL), 0);
    EfEvalOpts o;
    ef_eval_opts_default(&o);
    EfEvalResult *r = NULL;
    assert_int_equal(ef_eval_run(root, models, &o, &r), 0);
    return r;
}

static int count_kind(const EfEvalJudge *j, int real, int face, const char *seq_prefix, const EfEvalResult *r)
{
    int n = 0;
    for (int i = 0; i < j->n; i++)
        n += j->v[i].real == real && (face == -2 || j->v[i].face == face) && !strncmp(r->seqs[j->v[i].row].seq, seq_prefix, strlen(seq_prefix));
    return n;
}

EF_TEST(test_real_faces_corpus)
{
    EF_TEST_REQUIRE_DATA(data);
    char root[600], p[1200], q[1200];
    snprintf(root, sizeof root, "%s", ef_test_tmpdir("evaljudge"));
    make_corpus(root, data);
    EfEvalResult *r = train_and_eval(root);
    assert_int_equal(r->n_used, NLONDON + 2);
    /* the apex and onset of a London row: its first smiling frame and its first frame */
    for (int i = 0; i < r->n_used; i++)
        if (r->seqs[i].seq[0] == 'L') {
            assert_int_equal(r->seqs[i].apex, T / 2);
            assert_int_equal(r->seqs[i].onset, 0);
            assert_true(r->seqs[i].onset_ea == 0);
        }
    EfEvalJudgeOpts jo;
    ef_eval_judge_opts_default(&jo);
    assert_int_equal(ef_eval_judge(r, &jo), 0);
    const EfEvalJudge *j = r->judge;
    /* faces for the two sad rows: the default, the London sequences' first frames */
    assert_int_equal(j->n_faces, NLONDON);
    /* London rows: apex + onset rendered on the own face, and real; sad rows: the apex on 4 faces (no onset near 0) */
    assert_int_equal(count_kind(j, 0, -1, "L", r), 2 * NLONDON);
    assert_int_equal(count_kind(j, 1, -1, "L", r), 2 * NLONDON);
    assert_int_equal(count_kind(j, 0, -2, "S", r), 2 * NLONDON);
    assert_int_equal(j->n, 6 * NLONDON);
    assert_int_equal(j->n_failed, 0);
    /* the real frames, judged directly: known labels (smiles read happy, neutrals neutral) */
    EfJudge *jn = ef_judge_load(NULL);
    assert_non_null(jn);
    int happy = 0, neutral = 0;
    for (int i = 0; i < NLONDON; i++) {
        float pr[EF_JUDGE_NCLASS];
        snprintf(p, sizeof p, "%s/seq/L%s_happy/frames/%06d.jpg", root, k_london[i], T / 2 + 1);
        snprintf(q, sizeof q, "%s/seq/L%s_happy/landmarks/%06d.pts", root, k_london[i], T / 2 + 1);
        happy += ef_test_judge_file(jn, p, q, pr) == EF_JUDGE_HAPPY;
        for (int k = 0; k < j->n; k++) /* the same probabilities in the verdict */
            if (j->v[k].real && j->v[k].frame == T / 2 + 1 && !strncmp(r->seqs[j->v[k].row].seq + 1, k_london[i], 3))
                for (int c = 0; c < EF_JUDGE_NCLASS; c++) assert_true(fabsf(j->v[k].probs[c] - pr[c]) < 1e-6f);
        snprintf(p, sizeof p, "%s/seq/L%s_happy/frames/000001.jpg", root, k_london[i]);
        snprintf(q, sizeof q, "%s/seq/L%s_happy/landmarks/000001.pts", root, k_london[i]);
        neutral += ef_test_judge_file(jn, p, q, pr) == EF_JUDGE_NEUTRAL;
    }
    assert_int_equal(happy, NLONDON - 1);
    assert_int_equal(neutral, NLONDON);
    const int NC = EF_JUDGE_NCLASS;
    int n = 0;
    assert_true(ef_eval_judge_rate(j, 1, EF_JUDGE_HAPPY, &n) == 0.75 && n == NLONDON);
    assert_true(j->counts[1][EF_JUDGE_HAPPY * NC + EF_JUDGE_HAPPY] == happy);
    assert_true(ef_eval_judge_rate(j, 1, EF_JUDGE_NEUTRAL, &n) == 1.0 && n == NLONDON);
    /* one render recomputed: the first London row's apex on its own first frame */
    int row = -1;
    for (int i = 0; i < r->n_used && row < 0; i++)
        if (r->seqs[i].seq[0] == 'L') row = i;
    assert_true(row >= 0);
    {
        char img[1200], pts[1200], map_path[1200];
        snprintf(img, sizeof img, "%s/seq/%s/frames/000001.jpg", root, r->seqs[row].seq);
        snprintf(pts, sizeof pts, "%s/seq/%s/landmarks/000001.pts", root, r->seqs[row].seq);
        snprintf(map_path, sizeof map_path, "%s/sample_data/models/default.fapmap", EF_SOURCE_DIR);
        EfFapMap *map = NULL;
        assert_int_equal(ef_fapmap_read(map_path, &map), 0);
        EfShape s;
        assert_int_equal(ef_pts_read(pts, &s), 0);
        EfImage *im = ef_image_read(img, 3), *out = ef_image_clone(im);
        EfSynthRenderer *ren = ef_synth_renderer_new(im, &s);
        assert_non_null(ren);
        assert_int_equal(ef_synth_renderer_fap(ren, map, r->seqs[row].apex_fap, out, NULL), 0);
        float pr[EF_JUDGE_NCLASS];
        assert_int_equal(ef_judge_face(jn, out, ef_synth_renderer_drawn_shape(ren), NULL, pr), 0);
        int found = 0;
        for (int k = 0; k < j->n; k++)
            if (j->v[k].row == row && !j->v[k].real && j->v[k].frame == T / 2 + 1) {
                found++;
                for (int c = 0; c < NC; c++) assert_true(fabsf(j->v[k].probs[c] - pr[c]) < 1e-6f);
            }
        assert_int_equal(found, 1);
        ef_synth_renderer_free(ren);
        ef_image_free(im);
        ef_image_free(out);
        ef_fapmap_free(map);
    }
    ef_judge_free(jn);
    /* the report: the section, the table's happy row, the figures, judge.tsv's rows */
    char rep[800];
    snprintf(rep, sizeof rep, "%s/report", root);
    assert_int_equal(ef_eval_write_report(r, rep), 0);
    static const char *const files[] = {"judge.tsv", "judge_confusion.png", "judge_confusion_real.png", "judge_grid.png",
                                        "judge_grid_real.png", "index.html"};
    char *html = NULL;
    size_t len = 0;
    for (int i = 0; i < 6; i++) {
        snprintf(p, sizeof p, "%s/%s", rep, files[i]);
        assert_true(ef_is_file(p)); /* the last one: index.html, read below */
    }
    html = ef_read_file(p, 1 << 22, &len);
    assert_non_null(html);
    assert_non_null(strstr(html, "<h2>Table II by the judge</h2>"));
    char want[200];
    snprintf(want, sizeof want, "<td>75.0%% (%d/%d)</td><td>97.1%%</td>", NLONDON - 1, NLONDON);
    assert_non_null(strstr(html, want));
    free(html);
    snprintf(p, sizeof p, "%s/judge.tsv", rep);
    char *tsv = ef_read_file(p, 1 << 22, &len);
    assert_non_null(tsv);
    int lines = 0;
    for (size_t k = 0; k < len; k++) lines += tsv[k] == '\n';
    assert_int_equal(lines, 1 + j->n);
    free(tsv);

    /* given faces: a London image (points beside it as .tem), a folder, a sequence id */
    char face[1200];
    snprintf(face, sizeof face, "%s/faces/frl-london/neutral/010_03.jpg", data);
    const char *faces[2] = {face, "L001_happy"};
    jo.faces = faces;
    jo.n_faces = 2;
    assert_int_equal(ef_eval_judge(r, &jo), 0);
    assert_int_equal(r->judge->n_faces, 2);
    assert_int_equal(count_kind(r->judge, 0, 0, "S", r), 2);
    assert_int_equal(count_kind(r->judge, 0, 1, "S", r), 2);
    /* a face without points, a name that is nothing: errors naming them */
    snprintf(face, sizeof face, "%s/faces/frl-london/smiling/010_08.jpg", data);
    jo.n_faces = 1;
    assert_int_equal(ef_eval_judge(r, &jo), EF_ERR_NOTFOUND);
    assert_non_null(strstr(ef_error_message(), "010_08.jpg: no 68 points beside it"));
    faces[0] = "no_such_face";
    assert_int_equal(ef_eval_judge(r, &jo), EF_ERR_NOTFOUND);
    assert_non_null(strstr(ef_error_message(), "no_such_face: no such sequence"));
    assert_int_equal(ef_eval_judge_check(root, &jo), EF_ERR_NOTFOUND); /* the front end's early check says the same */
    assert_non_null(strstr(ef_error_message(), "no_such_face: no such sequence"));
    faces[0] = "L002_happy";
    assert_int_equal(ef_eval_judge_check(root, &jo), 0);
    ef_eval_result_free(r);
    ef_remove_tree(root);
}

/* A corpus without frames and no face given: an input error that says what to give. */
EF_TEST(test_no_face_to_render_on)
{
    char root[600];
    snprintf(root, sizeof root, "%s", ef_test_tmpdir("evaljudge_noface"));
    make_corpus(root, NULL);
    EfEvalResult *r = train_and_eval(root);
    assert_int_equal(ef_eval_judge(r, NULL), EF_ERR_USAGE);
    assert_non_null(strstr(ef_error_message(), "no face is given (--judge-face"));
    assert_null(r->judge);
    ef_eval_result_free(r);
    ef_remove_tree(root);
}

EF_TEST_MAIN(test_tally_by_hand, test_real_faces_corpus, test_no_face_to_render_on)
