/* emofap render: animate a neutral face image with a FAP file (synth/render.h), to a video
 * or a folder of PNG frames; optionally side by side with the original frames and the FAP
 * curves (estimated vs original, like the paper's Fig. 3) under them. */
#define _POSIX_C_SOURCE 200809L
#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "adapters/cv.h"
#include "cli/cli.h"
#include "core/alloc.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/log.h"
#include "core/obs.h"
#include "core/pts.h"
#include "core/tem.h"
#include "fapgen/fapmap.h"
#include "synth/render.h"

static const char *k_cmd = "render";

static void help(void)
{
    printf("usage: emofap render --face IMAGE --landmarks NEUTRAL.pts --fap IN.fap -o OUT.mp4|OUT_DIR\n"
           "                     [--map MAP.fapmap|none] [--side-by-side ORIGINAL_FRAMES_DIR]\n"
           "                     [--original-fap ORIG.fap] [--fps F]\n"
           "\n"
           "Animates the neutral face IMAGE (68 landmarks in NEUTRAL.pts) with the 12 FAPs of every\n"
           "frame of IN.fap: FAPs -> 68-point displacements through the FAP -> landmark map, then a\n"
           "piecewise-affine warp over a Delaunay triangulation of the 68 points and the image border.\n"
           "\n"
           "options:\n"
           "  --face IMAGE        the neutral face (any format OpenImageIO reads) (required)\n"
           "  --landmarks PTS     its 68 points, iBUG .pts, or a Psychomorph .tem of the 189-point FRL\n"
           "                      template (converted to the 68 points, core/tem.h) (required)\n"
           "  --fap FILE          the MPEG-4 FAP file to play (required); FAPs masked off are 0\n"
           "  -o, --output OUT    a video (.mp4 or .avi, by OpenCV) or a new folder of PNG frames\n"
           "                      000001.png ... (must not exist or be empty) (required)\n"
           "  --map FILE|none     the FAP -> landmark map (emofap fapmap); default\n"
           "                      <sample_data>/models/default.fapmap when present, else 'none': the\n"
           "                      direct map (each FAP moves its own points, mirrored to the right side)\n"
           "  --side-by-side DIR  put the original frames (images in DIR, sorted by name; frame t of\n"
           "                      the FAP file next to the t-th image) left of the synthesized face, and\n"
           "                      the 12 FAP curves under them with a cursor at the current frame\n"
           "  --original-fap F    the original FAPs drawn with the curves (default: DIR/../faps.fap when\n"
           "                      it exists, as in a corpus sequence folder)\n"
           "  --fps F             video frame rate (default: the FAP file's)\n"
           "  -h, --help          this help\n"
           "\n"
           "Exit codes: 0 ok, 2 bad usage or bad input (message names the file), 1 internal error.\n"
           "A failed run leaves no output behind.\n");
}

static int has_ext(const char *p, const char *ext)
{
    size_t n = strlen(p), e = strlen(ext);
    if (n < e) return 0;
    for (size_t i = 0; i < e; i++) {
        char a = p[n - e + i], b = ext[i];
        if (a >= 'A' && a <= 'Z') a = (char)(a - 'A' + 'a');
        if (a != b) return 0;
    }
    return 1;
}

/* The 12 FAPs of frame t (obs order), 0 where masked off. */
static void fap12_of(const EfFapSeq *f, int t, double out[EF_OBS_NFAP])
{
    for (int k = 0; k < EF_OBS_NFAP; k++) {
        const int id = ef_obs_fap_ids[k];
        const size_t i = (size_t)t * EF_FAP_COUNT + id - 1;
        out[k] = f->mask[i] ? f->value[i] : 0.0;
    }
}

/* ---------------------------------------------------------------- the curves (cairo) */

typedef struct {
    int w, h;           /* the whole curve area */
    int cols, rows;
    double px0[EF_OBS_NFAP], pw; /* plot x origin of each panel and plot width */
    double py0[EF_OBS_NFAP], ph;
    int n_frames;
    uint8_t *rgb;       /* w*h*3 static picture */
} Curves;

static const char *k_fap_names[EF_OBS_NFAP] = {"open_jaw",       "close_t_l_eyelid",  "close_b_l_eyelid",
                                               "raise_l_i_eyebrow", "raise_l_m_eyebrow", "raise_l_o_eyebrow",
                                               "squeeze_l_eyebrow", "lower_t_midlip_o",  "raise_b_midlip_o",
                                               "stretch_l_cornerlip_o", "raise_l_cornerlip_o", "stretch_l_nose"};

