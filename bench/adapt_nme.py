#!/usr/bin/env python3
"""Person-specific re-track on real video (issue 11, the 300-VW protocol; issue 22: adaptation
that never hurts), dlib's points standing in for hand corrections.

Per clip: import, track with the default model (the "generic" track), then for each way of
choosing K = 5 frames to correct, mark them corrected (dlib's .pts + a .flags sidecar), run
`track --adapt` from the generic track, and compare with dlib's points on the OTHER frames
(NME = mean point error / outer eye-corner distance 36-45):

  even     5 frames evenly spaced over the clip (the 300-VW protocol): the mean NME's change
           (target: at least 25 % lower);
  worst    the 5 frames with the highest generic NME (they cluster in one stretch);
  queue    the 5 frames `track`'s summary names first (lost, then the lowest quality);
  stretch  5 frames 8 apart (closer in a short clip) in one stretch from 60 % of the clip;
  two      two stretches far apart: 3 frames from 15 % of the clip, 2 from 85 %.

For every scenario the script also prints the worst 50-frame window: over each run of 50
consecutive frames (corrected frames left out) the mean NME after minus before; the target is
<= +0.005 everywhere (corrections in one stretch never make another stretch worse). With
--reseed, the `even` scenario is also run with --adapt-prior 1e9 (re-tracked from the corrected
frames, model not adapted). The corrected frames' .pts must come back unchanged (checked).

usage: bench/adapt_nme.py [--reseed] [--scenarios a,b] EMOFAP WORKDIR [CLIP ...]
       (clips: names in ../shared/data/video/; extra `track --adapt` options in ADAPT_ARGS)
"""
import math, os, shutil, subprocess, sys

