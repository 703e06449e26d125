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
# an unsaved change, then quit: the app asks
xdotool key Home
disc_move -0.5 0.5
sleep 0.2
xdotool key space
wait_for playing 1
wait_ge frame 5
xdotool key space
wait_for playing 0
wait_for unsaved 1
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
