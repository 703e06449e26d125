/* Tests of the annotator's landmark-correction model (annotator/model/lmedit.h): edits, fit
 * and undo, drags on a synthetic and a real face. */
#include "tests/annotator_util.h"

/* ------------------------------------------------------------------ landmark correction model */

static void make_shape(EfShape *s, double dx, double dy)
{
    for (int i = 0; i < EF_SHAPE_N; i++) {
        s->x[i] = 100 + 3 * i + dx;
        s->y[i] = 50 + (i % 7) * 4 + dy;
    }
}

EF_TEST(test_lmedit)
{
    EfLmEdit *e = ef_lmedit_new(6);
    assert_non_null(e);
    EfShape a, b;
    make_shape(&a, 0, 0);
    make_shape(&b, 30, -12);
    unsigned char fl[EF_SHAPE_N] = {0};
    fl[5] = EF_LM_CORRECTED;
    fl[48] = EF_LM_OCCLUDED;
    assert_int_equal(ef_lmedit_set(e, 1, &a, fl), 0);
    fl[5] = 0;
    assert_int_equal(ef_lmedit_set(e, 5, &b, fl), 0);
    assert_int_equal(ef_lmedit_set(e, 7, &b, fl), EF_ERR_RANGE);
    assert_true(ef_lmedit_corrected(e, 1) && !ef_lmedit_corrected(e, 5));
    /* interpolation: frame f = 1 + k gets a + k/4 (b - a), by hand */
    assert_int_equal(ef_lmedit_interpolate(e, 1, 5), 3);
    for (int f = 2; f <= 4; f++) {
        const EfShape *s = ef_lmedit_shape(e, f);
        double t = (f - 1) / 4.0;
        for (int i = 0; i < EF_SHAPE_N; i++) {
            assert_true(fabs(s->x[i] - (a.x[i] + t * 30)) < 1e-12);
            assert_true(fabs(s->y[i] - (a.y[i] - t * 12)) < 1e-12);
        }
        /* occlusion both ends share is kept, corrections are not */
        assert_int_equal(ef_lmedit_flags(e, f)[48], EF_LM_OCCLUDED);
        assert_int_equal(ef_lmedit_flags(e, f)[5], 0);
    }
    assert_int_equal(ef_lmedit_interpolate(e, 1, 2), EF_ERR_RANGE);
    /* undo / redo of the interpolation, then of a move */
    int g = 0;
    assert_int_equal(ef_lmedit_undo(e, &g), 0);
    assert_int_equal(g, 2);
    assert_false(ef_lmedit_has(e, 3));
    assert_int_equal(ef_lmedit_redo(e, NULL), 0);
    assert_true(ef_lmedit_has(e, 3));
    assert_int_equal(ef_lmedit_checkpoint(e, 1, 1), 0);
    assert_int_equal(ef_lmedit_move(e, 1, 10, 7.5, 8.5), 0);
    assert_true(ef_lmedit_shape(e, 1)->x[10] == 7.5);
    assert_int_equal(ef_lmedit_undo(e, NULL), 0);
    assert_true(ef_lmedit_shape(e, 1)->x[10] == a.x[10]);
    assert_true(ef_lmedit_can_redo(e));
    /* copy previous */
    assert_int_equal(ef_lmedit_copy_prev(e, 6), 0);
    assert_true(ef_lmedit_shape(e, 6)->y[0] == b.y[0]);
    assert_int_equal(ef_lmedit_copy_prev(e, 1), EF_ERR_RANGE);
    assert_int_equal(ef_lmedit_prev_corrected(e, 4), 1);
    assert_int_equal(ef_lmedit_next_corrected(e, 1), 0);
    /* queue: brute force over the definition (still frames: badness = 1 - quality) */
    double q[6] = {0.9, 0.2, 0.7, 0.05, 0.5, 0.6};
    for (int f = 1; f <= 6; f++) ef_lmedit_set_quality(e, f, q[f - 1]);
    for (int f = 1; f <= 6; f++) ef_lmedit_set(e, f, &a, NULL);
    int order[6];
    ef_lmedit_queue(e, order);
    int want[6] = {4, 2, 5, 6, 3, 1};
    for (int k = 0; k < 6; k++) assert_int_equal(order[k], want[k]);
    /* a jump of the whole shape by 0.5 outer-eye distances on frame 3 puts it first */
    EfShape j = a;
    double iod = hypot(a.x[45] - a.x[36], a.y[45] - a.y[36]);
    for (int i = 0; i < EF_SHAPE_N; i++) j.x[i] += 0.5 * iod;
    ef_lmedit_set(e, 3, &j, NULL);
    assert_true(fabs(ef_lmedit_badness(e, 3) - 2.0) < 1e-9);
    ef_lmedit_queue(e, order);
    assert_int_equal(order[0], 3);
    /* refit pins: corrected points, the dragged one, and every point beyond 0.6 eye distances
     * from it (brute force over the definition) */
    unsigned char pin[EF_SHAPE_N], fl0[EF_SHAPE_N] = {0};
    fl0[3] = EF_LM_CORRECTED;
    int np = ef_lmedit_refit_pins(&a, fl0, 48, 0.6, pin), want_np = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        int w = i == 3 || i == 48 || hypot(a.x[i] - a.x[48], a.y[i] - a.y[48]) > 0.6 * iod;
        assert_int_equal(pin[i], w);
        want_np += w;
    }
    assert_int_equal(np, want_np);
    assert_true(np > 2 && np < EF_SHAPE_N);
    assert_int_equal(ef_lmedit_refit_pins(&a, fl0, -1, 0.6, pin), 1);
    /* files: save the edited frames, read them back into a new model (with the .fit) */
    char dir[600], path[1100];
    snprintf(dir, sizeof dir, "%s/lm", ef_test_tmpdir("lmedit"));
    const char *names[6] = {"000001", "000002", "000003", "000004", "000005", "000006"};
    ef_lmedit_flag(e, 2, 17, EF_LM_CORRECTED | EF_LM_OCCLUDED, 0);
    int nw = 0;
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 0, &nw), 0);
    assert_int_equal(nw, 6);
    EfFitInfo fi;
    memset(&fi, 0, sizeof fi);
    fi.quality = 0.125;
    snprintf(path, sizeof path, "%s/000003.fit", dir);
    assert_int_equal(ef_tracker_fit_write(path, &fi), 0);
    EfLmEdit *r = ef_lmedit_new(6);
    int nr = 0;
    assert_int_equal(ef_lmedit_load_dir(r, dir, names, 0, &nr), 0);
    assert_int_equal(nr, 6);
    assert_int_equal(ef_lmedit_n_dirty(r), 0);
    assert_true(fabs(ef_lmedit_shape(r, 3)->x[7] - j.x[7]) < 1e-3); /* .pts has 3 decimals */
    assert_int_equal(ef_lmedit_flags(r, 2)[17], EF_LM_CORRECTED | EF_LM_OCCLUDED);
    assert_int_equal(ef_lmedit_flags(r, 1)[5], EF_LM_CORRECTED);
    /* frame 3's .fit as written above; frame 1 has a corrected point: saved as "corrected" */
    assert_true(ef_lmedit_quality(r, 3) == 0.125 && ef_lmedit_quality(r, 1) == 1 && fabs(ef_lmedit_quality(r, 4) - 0.05) < 1e-6);
    EfFitInfo f1;
    assert_int_equal(ef_lmedit_fit(r, 1, &f1), 1);
    assert_int_equal(f1.status, EF_TRACK_CORRECTED);
    /* the .pts stays a plain 68-point iBUG file */
    EfShape plain;
    snprintf(path, sizeof path, "%s/000002.pts", dir);
    assert_int_equal(ef_pts_read(path, &plain), 0);
    /* sidecar errors name the file and line */
    unsigned char f2[EF_SHAPE_N];
    const char *bad = "emofap-flags 1\ncorrected 3 68\n";
    assert_int_equal(ef_lmflags_parse(bad, strlen(bad), "x.flags", f2), EF_ERR_FORMAT);
    assert_non_null(strstr(ef_error_message(), "x.flags:2"));
    assert_int_equal(ef_lmflags_parse("hello\n", 6, "y.flags", f2), EF_ERR_FORMAT);
    const char *ok = "emofap-flags 1\ncorrected\noccluded 0 67\nfuture 1\n";
    assert_int_equal(ef_lmflags_parse(ok, strlen(ok), "z.flags", f2), 0);
    assert_true(f2[0] == EF_LM_OCCLUDED && f2[67] == EF_LM_OCCLUDED && f2[1] == 0);
    ef_lmedit_free(r);
    ef_lmedit_free(e);
}

