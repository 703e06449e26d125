/* Tests for `emofap simulate`: deterministic by seed, documented prototypes, clean errors. */
#include "tests/testutil.h"

#include <math.h>

#include "core/corpus.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/obs.h"
#include "core/stats.h"
#include "raters/raters.h"
#include "trainer/corpus_train.h"
#include "trainer/simulate.h"

static char *slurp(const char *path)
{
    char *s = ef_read_file(path, 1u << 26, NULL);
    assert_non_null(s);
    return s;
}

static void test_same_seed_same_corpus_other_seed_differs(void **state)
{
    (void)state;
    char a[600], b[600], c[600], pa[700], pb[700], pc[700];
    snprintf(a, sizeof a, "%s/a", ef_test_tmpdir("sim"));
    snprintf(b, sizeof b, "%s/b", ef_test_tmpdir("sim"));
    snprintf(c, sizeof c, "%s/c", ef_test_tmpdir("sim"));
    assert_int_equal(ef_test_emofap(NULL, 0, "simulate %s --subjects 3 --seed 7 >/dev/null", a), 0);
    assert_int_equal(ef_test_emofap(NULL, 0, "simulate %s --subjects 3 --seed 7 >/dev/null", b), 0);
    assert_int_equal(ef_test_emofap(NULL, 0, "simulate %s --subjects 3 --seed 8 >/dev/null", c), 0);
    snprintf(pa, sizeof pa, "%s/seq/P002_happy/obs.csv", a);
    snprintf(pb, sizeof pb, "%s/seq/P002_happy/obs.csv", b);
    snprintf(pc, sizeof pc, "%s/seq/P002_happy/obs.csv", c);
    char *sa = slurp(pa), *sb = slurp(pb), *sc = slurp(pc);
    assert_string_equal(sa, sb);
    assert_true(strcmp(sa, sc) != 0);
    free(sa);
    free(sb);
    free(sc);
    EfCorpus *corp = ef_corpus_open(a);
    assert_non_null(corp);
    assert_int_equal(ef_corpus_count(corp), 18);
    ef_corpus_free(corp);
}

/* At the apex every large prototype FAP shows with its sign: the last frame is
 * (f_k + b_k) s + noise with s >= 0.53, b_k ~ N(0, 10) and noise sd <= 30, so a FAP with
 * |f_k| >= 100 is beyond 0.3 |f_k| in every draw (0.53 * 100 - 30 - 20 > 0.3 * 100 needs
 * 3 sd of both; checked on 3 subjects); the evaluation/activation signs follow the circumplex
 * point; at frame 1 everything is near 0. */
static void test_apex_follows_prototypes(void **state)
{
    (void)state;
    char root[600], p[700];
    snprintf(root, sizeof root, "%s/s", ef_test_tmpdir("sim"));
    assert_int_equal(ef_test_emofap(NULL, 0, "simulate %s --subjects 3 >/dev/null", root), 0);
    const EfSimProto *pr;
    int np = ef_trainer_sim_prototypes(&pr);
    for (int subj = 1; subj <= 3; subj++)
        for (int e = 0; e < np; e++) {
            EfObs *o = NULL;
            snprintf(p, sizeof p, "%s/seq/P%03d_%s/obs.csv", root, subj, pr[e].name);
            assert_int_equal(ef_obs_read(p, &o), 0);
            const double *last = o->x + (size_t)(o->n - 1) * EF_OBS_DIM, *first = o->x;
            assert_true(last[0] * pr[e].e > 0 && last[1] * pr[e].a > 0);
            for (int k = 0; k < EF_OBS_NFAP; k++) {
                assert_true(fabs(first[2 + k]) < 4 * pr[e].noise[k] + 1);
                if (fabs(pr[e].fap[k]) >= 100) assert_true(last[2 + k] * pr[e].fap[k] > 0.3 * pr[e].fap[k] * pr[e].fap[k]);
            }
            ef_obs_free(o);
        }
}

