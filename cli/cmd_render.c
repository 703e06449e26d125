/* emofap render: animate a neutral face image with a FAP file (synth/render.h), to a video
 * or a folder of PNG frames; optionally side by side with the original frames and the FAP
 * curves (estimated vs original, like the paper's Fig. 3) under them. The export itself is
 * synth/export.h, shared with the review mode's. */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "cli/opt.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/log.h"
#include "core/pts.h"
#include "core/tem.h"
#include "fapgen/fapgen.h"
#include "fapgen/fapmap.h"
#include "synth/export.h"
#include "synth/render.h"

static const char *k_cmd = "render";

static const char k_about[] =
    "Animates the neutral face IMAGE (68 landmarks in NEUTRAL.pts) with the 12 FAPs of every\n"
    "frame of IN.fap: FAPs -> 68-point displacements through the FAP -> landmark map, then a\n"
    "piecewise-affine warp of the face (the 68 points, skin points that move with them, a ring of\n"
    "fixed anchors around the face: nothing outside it moves), with the skin changes of the\n"
    "expression drawn on it (--appearance).\n"
    "The neutral face should look ahead with its lips closed: a photo whose lips are apart (a\n"
    "smile showing teeth) gets a warning, since its own mouth is then warped and expressions that\n"
    "open or close the mouth look wrong on it. A grey photo renders grey.\n"
    "A video is written to a temporary beside OUT and renamed over it when complete and verified\n"
    "(read back: every frame, the size).\n"
    "A folder of PNG frames is committed all-or-nothing (core/txn.h): the frames are staged in a\n"
    "hidden folder beside OUT and swapped in at the end, so a failure or a kill leaves OUT as it\n"
    "was. The folder is marked as render's (.emofap-render); --force replaces such a folder (its\n"
    "frames; any other file in it is kept) and never a folder render did not write.\n";


/* -o OUT: a .mp4/.avi video (*video = 1) or a folder of PNG frames. A video name OpenCV is
 * not asked to write, or an image's name (-o out.png), would silently become a folder of
 * PNGs: refused (a folder that exists is checked by its marker when the export begins). */
