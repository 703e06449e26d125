/* emofap detect: the 68 landmarks of single images (one .pts + .fit per image). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"
#include "core/error.h"
#include "core/fsutil.h"
#include "core/image.h"
#include "core/pts.h"
#include "tracker/tracker.h"
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

#define CMD "detect"

static void help(void)
{
    printf("usage: emofap detect IMAGE... -o OUT_DIR [options]\n"
           "\n"
           "Finds the face in each image and its 68 landmarks (iBUG scheme). Writes OUT_DIR/NAME.pts\n"
           "and OUT_DIR/NAME.fit (fit quality, see docs/tracker.md) for every image NAME.ext with a face.\n"
           "An image without a face (or unreadable, or smaller than 32x32) is reported as\n"
           "'IMAGE: no face' and gets no output; the exit code is then 2 (0 when every image had a face).\n"
           "\n"
           "options:\n"
           "  -o, --output DIR   output folder (created; required)\n"
           "  --model M          tracker model (default SAMPLE_DATA/models/tracker.asm)\n"
           "  --backend B        asm (default) or dlib"
#ifndef EF_HAVE_DLIB
           " (not built in this binary)"
#endif
           "\n"
           "  --cascade XML      face detector for the asm backend\n"
           "                     (default " EF_TRACKER_DEFAULT_CASCADE ")\n"
           "  -h, --help         this help\n");
}

/* NAME of path without folder and extension. */
static void stem(const char *path, char *out, size_t n)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(out, n, "%s", b);
    char *d = strrchr(out, '.');
    if (d && d != out) *d = '\0';
}

int ef_cli_detect(int argc, char **argv)
{
    if (ef_cli_wants_help(argc, argv)) {
        help();
        return 0;
    }
    const char *out = NULL, *model = NULL, *backend = "asm", *cascade = NULL;
    char def_model[4096];
    const char **imgs = calloc((size_t)argc, sizeof *imgs);
    int ni = 0, rc = 2, nofaces = 0, made_out = 0, written = 0;
    EfTracker *t = NULL;
#ifdef EF_HAVE_DLIB
    EfDlib *dl = NULL;
#endif
    if (!imgs) return 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && i + 1 < argc) out = argv[++i];
        else if (!strcmp(a, "--model") && i + 1 < argc) model = argv[++i];
        else if (!strcmp(a, "--backend") && i + 1 < argc) backend = argv[++i];
        else if (!strcmp(a, "--cascade") && i + 1 < argc) cascade = argv[++i];
        else if (a[0] == '-' && a[1]) {
            rc = ef_cli_usage_error(CMD, "unknown or incomplete option '%s'", a);
            goto done;
        } else imgs[ni++] = a;
    }
    if (!out) {
        rc = ef_cli_usage_error(CMD, "-o OUT_DIR is required");
        goto done;
    }
    if (ni == 0) {
        rc = ef_cli_usage_error(CMD, "give at least one IMAGE");
        goto done;
    }
    int use_dlib = !strcmp(backend, "dlib");
    if (!use_dlib && strcmp(backend, "asm")) {
        rc = ef_cli_usage_error(CMD, "--backend expects asm or dlib, got '%s'", backend);
        goto done;
    }
    if (use_dlib) {
#ifdef EF_HAVE_DLIB
        if (!(dl = ef_dlib_new(NULL))) {
            rc = ef_cli_fail(CMD);
            goto done;
        }
#else
        rc = ef_cli_usage_error(CMD, "this emofap was built without dlib: --backend dlib is unavailable");
        goto done;
#endif
    } else {
        if (!model) {
            snprintf(def_model, sizeof def_model, "%s/models/tracker.asm", ef_cli_sample_data_dir());
            model = def_model;
        }
        if (!(t = ef_tracker_load(model)) || ef_tracker_set_cascade(t, cascade) < 0) {
            rc = ef_cli_fail(CMD);
            goto done;
        }
    }
    made_out = !ef_is_dir(out);
    if (ef_mkdirs(out) < 0) {
        rc = ef_cli_fail(CMD);
        goto done;
    }
    for (int i = 0; i < ni; i++) {
        EfImage *g = ef_image_read(imgs[i], 1);
        if (!g) {
            fprintf(stderr, "emofap " CMD ": %s: no face (cannot read the image: %s)\n", imgs[i], ef_error_message());
            nofaces++;
            continue;
        }
        EfShape s;
        EfFitInfo fi;
        int r;
#ifdef EF_HAVE_DLIB
        if (use_dlib) {
            r = g->width < 32 || g->height < 32 ? ef_error_set(EF_ERR_NOFACE, "no face: image smaller than 32x32")
                                                 : ef_dlib_detect(dl, ef_image_u8(g), g->width, g->height, &s, NULL);
            memset(&fi, 0, sizeof fi);
            fi.nme_hat = fi.val_score = -1;
            for (int k = 0; k < EF_SHAPE_N; k++) fi.point_conf[k] = 1;
            fi.quality = 1;
            fi.status = EF_TRACK_DETECTED;
        } else
#endif
            r = ef_tracker_detect(t, g, &s, NULL, &fi);
        ef_image_free(g);
        if (r == EF_ERR_NOFACE) {
            fprintf(stderr, "emofap " CMD ": %s: %s\n", imgs[i], ef_error_message());
            nofaces++;
            continue;
        }
        if (r < 0) {
            ef_error_prefix("%s", imgs[i]);
            rc = ef_cli_fail(CMD);
            goto done;
        }
        char name[1024], path[4096];
        stem(imgs[i], name, sizeof name);
        snprintf(path, sizeof path, "%s/%s.pts", out, name);
        if (ef_pts_write(path, &s) < 0) {
            rc = ef_cli_fail(CMD);
            goto done;
        }
        snprintf(path, sizeof path, "%s/%s.fit", out, name);
        if (ef_tracker_fit_write(path, &fi) < 0) {
            rc = ef_cli_fail(CMD);
            goto done;
        }
        written++;
        printf("%s: face, quality %.3f -> %s/%s.pts\n", imgs[i], fi.quality, out, name);
    }
    rc = nofaces ? 2 : 0;
done:
    if (made_out && !written) rmdir(out); /* no partial output: the folder this run created, empty */
    ef_tracker_free(t);
#ifdef EF_HAVE_DLIB
    ef_dlib_free(dl);
#endif
    free(imgs);
    return rc;
}
