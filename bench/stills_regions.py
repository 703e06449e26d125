#!/usr/bin/env python3
"""Where the London stills' brow and jaw errors are (docs/tracker.md, "The brows and the jaw").

    bench/stills_regions.py DIR

DIR holds one bench_tracker run per fold K (0-4), each written by
    BENCH_FACES=1 BENCH_PTS=DIR/ptsK BENCH_HOLDOUT=K BENCH_ONLY=london bench_tracker --model M_K > DIR/kK.txt
(dlib in the same run: its points are DIR/ptsK/NNN.dlib.pts). Prints, over every face of the folds:
1. per fold and pooled, ours / dlib for the whole face, the jaw and the brows;
2. the brow points' error split along the brow (the manual brow's tangent) and across it, ours and
   dlib's (mean |.| and mean signed, over the outer eye distance);
3. brow length (17-21, 22-26), the inner ends' gap (21-22) of the manual points, ours and dlib's;
4. the brows after a constant offset per point in the eye frame, learnt on the other four folds'
   faces (leave one fold out): how much of each one's brow error is a fixed convention offset;
5. the jaw before the jaw part (FACE lines' global_jaw) against after it, on the faces where the
   part made it worse by more than 0.02;
6. the best a gate on the part's move or d2 could do (keep the jaw before it above a threshold).
"""
import glob
import math
import os
import sys

BROW = range(17, 27)


def fail(msg):
    print(msg, file=sys.stderr)
    sys.exit(2)


def read_pts(path):
    pts = []
    for line in open(path):
        line = line.strip()
        if not line or line[0].isalpha() or line[0] in '{}':
            continue
        a = line.split()
        pts.append((float(a[0]), float(a[1])))
    if len(pts) != 68:
        fail('%s: expected 68 points, got %d' % (path, len(pts)))
    return pts


def eye(s):
    return math.dist(s[36], s[45])


def load(d):
    faces = []  # (fold, id, manual, ours, dlib, FACE fields)
    for k in range(5):
        txt = os.path.join(d, 'k%d.txt' % k)
        if not os.path.exists(txt):
            continue
        for line in open(txt):
            if not line.startswith('FACE'):
                continue
            f = line.split()
            fid = f[1]
            base = os.path.join(d, 'pts%d' % k, fid)
            if not all(os.path.exists(base + '.%s.pts' % w) for w in ('manual', 'ours', 'dlib')):
                continue
            fields = {f[i]: f[i + 1] for i in range(len(f) - 1)}
            faces.append((k, fid, read_pts(base + '.manual.pts'), read_pts(base + '.ours.pts'),
                          read_pts(base + '.dlib.pts'), fields))
    if not faces:
        fail('%s: no FACE lines with BENCH_PTS points (see the usage at the top)' % d)
    return faces


def region_err(s, m, idx):
    return sum(math.dist(s[i], m[i]) for i in idx) / len(idx) / eye(m)


def ratios(faces):
    o = sum(region_err(x[3], x[2], range(68)) for x in faces)
    d = sum(region_err(x[4], x[2], range(68)) for x in faces)
    oj = sum(region_err(x[3], x[2], range(17)) for x in faces)
    dj = sum(region_err(x[4], x[2], range(17)) for x in faces)
    ob = sum(region_err(x[3], x[2], BROW) for x in faces)
    db = sum(region_err(x[4], x[2], BROW) for x in faces)
    return o / d, oj / dj, ob / db


def eye_frame(s):
    (ax, ay), (bx, by) = s[36], s[45]
    e = math.hypot(bx - ax, by - ay)
    c, si = (bx - ax) / e, (by - ay) / e
    ox, oy = (ax + bx) / 2, (ay + by) / 2
    to = lambda p: (((p[0] - ox) * c + (p[1] - oy) * si) / e, (-(p[0] - ox) * si + (p[1] - oy) * c) / e)
    back = lambda q: (ox + e * (q[0] * c - q[1] * si), oy + e * (q[0] * si + q[1] * c))
    return to, back


