#!/bin/bash
# Adapt + re-track in the landmarks mode: open a tracked sequence whose landmarks hold frames
# corrected by hand (.flags), press A, wait until the chunked re-track has finished, save, quit.
# Env: EMOFAP CORPUS OUT SHOTS STATUS, SEQ (the sequence), NOTHER (frames expected re-tracked).
. "$(dirname "$0")/lib.sh"
export EMOFAP_GUI_FIXED_DT=1 EMOFAP_GUI_SCREENSHOT_DIR="$SHOTS" EMOFAP_GUI_STATUS="$STATUS"
start "$CORPUS" --seq "$SEQ" --mode landmarks --rater lm --autosave 0.5
wait_for mode landmarks
wait_for lm_loaded 1
xdotool key a
wait_for lm_adapt 1
wait_ge lm_prop_n 1
shot lm-adapting
wait_for lm_adapt 0 120
[ "$(st lm_prop_n)" = "$NOTHER" ] || fail "re-tracked $(st lm_prop_n) frames, expected $NOTHER"
shot lm-adapted
xdotool key ctrl+s
wait_for unsaved 0 60
xdotool key ctrl+q
wait_exit 20
[ "$EXIT" = 0 ] || fail "exit code $EXIT"
echo "adapt session ok"
