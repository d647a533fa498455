#!/bin/sh
# The README's first command: installs what is missing, builds, and runs the
# paper's reproduction with quick settings, printing its three tables.
#   experiments/reproduce.sh            quick: 50 trials per configuration
#   TRIALS=100 experiments/reproduce.sh the paper's 100 trials
set -eu
cd "$(dirname "$0")/.."
sh experiments/setup.sh --target foresight
OUT="${OUT:-results/paper}"
TRIALS="${TRIALS:-50}"
exec build/foresight run experiments/paper/paper.json --out "$OUT" --trials "$TRIALS" --force "$@"
