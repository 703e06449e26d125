#!/usr/bin/env python3
"""Person-specific re-track on real video (issue 11, the 300-VW protocol), dlib's points
standing in for hand corrections. Per clip: import, track with the default model, mark K frames
spread over the clip as corrected (dlib's .pts + a .flags sidecar), `track --adapt`, and print
the NME (mean point error / outer eye-corner distance 36-45, vs dlib's points) of the OTHER
frames before and after; also with --adapt-prior 1e9 (re-track seeded by the corrected frames,
model not adapted) to separate adaptation from re-seeding.

usage: bench/adapt_nme.py EMOFAP WORKDIR [CLIP ...]   (clips: names in ../shared/data/video/)
"""
import math, os, shutil, subprocess, sys

K = 5
DATA = os.environ.get("EF_SHARED_DATA", os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data"))


def read_pts(p):
    with open(p) as f:
        t = f.read()
    body = t[t.index("{") + 1:t.index("}")].split()
    v = [float(x) for x in body]
    return list(zip(v[0::2], v[1::2]))


def nme(a, b):
    iod = math.dist(b[36], b[45])
    return sum(math.dist(p, q) for p, q in zip(a, b)) / len(a) / iod


def mean_nme(lm, ref, frames):
    e = [nme(read_pts(f"{lm}/{f:06d}.pts"), read_pts(f"{ref}/{f:06d}.pts")) for f in frames]
    return sum(e) / len(e)


def run(*a):
    subprocess.run(a, check=True, stdout=subprocess.DEVNULL)


def clip(emofap, work, name):
    ref = f"{DATA}/video/{name}.dlib68"
    corpus = f"{work}/{name}"
    shutil.rmtree(corpus, ignore_errors=True)
    run(emofap, "import", "video", f"{DATA}/video/{name}.mp4", corpus, "--id", "c")
    run(emofap, "track", corpus, "--seq", "c")
    lm = f"{corpus}/seq/c/landmarks"
    n = len([f for f in os.listdir(lm) if f.endswith(".pts")])
    corr = [round((k + 0.5) * n / K) + 1 for k in range(K)]
    other = [f for f in range(1, n + 1) if f not in corr and os.path.exists(f"{ref}/{f:06d}.pts")]
    before = mean_nme(lm, ref, other)
    for f in corr:
        shutil.copy(f"{ref}/{f:06d}.pts", f"{lm}/{f:06d}.pts")
        with open(f"{lm}/{f:06d}.flags", "w") as fl:
            fl.write("emofap-flags 1\ncorrected " + " ".join(map(str, range(68))) + "\noccluded\n")
    saved = f"{work}/{name}.lm-corrected"
    shutil.rmtree(saved, ignore_errors=True)
    shutil.copytree(lm, saved)
    run(emofap, "track", corpus, "--seq", "c", "--adapt", "--adapt-prior", "1e9")
    reseed = mean_nme(lm, ref, other)
    shutil.rmtree(lm)
    shutil.copytree(saved, lm)
    run(emofap, "track", corpus, "--seq", "c", "--adapt")
    after = mean_nme(lm, ref, other)
    for f in corr:  # corrected frames untouched
        assert read_pts(f"{lm}/{f:06d}.pts") == read_pts(f"{saved}/{f:06d}.pts"), f
    print(f"{name}: {n} frames, corrected {corr}, NME of the other {len(other)} frames: "
          f"generic {before:.4f}, re-seeded unadapted {reseed:.4f}, adapted {after:.4f}", flush=True)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    emofap, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    for name in sys.argv[3:] or ["single_face", "cap13_edit2", "cap12_edit"]:
        clip(emofap, work, name)


if __name__ == "__main__":
    main()