static void test_bad_usage_exits_2_and_writes_nothing(void **state)
{
    (void)state;
    char root[600], err[2048];
    snprintf(root, sizeof root, "%s/x", ef_test_tmpdir("sim"));
    assert_int_equal(ef_test_emofap(err, sizeof err, "simulate %s --subjects 0", root), 2);
    assert_non_null(strstr(err, "--subjects"));
    assert_false(ef_is_dir(root));
    assert_int_equal(ef_test_emofap(err, sizeof err, "simulate %s --frames 9:3", root), 2);
    assert_int_equal(ef_test_emofap(err, sizeof err, "simulate"), 2);
    /* an existing non-empty folder is refused without --force */
    assert_int_equal(ef_test_emofap(NULL, 0, "simulate %s --subjects 1 >/dev/null", root), 0);
    assert_int_equal(ef_test_emofap(err, sizeof err, "simulate %s --subjects 1 >/dev/null", root), 2);
    assert_non_null(strstr(err, "not empty"));
}


/* The kernel against closed forms. With zero noise: before the onset every value is exactly 0;
 * at the last frame (apex, t1 <= 1) FAP_k = (f_k + b_k) s with b_k ~ N(0, 10) and
 * s ~ U(0.53, 1.60), so over many sequences its mean is f_k (0.53 + 1.60) / 2 and its variance
 * f_k^2 (1.07)^2 / 12 + 100 E[s^2]; with noise sd 7 the frames before the onset have sd 7. */
static void test_kernel_closed_forms(void **state)
{
    (void)state;
    EfSimProto p;
    memset(&p, 0, sizeof p);
    p.name = "x";
    p.e = 0.5;
    p.a = -0.5;
    for (int k = 0; k < EF_OBS_NFAP; k++) p.fap[k] = 100.0 * (k + 1);
    EfSimRng r;
    ef_trainer_sim_seed(&r, 42);
    enum { N = 40, REPS = 4000 };
    static double x[N * EF_OBS_DIM];
    double sum[EF_OBS_NFAP] = {0}, sum2[EF_OBS_NFAP] = {0};
    const double lo = ef_trainer_sim_intensity[0], hi = ef_trainer_sim_intensity[1];
    for (int rep = 0; rep < REPS; rep++) {
        assert_int_equal(ef_trainer_sim_sequence(&r, &p, N, x), 0);
        for (int k = 0; k < EF_OBS_NFAP; k++) assert_true(x[2 + k] == 0.0); /* frame 1: u = 0 < t0 */
        const double *last = x + (size_t)(N - 1) * EF_OBS_DIM;
        for (int k = 0; k < EF_OBS_NFAP; k++) {
            sum[k] += last[2 + k];
            sum2[k] += last[2 + k] * last[2 + k];
        }
    }
    const double es = (lo + hi) / 2, es2 = (lo * lo + lo * hi + hi * hi) / 3;
    for (int k = 0; k < EF_OBS_NFAP; k++) {
        double mean = sum[k] / REPS, var = sum2[k] / REPS - mean * mean;
        double want_var = p.fap[k] * p.fap[k] * (es2 - es * es) + 100 * es2;
        assert_true(fabs(mean - p.fap[k] * es) < 4 * sqrt(want_var / REPS));
        assert_true(fabs(var / want_var - 1) < 0.1);
    }
    /* noise only */
    memset(p.fap, 0, sizeof p.fap);
    for (int k = 0; k < EF_OBS_NFAP; k++) p.noise[k] = 7;
    double s2 = 0;
    long cnt = 0;
    for (int rep = 0; rep < 2000; rep++) {
        assert_int_equal(ef_trainer_sim_sequence(&r, &p, N, x), 0);
        for (int t = 0; t < 4; t++) /* before the earliest onset (t0 >= 0.10): noise only */
            for (int k = 0; k < EF_OBS_NFAP; k++) {
                s2 += x[t * EF_OBS_DIM + 2 + k] * x[t * EF_OBS_DIM + 2 + k];
                cnt++;
            }
    }
    assert_true(fabs(sqrt(s2 / cnt) / 7 - 1) < 0.03);
    assert_int_equal(ef_trainer_sim_sequence(&r, &p, 0, x), EF_ERR_RANGE);
}

/* The prototypes are the documented composition of the measured windows (docs/simulate.md,
 * "Where the numbers come from"): the window peaks (90th percentile toward the median) printed
 * by scripts/measure_simulate.py (against fapgen's chosen neutral, its default), copied here,
 * recombined by the documented rule for each emotion, must give the library's table. Columns:
 * FAP 3 19 21 31 33 35 37 51 52 53 59 61. */
