#!/usr/bin/env bash
# Runs the viewer under Xvfb on OUT_DIR/input.txt (its script), waits for the script's first
# screenshot OUT_DIR/before.png, then runs DRIVER (a bash file of xdotool commands; $wid is the
# viewer's window, `await TEXT` waits until the viewer logs TEXT) and waits for the viewer to
# finish. The viewer's log is OUT_DIR/log.
# Usage: xvfb_viewer.sh INTERFERO_BIN OUT_DIR DRIVER
set -euo pipefail
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
# (-n: each run starts its search for a free display from its own number, so runs started together
# by ctest -j do not race for the same one; -f: our own authority file, so xvfb-run has no temporary
# folder whose removal can fail and turn into its exit code 5)
xvfb-run -a -n $((100 + $$ % 20000)) -f "$2/Xauthority" -e "$2/xvfb.log" -s "-screen 0 1280x800x24" bash -c '
  "$0" --validate --log-level debug view --window 800 --script "$1/input.txt" >"$1/log" 2>&1 & pid=$!
  for i in $(seq 1 600); do [ -f "$1/before.png" ] && break; sleep 0.1; done
  [ -f "$1/before.png" ] || { echo "error: the viewer wrote no first screenshot" >&2; cat "$1/log" >&2; kill $pid; exit 1; }
  wid=$(xdotool search --sync --name "Interfero" | head -1)
  # (for the driver: until the viewer logs TEXT, or ends; at most 60 s)
  viewer_log="$1/log"
  await() { for i in $(seq 1 600); do grep -q "$1" "$viewer_log" && return 0; kill -0 $pid 2>/dev/null || return 0; sleep 0.1; done; }
  source "$2"
  wait $pid
' "$1" "$2" "$3"
