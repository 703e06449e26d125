#!/usr/bin/env python3
"""What a real smile does under the eye and at its outer corner (AU 6: synth/render_lids.c
`ef_rlids_cheeks`, synth/appearance.c `build_squint`; docs/rendering.md "Happy's squint").

usage: scripts/measure_squint.py BUILD_DIR [DATA_DIR] [--points DIR]   (DATA_DIR default ../shared/data)

--points DIR: the neutral photos' dlib points (NNN_03.pts) from an earlier
`emofap detect --backend dlib`, instead of detecting them again.

For the 102 London neutral/smiling pairs, dlib's 68 points on both photos (the smiling ones from
DATA_DIR/faces/frl-london/smiling-dlib68, the neutral ones found by `emofap detect --backend
dlib`, or read from --points DIR when given), per eye, in each photo's frame of its four eye
CORNERS (36 39 42 45: the corners stay put in a smile, 0.003 of the lip corners' rise; the eye
centres do not, the lower lid rises), eye distances, t down the face, against the lip corner's
rise c (48 or 54):
  lids     the lower lid's two points (medial 40/47, lateral 41/46) and the upper lid's under
           the line through the eye's corners (the lid's shape);
  cheek    the skin's rise under the eye: a patch of the neutral (0.16 eye distances square, at
           0.12 / 0.25 / 0.40 below the lower lid, under the eye's middle) found in the smiling
           photo by normalized cross-correlation (vertical search 0.16 up .. 0.05 down, 0.03
           sideways, sub-step by a parabola), kept where the peak correlation is >= 0.6; the
           lid's margin the same way from the image (a 0.11 patch 0.04 below the lid, at the
           eye's middle and 0.15 of its width to either side: dlib's lid points checked);
  shading  log luma ratios (smiling / neutral) relative to the nose bridge's (the photos'
           exposure), each in its own photo's frame and against its OWN lower lid: the band just
           under the lid (0.02-0.08: the pretarsal bulge), the band below (0.10-0.20: the
           infraorbital furrow), the outer corner's patch (0.05-0.20 beyond it, +-0.08: crow's
           feet), and the crow's-feet patch's texture (mean |Laplacian| at 1/80 eye distance,
           log ratio).
Prints per measure the median, quartiles, the least-squares fit against c, and over the eyes with
c > 0.05 the median and quartiles of the measure per unit of c. About 3 minutes plus dlib's
detection (~1 min).
"""
import glob
import math
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from measure_lids import command_line, fail, fit, median, read_pts  # noqa: E402

# per eye: outer corner, inner corner, upper (outer, inner), lower (lateral, medial), lip corner
EYES = [(36, 39, (37, 38), (41, 40), 48), (45, 42, (44, 43), (46, 47), 54)]
STEP = 1 / 80.0  # sampling step, eye distances (~1.5 px on the London photos)


def read_gray(path):
    """(w, h, bytes) of an image's luma, through ImageMagick (exit 2 naming the file)"""
    r = subprocess.run(['convert', path, '-strip', '-colorspace', 'Gray', '-depth', '8', 'pgm:-'], stdout=subprocess.PIPE,
                       stderr=subprocess.PIPE)
    if r.returncode != 0:
        fail('%s: not a readable image (%s)' % (path, r.stderr.decode(errors='replace').strip()))
    data = r.stdout
    head, pos = [], 0
    while len(head) < 4:  # P5 w h max
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b'#':  # a comment to the end of its line
            pos = data.index(b'\n', pos)
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        head.append(data[pos:end])
        pos = end
    w, h = int(head[1]), int(head[2])
    return w, h, data[pos + 1:pos + 1 + w * h]


class Frame:
    """the similarity of a shape's eye corners: origin their mean, u along, unit = their distance
    (the inner ones' and the outer ones' means, eye distances), t down the face"""

    def __init__(self, s):
        r = [(s[36][k] + s[39][k]) / 2 for k in (0, 1)]
        l = [(s[42][k] + s[45][k]) / 2 for k in (0, 1)]
        self.ox, self.oy = (r[0] + l[0]) / 2, (r[1] + l[1]) / 2
        dx, dy = l[0] - r[0], l[1] - r[1]
        self.iod = math.hypot(dx, dy)
        self.ux, self.uy = dx / self.iod, dy / self.iod

    def st(self, p):
        dx, dy = p[0] - self.ox, p[1] - self.oy
        return (dx * self.ux + dy * self.uy) / self.iod, (-dx * self.uy + dy * self.ux) / self.iod

    def px(self, s, t):
        return (self.ox + self.iod * (s * self.ux - t * self.uy), self.oy + self.iod * (s * self.uy + t * self.ux))


