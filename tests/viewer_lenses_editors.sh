#!/usr/bin/env bash
# The panel through the window system (xdotool under Xvfb): "add a lens" clicked three times, then
# the slab's thickness slider dragged from its left end to its right. test_viewer.cpp
# checks where the lenses went and what they show (the saved scene), their labels on the image
# (the window's grab against the screenshot), and the frames the drag rendered (the log).
# Usage: viewer_lenses_editors.sh INTERFERO_BIN OUT_DIR
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
rm -rf "$2"; mkdir -p "$2"; out="$(cd "$2" && pwd)"
cat >"$out/input.txt" <<SCRIPT
mode pcvr
close Camera
wait 3
locate add_a_lens $out/add1.txt
screenshot $out/before.png
wait-edits 1
wait 2
locate add_a_lens $out/add2.txt
wait-edits 2
wait 2
locate add_a_lens $out/add3.txt
wait-edits 3
wait 3
save $out/lenses.json
screenshot $out/lenses.png
grab $out/lenses_window.png
close Mode
close Lenses
open Specimen slicer
slab 0 20
wait 3
locate thickness_left $out/from.txt
locate thickness_right $out/to.txt
wait-file $out/released
sleep 600
wait 3
screenshot $out/after_drag.png
quit
SCRIPT
cat >"$out/driver.sh" <<'DRIVER'
# (the button moves down as the lenses' rows appear above it: the script says where it is each time)
for k in 1 2 3; do
  for i in $(seq 1 300); do [ -f "$out/add$k.txt" ] && break; sleep 0.1; done
  read ax ay <"$out/add$k.txt"
  xdotool mousemove --window "$wid" "$ax" "$ay" click 1
  await "lens $k added"
done
await "window grabbed: $out/lenses_window.png"
# (the slab's thickness slider dragged: pressed at its left end, moved in 20 steps over about two
# seconds, released; then the script goes on)
for i in $(seq 1 300); do [ -f "$out/to.txt" ] && break; sleep 0.1; done
read fx fy <"$out/from.txt"
read tx ty <"$out/to.txt"
xdotool mousemove --window "$wid" "$fx" "$fy" mousedown 1
sleep 0.2
for i in $(seq 1 20); do
  xdotool mousemove --window "$wid" $((fx + (tx - fx) * i / 20)) "$fy"
  sleep 0.1
done
xdotool mouseup 1
touch "$out/released"
DRIVER
cd "$out"
out="$out" "$here/xvfb_viewer.sh" "$bin" "$out" "$out/driver.sh"
