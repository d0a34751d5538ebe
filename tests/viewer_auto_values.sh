#!/usr/bin/env bash
# The automatic wavelength and phase, taken over through the window system (xdotool under Xvfb):
# the panel shows the values in use while automatic; unticking "automatic wavelength" and then
# "automatic phase rad" starts each from the value in use, so the picture does not change; Ctrl+S
# saves the scene with those numbers. test_viewer.cpp compares the screenshots and the numbers.
# Usage: viewer_auto_values.sh INTERFERO_BIN OUT_DIR
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
rm -rf "$2"; mkdir -p "$2"; out="$(cd "$2" && pwd)"
cat >"$out/input.txt" <<SCRIPT
mode pcvr
wait 3
locate automatic_wavelength $out/wavelength_at.txt
locate automatic_phase $out/phase_at.txt
grab $out/auto_panel.png
wait 1
screenshot $out/before.png
wait-edits 2
wait 2
screenshot $out/after.png
save $out/scene.json
quit
SCRIPT
cat >"$out/driver.sh" <<'DRIVER'
read wx wy <"$out/wavelength_at.txt"
read px py <"$out/phase_at.txt"
xdotool mousemove --window "$wid" "$wx" "$wy" click 1
await "wavelength: taken over"
xdotool mousemove --window "$wid" "$px" "$py" click 1
await "phase_rad: taken over"
DRIVER
cd "$out"
out="$out" "$here/xvfb_viewer.sh" "$bin" "$out" "$out/driver.sh"
