/* emofap render: animate a neutral face image with a FAP file (synth/render.h), to a video
 * or a folder of PNG frames; optionally side by side with the original frames and the FAP
 * curves (estimated vs original, like the paper's Fig. 3) under them (plot/plot.h). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "adapters/cv.h"
#include "cli/cli.h"
#include "cli/opt.h"
#include "core/error.h"
#include "core/tmpname.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/log.h"
#include "core/obs.h"
#include "core/pts.h"
#include "core/tem.h"
#include "core/txn.h"
#include "fapgen/fapgen.h"
#include "fapgen/fapmap.h"
#include "plot/plot.h"
#include "synth/render.h"

static const char *k_cmd = "render";

static const char k_about[] =
    "Animates the neutral face IMAGE (68 landmarks in NEUTRAL.pts) with the 12 FAPs of every\n"
    "frame of IN.fap: FAPs -> 68-point displacements through the FAP -> landmark map, then a\n"
    "piecewise-affine warp of the face (the 68 points, skin points that move with them, a ring of\n"
    "fixed anchors around the face: nothing outside it moves), with the skin changes of the\n"
    "expression drawn on it (--appearance).\n"
    "A video is written to a temporary beside OUT and renamed over it when complete and verified.\n"
    "A folder of PNG frames is committed all-or-nothing (core/txn.h): the frames are staged in a\n"
    "hidden folder beside OUT and swapped in at the end, so a failure or a kill leaves OUT as it\n"
    "was. The folder is marked as render's (.emofap-render); --force replaces such a folder (its\n"
    "frames; any other file in it is kept) and never a folder render did not write.\n";

/* A PNG-folder output: the marker render leaves in it, and what render owns there (the
 * frames and the marker; anything else an earlier folder holds is carried over by the txn). */
static const char k_marker[] = ".emofap-render";
static const char *const k_owned[] = {"[0-9][0-9][0-9][0-9][0-9][0-9]*.png", ".emofap-render", NULL};

