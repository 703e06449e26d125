#!/usr/bin/env python3
"""What the two expression classifiers say on REAL faces (docs/judge.md, "The second classifier
on real faces"; issue 27).

usage: scripts/judge2_real.py BUILD_DIR [--data DATA_DIR] [--judge2 DIR] [-o OUT] [--step N]

The renders are judged by the judge (`emofap judge`, FaceExpressionNet) and, as a cross-check,
by a second classifier (node DIR/judge2.js, Human's emotion model; judge_emotions.sh --judge2).
To tell a render's fault from a classifier's, this asks both of the real expression frames the
shared data holds: every N-th frame (default 4) of the webcam clips cap12_edit and cap13_edit2
and every frame of single_face (imported with `emofap import video` into OUT/corpus), and the
102 London neutral and smiling photos (converted to PNG in OUT/london: judge2.js reads PNG).
Both find the face themselves. Prints, per source, each judge label with the second
classifier's labels of the same images, and the second classifier's largest p(disgust) and
p(surprise); writes OUT/judge.tsv and OUT/judge2.jsonl. DATA_DIR default ../shared/data, DIR
default ../judge2-work, OUT default judge2-real-out.
"""
import collections
import glob
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_prototypes import die, judge, run  # noqa: E402

CLIPS = (("cap12_edit", None), ("cap13_edit2", None), ("single_face", 1))
NAME = {"fear": "fearful", "disgust": "disgusted", "surprise": "surprised"}


def judge2_rows(jdir, images):
    """{image: (label, {class: p})} by judge2.js in the judge's class names; no face: absent."""
    r = subprocess.run(["node", f"{jdir}/judge2.js"] + images, capture_output=True, text=True)
    if r.returncode != 0:
        die(f"judge2_real: node {jdir}/judge2.js failed: {r.stderr[-500:]}", 1)
    out = {}
    for line in filter(None, r.stdout.split("\n")):
        j = json.loads(line)
        if j.get("p"):
            out[j["file"]] = (NAME.get(j["top"], j["top"]), {NAME.get(k, k): v for k, v in j["p"].items()})
    return out


def sources(emofap, data, out, step):
    """[(source name, [image paths])]: the clips' frames (imported once) and the London photos."""
    got = []
    for clip, own_step in CLIPS:
        frames = f"{out}/corpus/seq/{clip}/frames"
        if not os.path.isdir(frames):
            run(emofap, "import", "video", f"{data}/video/{clip}.mp4", f"{out}/corpus", "--id", clip,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        got.append((clip, sorted(glob.glob(f"{frames}/*.png"))[::own_step or step]))
    os.makedirs(f"{out}/london", exist_ok=True)
    for kind, suffix in (("neutral", "03"), ("smiling", "08")):
        pngs = []
        for jpg in sorted(glob.glob(f"{data}/faces/frl-london/{kind}/*_{suffix}.jpg")):
            png = f"{out}/london/{os.path.basename(jpg)[:-4]}.png"
            if not os.path.exists(png):
                run("convert", jpg, png)
            pngs.append(png)
        got.append((f"London {kind}", pngs))
    return got


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__.strip())
        sys.exit(0 if args else 2)
    build, data, jdir, out, step = args[0], "../shared/data", "../judge2-work", "judge2-real-out", 4
    i = 1
    while i < len(args):
        if args[i] in ("--data", "--judge2", "-o", "--step") and i + 1 < len(args):
            v = args[i + 1]
            if args[i] == "--data":
                data = v
            elif args[i] == "--judge2":
                jdir = v
            elif args[i] == "-o":
                out = v
            else:
                step = int(v) if v.isdigit() and int(v) > 0 else die(f"judge2_real: --step: a positive integer, not '{v}'")
            i += 2
        else:
            die(f"judge2_real: unknown or incomplete argument '{args[i]}' (see --help)")
    emofap = f"{build}/cli/emofap"
    if not os.access(emofap, os.X_OK):
        die(f"judge2_real: no {emofap} (build first)")
    if not os.path.isfile(f"{jdir}/judge2.js"):
        die(f"judge2_real: no {jdir}/judge2.js (the second classifier, docs/rendering.md)")
    if not os.path.isdir(f"{data}/video"):
        die(f"judge2_real: no {data}/video (--data)")
    os.makedirs(out, exist_ok=True)
    out = os.path.abspath(out)
    srcs = sources(emofap, data, out, step)
    imgs = [p for _, ps in srcs for p in ps]
    j1, j2 = judge(emofap, imgs), judge2_rows(jdir, imgs)
    with open(f"{out}/judge.tsv", "w") as f:
        for p in imgs:
            lab, pr = j1.get(p, ("noface", {}))
            f.write("\t".join([p, lab] + [f"{pr.get(c, 0):.4f}" for c in sorted(pr)]) + "\n")
    with open(f"{out}/judge2.jsonl", "w") as f:
        for p in imgs:
            lab, pr = j2.get(p, ("noface", {}))
            f.write(json.dumps({"file": p, "label": lab, "p": pr}) + "\n")
    for name, ps in srcs:
        by = collections.defaultdict(collections.Counter)
        for p in ps:
            by[j1.get(p, ("noface",))[0]][j2.get(p, ("noface",))[0]] += 1
        top = {c: max((j2[p][1].get(c, 0) for p in ps if p in j2), default=0) for c in ("disgusted", "surprised")}
        print(f"{name}: {len(ps)} images; second classifier's largest p(disgusted) {top['disgusted']:.2f}, "
              f"p(surprised) {top['surprised']:.2f}")
        for lab, c in sorted(by.items(), key=lambda kv: -sum(kv[1].values())):
            print(f"  judge {lab:10s} {sum(c.values()):4d}   second classifier: " +
                  ", ".join(f"{k} {v}" for k, v in c.most_common()))


if __name__ == "__main__":
    main()
