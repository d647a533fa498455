#!/bin/sh
# Installs what foresight needs on Debian 12 (when run as root), then
# configures and builds a Release tree in build/. Used by
# experiments/reproduce.sh and tests/run.sh (which adds the test-only
# packages of tests/packages.txt through FORESIGHT_EXTRA_PACKAGES); safe to
# run again.
set -eu
cd "$(dirname "$0")/.."

PACKAGES="build-essential cmake pkg-config git ca-certificates \
libeigen3-dev nlohmann-json3-dev libboost-dev libboost-program-options-dev \
libsqlite3-dev libgtest-dev libgmock-dev libbenchmark-dev \
libompl-dev libfcl-dev libboost-serialization-dev libboost-filesystem-dev \
libboost-system-dev libode-dev \
libyaml-cpp-dev libpng-dev libcairo2-dev libcmark-gfm-dev libcmark-gfm-extensions-dev libssl-dev \
pybind11-dev python3-dev python3-numpy python3-pandas ${FORESIGHT_EXTRA_PACKAGES:-}"

missing=""
for p in $PACKAGES; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
if [ -n "$missing" ]; then
  if [ "$(id -u)" = 0 ]; then
    echo "setup: installing (a few minutes on a new machine):$missing" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q
    # shellcheck disable=SC2086
    apt-get install -y -q --no-install-recommends $missing
  else
    echo "setup: missing packages; run as root:" >&2
    echo "  apt-get install -y$missing" >&2
    exit 1
  fi
fi

BUILD_DIR="${BUILD_DIR:-build}"
JOBS="${JOBS:-$(nproc)}"
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release ${CMAKE_ARGS:-} >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS" "$@"