static int curves_draw(Curves *c, const EfFapSeq *est, const EfFapSeq *orig)
{
    cairo_surface_t *sf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, c->w, c->h);
    if (cairo_surface_status(sf) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(sf);
        return ef_error_set(EF_ERR_NOMEM, "render: cannot create a %dx%d cairo surface", c->w, c->h);
    }
    cairo_t *cr = cairo_create(sf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    const double cw = (double)c->w / c->cols, ch = (double)c->h / c->rows;
    const int T = c->n_frames;
    c->pw = cw - 50;
    c->ph = ch - 34;
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    for (int k = 0; k < EF_OBS_NFAP; k++) {
        const int col = k % c->cols, row = k / c->cols;
        const double x0 = col * cw + 40, y0 = row * ch + 18;
        c->px0[k] = x0;
        c->py0[k] = y0;
        double lo = 0, hi = 0;
        for (int s = 0; s < 2; s++) {
            const EfFapSeq *f = s ? orig : est;
            if (!f) continue;
            for (int t = 0; t < f->n_frames; t++) {
                double v[EF_OBS_NFAP];
                fap12_of(f, t, v);
                if (v[k] < lo) lo = v[k];
                if (v[k] > hi) hi = v[k];
            }
        }
        if (hi - lo < 1) {
            hi += 0.5;
            lo -= 0.5;
        }
        const double pad = 0.05 * (hi - lo);
        lo -= pad;
        hi += pad;
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_font_size(cr, 11);
        char title[96];
        snprintf(title, sizeof title, "FAP %d %s", ef_obs_fap_ids[k], k_fap_names[k]);
        cairo_move_to(cr, x0, y0 - 5);
        cairo_show_text(cr, title);
        cairo_set_font_size(cr, 9);
        char lab[32];
        snprintf(lab, sizeof lab, "%.0f", hi);
        cairo_move_to(cr, x0 - 36, y0 + 8);
        cairo_show_text(cr, lab);
        snprintf(lab, sizeof lab, "%.0f", lo);
        cairo_move_to(cr, x0 - 36, y0 + c->ph);
        cairo_show_text(cr, lab);
        cairo_set_line_width(cr, 1);
        cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
        cairo_rectangle(cr, x0 + 0.5, y0 + 0.5, c->pw, c->ph);
        cairo_stroke(cr);
        if (lo < 0 && hi > 0) { /* zero line */
            const double yz = y0 + c->ph * (hi - 0) / (hi - lo);
            cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
            cairo_move_to(cr, x0, yz);
            cairo_line_to(cr, x0 + c->pw, yz);
            cairo_stroke(cr);
        }
        for (int s = 1; s >= 0; s--) {
            const EfFapSeq *f = s ? orig : est;
            if (!f || f->n_frames < 1) continue;
            if (s) cairo_set_source_rgb(cr, 0.1, 0.3, 0.9);
            else cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
            cairo_set_line_width(cr, s ? 1.2 : 1.6);
            for (int t = 0; t < f->n_frames; t++) {
                double v[EF_OBS_NFAP];
                fap12_of(f, t, v);
                const double x = x0 + c->pw * (T > 1 ? (double)t / (T - 1) : 0.5);
                const double y = y0 + c->ph * (hi - v[k]) / (hi - lo);
                if (t == 0) cairo_move_to(cr, x, y);
                else cairo_line_to(cr, x, y);
            }
            cairo_stroke(cr);
        }
    }
    /* legend */
    cairo_set_font_size(cr, 11);
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_move_to(cr, c->w - 250, c->h - 4);
    cairo_show_text(cr, "estimated");
    if (orig) {
        cairo_set_source_rgb(cr, 0.1, 0.3, 0.9);
        cairo_move_to(cr, c->w - 160, c->h - 4);
        cairo_show_text(cr, "original (extracted)");
    }
    cairo_surface_flush(sf);
    const unsigned char *d = cairo_image_surface_get_data(sf);
    const int stride = cairo_image_surface_get_stride(sf);
    for (int y = 0; y < c->h; y++) {
        const uint32_t *row = (const uint32_t *)(d + (size_t)y * stride);
        for (int x = 0; x < c->w; x++) {
            const uint32_t p = row[x];
            uint8_t *o = c->rgb + ((size_t)y * c->w + x) * 3;
            o[0] = (uint8_t)(p >> 16);
            o[1] = (uint8_t)(p >> 8);
            o[2] = (uint8_t)p;
        }
    }
    cairo_destroy(cr);
    cairo_surface_destroy(sf);
    return 0;
}

