/* No tearing or folds on SYNTHESIZED expressions (issue 27, docs/rendering.md "Folds on
 * synthesized apexes"): the six emotions' synthesized apexes, scaled up to twice, rendered
 * through the default learned map on single_face.mp4's neutral and the 40 London faces the
 * judge uses (scripts/judge_emotions.sh: eval + held out), and the cold review's fold (surprise
 * x2 on London 012). The drawn mesh is measured independently of the renderer's own stats:
 * triangles whose orientation flipped or that collapsed, pixels two drawn triangles cover (a
 * fold that keeps every triangle's orientation: the lips lapping over each other across the
 * opening), new crossings of the outer lip, the inner lip and the jaw line, and how far the
 * drawn landmarks end from the target the FAPs give (undoing a fold must keep the expression).
 * test_render.c's fold tests measure the real data's extremes and single FAPs with the direct
 * map. */
#include "tests/fold_util.h"

/* ---------------------------------------------------------------- the measure */

typedef struct {
    int inverted;   /* triangles of moving points whose signed area changed sign */
    int collapsed;  /* triangles drawn at under EF_FOLD_COLLAPSE of their neutral area */
    int overlap_px; /* pixels inside two drawn triangles */
    int lip_cross;  /* crossing segments among the outer lip, the inner lip and the jaw line */
    double min_ratio, max_stretch; /* the smallest area ratio, the largest singular value */
    double moved;   /* the largest distance of a drawn landmark (not the eyes') from the target, eye distances */
    int worst_tri;  /* the triangle of min_ratio */
} FoldMeasure;

#define EF_FOLD_COLLAPSE 0.05

static double tri_area2(const double *xy, int a, int b, int c)
{
    return (xy[2 * b] - xy[2 * a]) * (xy[2 * c + 1] - xy[2 * a + 1]) - (xy[2 * c] - xy[2 * a]) * (xy[2 * b + 1] - xy[2 * a + 1]);
}

/* The largest singular value of the affine map taking triangle (a, b, c) of src to dst. */
static double tri_stretch(const double *src, const double *dst, int a, int b, int c)
{
    const double s11 = src[2 * b] - src[2 * a], s21 = src[2 * b + 1] - src[2 * a + 1];
    const double s12 = src[2 * c] - src[2 * a], s22 = src[2 * c + 1] - src[2 * a + 1];
    const double d11 = dst[2 * b] - dst[2 * a], d21 = dst[2 * b + 1] - dst[2 * a + 1];
    const double d12 = dst[2 * c] - dst[2 * a], d22 = dst[2 * c + 1] - dst[2 * a + 1];
    const double det = s11 * s22 - s12 * s21;
    if (fabs(det) < 1e-9) return 0;
    /* M = D S^-1 */
    const double i11 = s22 / det, i12 = -s12 / det, i21 = -s21 / det, i22 = s11 / det;
    const double m11 = d11 * i11 + d12 * i21, m12 = d11 * i12 + d12 * i22;
    const double m21 = d21 * i11 + d22 * i21, m22 = d21 * i12 + d22 * i22;
    const double t = m11 * m11 + m12 * m12 + m21 * m21 + m22 * m22, dt = m11 * m22 - m12 * m21;
    return sqrt(0.5 * (t + sqrt(fmax(0.0, t * t - 4 * dt * dt))));
}

static int seg_cross(const double *xy, int p1, int p2, int p3, int p4)
{
    const double d1 = tri_area2(xy, p1, p2, p3), d2 = tri_area2(xy, p1, p2, p4);
    const double d3 = tri_area2(xy, p3, p4, p1), d4 = tri_area2(xy, p3, p4, p2);
    return d1 * d2 < 0 && d3 * d4 < 0;
}

/* The segments of the three contours: the outer lip 48..59 (closed), the inner lip 60..67
 * (closed), the jaw line 3..13 (open). */
static int contour_segments(int seg[40][2])
{
    int n = 0;
    for (int i = 48; i < 60; i++) seg[n][0] = i, seg[n++][1] = i < 59 ? i + 1 : 48;
    for (int i = 60; i < 68; i++) seg[n][0] = i, seg[n++][1] = i < 67 ? i + 1 : 60;
    for (int i = 3; i < 13; i++) seg[n][0] = i, seg[n++][1] = i + 1;
    return n;
}

