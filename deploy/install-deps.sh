#!/usr/bin/env bash
# Installs every Debian package servotune needs to build, test and run. Idempotent: packages already
# present are left alone, and apt-get update runs only when something is missing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  libeigen3-dev libsuitesparse-dev coinor-libipopt-dev
  cyclonedds-dev cyclonedds-tools
  libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev libsqlite3-dev
  liblapack-dev liblapacke-dev octave octave-control
  python3 python3-numpy python3-scipy python3-cvxopt python3-matplotlib
  # Measurement files (issue 17): MATLAB .mat through libmatio (v7.3 via its HDF5); the tests
  # write .mat files with scipy (v5) and h5py (v7.3).
  libmatio-dev python3-h5py
  # Report pages: headless Chromium renders --png and runs the browser tests.
  chromium
)
# Node and npm install the report's plotting library from the npm registry at build time
# (clients/report/package-lock.json) and run the browser tests: Debian's, unless a node with npm is
# already installed (NodeSource's nodejs carries its own npm and conflicts with Debian's).
if ! command -v node > /dev/null 2>&1 || ! command -v npm > /dev/null 2>&1; then
  PACKAGES+=(nodejs npm)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
