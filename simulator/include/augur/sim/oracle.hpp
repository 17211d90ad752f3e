// oracle.hpp: the earliest point at which an ideal observer could tell each behavior apart.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/sim/behaviors.hpp"
#include "augur/sim/config.hpp"

namespace augur::sim {

/// The symbols an encoder emits on an ideal lap (exact track, turns in place, the closing leg
/// and the end stop), each with the percent of the lap executed at the corner that caused it
/// (100 for the closing turn and the stop), or where it was emitted for leg progress symbols.
struct IdealSymbols {
  std::vector<int> symbols;
  std::vector<double> percent;
};

/// How the ideal laps are driven and which variants there are, read from the experiment's config.
struct OracleSetup {
  double speed = 0.3;        ///< m/s on the legs (RobotParams::max_speed)
  double closing_leg = 0.6;  ///< m (ExperimentParams::closing_leg)
  double end_stop = 4.0;     ///< s standing at the end (ExperimentParams::end_pause)
  double scale_min = 0.5, scale_max = 1.5;
  bool random_start_vertex = false;  ///< every start vertex (the hard setting)
  bool both_directions = true;       ///< mirror images too (a mirror-invariant behavior set)
};
OracleSetup oracle_setup(const SimConfig& config, const BehaviorLibrary& library);

/// Drives `shape` placed by `params` ideally (legs at setup.speed sampled at 10 Hz, in-place
/// turns, the closing leg, the end stop) through a fresh encoder of `spec` (a track encoder).
IdealSymbols ideal_symbols(const BehaviorShape& shape, const PathParams& params, const EncoderSpec& spec,
                           const OracleSetup& setup = {});

/// For each behavior, its oracle percent: the earliest percent executed at which its ideal
/// symbols, over every variant (four headings, the smallest, middle and largest scale, both
/// directions unless the set is handed, and every start vertex with random_start_vertex), are a
/// prefix of no other behavior's ideal symbols. The worst variant counts. nullopt when some
/// variant's whole sequence is a prefix of another's.
std::map<std::string, std::optional<double>> oracle_percent(const std::vector<BehaviorShape>& shapes,
                                                            const EncoderSpec& spec, const OracleSetup& setup);

}  // namespace augur::sim