static void fold_measure(const EfSynthRenderer *r, int width, int height, FoldMeasure *m)
{
    const double *src, *dst;
    ef_synth_renderer_mesh(r, &src, &dst);
    int nt;
    const int *t = ef_synth_renderer_triangles(r, &nt);
    memset(m, 0, sizeof *m);
    m->min_ratio = 1e300, m->worst_tri = -1;
    unsigned char *cover = calloc((size_t)width * height, 1);
    assert_non_null(cover);
    for (int k = 0; k < nt; k++) {
        const int a = t[3 * k], b = t[3 * k + 1], c = t[3 * k + 2];
        const int moving = a < EF_SYNTH_MOVING_PTS || b < EF_SYNTH_MOVING_PTS || c < EF_SYNTH_MOVING_PTS;
        /* a triangle between the jaw line (points 0..16) and the fixed points beyond it shows the
         * background, which stays still: the face is drawn over it (render.c) */
        int fixed = 0, other = 0;
        for (int v = 0; v < 3; v++) {
            const int q = t[3 * k + v];
            fixed += q >= EF_SYNTH_MOVING_PTS;
            other += q > 16 && q < EF_SYNTH_MOVING_PTS;
        }
        if (fixed && !other) continue;
        const double a0 = tri_area2(src, a, b, c), a1 = tri_area2(dst, a, b, c);
        if (moving && fabs(a0) > 0.5) {
            const double ratio = a1 / a0;
            if (ratio <= 0) m->inverted++;
            else if (ratio < EF_FOLD_COLLAPSE) m->collapsed++;
            if (ratio < m->min_ratio) m->min_ratio = ratio, m->worst_tri = k;
            m->max_stretch = fmax(m->max_stretch, tri_stretch(src, dst, a, b, c));
        }
        if (!moving || fabs(a1) < 1e-9) continue;
        /* pixel centres strictly inside the drawn triangle (a shared edge is no one's) */
        const double ax = dst[2 * a], ay = dst[2 * a + 1], bx = dst[2 * b], by = dst[2 * b + 1], cx = dst[2 * c], cy = dst[2 * c + 1];
        const int x0 = (int)fmax(0, floor(fmin(ax, fmin(bx, cx)))), x1 = (int)fmin(width - 1, ceil(fmax(ax, fmax(bx, cx))));
        const int y0 = (int)fmax(0, floor(fmin(ay, fmin(by, cy)))), y1 = (int)fmin(height - 1, ceil(fmax(ay, fmax(by, cy))));
        for (int y = y0; y <= y1; y++)
            for (int x = x0; x <= x1; x++) {
                const double l1 = ((x - ax) * (cy - ay) - (cx - ax) * (y - ay)) / a1;
                const double l2 = ((bx - ax) * (y - ay) - (x - ax) * (by - ay)) / a1;
                if (l1 > 1e-9 && l2 > 1e-9 && l1 + l2 < 1 - 1e-9) {
                    unsigned char *p = cover + (size_t)y * width + x;
                    if (*p == 1) m->overlap_px++;
                    if (*p < 2) (*p)++;
                }
            }
    }
    free(cover);
    /* crossings the neutral does not have (a closed mouth's inner lips may cross already) */
    int seg[40][2];
    const int ns = contour_segments(seg);
    for (int i = 0; i < ns; i++)
        for (int j = i + 1; j < ns; j++) {
            if (seg[i][0] == seg[j][0] || seg[i][0] == seg[j][1] || seg[i][1] == seg[j][0] || seg[i][1] == seg[j][1]) continue;
            if (seg_cross(dst, seg[i][0], seg[i][1], seg[j][0], seg[j][1]) && !seg_cross(src, seg[i][0], seg[i][1], seg[j][0], seg[j][1])) {
                m->lip_cross++;
                if (getenv("EF_FOLD_VERBOSE")) fprintf(stderr, "    crossing %d-%d x %d-%d\n", seg[i][0], seg[i][1], seg[j][0], seg[j][1]);
            }
        }
}


/* ---------------------------------------------------------------- faces and apexes */

/* renders fap on f through map and measures the drawn mesh; *crossed gets whether the
 * renderer met crossed inner lips (pressed lips: the drawn shape leaves the target there) */
static void render_measure(Face *f, const EfFapMap *map, const double *fap, FoldMeasure *m, int *crossed)
{
    EfShape tg;
    assert_int_equal(ef_synth_renderer_fap(f->r, map, fap, f->out, &tg), 0);
    fold_measure(f->r, f->img->width, f->img->height, m);
    const EfShape *d = ef_synth_renderer_drawn_shape(f->r);
    const double iod = hypot(0.5 * (f->pts.x[42] + f->pts.x[45] - f->pts.x[36] - f->pts.x[39]),
                             0.5 * (f->pts.y[42] + f->pts.y[45] - f->pts.y[36] - f->pts.y[39]));
    /* the eyes left out: render_lids.c moves the lids under a lowered brow on purpose */
    for (int p = 0; p < EF_SHAPE_N; p++)
        if (p < 36 || p > 47) m->moved = fmax(m->moved, hypot(d->x[p] - tg.x[p], d->y[p] - tg.y[p]) / iod);
    EfSynthRenderStats st;
    ef_synth_renderer_stats(f->r, &st);
    *crossed = st.lips_crossed > 0;
}