enum { F3, F19, F21, F31, F33, F35, F37, F51, F52, F53, F59, F61 };
static void test_prototypes_are_the_documented_values(void **state)
{
    (void)state;
    static const double smile[12] = {253.5, 386.0, -202.0, -40.0, -55.0, -63.5, -33.5, -271.0, -390.5, 260.0, 373.5, 66.5};
    static const double surprise[12] = {390.5, -457.0, -179.0, 114.4, 196.0, 169.4, -27.1, -102.1, -529.7, 22.6, -218.1, -14.0};
    static const double jawdrop[12] = {871.0, -277.2, 136.0, 42.0, 82.0, 83.1, 54.7, -50.7, -1304.0, 14.0, -540.0, 17.0};
    static const double browsup[12] = {-148.2, -394.0, -193.0, 152.1, 202.0, 198.3, -36.1, 99.7, -43.2, 20.1, 72.6, -11.1};
    static const double scowl[12] = {-501.0, -351.5, 255.0, -51.0, -74.5, -46.5, -13.0, -74.5, 303.0, -15.0, 256.5, -5.0};
    static const double noise[12] = {23.1, 31.5, 26.5, 3.4, 1.9, 3.2, 8.7, 9.7, 9.6, 8.2, 11.3, 5.8};
    double want[6][12] = {{0}};
    /* happy: single_face's smile as measured (a full smile) */
    for (int k = 0; k < 12; k++) want[0][k] = smile[k];
    /* surprise: the window as measured, with the jaw-drop window's jaw and lower lip (AU 27) */
    for (int k = 0; k < 12; k++) want[1][k] = surprise[k];
    want[1][F3] = jawdrop[F3];
    want[1][F52] = jawdrop[F52];
    want[1][F59] = jawdrop[F59];
    /* fear: AU 1 (brows-up inner brow) + 2 (brows-up) + a full AU 4 (anger's, below) on the
     * middle and outer brow, squeeze 80; AU 5 the surprise's; AU 7 a quarter of the scowl's
     * lower lid; the upper lip the surprise's; the jaw, lower lip and corners halfway between
     * the surprise window's (AU 26) and the jaw-drop window's (AU 27); 20 (the smile's stretch) */
    want[2][F31] = browsup[F31];
    for (int k = F33; k <= F35; k++) want[2][k] = browsup[k] + 2.5 * scowl[k];
    want[2][F37] = 80.0;
    want[2][F19] = surprise[F19];
    want[2][F21] = 0.25 * scowl[F21];
    want[2][F51] = surprise[F51];
    want[2][F3] = 0.5 * (surprise[F3] + jawdrop[F3]);
    want[2][F52] = 0.5 * (surprise[F52] + jawdrop[F52]);
    want[2][F59] = 0.5 * (surprise[F59] + jawdrop[F59]);
    want[2][F53] = smile[F53];
    /* anger: the scowl's lids and lips, its brows x 2.5 with the inner brow as low as the
     * middle, squeeze +80, its chin raise x 1.6, AU 23's narrowing -100 (choices) */
    for (int k = F19; k <= F53; k++) want[3][k] = scowl[k];
    for (int k = F31; k <= F35; k++) want[3][k] = 2.5 * scowl[k];
    want[3][F31] = 2.5 * scowl[F33]; /* AU 4 lowers the inner brow most: as far as the middle */
    want[3][F37] = 80.0;
    want[3][F52] = 1.6 * scowl[F52]; /* AU 17 + 24 at a posed apex's strength */
    want[3][F53] = -100.0;
    /* disgust: AU 9 lowers the brows' medial part: the scowl's inner and middle brow (outer brow
     * and squeeze 0); the scowl's lower lid, nose 2.5 x the smile's, upper lip 1.6 x the smile's,
     * AU 16 -200, AU 15 -200 */
    want[4][F31] = scowl[F31];
    want[4][F33] = scowl[F33];
    want[4][F21] = scowl[F21];
    want[4][F61] = 2.5 * smile[F61];
    want[4][F51] = 1.6 * smile[F51];
    want[4][F52] = -200.0;
    want[4][F59] = -200.0;
    /* sadness: AU 1 (1.4 x brows-up's inner brow) + AU 4 (scowl brows, outer x 2, squeeze 40)
     * + AU 17 (1.5 x the scowl's chin raise) + AU 15 (-250) + drooping lids (+150) */
    want[5][F31] = 1.4 * browsup[F31];
    want[5][F33] = scowl[F33];
    want[5][F35] = 2 * scowl[F35];
    want[5][F37] = 40.0;
    want[5][F52] = 1.5 * scowl[F52];
    want[5][F19] = 150.0;
    want[5][F59] = -250.0;
    static const char *names[6] = {"happy", "surprise", "fear", "anger", "disgust", "sadness"};
    const EfSimProto *p;
    assert_int_equal(ef_trainer_sim_prototypes(&p), 6);
    for (int i = 0; i < 6; i++) {
        assert_string_equal(p[i].name, names[i]);
        for (int k = 0; k < 12; k++) {
            if (fabs(p[i].fap[k] - want[i][k]) > 1e-9) fail_msg("%s FAP column %d: %g, documented %g", names[i], k, p[i].fap[k], want[i][k]);
            assert_true(p[i].noise[k] == noise[k]);
        }
    }
}

