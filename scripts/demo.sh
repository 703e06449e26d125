#!/usr/bin/env bash
# make demo: the whole emofap pipeline, end to end, into demo-out/.
#   1. a simulated corpus (6 emotions x 12 subjects; docs/simulate.md)
#   2. a real expression video (../shared/data, when present): import, track, FAPs
#   3. train one SS_DBN per emotion; confusion matrix on the held-out subjects
#   4. synthesize FAPs from a new (E, A) curve; render them on the video's neutral frame,
#      side by side with the original
#   5. evaluate synthesis on the held-out sequences: HTML report
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")/.." && pwd)
emofap="$build/cli/emofap"
out=${DEMO_OUT:-demo-out}
shared=${EF_SHARED_DATA:-$here/../shared/data}
step() { printf '\n== %s\n' "$*"; }

rm -rf "$out"
mkdir -p "$out"
corpus="$out/corpus"

step "1. simulated corpus"
"$emofap" simulate "$corpus" --subjects 12 --seed 1

video="$shared/video/single_face.mp4"
have_video=0
if [ -f "$video" ]; then
  have_video=1
  step "2. real video: import, track the 68 landmarks, derive FAPs"
  "$emofap" import video "$video" "$corpus" --id video_single_face --emotion happy --split test
  "$emofap" track "$corpus" --seq video_single_face
  # the video's (E, A) trace: a project-made onset curve (sample_data/traces), as a rater would give it
  cp "$here/sample_data/traces/single_face.demo.csv" "$corpus/seq/video_single_face/trace.demo.csv"
  "$emofap" fapgen "$corpus" --seq video_single_face --rater demo
else
  step "2. skipped: $video is absent (real-video stages need ../shared/data)"
fi
"$emofap" info "$corpus" | tail -3

step "3. train one SS_DBN per emotion (S=4 states, M=4 mixtures), confusion on held-out subjects"
"$emofap" train "$corpus" -o "$out/models" --split train
"$emofap" score --confusion "$corpus" "$out/models" --split test --out "$out/confusion"

step "4. synthesize FAPs from a new (E, A) curve, render them"
"$emofap" synth "$out/models" --emotion auto --trace "$here/sample_data/traces/new_curve.csv" \
  -o "$out/synth.fap" --method posterior
if [ $have_video -eq 1 ]; then
  seqd="$corpus/seq/video_single_face"
  first=$(ls "$seqd/frames" | head -1)
  "$emofap" synth "$out/models" --emotion happy --trace "$seqd/trace.demo.csv" -o "$out/video_synth.fap"
  "$emofap" render --face "$seqd/frames/$first" --landmarks "$seqd/landmarks/${first%.*}.pts" \
    --fap "$out/video_synth.fap" --original-fap "$seqd/faps.fap" --side-by-side "$seqd/frames" -o "$out/render"
fi

step "5. evaluate synthesis on the held-out sequences"
"$emofap" eval "$corpus" "$out/models" --split test --report "$out/report"

step "done"
echo "corpus:     $corpus (emofap info $corpus)"
echo "models:     $out/models"
echo "confusion:  $out/confusion"
[ $have_video -eq 1 ] && echo "animation:  $out/render (original | synthesized, with FAP curves)"
echo "report:     $out/report/index.html"
