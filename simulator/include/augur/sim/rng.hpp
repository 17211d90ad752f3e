// rng.hpp: deterministic, independent random streams derived from one seed.
#pragma once

#include <cstdint>
#include <random>

namespace augur::sim {

/// SplitMix64 (Steele, Lea & Flood 2014): mixes a seed and a stream number into a new seed, so
/// each component (laser noise, gyro, placement, ...) draws from its own stream and adding draws
/// to one never changes another.
inline std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// The engine used everywhere in the simulator. Distributions are libstdc++'s, so a seed gives
/// the same numbers on every run with the same standard library.
using Rng = std::mt19937_64;

}  // namespace augur::sim