static void print_measure(const char *face, const char *what, const FoldMeasure *m, const EfSynthRenderer *r)
{
    int nt;
    const int *t = ef_synth_renderer_triangles(r, &nt);
    EfSynthRenderStats st;
    ef_synth_renderer_stats(r, &st);
    const int w = m->worst_tri;
    fprintf(stderr,
            "  %s %s: inverted %d, collapsed %d (least area ratio %.3f: %d-%d-%d), drawn twice %d px, new lip/jaw crossings %d, "
            "largest stretch %.2f, drawn %.3f eye distances off the target; renderer: %d folded, %d left, lips crossed %d\n",
            face, what, m->inverted, m->collapsed, m->min_ratio, w >= 0 ? t[3 * w] : -1, w >= 0 ? t[3 * w + 1] : -1,
            w >= 0 ? t[3 * w + 2] : -1, m->overlap_px, m->lip_cross, m->max_stretch, m->moved, st.folded_in, st.folded_out,
            st.lips_crossed);
}

/* What a fold may leave: where no inner lips crossed, the drawn landmarks within MAX_MOVED eye
 * distances of the target and at most 2 px drawn twice; with pressed lips met by the renderer,
 * at most 40 px drawn twice (the lips touching along the closed mouth). */
#define MAX_MOVED 0.2
static int acceptable(const FoldMeasure *m, int crossed)
{
    if (m->inverted) return 0;
    return crossed ? m->overlap_px <= 40 : m->moved <= MAX_MOVED && m->overlap_px <= 2;
}

/* Renders fap on f (what: its name in the messages), adds it to the tally: renders, renders
 * with a fold to undo, pixels drawn twice, renders not acceptable; *worst gets the largest
 * drawn-vs-target distance of the renders without crossed lips. */
typedef struct {
    int n, folded, overlap, bad;
} Tally;

static void check_render(Face *f, const EfFapMap *map, const double *fap, const char *what, Tally *t, double *worst)
{
    FoldMeasure m;
    int crossed;
    render_measure(f, map, fap, &m, &crossed);
    EfSynthRenderStats st;
    ef_synth_renderer_stats(f->r, &st);
    t->n++;
    t->folded += st.folded_in > 0;
    t->overlap += m.overlap_px;
    if (!crossed) *worst = fmax(*worst, m.moved);
    const int ok = acceptable(&m, crossed);
    if (!ok || getenv("EF_FOLD_VERBOSE")) print_measure(f->name, what, &m, f->r);
    t->bad += !ok;
}

/* The six synthesized apexes at x1 and x2 (and x1.5 with EF_FOLD_SCALES=3) on single_face +
 * the 40 London faces, the default map, geometry only: no triangle flips, and undoing the
 * target's folds keeps the expression (before: surprise x2 drawn up to 1.11 eye distances off
 * its target, the lower lip pulled back up while the chin dropped; fear x2 0.50, happy x2 0.43).
 * EF_FOLD_VERBOSE=1 prints every render's measure. */
static void test_synthesized_apexes_keep_their_shape(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    const int all = getenv("EF_FOLD_SCALES") && atoi(getenv("EF_FOLD_SCALES")) == 3;
    static const double scales[3] = {1, 2, 1.5};
    int faces = 0;
    Tally t = {0};
    double worst[3] = {0};
    for (int i = 0; i <= 40; i++) {
        Face f;
        if (!face_open(data, i, &f)) continue;
        faces++;
        for (int e = 0; e < 6; e++)
            for (int s = 0; s < (all ? 3 : 2); s++) {
                double fap[12];
                scaled(k_apex[e], scales[s], fap);
                char what[64];
                snprintf(what, sizeof what, "%s x%g", k_emotion[e], scales[s]);
                check_render(&f, map, fap, what, &t, &worst[s]);
            }
        face_close(&f);
    }
    fprintf(stderr,
            "synthesized apexes: %d renders on %d faces, %d with a fold to undo, %d px drawn twice in all; without crossed lips "
            "the drawn shape at most %.3f (x1) %.3f (x2) %.3f (x1.5) eye distances off the target; %d not acceptable\n",
            t.n, faces, t.folded, t.overlap, worst[0], worst[1], worst[2], t.bad);
    ef_fapmap_free(map);
    assert_true(faces >= 30);
    assert_int_equal(t.bad, 0);
}

/* The cold review's fold (session 9): surprise at twice its synthesized apex (FAP 3 1688, 52
 * -2562, 59 -1016) on London 012. The target folds 4 triangles: the lower lip's middle drops
 * below the lines from its sides to the skin under the lip (56-55-83, 58-83-59) and the upper
 * lip's sides rise over the nose wings' skin (31-49-78, 53-35-79). Pulling those points back
 * toward the neutral folded their neighbours in turn and ended with the lower lip 42 px (0.31
 * eye distances) above the target at the midline and 54 px at its left side (55), the skin
 * stretched from it to the dropped chin: the lip "folded into the mouth with a smear to the
 * chin". Now the drawn lips are the target's within 0.05 eye distances, nothing is drawn twice
 * and no triangle is left folded. */
