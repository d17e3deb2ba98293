#!/usr/bin/env bash
# The README's first command: install the Debian packages, build, start servotuned on its defaults
# (loopback DDS from deploy/cyclonedds-loopback.xml, job store ./servotune-jobs.sqlite in the working
# directory), send the bundled examples through the bus with the CLI -- the 2x2 analysis, peak
# filters for the 6-DOF scan stage, directional notches for the flexible beam, resonant filters for
# the dual-stage HDD (a thinned grid of three cases), the multirate feedforward of M Table 2.1 --
# run 20 ILC trials of the suspended beam and the Table 2.1 feedforwards on the simulated machine
# against the server, print the reports, and stop the server.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build}
EXAMPLES=$ROOT/deploy/examples

bash "$ROOT/deploy/install-deps.sh"
cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" \
  --target servotune servotuned servotune-worker servotune-sim servotune_plugin_analysis \
  servotune_plugin_peak_filter servotune_plugin_mode_shape servotune_plugin_resonant_filter \
  servotune_plugin_ilc servotune_plugin_multirate_ff

"$BUILD_DIR/bin/servotuned" 2> servotuned.log &
SERVER_PID=$!
trap 'kill -TERM $SERVER_PID 2> /dev/null; wait $SERVER_PID 2> /dev/null || true' EXIT

"$BUILD_DIR/bin/servotune" status --timeout-s 20
for plugin in analysis peak_filter mode_shape resonant_filter; do
  echo "=== servotune design $plugin --server ($EXAMPLES/${plugin}_request.json)"
  "$BUILD_DIR/bin/servotune" design "$plugin" --server --wait --timeout-s 300 \
    --request "$EXAMPLES/${plugin}_request.json" --out "${plugin}_result.json"
done
echo "=== servotune-sim ilc --server ($EXAMPLES/suspended_beam.json, 20 trials)"
"$BUILD_DIR/bin/servotune-sim" ilc --server --plant-file "$EXAMPLES/suspended_beam.json" \
  --trials 20 --structure full --out ilc_run.json
echo "=== servotune design multirate_ff --server ($EXAMPLES/multirate_ff_table21.json, M Table 2.1)"
"$BUILD_DIR/bin/servotune" design multirate_ff --server --wait --timeout-s 300 \
  --request "$EXAMPLES/multirate_ff_table21.json" --out multirate_ff_result.json
echo "=== servotune-sim multirate-ff --server ($EXAMPLES/multirate_ff_table21.json, with and without feedback)"
"$BUILD_DIR/bin/servotune-sim" multirate-ff --server --request "$EXAMPLES/multirate_ff_table21.json" \
  --out multirate_ff_run.json
echo "results: $(pwd)/{analysis,peak_filter,mode_shape,resonant_filter,multirate_ff}_result.json," \
  "$(pwd)/{ilc,multirate_ff}_run.json;" \
  "server log: $(pwd)/servotuned.log"
