#!/bin/sh
# An estimator added in the tree exactly as docs/plugins.md ("An estimator,
# step by step") says: its own files (the example's alpha_beta.hpp/.cpp into
# estimators/), one registration line in estimators::register_plugins
# (estimators/simple.cpp, with its include), and its own test in
# tests/estimators/. No other file is edited. On a copy of the source tree,
# it configures, builds test_estimators and checks that the new estimator
# passes the estimator contract (picked up from the registry) and its test.
# To keep it short, the copy's tests/estimators/ keeps only the contract
# suite and its helper besides the new test (the full folder costs ~10
# CPU-minutes more to build).
# Usage: in_tree_test.sh SOURCE_DIR EXAMPLE_DIR SCRATCH
set -eu
src="$1"
example="$2"
scratch="$3"
rm -rf "$scratch"
mkdir -p "$scratch/tree"
tree="$scratch/tree"
# The tracked and new files of the tree (no build directories).
if git -C "$src" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  (cd "$src" && git ls-files -z --cached --others --exclude-standard | xargs -0 tar -cf - 2>/dev/null) |
    (cd "$tree" && tar -xf -)
else
  (cd "$src" && tar --exclude='./build*' -cf - .) | (cd "$tree" && tar -xf -)
fi
test -f "$tree/estimators/simple.cpp"

# 1. The class, in its own files.
cp "$example/alpha_beta.hpp" "$example/alpha_beta.cpp" "$tree/estimators/"
# 3. The registration line (and its include) in estimators::register_plugins.
sed -i 's|^#include "estimators/simple.hpp"$|&\n#include "estimators/alpha_beta.hpp"|' "$tree/estimators/simple.cpp"
sed -i 's|^  register_filters(r);$|&\n  r.add("alpha_beta", "alpha-beta tracker bank", {param::number("alpha", 0.5, 0.01, 1.0, "position gain"), param::number("beta", 0.1, 0.001, 1.0, "velocity gain")}, [](const Params\& q) { return std::make_unique<lab::AlphaBeta>(q.number("alpha"), q.number("beta")); });|' \
  "$tree/estimators/simple.cpp"
grep -q 'estimators/alpha_beta.hpp' "$tree/estimators/simple.cpp"
grep -q 'r.add("alpha_beta"' "$tree/estimators/simple.cpp"
# 4. Its own test: a known answer (a noiseless constant-velocity target).
cat >"$tree/tests/estimators/alpha_beta_test.cpp" <<'CPP'
#include <gtest/gtest.h>

#include <vector>

#include "tests/estimators/estimator_plugins.hpp"

namespace foresight::estimators {
namespace {

TEST(AlphaBetaInTree, ConvergesOnAConstantVelocityTarget) {
  testing::EstimatorPlugins plugins;
  auto est = plugins.make(json{{"type", "alpha_beta"}});
  est->reset({100, 100, 1, 1.0, 0.3});
  const Vec2 p0(3.0, 4.0), v(0.4, -0.25);
  for (int t = 0; t <= 200; ++t) est->step(t, std::vector<Measurement>{{0, p0 + v * t}}, nullptr);
  Forecast f;
  est->forecast(5, f);
  ASSERT_TRUE(f.valid(0));
  EXPECT_NEAR(f.mean(5, 0).x(), p0.x() + v.x() * 205, 1e-6);
}

}  // namespace
}  // namespace foresight::estimators
CPP

# The folder's other tests are left out of the copy (see the header).
find "$tree/tests/estimators" -name '*_test.cpp' ! -name contract_test.cpp ! -name alpha_beta_test.cpp -delete

# Only the two new files, the test and simple.cpp differ from the source tree.
changed=$(cd "$tree" && for f in $(find estimators tests/estimators -type f); do
  cmp -s "$f" "$src/$f" 2>/dev/null || echo "$f"; done | sort | tr '\n' ' ')
test "$changed" = "estimators/alpha_beta.cpp estimators/alpha_beta.hpp estimators/simple.cpp tests/estimators/alpha_beta_test.cpp " || {
  echo "in-tree test: unexpected files changed: $changed" >&2
  exit 1
}

launcher=""
command -v ccache >/dev/null 2>&1 && launcher="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache"
cmake -S "$tree" -B "$scratch/build" -DCMAKE_BUILD_TYPE=Release -DFORESIGHT_PYTHON=OFF $launcher \
  >"$scratch/configure.log"
cmake --build "$scratch/build" -j "${JOBS:-2}" --target test_estimators >"$scratch/build.log" 2>&1 || {
  tail -30 "$scratch/build.log" >&2
  exit 1
}
bin="$scratch/build/tests/estimators/test_estimators"
"$bin" --gtest_list_tests | grep -q "/alpha_beta"
"$bin" --gtest_filter='*EstimatorContract*/alpha_beta:AlphaBetaInTree.*' >"$scratch/test.log" 2>&1 || {
  tail -30 "$scratch/test.log" >&2
  exit 1
}
n=$(grep -c '^\[       OK \]' "$scratch/test.log")
test "$n" -ge 10
echo "in-tree test: alpha_beta added with its files, one registration line and its test; $n tests passed"