def sample(img, x, y):
    w, h, b = img
    x, y = min(max(x, 0.0), w - 1.001), min(max(y, 0.0), h - 1.001)
    ix, iy = int(x), int(y)
    fx, fy = x - ix, y - iy
    o = iy * w + ix
    return ((1 - fy) * ((1 - fx) * b[o] + fx * b[o + 1]) + fy * ((1 - fx) * b[o + w] + fx * b[o + w + 1]))


def grid(img, f, s0, t0, ns, nt):
    """the image sampled on a grid of ns x nt steps from (s0, t0), rows down the face"""
    return [[sample(img, *f.px(s0 + i * STEP, t0 + j * STEP)) for i in range(ns)] for j in range(nt)]


def region_mean(img, f, s0, s1, t0, t1):
    v = [sample(img, *f.px(s, t)) for s in frange(s0, s1) for t in frange(t0, t1)]
    return sum(v) / len(v)


def frange(a, b):
    n = max(1, int(round((b - a) / STEP)))
    return [a + (k + 0.5) * (b - a) / n for k in range(n)]


def laplacian_energy(img, f, s0, s1, t0, t1):
    g = grid(img, f, s0, t0, int((s1 - s0) / STEP) + 2, int((t1 - t0) / STEP) + 2)
    e = [abs(4 * g[j][i] - g[j - 1][i] - g[j + 1][i] - g[j][i - 1] - g[j][i + 1])
         for j in range(1, len(g) - 1) for i in range(1, len(g[0]) - 1)]
    return sum(e) / len(e)


def ncc_rise(neu, fn, smi, fs, s_mid, t_patch, half=6):
    """how far up the face (eye distances) the neutral's patch centred at (s_mid, t_patch) sits in
    the smiling photo, and the peak correlation (patch 2 half + 1 steps square)"""
    up, down, side = 13, 4, 2  # search in steps
    p = grid(neu, fn, s_mid - half * STEP, t_patch - half * STEP, 2 * half + 1, 2 * half + 1)
    big = grid(smi, fs, s_mid - (half + side) * STEP, t_patch - (half + up) * STEP, 2 * (half + side) + 1,
               2 * half + up + down + 1)
    n = (2 * half + 1) ** 2
    pm = sum(map(sum, p)) / n
    pv = [v - pm for row in p for v in row]
    pn = math.sqrt(sum(v * v for v in pv))
    if pn < 1e-6:
        return None
    best = {}
    for dj in range(-up, down + 1):
        for di in range(-side, side + 1):
            vals = [big[j + dj + up][i + di + side] for j in range(2 * half + 1) for i in range(2 * half + 1)]
            m = sum(vals) / n
            q = [v - m for v in vals]
            qn = math.sqrt(sum(v * v for v in q))
            best[(dj, di)] = sum(a * b for a, b in zip(pv, q)) / (pn * qn) if qn > 1e-6 else -1
    (dj, di), r = max(best.items(), key=lambda kv: kv[1])
    frac = 0.0
    if -up < dj < down:
        a, b, c = best[(dj - 1, di)], r, best[(dj + 1, di)]
        den = a - 2 * b + c
        frac = 0.5 * (a - c) / den if den < 0 else 0.0
    return -(dj + frac) * STEP, r


def under(f, s, p, a, b):
    (sp, tp), (sa, ta), (sb, tb) = f.st(s[p]), f.st(s[a]), f.st(s[b])
    return tp - (ta + (tb - ta) * (sp - sa) / (sb - sa))


def eye_measures(neu, sn, smi, ss):
    fn, fs = Frame(sn), Frame(ss)
    out = []
    for outer, inner, upper, lower, lc in EYES:
        row = {'c': fn.st(sn[lc])[1] - fs.st(ss[lc])[1]}
        for name, p in (('lid_lateral', lower[0]), ('lid_medial', lower[1]), ('upper_outer', upper[0]),
                        ('upper_inner', upper[1])):
            row[name] = -(under(fs, ss, p, outer, inner) - under(fn, sn, p, outer, inner))  # + = up
        # each photo's own lower lid: mean t of its two points, and the eye's s range
        so, si = fn.st(sn[outer])[0], fn.st(sn[inner])[0]
        side = 1 if so > si else -1  # toward the outer corner
        s_mid = 0.5 * (so + si)
        lid_n = 0.5 * (fn.st(sn[lower[0]])[1] + fn.st(sn[lower[1]])[1])
        for k, below in enumerate((0.12, 0.25, 0.40)):
            m = ncc_rise(neu, fn, smi, fs, s_mid, lid_n + below)
            if m and m[1] >= 0.6:
                row['cheek_%d' % k] = m[0]
        for k, across in enumerate((0.15, 0.0, -0.15)):  # the lid's margin: lateral, middle, medial
            m = ncc_rise(neu, fn, smi, fs, s_mid + across * (so - si), lid_n + 0.04, half=4)
            if m and m[1] >= 0.6:
                row['margin_%d' % k] = m[0]
        shade = {}
        for tag, img, f, s in (('n', neu, fn, sn), ('s', smi, fs, ss)):
            lo, li = f.st(s[outer]), f.st(s[inner])
            lid = 0.5 * (f.st(s[lower[0]])[1] + f.st(s[lower[1]])[1])
            a, b = sorted((lo[0] + 0.2 * (li[0] - lo[0]), lo[0] + 0.8 * (li[0] - lo[0])))
            ref = region_mean(img, f, -0.06, 0.06, 0.0, 0.15)  # the nose bridge
            c0, c1 = sorted((lo[0] + side * 0.05, lo[0] + side * 0.20))
            shade[tag] = (region_mean(img, f, a, b, lid + 0.02, lid + 0.08) / ref,
                          region_mean(img, f, a, b, lid + 0.10, lid + 0.20) / ref,
                          region_mean(img, f, c0, c1, lo[1] - 0.08, lo[1] + 0.08) / ref,
                          laplacian_energy(img, f, c0, c1, lo[1] - 0.08, lo[1] + 0.08))
        for k, name in enumerate(('bulge', 'furrow', 'corner', 'corner_texture')):
            row[name] = math.log(max(shade['s'][k], 1e-6) / max(shade['n'][k], 1e-6))
        out.append(row)
    return out


