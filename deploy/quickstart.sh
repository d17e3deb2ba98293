#!/usr/bin/env bash
# The README's first command: install the Debian packages, build, start servotuned on its defaults
# (loopback DDS from deploy/cyclonedds-loopback.xml, job store ./servotune-jobs.sqlite in the working
# directory), send the bundled examples through the bus with the CLI -- the 2x2 analysis, peak
# filters for the 6-DOF scan stage, directional notches for the flexible beam, resonant filters for
# the dual-stage HDD (a thinned grid of three cases), H-infinity loop-shaping of the 3-DOF stage --
# run 20 ILC trials of the suspended beam against the server, print the reports, and stop the
# server.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
EXAMPLES=$ROOT/deploy/examples

bash "$ROOT/deploy/install-deps.sh"
cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" \
  --target servotune servotuned servotune-worker servotune-sim servotune_plugin_analysis \
  servotune_plugin_peak_filter servotune_plugin_mode_shape servotune_plugin_resonant_filter \
  servotune_plugin_ilc servotune_plugin_loop_shaping

"$BUILD_DIR/bin/servotuned" 2> servotuned.log &
SERVER_PID=$!
trap 'kill -TERM $SERVER_PID 2> /dev/null; wait $SERVER_PID 2> /dev/null || true' EXIT

"$BUILD_DIR/bin/servotune" status --timeout-s 20
for plugin in analysis peak_filter mode_shape resonant_filter loop_shaping; do
  echo "=== servotune design $plugin --server ($EXAMPLES/${plugin}_request.json)"
  "$BUILD_DIR/bin/servotune" design "$plugin" --server --wait --timeout-s 300 \
    --request "$EXAMPLES/${plugin}_request.json" --out "${plugin}_result.json"
done
echo "=== servotune-sim ilc --server ($EXAMPLES/suspended_beam.json, 20 trials)"
"$BUILD_DIR/bin/servotune-sim" ilc --server --plant-file "$EXAMPLES/suspended_beam.json" \
  --trials 20 --structure full --out ilc_run.json
echo "results: $(pwd)/{analysis,peak_filter,mode_shape,resonant_filter,loop_shaping}_result.json, $(pwd)/ilc_run.json;" \
  "server log: $(pwd)/servotuned.log"
