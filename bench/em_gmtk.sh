#!/usr/bin/env bash
# em_gmtk.sh BUILD [ROUNDS]: one EM iteration of emofap against gmtkEMtrain on the same model,
# start and data (bench/gmtk/README.md has the recipe: fetch GMTK 1.4.x, bench/gmtk/build.sh):
# 30 simulated sequences of one emotion, CPU time per iteration per 1000 frames, interleaved
# runs (bench/gmtk/periter.py), then both log-likelihoods after 20 updates. Needs GMTK_PREFIX
# (the prefix build.sh installed into); without it, says so and exits 0. Target (issue 25):
# >= 40x, equal log-likelihood.
set -euo pipefail
build=${1:?usage: em_gmtk.sh BUILD [ROUNDS]}
rounds=${2:-5}
here=$(cd "$(dirname "$0")" && pwd)
G=${GMTK_PREFIX:-}
if [ -z "$G" ] || [ ! -x "$G/bin/gmtkEMtrain" ]; then
  echo "skipped: no gmtkEMtrain (set GMTK_PREFIX to a GMTK built by bench/gmtk/build.sh; bench/gmtk/README.md)"
  exit 0
fi
w=$(mktemp -d)
trap 'rm -rf "$w"' EXIT
"$build/cli/emofap" simulate "$w/corpus" --subjects 30 --seed 1 >/dev/null
EMOTION=surprise GMTK_ITERS=21 bash "$here/gmtk/compare.sh" "$build/cli/emofap" "$G" "$w/corpus" "$w/work" "$rounds" |
  tee "$w/out.txt"
python3 - "$w/out.txt" <<'PY'
import re, sys
t = open(sys.argv[1]).read()
r = re.search(r"ratio gmtk/emofap: min ([\d.]+) median ([\d.]+)", t)
if r:
    med = float(r.group(2))
    print(f"EM per iteration: x{med:.1f} gmtkEMtrain (median; target >= 40: {'met' if med >= 40 else 'MISSED'})")
PY
