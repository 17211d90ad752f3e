// random_draws.hpp (private): seeded draws that give the same numbers on every platform
// (std::mt19937_64 with hand-written transforms; std distributions differ between libraries).
#pragma once

#include <cmath>
#include <random>

namespace augur::detail {

/// A uniform double in [0, 1) from 53 random bits.
inline double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

/// Index k drawn with probability weights[k] (weights sum to 1).
template <typename Weights>
int draw(const Weights& weights, int size, std::mt19937_64& rng) {
  const double u = uniform01(rng);
  double cumulative = 0.0;
  int last_positive = 0;
  for (int k = 0; k < size; ++k) {
    if (weights(k) <= 0.0) continue;
    last_positive = k;
    cumulative += weights(k);
    if (u < cumulative) return k;
  }
  return last_positive;  // rounding left u above the total
}

/// A standard normal draw by the Box-Muller transform (one of the pair; the other is dropped so
/// that each call consumes exactly two uniforms).
inline double standard_normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]: log(u1) is finite
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace augur::detail
