/* Tests the gradient profiles' contrast floor (issue 22, session 10): each profile is divided by
 * (its mean |g| + eps), eps stored in the model file's profile_eps line (files without it read
 * with 2, the floor until then; docs/tracker.md "Model file"). */
#include "tests/testutil.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/tem.h"
#include "tracker/asm_internal.h"
#include "tracker/profile_internal.h"

#define MODEL EF_SOURCE_DIR "/sample_data/models/tracker.efasm"

/* ef_profile_normalise against the formula computed here. */
static void test_normalise(void **state)
{
    (void)state;
    const double g[5] = {3, -1, 0, 2, -6};
    double out[5];
    for (int k = 0; k < 2; k++) {
        double eps = k ? 0.5 : 2.0, d = (3 + 1 + 0 + 2 + 6) / 5.0 + eps;
        ef_profile_normalise(g, 5, eps, out);
        for (int j = 0; j < 5; j++) assert_true(fabs(out[j] - g[j] / d) < 1e-15);
    }
}

/* The model text without its profile_eps line (if any), and a copy with `line` put before "mean". */
static char *with_line(const char *txt, const char *line)
{
    char *s = ef_strdup(txt);
    assert_non_null(s);
    char *p = strstr(s, "\nprofile_eps ");
    if (p) {
        char *nl = strchr(p + 1, '\n');
        memmove(p, nl, strlen(nl) + 1);
    }
    if (!line) return s;
    char *m = strstr(s, "\nmean\n");
    assert_non_null(m);
    size_t n = strlen(s) + strlen(line) + 2;
    char *o = ef_malloc(n);
    assert_non_null(o);
    snprintf(o, n, "%.*s\n%s%s", (int)(m - s), s, line, m);
    free(s);
    return o;
}

static void test_profile_eps_line(void **state)
{
    (void)state;
    size_t len;
    char *txt = ef_read_file(MODEL, 1 << 26, &len);
    assert_non_null(txt);
    char *old = with_line(txt, NULL); /* a file from before the line: the old floor */
    EfTracker *t = ef_tracker_parse(old, strlen(old), "old.efasm");
    assert_non_null(t);
    assert_true(t->profile_eps == EF_ASM_PROFILE_EPS_V1);
    ef_tracker_free(t);
    char *set = with_line(txt, "profile_eps 0.75");
    t = ef_tracker_parse(set, strlen(set), "set.efasm");
    assert_non_null(t);
    assert_true(t->profile_eps == 0.75);
    char path[4096];
    const char *dir = ef_test_tmpfile("contrast", "m.efasm", path, sizeof path);
    assert_int_equal(ef_tracker_save(t, path), 0); /* saved and read back */
    ef_tracker_free(t);
    t = ef_tracker_load(path);
    assert_non_null(t);
    assert_true(t->profile_eps == 0.75);
    ef_tracker_free(t);
    char *back = ef_read_file(path, 1 << 26, &len);
    assert_non_null(back);
    assert_non_null(strstr(back, "\nprofile_eps 0.75\n"));
    free(back);
    remove(path);
    rmdir(dir);
    static const char *const bad[] = {"profile_eps 0", "profile_eps -1", "profile_eps x", "profile_eps 1 2",
                                      "profile_eps 300", "profile_eps nan"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char *b = with_line(txt, bad[k]);
        assert_null(ef_tracker_parse(b, strlen(b), "bad.efasm"));
        assert_non_null(strstr(ef_error_message(), "bad.efasm:"));
        assert_non_null(strstr(ef_error_message(), "profile_eps"));
        ef_error_clear();
        free(b);
    }
    free(set);
    free(old);
    free(txt);
}

/* A model trained with profile_eps 0.5 (train-tracker --profile-eps) stores it, and its mean
 * profiles are the images' profiles normalised with it: point 8 (the chin) at the finest level,
 * averaged here over the six training faces (no mirrors) from the sampled strips. */
static void test_trainer_profile_eps(void **state)
{
    const char *data = ef_test_shared_data();
    (void)state;
    if (!data) skip();
    EfTrackerTrainParams p;
    ef_tracker_train_params_default(&p);
    assert_true(p.profile_eps == EF_ASM_PROFILE_EPS);
    p.max_modes = 6;
    p.mirror = 0;
    p.profile_eps = 0.5;
    EfTrackerTrainer *tr = ef_tracker_trainer_new(&p);
    assert_non_null(tr);
    const char *ids[] = {"001_03", "002_03", "003_03", "004_03", "006_03", "007_03"};
    enum { PT = 8, PLEN_MAX = EF_ASM_MAX_PLEN + 2 };
    double want[2][PLEN_MAX] = {{0}};
    int plen = 0;
    for (int k = 0; k < 6; k++) {
        char img[1024], tem[1024];
        snprintf(img, sizeof img, "%s/faces/frl-london/neutral/%s.jpg", data, ids[k]);
        snprintf(tem, sizeof tem, "%s/faces/frl-london/neutral/%s.tem", data, ids[k]);
        EfShape truth;
        assert_int_equal(ef_tem_read_ibug68(tem, &truth), 0);
        EfImage *g = ef_image_read(img, 1);
        assert_non_null(g);
        assert_int_equal(ef_tracker_trainer_add(tr, g, &truth), 0);
        double xy[EF_ASM_D], nx[EF_SHAPE_N], ny[EF_SHAPE_N], gs[PLEN_MAX];
        ef_asm_shape_to_xy(&truth, xy);
        ef_profile_normals(xy, nx, ny);
        EfPyr pyr;
        ef_pyr_init(&pyr, ef_image_u8(g), g->width, g->height);
        const int half = 6; /* the trainer's profile half length (docs/tracker.md, "Model") */
        plen = 2 * half + 1;
        double sc = ef_profile_scale(xy);
        assert_int_equal(ef_profile_strip(&pyr, xy[2 * PT], xy[2 * PT + 1], nx[PT], ny[PT], sc, 0, half, 0, gs), 0);
        ef_pyr_free(&pyr);
        double sa = 0;
        for (int j = 0; j < plen; j++) sa += fabs(gs[j]);
        for (int e = 0; e < 2; e++)
            for (int j = 0; j < plen; j++) want[e][j] += gs[j] / (sa / plen + (e ? 2.0 : 0.5)) / 6;
        ef_image_free(g);
    }
    EfTracker *t = ef_tracker_trainer_finish(tr);
    assert_non_null(t);
    assert_true(t->profile_eps == 0.5);
    assert_int_equal(ef_asm_plen(t), plen);
    double d[2] = {0, 0};
    for (int e = 0; e < 2; e++)
        for (int j = 0; j < plen; j++) d[e] = fmax(d[e], fabs(t->pmean[(size_t)PT * plen + j] - want[e][j]));
    printf("chin profile mean vs the one computed here: eps 0.5 %.2e, eps 2 %.2e\n", d[0], d[1]);
    assert_true(d[0] < 1e-9);
    assert_true(d[1] > 1e-2);
    ef_tracker_free(t);
    ef_tracker_trainer_free(tr);
}

EF_TEST_MAIN(test_normalise, test_profile_eps_line, test_trainer_profile_eps)
