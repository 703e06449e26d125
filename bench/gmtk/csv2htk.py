#!/usr/bin/env python3
"""emofap observation CSV -> HTK feature files (big-endian, float32, parmKind USER=9), 14 dims."""
import sys, csv, os, struct
outdir, rep = sys.argv[1], int(sys.argv[2]); files = sys.argv[3:]
os.makedirs(outdir, exist_ok=True); lst = []
for r in range(rep):
    for i, f in enumerate(files):
        # numbered: a corpus' files are all called obs.csv
        name = os.path.join(outdir, f"r{r}_{i:05d}.htk")
        if r == 0:
            rows = list(csv.reader(open(f)))[1:]
            with open(name, 'wb') as w:
                w.write(struct.pack('>iihh', len(rows), 400000, 14 * 4, 9))
                for row in rows: w.write(struct.pack('>14f', *[float(x) for x in row[1:]]))
        else:
            src = os.path.join(outdir, f"r0_{i:05d}.htk")
            if not os.path.exists(name): os.symlink(src, name)
        lst.append(name)
open(os.path.join(outdir, 'list.txt'), 'w').write("\n".join(lst) + "\n")
