#!/usr/bin/env bash
# make demo: the whole emofap pipeline, end to end, into demo-out/ (index.html links it all).
#   1. a simulated corpus (6 emotions x 12 subjects, calibrated on real smiles and published
#      FAP profiles; docs/simulate.md)
#   2. the shipped real clip (sample_data/video/single_face.mp4, MIT): import, track the 68
#      landmarks with the default model, derive FAPs
#   3. train one SS_DBN per emotion with delta features (for MLPG); confusion matrix on the
#      held-out subjects
#   4. synthesize one NEW (E, A) curve per emotion (MLPG) and render the six emotions on the
#      real face, side by side
#   5. the clip's extracted FAPs vs the FAPs synthesized from its (E, A) trace, rendered
#   6. where ../shared/data exists: the other real videos, imported and tracked
#   7. evaluate synthesis on the held-out sequences: HTML report
# Needs nothing outside the repository. DEMO_OUT (default demo-out), EF_SHARED_DATA.
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")/.." && pwd)
emofap=$(cd "$build" && pwd)/cli/emofap
out=${DEMO_OUT:-demo-out}
shared=${EF_SHARED_DATA:-$here/../shared/data}
video="$here/sample_data/video/single_face.mp4"
method=(--method mlpg --iters 0) # the best-measuring synthesis (docs/synthesis.md: E-only MLPG)
emotions=(happy surprise fear anger disgust sadness)
font=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf # fonts-dejavu-core (scripts/install-deps.sh)
t_start=$(date +%s)
t_step=$t_start
step() {
  local now
  now=$(date +%s)
  [ "$t_step" = "$t_start" ] || printf '   (%d s)\n' $((now - t_step))
  t_step=$now
  printf '\n== %s\n' "$*"
}

rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)
corpus="$out/corpus"

step "1. simulated corpus"
"$emofap" simulate "$corpus" --subjects 12 --seed 1

