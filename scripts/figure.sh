#!/usr/bin/env bash
# figure.sh OUT.png REGION BUILDS ITEM...   (dev-only; issue 27; docs/img, docs/rendering.md)
#
# The docs' before/after figures of synthesized expressions, remade by one command: each ITEM is
# rendered by each of BUILDS and cropped to REGION; one row per ITEM, one column per build (a
# white line between builds, a dark one between items and rows), written as a true-colour PNG.
#   BUILDS  space-separated; each a build directory (holding cli/emofap) or @COMMIT: that commit's
#           emofap, built once into $FIG_BUILDS/COMMIT (default /tmp/emofap-figure-builds; a
#           detached worktree of this repository, `cmake --build --target emofap`, ~10 min)
#   ITEM    one row: FACE:WHAT[:SCALE][,FACE:WHAT[:SCALE]...] (each, one cell per build); FACE sf (single_face's frame 1 and its tracked points: SF_CORPUS,
#           default demo-out/corpus/seq/video_single_face, as judge_emotions.sh) or a London id
#           (NNN_03.jpg and its manual .tem); WHAT neutral or an emotion (happy sad fearful angry
#           disgusted surprised); SCALE 1 (default: the apex judge_emotions.sh renders) or 2
#           (every apex FAP doubled)
#   REGION  face (brows to chin), eyes (both eyes and brows), eye (the image's right-hand eye, points
#           42-47, and the brow over it), mouth (nose to chin, mouth centred),
#           lower (the lower face, cheeks to chin), all (the whole render)
# The FAPs: the apex (last frame) that MODELS (default demo-out/models) synthesizes from
# judge_emotions.sh's curve to each emotion's circumplex point (`emofap synth --method mlpg
# --iters 0`), x1 and x2, one 13-frame file (zero, six x1, six x2; FAP=FILE: such a file instead;
# FAP_LAYOUT=judge: FILE is judge_emotions.sh's / judge_quick.sh's BASE/SET/work/fap/all.fap,
# neutral, six first frames, six apexes, which holds no x2 frames; it must come from a run at
# judge_emotions.sh's default `-s 1`: the file does not say its scale, a `-s 2` base would be
# labelled 1) rendered once per face and build (`emofap render`, default options; RENDER_OPTS adds some, e.g.
# "--appearance none"). NEUTRAL=1: each item's cells start with the neutral render (zero FAPs,
# the same for every build: byte for byte). CELL_H (default 240; 0: as cropped): every crop resized
# to this height (FILTER=point: pixel replication, to show pixels). LABELS="NAME..." (one word per
# build, e.g. "main this"): every cell is labelled in the image (face, emotion, scale: build).
# EF_SHARED_DATA as judge_emotions.sh; KEEP=1 keeps the work folder (printed). Example:
#   scripts/figure.sh lip_bow.png mouth "@346ef54 build" sf:surprised,sf:surprised:2 001:surprised,001:surprised:2
set -euo pipefail
[ $# -ge 4 ] || { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0"; exit 2; }
here=$(cd "$(dirname "$0")/.." && pwd)
out=$1; region=$2; read -r -a builds <<<"$3"; shift 3; items=("$@")
shared=${EF_SHARED_DATA:-$here/../shared/data}
london=$shared/faces/frl-london/neutral
models=${MODELS:-$here/demo-out/models}
sf=${SF_CORPUS:-$here/demo-out/corpus/seq/video_single_face}
cell_h=${CELL_H:-240}
filt=(); [ "${FILTER:-}" = "" ] || filt=(-filter "$FILTER")
fb=${FIG_BUILDS:-/tmp/emofap-figure-builds}
case $region in face|eyes|eye|mouth|lower|all) ;; *) echo "figure.sh: REGION face|eyes|eye|mouth|lower|all, not '$region'" >&2; exit 2 ;; esac
work=$(mktemp -d /tmp/emofap-figure.XXXXXX)
[ -n "${KEEP:-}" ] || trap 'rm -rf "$work"' EXIT

# ---- the builds: a directory, or @COMMIT built once
bins=()
for b in "${builds[@]}"; do
  if [ "${b#@}" != "$b" ]; then
    c=$(git -C "$here" rev-parse --verify "${b#@}^{commit}") || { echo "figure.sh: no commit ${b#@}" >&2; exit 2; }
    d=$fb/$c
    if [ ! -x "$d/build/cli/emofap" ]; then
      echo "figure.sh: building $c into $d (once)" >&2
      mkdir -p "$fb"; rm -rf "$d"
      git -C "$here" worktree add --detach "$d/src" "$c" >/dev/null
      cmake -S "$d/src" -B "$d/build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DEMOFAP_BUILD_GUI=OFF >/dev/null
      cmake --build "$d/build" --target emofap -j2 >/dev/null
    fi
    bins+=("$d/build/cli/emofap")
  else
    [ -x "$b/cli/emofap" ] || { echo "figure.sh: no $b/cli/emofap" >&2; exit 2; }
    bins+=("$(cd "$b" && pwd)/cli/emofap")
  fi
