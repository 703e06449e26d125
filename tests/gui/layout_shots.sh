#!/bin/bash
# Layout check (issue 21 item 7): every mode and its help at the window size SIZE (WxH, e.g.
# 1024x768 or 1280x800), one screenshot each: $OUT/gui-layout-<size>-<mode>.png and
# -<mode>-help.png, to be looked at (docs/annotator.md "Layout"). The driver fails when a mode
# does not come up or its help does not open.
# Env: EMOFAP CORPUS OUT SHOTS STATUS SEQ MODELS SIZE.
. "$(dirname "$0")/lib.sh"
export EMOFAP_GUI_FIXED_DT=1 EMOFAP_GUI_SCREENSHOT_DIR="$SHOTS" EMOFAP_GUI_STATUS="$STATUS"
mkdir -p "$SHOTS"
start "$CORPUS" --seq "$SEQ" --mode browse --rater layout --models "$MODELS" --size "$SIZE"
wait_for mode browse
for m in browse:F2 trace:F3 agree:F4 landmarks:F5 review:F6; do
    name=${m%%:*}
    xdotool key "${m##*:}"
    wait_for mode "$name"
    sleep 1.5
    shot "layout-$SIZE-$name"
    xdotool key F1
    wait_for help 1
    sleep 0.3
    shot "layout-$SIZE-$name-help"
    xdotool key Escape
    wait_for help 0
done
xdotool key ctrl+q
sleep 0.5
[ "$(st modal)" = quit ] && xdotool key d
wait_exit 20
echo "layout $SIZE ok"
