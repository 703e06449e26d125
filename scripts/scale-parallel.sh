#!/usr/bin/env bash
# Scale-out with GNU parallel (docs/scale.md): track + fapgen one job per sequence, then EM
# as accumulate-per-shard + merge per iteration (HTK HERest -p style), locally or over ssh.
#
# usage: scripts/scale-parallel.sh CORPUS MODELDIR [options]
#   --emofap PATH     the emofap binary (default: emofap on PATH, else build/cli/emofap)
#   --jobs N          parallel jobs per host (default: number of cores)
#   --sshlogin LIST   run the jobs on these hosts too (GNU parallel -S, e.g. ':,n1,4/n2');
#                     CORPUS and MODELDIR must be at the same path on every host (shared
#                     filesystem) and emofap on the hosts' PATH (or --emofap an absolute path)
#   --shards N        EM accumulator shards per emotion (default 4)
#   --iters K         EM iterations (default 10)
#   --split S         split to train on (default train)
#   --rater NAME      trace used by fapgen (default: fapgen's own choice)
#   --emotions LIST   only these emotions (comma-separated; default: every one in the split)
#   --skip-track      do not run track/fapgen (obs.csv already there, e.g. a simulated corpus)
#   --keep            keep MODELDIR/.scale/ (iteration models and accumulators)
# Training options for every model (states, mixtures, --deltas ...) go in EMOFAP_TRAIN_OPTS.
# The result: MODELDIR/<emotion>.ssdbn, the same model as
#   emofap train --obs <the emotion's obs.csv files> --iters K --tol 0 $EMOFAP_TRAIN_OPTS
# up to the order of floating-point sums (docs/scale.md, tests/scale/test_scale.sh).
set -euo pipefail
die() { echo "scale-parallel: $*" >&2; exit 2; }
[ $# -ge 2 ] || die "usage: scale-parallel.sh CORPUS MODELDIR [options] (see the header)"
corpus=$1 models=$2
shift 2
emofap="" jobs="" ssh="" emos="" shards=4 iters=10 split=train rater="" track=1 keep=0
while [ $# -gt 0 ]; do
  case $1 in
    --emofap) emofap=$2; shift ;;
    --jobs) jobs=$2; shift ;;
    --sshlogin) ssh=$2; shift ;;
    --shards) shards=$2; shift ;;
    --iters) iters=$2; shift ;;
    --split) split=$2; shift ;;
    --rater) rater=$2; shift ;;
    --emotions) emos=$2; shift ;;
    --skip-track) track=0 ;;
    --keep) keep=1 ;;
    *) die "unknown option '$1'" ;;
  esac
  shift
done
command -v parallel >/dev/null || die "GNU parallel is not installed (Debian package 'parallel')"
if [ -z "$emofap" ]; then
  emofap=$(command -v emofap || true)
  [ -n "$emofap" ] || emofap="$(cd "$(dirname "$0")/.." && pwd)/build/cli/emofap"
fi
[ -x "$emofap" ] || die "$emofap: not an executable"
[ -f "$corpus/corpus.tsv" ] || die "$corpus/corpus.tsv: not a corpus"
[[ $shards =~ ^[1-9][0-9]*$ ]] || die "--shards expects a whole number >= 1, got '$shards'"
[[ $iters =~ ^[1-9][0-9]*$ ]] || die "--iters expects a whole number >= 1, got '$iters'"
corpus=$(cd "$corpus" && pwd)
mkdir -p "$models"
models=$(cd "$models" && pwd)
work="$models/.scale"
rm -rf "$work"
mkdir -p "$work"
par=(parallel --halt now,fail=1)
[ -n "$jobs" ] && par+=(-j "$jobs")
[ -n "$ssh" ] && par+=(-S "$ssh" --workdir .)
read -r -a topts <<<"${EMOFAP_TRAIN_OPTS:-}"

# 1. per sequence: track, then fapgen (sequences with frames only: a simulated one has none)
if [ $track -eq 1 ]; then
  awk -F'\t' 'NR > 1 {print $1}' "$corpus/corpus.tsv" | while read -r id; do
    [ -n "$(ls -A "$corpus/seq/$id/frames" 2>/dev/null)" ] && echo "$id" # frames to track
  done >"$work/track.ids"
  if [ -s "$work/track.ids" ]; then
    echo "scale: track + fapgen $(wc -l <"$work/track.ids") sequence(s)"
    ropt=()
    [ -n "$rater" ] && ropt=(--rater "$rater")
    "${par[@]}" "'$emofap' track '$corpus' --seq {} && '$emofap' fapgen '$corpus' --seq {} ${ropt[*]}" <"$work/track.ids"
  fi
fi

# 2. per emotion: initialise on one machine, then per iteration accumulate per shard + merge
awk -F'\t' -v s="$split" 'NR > 1 && (s == "all" || $3 == s) {print $2}' "$corpus/corpus.tsv" | sort -u |
  awk -v l="$emos" 'BEGIN {n = split(l, w, ","); for (i = 1; i <= n; i++) k[w[i]] = 1} n == 0 || ($0 in k)' >"$work/emotions"
[ -s "$work/emotions" ] || die "$corpus/corpus.tsv: no sequence in split '$split'"
while read -r emo; do
  d="$work/$emo"
  mkdir -p "$d"
  awk -F'\t' -v s="$split" -v e="$emo" 'NR > 1 && (s == "all" || $3 == s) && $2 == e {print $1}' "$corpus/corpus.tsv" |
    while read -r id; do
      [ -f "$corpus/seq/$id/obs.csv" ] && echo "$corpus/seq/$id/obs.csv"
    done >"$d/files"
  [ -s "$d/files" ] || { echo "scale: $emo: no obs.csv, skipped" >&2; continue; }
  # round-robin shards: file i goes to shard i mod N (empty shards are dropped)
  mkdir -p "$d/shards" "$d/acc"
  awk -v n="$shards" -v d="$d" '{print > (d "/shards/" ((NR - 1) % n))}' "$d/files"
  mapfile -t all <"$d/files"
  "$emofap" train --obs "${all[@]}" --emotion "$emo" --iters 0 "${topts[@]}" -o "$d/it0.ssdbn" >/dev/null
  for ((k = 1; k <= iters; k++)); do
    ls "$d/shards" | "${par[@]}" "'$emofap' train --model '$d/it$((k - 1)).ssdbn' --accumulate '$d/acc/{}.it$k.acc' --obs \$(cat '$d/shards/{}') >/dev/null"
    "$emofap" train --merge "$d"/acc/*.it$k.acc -o "$d/it$k.ssdbn" >/dev/null
  done
  cp "$d/it$iters.ssdbn" "$models/$emo.ssdbn.tmp"
  mv "$models/$emo.ssdbn.tmp" "$models/$emo.ssdbn"
  echo "scale: $emo: $(wc -l <"$d/files") sequences, $(ls "$d/shards" | wc -l) shards, $iters iterations -> $models/$emo.ssdbn"
done <"$work/emotions"
[ $keep -eq 1 ] || rm -rf "$work"