done

# ---- the FAPs: zero, six x1, six x2 (judge_emotions.sh's curves and apex rule)
emotions=(happy sad fearful angry disgusted surprised)
# the models' names and the circumplex points: judge_emotions.sh's own lines
eval "$(sed -n '/^declare -A model_of=/p; /^declare -A point=/,/\]="-0.65 -0.45")/p' "$here/scripts/judge_emotions.sh")"
layout=${FAP_LAYOUT:-x1x2}
case $layout in x1x2|judge) ;; *) echo "figure.sh: FAP_LAYOUT x1x2|judge, not '$layout'" >&2; exit 2 ;; esac
[ "$layout" = x1x2 ] || [ -n "${FAP:-}" ] || { echo "figure.sh: FAP_LAYOUT=$layout needs FAP=FILE" >&2; exit 2; }
if [ -n "${FAP:-}" ]; then
  [ -f "$FAP" ] || { echo "figure.sh: no FAP file '$FAP'" >&2; exit 2; }
  # both layouts: 13 frames, the first all zero (the neutral)
  awk 'NR == 1 { n = $4 } NR == 3 { for (k = 2; k <= NF; k++) if ($k != 0) z = 1 }
    END { exit !(n == 13 && NR >= 27 && !z) }' "$FAP" ||
    { echo "figure.sh: $FAP: expected 13 frames (header field 4, and a mask line and a values line for each) with frame 1 all zero (layout $layout)" >&2; exit 2; }
  cp "$FAP" "$work/all13.fap"
else
  for e in "${emotions[@]}"; do
    read -r pe pa <<<"${point[$e]}"
    awk -v pe="$pe" -v pa="$pa" 'function ss(u) { return u <= 0 ? 0 : u >= 1 ? 1 : u * u * (3 - 2 * u) }
      BEGIN { print "frame,time,evaluation,activation"
        for (t = 1; t <= 45; t++) { g = ss((t - 5) / 30); printf "%d,%.4f,%.4f,%.4f\n", t, (t - 1) / 25, pe * g, pa * g } }' >"$work/$e.csv"
    "${bins[0]}" synth "$models" --emotion "${model_of[$e]}" --trace "$work/$e.csv" -o "$work/$e.fap" --method mlpg --iters 0 >/dev/null
  done
  { # last frame of each, rounded as judge_emotions.sh's onefap, x1 then x2
    awk 'NR == 1 { print $1, "figure", $3, 13 }' "$work/happy.fap"
    awk 'NR == 2 { m = $0 } END { print m; printf "0"; for (k = 2; k <= NF; k++) printf " 0"; printf "\n" }' "$work/happy.fap"
    t=1
    for s in 1 2; do
      for e in "${emotions[@]}"; do
        awk -v s=$s -v t=$t 'NR == 1 { n = $4 } { line[NR] = $0 }
          END { m = line[2 + 2 * (n - 1)]; split(line[3 + 2 * (n - 1)], f, " "); print m; printf "%d", t
            for (k = 2; k <= length(f); k++) { v = f[k] * s; printf " %d", (v > 0 ? int(v + 0.5) : -int(-v + 0.5)) }
            printf "\n" }' "$work/$e.fap"
        t=$((t + 1))
      done
    done
  } >"$work/all13.fap"
fi

