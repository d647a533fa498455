#!/bin/sh
# The ablation suite in CI: every experiments/ablations/*.json (baseline.json
# aside) runs with its `ci` profile, then `foresight baseline check` compares
# the runs' deterministic metrics with experiments/ablations/baseline.json.
#   sh experiments/ablations/ci.sh [FORESIGHT [OUT]]   (default build/foresight, results/ablations-ci)
#   UPDATE=1 sh experiments/ablations/ci.sh ...        rewrites baseline.json from the runs instead
#   JOBS=N                                             worker threads per run (default 2)
set -eu
bin="${1:-build/foresight}"
out="${2:-results/ablations-ci}"
case "$bin" in /*) ;; *) bin="$PWD/$bin" ;; esac
case "$out" in /*) ;; *) out="$PWD/$out" ;; esac
# From the repository's root, so that the results (and the baseline) name the files relatively.
cd "$(dirname "$0")/../.."
here=experiments/ablations
jobs="${JOBS:-2}"
dirs=""
start=$(date +%s)
for f in "$here"/*.json; do
  name=$(basename "$f" .json)
  [ "$name" = baseline ] && continue
  t0=$(date +%s)
  "$bin" run "$f" --profile ci --jobs "$jobs" --quiet --force --out "$out/$name" >/dev/null
  echo "ablations: $name $(($(date +%s) - t0)) s"
  dirs="$dirs $out/$name"
done
echo "ablations: every run in $(($(date +%s) - start)) s"
if [ "${UPDATE:-0}" = 1 ]; then
  # shellcheck disable=SC2086
  "$bin" baseline update "$here/baseline.json" $dirs
else
  # shellcheck disable=SC2086
  "$bin" baseline check "$here/baseline.json" $dirs
fi
