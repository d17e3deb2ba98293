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
  python3 python3-numpy python3-scipy python3-cvxopt python3-matplotlib
  octave octave-control
)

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
