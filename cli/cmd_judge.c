/* emofap judge: the independent expression classifier's verdict on face images (eval/judge.h). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/alloc.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/datadir.h"
#include "core/pts.h"
#include "core/tem.h"
#include "eval/judge.h"
#include "tracker/tracker.h"

#define CMD "judge"

static const char k_about[] =
    "Prints, for each image, the seven expression probabilities of an independent classifier\n"
    "(face-api's FaceExpressionNet, MIT; weights in SAMPLE_DATA/models, docs/judge.md) and the\n"
    "most probable label: neutral, happy, sad, angry, fearful, disgusted or surprised. Nobody in\n"
    "this project trained it, so it stands in for a viewer of synthesized faces (the paper's\n"
    "Table II). The face is cut from the image by a rule on its 68 landmarks (docs/judge.md,\n"
    "'The crop'): from --landmarks, else found by the tracker's detector and fit (fitted again\n"
    "with robust point weights when every candidate fits implausibly, e.g. a wide-open mouth).\n"
    "Output: a tab-separated table, a header line, then one row per image. An image that\n"
    "cannot be read, has no points file in --landmarks DIR or no face is reported on stderr\n"
    "and skipped; the exit code is then 2 (0 when every image was judged).";

static const char k_epilog[] =
    "examples:\n"
    "  emofap judge face.png                                   find the face, judge it\n"
    "  emofap judge corpus/seq/s01/frames/*.png --landmarks corpus/seq/s01/landmarks\n"
    "  emofap judge render.png --landmarks render.pts --crops crops/   (and see what it saw)";

/* path of the points of image img: LM itself when it is a file, else LM/NAME.pts, or LM/NAME.tem
 * when there is no .pts but a .tem (.pts first: what the tracker writes). When
 * neither exists, the .pts path (the reader's error names it). */
static void points_path(const char *lm, const char *img, char *out, size_t n)
{
    if (!ef_is_dir(lm)) {
        snprintf(out, n, "%s", lm);
        return;
    }
    const char *b = strrchr(img, '/');
    b = b ? b + 1 : img;
    const char *dot = strrchr(b, '.');
    const int len = dot && dot != b ? (int)(dot - b) : (int)strlen(b);
    snprintf(out, n, "%s/%.*s.pts", lm, len, b);
    if (ef_is_file(out)) return;
    char tem[4096];
    snprintf(tem, sizeof tem, "%s/%.*s.tem", lm, len, b);
    if (ef_is_file(tem)) snprintf(out, n, "%s", tem);
}

/* The 68 points of the face in img: from lm when given, else detected and fitted by t. When
 * every candidate the detector finds fits implausibly, the fit is tried again with robust point
 * weights (ef_tracker_set_robust: points whose profiles match badly, e.g. the inner lips of a
 * mouth opened wider than the shape model's training faces, follow the others), accepted on
 * the same rules on its robust cost and the validator (docs/judge.md, "Finding the face"). */
static int face_points(EfTracker *t, const char *lm, const char *path, const EfImage *img, EfShape *s)
{
    if (lm) {
        char pts[4096];
        points_path(lm, path, pts, sizeof pts);
        if (ef_is_dir(lm) && !ef_is_file(pts)) return ef_error_set(EF_ERR_NOTFOUND, "%s: no such file (nor a .tem of that name)", pts);
        return ef_face68_read(pts, s);
    }
    EfImage *g = ef_image_to_gray(img);
    if (!g) return ef_error_code();
    int rc = ef_tracker_detect(t, g, s, NULL, NULL);
    if (rc == EF_ERR_NOFACE) {
        char first[512];
        snprintf(first, sizeof first, "%s", ef_error_message());
        ef_tracker_set_robust(t, 1);
        rc = ef_tracker_detect(t, g, s, NULL, NULL);
        ef_tracker_set_robust(t, 0);
        if (rc == EF_ERR_NOFACE) ef_error_set(EF_ERR_NOFACE, "%s (also with robust point weights)", first);
    }
    ef_image_free(g);
    return rc;
}

/* Judges one image: prints its row, writes its crop into crops/ when asked. 0, or the error of
 * a reason to skip it (EF_ERR_NOFACE, a read error), or an internal failure (returned < 0 too;
 * the caller tells them apart by the exit code). */
