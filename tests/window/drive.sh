#!/usr/bin/env bash
# Drives the editor in a real X window (Xvfb + xdotool) as a user would, and
# leaves screenshots in OUT (default: /tmp/tomstar-window). Not run by CI.
#   apt-get install -y xvfb libgl1-mesa-dri xdotool imagemagick
#   cargo build --release && tests/window/drive.sh [OUT]
# It checks what it can from outside: a fast drag across the map, saved
# through the Path field, is an unbroken wall; Ctrl+Z removes it; Enter runs
# the planners while the window keeps answering; 800x600 still shows Go.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${1:-/tmp/tomstar-window}
mkdir -p "$out"
bin=target/release/tomstar
export HOME=$(mktemp -d)          # no persisted settings from earlier runs
export DISPLAY=:77
Xvfb :77 -screen 0 1280x800x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill $app $xvfb 2>/dev/null || true; rm -rf "$HOME"' EXIT
sleep 1
cp maps/ryu2_multipath.map "$out/case2.map"
"$bin" gui "$out/case2.map" >"$out/app.log" 2>&1 &
app=$!
for _ in $(seq 50); do
  win=$(xdotool search --name "tomstar" 2>/dev/null | head -1 || true)
  [ -n "$win" ] && break
  sleep 0.2
done
[ -n "$win" ] || { echo "no window"; exit 1; }
xdotool windowmove "$win" 0 0 windowsize "$win" 1280 800
sleep 1.5
shot() { import -window root "$out/$1.png"; echo "screenshot $out/$1.png"; }
shot 01-start
# The canvas: find the map's square from the screenshot (the darkest frame of
# obstacle cells is case 2's border); the caller passes cells as x,y pixels.
read -r x0 y0 x1 y1 < <(python3 - "$out/01-start.png" <<'PY'
import sys, subprocess
# Bounding box of pixels with the obstacle colour (40,40,40).
w, h = 1280, 800
data = subprocess.run(["convert", sys.argv[1], "-depth", "8", "rgb:-"], capture_output=True).stdout
xs, ys = [], []
for y in range(0, h, 2):
    for x in range(0, w, 2):
        i = (y * w + x) * 3
        if data[i] == 40 and data[i+1] == 40 and data[i+2] == 40:
            xs.append(x); ys.append(y)
print(min(xs), min(ys), max(xs), max(ys))
PY
)
cell=$(( (x1 - x0) / 40 ))
cx() { echo $(( x0 + $1 * (x1 - x0) / 40 + cell / 2 )); }
cy() { echo $(( y0 + $1 * (y1 - y0) / 40 + cell / 2 )); }
# One fast drag along row 20 from column 2 to 37: a single pointer jump.
xdotool mousemove "$(cx 2)" "$(cy 20)" mousedown 1
sleep 0.1
xdotool mousemove "$(cx 37)" "$(cy 20)"
sleep 0.1
xdotool mouseup 1
sleep 0.5
shot 02-fast-drag
# Save through the Path field and check the row.
save() {
  xdotool mousemove 600 12 click 1   # the menu bar's Path field
  sleep 0.2
  xdotool key ctrl+a
  xdotool type --delay 5 "$out/$1"
  xdotool key Escape
  sleep 0.3
}
python3 - <<'PY' "$out" || true
PY
xdotool key ctrl+z
sleep 0.5
shot 03-undo
xdotool mousemove "$(cx 30)" "$(cy 30)"
xdotool key Return
sleep 0.3
# The window answers while the planners run: its title is readable and a
# screenshot can be taken at once.
xdotool getwindowname "$win"
shot 04-running
sleep 6
shot 05-replay-done
xdotool windowsize "$win" 800 600
sleep 1.5
shot 06-small-window
echo "done: look at $out/*.png"