/* Every landmark write carries its .fit, undo restores the queue's qualities, undoing every edit
 * leaves nothing unsaved, and the autosave mirrors the unsaved frames (issue 21). */
EF_TEST(test_lmedit_fit_undo)
{
    const char *names[4] = {"000001", "000002", "000003", "000004"};
    char dir[600], autodir[600], path[1100];
    snprintf(dir, sizeof dir, "%s/lm", ef_test_tmpdir("lmfit"));
    snprintf(autodir, sizeof autodir, "%s/auto", ef_test_tmpdir("lmfit"));
    EfLmEdit *e = ef_lmedit_new(4);
    EfShape a;
    make_shape(&a, 0, 0);
    for (int f = 1; f <= 4; f++) {
        ef_lmedit_set(e, f, &a, NULL);
        ef_lmedit_set_quality(e, f, 0.2 * f);
    }
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 1, NULL), 0);
    ef_lmedit_mark_saved(e);
    assert_int_equal(ef_lmedit_n_dirty(e), 0);
    int before[4], order[4];
    ef_lmedit_queue(e, before);
    /* a propagation-like step: frames 2-4 get new shapes and fits in one undo step */
    assert_int_equal(ef_lmedit_checkpoint(e, 2, 4), 0);
    EfFitInfo fi;
    memset(&fi, 0, sizeof fi);
    fi.nme_hat = 0.031;
    fi.cost = 1.5;
    for (int i = 0; i < EF_SHAPE_N; i++) fi.point_conf[i] = 0.5;
    for (int f = 2; f <= 4; f++) {
        EfShape b;
        make_shape(&b, f, 0);
        ef_lmedit_set(e, f, &b, NULL);
        fi.quality = 1 - 0.1 * f;
        ef_lmedit_set_fit(e, f, &fi);
    }
    assert_int_equal(ef_lmedit_n_dirty(e), 3);
    ef_lmedit_queue(e, order);
    assert_true(memcmp(order, before, sizeof order) != 0);
    /* the autosave holds those three frames, each with its .fit */
    assert_int_equal(ef_lmedit_autosave_dir(e, autodir, names, NULL), 0);
    EfFitInfo back;
    snprintf(path, sizeof path, "%s/000003.fit", autodir);
    assert_int_equal(ef_tracker_fit_read(path, &back), 0);
    assert_true(fabs(back.quality - 0.7) < 1e-4 && fabs(back.nme_hat - 0.031) < 1e-4 && back.status == EF_TRACK_FIT);
    snprintf(path, sizeof path, "%s/000001.pts", autodir);
    assert_false(ef_is_file(path));
    /* the corpus save writes the .fit with the .pts (before: .pts and .flags only) */
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 0, NULL), 0);
    snprintf(path, sizeof path, "%s/000004.fit", dir);
    assert_int_equal(ef_tracker_fit_read(path, &back), 0);
    assert_true(fabs(back.quality - 0.6) < 1e-4 && fabs(back.point_conf[7] - 0.5) < 1e-4);
    ef_lmedit_mark_saved(e);
    /* undo: the shapes and their qualities come back, so does the queue; the frames now differ
     * from the saved ones */
    assert_int_equal(ef_lmedit_undo(e, NULL), 0);
    for (int f = 1; f <= 4; f++) assert_true(fabs(ef_lmedit_quality(e, f) - 0.2 * f) < 1e-6);
    ef_lmedit_queue(e, order);
    assert_memory_equal(order, before, sizeof order);
    assert_int_equal(ef_lmedit_n_dirty(e), 3);
    /* redo is the saved state again: nothing unsaved, and the autosave goes */
    assert_int_equal(ef_lmedit_redo(e, NULL), 0);
    assert_int_equal(ef_lmedit_n_dirty(e), 0);
    assert_int_equal(ef_lmedit_autosave_dir(e, autodir, names, NULL), 0);
    assert_false(ef_is_dir(autodir));
    /* a drag then its undo: clean (the panel said "1 frames edited, unsaved" for ever) */
    assert_int_equal(ef_lmedit_checkpoint(e, 1, 1), 0);
    ef_lmedit_move(e, 1, 3, 1, 2);
    ef_lmedit_flag(e, 1, 3, EF_LM_CORRECTED, 0);
    assert_int_equal(ef_lmedit_n_dirty(e), 1);
    ef_lmedit_undo(e, NULL);
    assert_int_equal(ef_lmedit_n_dirty(e), 0);
    /* a corrected frame saves as "corrected" (quality 1); a copied one has no fit: its old .fit goes */
    ef_lmedit_checkpoint(e, 1, 1);
    ef_lmedit_flag(e, 1, 3, EF_LM_CORRECTED, 0);
    assert_int_equal(ef_lmedit_copy_prev(e, 2), 0);
    assert_true(ef_lmedit_quality(e, 2) < 0);
    assert_int_equal(ef_lmedit_save_dir(e, dir, names, 0, NULL), 0);
    snprintf(path, sizeof path, "%s/000001.fit", dir);
    assert_int_equal(ef_tracker_fit_read(path, &back), 0);
    assert_true(back.status == EF_TRACK_CORRECTED && back.quality == 1);
    snprintf(path, sizeof path, "%s/000002.fit", dir);
    assert_false(ef_is_file(path));
    snprintf(path, sizeof path, "%s/000002.pts", dir);
    assert_true(ef_is_file(path));
    /* reloading gives what was saved (the queue of the session) */
    EfLmEdit *r = ef_lmedit_new(4);
    assert_int_equal(ef_lmedit_load_dir(r, dir, names, 0, NULL), 0);
    for (int f = 1; f <= 4; f++) assert_true(fabs(ef_lmedit_quality(r, f) - ef_lmedit_quality(e, f)) < 1e-4);
    ef_lmedit_free(r);
    ef_lmedit_free(e);
}

