#!/usr/bin/env bash
# The README's first command: install the Debian packages, build, start servotuned on its defaults
# (loopback DDS from deploy/cyclonedds-loopback.xml, job store ./servotune-jobs.sqlite in the working
# directory), send the bundled example analysis request through the bus with the CLI, print the
# result, and stop the server.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD_DIR=${BUILD_DIR:-$ROOT/build}

bash "$ROOT/deploy/install-deps.sh"
cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" \
  --target servotune servotuned servotune-worker servotune_plugin_analysis

"$BUILD_DIR/bin/servotuned" 2> servotuned.log &
SERVER_PID=$!
trap 'kill -TERM $SERVER_PID 2> /dev/null; wait $SERVER_PID 2> /dev/null || true' EXIT

"$BUILD_DIR/bin/servotune" status --timeout-s 20
"$BUILD_DIR/bin/servotune" design analysis --server --wait \
  --request "$ROOT/deploy/examples/analysis_request.json" --out analysis_result.json
echo "full result: $(pwd)/analysis_result.json; server log: $(pwd)/servotuned.log"
