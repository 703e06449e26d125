#!/usr/bin/env python3
"""Each classifier's reading of the apex renders against the same face's photo (docs/judge.md,
"A fair independent check"; issue 27).

usage: scripts/judge2_paired.py OUT...

OUT is a `scripts/judge_emotions.sh ... --judge2 DIR` run (its work/judged.tsv and
work/judged2.tsv: per render the label and the seven probabilities). For both classifiers and
each emotion E, over the faces of the run:
  top    the share of E's apex renders labelled E (the done-when table's figure);
  named  the share whose most likely class among the six emotions (neutral set aside) is E:
         a classifier that reads moderate expressions as neutral still says which emotion;
  up     the share whose p(E) is higher on the render than on the face's own photo (the zero-FAP
         render, byte for byte the photo): did the render move the classifier toward E at all;
  p      the mean p(E) on the renders / on the photos;
  as     what the renders are labelled (counts).
A render or photo in which the classifier found no face counts as a miss for top/named/up.
"""
import collections
import os
import sys

CLASSES = ("neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised")
EMOTIONS = ("happy", "sad", "fearful", "angry", "disgusted", "surprised")


def die(msg):
    print(msg, file=sys.stderr)
    sys.exit(2)


def read_judged(path):
    """{(face, render): (label, {class: p}) or None (no face)} from a judged*.tsv."""
    rows = {}
    try:
        f = open(path)
    except OSError as e:
        die(f"judge2_paired: {path}: {e.strerror}")
    with f:
        for n, line in enumerate(f, 1):
            col = line.rstrip("\n").split("\t")
            if len(col) != 2 + len(CLASSES):
                die(f"judge2_paired: {path}:{n}: expected image, label and 7 probabilities, got {len(col)} fields")
            name = os.path.basename(col[0])
            if not name.endswith(".png") or "." not in name[:-4]:
                die(f"judge2_paired: {path}:{n}: expected FACE.RENDER.png, got {name}")
            face, render = name[:-4].split(".", 1)
            try:
                p = dict(zip(CLASSES, map(float, col[2:])))
            except ValueError:
                die(f"judge2_paired: {path}:{n}: a probability is not a number")
            rows[(face, render)] = None if col[1] == "noface" else (col[1], p)
    return rows


def report(rows):
    faces = sorted({f for f, _ in rows})
    out = []
    for e in EMOTIONS:
        n = top = named = up = 0
        pr = pp = 0.0
        labels = collections.Counter()
        for face in faces:
            if (face, e) not in rows:
                continue
            n += 1
            r, photo = rows[(face, e)], rows.get((face, "neutral"))
            if r is None:
                labels["noface"] += 1
                continue
            label, r = r
            labels[label] += 1
            top += label == e
            named += max(EMOTIONS, key=lambda c: r[c]) == e
            pr += r[e]
            if photo is not None:
                up += r[e] > photo[1][e]
                pp += photo[1][e]
        if n == 0:
            die(f"judge2_paired: no {e} renders")
        as_ = " ".join(f"{k} {v}" for k, v in labels.most_common())
        out.append(f"  {e:<10} {100 * top / n:5.1f} {100 * named / n:6.1f} {100 * up / n:5.1f}   "
                   f"{pr / n:.3f} / {pp / n:.3f}   {as_}")
    return n, out


def main(argv):
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip(), file=sys.stdout if argv else sys.stderr)
        return 0 if argv else 2
    for run in argv:
        for tsv, who in (("judged.tsv", "judge"), ("judged2.tsv", "second classifier")):
            path = os.path.join(run, "work", tsv)
            if tsv == "judged2.tsv" and not os.path.exists(path):
                print(f"{run}: no {path} (run judge_emotions.sh with --judge2 DIR)")
                continue
            n, lines = report(read_judged(path))
            print(f"{run}: {who}, {n} faces")
            print(f"  {'emotion':<10} {'top':>5} {'named':>6} {'up':>5}   p(E) render / photo   labelled")
            print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