/* The drag's live refit on a synthetic shape model-free path: without a model the point moves
 * alone; with one, a drag back to the start gives the start shape exactly, anchors never move
 * and the result depends on the position only (not the path). */
EF_TEST(test_lmedit_drag)
{
    EfShape a;
    make_shape(&a, 0, 0);
    unsigned char fl[EF_SHAPE_N] = {0};
    EfLmDrag d;
    EfShape out;
    assert_int_equal(ef_lmedit_drag_begin(&d, NULL, &a, fl, 48, 0.6), 0);
    ef_lmedit_drag_shape(&d, 5, 6, &out);
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (i != 48) assert_true(out.x[i] == a.x[i] && out.y[i] == a.y[i]);
    assert_true(out.x[48] == 5 && out.y[48] == 6);
    assert_int_equal(ef_lmedit_drag_begin(&d, NULL, &a, fl, 68, 0.6), EF_ERR_RANGE);
    char model[1200];
    snprintf(model, sizeof model, "%s/sample_data/" EF_DATA_TRACKER_MODEL, EF_SOURCE_DIR);
    EfTracker *t = ef_tracker_load(model);
    assert_non_null(t);
    EfShape s;
    ef_tracker_shape_from_box(t, (const double[4]){100, 80, 200, 200}, &s);
    fl[30] = EF_LM_CORRECTED;
    assert_int_equal(ef_lmedit_drag_begin(&d, t, &s, fl, 8, 0.6), 0);
    assert_true(d.model == t);
    ef_lmedit_drag_shape(&d, s.x[8], s.y[8], &out);
    for (int i = 0; i < EF_SHAPE_N; i++) assert_true(out.x[i] == s.x[i] && out.y[i] == s.y[i]);
    EfShape far, near;
    ef_lmedit_drag_shape(&d, s.x[8] + 3, s.y[8] + 12, &far);
    ef_lmedit_drag_shape(&d, s.x[8] + 1, s.y[8] + 4, &near);
    ef_lmedit_drag_shape(&d, s.x[8] + 3, s.y[8] + 12, &out); /* another path to the same place */
    assert_memory_equal(&out, &far, sizeof out);
    double iod = ef_shape_interocular_outer(&s), moved = 0;
    for (int i = 0; i < EF_SHAPE_N; i++) {
        const double di = hypot(s.x[i] - s.x[8], s.y[i] - s.y[8]), m = hypot(far.x[i] - s.x[i], far.y[i] - s.y[i]);
        if (di > 0.6 * iod || i == 30) assert_true(m == 0); /* anchors and the corrected point */
        if (i == 7 || i == 9) moved += m / 2;
    }
    assert_true(far.x[8] == s.x[8] + 3 && far.y[8] == s.y[8] + 12);
    assert_true(moved > 1.0); /* the chin's neighbours follow */
    /* unpinning: only that point moves */
    EfShape u = far;
    assert_int_equal(ef_lmedit_refit_point(t, NULL, &u, 8), 0);
    for (int i = 0; i < EF_SHAPE_N; i++)
        if (i != 8) assert_true(u.x[i] == far.x[i] && u.y[i] == far.y[i]);
    assert_true(hypot(u.x[8] - far.x[8], u.y[8] - far.y[8]) > 1);
    ef_tracker_free(t);
}

