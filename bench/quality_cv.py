#!/usr/bin/env python3
"""Which scores the tracking quality should be calibrated on, and how well it ranks error on a clip
it was not calibrated on.

Reads the `FEAT` lines of `BENCH_FEATS=1 bench_tracker` (per frame: NME vs dlib's points, the
calibration features of ef_asm_calib_features, then candidates not in the calibration: the jaw
part's d2 and move, a yaw proxy |d(30,2) - d(14,30)| / sum, 80 / eye distance in px; nme_hat) and
fits the same ridge regression as ef_tracker_calibrate (NME capped at 0.3, ridge 1e-3 of each
diagonal entry but the bias) with each feature set. Per set:
  - leave one clip out: for each file, the Spearman of the prediction with the NME when the fit
    uses the other files only (the held-out figure of a calibration on all the clips, which is
    what train_default.sh ships);
  - blocked K-fold cross-validation within the first file (K contiguous blocks of frames, each
    predicted by the fit on the others).
Last, for the shipped set, how far each clip's leave-one-clip-out figures could move with other
frames of the same kind: the 5-95 % range of its Spearman and of its worst-10 % AUC over a
moving-block bootstrap of its frames (blocks of 12, 500 draws).

usage: bench/quality_cv.py FEAT.txt [FEAT.txt ...]
"""
import math, random, sys

CAL = list(range(12))  # 1, d2, cost, validator, 5 region costs, mouth d2, eye d2, motion
SHIPPED = [c for c in CAL if c != 10]  # ef_tracker_calibrate leaves the eye term at 0
SETS = {  # feature columns (0 = bias)
    "9 scores (issue 13 start)": list(range(9)),
    "+ mouth and eye d2 (calib 11)": list(range(11)),
    "+ mouth d2": list(range(10)),
    "+ mouth and eye d2 + motion": CAL,
    "+ mouth d2 + motion (shipped)": SHIPPED,
    "shipped + jaw d2": SHIPPED + [12],
    "shipped + jaw move": SHIPPED + [13],
    "shipped + yaw proxy": SHIPPED + [14],
    "shipped + 1/face size": SHIPPED + [15],
}


def load(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("FEAT "):
                v = line.split()
                rows.append((float(v[4]), [float(x) for x in v[5:-1]]))
    return rows


def solve_spd(a, b):
    n = len(b)
    l = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = a[i][j] - sum(l[i][k] * l[j][k] for k in range(j))
            l[i][j] = math.sqrt(s) if i == j else s / l[j][j]
    y = [0.0] * n
    for i in range(n):
        y[i] = (b[i] - sum(l[i][k] * y[k] for k in range(i))) / l[i][i]
    x = [0.0] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum(l[k][i] * x[k] for k in range(i + 1, n))) / l[i][i]
    return x


def ridge(xs, ys):
    d = len(xs[0])
    a = [[0.0] * d for _ in range(d)]
    b = [0.0] * d
    for f, y in zip(xs, ys):
        y = min(y, 0.3)
        for i in range(d):
            b[i] += f[i] * y
            for j in range(d):
                a[i][j] += f[i] * f[j]
    for i in range(1, d):
        a[i][i] += 1e-3 * a[i][i] + 1e-9
    a[0][0] += 1e-9
    return solve_spd(a, b)


