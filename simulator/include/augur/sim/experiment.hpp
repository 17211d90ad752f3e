// experiment.hpp: `augur-sim experiment`: the paper's test, run through augurd over DDS.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace augur::sim {

struct ExperimentOptions {
  /// "paper", "hard" (random start vertex, twice the noise) or "continuous"
  /// (run_continuous_experiment)
  std::string setting = "paper";
  std::string encoder;            ///< model set: plugins/models/<encoder>; "" = the default set
  std::size_t episodes = 10;      ///< per behavior
  std::uint64_t seed = 1;         ///< never one of the models' training seeds
  std::string out_dir;
  std::string world = "office";
  std::string behaviors_file;     ///< "" = the data directory's behaviors.json
  std::string config_file;        ///< SimConfig overrides
  std::string models_dir;         ///< "" = the shipped set of `encoder`
  std::string augurd;             ///< "" = the augurd beside augur-sim (build tree or install)
  /// A domain of its own, so a running demo is never fed; unset: a free one of 201-230.
  std::optional<std::uint32_t> domain;
  bool figures = true;            ///< draw the PNGs with matplotlib (/usr/bin/python3)
  std::size_t agents = 3;         ///< continuous setting: agents
  double minutes = 10.0;          ///< continuous setting: simulated minutes
};

/// The model set used when none is named: the best shipped one.
inline constexpr const char* kDefaultEncoder = "turn_leg_ratio";

/// Runs the experiment: starts augurd on the model set (loopback DDS, a domain of its own),
/// drives behaviors x episodes through the simulator, each behavior on its own random stream,
/// publishes the tracks to augurd, joins its estimates with the truth, and writes into out_dir:
/// episodes/<behavior>-<k>.csv, summary.json, summary.md, encoder.json, curves.json and the
/// figures (<behavior>.png, confusion.png). Returns the process exit code.
/// @throws SimError on a missing augurd or model set, a daemon that does not come up, or DDS errors.
int run_experiment(const ExperimentOptions& options);

/// The continuous setting (docs/simulator.md, "The continuous experiment"): starts augurd the same
/// way, streams a continuous simulation of `agents` for `minutes` to it over DDS, collects every
/// BehaviorDetection_ (rt/augur/detections) and every TruthSegment_ (rt/augur/truth) over DDS, and
/// writes into out_dir: truth.jsonl, detections.jsonl, continuous.json (continuous_metrics.hpp),
/// summary.md and, with figures, timeline-agent-<k>.png. Returns the process exit code.
int run_continuous_experiment(const ExperimentOptions& options);

}  // namespace augur::sim
