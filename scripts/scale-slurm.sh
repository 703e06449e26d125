#!/usr/bin/env bash
# Scale-out on Slurm (docs/scale.md): the same recipe as scripts/scale-parallel.sh with job
# arrays: one array task per sequence for track + fapgen, and per EM iteration one array
# task per accumulator shard followed by the merge (HTK HERest -p style).
# Run it on a login node; it submits with `sbatch --wait` and needs a shared filesystem
# (CORPUS, MODELDIR and the emofap binary at the same path on every node).
#
# usage: scripts/scale-slurm.sh CORPUS MODELDIR [--emofap PATH] [--shards N] [--iters K]
#                               [--split S] [--rater NAME] [--skip-track] [-- SBATCH_OPTS...]
# e.g.   scripts/scale-slurm.sh corpus models --shards 32 --iters 10 -- -p short --mem=2G
# Training options (states, mixtures, --deltas ...) go in EMOFAP_TRAIN_OPTS.
# NOT tested on a real cluster here (no Slurm on the development machines); the GNU parallel
# path, which runs the same commands, is tested (tests/pkg/test_scale.sh).
set -euo pipefail
die() { echo "scale-slurm: $*" >&2; exit 2; }
[ $# -ge 2 ] || die "usage: scale-slurm.sh CORPUS MODELDIR [options] [-- SBATCH_OPTS]"
corpus=$1 models=$2
shift 2
emofap=$(command -v emofap || echo "$(cd "$(dirname "$0")/.." && pwd)/build/cli/emofap")
shards=16 iters=10 split=train rater="" track=1 sb=()
while [ $# -gt 0 ]; do
  case $1 in
    --emofap) emofap=$2; shift ;;
    --shards) shards=$2; shift ;;
    --iters) iters=$2; shift ;;
    --split) split=$2; shift ;;
    --rater) rater=$2; shift ;;
    --skip-track) track=0 ;;
    --) shift; sb=("$@"); break ;;
    *) die "unknown option '$1'" ;;
  esac
  shift
done
command -v sbatch >/dev/null || die "sbatch not found (is this a Slurm login node?)"
[ -f "$corpus/corpus.tsv" ] || die "$corpus/corpus.tsv: not a corpus"
corpus=$(cd "$corpus" && pwd)
mkdir -p "$models"
models=$(cd "$models" && pwd)
work="$models/.scale"
rm -rf "$work"
mkdir -p "$work/logs"
read -r -a topts <<<"${EMOFAP_TRAIN_OPTS:-}"
array() { # array N COMMAND: tasks 0..N-1, $SLURM_ARRAY_TASK_ID picks the line; waits for all
  sbatch --wait --parsable --array=0-$(($1 - 1)) -o "$work/logs/%A_%a.out" "${sb[@]}" --wrap "$2" >/dev/null
}

if [ $track -eq 1 ]; then
  awk -F'\t' 'NR > 1 {print $1}' "$corpus/corpus.tsv" | while read -r id; do
    [ -d "$corpus/seq/$id/frames" ] && echo "$id"
  done >"$work/track.ids"
  n=$(wc -l <"$work/track.ids")
  ropt=""
  [ -n "$rater" ] && ropt="--rater $rater"
  [ "$n" -gt 0 ] && array "$n" "id=\$(sed -n \"\$((SLURM_ARRAY_TASK_ID + 1))p\" '$work/track.ids'); \
'$emofap' track '$corpus' --seq \"\$id\" && '$emofap' fapgen '$corpus' --seq \"\$id\" $ropt"
fi

awk -F'\t' -v s="$split" 'NR > 1 && (s == "all" || $3 == s) {print $2}' "$corpus/corpus.tsv" | sort -u >"$work/emotions"
while read -r emo; do
  d="$work/$emo"
  mkdir -p "$d/shards" "$d/acc"
  awk -F'\t' -v s="$split" -v e="$emo" 'NR > 1 && (s == "all" || $3 == s) && $2 == e {print $1}' "$corpus/corpus.tsv" |
    while read -r id; do [ -f "$corpus/seq/$id/obs.csv" ] && echo "$corpus/seq/$id/obs.csv"; done >"$d/files"
  [ -s "$d/files" ] || continue
  awk -v n="$shards" -v d="$d" '{print > (d "/shards/" ((NR - 1) % n))}' "$d/files"
  ns=$(ls "$d/shards" | wc -l)
  mapfile -t all <"$d/files"
  "$emofap" train --obs "${all[@]}" --emotion "$emo" --iters 0 "${topts[@]}" -o "$d/it0.ssdbn" >/dev/null
  for ((k = 1; k <= iters; k++)); do
    array "$ns" "'$emofap' train --model '$d/it$((k - 1)).ssdbn' --accumulate '$d/acc/'\$SLURM_ARRAY_TASK_ID.it$k.acc \
--obs \$(cat '$d/shards/'\$SLURM_ARRAY_TASK_ID)"
    "$emofap" train --merge "$d"/acc/*.it$k.acc -o "$d/it$k.ssdbn" >/dev/null
  done
  cp "$d/it$iters.ssdbn" "$models/$emo.ssdbn.tmp" && mv "$models/$emo.ssdbn.tmp" "$models/$emo.ssdbn"
  echo "scale-slurm: $emo: $ns shards, $iters iterations -> $models/$emo.ssdbn"
done <"$work/emotions"
