#!/usr/bin/env python3
"""Are a clip's worst-tracked frames real, or the reference's own scatter? (issue 22's quality
bar, docs/tracker.md "Is AUC >= 0.9 a meaningful bar on single_face?")

Imports the clip into WORKDIR, tracks it with `emofap track` (the default model), and prints the
frames in the worst 10 % by NME against dlib's points (the figure bench_tracker and
bench/quality_cv.py rank), against dlib's points averaged over 3 and 5 frames (which takes out
most of dlib's frame-to-frame scatter), how many of them the three references share, and dlib's
own scatter (NME of dlib against its 3- / 5-frame average). NME = mean point error over the outer
eye-corner distance (36-45) of the reference.

usage: bench/worst_frames.py EMOFAP WORKDIR [CLIP]     (CLIP: a name in ../shared/data/video/, default single_face)
"""
import math, os, shutil, subprocess, sys

DATA = os.environ.get("EF_SHARED_DATA", os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data"))


def read_pts(p):
    with open(p) as f:
        t = f.read()
    v = [float(x) for x in t[t.index("{") + 1:t.index("}")].split()]
    return list(zip(v[0::2], v[1::2]))


def nme(a, r):
    iod = math.hypot(r[36][0] - r[45][0], r[36][1] - r[45][1])
    return sum(math.hypot(p[0] - q[0], p[1] - q[1]) for p, q in zip(a, r)) / len(r) / iod


def averaged(ref, h):
    n, out = len(ref), []
    for t in range(n):
        lo, hi = max(0, t - h), min(n - 1, t + h)
        k = hi - lo + 1
        out.append([(sum(ref[j][i][0] for j in range(lo, hi + 1)) / k, sum(ref[j][i][1] for j in range(lo, hi + 1)) / k)
                    for i in range(len(ref[0]))])
    return out


def worst(v):  # as bench/quality_cv.py's worst_auc: the frames at or above the int(0.1 n)-th largest
    thr = sorted(v, reverse=True)[int(0.1 * len(v))]
    return {t for t, x in enumerate(v) if x >= thr}


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    emofap, work = sys.argv[1], sys.argv[2]
    name = sys.argv[3] if len(sys.argv) > 3 else "single_face"
    corpus = os.path.join(work, name)
    shutil.rmtree(corpus, ignore_errors=True)
    for args in (["import", "video", f"{DATA}/video/{name}.mp4", corpus, "--id", "c"], ["track", corpus, "--seq", "c"]):
        subprocess.run([emofap, *args], check=True, stdout=subprocess.DEVNULL)
    lm, refdir = f"{corpus}/seq/c/landmarks", f"{DATA}/video/{name}.dlib68"
    n = len([f for f in os.listdir(f"{corpus}/seq/c/frames") if not f.startswith(".")])
    ours = [read_pts(f"{lm}/{t + 1:06d}.pts") for t in range(n)]
    ref = [read_pts(f"{refdir}/{t + 1:06d}.pts") for t in range(n)]
    raw = [nme(o, r) for o, r in zip(ours, ref)]
    w = worst(raw)
    print("%s: %d frames, NME vs dlib median %.4f; worst 10 %%: frames %s (%.4f-%.4f)" %
          (name, n, sorted(raw)[n // 2], sorted(t + 1 for t in w), min(raw[t] for t in w), max(raw)))
    for h in (1, 2):
        avg = averaged(ref, h)
        sm = [nme(o, r) for o, r in zip(ours, avg)]
        ws = worst(sm)
        self_ = sorted(nme(r, a) for r, a in zip(ref, avg))
        print("  against dlib averaged over %d frames: worst 10 %% %s, %d of %d in common; dlib against that "
              "average: median %.4f, p90 %.4f" % (2 * h + 1, sorted(t + 1 for t in ws), len(w & ws), len(w),
                                                  self_[n // 2], self_[int(0.9 * n)]))


if __name__ == "__main__":
    main()