/* Each prototype against the FACS table of its emotion (docs/simulate.md): every action unit
 * the emotion's prototype lists moves its FAPs in the direction FACS describes, by at least a
 * visible amount: for the measured ones at least the real window's median (the apex is a
 * full expression, CK+'s last frame), for the others at least the floor of the table below.
 * Independent of how the table was made: only signs and FACS' descriptions. */
typedef struct {
    const char *emotion, *au;
    int fap; /* column */
    double at_least; /* signed: the FAP is >= it when positive, <= it when negative */
} FacsCue;
static void test_prototypes_show_their_action_units(void **state)
{
    (void)state;
    static const FacsCue cues[] = {
        {"happy", "AU 12 corners up", F59, 337.0},      /* single_face's smile, window median */
        {"happy", "AU 12 corners out", F53, 248.0},
        {"happy", "AU 6 lids narrowed", F19, 100.0},
        {"surprise", "AU 1 inner brow up", F31, 89.0},  /* the webcam surprise, window medians */
        {"surprise", "AU 2 outer brow up", F35, 153.5},
        {"surprise", "AU 5 upper lid up", F19, -265.0},
        {"surprise", "AU 27 jaw drop", F3, 843.0},      /* the jaw-drop window, medians */
        {"surprise", "AU 27 lower lip down", F52, -1238.5},
        {"surprise", "AU 27 corners down", F59, -496.0},
        {"fear", "AU 1 inner brow up", F31, 50.0},
        {"fear", "AU 2 outer brow up", F35, 30.0},
        {"fear", "AU 4 brows together", F37, 20.0},
        {"fear", "AU 5 upper lid up", F19, -265.0},
        {"fear", "AU 7 lower lid up", F21, 50.0},
        {"fear", "AU 20 lips stretched", F53, 150.0},
        {"fear", "AU 26 jaw drop", F3, 328.0},
        {"anger", "AU 4 inner brow down", F31, -100.0},
        {"anger", "AU 4 brow down", F33, -100.0},
        {"anger", "AU 4 brows together", F37, 40.0},
        {"anger", "AU 5 upper lid up", F19, -290.0},    /* the scowl, window medians */
        {"anger", "AU 7 lower lid up", F21, 202.0},
        {"anger", "AU 17/24 lower lip pressed up", F52, 273.5},
        {"anger", "AU 23 lips narrowed", F53, -50.0},
        {"disgust", "AU 9 brow down", F31, -30.0},
        {"disgust", "AU 9 nose wings up and out", F61, 100.0},
        {"disgust", "AU 9 lower lids up", F21, 100.0},
        {"disgust", "AU 10 upper lip up", F51, -256.0}, /* at least the smile's raise */
        {"disgust", "AU 16 lower lip down", F52, -100.0},
        {"disgust", "AU 15 corners down", F59, -100.0},
        {"sadness", "AU 1 inner brow up", F31, 128.0},  /* brows-up, window median */
        {"sadness", "AU 4 outer brow down", F35, -30.0},
        {"sadness", "AU 4 brows together", F37, 20.0},
        {"sadness", "AU 15 corners down", F59, -150.0},
        {"sadness", "AU 17 lower lip up", F52, 273.5},  /* the scowl's, window median */
        {"sadness", "upper lids droop", F19, 100.0},
    };
    const EfSimProto *p;
    const int np = ef_trainer_sim_prototypes(&p);
    for (size_t c = 0; c < sizeof cues / sizeof cues[0]; c++) {
        const EfSimProto *e = NULL;
        for (int i = 0; i < np; i++)
            if (!strcmp(p[i].name, cues[c].emotion)) e = &p[i];
        assert_non_null(e);
        const double v = e->fap[cues[c].fap], w = cues[c].at_least;
        if (w > 0 ? v < w : v > w) fail_msg("%s: %s: FAP %d is %g, FACS wants %s %g", cues[c].emotion, cues[c].au, ef_obs_fap_ids[cues[c].fap], v, w > 0 ? ">=" : "<=", w);
    }
    /* what tells the emotions apart: fear's brows lower, closer and straighter than surprise's
     * (AU 4: the inner brow highest, surprise's outer brow above its inner);
     * anger's upper lids up, sadness' down; disgust's jaw closed, surprise's open; fear's
     * mouth stretched sideways (AU 20) and less wide open than surprise's (26, not 27); disgust's
     * brows lowered only medially (AU 9), anger's outer brow down and the brows drawn together
     * (AU 4) */
    const EfSimProto *sur = &p[1], *fea = &p[2], *ang = &p[3], *dis = &p[4], *sad = &p[5];
    assert_true(fea->fap[F33] < sur->fap[F33] && fea->fap[F37] > sur->fap[F37]);
    assert_true(fea->fap[F31] > fea->fap[F35] && sur->fap[F35] > sur->fap[F31]);
    assert_true(ang->fap[F19] < 0 && sad->fap[F19] > 0);
    assert_true(fabs(dis->fap[F3]) < 50 && sur->fap[F3] > 300);
    assert_true(fea->fap[F3] < sur->fap[F3] && fea->fap[F53] > sur->fap[F53] + 100);
    assert_true(dis->fap[F35] > ang->fap[F35] + 100 && dis->fap[F37] < ang->fap[F37] - 40);
    /* anger's AU 4 lowers the inner brow at least as far as the middle one (FACS: its emphasis is
     * on the inner brow; level or a V with the squeeze, never the inner end above the middle) */
    assert_true(ang->fap[F31] <= ang->fap[F33] && ang->fap[F33] < ang->fap[F35]);
}

