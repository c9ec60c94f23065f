#!/usr/bin/env bash
# Drives the editor in a real X window (Xvfb + xdotool) as a user would and
# leaves screenshots in OUT (default /tmp/tomstar-window) to look at. CI does
# not run it (it needs an X server); run it after changing the editor:
#   apt-get install -y xvfb libgl1-mesa-dri xdotool imagemagick
#   cargo build --release && tests/window/drive.sh [OUT]
# Checked from outside the window: one fast drag paints an unbroken wall (the
# map is saved through the Path field and read back); Ctrl+Z and redo move the
# unsaved marker; Enter runs the planners while the window keeps answering.
set -euo pipefail
cd "$(dirname "$0")/../.."
out=$(realpath -m "${1:-/tmp/tomstar-window}")
mkdir -p "$out"
rm -f "$out"/*.png "$out/wall.map"
bin=$PWD/target/release/tomstar
home=$(mktemp -d)   # no settings persisted by earlier runs
export HOME=$home DISPLAY=:77
Xvfb :77 -screen 0 1280x800x24 >/dev/null 2>&1 &
xvfb=$!
app=
trap 'kill $app $xvfb 2>/dev/null || true; rm -rf "$home"' EXIT
sleep 1
cp maps/ryu2_multipath.map "$out/case2.map"
"$bin" gui "$out/case2.map" >"$out/app.log" 2>&1 &
app=$!
win=
for _ in $(seq 50); do
  win=$(xdotool search --name "tomstar" 2>/dev/null | head -1 || true)
  [ -n "$win" ] && break
  sleep 0.2
done
[ -n "$win" ] || { echo "FAIL: no window"; exit 1; }
xdotool windowmove "$win" 0 0 windowsize "$win" 1280 800
sleep 1.5
xdotool windowfocus --sync "$win"
fail() { echo "FAIL: $*"; exit 1; }
title() { timeout 2 xdotool getwindowname "$win" || echo "NO ANSWER"; }
shot() { import -window root "$out/$1.png"; echo "screenshot $out/$1.png"; }
shot 01-start
# The map's square on screen: the bounding box of case 2's obstacle colour.
# (Cropped to the canvas, right of the side panel and above the results.)
# Specks of text antialiased to that colour are opened away. Before a run
# the canvas shows one tile per planner ticked, side by side: then the box
# spans them all, and the first tile's half is measured again.
obstacles() { # WIDTH X0: the box of the obstacle colour in that strip of the canvas
  convert "$out/01-start.png" -crop "$1x590+$2+95" +repage \
    -fill black +opaque "rgb(40,40,40)" -fill white -opaque "rgb(40,40,40)" \
    -morphology Open Square:1 -trim \
    -format '%X %Y %w %h\n' info: | tr -d '+' | awk -v x="$2" '{print $1+x, $2+95, $1+x+$3, $2+95+$4}'
}
read -r x0 y0 x1 y1 < <(obstacles 1030 245)
if [ $((x1 - x0)) -gt $((3 * (y1 - y0) / 2)) ]; then
  read -r x0 y0 x1 y1 < <(obstacles $(((x0 + x1) / 2 - 245)) 245)
fi
# Case 2's obstacles span columns 4..39 and rows 6..35 of its 40x40 cells;
# the rows and columns are measured from the map's full square instead:
# the canvas fits the 40x40 map to the panel's height (a square).
read -r mx0 my0 < <(python3 -c "
x0,y0,x1,y1=$x0,$y0,$x1,$y1
# obstacles cover rows 6..35 and columns 4..39 (case 2), so one cell is:
cell=(y1-y0)/30.0
print(int(x1-40*cell), int(y0-6*cell))")
cell=$(python3 -c "print(($y1-$y0)/30.0)")
cx() { python3 -c "print(int($mx0+($1+0.5)*$cell))"; }
cy() { python3 -c "print(int($my0+($1+0.5)*$cell))"; }
# 1. One fast drag along row 20 from column 2 to 37: a single pointer jump.
xdotool mousemove "$(cx 2)" "$(cy 20)" mousedown 1
sleep 0.1
xdotool mousemove "$(cx 37)" "$(cy 20)"
sleep 0.1
xdotool mouseup 1
sleep 0.5
shot 02-fast-drag
case "$(title)" in "* "*) ;; *) fail "no unsaved marker after painting";; esac
# 2. Save through the Path field (Save as) and read the row back.
xdotool mousemove 340 12 click 1
sleep 0.5
xdotool key ctrl+a BackSpace
xdotool type --delay 5 "$out/wall.map"
sleep 0.3
xdotool key Escape
sleep 0.3
xdotool mousemove 527 12 click 1
sleep 0.8
[ -f "$out/wall.map" ] || fail "Save as wrote nothing"
python3 - "$out/wall.map" <<'PY' || fail "the wall has holes"
import sys
rows = [l.strip().split(",") for l in open(sys.argv[1]) if l.strip()]
row = rows[20]
holes = [c for c in range(2, 38) if row[c] == "0"]
print("row 20, columns 2..37: holes at", holes or "none")
sys.exit(1 if holes else 0)
PY
case "$(title)" in "wall.map"*) ;; *) fail "title after saving: $(title)";; esac
# 3. Ctrl+Z removes the stroke (unsaved again); redo returns to the saved map.
xdotool mousemove "$(cx 30)" "$(cy 38)"
xdotool key ctrl+z
sleep 0.4
shot 03-undo
case "$(title)" in "* wall.map"*) ;; *) fail "title after Ctrl+Z: $(title)";; esac
xdotool key ctrl+shift+z
sleep 0.4
case "$(title)" in "wall.map"*) ;; *) fail "title after redo: $(title)";; esac
xdotool key ctrl+z
sleep 0.3
# 4. Enter runs the planners; the window answers while they work and replay.
xdotool key Return
sleep 0.5
[ "$(title)" != "NO ANSWER" ] || fail "the window froze after Enter"
shot 04-replaying
sleep 5
[ "$(title)" != "NO ANSWER" ] || fail "the window froze"
shot 05-done
# 5. A small window: the run controls must still be there (look at it).
xdotool windowsize "$win" 800 600
sleep 1.5
shot 06-small-window
echo "PASS: look at $out/*.png"
