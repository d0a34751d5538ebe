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
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
xvfb-run -a -s "-screen 0 1280x800x24" bash -c '
  "$0" --validate --log-level debug view --window 800 --script "$1/input.txt" >"$1/log" 2>&1 & pid=$!
  for i in $(seq 1 600); do [ -f "$1/before.png" ] && break; sleep 0.1; done
  [ -f "$1/before.png" ] || { echo "error: the viewer wrote no first screenshot" >&2; cat "$1/log" >&2; kill $pid; exit 1; }
  wid=$(xdotool search --sync --name "Interfero" | head -1)
  xdotool mousemove --window "$wid" 200 300 mousedown 1
  for x in 220 240 260 280 300; do xdotool mousemove --window "$wid" $x 310; sleep 0.05; done
  xdotool mouseup 1
  wait $pid
' "$bin" "$out"
[ -f "$out/after.png" ] || { echo "error: no screenshot after the drag" >&2; cat "$out/log" >&2; exit 1; }
if cmp -s "$out/before.png" "$out/after.png"; then
  echo "error: the image did not change after a mouse drag over the window" >&2
  exit 1
fi
echo "the drag orbited the camera: before.png and after.png differ"