/* The synthesized apex reaches the extracted one: models trained on a simulated corpus (as make
 * demo trains them), synthesized by MLPG from an (E, A) curve rising to each emotion's
 * circumplex point, end within 30 % of the mean apex (last frame) of that emotion's training
 * sequences, with its sign, for every FAP whose prototype is at least 100 FAPU, and the median
 * of those ratios within 0.85-1.10 (measured 2026-12-23: 0.77-1.28, median 0.95, 36 FAPs; the
 * issue's "about half the extracted amplitude" would fail here). */
static void test_synthesized_apex_reaches_the_prototype(void **state)
{
    (void)state;
    char root[600], models[700], curve[700], fap[700];
    const char *dir = ef_test_tmpdir("sim-synth");
    snprintf(root, sizeof root, "%s/c", dir);
    snprintf(models, sizeof models, "%s/m", dir);
    snprintf(curve, sizeof curve, "%s/curve.csv", dir);
    snprintf(fap, sizeof fap, "%s/out.fap", dir);
    assert_int_equal(ef_test_emofap(NULL, 0, "simulate %s --subjects 12 --seed 1 >/dev/null", root), 0);
    assert_int_equal(ef_test_emofap(NULL, 0, "train %s -o %s --split train --deltas >/dev/null 2>&1", root, models), 0);
    const EfSimProto *p;
    const int np = ef_trainer_sim_prototypes(&p);
    /* the extracted apex: the mean last frame of each emotion's training sequences */
    double mean[8][12] = {{0}};
    int cnt[8] = {0};
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    for (int i = 0; i < ef_corpus_count(c); i++) {
        const EfCorpusSeq *q = ef_corpus_seq(c, i);
        if (strcmp(q->split, "train")) continue;
        for (int e = 0; e < np; e++) {
            if (strcmp(q->emotion, p[e].name)) continue;
            char path[900];
            snprintf(path, sizeof path, "%s/seq/%s/obs.csv", root, q->id);
            EfObs *o = NULL;
            assert_int_equal(ef_obs_read(path, &o), 0);
            for (int k = 0; k < 12; k++) mean[e][k] += o->x[(size_t)(o->n - 1) * EF_OBS_DIM + 2 + k];
            cnt[e]++;
            ef_obs_free(o);
        }
    }
    ef_corpus_free(c);
    double ratio[8 * 12];
    int nr = 0;
    for (int e = 0; e < np; e++) {
        char text[8192];
        size_t u = (size_t)snprintf(text, sizeof text, "frame,time,evaluation,activation\n");
        for (int t = 1; t <= 45; t++) { /* 5 neutral frames, a 30-frame smoothstep, 10 held */
            double g = (t - 5) / 30.0;
            g = g <= 0 ? 0 : g >= 1 ? 1 : g * g * (3 - 2 * g);
            u += (size_t)snprintf(text + u, sizeof text - u, "%d,%.4f,%.4f,%.4f\n", t, (t - 1) / 25.0, p[e].e * g, p[e].a * g);
        }
        ef_test_write(curve, text);
        remove(fap);
        assert_int_equal(ef_test_emofap(NULL, 0, "synth %s --emotion %s --trace %s -o %s --method mlpg --iters 0 >/dev/null 2>&1",
                                        models, p[e].name, curve, fap),
                         0);
        EfFapSeq *f = NULL;
        assert_int_equal(ef_fap_read(fap, &f), 0);
        double apex[12];
        ef_fap_get12(f, f->n_frames - 1, apex);
        assert_true(cnt[e] >= 4);
        for (int k = 0; k < 12; k++) {
            const double want = mean[e][k] / cnt[e];
            if (fabs(p[e].fap[k]) < 100) continue;
            if (!(apex[k] * want > 0 && fabs(apex[k] - want) <= 0.30 * fabs(want)))
                fail_msg("%s FAP %d: synthesized apex %g, extracted (training apex mean) %g", p[e].name, ef_obs_fap_ids[k], apex[k], want);
            ratio[nr++] = apex[k] / want;
        }
        ef_fap_free(f);
    }
    assert_true(nr >= 20);
    const double med = ef_stats_median(ratio, nr);
    if (med < 0.85 || med > 1.10) fail_msg("median synthesized / extracted apex %g over %d FAPs", med, nr);
}

