#!/usr/bin/env bash
# Esc pressed while the viewer loads (as closing the window: Xvfb has no window manager to send
# WM_DELETE_WINDOW): a 48 MiB NRRD read in 16 MiB pieces slowed to 600 ms each
# (INTERFERO_TEST_READ_PIECE_DELAY_MS), so the read takes about 2 s; Esc at 0.7 s must end the viewer
# within a piece. Prints "exit CODE after SECONDS s" (from the key to the viewer's end).
# Usage: viewer_close_loading.sh INTERFERO_BIN OUT_DIR
set -euo pipefail
bin="$(cd "$(dirname "$1")" && pwd)/$(basename "$1")"
rm -rf "$2"; mkdir -p "$2"; out="$(cd "$2" && pwd)"
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-$(mktemp -d)}"
{ printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 384 384 341\nencoding: raw\n\n'; head -c $((384 * 384 * 341)) /dev/urandom; } >"$out/big.nrrd"
xvfb-run -a -n $((100 + $$ % 20000)) -f "$out/Xauthority" -e "$out/xvfb.log" -s "-screen 0 1280x800x24" bash -c '
  INTERFERO_TEST_READ_PIECE_DELAY_MS=600 "$0" --validate --log-level debug view --window 640 --volume "$1/big.nrrd" >"$1/log" 2>&1 & pid=$!
  wid=$(xdotool search --sync --name "Interfero" | head -1)
  sleep 0.7
  xdotool mousemove --window "$wid" 100 100
  t0=$(date +%s.%N)
  xdotool keydown Escape; sleep 0.1; xdotool keyup Escape
  # (a viewer that ignores the key is ended after 10 s: the test then fails on the time)
  ( sleep 10; kill $pid 2>/dev/null ) & watchdog=$!
  set +e; wait $pid; code=$?; set -e
  t1=$(date +%s.%N)
  kill $watchdog 2>/dev/null || true
  echo "exit $code after $(awk "BEGIN { print $t1 - $t0 }") s"
' "$bin" "$out"
