#!/bin/sh
# The README's second command: installs what is missing, builds everything
# (library, program, tests, benchmarks) and runs every test with ctest.
set -eu
cd "$(dirname "$0")/.."
# Test-only packages, one per line ('#' starts a comment).
FORESIGHT_EXTRA_PACKAGES="$(sed 's/#.*//' tests/packages.txt | tr '\n' ' ')"
export FORESIGHT_EXTRA_PACKAGES
sh experiments/setup.sh
cd "${BUILD_DIR:-build}"
exec ctest --output-on-failure -j "${JOBS:-$(nproc)}" "$@"