/* The library driver writes the corpus the CLI writes (same seed, same bytes). */
static void test_library_driver_matches_cli(void **state)
{
    (void)state;
    char a[600], b[600], pa[700], pb[700];
    snprintf(a, sizeof a, "%s/lib", ef_test_tmpdir("sim"));
    snprintf(b, sizeof b, "%s/cli", ef_test_tmpdir("sim"));
    EfSimParams prm;
    ef_trainer_sim_defaults(&prm);
    prm.subjects = 2;
    prm.seed = 5;
    int nseq = 0, ntest = 0;
    assert_int_equal(ef_trainer_sim_corpus(a, &prm, &nseq, &ntest), 0);
    assert_int_equal(nseq, 12);
    assert_int_equal(ef_test_emofap(NULL, 0, "simulate %s --subjects 2 --seed 5 >/dev/null", b), 0);
    snprintf(pa, sizeof pa, "%s/seq/P002_fear/obs.csv", a);
    snprintf(pb, sizeof pb, "%s/seq/P002_fear/obs.csv", b);
    char *sa = slurp(pa), *sb = slurp(pb);
    assert_string_equal(sa, sb);
    free(sa);
    free(sb);
    prm.subjects = 0;
    assert_int_equal(ef_trainer_sim_corpus(a, &prm, NULL, NULL), EF_ERR_RANGE);
}

/* --raters K: K traces per sequence, each late by its rater's lag (raters.txt), the last one
 * bad; the raters module finds each good rater's lag against the sequence's own faps.fap:
 * within 8 frames (0.32 s) in every sequence (24-28 s: one onset and four apex bumps; 6 was
 * the largest error seen, docs/raters.md has the spread) and, the median over the six
 * sequences, within two frames (1.9 seen); EWE weighs the
 * bad rater least. obs.csv holds the truth: the (E, A) at the face's time. A
 * corpus trained from obs.csv files with a fusion record records it in its models. */