def quart(v):
    v = sorted(v)
    return v[len(v) // 4], v[(3 * len(v)) // 4]


def main():
    args = [a for a in sys.argv[1:]]
    points = None
    if '--points' in args:
        k = args.index('--points')
        if k + 1 >= len(args):
            fail('measure_squint.py: --points needs a folder')
        points = args[k + 1]
        del args[k:k + 2]
    sys.argv = [sys.argv[0]] + args
    emofap, data, london = command_line(__doc__, 'measure_squint.py', 'emofap-full')
    with tempfile.TemporaryDirectory() as tmp:
        if points is None:
            points = os.path.join(tmp, 'dlib')
            r = subprocess.run([emofap, 'detect', '--backend', 'dlib', '-o', points]
                               + sorted(glob.glob(os.path.join(london, 'neutral', '*_03.jpg'))),
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            if r.returncode not in (0, 2):
                sys.exit('measure_squint.py: emofap detect failed (exit %d)' % r.returncode)
        rows = []
        smiles = sorted(glob.glob(os.path.join(london, 'smiling-dlib68', '*_08.pts')))
        for k, sp in enumerate(smiles):
            fid = os.path.basename(sp)[:3]
            npath = os.path.join(points, fid + '_03.pts')
            if not os.path.exists(npath):
                continue
            if (k + 1) % 10 == 0:
                print('measure_squint.py: %d / %d pairs' % (k + 1, len(smiles)), file=sys.stderr)
            neu = read_gray(os.path.join(london, 'neutral', fid + '_03.jpg'))
            smi = read_gray(os.path.join(london, 'smiling', fid + '_08.jpg'))
            rows += eye_measures(neu, read_pts(npath), smi, read_pts(sp))
    c = [r['c'] for r in rows]
    print('London, dlib neutral vs dlib smiling: %d eyes, lip corner rise c median %.4f (quartiles %.4f %.4f) eye distances'
          % (len(rows), median(c), *quart(c)))
    what = (('lid_lateral', 'lower lid, lateral point, up against the corners'),
            ('lid_medial', 'lower lid, medial point, up against the corners'),
            ('upper_outer', 'upper lid, outer point, up against the corners'),
            ('upper_inner', 'upper lid, inner point, up against the corners'),
            ('margin_0', "lid margin (patch 0.04 below), lateral, up"),
            ('margin_1', 'lid margin, middle, up'),
            ('margin_2', 'lid margin, medial, up'),
            ('cheek_0', 'skin 0.12 below the lower lid, up (corner frame)'),
            ('cheek_1', 'skin 0.25 below the lower lid, up'),
            ('cheek_2', 'skin 0.40 below the lower lid, up'),
            ('bulge', 'log luma ratio, 0.02-0.08 under the lid'),
            ('furrow', 'log luma ratio, 0.10-0.20 under the lid'),
            ('corner', "log luma ratio, the outer corner's patch"),
            ('corner_texture', "log ratio of the outer corner's |Laplacian|"))
    for key, name in what:
        pairs = [(r['c'], r[key]) for r in rows if key in r]
        xs, ys = [p[0] for p in pairs], [p[1] for p in pairs]
        a, b, r = fit(xs, ys)
        big = [y for x, y in pairs if x > 0.05]
        per = [y / x for x, y in pairs if x > 0.05]
        print('  %-52s n %3d median %+.4f (%+.4f %+.4f); fit %+.4f %+.4f c (r %+.2f); c > 0.05: n %d median %+.4f, '
              'per c %+.3f (%+.3f %+.3f)' % (name, len(ys), median(ys), *quart(ys), a, b, r, len(big), median(big),
                                             median(per), *quart(per)))


if __name__ == '__main__':
    main()
