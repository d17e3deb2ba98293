#!/usr/bin/env bash
# The README's first command: install the Debian packages, build, and analyse the bundled example
# (a 2x2 flexible stage and its diagonal controller) with the analysis plugin.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}

bash deploy/install-deps.sh
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" --target servotune servotune_plugin_analysis

"$BUILD_DIR/bin/servotune" analyze \
  --plant deploy/examples/plant_2x2.json \
  --controller deploy/examples/controller_2x2.json \
  --out analysis_result.json
echo "full result: $(pwd)/analysis_result.json"