K = 5
WIN = 50
DATA = os.environ.get("EF_SHARED_DATA", os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data"))


def read_pts(p):
    with open(p) as f:
        t = f.read()
    body = t[t.index("{") + 1:t.index("}")].split()
    v = [float(x) for x in body]
    return list(zip(v[0::2], v[1::2]))


def read_fit(p):
    d = {}
    with open(p) as f:
        for line in f:
            w = line.split()
            if len(w) >= 2:
                d[w[0]] = w[1]
    return d


def nme(a, b):
    iod = math.dist(b[36], b[45])
    return sum(math.dist(p, q) for p, q in zip(a, b)) / len(a) / iod


def frame_nme(lm, ref, frames):
    """{frame: NME} for the frames that have points in lm (a frame lost before any face has none)."""
    out = {}
    for f in frames:
        p = f"{lm}/{f:06d}.pts"
        if os.path.exists(p):
            out[f] = nme(read_pts(p), read_pts(f"{ref}/{f:06d}.pts"))
    return out


def run(*a):
    subprocess.run(a, check=True, stdout=subprocess.DEVNULL)


def worst_window(before, after):
    """The largest mean(after) - mean(before) over WIN consecutive frames present in both."""
    fr = sorted(set(before) & set(after))
    worst, where = -1e9, None
    for i in range(0, max(1, len(fr) - WIN + 1)):
        w = fr[i:i + WIN]
        d = sum(after[f] - before[f] for f in w) / len(w)
        if d > worst:
            worst, where = d, (w[0], w[-1])
    return worst, where


def choose(name, n, gen, lm):
    if name == "even":
        return [round((k + 0.5) * n / K) + 1 for k in range(K)]
    if name == "worst":
        return sorted(sorted(gen, key=lambda f: -gen[f])[:K])
    if name == "queue":  # as ef_tracker_seq_summary ranks: lost first, then the lowest quality
        fits = {f: read_fit(f"{lm}/{f:06d}.fit") for f in range(1, n + 1) if os.path.exists(f"{lm}/{f:06d}.fit")}
        key = lambda f: (fits[f].get("status") != "lost", float(fits[f].get("quality", 1)), f)
        return sorted(sorted((f for f in fits if f in gen), key=key)[:K])
    if name == "stretch":
        f0 = int(0.6 * n)
        step = max(1, min(8, (n - f0 - 1) // K))
        return [f0 + step * k for k in range(K)]
    if name == "two":  # two stretches far apart: 3 frames from 15 %, 2 from 85 %
        a, b = int(0.15 * n), int(0.85 * n)
        step = max(1, min(8, (n - b - 1) // 2))
        return [a, a + step, a + 2 * step, b, b + step]
    raise SystemExit(f"unknown scenario {name}")


def clip(emofap, work, name, scenarios, reseed):
    ref = f"{DATA}/video/{name}.dlib68"
    corpus = f"{work}/{name}"
    shutil.rmtree(corpus, ignore_errors=True)
    run(emofap, "import", "video", f"{DATA}/video/{name}.mp4", corpus, "--id", "c")
    run(emofap, "track", corpus, "--seq", "c")
    lm = f"{corpus}/seq/c/landmarks"
    generic = f"{work}/{name}.lm-generic"
    shutil.rmtree(generic, ignore_errors=True)
    shutil.copytree(lm, generic)
    n = len([f for f in os.listdir(f"{corpus}/seq/c/frames") if not f.startswith(".")])
    have_ref = [f for f in range(1, n + 1) if os.path.exists(f"{ref}/{f:06d}.pts")]
    gen_all = frame_nme(generic, ref, have_ref)
    extra = os.environ.get("ADAPT_ARGS", "").split()
    for sc in scenarios:
        corr = choose(sc, n, gen_all, generic)
        other = [f for f in have_ref if f not in corr]
        runs = [("adapted", [])] + ([("re-seeded", ["--adapt-prior", "1e9"])] if reseed and sc == "even" else [])
        for label, opt in runs:
            shutil.rmtree(lm)
            shutil.copytree(generic, lm)
            for f in corr:
                shutil.copy(f"{ref}/{f:06d}.pts", f"{lm}/{f:06d}.pts")
                with open(f"{lm}/{f:06d}.flags", "w") as fl:
                    fl.write("emofap-flags 1\ncorrected " + " ".join(map(str, range(68))) + "\noccluded\n")
            run(emofap, "track", corpus, "--seq", "c", "--adapt", *opt, *extra)
            for f in corr:  # corrected frames untouched
                assert read_pts(f"{lm}/{f:06d}.pts") == read_pts(f"{ref}/{f:06d}.pts"), f
            before = {f: gen_all[f] for f in other if f in gen_all}
            after = frame_nme(lm, ref, other)
            mb = sum(before.values()) / len(before)
            ma = sum(after[f] for f in before if f in after) / max(1, sum(1 for f in before if f in after))
            ww, where = worst_window(before, after)
            if os.environ.get("ADAPT_DUMP"):  # per frame: before after (for a closer look)
                with open(f"{os.environ['ADAPT_DUMP']}.{name}.{sc}.{label}", "w") as df:
                    for f in sorted(before):
                        df.write(f"{f} {before[f]:.5f} {after.get(f, float('nan')):.5f}\n")
            print(f"{name} {sc:7s} {label:9s}: corrected {corr}; other {len(before)} frames NME {mb:.4f} -> {ma:.4f} "
                  f"({100 * (ma - mb) / mb:+.1f} %); worst {WIN}-frame window {ww:+.4f} (frames {where[0]}-{where[1]}) "
                  f"{'ok' if ww <= 0.005 else 'WORSE'}", flush=True)


def main():
    args = sys.argv[1:]
    reseed = "--reseed" in args
    args = [a for a in args if a != "--reseed"]
    scenarios = ["even", "worst", "queue", "stretch", "two"]
    if "--scenarios" in args:
        i = args.index("--scenarios")
        scenarios = args[i + 1].split(",")
        del args[i:i + 2]
    if len(args) < 2:
        sys.exit(__doc__)
    emofap, work = args[0], args[1]
    os.makedirs(work, exist_ok=True)
    for name in args[2:] or ["single_face", "cap13_edit2", "cap12_edit"]:
        clip(emofap, work, name, scenarios, reseed)


if __name__ == "__main__":
    main()
