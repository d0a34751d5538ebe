#!/usr/bin/env bash
# The SDK, end to end: install this build to a fresh prefix, scaffold a mode in an outside folder,
# build it and the two SDK examples against the prefix only, and run their lavapipe tests (each
# renders through INTERFERO_PLUGIN_PATH with the validation layer on).
# usage: sdk_check.sh BUILD_DIR SOURCE_DIR SCRATCH
set -euo pipefail
build="$1" src="$2" scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"
start=$(date +%s)
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
# Nothing from any src/ folder may be installed. Match only the paths inside the prefix: the prefix's
# own path (a clone in /src or ~/src/interfero) must not count.
leaked=$(cd "$scratch/prefix" && find . -path '*src*')
if [ -n "$leaked" ]; then echo "FAIL: src/ leaked into the SDK: $(echo "$leaked" | head -3 | tr '\n' ' ')" >&2; exit 1; fi
test -f "$scratch/prefix/include/interfero-mode-sdk/interfero/plugin/mode_abi.h"
# A mode's include root (INTERFERO_MODE_INCLUDE_DIR) holds the plugin SDK and nothing else.
extra=$(cd "$scratch/prefix/include/interfero-mode-sdk" && find . -type f ! -path './interfero/plugin/*')
if [ -n "$extra" ]; then echo "FAIL: the mode SDK's include root holds more: $(echo "$extra" | head -3 | tr '\n' ' ')" >&2; exit 1; fi
# The installed binary renders the built-in interference modes (their shared GLSL is installed too).
"$scratch/prefix/bin/interfero" --validate render --mode pcvr --mode dicvr-mw --wavelength-point 4,4,2 --size 32x24 \
  --out "$scratch/installed-out" >"$scratch/installed.log" 2>&1 || { cat "$scratch/installed.log"; exit 1; }
# The installed Python module imports from its site folder alone (not the build tree) and renders
# with the installed modes and shaders.
site=$(cd "$scratch/prefix" && find . -path '*dist-packages/interfero/__init__.py' | head -1)
test -n "$site" || { echo "FAIL: the Python module was not installed" >&2; exit 1; }
(cd "$scratch" && PYTHONPATH="$scratch/prefix/$(dirname "$(dirname "$site")")" /usr/bin/python3 -c '
import numpy as np, interfero, sys
assert interfero.__file__.startswith(sys.argv[1]), interfero.__file__
out = interfero.render(np.ones((8, 8, 8), np.float32), modes=["pcvr"], size=(16, 12))
assert out["pcvr"]["rgba"].shape == (12, 16, 4)
' "$scratch/prefix") >"$scratch/python.log" 2>&1 || { cat "$scratch/python.log"; exit 1; }
"$src/tools/new-mode" sdk-probe "$scratch/outside" 2>/dev/null
for dir in "$scratch/outside/sdk-probe" "$src/examples/modes/mip" "$src/examples/modes/gradient" "$src/examples/modes/xray"; do
  name=$(basename "$dir")
  cmake -S "$dir" -B "$scratch/build-$name" -G Ninja -DCMAKE_PREFIX_PATH="$scratch/prefix" >"$scratch/$name.log" 2>&1 ||
    { cat "$scratch/$name.log"; exit 1; }
  cmake --build "$scratch/build-$name" >>"$scratch/$name.log" 2>&1 || { cat "$scratch/$name.log"; exit 1; }
  ctest --test-dir "$scratch/build-$name" --output-on-failure >>"$scratch/$name.log" 2>&1 || { cat "$scratch/$name.log"; exit 1; }
  test -f "$scratch/build-$name/test-out/$name.exr"  # the mode rendered its image
done
# A program of its own links the installed engine library.
test -f "$scratch/prefix/lib/libinterfero_engine.a"
cmake -S "$src/tests/sdk_host" -B "$scratch/build-host" -G Ninja -DCMAKE_PREFIX_PATH="$scratch/prefix" >"$scratch/host.log" 2>&1 ||
  { cat "$scratch/host.log"; exit 1; }
cmake --build "$scratch/build-host" >>"$scratch/host.log" 2>&1 || { cat "$scratch/host.log"; exit 1; }
"$scratch/build-host/sdk_host" >>"$scratch/host.log" 2>&1 || { cat "$scratch/host.log"; exit 1; }
echo "SDK check: install, the Python module from the prefix, scaffold, four out-of-tree modes built and rendered, a host linked to the engine, in $(( $(date +%s) - start )) s"
