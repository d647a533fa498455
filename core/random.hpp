// Seeded random streams (docs/architecture.md, "How a seed travels").
//
// There is no global generator. Every stream is derived from
// (experiment seed, configuration index, trial index, stream name) with
// SplitMix64 mixing, so a result depends neither on thread count nor on
// shard. The engine is boost::random::mt19937_64 and every distribution
// used with it comes from Boost.Random, whose algorithms (unlike the
// standard library's) are fixed, so the numbers are the same on every
// platform.
#pragma once

#include <cstdint>
#include <string_view>

#include <Eigen/Core>
#include <boost/random/mersenne_twister.hpp>

namespace foresight {

using Rng = boost::random::mt19937_64;

/// SplitMix64 finaliser (Steele, Lea & Flood, OOPSLA 2014): a bijective 64-bit mix.
constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// FNV-1a hash of a stream name.
constexpr std::uint64_t hash_name(std::string_view s) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

/// The seed of one named stream of one trial of one configuration.
constexpr std::uint64_t derive_seed(std::uint64_t experiment_seed, std::uint64_t config,
                                    std::uint64_t trial, std::string_view stream) {
  std::uint64_t h = splitmix64(experiment_seed);
  h = splitmix64(h ^ config);
  h = splitmix64(h ^ trial);
  return splitmix64(h ^ hash_name(stream));
}

inline Rng make_rng(std::uint64_t seed) { return Rng(seed); }

/// N draws of `dist` as a vector, v(0) drawn first. A constructor's
/// arguments are evaluated in an unspecified order (GCC takes
/// Vec2(d(rng), d(rng)) right to left, clang left to right), so writing the
/// draws as arguments would give each compiler other numbers from one seed.
template <int N, class Dist>
Eigen::Matrix<double, N, 1> draws(Dist& dist, Rng& rng) {
  Eigen::Matrix<double, N, 1> v;
  for (int k = 0; k < N; ++k) v(k) = dist(rng);
  return v;
}

}  // namespace foresight