static int check_output(const char *out, int *video)
{
    static const char *const other[] = {".mkv", ".mov", ".webm", ".gif", ".wmv", ".flv", ".m4v", ".mpg", ".mpeg",
                                        ".ogv", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp", ".exr"};
    *video = ef_name_has_suffix(out, ".mp4") || ef_name_has_suffix(out, ".avi");
    if (!*video && ef_is_file(out)) return ef_cli_usage_error(k_cmd, "-o: '%s' is a file (give a .mp4/.avi or a new folder)", out);
    for (size_t k = 0; k < sizeof other / sizeof *other; k++)
        if (ef_name_has_suffix(out, other[k]) && !ef_is_dir(out))
            return ef_cli_usage_error(k_cmd, k < 10 ? "-o: '%s': %s is not supported (give a .mp4 or .avi video or a folder)"
                                                    : "-o: '%s' names a %s image, but render writes a video (.mp4, .avi) "
                                                      "or a folder of PNG frames: give a folder name such as 'frames'",
                                      out, other[k]);
    return 0;
}

/* The FAP -> landmark map: --map FILE, 'none' (the direct map: *map NULL), or without --map
 * <sample_data>/models/default.fapmap when present. */
static int load_map(const char *arg, EfFapMap **map)
{
    *map = NULL;
    if (arg) return strcmp(arg, "none") == 0 ? 0 : ef_fapmap_read(arg, map);
    char def[4096];
    snprintf(def, sizeof def, "%s/models/default.fapmap", ef_cli_sample_data_dir());
    if (!ef_is_file(def)) {
        ef_log_info("FAP -> landmark map: direct (no %s)", def);
        return 0;
    }
    ef_log_info("FAP -> landmark map: %s", def);
    return ef_fapmap_read(def, map);
}

/* --side-by-side DIR: its images (x->orig_*), and the original FAPs drawn with the curves:
 * --original-fap, else DIR/../faps.fap when it exists and reads (*ofs, may stay NULL). */
static int load_originals(const char *sbs, const char *orig_path, const char *fap_path, EfSynthExport *x, EfFapSeq **ofs)
{
    char **names = NULL;
    int n = 0;
    if (ef_image_list_dir(sbs, &names, &n) != 0) return ef_error_code();
    x->orig_dir = sbs;
    x->orig_names = names;
    x->n_orig = n;
    if (n == 0) return ef_error_set(EF_ERR_NOTFOUND, "%s: no image files in the --side-by-side folder", sbs);
    if (n < x->n) ef_log_warn("%s: %d frame(s) for the %d of %s: the last one is repeated", sbs, n, x->n, fap_path);
    if (orig_path) return ef_fap_read(orig_path, ofs);
    char guess[4096];
    snprintf(guess, sizeof guess, "%s/../faps.fap", sbs);
    if (ef_is_file(guess) && ef_fap_read(guess, ofs) != 0) {
        ef_log_warn("%s: not drawn: %s", guess, ef_error_message());
        *ofs = NULL;
        ef_error_clear();
    }
    return 0;
}

static int on_progress(void *ctx, int done, int total)
{
    (void)ctx;
    (void)total;
    ef_progress_step(done);
    return 0;
}

/* What the options ask for. */
typedef struct {
    const char *face, *pts, *fap, *out, *map, *sbs, *orig;
    double fps;
    int force, video, appearance; /* appearance: 0 full, 1 none */
} RenderArgs;

/* Reads the inputs, renders and writes OUT through synth/export.h; prints the summary. */
static int render(const RenderArgs *a)
{
    EfImage *img = NULL;
    EfShape neutral;
    EfFapSeq *fs = NULL, *ofs = NULL;
    EfFapMap *map = NULL;
    EfSynthExport x = {.force = a->force, .source = a->fap, .progress = on_progress};
    int ok = 0;
    int rc = ef_face68_read(a->pts, &neutral);
    double *f12 = NULL;
    EfFapu fu; /* a degenerate neutral is the landmarks' fault, not the .fap's: said before frame 0 */
    if (!rc && ef_fapgen_fapu(&neutral, &fu) != 0) {
        ef_error_prefix("%s: not usable as the neutral face (the FAP units are measured on it)", a->pts);
        goto done;
    }
    if (rc || !(img = ef_image_read(a->face, 3)) || ef_fap_read(a->fap, &fs) != 0) goto done;
    if (fs->n_frames < 1) {
        ef_error_set(EF_ERR_FORMAT, "%s: no frames", a->fap);
        goto done;
    }
    if (ef_synth_export_faps(fs, a->fap, &f12) != 0 || load_map(a->map, &map) != 0) goto done;
    if (!(x.renderer = ef_synth_renderer_new(img, &neutral))) {
        ef_error_prefix("%s with %s", a->face, a->pts);
        goto done;
    }
    double open_ratio;
    if (ef_synth_renderer_neutral_mouth_open(x.renderer, &open_ratio))
        ef_log_warn("%s: the neutral face's lips are apart (its mouth opening is %.0f %% of the mouth's width squared): "
                    "its own mouth is warped, and expressions that open or close the mouth will look wrong; a neutral "
                    "face with closed lips renders them properly",
                    a->face, 100 * open_ratio);
    if (a->appearance && ef_synth_renderer_set_appearance(x.renderer, EF_SYNTH_APPEARANCE_NONE) != 0) goto done;
    x.neutral = img, x.map = map, x.fap = f12, x.n = fs->n_frames;
    if (a->sbs) {
        if (load_originals(a->sbs, a->orig, a->fap, &x, &ofs) != 0) goto done;
        x.curve_est = fs, x.curve_orig = ofs;
    }
    if (a->video) x.video = a->out;
    else x.png_dir = a->out;
    x.fps = a->fps > 0 ? a->fps : fs->fps > 0 ? fs->fps : 25.0;
    ef_progress_begin("render", fs->n_frames);
    rc = ef_synth_export(&x);
    ef_progress_end();
    if (rc) goto done;
    int w, h;
    ef_synth_export_size(&x, a->video, &w, &h);
    printf("render: %d frames (%dx%d, %s map, appearance %s%s) -> %s\n", fs->n_frames, w, h,
           map ? "learned" : "direct", a->appearance ? "none" : "full", a->sbs ? ", side by side" : "", a->out);
    ok = 1;
done:
    rc = ok ? 0 : ef_cli_fail(k_cmd);
    ef_free_names((char **)x.orig_names, x.n_orig);
    ef_synth_renderer_free(x.renderer);
    free(f12);
    ef_fapmap_free(map);
    ef_fap_free(fs);
    ef_fap_free(ofs);
    ef_image_free(img);
    return rc;
}

int ef_cli_render(int argc, char **argv)
{
    RenderArgs a = {0};
    static const char *const appearances[] = {"full", "none", NULL};
    const EfOpt opts[] = {
        EF_OPTION_STRING("--face", 0, &a.face, "IMAGE", "the neutral face (any format OpenImageIO reads) (required)"),
        EF_OPTION_STRING("--landmarks", 0, &a.pts, "PTS",
                         "its 68 points, iBUG .pts, or a Psychomorph .tem of the 189-point FRL\n"
                         "template (converted to the 68 points, core/tem.h) (required)"),
        EF_OPTION_STRING("--fap", 0, &a.fap, "FILE", "the MPEG-4 FAP file to play (required); FAPs masked off are 0"),
        EF_OPTION_STRING("--output", 'o', &a.out, "OUT",
                         "a new video (.mp4 or .avi, by OpenCV; an existing one with --force)\n"
                         "or a new folder of PNG frames\n"
                         "000001.png ... (must not exist or be empty, unless --force; a new\n"
                         "folder's name must not end in an image or other video extension) (required)"),
        EF_OPTION_FLAG("--force", 0, &a.force,
                       "replace an existing -o video, or the frames of an earlier render in the\n"
                       "-o folder (a folder render wrote: it holds .emofap-render; other files\n"
                       "in it are kept); without it an existing -o is refused (exit 2)"),
        EF_OPTION_STRING("--map", 0, &a.map, "FILE|none",
                         "the FAP -> landmark map (emofap fapmap); default\n"
                         "<sample_data>/models/default.fapmap when present, else 'none': the\n"
                         "direct map (each FAP moves its own points, mirrored to the right side)"),
        EF_OPTION_STRING("--side-by-side", 0, &a.sbs, "DIR",
                         "put the original frames (images in DIR, sorted by name; frame t of\n"
                         "the FAP file next to the t-th image) left of the synthesized face, and\n"
                         "the 12 FAP curves under them with a cursor at the current frame"),
        EF_OPTION_STRING("--original-fap", 0, &a.orig, "F",
                         "the original FAPs drawn with the curves (default: DIR/../faps.fap when\n"
                         "it exists, as in a corpus sequence folder)"),
        EF_OPTION_DOUBLE("--fps", 0, &a.fps, "F", 0.1, 1000, "video frame rate (default: the FAP file's)"),
        EF_OPTION_CHOICE("--appearance", 0, &a.appearance, "A", appearances,
                         "full (default): geometry and the skin changes the expression brings\n"
                         "(forehead lines, furrows between the brows, nose wrinkles, the\n"
                         "smile's folds and cheeks, chin boss; docs/rendering.md); none:\n"
                         "geometry only, for comparison"),
    };
    const EfOptSpec spec = {.cmd = k_cmd,
                            .usage = "--face IMAGE --landmarks NEUTRAL.pts --fap IN.fap -o OUT.mp4|OUT_DIR\n"
                                     "                     [--map MAP.fapmap|none] [--side-by-side ORIGINAL_FRAMES_DIR]\n"
                                     "                     [--original-fap ORIG.fap] [--fps F] [--appearance full|none] [--force]",
                            .about = k_about, .opts = opts, .n_opts = (int)(sizeof opts / sizeof opts[0]),
                            .epilog = "A failed or killed run leaves no output behind and OUT as it was.\n"};
    int prc = ef_opt_parse(&spec, argc, argv);
    if (prc != EF_OPT_CONTINUE) return prc;
    if (!a.face) return ef_cli_usage_error(k_cmd, "missing --face IMAGE");
    if (!a.pts) return ef_cli_usage_error(k_cmd, "missing --landmarks NEUTRAL.pts");
    if (!a.fap) return ef_cli_usage_error(k_cmd, "missing --fap IN.fap");
    if (!a.out) return ef_cli_usage_error(k_cmd, "missing -o OUT.mp4|OUT_DIR");
    if (a.sbs && !ef_is_dir(a.sbs)) return ef_cli_usage_error(k_cmd, "--side-by-side: '%s' is not a folder", a.sbs);
    if (a.orig && !a.sbs) return ef_cli_usage_error(k_cmd, "--original-fap is drawn only with --side-by-side FRAMES");
    if ((prc = check_output(a.out, &a.video)) != 0) return prc;
    return render(&a);
}