step "2. the real clip: import, track the 68 landmarks, derive FAPs"
"$emofap" import video "$video" "$corpus" --id video_single_face --emotion happy --split test
"$emofap" track "$corpus" --seq video_single_face
# the clip's (E, A) trace: a project-made onset curve (sample_data/traces), as a rater would give it
cp "$here/sample_data/traces/single_face.demo.csv" "$corpus/seq/video_single_face/trace.demo.csv"
"$emofap" fapgen "$corpus" --seq video_single_face --rater demo
seqd="$corpus/seq/video_single_face"
face="$seqd/frames/000001.png"
facepts="$seqd/landmarks/000001.pts"
# a face crop from the neutral landmarks' box (+40 % margin) for the strip and the animations
crop=$(awk 'NR>3 && NF==2 {if(n==0||$1<x0)x0=$1; if(n==0||$1>x1)x1=$1; if(n==0||$2<y0)y0=$2; if(n==0||$2>y1)y1=$2; n++}
  END {w=(x1-x0)*1.8; h=(y1-y0)*1.6; printf "%dx%d+%d+%d", w, h, (x0+x1)/2-w/2, y0-(y1-y0)*0.45}' "$facepts")

step "3. train one SS_DBN per emotion (S=4, M=4, delta features), confusion on held-out subjects"
"$emofap" train "$corpus" -o "$out/models" --split train --deltas -j 2
"$emofap" score --confusion "$corpus" "$out/models" --split test --out "$out/confusion"

step "4. one new (E, A) curve per emotion -> FAPs (MLPG) -> the real face"
"$emofap" simulate "$out/new_curves" --subjects 1 --seed 2026 >/dev/null
mkdir -p "$out/synth" "$out/render"
convert "$face" -crop "$crop" +repage -font "$font" -gravity north -fill white -undercolor '#0008' -pointsize 20 \
  -annotate +0+6 " neutral " "$out/render/neutral.apex.png"
strip=("$out/render/neutral.apex.png")
for e in "${emotions[@]}"; do
  "$emofap" synth "$out/models" --emotion "$e" --trace "$out/new_curves/seq/P001_$e/trace.sim.csv" \
    -o "$out/synth/$e.fap" --obs "$out/synth/$e.csv" "${method[@]}"
  "$emofap" render --face "$face" --landmarks "$facepts" --fap "$out/synth/$e.fap" -o "$out/render/$e" >/dev/null
  last=$(ls "$out/render/$e" | tail -1)
  convert "$out/render/$e/$last" -crop "$crop" +repage -font "$font" -gravity north -fill white -undercolor '#0008' \
    -pointsize 20 -annotate +0+6 " $e " "$out/render/$e.apex.png"
  convert -delay 8 -loop 0 "$out/render/$e"/*[02468].png -crop "$crop" +repage "$out/render/$e.gif" # every 2nd frame
  strip+=("$out/render/$e.apex.png")
done
convert "${strip[@]}" +append "$out/six_emotions.png"

step "5. the clip: extracted FAPs vs FAPs synthesized from its (E, A) trace"
"$emofap" synth "$out/models" --emotion happy --trace "$seqd/trace.demo.csv" -o "$out/video_synth.fap" "${method[@]}"
"$emofap" render --face "$face" --landmarks "$facepts" --fap "$out/video_synth.fap" \
  --original-fap "$seqd/faps.fap" --side-by-side "$seqd/frames" -o "$out/render/single_face" >/dev/null
convert "$out/render/single_face/000050.png" "$out/single_face_frame50.png"
convert -delay 6 -loop 0 "$out/render/single_face"/*[02468].png -resize 50% "$out/render/single_face.gif"

extra=()
if [ -d "$shared/video" ] && [ "${DEMO_EXTRA_VIDEOS:-1}" != 0 ]; then
  step "6. ../shared/data is here: the other real videos, imported and tracked"
  for v in cap12_edit cap13_edit2; do
    [ -f "$shared/video/$v.mp4" ] || continue
    "$emofap" import video "$shared/video/$v.mp4" "$corpus" --id "video_$v" --split test
    "$emofap" track "$corpus" --seq "video_$v"
    extra+=("video_$v")
  done
else
  step "6. skipped: no ../shared/data (the shipped clip is the demo's real face)"
fi

step "7. evaluate synthesis on the held-out sequences"
"$emofap" eval "$corpus" "$out/models" --split test "${method[@]}" --report "$out/report" | tee "$out/eval.txt"

# ---- demo-out/index.html
{
  cat <<EOF
<!doctype html><html><head><meta charset="utf-8"><title>emofap demo</title>
<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}
img{max-width:100%;border:1px solid #ccc}figure{margin:1em 0}pre{background:#f4f4f4;padding:.6em;overflow:auto}
.row{display:flex;flex-wrap:wrap;gap:8px}.row figure{width:32%;margin:0}</style></head><body>
<h1>emofap demo</h1>
<p>Everything below was made by <code>make demo</code> ($(date -u '+%Y-%m-%d %H:%M UTC')) from the repository alone:
a simulated corpus (docs/simulate.md), the shipped real clip <code>sample_data/video/single_face.mp4</code>
(py-feat, MIT), SS_DBN models with delta features, synthesis by MLPG.</p>
<h2>1. Six emotions on a real face</h2>
<p>Left: the clip's first (neutral) frame. Then, for each emotion a new (E, A) curve (not in the training set) was turned into the 12 FAPs by
its model (<code>emofap synth --method mlpg</code>) and rendered on the clip's first, neutral frame
(<code>emofap render</code>). The strip shows each animation's last (apex) frame; click for the animation.</p>
<p><img src="six_emotions.png" alt="six emotions"></p>
<div class="row">
EOF
  for e in "${emotions[@]}"; do
    echo "<figure><a href=\"render/$e.gif\"><img src=\"render/$e.gif\" alt=\"$e\"></a><figcaption>$e: <a href=\"synth/$e.fap\">FAPs (.fap)</a>, <a href=\"synth/$e.csv\">E, A + FAPs (.csv)</a>, <a href=\"new_curves/seq/P001_$e/trace.sim.csv\">the (E, A) curve</a>, <a href=\"render/$e/\">frames</a></figcaption></figure>"
  done
  cat <<EOF
</div>
<h2>2. The real clip: extracted vs synthesized FAPs</h2>
<p>Left: the clip, tracked by the default model (<code>emofap track</code>) and turned into FAPs
(<code>emofap fapgen</code>). Right: the same neutral face animated with the FAPs the happy model
synthesizes from the clip's (E, A) trace. Under them the 12 FAP curves, extracted vs synthesized.</p>
<p><a href="render/single_face.gif"><img src="single_face_frame50.png" alt="single_face frame 50"></a></p>
<p><a href="render/single_face.gif">animation (GIF)</a> · <a href="render/single_face/">all frames</a> ·
<a href="corpus/seq/video_single_face/faps.fap">extracted FAPs</a> · <a href="video_synth.fap">synthesized FAPs</a></p>
<h2>3. Recognition: confusion matrix on the held-out subjects</h2>
<p><img src="confusion/confusion.png" alt="confusion matrix" style="max-width:600px"></p>
<p><a href="confusion/confusion.csv">confusion.csv</a></p>
<h2>4. Evaluation of synthesis (held-out sequences)</h2>
<p>The full report with per-FAP tables and curves: <a href="report/index.html">report/index.html</a>.</p>
<pre>$(sed 's/&/\&amp;/g; s/</\&lt;/g' "$out/eval.txt")</pre>
EOF
  for f in "$out"/report/curves_*.png; do
    [ -f "$f" ] && echo "<figure><img src=\"report/$(basename "$f")\" alt=\"$(basename "$f")\"></figure>"
  done
  if [ ${#extra[@]} -gt 0 ]; then
    echo "<h2>5. Other real videos (../shared/data)</h2><p>Imported and tracked into the corpus: ${extra[*]}. Open them in the workstation (below).</p>"
  fi
  cat <<EOF
<h2>Try the workstation</h2>
<pre>$emofap gui $corpus --seq video_single_face</pre>
<p>Trace mode plays the clip while you move the (E, A) cursor; the browser (Esc) lists the simulated
sequences and the clip; see <code>emofap gui --help</code> and F1 in the window for the other modes.</p>
<p>Files: <a href="corpus/corpus.tsv">corpus.tsv</a> · <a href="models/">models</a> · the log of this run is what <code>make demo</code> printed.</p>
</body></html>
EOF
} >"$out/index.html"

step "done in $(( $(date +%s) - t_start )) s"
echo "open:        $out/index.html"
echo "workstation: $emofap gui $corpus --seq video_single_face"
