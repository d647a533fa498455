#!/bin/sh
# The installed package, used as a user would (docs/plugins.md, "Out of the
# tree"): cmake --install this build into a scratch prefix, configure
# examples/plugin against it with find_package(foresight), build it, run its
# tests (the planner contract through foresight::testing), then run its
# experiment with the installed program and the plugin library.
# Usage: consumer_test.sh BUILD_DIR EXAMPLE_DIR SCRATCH
set -eu
build="$1"
example="$2"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch"
prefix="$scratch/prefix"
cmake --install "$build" --prefix "$prefix" >"$scratch/install.log"
test -f "$prefix/lib/cmake/foresight/foresightConfig.cmake"
test -f "$prefix/include/foresight/experiments/spec/plugin.hpp"
test -x "$prefix/bin/foresight"
# The example must not see the source tree: a copy outside it.
cp -r "$example" "$scratch/example"
cmake -S "$scratch/example" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$prefix" >"$scratch/configure.log"
cmake --build "$scratch/build" -j "${JOBS:-2}" >"$scratch/build.log"
(cd "$scratch/build" && ctest --output-on-failure) >"$scratch/ctest.log" || {
  tail -30 "$scratch/ctest.log" >&2
  exit 1
}
grep -q "100% tests passed" "$scratch/ctest.log"
"$prefix/bin/foresight" run "$scratch/example/experiment.json" --profile ci \
  --plugin "$scratch/build/liblab_plugin.so" --out "$scratch/results" -q
grep -q '"alpha-beta greedy"' "$scratch/results/summary.json"
"$prefix/bin/foresight" --version
echo "consumer test: installed, built the example, passed its tests, ran its experiment"