static void test_raters_late_by_their_lags(void **state)
{
    (void)state;
    char root[600], path[800];
    snprintf(root, sizeof root, "%s/raters", ef_test_tmpdir("sim-raters"));
    EfSimParams prm;
    ef_trainer_sim_defaults(&prm);
    prm.subjects = 1;
    prm.raters = 4;
    prm.frames_min = 600;
    prm.frames_max = 700;
    prm.seed = 3;
    int nseq = 0;
    assert_int_equal(ef_trainer_sim_corpus(root, &prm, &nseq, NULL), 0);
    assert_int_equal(nseq, 6);
    /* raters.txt: r1..r4 with their lags, stratified over 0.5..5 s */
    snprintf(path, sizeof path, "%s/raters.txt", root);
    char *txt = slurp(path);
    assert_non_null(txt);
    double lag[4];
    const char *p = strchr(txt, '\n') + 1;
    for (int j = 0; j < 4; j++) {
        char name[8];
        double g, ji, dr;
        assert_int_equal(sscanf(p, "%7s %lf %lf %lf %lf", name, &lag[j], &g, &ji, &dr), 5);
        assert_true(lag[j] >= 0.5 + 1.125 * j - 1e-9 && lag[j] <= 0.5 + 1.125 * (j + 1) + 1e-9);
        p = strchr(p, '\n') + 1;
    }
    free(txt);
    EfCorpus *c = ef_corpus_open(root);
    assert_non_null(c);
    EfRatersOptions o;
    ef_raters_options_default(&o);
    double found[3][6];
    for (int i = 0; i < ef_corpus_count(c); i++) {
        EfRatersResult *r = NULL;
        const char *id = ef_corpus_seq(c, i)->id;
        assert_int_equal(ef_raters_seq(c, id, NULL, NULL, &o, &r), 0);
        assert_int_equal(r->k, 4);
        assert_int_equal(r->lag_used, EF_RATERS_LAG_FACE);
        for (int j = 0; j < 3; j++) {
            found[j][i] = r->rater[j].lag_s;
            if (fabs(r->rater[j].lag_s - lag[j]) > 8.0 / 25 + 1e-9)
                fail_msg("%s r%d: lag %.3f s, true %.3f s", id, j + 1, r->rater[j].lag_s, lag[j]);
        }
        for (int j = 0; j < 3; j++) assert_true(r->rater[3].weight[0] < r->rater[j].weight[0]);
        ef_raters_result_free(r);
        /* a fusion record beside each obs.csv, as fapgen would write (here: as simulated) */
        snprintf(path, sizeof path, "%s/seq/%s/obs.fusion", root, id);
        char rec[256];
        snprintf(rec, sizeof rec, "emofap-fusion 1\nfuse %s\nlag auto\nlag_used face\nmeasure pearson\nraters 1\nrater r1 0 1 1\n",
                 i == 5 ? "mean" : "ewe");
        ef_test_write(path, rec);
    }
    ef_corpus_free(c);
    for (int j = 0; j < 3; j++) { /* the median over the six sequences */
        const double med = ef_stats_median(found[j], 6);
        if (fabs(med - lag[j]) > 2.0 / 25 + 1e-9) fail_msg("r%d: median lag %.3f s, true %.3f s", j + 1, med, lag[j]);
    }
    /* the models record how their training (E, A) were made */
    snprintf(path, sizeof path, "%s/models", root);
    EfCorpusTrainOpts to;
    ef_corpus_train_opts_default(&to);
    to.split = "all";
    to.train.max_iters = 2;
    to.train.n_states = 2;
    to.train.n_mix_e = to.train.n_mix_v = 1;
    assert_int_equal(ef_corpus_train(root, path, &to, NULL), 0);
    EfSsdbn *m = NULL;
    snprintf(path, sizeof path, "%s/models/happy.ssdbn", root);
    assert_int_equal(ef_ssdbn_read(path, &m), 0);
    assert_string_equal(ef_ssdbn_traces(m), "fuse=ewe lag=auto");
    ef_ssdbn_free(m);
    ef_remove_tree(root);
}

EF_TEST_MAIN(test_same_seed_same_corpus_other_seed_differs, test_apex_follows_prototypes,
             test_bad_usage_exits_2_and_writes_nothing, test_kernel_closed_forms,
             test_prototypes_are_the_documented_values, test_prototypes_show_their_action_units,
             test_synthesized_apex_reaches_the_prototype, test_library_driver_matches_cli,
             test_raters_late_by_their_lags)