def main():
    if len(sys.argv) != 2:
        fail(__doc__)
    faces = load(sys.argv[1])
    print('1. ours / dlib (all, jaw, brows)')
    for k in sorted(set(x[0] for x in faces)):
        sub = [x for x in faces if x[0] == k]
        print('   fold %d (%d faces): %.3fx %.3fx %.3fx' % ((k, len(sub)) + ratios(sub)))
    print('   pooled (%d faces): %.3fx %.3fx %.3fx' % ((len(faces),) + ratios(faces)))
    rest = [x for x in faces if x[0] != 0]
    if rest:
        print('   folds 1-4 (%d faces): %.3fx %.3fx %.3fx' % ((len(rest),) + ratios(rest)))
    better = sum(region_err(x[3], x[2], BROW) < region_err(x[4], x[2], BROW) for x in faces)
    print('   brows: ours better on %d of %d faces' % (better, len(faces)))

    print('2. brow points: error along / across the manual brow (mean |.| and signed, / eye distance)')
    for i in BROW:
        a, b = (i if i in (17, 22) else i - 1), (i if i in (21, 26) else i + 1)
        line = '   %2d' % i
        for who, name in ((3, 'ours'), (4, 'dlib')):
            al = ac = sal = sac = 0
            for x in faces:
                m, s = x[2], x[who]
                tx, ty = m[b][0] - m[a][0], m[b][1] - m[a][1]
                n = math.hypot(tx, ty)
                tx, ty = tx / n, ty / n
                dx, dy = (s[i][0] - m[i][0]) / eye(m), (s[i][1] - m[i][1]) / eye(m)
                u, v = dx * tx + dy * ty, -dx * ty + dy * tx
                al += abs(u); ac += abs(v); sal += u; sac += v
            n = len(faces)
            line += ' | %s along %.4f (%+.4f) across %.4f (%+.4f)' % (name, al / n, sal / n, ac / n, sac / n)
        print(line)

    print('3. brow length 17-21, 22-26 and inner gap 21-22 (/ eye distance)')
    for who, name in ((2, 'manual'), (3, 'ours'), (4, 'dlib')):
        n = len(faces)
        L = [sum(math.dist(x[who][p], x[who][q]) / eye(x[who]) for x in faces) / n for p, q in ((17, 21), (22, 26), (21, 22))]
        print('   %-6s %.4f %.4f gap %.4f' % ((name,) + tuple(L)))

    print('4. brows after a constant per-point offset learnt on the other folds (ratio to dlib as measured)')
    for who, name in ((3, 'ours'), (4, 'dlib')):
        raw = fix = ref = 0
        for k in sorted(set(x[0] for x in faces)):
            train = [x for x in faces if x[0] != k]
            off = {}
            for i in BROW:
                sx = sy = 0
                for x in train:
                    to, _ = eye_frame(x[who])
                    p, q = to(x[2][i]), to(x[who][i])
                    sx += p[0] - q[0]; sy += p[1] - q[1]
                off[i] = (sx / len(train), sy / len(train))
            for x in [x for x in faces if x[0] == k]:
                to, back = eye_frame(x[who])
                s = list(x[who])
                for i in BROW:
                    q = to(s[i])
                    s[i] = back((q[0] + off[i][0], q[1] + off[i][1]))
                raw += region_err(x[who], x[2], BROW)
                fix += region_err(s, x[2], BROW)
                ref += region_err(x[4], x[2], BROW)
        print('   %s: %.3fx -> %.3fx' % (name, raw / ref, fix / ref))

    print('5. the jaw part: faces it made worse by > 0.02 (jaw before -> after, dlib)')
    rows = [x for x in faces if 'global_jaw' in x[5]]
    for x in sorted(rows, key=lambda x: float(x[5]['global_jaw']) - region_err(x[3], x[2], range(17))):
        before, after = float(x[5]['global_jaw']), region_err(x[3], x[2], range(17))
        if after - before > 0.02:
            print('   %s (fold %d): %.4f -> %.4f, dlib %.4f, moved %s' % (x[1], x[0], before, after,
                                                                      region_err(x[4], x[2], range(17)), x[5].get('move', '?')))
    if rows:
        n = len(rows)
        print('   all %d faces: before %.4f, after %.4f; the part better on %d' % (
            n, sum(float(x[5]['global_jaw']) for x in rows) / n, sum(region_err(x[3], x[2], range(17)) for x in rows) / n,
            sum(region_err(x[3], x[2], range(17)) < float(x[5]['global_jaw']) for x in rows)))

        print('6. keeping the jaw before the part when it moved more than X (or its d2 > X): pooled jaw / dlib')
        dj = sum(region_err(x[4], x[2], range(17)) for x in rows)
        for key in ('move', 'd2'):
            best = None
            for th in sorted(set(float(x[5][key]) for x in rows)):
                j = sum(float(x[5]['global_jaw']) if float(x[5][key]) > th else region_err(x[3], x[2], range(17)) for x in rows)
                if best is None or j / dj < best[1]:
                    best = (th, j / dj)
            print('   %s: best threshold %.4f -> %.3fx (no gate %.3fx)' % (
                key, best[0], best[1], sum(region_err(x[3], x[2], range(17)) for x in rows) / dj))


if __name__ == '__main__':
    main()
