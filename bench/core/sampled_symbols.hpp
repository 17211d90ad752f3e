// sampled_symbols.hpp: the symbol sequences of augur::sample, without their states, as the core
// benchmarks feed them to the algorithms.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "augur/core/algorithms.hpp"

namespace augur::bench {

inline std::vector<Sequence> sample_symbols(const Hmm& hmm, int count, int length,
                                            std::uint64_t seed) {
  std::vector<Sequence> sequences;
  for (SampledSequence& sampled : sample(hmm, count, length, seed)) {
    sequences.push_back(std::move(sampled.symbols));
  }
  return sequences;
}

}  // namespace augur::bench
