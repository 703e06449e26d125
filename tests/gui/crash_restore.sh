#!/bin/bash
# kill -9 in the middle of a session, then a restart offers the autosaved work; restore,
# save; then quitting with unsaved changes asks. Env: EMOFAP CORPUS OUT SHOTS STATUS.
. "$(dirname "$0")/lib.sh"
export EMOFAP_GUI_FIXED_DT=1 EMOFAP_GUI_SCREENSHOT_DIR="$SHOTS" EMOFAP_GUI_STATUS="$STATUS"
start "$CORPUS" --seq S2 --rater carol --autosave 0.5
wait_for mode trace
wait_ge disc_r 1
disc_move 0.5 0.5
sleep 0.2
xdotool key space
wait_for playing 1
wait_ge frame 30
xdotool key space
wait_for playing 0
wait_for journaled 1
kill -9 "$PID"
wait "$PID" 2>/dev/null
start "$CORPUS" --rater carol --autosave 0.5
wait_for modal restore
shot restore-offer
xdotool key Return
wait_for modal none
wait_for seq S2
wait_ge recorded 30
shot restored
xdotool key ctrl+s
wait_for unsaved 0
# slow down to 0.1x; a second take over the first frames
for _ in 1 2 3 4 5 6 7 8 9 10; do xdotool key minus; done
wait_for speed 0.1
xdotool key Home
wait_for frame 1
disc_move -0.5 0.5
sleep 0.2
xdotool key space
wait_for playing 1
wait_ge frame 3
xdotool key space
wait_for playing 0
wait_for unsaved 1
# re-trace the range 50..55 at (-0.5, -0.5); undo it, redo it
xdotool key Home
wait_for frame 1
xdotool key Page_Down Page_Down Page_Down Page_Down Page_Down
wait_for frame 51
xdotool key Left
wait_for frame 50
xdotool key bracketleft
for _ in 1 2 3 4 5; do xdotool key Right; done
wait_for frame 55
xdotool key bracketright
wait_for range "50 55"
disc_move -0.5 -0.5
sleep 0.2
xdotool key r
wait_for countdown 1
wait_for frame 50
wait_for playing 1
shot retrace
wait_for playing 0
wait_for frame 55
wait_rec -0.5 -0.5
xdotool key ctrl+z
wait_for rec none
xdotool key ctrl+y
wait_rec -0.5 -0.5
# zoom the video with the wheel, reset with 0; '?' opens the help
xdotool mousemove --window "$WID" 300 250
xdotool click 4 click 4
wait_ge zoom 1.3
shot zoomed
xdotool key 0
wait_for zoom 1.000
xdotool key question
wait_for help 1
xdotool key Escape
wait_for help 0
# quit with unsaved changes: the app asks
xdotool key ctrl+q
wait_for modal quit
shot quit-asks
xdotool key Escape
wait_for modal none
kill -0 "$PID" || fail "Cancel quit the app"
xdotool key ctrl+q
wait_for modal quit
xdotool key s
wait_exit 20
[ "$EXIT" = 0 ] || fail "exit code $EXIT"
echo "crash restore ok"