/* Dragging each of the 68 points of several frames of the shared videos from the tracker's
 * position onto dlib's (the reference), in 1-pixel steps as mouse events come: the points farther
 * than the anchor radius from where the point was grabbed never get worse (their mean error,
 * checked at every step and after the release), the dragged point ends on the reference, no
 * drag makes its neighbourhood worse on average by a pixel, and the neighbourhood gets better
 * over all drags. Before issue 21 the anchors were recomputed around the moving point and every
 * step refitted the previous result with the image: 155 of these 727 drags made the far points
 * worse (up to 5.4 px on average during a drag), 54 moved a neighbour > 5 px the wrong way
 * (bench/measure_refit). */
typedef struct {
    const char *video;
    int frames[6], n;
} DragClip;

static double pt_err(const EfShape *a, const EfShape *b, int i) { return hypot(a->x[i] - b->x[i], a->y[i] - b->y[i]); }

/* Tracks the video from frame 1 and fills shapes[k] at clip->frames[k] (sorted). */
static int track_clip(const char *data, EfTracker *t, const DragClip *c, EfShape *shapes, EfImage **grays)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/video/%s.mp4", data, c->video);
    EfCvVideo *v = ef_cv_video_open(path);
    if (!v) return -1;
    int w = ef_cv_video_width(v), h = ef_cv_video_height(v), k = 0;
    EfImage *rgb = ef_image_new(w, h, 3, EF_PIX_U8);
    EfTrackState st;
    ef_tracker_state_reset(&st);
    for (int f = 1; k < c->n && ef_cv_video_read_rgb(v, ef_image_u8(rgb)) > 0; f++) {
        EfImage *g = ef_image_to_gray(rgb);
        EfShape s;
        EfFitInfo fi;
        int rc = ef_tracker_track(t, g, &st, &s, &fi);
        if (rc == 0 && f == c->frames[k]) {
            shapes[k] = s;
            grays[k++] = g;
        } else {
            ef_image_free(g);
        }
        if (rc) break;
    }
    ef_image_free(rgb);
    ef_cv_video_close(v);
    return k == c->n ? 0 : -1;
}

