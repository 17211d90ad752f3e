// oracle.hpp: the earliest point at which an ideal observer could tell each behavior apart.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/sim/behaviors.hpp"

namespace augur::sim {

/// The symbols an encoder emits on an ideal lap (exact track, turns in place, the closing leg
/// and the end stop), each with the percent of the lap executed at the corner that caused it
/// (100 for the closing turn and the stop), or where it was emitted for leg progress symbols.
struct IdealSymbols {
  std::vector<int> symbols;
  std::vector<double> percent;
};

/// Drives `shape` placed by `params` ideally (0.3 m/s legs at 10 Hz, in-place turns, a 0.6 m
/// closing leg, a 4 s stop) through a fresh encoder of `spec` (a track encoder).
IdealSymbols ideal_symbols(const BehaviorShape& shape, const PathParams& params, const EncoderSpec& spec);

/// For each behavior, its oracle percent: the earliest percent executed at which its ideal
/// symbols, over every variant (headings, scales 0.5-1.5, both directions, and every start
/// vertex when `random_start_vertex`), are a prefix of no other behavior's ideal symbols. The
/// worst variant counts. nullopt when some variant's whole sequence is a prefix of another's.
/// Handed behavior sets (`both_directions` false) are driven only as listed.
std::map<std::string, std::optional<double>> oracle_percent(const std::vector<BehaviorShape>& shapes,
                                                            const EncoderSpec& spec, bool random_start_vertex,
                                                            bool both_directions = true);

}  // namespace augur::sim