/* Copies the curves into dst (row stride dst_w pixels, at row y_off) with a cursor at frame t. */
static void curves_blit(const Curves *c, int t, uint8_t *dst, int dst_w, int y_off)
{
    for (int y = 0; y < c->h; y++)
        memcpy(dst + ((size_t)(y + y_off) * dst_w) * 3, c->rgb + (size_t)y * c->w * 3, (size_t)c->w * 3);
    const int T = c->n_frames;
    for (int k = 0; k < EF_OBS_NFAP; k++) {
        const int x = (int)lround(c->px0[k] + c->pw * (T > 1 ? (double)t / (T - 1) : 0.5));
        for (int y = (int)c->py0[k]; y <= (int)(c->py0[k] + c->ph); y++) {
            if (x < 0 || x >= c->w) continue;
            uint8_t *p = dst + ((size_t)(y + y_off) * dst_w + x) * 3;
            p[0] = 20, p[1] = 150, p[2] = 40;
        }
    }
}

/* ---------------------------------------------------------------- command */

int ef_cli_render(int argc, char **argv)
{
    if (ef_cli_wants_help(argc, argv)) {
        help();
        return 0;
    }
    const char *face = NULL, *pts_path = NULL, *fap_path = NULL, *out = NULL, *map_path = NULL, *sbs = NULL,
               *orig_path = NULL;
    double fps = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--face") || !strcmp(a, "--landmarks") || !strcmp(a, "--fap") || !strcmp(a, "-o") ||
            !strcmp(a, "--output") || !strcmp(a, "--map") || !strcmp(a, "--side-by-side") ||
            !strcmp(a, "--original-fap") || !strcmp(a, "--fps")) {
            if (!v) return ef_cli_usage_error(k_cmd, "%s needs a value", a);
            i++;
            if (!strcmp(a, "--face")) face = v;
            else if (!strcmp(a, "--landmarks")) pts_path = v;
            else if (!strcmp(a, "--fap")) fap_path = v;
            else if (!strcmp(a, "-o") || !strcmp(a, "--output")) out = v;
            else if (!strcmp(a, "--map")) map_path = v;
            else if (!strcmp(a, "--side-by-side")) sbs = v;
            else if (!strcmp(a, "--original-fap")) orig_path = v;
            else if (!ef_cli_parse_double(k_cmd, a, v, 0.1, 1000, &fps)) return 2;
        } else {
            return ef_cli_usage_error(k_cmd, a[0] == '-' ? "unknown option '%s'" : "unexpected argument '%s'", a);
        }
    }
    if (!face) return ef_cli_usage_error(k_cmd, "missing --face IMAGE");
    if (!pts_path) return ef_cli_usage_error(k_cmd, "missing --landmarks NEUTRAL.pts");
    if (!fap_path) return ef_cli_usage_error(k_cmd, "missing --fap IN.fap");
    if (!out) return ef_cli_usage_error(k_cmd, "missing -o OUT.mp4|OUT_DIR");
    if (sbs && !ef_is_dir(sbs)) return ef_cli_usage_error(k_cmd, "--side-by-side: '%s' is not a folder", sbs);
    const int video = has_ext(out, ".mp4") || has_ext(out, ".avi");
    if (!video && ef_is_file(out)) return ef_cli_usage_error(k_cmd, "-o: '%s' is a file (give a .mp4/.avi or a new folder)", out);
    {   /* a video name OpenCV is not asked to write would silently become a folder of PNGs */
        static const char *const other[] = {".mkv", ".mov", ".webm", ".gif", ".wmv", ".flv", ".m4v", ".mpg", ".mpeg", ".ogv"};
        for (size_t k = 0; k < sizeof other / sizeof *other; k++)
            if (has_ext(out, other[k]) && !ef_is_dir(out))
                return ef_cli_usage_error(k_cmd, "-o: '%s': %s is not supported (give a .mp4 or .avi video or a folder)",
                                          out, other[k]);
    }

    int exit_code = 0, made_dir = 0;
    EfImage *img = NULL, *frame = NULL, *canvas = NULL, *orig_img = NULL, *orig_scaled = NULL;
    EfShape neutral;
    EfFapSeq *fs = NULL, *ofs = NULL;
    EfFapMap *map = NULL;
    EfSynthRenderer *r = NULL;
    EfCvVideoWriter *vw = NULL;
    char **onames = NULL;
    int n_orig = 0;
    Curves cv;
    memset(&cv, 0, sizeof cv);
    char tmp[4096] = "";

    if (has_ext(pts_path, ".tem") ? ef_tem_read_ibug68(pts_path, &neutral) != 0 : ef_pts_read(pts_path, &neutral) != 0)
        goto fail;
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
    frame = ef_image_new(img->width, img->height, 3, EF_PIX_U8);
    if (!frame) goto fail;
    const int W = img->width, H = img->height;
    int CW = W, CH = H; /* canvas */
    if (sbs) {
        if (ef_list_dir(sbs, NULL, &onames, &n_orig) != 0) goto fail;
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
        cv.w = CW;
        cv.cols = 4;
        cv.rows = 3;
        cv.h = 3 * 110;
        CH = H + cv.h;
        cv.n_frames = fs->n_frames;
        cv.rgb = ef_malloc_array((size_t)cv.w * cv.h, 3);
        orig_scaled = ef_image_new(W, H, 3, EF_PIX_U8);
        canvas = ef_image_new(CW, CH, 3, EF_PIX_U8);
        if (!cv.rgb || !orig_scaled || !canvas) goto fail;
    }
    if (orig_path && ef_fap_read(orig_path, &ofs) != 0) goto fail;
    if (sbs && curves_draw(&cv, fs, ofs) != 0) goto fail;
    if (fps <= 0) fps = fs->fps > 0 ? fs->fps : 25.0;

    /* output into a temporary beside the target, renamed at the end */
    {
        char dir[2048];
        snprintf(dir, sizeof dir, "%.2000s", out);
        char *slash = strrchr(dir, '/');
        const char *base = slash ? slash + 1 : dir;
        if (slash) *slash = '\0';
        const int n = snprintf(tmp, sizeof tmp, "%s%s.%s.partial-%ld%s", slash ? dir : "", slash ? "/" : "", base,
                               (long)getpid(), video ? (has_ext(out, ".avi") ? ".avi" : ".mp4") : "");
        if (n < 0 || (size_t)n >= sizeof tmp) {
            tmp[0] = '\0';
            ef_error_set(EF_ERR_RANGE, "%s: output path too long", out);
            goto fail;
        }
    }
    if (video) {
        vw = ef_cv_video_writer_open(tmp, CW, CH, fps);
        if (!vw) { /* the adapter names the temporary file: name the user's */
            ef_error_set(EF_ERR_IO, "%s: cannot write the video (is the folder writable? OpenCV has no %s encoder?)",
                         out, has_ext(out, ".avi") ? "MJPG" : "mp4v");
            goto fail;
        }
    } else {
        if (ef_is_dir(out)) {
            char **names = NULL;
            int n = 0;
            if (ef_list_dir(out, NULL, &names, &n) != 0) goto fail;
            ef_free_names(names, n);
            if (n > 0) {
                ef_error_set(EF_ERR_USAGE, "%s: the output folder exists and is not empty", out);
                goto fail;
            }
        }
        if (ef_mkdirs(tmp) != 0) goto fail;
        made_dir = 1;
    }
    ef_progress_begin("render", fs->n_frames);
    for (int t = 0; t < fs->n_frames; t++) {
        double f12[EF_OBS_NFAP];
        fap12_of(fs, t, f12);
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
            if (ef_cv_resize(ef_image_u8(orig_img), orig_img->width, orig_img->height, 3, ef_image_u8(orig_scaled), W,
                             H) != 0)
                goto fail;
            uint8_t *cd = ef_image_u8(canvas);
            for (int y = 0; y < H; y++) {
                memcpy(cd + (size_t)y * CW * 3, ef_image_u8(orig_scaled) + (size_t)y * W * 3, (size_t)W * 3);
                memcpy(cd + ((size_t)y * CW + W) * 3, ef_image_u8(frame) + (size_t)y * W * 3, (size_t)W * 3);
            }
            curves_blit(&cv, t, cd, CW, H);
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
        int rc = ef_cv_video_writer_close(vw);
        vw = NULL;
        if (rc) goto fail;
        if (rename(tmp, out) != 0) {
            ef_error_set(EF_ERR_IO, "%s: cannot rename the finished video into place", out);
            goto fail;
        }
    } else {
        if (ef_is_dir(out) && rmdir(out) != 0) { /* empty (checked above) */
            ef_error_set(EF_ERR_IO, "%s: cannot replace the empty output folder", out);
            goto fail;
        }
        if (rename(tmp, out) != 0) {
            ef_error_set(EF_ERR_IO, "%s: cannot rename the finished folder into place", out);
            goto fail;
        }
        made_dir = 0;
    }
    printf("render: %d frames (%dx%d, %s map%s) -> %s\n", fs->n_frames, CW, CH, map ? "learned" : "direct",
           sbs ? ", side by side" : "", out);
    goto done;
fail:
    ef_progress_end();
    exit_code = ef_cli_fail(k_cmd);
    if (vw) {
        ef_cv_video_writer_close(vw);
        vw = NULL;
    }
    if (video && tmp[0]) remove(tmp);
    if (made_dir) ef_remove_tree(tmp);
done:
    ef_free_names(onames, n_orig);
    free(cv.rgb);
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