int ef_cli_render(int argc, char **argv)
{
    const char *face = NULL, *pts_path = NULL, *fap_path = NULL, *out = NULL, *map_path = NULL, *sbs = NULL,
               *orig_path = NULL;
    double fps = 0;
    int force = 0, appearance = 0;
    static const char *const appearances[] = {"full", "none", NULL};
    const EfOpt opts[] = {
        EF_OPTION_STRING("--face", 0, &face, "IMAGE", "the neutral face (any format OpenImageIO reads) (required)"),
        EF_OPTION_STRING("--landmarks", 0, &pts_path, "PTS",
                         "its 68 points, iBUG .pts, or a Psychomorph .tem of the 189-point FRL\n"
                         "template (converted to the 68 points, core/tem.h) (required)"),
        EF_OPTION_STRING("--fap", 0, &fap_path, "FILE", "the MPEG-4 FAP file to play (required); FAPs masked off are 0"),
        EF_OPTION_STRING("--output", 'o', &out, "OUT",
                         "a video (.mp4 or .avi, by OpenCV) or a new folder of PNG frames\n"
                         "000001.png ... (must not exist or be empty, unless --force; a new\n"
                         "folder's name must not end in an image or other video extension) (required)"),
        EF_OPTION_FLAG("--force", 0, &force,
                       "replace the frames of an earlier render in the -o folder (a folder\n"
                       "render wrote: it holds .emofap-render; other files in it are kept)"),
        EF_OPTION_STRING("--map", 0, &map_path, "FILE|none",
                         "the FAP -> landmark map (emofap fapmap); default\n"
                         "<sample_data>/models/default.fapmap when present, else 'none': the\n"
                         "direct map (each FAP moves its own points, mirrored to the right side)"),
        EF_OPTION_STRING("--side-by-side", 0, &sbs, "DIR",
                         "put the original frames (images in DIR, sorted by name; frame t of\n"
                         "the FAP file next to the t-th image) left of the synthesized face, and\n"
                         "the 12 FAP curves under them with a cursor at the current frame"),
        EF_OPTION_STRING("--original-fap", 0, &orig_path, "F",
                         "the original FAPs drawn with the curves (default: DIR/../faps.fap when\n"
                         "it exists, as in a corpus sequence folder)"),
        EF_OPTION_DOUBLE("--fps", 0, &fps, "F", 0.1, 1000, "video frame rate (default: the FAP file's)"),
        EF_OPTION_CHOICE("--appearance", 0, &appearance, "A", appearances,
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
    if (!face) return ef_cli_usage_error(k_cmd, "missing --face IMAGE");
    if (!pts_path) return ef_cli_usage_error(k_cmd, "missing --landmarks NEUTRAL.pts");
    if (!fap_path) return ef_cli_usage_error(k_cmd, "missing --fap IN.fap");
    if (!out) return ef_cli_usage_error(k_cmd, "missing -o OUT.mp4|OUT_DIR");
    if (sbs && !ef_is_dir(sbs)) return ef_cli_usage_error(k_cmd, "--side-by-side: '%s' is not a folder", sbs);
    if (orig_path && !sbs) return ef_cli_usage_error(k_cmd, "--original-fap is drawn only with --side-by-side FRAMES");
    const int video = ef_name_has_suffix(out, ".mp4") || ef_name_has_suffix(out, ".avi");
    if (!video && ef_is_file(out)) return ef_cli_usage_error(k_cmd, "-o: '%s' is a file (give a .mp4/.avi or a new folder)", out);
    {   /* a video name OpenCV is not asked to write, or an image's name (-o out.png), would
         * silently become a folder of PNGs; a folder that exists is checked by its marker below */
        static const char *const other[] = {".mkv", ".mov", ".webm", ".gif", ".wmv", ".flv", ".m4v", ".mpg", ".mpeg",
                                            ".ogv", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".webp", ".exr"};
        for (size_t k = 0; k < sizeof other / sizeof *other; k++)
            if (ef_name_has_suffix(out, other[k]) && !ef_is_dir(out))
                return ef_cli_usage_error(k_cmd, k < 10 ? "-o: '%s': %s is not supported (give a .mp4 or .avi video or a folder)"
                                                        : "-o: '%s' names a %s image, but render writes a video (.mp4, .avi) "
                                                          "or a folder of PNG frames: give a folder name such as 'frames'",
                                          out, other[k]);
    }

    int exit_code = 0, rc = 0;
    EfTxn *txn = NULL; /* the PNG folder's commit */
    EfImage *img = NULL, *frame = NULL, *canvas = NULL, *orig_img = NULL, *orig_scaled = NULL;
    EfShape neutral;
    EfFapSeq *fs = NULL, *ofs = NULL;
    EfFapMap *map = NULL;
    EfSynthRenderer *r = NULL;
    EfCvVideoWriter *vw = NULL;
    char **onames = NULL;
    int n_orig = 0;
    EfPlotFapCurves *cv = NULL;
    char tmp[4096] = "";

    if (ef_name_has_suffix(pts_path, ".tem") ? ef_tem_read_ibug68(pts_path, &neutral) != 0 : ef_pts_read(pts_path, &neutral) != 0)
        goto fail;
    { /* a degenerate neutral is the landmarks' fault, not the .fap's: say so before frame 0 */
        EfFapu fu;
        if (ef_fapgen_fapu(&neutral, &fu) != 0) {
            ef_error_prefix("%s: not usable as the neutral face (the FAP units are measured on it)", pts_path);
            goto fail;
        }
    }
    img = ef_image_read(face, 3);
    if (!img) goto fail;
    if (ef_fap_read(fap_path, &fs) != 0) goto fail;
    if (fs->n_frames < 1) {
        ef_error_set(EF_ERR_FORMAT, "%s: no frames", fap_path);
        goto fail;
    }
    {   /* which of the 12 FAPs the mask ever sets: none means nothing to animate */
        int used = 0, n_used = 0;
        char missing[128] = "";
        for (int k = 0; k < EF_OBS_NFAP; k++) {
            int on = 0;
            for (int t = 0; t < fs->n_frames && !on; t++) on = fs->mask[(size_t)t * EF_FAP_COUNT + ef_obs_fap_ids[k] - 1];
            if (on) n_used++;
            else {
                const size_t l = strlen(missing);
                snprintf(missing + l, sizeof missing - l, "%s%d", l ? ", " : "", ef_obs_fap_ids[k]);
            }
            used |= on;
        }
        if (!used) {
            ef_error_set(EF_ERR_FORMAT, "%s: the masks set none of the 12 FAPs the renderer animates "
                                        "(3 19 21 31 33 35 37 51 52 53 59 61)", fap_path);
            goto fail;
        }
        if (n_used < EF_OBS_NFAP) ef_log_warn("%s: FAP(s) %s masked off in every frame: rendered as 0", fap_path, missing);
    }
    if (!map_path) {
        char def[4096];
        snprintf(def, sizeof def, "%s/models/default.fapmap", ef_cli_sample_data_dir());
        if (ef_is_file(def)) {
            if (ef_fapmap_read(def, &map) != 0) goto fail;
            ef_log_info("FAP -> landmark map: %s", def);
        } else {
            ef_log_info("FAP -> landmark map: direct (no %s)", def);
        }
    } else if (strcmp(map_path, "none") != 0) {
        if (ef_fapmap_read(map_path, &map) != 0) goto fail;
    }
    r = ef_synth_renderer_new(img, &neutral);
    if (!r) {
        ef_error_prefix("%s with %s", face, pts_path);
        goto fail;
    }
    if (appearance && ef_synth_renderer_set_appearance(r, EF_SYNTH_APPEARANCE_NONE) != 0) goto fail;
    frame = ef_image_new(img->width, img->height, 3, EF_PIX_U8);
    if (!frame) goto fail;
    const int W = img->width, H = img->height;
    int CW = W, CH = H; /* canvas */
    if (sbs) {
        if (ef_image_list_dir(sbs, &onames, &n_orig) != 0) goto fail;
        if (n_orig == 0) {
            ef_error_set(EF_ERR_NOTFOUND, "%s: no image files in the --side-by-side folder", sbs);
            goto fail;
        }
        if (n_orig < fs->n_frames)
            ef_log_warn("%s: %d frame(s) for the %d of %s: the last one is repeated", sbs, n_orig, fs->n_frames, fap_path);
        if (!orig_path) {
            char guess[4096];
            snprintf(guess, sizeof guess, "%s/../faps.fap", sbs);
            if (ef_is_file(guess) && ef_fap_read(guess, &ofs) != 0) {
                ef_log_warn("%s: not drawn: %s", guess, ef_error_message());
                ofs = NULL;
                ef_error_clear();
            }
        }
        CW = 2 * W;
        CH = H + 3 * 110;
        orig_scaled = ef_image_new(W, H, 3, EF_PIX_U8);
        canvas = ef_image_new(CW, CH, 3, EF_PIX_U8);
        if (!orig_scaled || !canvas) goto fail;
    }
    if (orig_path && ef_fap_read(orig_path, &ofs) != 0) goto fail;
    if (sbs && !(cv = ef_plot_fap_curves_new(CW, CH - H, 4, 3, fs, ofs))) goto fail;
    if (fps <= 0) fps = fs->fps > 0 ? fs->fps : 25.0;

    if (video) { /* into a temporary beside the target, renamed at the end */
        char dir[2048];
        snprintf(dir, sizeof dir, "%.2000s", out);
        char *slash = strrchr(dir, '/');
        const char *base = slash ? slash + 1 : dir;
        if (slash) *slash = '\0';
        char prefix[2048];
        snprintf(prefix, sizeof prefix, ".%.2000s.partial-", base);
        ef_remove_dead_partials(slash ? dir : ".", prefix); /* a killed run's temporary */
        if (ef_temp_name(tmp, sizeof tmp, out, "partial", ef_name_has_suffix(out, ".avi") ? ".avi" : ".mp4") != 0) {
            tmp[0] = '\0';
            goto fail;
        }
        vw = ef_cv_video_writer_open(tmp, CW, CH, fps);
        if (!vw) { /* the adapter names the temporary file: name the user's */
            ef_error_set(EF_ERR_IO, "%s: cannot write the video (is the folder writable? OpenCV has no %s encoder?)",
                         out, ef_name_has_suffix(out, ".avi") ? "MJPG" : "mp4v");
            goto fail;
        }
    } else {
        /* under the txn's lock (a second render into OUT: EF_ERR_BUSY), so the check and the
         * commit see the same folder */
        if (!(txn = ef_txn_begin(out, k_owned))) goto fail;
        if (ef_is_dir(out) && (rc = ef_txn_check_marked(out, k_marker, force, "emofap render")) != 0) goto fail;
        snprintf(tmp, sizeof tmp, "%s", ef_txn_dir(txn));
    }
    ef_progress_begin("render", fs->n_frames);
    for (int t = 0; t < fs->n_frames; t++) {
        double f12[EF_OBS_NFAP];
        ef_fap_get12(fs, t, f12);
        if (ef_synth_renderer_fap(r, map, f12, frame, NULL) != 0) {
            ef_error_prefix("%s: frame %d", fap_path, t);
            goto fail;
        }
        EfImage *shown = frame;
        if (sbs) {
            char p[4096];
            const int oi = t < n_orig ? t : n_orig - 1;
            if (ef_path_join(p, sizeof p, sbs, onames[oi]) != 0) goto fail;
            ef_image_free(orig_img);
            orig_img = ef_image_read(p, 3);
            if (!orig_img) goto fail;
            /* at its own aspect ratio (a 4:3 video beside a square face is not stretched) */
            if (ef_cv_resize_fit(ef_image_u8(orig_img), orig_img->width, orig_img->height, 3, ef_image_u8(orig_scaled),
                                 W, H, 24) != 0)
                goto fail;
            if (ef_plot_compose_side_by_side(canvas, orig_scaled, frame, cv, t) != 0) goto fail;
            shown = canvas;
        }
        if (video) {
            if (ef_cv_video_writer_write_rgb(vw, ef_image_u8(shown)) != 0) goto fail;
        } else {
            char name[32], p[4096];
            snprintf(name, sizeof name, "%06d.png", t + 1);
            if (ef_path_join(p, sizeof p, tmp, name) != 0 || ef_image_write(p, shown) != 0) goto fail;
        }
        ef_progress_step(t + 1);
    }
    ef_progress_end();
    if (video) {
        rc = ef_cv_video_writer_close(vw);
        vw = NULL;
        if (rc) goto fail;
        if (rename(tmp, out) != 0) {
            ef_error_set(EF_ERR_IO, "%s: cannot rename the finished video into place", out);
            goto fail;
        }
    } else {
        char p[4096], note[256];
        snprintf(note, sizeof note, "emofap render: %d frames %dx%d from %.200s\n", fs->n_frames, CW, CH, fap_path);
        if (ef_txn_path(txn, k_marker, p, sizeof p) != 0 || ef_write_file_atomic(p, note, strlen(note)) != 0)
            goto fail;
        rc = ef_txn_commit(txn); /* syncs, swaps; on failure before the swap OUT is unchanged */
        txn = NULL;
        if (rc) goto fail;
    }
    printf("render: %d frames (%dx%d, %s map, appearance %s%s) -> %s\n", fs->n_frames, CW, CH, map ? "learned" : "direct",
           appearance ? "none" : "full", sbs ? ", side by side" : "", out);
    goto done;
fail:
    ef_progress_end();
    exit_code = ef_cli_fail(k_cmd);
    if (vw) {
        ef_cv_video_writer_close(vw);
        vw = NULL;
    }
    if (video && tmp[0]) remove(tmp);
    ef_txn_abort(txn); /* leaves OUT as it was */
done:
    ef_free_names(onames, n_orig);
    ef_plot_fap_curves_free(cv);
    ef_synth_renderer_free(r);
    ef_fapmap_free(map);
    ef_fap_free(fs);
    ef_fap_free(ofs);
    ef_image_free(img);
    ef_image_free(frame);
    ef_image_free(canvas);
    ef_image_free(orig_img);
    ef_image_free(orig_scaled);
    return exit_code;
}
