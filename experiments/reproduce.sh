#!/bin/sh
# The README's first command: installs what is missing, builds, and runs the
# paper's reproduction with quick settings: its three tables
# (experiments/paper/paper.json), its filter-selection claim
# (filter_selection.json) and the filters on real pedestrian tracks
# (pedestrians.json).
#   experiments/reproduce.sh        quick: 50 trials per configuration, 20 runs per
#                                   filter and scenario (10 held-apart tuning runs per q),
#                                   every 4th pedestrian window
#   FULL=1 experiments/reproduce.sh 100 trials (the paper gives no count), 100 runs (20 tuning runs), every window
# Extra arguments go to the paper's run (e.g. --jobs 1).
set -eu
cd "$(dirname "$0")/.."
sh experiments/setup.sh --target foresight
OUT="${OUT:-results}"
if [ "${FULL:-0}" = 1 ]; then
  TRIALS="${TRIALS:-100}" RUNS=100 TUNE=20 STRIDE=1
else
  TRIALS="${TRIALS:-50}" RUNS=20 TUNE=10 STRIDE=4
fi
build/foresight run experiments/paper/paper.json --out "$OUT/paper" --trials "$TRIALS" --force "$@"
build/foresight run experiments/paper/filter_selection.json --out "$OUT/filter_selection" \
  --trials "$RUNS" --set "/tune_runs=$TUNE" --force
build/foresight run experiments/paper/pedestrians.json --out "$OUT/pedestrians" \
  --set "/stride=$STRIDE" --force