static void test_surprise_x2_lower_lip_stays(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    Face f;
    if (!face_open(data, face_index(12), &f)) {
        ef_fapmap_free(map);
        skip();
    }
    double fap[12];
    scaled(k_apex[5], 2, fap);
    assert_true(fap[0] == 1688 && fap[8] == -2562 && fap[10] == -1016);
    EfShape tg;
    assert_int_equal(ef_synth_renderer_fap(f.r, map, fap, f.out, &tg), 0);
    EfSynthRenderStats st;
    ef_synth_renderer_stats(f.r, &st);
    assert_true(st.folded_in > 0); /* the target does fold */
    assert_int_equal(st.folded_out, 0);
    assert_int_equal(st.lips_crossed, 0);
    FoldMeasure m;
    fold_measure(f.r, f.img->width, f.img->height, &m);
    print_measure(f.name, "surprised x2", &m, f.r);
    assert_int_equal(m.inverted, 0);
    assert_int_equal(m.overlap_px, 0);
    assert_int_equal(m.lip_cross, 0);
    const EfShape *d = ef_synth_renderer_drawn_shape(f.r);
    const double iod = hypot(0.5 * (f.pts.x[42] + f.pts.x[45] - f.pts.x[36] - f.pts.x[39]),
                             0.5 * (f.pts.y[42] + f.pts.y[45] - f.pts.y[36] - f.pts.y[39]));
    for (int p = 48; p < 68; p++) {
        const double off = hypot(d->x[p] - tg.x[p], d->y[p] - tg.y[p]) / iod;
        if (off > 0.05) fprintf(stderr, "  lip point %d drawn %.3f eye distances off the target\n", p, off);
        assert_true(off <= 0.05);
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/render_folds_012_surprised_x2.png", getenv("EMOFAP_TEST_OUT") ? getenv("EMOFAP_TEST_OUT") : "/tmp");
    ef_image_write(path, f.out);
    face_close(&f);
    ef_fapmap_free(map);
}

/* A sweep of the FAP combinations that fold the lips and the chin: the jaw (FAP 3 0, 850,
 * 1700), the lower lip relative to it (52 = -FAP 3 - 900 .. -FAP 3 + 1200: from twice the
 * synthesized surprise's drop below the chin's to pressed up as sadness x2 does), the corners
 * (59 -1000 .. +700; 53 -200, 0, 250; with the jaw closed the lower lip and the corners drop at
 * most 450 / 500), the rest 0, through the default map on single_face and
 * London 012 and 061 (the faces the reviewed folds were seen on): the same acceptance as the
 * apexes'. */
static void test_lip_and_jaw_combinations(void **state)
{
    EF_TEST_REQUIRE_DATA(data);
    EfFapMap *map = default_map();
    static const double jaw[] = {0, 850, 1700}, lower[] = {-900, -450, 0, 600, 1200}, raise[] = {-1000, -500, 0, 350, 700},
                        stretch[] = {-200, 0, 250};
    static const int ids[] = {0, 12, 61};
    Tally t = {0};
    double worst = 0;
    for (int i = 0; i < 3; i++) {
        Face f;
        if (!face_open(data, ids[i] ? face_index(ids[i]) : 0, &f)) continue;
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 5; b++)
                for (int c = 0; c < 5; c++)
                    for (int d = 0; d < 3; d++) {
                        /* with the jaw closed the lower lip and the corners do not drop by
                         * most of the lip-chin distance (London 061's is about one MNS unit) */
                        if (a == 0 && (lower[b] < -450 || raise[c] < -500)) continue;
                        double fap[12] = {0};
                        fap[0] = jaw[a], fap[8] = -jaw[a] + lower[b], fap[10] = raise[c], fap[9] = stretch[d];
                        char what[96];
                        snprintf(what, sizeof what, "FAP 3 %g 52 %g 59 %g 53 %g", fap[0], fap[8], fap[10], fap[9]);
                        check_render(&f, map, fap, what, &t, &worst);
                    }
        face_close(&f);
    }
    fprintf(stderr, "lip and jaw combinations: %d renders, %d with a fold to undo; without crossed lips at most %.3f eye distances off the target; %d not acceptable\n",
            t.n, t.folded, worst, t.bad);
    ef_fapmap_free(map);
    assert_int_equal(t.bad, 0);
}

EF_TEST_MAIN(test_surprise_x2_lower_lip_stays, test_synthesized_apexes_keep_their_shape, test_lip_and_jaw_combinations)