static int judge_one(EfJudge *j, EfTracker *t, const char *lm, const char *crops, const char *path, int logits)
{
    EfImage *img = ef_image_read(path, 3), *crop = NULL;
    EfShape s;
    EfJudgeBox box;
    float l[EF_JUDGE_NCLASS], p[EF_JUDGE_NCLASS];
    int rc;
    if (!img) return ef_error_code();
    if ((rc = face_points(t, lm, path, img, &s)) != 0) goto done;
    if (!(crop = ef_image_new(EF_JUDGE_SIZE, EF_JUDGE_SIZE, 3, EF_PIX_U8))) {
        rc = ef_error_code();
        goto done;
    }
    if ((rc = ef_judge_box_from_shape(&s, &box)) != 0 || (rc = ef_judge_crop(img, &box, ef_image_u8(crop))) != 0 ||
        (rc = ef_judge_run(j, ef_image_u8(crop), l, p)) != 0)
        goto done;
    if (crops) {
        char out[4096];
        const char *b = strrchr(path, '/');
        snprintf(out, sizeof out, "%s/%s.crop.png", crops, b ? b + 1 : path);
        if ((rc = ef_image_write(out, crop)) != 0) goto done;
    }
    printf("%s", path);
    for (int c = 0; c < EF_JUDGE_NCLASS; c++) printf(logits ? "\t%.5f" : "\t%.4f", logits ? l[c] : p[c]);
    printf("\t%s\n", ef_judge_class_name(ef_judge_top(p)));
done:
    ef_image_free(crop);
    ef_image_free(img);
    return rc;
}

int ef_cli_judge(int argc, char **argv)
{
    const char *lm = NULL, *model = NULL, *weights = NULL, *crops = NULL;
    char def_model[4096];
    int logits = 0, rc = 2, skipped = 0;
    const char **imgs = ef_calloc((size_t)argc + 1, sizeof *imgs);
    EfJudge *j = NULL;
    EfTracker *t = NULL;
    if (!imgs) return ef_cli_fail(CMD);
    EfOptList positional = {imgs, 0, argc + 1};
    const EfOpt opts[] = {
        EF_OPTION_STRING("--landmarks", 'l', &lm, "DIR|FILE",
                         "the faces' 68 points: DIR/NAME.pts (else DIR/NAME.tem) for each\n"
                         "image NAME.ext, or one .pts or .tem file for every image\n(default: find the face)"),
        EF_OPTION_STRING("--model", 0, &model, "M", "tracker model that finds faces\n(default SAMPLE_DATA/" EF_DATA_TRACKER_MODEL ")"),
        EF_OPTION_STRING("--weights", 0, &weights, "MANIFEST",
                         "the network's tfjs weights manifest\n(default SAMPLE_DATA/" EF_DATA_JUDGE_MANIFEST ")"),
        EF_OPTION_STRING("--crops", 0, &crops, "DIR", "also write the 112x112 crop the network saw:\nDIR/IMAGE.crop.png"),
        EF_OPTION_FLAG("--logits", 0, &logits, "print the seven logits instead of the probabilities"),
    };
    const EfOptSpec spec = {.cmd = CMD, .usage = "IMAGE... [--landmarks DIR|FILE] [options]", .about = k_about, .opts = opts,
                            .n_opts = (int)(sizeof opts / sizeof opts[0]), .positional = &positional, .pos_names = "IMAGE",
                            .min_pos = 1, .epilog = k_epilog};
    if ((rc = ef_opt_parse(&spec, argc, argv)) != EF_OPT_CONTINUE) goto done;
    rc = 2;
    if (lm && !ef_is_dir(lm) && !ef_is_file(lm)) {
        rc = ef_cli_usage_error(CMD, "--landmarks %s: no such folder or file", lm);
        goto done;
    }
    if (crops && ef_mkdirs(crops) < 0) {
        rc = ef_cli_fail(CMD);
        goto done;
    }
    if (!(j = ef_judge_load(weights))) {
        rc = ef_cli_fail(CMD);
        goto done;
    }
    if (!lm && !(t = ef_tracker_load(ef_cli_tracker_model(model, def_model, sizeof def_model)))) {
        rc = ef_cli_fail(CMD);
        goto done;
    }
    if (t) ef_tracker_set_multistart(t, 0); /* one start per box, as every judged figure so far (docs/tracker.md, "Several starts") */
    printf("image");
    for (int c = 0; c < EF_JUDGE_NCLASS; c++) printf("\t%s", ef_judge_class_name(c));
    printf("\tlabel\n");
    for (int i = 0; i < positional.n; i++) {
        const int r = judge_one(j, t, lm, crops, imgs[i], logits);
        if (r < 0 && ef_error_exit_code(r) != 2) {
            ef_error_prefix("%s", imgs[i]);
            rc = ef_cli_fail(CMD);
            goto done;
        }
        if (r < 0) {
            fprintf(stderr, "emofap " CMD ": %s: skipped: %s\n", imgs[i], ef_error_message());
            skipped++;
        }
    }
    rc = skipped ? 2 : 0;
done:
    ef_tracker_free(t);
    ef_judge_free(j);
    free(imgs);
    return rc;
}
