/* emofap synth: an (E, A) trace -> the maximum-likelihood FAP sequence under an emotion's
 * SS_DBN (Section V of the paper; synth/synth.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/alloc.h"
#include "core/error.h"
#include "core/fap.h"
#include "core/log.h"
#include "core/obs.h"
#include "core/trace.h"
#include "synth/models.h"
#include "synth/synth.h"

static const char *k_cmd = "synth";

static void help(void)
{
    printf("usage: emofap synth MODELDIR --emotion E --trace TRACE.csv -o OUT.fap [--obs OUT.csv]\n"
           "                    [--method nbest|posterior|mlpg] [--topology auto|chain|bidir] [--nbest N]\n"
           "                    [--iters K] [--online LAG]\n"
           "\n"
           "Estimates the FAP sequence of maximum likelihood p(E, V | model) for an (evaluation,\n"
           "activation) trace under the model MODELDIR/<E>.ssdbn (as `emofap train` writes them):\n"
           "Eq. 6 of the paper from the E-only posterior, then EM iterations.\n"
           "\n"
           "options:\n"
           "  --emotion E      the model to use, or 'auto': the model with the highest p(E | model)\n"
           "                   (required)\n"
           "  --trace FILE     trace CSV (frame,time,evaluation,activation), one row per frame (required)\n"
           "  -o, --output F   the MPEG-4 .fap file to write (the 12 FAPs, integer FAPU) (required)\n"
           "  --obs FILE       also write an observation CSV (E, A and the 12 FAPs, fractional FAPU)\n"
           "                   FAP values are clamped to [-100000, 100000] FAPU in both files (the\n"
           "                   .fap also rounds them to integers; --obs keeps the fraction)\n"
           "  --method M       nbest: posterior over the N best state paths (the paper);\n"
           "                   posterior: full forward-backward, exact EM (default);\n"
           "                   mlpg: smooth trajectory by maximum-likelihood parameter generation\n"
           "                   (needs a model trained with delta features)\n"
           "  --topology T     bidir: the trained chain made able to go back (its transitions on the\n"
           "                   training sequences plus their time reversals), no end constraint, so the\n"
           "                   face follows a long curve up, down and up again; chain: the model as\n"
           "                   trained (the paper: climbs once, must end in the last state); auto\n"
           "                   (default): bidir, chain for --method nbest\n"
           "  --nbest N        paths for --method nbest (default 10)\n"
           "  --iters K        EM iterations after the E-only estimate, 0..1000 (default 10; stops\n"
           "                   earlier when log p(E, V) has converged)\n"
           "  --online LAG     causal fixed-lag estimation instead (LAG frames of latency, >= 0): each\n"
           "                   frame from the state posterior given the trace up to LAG frames later\n"
           "  --local-iters K  mixture EM steps per frame in --online mode (default 3)\n"
           "  --fps F          frame rate written to the .fap file (default: from the trace's time\n"
           "                   column, else 25)\n"
           "  -h, --help       this help\n"
           "\n"
           "Prints the chosen emotion, the method, the iterations and log p(E, V).\n"
           "Exit codes: 0 ok, 2 bad usage or bad input (message names the file), 1 internal error.\n");
}

/* Frame rate from the trace's time column (median step), or 0 if it has none. */
static double trace_fps(const EfTrace *t)
{
    if (t->n < 2) return 0;
    const double span = t->time[t->n - 1] - t->time[0];
    if (!(span > 0)) return 0;
    const double fps = (t->n - 1) / span;
    return fps > 0.1 && fps < 1000 ? fps : 0;
}

