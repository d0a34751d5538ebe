#!/usr/bin/env bash
# Real X input for the viewer's tools (driven by xdotool under Xvfb): a left drag orbits, Ctrl+click
# places a wavelength control point, a right drag pans. The viewer's script waits for the three
# inputs, then saves the scene; test_viewer.cpp checks what was saved.
# Usage: viewer_tools_input.sh INTERFERO_BIN OUT_DIR
set -euo pipefail
bin="$1"; out="$2"
rm -rf "$out"; mkdir -p "$out"
cat >"$out/input.txt" <<SCRIPT
mode pcvr-mw
wait 2
screenshot $out/before.png
wait-input 3
wait 2
screenshot $out/after.png
save $out/saved.json
quit
SCRIPT
cat >"$out/driver.sh" <<'DRIVER'
# orbit (left drag)
xdotool mousemove --window "$wid" 150 300 mousedown 1
for x in 170 190 210 230; do xdotool mousemove --window "$wid" $x 310; sleep 0.05; done
xdotool mouseup 1
sleep 0.3
# a wavelength control point (Ctrl+click) at (200, 360): normalised (0.25, 0.5)
xdotool mousemove --window "$wid" 200 360
xdotool keydown ctrl click 1 keyup ctrl
sleep 0.3
# pan (right drag) 80 pixels to the right
xdotool mousemove --window "$wid" 100 500 mousedown 3
for x in 120 140 160 180; do xdotool mousemove --window "$wid" $x 500; sleep 0.05; done
xdotool mouseup 3
DRIVER
"$(dirname "$0")/xvfb_viewer.sh" "$bin" "$out" "$out/driver.sh"
[ -f "$out/saved.json" ] || { echo "error: the viewer saved no scene" >&2; cat "$out/log" >&2; exit 1; }
