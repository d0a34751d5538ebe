#!/usr/bin/env bash
# The viewer answers real X input: under Xvfb, xdotool drags the mouse across the window; the
# script's screenshot after the drag must differ from the one before (the camera orbited).
# Usage: viewer_input.sh INTERFERO_BIN OUT_DIR
set -euo pipefail
bin="$1"; out="$2"
rm -rf "$out"; mkdir -p "$out"
cat >"$out/input.txt" <<SCRIPT
wait 2
screenshot $out/before.png
wait-drag
wait 2
screenshot $out/after.png
quit
SCRIPT
cat >"$out/driver.sh" <<'DRIVER'
xdotool mousemove --window "$wid" 200 300 mousedown 1
for x in 220 240 260 280 300; do xdotool mousemove --window "$wid" $x 310; sleep 0.05; done
xdotool mouseup 1
DRIVER
"$(dirname "$0")/xvfb_viewer.sh" "$bin" "$out" "$out/driver.sh"
[ -f "$out/after.png" ] || { echo "error: no screenshot after the drag" >&2; cat "$out/log" >&2; exit 1; }
if cmp -s "$out/before.png" "$out/after.png"; then
  echo "error: the image did not change after a mouse drag over the window" >&2
  exit 1
fi
echo "the drag orbited the camera: before.png and after.png differ"