int ef_cli_synth(int argc, char **argv)
{
    if (ef_cli_wants_help(argc, argv)) {
        help();
        return 0;
    }
    const char *dir = NULL, *emotion = NULL, *trace_path = NULL, *out_path = NULL, *obs_path = NULL;
    EfSynthOpts o;
    ef_synth_opts_default(&o);
    long online = -1, local_iters = 3;
    const char *offline_opt = NULL; /* --method/--nbest/--iters: meaningless with --online */
    double fps = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--emotion") || !strcmp(a, "--trace") || !strcmp(a, "-o") || !strcmp(a, "--output") ||
            !strcmp(a, "--obs") || !strcmp(a, "--method") || !strcmp(a, "--nbest") || !strcmp(a, "--iters") ||
            !strcmp(a, "--online") || !strcmp(a, "--local-iters") || !strcmp(a, "--fps") ||
            !strcmp(a, "--topology")) {
            if (!v) return ef_cli_usage_error(k_cmd, "%s needs a value", a);
            i++;
            long n;
            if (!strcmp(a, "--method") || !strcmp(a, "--nbest") || !strcmp(a, "--iters") || !strcmp(a, "--topology"))
                offline_opt = a;
            if (!strcmp(a, "--emotion")) emotion = v;
            else if (!strcmp(a, "--trace")) trace_path = v;
            else if (!strcmp(a, "-o") || !strcmp(a, "--output")) out_path = v;
            else if (!strcmp(a, "--obs")) obs_path = v;
            else if (!strcmp(a, "--method")) {
                if (ef_synth_method_parse(v, &o.method)) return ef_cli_usage_error(k_cmd, "--method: %s", ef_error_message());
            } else if (!strcmp(a, "--topology")) {
                if (ef_synth_topology_parse(v, &o.topology))
                    return ef_cli_usage_error(k_cmd, "--topology: %s", ef_error_message());
            } else if (!strcmp(a, "--nbest")) {
                if (!ef_cli_parse_int(k_cmd, a, v, 1, 100000, &n)) return 2;
                o.n_best = (int)n;
            } else if (!strcmp(a, "--iters")) {
                if (!ef_cli_parse_int(k_cmd, a, v, 0, 1000, &n)) return 2;
                o.max_iters = (int)n;
            } else if (!strcmp(a, "--online")) {
                if (!ef_cli_parse_int(k_cmd, a, v, 0, 100000, &online)) return 2;
            } else if (!strcmp(a, "--local-iters")) {
                if (!ef_cli_parse_int(k_cmd, a, v, 0, 1000, &local_iters)) return 2;
            } else {
                if (!ef_cli_parse_double(k_cmd, a, v, 0.1, 1000, &fps)) return 2;
            }
        } else if (a[0] == '-' && a[1]) {
            return ef_cli_usage_error(k_cmd, "unknown option '%s'", a);
        } else if (!dir) {
            dir = a;
        } else {
            return ef_cli_usage_error(k_cmd, "unexpected argument '%s'", a);
        }
    }
    if (!dir) return ef_cli_usage_error(k_cmd, "missing MODELDIR");
    if (!emotion) return ef_cli_usage_error(k_cmd, "missing --emotion (a model name in MODELDIR, or auto)");
    if (!trace_path) return ef_cli_usage_error(k_cmd, "missing --trace");
    if (!out_path) return ef_cli_usage_error(k_cmd, "missing -o OUT.fap");
    if (online >= 0 && offline_opt)
        return ef_cli_usage_error(k_cmd, "%s is for the offline estimator; --online uses its own fixed-lag "
                                         "posterior (see --local-iters)", offline_opt);

    int exit_code = 0;
    EfSynthModelSet *ms = NULL;
    EfTrace *tr = NULL;
    double *ea = NULL, *fap = NULL, *lps = NULL;
    EfFapSeq *fs = NULL;
    EfObs *ob = NULL;
    EfSynthOnline *on = NULL;
    ms = ef_synth_modelset_read(dir);
    if (!ms) goto fail;
    if (ef_trace_read(trace_path, &tr) != 0) goto fail;
    const int T = tr->n;
    if (T < 1) {
        ef_error_set(EF_ERR_FORMAT, "%s: the trace has no frames", trace_path);
        goto fail;
    }
    ea = ef_malloc_array((size_t)T * 2, sizeof *ea);
    if (!ea) goto fail;
    for (int t = 0; t < T; t++) {
        ea[2 * t] = tr->e[t];
        ea[2 * t + 1] = tr->a[t];
    }
    int mi;
    if (!strcmp(emotion, "auto")) {
        lps = ef_malloc_array((size_t)ms->n, sizeof *lps);
        if (!lps) goto fail;
        mi = ef_synth_pick_model((const EfSsdbn *const *)ms->models, ms->n, ea, T, lps);
        if (mi < 0) {
            ef_error_prefix("%s", trace_path);
            goto fail;
        }
        for (int i = 0; i < ms->n; i++) ef_log_info("log p(E | %s) = %.4f", ms->names[i], lps[i]);
    } else {
        mi = ef_synth_modelset_find(ms, emotion);
        if (mi < 0) {
            ef_error_set(EF_ERR_NOTFOUND, "%s: no model '%s' (%s/%s.ssdbn)", dir, emotion, dir, emotion);
            goto fail;
        }
    }
    const EfSsdbn *m = ms->models[mi];
    const int D = ef_synth_static_dim(m);
    if (D != EF_OBS_NFAP) {
        ef_error_set(EF_ERR_FORMAT, "%s/%s.ssdbn: the v stream has %d FAPs, expected %d", dir, ms->names[mi], D,
                     EF_OBS_NFAP);
        goto fail;
    }
    fap = ef_malloc_array((size_t)T * D, sizeof *fap);
    if (!fap) goto fail;
    EfSynthInfo info = {0};
    if (online >= 0) {
        on = ef_synth_online_new(m, (int)online, (int)local_iters);
        if (!on) goto fail;
        int f, r;
        for (int t = 0; t < T; t++) {
            double v[EF_OBS_NFAP];
            r = ef_synth_online_push(on, ea + 2 * t, v, &f);
            if (r < 0) goto fail;
            if (r) memcpy(fap + (size_t)f * D, v, sizeof v);
        }
        double v[EF_OBS_NFAP];
        while ((r = ef_synth_online_flush(on, v, &f)) == 1) memcpy(fap + (size_t)f * D, v, sizeof v);
        if (r < 0) goto fail;
        ef_error_clear();
        if (ef_synth_loglik_ev(m, ea, fap, T, &info.logp) != 0) {
            info.logp = NAN; /* e.g. the end constraint cannot be met */
            ef_error_clear();
        }
    } else {
        const int chain = o.topology == EF_SYNTH_TOPO_CHAIN || (o.topology == EF_SYNTH_TOPO_AUTO && o.method == EF_SYNTH_NBEST);
        const double climb = ef_synth_chain_climb_frames(m);
        if (chain && climb > 0 && T > 4 * climb)
            ef_log_warn("%s: %d frames, %.0f times the %.0f frames the left-to-right model takes to reach its apex: "
                        "under --topology chain the face climbs once and stays (use --topology bidir, or --online)",
                        trace_path, T, T / climb, climb);
        if (ef_synth_estimate(m, ea, T, &o, fap, NULL, &info) != 0) {
            ef_error_prefix("%s with %s/%s.ssdbn", trace_path, dir, ms->names[mi]);
            goto fail;
        }
    }
    if (fps <= 0) fps = trace_fps(tr);
    if (fps <= 0) fps = 25.0;
    fs = ef_fap_new(T, fps, ms->names[mi]);
    if (!fs) goto fail;
    for (int t = 0; t < T; t++)
        for (int k = 0; k < D; k++) {
            const int id = ef_obs_fap_ids[k];
            double v = nearbyint(fap[(size_t)t * D + k]);
            if (v > 100000) v = 100000;
            if (v < -100000) v = -100000;
            fs->mask[(size_t)t * EF_FAP_COUNT + id - 1] = 1;
            fs->value[(size_t)t * EF_FAP_COUNT + id - 1] = (int)v;
        }
    if (obs_path) {
        ob = ef_obs_new(T);
        if (!ob) goto fail;
        for (int t = 0; t < T; t++) {
            ob->frame[t] = tr->frame[t];
            ob->x[(size_t)t * EF_OBS_DIM] = tr->e[t];
            ob->x[(size_t)t * EF_OBS_DIM + 1] = tr->a[t];
            for (int k = 0; k < D; k++) { /* the .fap's clamp, without its rounding */
                const double v = fap[(size_t)t * D + k];
                ob->x[(size_t)t * EF_OBS_DIM + 2 + k] = v > 100000 ? 100000 : v < -100000 ? -100000 : v;
            }
        }
    }
    /* write both only after everything has been computed; the .fap last so that a failed
     * --obs write leaves neither new file behind */
    if (ob && ef_obs_write(obs_path, ob) != 0) goto fail;
    if (ef_fap_write(out_path, fs) != 0) {
        if (obs_path) remove(obs_path);
        goto fail;
    }
    if (online >= 0 && isnan(info.logp))
        printf("synth: %d frames, emotion %s, online lag %ld (local EM %ld), log p(E, V) n/a (shorter than the "
               "model) -> %s\n", T, ms->names[mi], online, local_iters, out_path);
    else if (online >= 0)
        printf("synth: %d frames, emotion %s, online lag %ld (local EM %ld), log p(E, V) = %.4f -> %s\n", T,
               ms->names[mi], online, local_iters, info.logp, out_path);
    else
        printf("synth: %d frames, emotion %s, method %s, topology %s, %d iteration(s), log p(E) = %.4f, "
               "log p(E, V) = %.4f -> %s\n",
               T, ms->names[mi], ef_synth_method_name(o.method),
               o.topology == EF_SYNTH_TOPO_CHAIN || (o.topology == EF_SYNTH_TOPO_AUTO && o.method == EF_SYNTH_NBEST)
                   ? "chain" : "bidir",
               info.iters, info.logp_e, info.logp, out_path);
    goto done;
fail:
    exit_code = ef_cli_fail(k_cmd);
done:
    ef_synth_online_free(on);
    ef_obs_free(ob);
    ef_fap_free(fs);
    free(lps);
    free(fap);
    free(ea);
    ef_trace_free(tr);
    ef_synth_modelset_free(ms);
    return exit_code;
}
