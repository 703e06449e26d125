#!/usr/bin/env python3
"""How real smiles move the lids against the eye's own corners (synth/render_lids.c,
docs/rendering.md "Happy's upper lid").

usage: scripts/measure_lids.py BUILD_DIR [DATA_DIR]      (DATA_DIR default ../shared/data)

For the 102 London neutral/smiling pairs: the smiling photos' points are dlib's
(DATA_DIR/faces/frl-london/smiling-dlib68); the neutral photos' are found here twice, by
`emofap detect --backend dlib` (the same annotation style as the smiling points) and from the
manual .tem (`emofap import tem`). For single_face.mp4: dlib's points of frame 1 against frames
40, 50, 60, 70 (the smile). Per eye, in each shape's own frame (the eye centres' line, eye
distances, down the face): the upper lid (mean of its two points) and the lower lid under the
line through the eye's corners, and the lip corner below the eye (48 or 54). Prints, per pair
set, the lip corners' rise c, and for each lid its change against c (median, least-squares fit
a + b c, r): b is the renderer's per-rise share. Takes about a minute (dlib on 102 photos).
"""
import glob
import math
import os
import subprocess
import sys
import tempfile

EYES = [(36, 39, (37, 38), (41, 40), 48), (42, 45, (43, 44), (47, 46), 54)]


def fail(message):
    """bad usage or input: the message on stderr, exit 2"""
    print(message, file=sys.stderr)
    sys.exit(2)


def read_pts(path):
    """the 68 points of an iBUG .pts file (exit 2 naming the file when it is not one)"""
    try:
        with open(path) as f:
            body = f.read().split('{', 1)[1].split('}', 1)[0]
        pts = [tuple(float(v) for v in l.split()) for l in body.split('\n') if len(l.split()) == 2]
    except (OSError, IndexError, ValueError) as e:
        fail('%s: not a readable .pts file (%s)' % (path, e))
    if len(pts) != 68:
        fail('%s: expected 68 points in a .pts file, found %d' % (path, len(pts)))
    return pts


def frame(s):
    r = [sum(s[i][k] for i in range(36, 42)) / 6 for k in (0, 1)]
    l = [sum(s[i][k] for i in range(42, 48)) / 6 for k in (0, 1)]
    ux, uy = l[0] - r[0], l[1] - r[1]
    iod = math.hypot(ux, uy)
    return ((r[0] + l[0]) / 2, (r[1] + l[1]) / 2), ux / iod, uy / iod, iod


def st(f, p):
    o, ux, uy, iod = f
    dx, dy = p[0] - o[0], p[1] - o[1]
    return (dx * ux + dy * uy) / iod, (dx * -uy + dy * ux) / iod


def under(f, s, p, a, b):
    """height (down the face) of point p under the line through the eye corners a, b"""
    (sp, tp), (sa, ta), (sb, tb) = st(f, s[p]), st(f, s[a]), st(f, s[b])
    return tp - (ta + (tb - ta) * (sp - sa) / (sb - sa))


def measures(s):
    f = frame(s)
    out = []
    for a, b, up, lo, lc in EYES:
        out.append((sum(under(f, s, p, a, b) for p in up) / 2, sum(under(f, s, p, a, b) for p in lo) / 2,
                    st(f, s[lc])[1], (st(f, s[a])[1] + st(f, s[b])[1]) / 2))
    return out


def fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    syy = sum((y - my) ** 2 for y in ys)
    b = sxy / sxx
    return my - b * mx, b, (sxy / math.sqrt(sxx * syy) if syy > 0 else 0.0)


def median(v):
    v = sorted(v)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def report(name, pairs):
    rows = []
    for neutral, smiling in pairs:
        mn, ms = measures(read_pts(neutral)), measures(read_pts(smiling))
        for e in range(2):
            (hu0, hl0, tc0, tk0), (hu1, hl1, tc1, tk1) = mn[e], ms[e]
            rows.append((tc0 - tc1, hu1 - hu0, hl1 - hl0, hl0 - hu0, tk1 - tk0))
    c = [r[0] for r in rows]
    print('%s: %d eyes; lip corner rise c median %.4f eye distances (%.4f..%.4f), neutral opening median %.4f'
          % (name, len(rows), median(c), min(c), max(c), median([r[3] for r in rows])))
    for k, what in ((1, 'upper lid'), (2, 'lower lid')):
        d = [r[k] for r in rows]
        a, b, r = fit(c, d)
        print('  %s down the face against the corners: median %+.4f (%+.1f %% of the opening); fit %+.4f %+.4f c (r %+.2f)'
              % (what, median(d), 100 * median([x / r_[3] for x, r_ in zip(d, rows)]), a, b, r))
    a, b, r = fit(c, [r[4] for r in rows])
    print('  eye corners down the face against the eye centres: fit %+.4f %+.4f c (r %+.2f)' % (a, b, r))


def command_line(doc, name, binary):
    """BUILD_DIR [DATA_DIR] of a measure_*.py script: (the emofap binary, DATA_DIR, its London
    folder), or exits with the usage doc / naming what is missing"""
    if len(sys.argv) == 2 and sys.argv[1] in ('-h', '--help'):
        print(doc.strip())
        sys.exit(0)
    if len(sys.argv) not in (2, 3):
        print(doc.strip(), file=sys.stderr)
        sys.exit(2)
    data = sys.argv[2] if len(sys.argv) == 3 else os.path.join(os.path.dirname(__file__), '..', '..', 'shared', 'data')
    emofap = os.path.join(sys.argv[1], 'cli', binary)
    london = os.path.join(data, 'faces', 'frl-london')
    for p in (emofap, os.path.join(london, 'smiling-dlib68')):
        if not os.path.exists(p):
            fail('%s: no %s' % (name, p))
    return emofap, data, london


def main():
    emofap, data, london = command_line(__doc__, 'measure_lids.py', 'emofap-full')
    with tempfile.TemporaryDirectory() as tmp:
        manual, dlib = os.path.join(tmp, 'manual'), os.path.join(tmp, 'dlib')
        subprocess.run([emofap, 'import', 'tem', os.path.join(london, 'neutral'), manual], check=True,
                       stdout=subprocess.DEVNULL)
        r = subprocess.run([emofap, 'detect', '--backend', 'dlib', '-o', dlib]
                           + sorted(glob.glob(os.path.join(london, 'neutral', '*_03.jpg'))),
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if r.returncode not in (0, 2):  # 2: some photo without a face (left out below)
            sys.exit('measure_lids.py: emofap detect failed (exit %d)' % r.returncode)
        for name, folder in (('London, dlib neutral vs dlib smiling', dlib), ('London, manual neutral vs dlib smiling', manual)):
            pairs = []
            for s in sorted(glob.glob(os.path.join(london, 'smiling-dlib68', '*_08.pts'))):
                n = os.path.join(folder, os.path.basename(s)[:3] + '_03.pts')
                if os.path.exists(n):
                    pairs.append((n, s))
            report(name, pairs)
    sf = os.path.join(data, 'video', 'single_face.dlib68')
    report('single_face, frame 1 vs 40 50 60 70 (dlib)',
           [(os.path.join(sf, '000001.pts'), os.path.join(sf, '%06d.pts' % k)) for k in (40, 50, 60, 70)])


if __name__ == '__main__':
    main()
