#!/bin/bash
# Landmark correction: open a tracked sequence in landmarks mode, the worst-first queue's first
# frame, drag a point by a known screen offset and save, undo and save, toggle an occlusion and
# save, then drag again, kill -9 after the autosave, restart and save the restored edit;
# propagate forward from it up to the hand-corrected frame 6 (made so by the test).
# Env: EMOFAP CORPUS OUT SHOTS STATUS, SEQ (tracked sequence), PT (point to drag), DX DY
# (screen pixels), WORST (frame whose .fit quality is lowest). M marks a neutral frame and
# unmarks it. Copies of the saved .pts after
# each step go to $STATUS.<step>.pts for the test to check.
. "$(dirname "$0")/lib.sh"
export EMOFAP_GUI_FIXED_DT=1 EMOFAP_GUI_SCREENSHOT_DIR="$SHOTS" EMOFAP_GUI_STATUS="$STATUS"
LM="$CORPUS/seq/$SEQ/landmarks"
# screen position of point $1 of frame file $2 (lm_view = ox oy scale)
pt_screen() {
    awk -v i="$1" -v v="$(st lm_view)" 'BEGIN { split(v, p, " ") }
        /^[{}]/ || /:/ { next } { if (n++ == i) { printf "%d %d", p[1] + $1 * p[3] + 0.5, p[2] + $2 * p[3] + 0.5; exit } }' "$2"
}
drag() { # drag point $1 of frame file $2 by DX DY in 4 steps
    read -r x y <<< "$(pt_screen "$1" "$2")"
    xdotool mousemove --window "$WID" "$x" "$y"; sleep 0.15
    xdotool mousedown 1; sleep 0.15
    for k in 1 2 3 4; do
        xdotool mousemove --window "$WID" $((x + DX * k / 4)) $((y + DY * k / 4)); sleep 0.1
    done
    sleep 0.15; xdotool mouseup 1; sleep 0.15
}
start "$CORPUS" --seq "$SEQ" --mode landmarks --rater lm --autosave 0.5
wait_for mode landmarks
wait_for lm_loaded 1
wait_ge lm_queue_first 1
[ "$(st lm_queue_first)" = "$WORST" ] || fail "queue starts at frame $(st lm_queue_first), expected $WORST"
xdotool key n
wait_for frame "$WORST"
shot lm-worst

# back to frame 1 for the drag
for _ in $(seq $(( WORST - 1 ))); do xdotool key Left; done
wait_for frame 1
sleep 0.3
drag "$PT" "$LM/000001.pts"
wait_for lm_drag -1
wait_ge lm_dirty 1
shot lm-dragged
xdotool key ctrl+s
wait_for unsaved 0
cp "$LM/000001.pts" "$STATUS.moved.pts"
xdotool key ctrl+z
wait_ge lm_dirty 1
xdotool key ctrl+s
wait_for unsaved 0
cp "$LM/000001.pts" "$STATUS.undone.pts"
# occlusion: select point 30 (nose tip) by a click, O, save
read -r x y <<< "$(pt_screen 30 "$LM/000001.pts")"
xdotool mousemove --window "$WID" "$x" "$y"; sleep 0.15; xdotool click 1; sleep 0.2
wait_for lm_sel 30
xdotool key o
wait_ge lm_dirty 1
shot lm-occluded
xdotool key ctrl+s
wait_for unsaved 0
# a second drag on frame 2, autosaved, then kill -9
xdotool key Right
wait_for frame 2
sleep 0.3
drag "$PT" "$LM/000002.pts"
wait_ge lm_dirty 1
wait_for lm_autosaved 1
cp "$CORPUS/.emofap/landmarks/$SEQ/000002.pts" "$STATUS.autosaved.pts" || fail "no autosave"
kill -9 "$PID"
wait "$PID" 2>/dev/null
start "$CORPUS" --seq "$SEQ" --mode landmarks --rater lm --autosave 0.5
wait_for lm_loaded 1
wait_ge lm_dirty 1
shot lm-restored
xdotool key ctrl+s
wait_for unsaved 0
# propagate forward from the corrected frame 2: frames 3.. until the hand-corrected frame 6
xdotool key Right
wait_for frame 2
xdotool key p
wait_ge lm_prop_n 1
wait_for lm_prop 0
[ "$(st lm_prop_n)" = 3 ] || fail "propagated $(st lm_prop_n) frames, expected 3 (stop before frame 6)"
shot lm-propagated
# the propagated frames' qualities replace frame 5's 0.01; undo brings the queue back, redo again
q_after=$(st lm_queue_first)
[ "$q_after" != "$WORST" ] || fail "the queue still starts at frame $WORST after propagating over it"
xdotool key ctrl+z
wait_for lm_queue_first "$WORST"
xdotool key ctrl+y
wait_for lm_queue_first "$q_after"
xdotool key ctrl+s
wait_for unsaved 0
# M marks the displayed frame as the neutral (meta.txt neutral=N, FAPs recomputed), M unmarks
NF=$(st frame)
xdotool key m
wait_for lm_neutral_mark "$NF"
wait_for lm_neutral_used "$NF"
wait_for lm_fap_failed 0
grep -qx "neutral=$NF" "$CORPUS/seq/$SEQ/meta.txt" || fail "meta.txt has no neutral=$NF: $(cat "$CORPUS/seq/$SEQ/meta.txt")"
shot lm-neutral
xdotool key m
wait_for lm_neutral_mark 0
grep -q "^neutral=" "$CORPUS/seq/$SEQ/meta.txt" && fail "M on the marked frame left the mark"
xdotool key F1
wait_for help 1
shot lm-help
xdotool key Escape
wait_for help 0
# a drag undone leaves nothing unsaved
F=$(printf %06d "$(st frame)")
cp "$LM/$F.pts" "$STATUS.before-all.pts"
drag "$PT" "$LM/$F.pts"
wait_ge lm_dirty 1
xdotool key ctrl+z
wait_for lm_dirty 0
wait_for unsaved 0
# save all and quit in a session without a trace (before: 'a trace needs at least one row')
drag "$PT" "$LM/$F.pts"
wait_ge lm_dirty 1
xdotool key ctrl+q
wait_for modal quit
xdotool key s
wait_exit 20
[ "$EXIT" = 0 ] || fail "save all and quit: exit code $EXIT"
cp "$LM/$F.pts" "$STATUS.saved-all.pts"
echo "landmarks session ok"
