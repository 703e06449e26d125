# Helpers for the annotator's GUI test drivers (sourced). The app writes its state to
# $STATUS (EMOFAP_GUI_STATUS) and screenshots to $SHOTS (EMOFAP_GUI_SCREENSHOT_DIR) on F12.
set -u
st() { sed -n "s/^$1=//p" "$STATUS" 2>/dev/null; }
fail() { echo "GUI DRIVER FAILED: $*" >&2; [ -f "$STATUS" ] && cat "$STATUS" >&2; [ -n "${PID:-}" ] && kill -9 "$PID" 2>/dev/null; exit 1; }
# wait_for KEY VALUE [seconds]: until the status file says KEY=VALUE
wait_for() {
    local t=$(( ${3:-20} * 50 ))
    for _ in $(seq "$t"); do [ "$(st "$1")" = "$2" ] && return 0; sleep 0.02; done
    fail "timeout waiting for $1=$2"
}
# wait_ge KEY N [seconds]: until KEY >= N
wait_ge() {
    local t=$(( ${3:-20} * 50 ))
    for _ in $(seq "$t"); do v=$(st "$1"); [ -n "$v" ] && awk -v v="$v" -v n="$2" 'BEGIN { exit !(v >= n) }' && return 0; sleep 0.02; done
    fail "timeout waiting for $1>=$2"
}
# shot NAME: F12, wait for the app to write it, move it to $OUT/gui-NAME.png
shot() {
    local n; n=$(st shots); n=${n:-0}
    xdotool key F12
    wait_ge shots $((n + 1))
    local f; f=$(ls "$SHOTS"/"$(printf %03d $((n + 1)))"-*.png 2>/dev/null | head -1)
    [ -n "$f" ] || fail "screenshot $((n + 1)) missing"
    mv "$f" "$OUT/gui-$1.png"
}
# Under ASan (make asan): the project's suppressions plus the GUI runtime's own (lsan-gui.supp).
if [ -n "${LSAN_OPTIONS:-}" ] || [ -n "${ASAN_OPTIONS:-}" ]; then
    _supp="$STATUS.lsan.supp"
    here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
    cat "$here/../lsan.supp" "$here/lsan-gui.supp" > "$_supp" 2>/dev/null
    export LSAN_OPTIONS="suppressions=$_supp:print_suppressions=0"
fi
# start ARGS...: runs emofap gui in the background, waits for its window, focuses it
start() {
    rm -f "$STATUS"
    "$EMOFAP" gui "$@" 2>>"$OUT/gui-stderr.txt" &
    PID=$!
    WID=$(timeout 30 xdotool search --sync --onlyvisible --pid "$PID" | head -1)
    [ -n "$WID" ] || fail "no window"
    xdotool windowfocus --sync "$WID" 2>/dev/null || true
    wait_ge shots 0 30
}
# disc_move E A: puts the mouse at (E, A) on the disc
disc_move() {
    xdotool mousemove --window "$WID" $(awk -v c="$(st disc_cx)" -v d="$(st disc_cy)" -v r="$(st disc_r)" -v e="$1" -v a="$2" \
        'BEGIN { printf "%d %d", c + e * r, d - a * r }')
}
# wait_exit [seconds]: the app exits by itself; its exit code in EXIT
wait_exit() {
    local t=$(( ${1:-20} * 10 ))
    for _ in $(seq "$t"); do kill -0 "$PID" 2>/dev/null || { wait "$PID"; EXIT=$?; return 0; }; sleep 0.1; done
    fail "the app did not exit"
}
# wait_rec E A [seconds]: until the recorded value at the current frame is (E, A) +- 0.02
wait_rec() {
    local t=$(( ${3:-20} * 50 ))
    for _ in $(seq "$t"); do
        v=$(st rec)
        [ "$v" != none ] && [ -n "$v" ] && awk -v v="$v" -v e="$1" -v a="$2" \
            'BEGIN { split(v, p, " "); d1 = p[1] - e; d2 = p[2] - a; exit !(d1 * d1 + d2 * d2 < 0.0008) }' && return 0
        sleep 0.02
    done
    fail "timeout waiting for rec=($1, $2)"
}
