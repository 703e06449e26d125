#!/bin/bash
# Scripted review session, the judge's verdict per pane: open the review mode on a tracked,
# traced sequence with trained models, play to the end, step back to frame $FRAME, open the
# extracted pane; wait until the original, synthesized and extracted panes' verdicts are of that
# frame (rv_judge_<pane> = "label p frame"), screenshot, write them to $OUT/review-judge.txt;
# then the live face: its pane's verdict; quit.
# Env: EMOFAP CORPUS OUT SHOTS STATUS SEQ MODELS RATER FRAME.
. "$(dirname "$0")/lib.sh"
export EMOFAP_GUI_FIXED_DT=1 EMOFAP_GUI_SCREENSHOT_DIR="$SHOTS" EMOFAP_GUI_STATUS="$STATUS"
start "$CORPUS" --seq "$SEQ" --mode review --rater "$RATER" --models "$MODELS"
wait_for mode review
wait_for rv_valid 1 30
n=$(st n_frames)
xdotool key space
wait_for rv_playing 1
wait_for rv_playing 0 30
wait_for frame "$n"
for i in $(seq $((n - 1)) -1 "$FRAME"); do
    xdotool key Left
    wait_for frame "$i"
done
xdotool key e
wait_for rv_ext 1
# wait_tag PANE FRAME: until the pane's verdict is of that frame
wait_tag() {
    local t=$(( 60 * 50 * SLOW ))
    for _ in $(seq "$t"); do [ "$(st "rv_judge_$1" | awk '{ print $3 }')" = "$2" ] && return 0; sleep 0.02; done
    fail "timeout waiting for the $1 pane's verdict of frame $2"
}
wait_tag orig "$FRAME"
wait_tag syn "$FRAME"
wait_tag ext "$FRAME"
sleep 0.2
shot review-judge
for p in orig syn ext; do echo "$p $(st "rv_judge_$p")"; done > "$OUT/review-judge.txt"
xdotool key e
wait_for rv_ext 0
xdotool key l
wait_for rv_live 1
wait_ge rv_renders 2
disc_move() { # the cursor at (E, A) of the live disc
    read -r cx cy r <<< "$(st rv_disc)"
    xdotool mousemove --window "$WID" $(awk -v c="$cx" -v d="$cy" -v r="$r" -v e="$1" -v a="$2" 'BEGIN { printf "%d %d", c + e * r, d - a * r }')
}
disc_move 0.8 0.45
n=$(st rv_live_pushes)
wait_ge rv_live_pushes $((n + 20))
wait_for rv_live_pending 0
wait_ge rv_judge_count 4
for _ in $(seq $((60 * 20 * SLOW))); do [ "$(st rv_judge_live | awk '{ print $1 }')" != none ] && break; sleep 0.05; done
[ "$(st rv_judge_live | awk '{ print $1 }')" != none ] || fail "no verdict on the live pane"
shot review-judge-live
echo "live $(st rv_judge_live)" >> "$OUT/review-judge.txt"
xdotool key l
wait_for rv_live 0
xdotool key ctrl+q
wait_exit 30
[ "$EXIT" = 0 ] || fail "exit $EXIT"
