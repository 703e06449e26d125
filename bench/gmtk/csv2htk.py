#!/usr/bin/env python3
"""emofap observation CSV -> HTK feature files (big-endian, float32, parmKind USER=9), 14 dims,
and OUTDIR/csv32/NNNNN.csv: the same CSVs with every value rounded to float32 as GMTK reads it,
so that both programs see the same numbers."""
import sys, csv, os, struct
outdir, rep = sys.argv[1], int(sys.argv[2]); files = sys.argv[3:]
os.makedirs(outdir, exist_ok=True); lst = []
for r in range(rep):
    for i, f in enumerate(files):
        # numbered: a corpus' files are all called obs.csv
        name = os.path.join(outdir, f"r{r}_{i:05d}.htk")
        if r == 0:
            lines = list(csv.reader(open(f)))
            rows = lines[1:]
            with open(name, 'wb') as w:
                w.write(struct.pack('>iihh', len(rows), 400000, 14 * 4, 9))
                for row in rows: w.write(struct.pack('>14f', *[float(x) for x in row[1:]]))
            os.makedirs(os.path.join(outdir, 'csv32'), exist_ok=True)
            with open(os.path.join(outdir, 'csv32', f"{i:05d}.csv"), 'w') as c:
                c.write(",".join(lines[0]) + "\n")
                for row in rows:
                    v = struct.unpack('<14f', struct.pack('<14f', *[float(x) for x in row[1:]]))
                    c.write(row[0] + "," + ",".join(repr(x) for x in v) + "\n")
        else:
            src = os.path.join(outdir, f"r0_{i:05d}.htk")
            if not os.path.exists(name): os.symlink(src, name)
        lst.append(name)
open(os.path.join(outdir, 'list.txt'), 'w').write("\n".join(lst) + "\n")