def ranks(v):
    order = sorted(range(len(v)), key=lambda i: v[i])
    r = [0.0] * len(v)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and v[order[j + 1]] == v[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    n = len(a)
    ma, mb = sum(ra) / n, sum(rb) / n
    sab = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    return sab / math.sqrt(sum((x - ma) ** 2 for x in ra) * sum((y - mb) ** 2 for y in rb))


def predict(w, f):
    return sum(a * b for a, b in zip(w, f))


def worst_auc(pred, ys, frac=0.10):
    """AUC of the predicted NME for the worst frac of the frames (by NME) against the rest, as
    the bench line "quality finds the worst 10%" (which ranks by quality, i.e. by -prediction)."""
    n = len(ys)
    thr = sorted(ys, reverse=True)[int(frac * n)]
    bad = [p for p, y in zip(pred, ys) if y >= thr]
    good = [p for p, y in zip(pred, ys) if y < thr]
    wins = sum((b > g) + 0.5 * (b == g) for b in bad for g in good)
    return wins / (len(bad) * len(good))


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    clips = [(p, load(p)) for p in sys.argv[1:]]
    names = {1: "shape d2", 2: "cost", 3: "validator", 9: "mouth d2", 10: "eye d2", 11: "motion"}
    print("per clip: Spearman of single features with the NME; lag-1 autocorrelation (Spearman) of the NME")
    for path, rows in clips:
        ys = [y for y, _ in rows]
        feats = ", ".join("%s %.2f" % (nm, spearman([f[c] for _, f in rows], ys)) for c, nm in names.items())
        print("  %s: %s; NME lag-1 %.2f" % (path, feats, spearman(ys[:-1], ys[1:])))
    print("Spearman of the predicted NME with the NME [and, leaving one clip out, the AUC for its worst 10%]")
    for name, cols in SETS.items():
        out = []
        if len(clips) > 1:
            for k, (path, rows) in enumerate(clips):
                train = [r for j, (_, rs) in enumerate(clips) if j != k for r in rs]
                w = ridge([[f[c] for c in cols] for _, f in train], [y for y, _ in train])
                pred = [predict(w, [f[c] for c in cols]) for _, f in rows]
                ys = [y for y, _ in rows]
                out.append("%s %.3f [%.3f]" % (path, spearman(pred, ys), worst_auc(pred, ys)))
            out = ["leave one clip out: " + ", ".join(out)]
        rows = clips[0][1]
        xs = [[f[c] for c in cols] for _, f in rows]
        ys = [y for y, _ in rows]
        n = len(rows)
        for k_folds in (2, 5):
            pred = [0.0] * n
            for k in range(k_folds):
                lo, hi = k * n // k_folds, (k + 1) * n // k_folds
                wk = ridge(xs[:lo] + xs[hi:], ys[:lo] + ys[hi:])
                for i in range(lo, hi):
                    pred[i] = predict(wk, xs[i])
            out.append("%s %d-fold blocked CV %.3f" % (clips[0][0], k_folds, spearman(pred, ys)))
        print("%-32s %s" % (name, "; ".join(out)))
    if len(clips) > 1:  # how much one clip's figure can move: a moving-block bootstrap of its frames
        rng = random.Random(1)
        out = []
        for k, (path, rows) in enumerate(clips):
            train = [r for j, (_, rs) in enumerate(clips) if j != k for r in rs]
            w = ridge([[f[c] for c in SHIPPED] for _, f in train], [y for y, _ in train])
            pred = [predict(w, [f[c] for c in SHIPPED]) for _, f in rows]
            ys = [y for y, _ in rows]
            n, blk, rs, aucs = len(ys), 12, [], []
            for _ in range(500):
                idx = []
                while len(idx) < n:
                    b0 = rng.randrange(n - blk + 1)
                    idx.extend(range(b0, b0 + blk))
                idx = idx[:n]
                rs.append(spearman([pred[i] for i in idx], [ys[i] for i in idx]))
                aucs.append(worst_auc([pred[i] for i in idx], [ys[i] for i in idx]))
            rs.sort()
            aucs.sort()
            out.append("%s %.2f-%.2f [AUC %.2f-%.2f]" % (path, rs[25], rs[474], aucs[25], aucs[474]))
        print("shipped, leave one clip out, 5-95%% range of the Spearman [and of the worst-10%% AUC] (moving blocks of 12 "
              "frames, 500 draws): %s" % ", ".join(out))


if __name__ == "__main__":
    main()
