#!/usr/bin/env bash
# judge_all.sh BUILD OUT [IDS]   (dev-only; issue 27; docs/rendering.md, session 17)
#
# Both classifiers on every face at once: renders the 13-frame FAP file FAP (frame 1 zero, 2-7 the
# six synthesized apexes happy sad fear anger disgust surprise, 8-13 twice them: the file
# `KEEP=1 scripts/figure.sh out.png face BUILD sf:happy` leaves in its work folder as all13.fap,
# from demo-out/models) on single_face's neutral (SF_CORPUS, default
# demo-out/corpus/seq/video_single_face) and on every London neutral (or the ids IDS), asks
# `emofap judge` (its own face finder) and the second classifier (JUDGE2, default ../judge2-work:
# docs/judge.md "Recreating the second classifier") of frames 1-7, prints per emotion the count
# each names as intended, and writes OUT/verdicts.tsv (face, frame, judge's label, 2nd's label) for
# diffs between builds. ~10-15 min for the 103 faces on the shared 2-core machine. Quicker than
# judge_emotions.sh (no synthesis, no first frames) and over all 102 London faces at once.
set -euo pipefail
[ $# -ge 2 ] || { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; exit 2; }
here=$(cd "$(dirname "$0")/.." && pwd)
B=$1; OUT=$2; IDS=${3:-}
E=$B/cli/emofap; L=${EF_SHARED_DATA:-$here/../shared/data}/faces/frl-london/neutral
FAP=${FAP:?"judge_all.sh: FAP=FILE, the 13-frame file (see the header)"}
SF=${SF_CORPUS:-$here/demo-out/corpus/seq/video_single_face}
J2=${JUDGE2:-$here/../judge2-work}
[ -x "$E" ] || { echo "judge_all.sh: no $E" >&2; exit 2; }
[ -f "$J2/judge2.js" ] || { echo "judge_all.sh: no $J2/judge2.js (docs/judge.md)" >&2; exit 2; }
mkdir -p "$OUT"; : > "$OUT/list"
[ -n "$IDS" ] || IDS=$(ls "$L"/*_03.tem | sed 's#.*/##; s/_03.tem//')
nice -n 10 "$E" render --face "$SF/frames/000001.png" --landmarks "$SF/landmarks/000001.pts" --fap "$FAP" -o "$OUT/sf" --force >/dev/null 2>&1
for f in 1 2 3 4 5 6 7; do echo "$OUT/sf/00000$f.png" >> "$OUT/list"; done
for id in $IDS; do
  nice -n 10 "$E" render --face "$L/${id}_03.jpg" --landmarks "$L/${id}_03.tem" --fap "$FAP" -o "$OUT/$id" --force >/dev/null 2>&1
  for f in 1 2 3 4 5 6 7; do echo "$OUT/$id/00000$f.png" >> "$OUT/list"; done
done
xargs -a "$OUT/list" nice -n 10 "$E" judge 2>/dev/null | tail -n +2 | awk -F'\t' '{print $1"\t"$NF}' > "$OUT/j1.tsv"
xargs -a "$OUT/list" -n 50 nice -n 10 node "$J2/judge2.js" 2>/dev/null | python3 -c '
import sys, json
for l in sys.stdin:
    d = json.loads(l); print(d["file"] + "\t" + (d.get("top") or "noface"))' > "$OUT/j2.tsv"
python3 - "$OUT" <<'PY'
import sys, os
out = sys.argv[1]
names = ["neutral", "happy", "sad", "fearful", "angry", "disgusted", "surprised"]
j2map = {"angry": "angry", "disgust": "disgusted", "fear": "fearful", "happy": "happy", "sad": "sad",
         "surprise": "surprised", "neutral": "neutral"}
j1 = dict(l.rstrip("\n").split("\t") for l in open(out + "/j1.tsv"))
j2 = dict(l.rstrip("\n").split("\t") for l in open(out + "/j2.tsv"))
c1 = [0] * 7; c2 = [0] * 7; n = [0] * 7
with open(out + "/verdicts.tsv", "w") as v:
    for f in open(out + "/list").read().split():
        fr = int(os.path.basename(f)[:6]) - 1; face = os.path.basename(os.path.dirname(f))
        a = j1.get(f, "noface"); b = j2map.get(j2.get(f, "noface"), "noface")
        n[fr] += 1; c1[fr] += a == names[fr]; c2[fr] += b == names[fr]
        v.write("%s\t%d\t%s\t%s\n" % (face, fr + 1, a, b))
print("%-10s %14s %14s" % ("emotion", "judge", "2nd"))
for k in range(7):
    print("%-10s %6d/%-3d %5.1f%% %6d/%-3d %5.1f%%" % (names[k], c1[k], n[k], 100 * c1[k] / n[k], c2[k], n[k], 100 * c2[k] / n[k]))
print("mean of six %5.1f%% %14.1f%%" % (sum(100 * c1[k] / n[k] for k in range(1, 7)) / 6, sum(100 * c2[k] / n[k] for k in range(1, 7)) / 6))
PY
