#!/usr/bin/env bash
# The viewer's keys through the window system (xdotool under Xvfb): one action a press, however
# long the key is held. F12 held 2.5 s, Ctrl+S held 120 ms, a short Tab and a Tab held 1.5 s, then
# Esc. The viewer's cwd is OUT_DIR (F12 and Ctrl+S write to out/view/ there); test_viewer.cpp
# counts what was written and what was toggled.
# Usage: viewer_keys.sh INTERFERO_BIN OUT_DIR
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
# (absolute: the viewer runs in OUT_DIR)
bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
rm -rf "$2"; mkdir -p "$2"; out="$(cd "$2" && pwd)"
cat >"$out/input.txt" <<SCRIPT
wait 2
screenshot $out/before.png
SCRIPT
cat >"$out/driver.sh" <<'DRIVER'
# (keys go to the window under the pointer: there is no window manager)
xdotool mousemove --window "$wid" 100 100
xdotool keydown F12; sleep 2.5; xdotool keyup F12
await "notice: screenshot out/view"
xdotool keydown ctrl keydown s; sleep 0.12; xdotool keyup s keyup ctrl
await "notice: saved to"
xdotool key Tab
await "keys: Tab: the panel hidden"
xdotool keydown Tab; sleep 1.5; xdotool keyup Tab
await "keys: Tab: the panel shown"
# (what a held key would still do arrives before Esc is pressed)
sleep 1
xdotool keydown Escape; sleep 0.3; xdotool keyup Escape
DRIVER
cd "$out"
out="$out" "$here/xvfb_viewer.sh" "$bin" "$out" "$out/driver.sh"
