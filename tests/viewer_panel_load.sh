#!/usr/bin/env bash
# The panel's Scene file section, clicked through the window system (xdotool under Xvfb): "save"
# writes the scene to the field's default file, "load" loads that very file. The load runs after
# the panel's frame (it presents progress frames of its own); run from inside the frame, it aborted
# in Dear ImGui ("Forgot to call Render()", exit 134). The viewer's cwd is OUT_DIR, so the field's
# default, out/view/scene.json, lands there. Esc ends the viewer.
# Usage: viewer_panel_load.sh INTERFERO_BIN OUT_DIR
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# (absolute: the viewer runs in OUT_DIR)
bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
rm -rf "$2"; mkdir -p "$2"; out="$(cd "$2" && pwd)"
cat >"$out/input.txt" <<SCRIPT
open Scene file
wait 3
locate save $out/save_at.txt
locate load $out/load_at.txt
screenshot $out/before.png
SCRIPT
cat >"$out/driver.sh" <<'DRIVER'
read sx sy <"$out/save_at.txt"
read lx ly <"$out/load_at.txt"
xdotool mousemove --window "$wid" "$sx" "$sy" click 1
await "saved the scene"
xdotool mousemove --window "$wid" "$lx" "$ly" click 1
await "loaded the scene"
# (held for a few frames: a key shorter than a frame was once missed)
xdotool keydown Escape; sleep 0.5; xdotool keyup Escape
DRIVER
cd "$out"
out="$out" "$here/xvfb_viewer.sh" "$bin" "$out" "$out/driver.sh"
grep -q "loaded the scene out/view/scene.json" "$out/log" || { echo "error: the panel's load did not load the scene it saved" >&2; cat "$out/log" >&2; exit 1; }
echo "the panel saved the scene and loaded it again"
