/* bench_tracker: accuracy (NME) and speed of the ASM/BTSM tracker beside dlib, in one run.
 *
 *   bench_tracker [--model M] [--data DIR] [--fit-mode btsm|clamp] [--quick] [--no-dlib] [--no-refine]
 *                 [--no-polish] [--single-start] [--no-brow-pass] [--no-profile-step] [--no-manual-profiles] [--no-jaw-prior] [--no-roll-starts] [--robust|--no-robust]
 *
 * 1. Held-out London faces (ids divisible by 5, manual .tem points converted to 68):
 *    NME (outer-eye-corner) of ef_tracker_detect (BENCH_BOX=1: one fit from the cascade's first
 *    box, the figure before session 12), and of dlib's detector+predictor; the same people
 *    smiling against dlib's points for them (BENCH_ONLY=london_smiling runs this block alone).
 * 2. Videos: tracking every frame (each from the previous), NME against dlib's reference
 *    points (video/<name>.dlib68); frames are placed on a 640x490 canvas so that the timing is
 *    at the budget's frame size.
 * Times are per call, thread CPU time (BENCH_WALL=1: wall clock). The sections are in
 * bench_tracker_stills.c and bench_tracker_video.c, the helpers in bench_tracker_util.c. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench_tracker_internal.h"
#include "core/error.h"
#include "tracker/tracker.h"
#ifdef EF_HAVE_DLIB
#include "adapters/dlib.h"
#endif

int main(int argc, char **argv)
{
    const char *model = EF_SOURCE_DIR "/sample_data/models/tracker.efasm", *data = EF_SHARED_DATA, *mode = NULL;
    int quick = 0, no_dlib = 0, no_refine = 0, no_polish = 0, robust = -1, single_start = 0, no_brow_pass = 0, no_profile_step = 0,
        no_manual = 0, no_jaw_prior = 0, no_roll = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--model") && i + 1 < argc) model = argv[++i];
        else if (!strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
        else if (!strcmp(argv[i], "--fit-mode") && i + 1 < argc) mode = argv[++i];
        else if (!strcmp(argv[i], "--quick")) quick = 1;
        else if (!strcmp(argv[i], "--no-dlib")) no_dlib = 1;
        else if (!strcmp(argv[i], "--no-refine")) no_refine = 1;
        else if (!strcmp(argv[i], "--no-polish")) no_polish = 1;
        else if (!strcmp(argv[i], "--single-start")) single_start = 1;
        else if (!strcmp(argv[i], "--no-brow-pass")) no_brow_pass = 1;
        else if (!strcmp(argv[i], "--no-profile-step")) no_profile_step = 1;
        else if (!strcmp(argv[i], "--no-manual-profiles")) no_manual = 1;
        else if (!strcmp(argv[i], "--no-jaw-prior")) no_jaw_prior = 1;
        else if (!strcmp(argv[i], "--no-roll-starts")) no_roll = 1;
        else if (!strcmp(argv[i], "--robust")) robust = 1;
        else if (!strcmp(argv[i], "--no-robust")) robust = 0;
        else {
            fprintf(stderr, "usage: bench_tracker [--model M] [--data DIR] [--fit-mode btsm|clamp] [--quick] [--no-dlib] [--no-refine] [--no-polish] [--single-start] [--no-brow-pass] [--no-profile-step] [--no-manual-profiles] [--no-jaw-prior] [--no-roll-starts] [--robust|--no-robust]\n");
            return 2;
        }
    }
    EfTracker *t = ef_tracker_load(model);
    if (!t || ef_tracker_set_cascade(t, getenv("BENCH_CASCADE")) < 0) {
        fprintf(stderr, "bench_tracker: %s\n", ef_error_message());
        return 1;
    }
    if (no_refine) ef_tracker_set_refine(t, 0);
    if (no_polish) ef_tracker_set_polish(t, 0);
    if (single_start) ef_tracker_set_multistart(t, 0);
    if (no_brow_pass) ef_tracker_set_brow_pass(t, 0);
    if (no_profile_step) ef_tracker_set_profile_step(t, 0);
    if (no_manual) ef_tracker_set_manual_profiles(t, 0);
    if (no_jaw_prior) ef_tracker_set_jaw_prior(t, 0);
    if (no_roll) ef_tracker_set_roll_starts(t, 0);
    printf("rolled starts for a doubtful box fit: %s\n", no_roll ? "off" : "on");
    printf("detection: %s%s\n", single_start ? "one start per box" : "several starts (both detectors, re-seeded)",
           single_start ? "" : no_brow_pass ? ", no brow pass" : ", brow pass");
    if (!single_start)
        printf("detection's profile step: %s\n", no_profile_step ? "off" : no_jaw_prior ? "on, no jaw prior" : "on, with the jaw prior");
    if (!single_start)
        printf("detection's manual profiles (brow pass, jaw step): %s\n",
               !ef_tracker_has_manual_profiles(t) ? "none in the model" : no_manual ? "off" : "on");
    printf("frontal polish: %s\n", !ef_tracker_has_polish(t) ? "none in the model" : no_polish ? "off" : "on");
    if (robust >= 0) ef_tracker_set_robust(t, robust);
    printf("robust point weights: %s\n", ef_tracker_robust(t) ? "on" : "off");
    printf("mouth / eye refinement: %s\n", !ef_tracker_has_refine(t) ? "none in the model" : no_refine ? "off" : "on");
    if (mode) ef_tracker_set_fit_mode(t, strcmp(mode, "clamp") ? EF_FIT_BTSM : EF_FIT_CLAMP);
    printf("model %s, fit mode %s, %d modes\n", model, ef_tracker_fit_mode(t) == EF_FIT_CLAMP ? "clamp" : "btsm",
           ef_tracker_n_modes(t));
    void *dl = NULL;
#ifdef EF_HAVE_DLIB
    if (!no_dlib) {
        dl = ef_dlib_new(NULL);
        if (!dl) fprintf(stderr, "bench_tracker: dlib unavailable: %s\n", ef_error_message());
    }
#else
    (void)no_dlib;
    printf("(built without dlib: no reference timings)\n");
#endif
    printf("detector: %s\n", ef_tracker_detector_name(t));
    const char *only = getenv("BENCH_ONLY"); /* one video, london or london_smiling only (for a quick look) */
    if (only && !strcmp(only, "london_smiling")) {
        london_smiling(t, data);
        quick = 1;
    } else if (only && !strcmp(only, "london")) {
        london(t, data, dl);
        quick = 1;
    } else if (only) {
        video(t, data, only, dl, 0);
        quick = 1;
    } else {
        detection(t, data, quick);
        london(t, data, dl);
        london_smiling(t, data);
        video(t, data, "single_face", dl, 0);
    }
    if (!quick) {
        video(t, data, "cap12_edit", dl, 0);
        video(t, data, "cap13_edit2", dl, 0);
    }
#ifdef EF_HAVE_DLIB
    ef_dlib_free(dl);
#endif
    ef_tracker_free(t);
    return 0;
}
