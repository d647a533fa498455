#!/bin/sh
# Regenerates the README's pictures from a small experiment (docs/report.md):
#   docs/images/figure1.png  `foresight render`: A* and UKF-A* on one map (the paper's Figure 1)
#   docs/images/report.png   a headless-chromium screenshot of `foresight report`
# Usage, after building: sh docs/images/make.sh   (FORESIGHT=path/to/foresight to pick the program)
set -eu
cd "$(dirname "$0")/../.."
BIN=${FORESIGHT:-build/foresight}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$BIN" run experiments/examples/tiny.json --out "$TMP/tiny" --record 2 --jobs 1 -q >/dev/null
"$BIN" render "$TMP/tiny" --config 0 --trial 1 --methods 'A*,UKF-A*' --out docs/images/figure1.png
"$BIN" report "$TMP/tiny" >/dev/null
chromium --headless --no-sandbox --disable-gpu --disable-background-networking --no-first-run \
  --hide-scrollbars --user-data-dir="$TMP/profile" --window-size=1280,860 \
  --screenshot="$TMP/report.png" "file://$TMP/tiny/report.html#ep=1&selftest=14" 2>/dev/null
mv "$TMP/report.png" docs/images/report.png
echo "wrote docs/images/figure1.png docs/images/report.png"
