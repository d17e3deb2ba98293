#!/usr/bin/env bash
# Captures what the CLI and servotune-sim print for the bundled examples (deploy/examples) and the
# scan stage's infeasible request: stdout, stderr and the exit code of each command, into
# tests/cli/fixtures/<case>.{stdout,stderr,exit}. cli_examples_test.cc runs the same commands
# on the current build and compares (timings masked).
#
# The fixtures in the tree were captured from main at 7171508 (before this branch moved every
# result's verdict and report into DesignOutcome; with two include fixes main needed to build), so
# the test holds the new clients to what the old ones printed. Re-capture only on
# purpose, from a checkout of the commit to compare with (its examples and its build):
#   bash tests/cli/capture_fixtures.sh <build dir>
# Run from anywhere; the commands run in the source root with relative example paths.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=$(cd "${1:-$ROOT/build}" && pwd)
OUT=$ROOT/tests/cli/fixtures
CLI=$BUILD/bin/servotune
SIM=$BUILD/bin/servotune-sim
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cd "$ROOT"

run() {  # run <case> <command...>
  local name=$1
  shift
  "$@" > "$OUT/$name.stdout" 2> "$OUT/$name.stderr"
  echo $? > "$OUT/$name.exit"
  echo "$name: exit $(cat "$OUT/$name.exit")"
}

for plugin in analysis peak_filter mode_shape resonant_filter loop_shaping; do
  run "design_$plugin" "$CLI" design "$plugin" --local \
    --request "deploy/examples/${plugin}_request.json" --out "$TMP/$plugin.json"
done
for example in table21 two_inertia; do
  run "design_multirate_ff_$example" "$CLI" design multirate_ff --local \
    --request "deploy/examples/multirate_ff_$example.json" --out "$TMP/multirate_ff_$example.json"
done
run analyze "$CLI" analyze --plant deploy/examples/plant_2x2.json \
  --controller deploy/examples/controller_2x2.json --out "$TMP/analyze.json"
run analyze_mass_420hz "$CLI" analyze --plant deploy/examples/mass_420hz_plant.json \
  --controller deploy/examples/mass_420hz_controller.json --out "$TMP/analyze_mass_420hz.json"
run sim_ilc_suspended_beam "$SIM" ilc --plant-file deploy/examples/suspended_beam.json \
  --trials 20 --structure full --local --out "$TMP/ilc_run.json"
run sim_multirate_ff_table21 "$SIM" multirate-ff --local \
  --request deploy/examples/multirate_ff_table21.json --out "$TMP/multirate_ff_run.json"
# Exit 3: the scan stage with margins no peak filter meets (generated into the build tree by the
# peak_filter_fixture target, clients/sim/make_scan_stage.py).
run design_peak_filter_infeasible "$CLI" design peak_filter --local \
  --request "$BUILD/tests/peak_filter/data/peak_filter_request_infeasible.json" \
  --out "$TMP/infeasible.json"
