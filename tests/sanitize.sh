#!/bin/sh
# The sanitizer and fuzz stage of CI (docs/reliability.md): one clang tree
# (build-san) with AddressSanitizer + UndefinedBehaviorSanitizer on every
# target and libFuzzer coverage on the library code; runs every test there
# (no reports, no leaks), then each fuzz target for FUZZ_SECONDS (20) seconds
# from its corpus. Needs clang and libclang-rt-14-dev (tests/packages.txt;
# tests/run.sh installs them). No benchmarks in this tree.
set -eu
cd "$(dirname "$0")/.."
ROOT="$(pwd)"
BUILD_DIR="${BUILD_DIR:-build-san}"
JOBS="${JOBS:-$(nproc)}"
FUZZ_SECONDS="${FUZZ_SECONDS:-20}"
if ! command -v clang++ >/dev/null; then
  echo "sanitize: clang++ missing; run as root: apt-get install -y clang libclang-rt-14-dev" >&2
  exit 1
fi
cmake -S . -B "$BUILD_DIR" -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
  -DFORESIGHT_FUZZ=ON -DFORESIGHT_BENCHMARKS=OFF -DFORESIGHT_WERROR=ON ${CMAKE_ARGS:-} >/dev/null
cmake --build "$BUILD_DIR" -j "$JOBS"

# Any report fails: sanitizers stop at the first error; leaks are checked at exit.
ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
LSAN_OPTIONS="suppressions=$ROOT/tests/lsan.supp:print_suppressions=0"
export ASAN_OPTIONS UBSAN_OPTIONS LSAN_OPTIONS
(cd "$BUILD_DIR" && ctest --output-on-failure -j "$JOBS")

# Short fuzz runs; new inputs go to a scratch corpus, the checked-in one is read only.
# A fixed -seed makes the mutations the same on every run: only how far a run
# gets in its time differs between machines. FUZZ_SEED=0 draws a new seed.
for target in experiment movingai_map scenario ros_map measurements merge report; do
  work="$BUILD_DIR/fuzz-corpus/$target"
  max_len=4096
  case $target in merge | report) max_len=32768 ;; esac  # their seeds: a database, a summary and an episode
  mkdir -p "$work"
  echo "fuzz: $target for ${FUZZ_SECONDS}s" >&2
  "$BUILD_DIR/fuzz/fuzz_$target" -seed="${FUZZ_SEED:-1}" -max_total_time="$FUZZ_SECONDS" -rss_limit_mb=2048 -timeout=30 \
    -max_len="$max_len" -print_final_stats=1 -artifact_prefix="$BUILD_DIR/fuzz-$target-" \
    "$work" "tests/fuzz/corpus/$target" 2>"$BUILD_DIR/fuzz-$target.log" || {
    tail -40 "$BUILD_DIR/fuzz-$target.log" >&2
    exit 1
  }
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$BUILD_DIR/fuzz-$target.log" >&2 || true
done