# ---- the faces' images and 68 points (London: the .tem converted by emofap import tem)
declare -A img pts
for it in $(printf '%s\n' "${items[@]}" | tr , '\n'); do
  f=${it%%:*}
  [ -z "${img[$f]:-}" ] || continue
  if [ "$f" = sf ]; then img[$f]=$sf/frames/000001.png; pts[$f]=$sf/landmarks/000001.pts
  else
    img[$f]=$london/${f}_03.jpg
    mkdir -p "$work/tem_in" "$work/tem_out/$f"; rm -f "$work/tem_in"/*
    cp "$london/${f}_03.tem" "$work/tem_in/"
    "${bins[0]}" import tem "$work/tem_in" "$work/tem_out/$f" >/dev/null
    pts[$f]=$(ls "$work/tem_out/$f"/*.pts | head -1)
  fi
  [ -f "${img[$f]}" ] && [ -f "${pts[$f]}" ] || { echo "figure.sh: no image or points for face '$f' (${img[$f]}, ${pts[$f]})" >&2; exit 2; }
done

# the crop box WxH+X+Y of REGION from the 68 points (in the neutral image)
box() { # box REGION PTS
  awk -v r="$1" 'FNR <= 3 || NF != 2 { next } { x[n] = $1; y[n] = $2; n++ }
    function bb(lo, hi,   i) { x0 = 1e9; x1 = -1e9; y0 = 1e9; y1 = -1e9
      for (i = lo; i <= hi; i++) { if (x[i] < x0) x0 = x[i]; if (x[i] > x1) x1 = x[i]; if (y[i] < y0) y0 = y[i]; if (y[i] > y1) y1 = y[i] } }
    END { es = sqrt((x[45] - x[36]) ^ 2 + (y[45] - y[36]) ^ 2)
      if (r == "eye") { bb(42, 47); w = x1 - x0; X = x0 - 0.3 * w; W = 1.6 * w; Y = y0 - 0.9 * w; H = 1.5 * w }
      else if (r == "eyes") { bb(17, 47); X = x0 - 0.12 * es; W = x1 - x0 + 0.24 * es; Y = y0 - 0.25 * es; H = y1 - y0 + 0.45 * es }
      else if (r == "mouth") { cx = 0.5 * (x[48] + x[54]); cy = 0.5 * (y[51] + y[57]); W = 1.0 * es; H = 0.9 * es; X = cx - W / 2; Y = cy - 0.36 * H }
      else if (r == "lower") { bb(2, 14); X = x0 - 0.05 * es; W = x1 - x0 + 0.1 * es; Y = y[30]; H = y1 - y[30] + 0.12 * es }
      else { bb(0, 67); X = x0 - 0.1 * es; W = x1 - x0 + 0.2 * es; Y = y0 - 0.25 * es; H = y1 - y0 + 0.35 * es }
      printf "%dx%d+%d+%d\n", W, H, (X < 0 ? 0 : X), (Y < 0 ? 0 : Y) }' "$2"
}

# ---- render each face once per build, then crop and tile
frame_of() { # frame_of WHAT SCALE -> 1-based frame of all13.fap (x1x2: 2-7 x1, 8-13 x2; judge: 8-13 x1)
  local w=$1 s=$2 i
  [ "$w" = neutral ] && { echo 1; return; }
  case $s in 1|2) ;; *) echo "figure.sh: SCALE 1 or 2, not '$s'" >&2; return 1 ;; esac
  [ "$layout" = judge ] && [ "$s" = 2 ] && { echo "figure.sh: FAP_LAYOUT=judge holds no x2 frames ('$w:2')" >&2; return 1; }
  for i in "${!emotions[@]}"; do
    if [ "${emotions[$i]}" = "$w" ]; then
      if [ "$layout" = judge ]; then echo $((8 + i)); else echo $((2 + i + (s - 1) * 6)); fi
      return
    fi
  done
  echo "figure.sh: unknown WHAT '$w'" >&2; return 1
}
read -r -a ropts <<<"${RENDER_OPTS:-}"
read -r -a labels <<<"${LABELS:-}"
font=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf # fonts-dejavu-core (scripts/install-deps.sh)
rows=()
for row in "${items[@]}"; do
  IFS=, read -r -a group <<<"$row"
  groups=()
  for it in "${group[@]}"; do
    IFS=: read -r f what scale <<<"$it"; scale=${scale:-1}
    fr=$(frame_of "$what" "$scale") || exit 2; g=$(box "$region" "${pts[$f]}")
    cells=()
    cols=(); [ "${NEUTRAL:-0}" = 1 ] && cols+=(n)   # NEUTRAL=1: the neutral (frame 1, the first build) first
    for j in "${!bins[@]}"; do cols+=("$j"); done
    for j in "${cols[@]}"; do
      b=$j; t=$fr; [ "$j" = n ] && b=0 && t=1
      d=$work/r/$b/$f
      [ -d "$d" ] || "${bins[$b]}" render --face "${img[$f]}" --landmarks "${pts[$f]}" --fap "$work/all13.fap" -o "$d" "${ropts[@]}" >/dev/null
      p=$d/$(printf %06d "$t").png; c=$work/c.${#groups[@]}.$j.png
      if [ "$region" = all ]; then cp "$p" "$c"; else convert "$p" -crop "$g" +repage "$c"; fi
      [ "$cell_h" = 0 ] || convert "$c" "${filt[@]}" -resize "x$cell_h" "$c"
      if [ ${#labels[@]} -gt 0 ]; then # LABELS: each cell says what it is
        if [ "$j" = n ]; then txt="$f: neutral"
        else txt="$f $what$([ "$scale" = 1 ] || echo " x$scale"): ${labels[$j]:-build $j}"; fi
        ps=$(( $(identify -format %h "$c") / 16 )); [ "$ps" -ge 9 ] || ps=9; [ "$ps" -le 15 ] || ps=15
        convert "$c" -font "$font" -pointsize "$ps" -fill white -undercolor '#000000a0' -gravity northwest \
          -annotate +3+2 " $txt " "$c"
      fi
      cells+=("$c")
    done
    convert "${cells[@]}" -bordercolor white -border 2 +append "$work/g.${#groups[@]}.png"
    groups+=("$work/g.${#groups[@]}.png")
  done
  n=${#rows[@]}
  convert "${groups[@]}" -bordercolor '#202020' -border 1 +append "$work/row.$n.png"
  rows+=("$work/row.$n.png")
done
convert "${rows[@]}" -bordercolor "#202020" -border 1 -append +repage -define png:color-type=2 "PNG24:$out"
[ -z "${KEEP:-}" ] || echo "figure.sh: work folder $work" >&2
echo "figure.sh: $out ($(identify -format '%wx%h' "$out"), ${#items[@]} rows x ${#bins[@]} builds)" >&2
