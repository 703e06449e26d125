/* emofap judge's face finder and points lookup (cli/cmd_judge.c): a synthesized face whose
 * mouth is opened wider than the tracker's training faces (the surprise prototype's jaw drop
 * rendered on single_face) is found, by the retry with robust point weights, where the face
 * is drawn; --landmarks DIR reads NAME.tem when there is no NAME.pts. */
#include "tests/testutil.h"
#include "tests/render_util.h"

#include <math.h>

#include "eval/judge.h"
#include "trainer/simulate.h"
#include "tracker/tracker.h"

/* overlap (intersection over union) of two square judge boxes */
static double box_iou(const EfJudgeBox *a, const EfJudgeBox *b)
{
    const double w = fmin(a->cx + a->side / 2, b->cx + b->side / 2) - fmax(a->cx - a->side / 2, b->cx - b->side / 2);
    const double h = fmin(a->cy + a->side / 2, b->cy + b->side / 2) - fmax(a->cy - a->side / 2, b->cy - b->side / 2);
    const double in = w > 0 && h > 0 ? w * h : 0;
    return in / (a->side * a->side + b->side * b->side - in);
}

/* the surprise prototype's apex (trainer/simulate.c) rendered on single_face's first frame */
static EfImage *surprise_render(const char *data, EfShape *drawn)
{
    const EfSimProto *p;
    const int n = ef_trainer_sim_prototypes(&p);
    int k = 0;
    while (k < n && strcmp(p[k].name, "surprise") != 0) k++;
    assert_true(k < n);
    EfShape neutral;
    EfImage *img;
    EfSynthRenderer *r = single_face_renderer(data, &neutral, &img);
    EfFapMap *map = NULL;
    assert_int_equal(ef_fapmap_read(EF_SOURCE_DIR "/sample_data/models/default.fapmap", &map), 0);
    EfImage *out = ef_image_clone(img);
    assert_non_null(out);
    assert_int_equal(ef_synth_renderer_fap(r, map, p[k].fap, out, NULL), 0);
    *drawn = *ef_synth_renderer_drawn_shape(r);
    ef_fapmap_free(map);
    ef_synth_renderer_free(r);
    ef_image_free(img);
    return out;
}

EF_TEST(test_open_mouth_found_where_drawn)
{
    EF_TEST_REQUIRE_DATA(data);
    char err[8192], path[4096];
    EfShape drawn;
    EfImage *out = surprise_render(data, &drawn);
    const char *dir = ef_test_tmpfile("judge-find", "surprise.png", path, sizeof path);
    assert_int_equal(ef_image_write(path, out), 0);
    /* the tracker alone, and with robust point weights: the second is the judge's retry */
    EfTracker *t = ef_tracker_load(EF_SOURCE_DIR "/sample_data/models/tracker.efasm");
    assert_non_null(t);
    EfImage *g = ef_image_to_gray(out);
    assert_non_null(g);
    EfShape s;
    const int plain = ef_tracker_detect(t, g, &s, NULL, NULL);
    if (plain == EF_ERR_NOFACE) fprintf(stderr, "the plain detection rejects the render: %s\n", ef_error_message());
    ef_tracker_set_robust(t, 1);
    assert_int_equal(ef_tracker_detect(t, g, &s, NULL, NULL), 0);
    EfJudgeBox found, want;
    assert_int_equal(ef_judge_box_from_shape(&s, &found), 0);
    assert_int_equal(ef_judge_box_from_shape(&drawn, &want), 0);
    const double iou = box_iou(&found, &want);
    fprintf(stderr, "the robust fit's crop vs the drawn points' crop: IoU %.3f\n", iou);
    assert_true(iou > 0.75); /* the rule's own agreement with face-api's detector: median 0.84-0.92 */
    ef_image_free(g);
    ef_tracker_free(t);
    ef_image_free(out);
    /* emofap judge finds it (exit 0, not "skipped") and reads it surprised */
    char rows[4096];
    snprintf(rows, sizeof rows, "%s/rows.tsv", dir);
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge %s > %s", path, rows), 0);
    char *text = ef_read_file(rows, 1 << 20, NULL);
    assert_true(text && strstr(text, "\tsurprised\n"));
    free(text);
    ef_remove_tree(dir);
}

EF_TEST(test_landmarks_dir_reads_tem)
{
    EF_TEST_REQUIRE_DATA(data);
    char err[8192], rows[4096];
    const char *dir = ef_test_tmpfile("judge-tem", "rows.tsv", rows, sizeof rows);
    /* London's neutral folder holds NNN_03.jpg beside NNN_03.tem (no .pts); the smiling face
     * 002_08 has neither there: skipped, both names said */
    assert_int_equal(ef_test_emofap(err, sizeof err,
                                    "judge %s/faces/frl-london/neutral/001_03.jpg %s/faces/frl-london/smiling/002_08.jpg "
                                    "--landmarks %s/faces/frl-london/neutral > %s",
                                    data, data, data, rows),
                     2);
    assert_non_null(strstr(err, "002_08.pts: no such file (nor a .tem of that name)"));
    char *text = ef_read_file(rows, 1 << 20, NULL);
    assert_true(text && strstr(text, "001_03.jpg\t") && strstr(text, "\tneutral\n") && !strstr(text, "002_08.jpg"));
    free(text);
    /* the points read are the .tem's: the same probabilities as the .tem given as a file */
    char one[4096];
    snprintf(one, sizeof one, "%s/one.tsv", dir);
    assert_int_equal(ef_test_emofap(err, sizeof err, "judge %s/faces/frl-london/neutral/001_03.jpg --landmarks %s/faces/frl-london/neutral/001_03.tem > %s",
                                    data, data, one),
                     0);
    char *a = ef_read_file(rows, 1 << 20, NULL), *b = ef_read_file(one, 1 << 20, NULL);
    assert_non_null(a);
    assert_non_null(b);
    assert_string_equal(strchr(a, '\n'), strchr(b, '\n'));
    free(a);
    free(b);
    ef_remove_tree(dir);
}

EF_TEST_MAIN(test_open_mouth_found_where_drawn, test_landmarks_dir_reads_tem)