EF_TEST(test_lmedit_drag_real)
{
    EF_TEST_REQUIRE_DATA(data);
    char model[1200], path[1200];
    snprintf(model, sizeof model, "%s/sample_data/" EF_DATA_TRACKER_MODEL, EF_SOURCE_DIR);
    EfTracker *t = ef_tracker_load(model);
    assert_non_null(t);
    const DragClip clips[] = {{"single_face", {1, 29, 57}, 3}, {"cap12_edit", {1, 268, 527, 528, 535}, 5},
                              {"cap13_edit2", {1, 153, 306, 459, 503, 524}, 6}};
    int n_drags = 0, n_far_drags = 0;
    double near_before = 0, near_after = 0, worst_near = -1e9;
    for (size_t c = 0; c < sizeof clips / sizeof clips[0]; c++) {
        EfShape tracked[6];
        EfImage *grays[6] = {NULL};
        assert_int_equal(track_clip(data, t, &clips[c], tracked, grays), 0);
        for (int k = 0; k < clips[c].n; k++) {
            EfShape ref;
            snprintf(path, sizeof path, "%s/video/%s.dlib68/%06d.pts", data, clips[c].video, clips[c].frames[k]);
            assert_int_equal(ef_pts_read(path, &ref), 0);
            const EfShape *s0 = &tracked[k];
            const double radius = 0.6 * ef_shape_interocular_outer(s0);
            for (int p = 0; p < EF_SHAPE_N; p++) {
                unsigned char fl[EF_SHAPE_N] = {0}, far[EF_SHAPE_N];
                int nfar = 0, nnear = 0;
                double far0 = 0, nb = 0, na = 0;
                for (int i = 0; i < EF_SHAPE_N; i++) {
                    far[i] = hypot(s0->x[i] - s0->x[p], s0->y[i] - s0->y[p]) > radius;
                    nfar += far[i];
                    if (far[i]) far0 += pt_err(s0, &ref, i);
                }
                EfLmDrag d;
                fl[p] = EF_LM_CORRECTED;
                assert_int_equal(ef_lmedit_drag_begin(&d, t, s0, fl, p, 0.6), 0);
                const double len = pt_err(s0, &ref, p);
                const int steps = len > 1 ? (int)ceil(len) : 1;
                EfShape s = *s0;
                for (int j = 1; j <= steps; j++) {
                    ef_lmedit_drag_shape(&d, s0->x[p] + (ref.x[p] - s0->x[p]) * j / steps,
                                         s0->y[p] + (ref.y[p] - s0->y[p]) * j / steps, &s);
                    double fe = 0;
                    for (int i = 0; i < EF_SHAPE_N; i++)
                        if (far[i]) fe += pt_err(&s, &ref, i);
                    assert_true(fe <= far0 + 1e-9 * nfar); /* during the drag */
                }
                assert_true(pt_err(&s, &ref, p) < 1e-9); /* released on the reference */
                for (int i = 0; i < EF_SHAPE_N; i++)
                    if (!far[i] && i != p) {
                        nb += pt_err(s0, &ref, i);
                        na += pt_err(&s, &ref, i);
                        nnear++;
                    }
                if (nnear) {
                    worst_near = fmax(worst_near, (na - nb) / nnear);
                    near_before += nb / nnear;
                    near_after += na / nnear;
                }
                n_far_drags += nfar > 0;
                n_drags++;
            }
            ef_image_free(grays[k]);
        }
    }
    fprintf(stderr, "  %d drags (%d with far points): near points' mean error %.3f -> %.3f px, worst drag %+.3f px\n", n_drags,
            n_far_drags, near_before / n_drags, near_after / n_drags, worst_near);
    assert_true(n_drags == 14 * 68 && n_far_drags > n_drags / 2);
    assert_true(near_after < near_before);
    assert_true(worst_near < 1.0);
    ef_tracker_free(t);
}

EF_TEST_MAIN(test_lmedit, test_lmedit_fit_undo, test_lmedit_drag, test_lmedit_drag_real)
