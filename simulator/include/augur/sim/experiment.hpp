// experiment.hpp: `augur-sim experiment`: the paper's test, run through augurd over DDS.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "augur/sim/experiment_summary.hpp"

namespace augur::sim {

struct ExperimentOptions {
  /// "paper", "hard" (random start vertex, twice the noise) or "continuous"
  /// (run_continuous_experiment)
  std::string setting = "paper";
  std::string encoder;            ///< model set: plugins/models/<encoder>; "" = the default set
  std::size_t episodes = 10;      ///< per behavior (and per seed)
  std::uint64_t seed = 1;         ///< never one of the models' training seeds
  std::size_t runs = 1;           ///< seeds seed, seed + 1, ..., seed + runs - 1 ...
  std::vector<std::uint64_t> seeds;  ///< ... unless these are given
  std::optional<double> noise_scale;  ///< every sensor noise times this; unset: the setting's own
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

/// The seeds an experiment runs on: `seeds`, or `runs` seeds from `seed` on.
std::vector<std::uint64_t> experiment_seeds(const ExperimentOptions& options);

/// The paper or hard setting on every seed of experiment_seeds(), without figures: writes
/// summary.json, summary.md, encoder.json and curves.json (over all seeds) into out_dir, and with
/// several seeds each seed's episodes, summary and augurd log into out_dir/seed-<s>/.
/// Returns the summary over all seeds.
ExperimentSummary run_lap_experiment(const ExperimentOptions& options);

/// Runs the experiment: starts augurd on the model set (loopback DDS, a domain of its own),
/// drives behaviors x episodes through the simulator, each behavior on its own random stream,
/// publishes the tracks to augurd, joins its estimates with the truth, and writes into out_dir:
/// episodes/<behavior>-<k>.csv, summary.json, summary.md, encoder.json, curves.json and the
/// figures (<behavior>.png, confusion.png). With several seeds (run_lap_experiment) every figure
/// is a mean over seeds with its 95 % confidence interval. Returns the process exit code.
/// @throws SimError on a missing augurd or model set, a daemon that does not come up, or DDS errors.
int run_experiment(const ExperimentOptions& options);

/// `augur-sim sweep`: the lap experiment (run_lap_experiment) at every noise scale, each into
/// out_dir/noise-<x>/, then sweep.json, sweep.md and (with figures) sweep.png in out_dir:
/// accuracy at 100 % and the mean-L highest-from percent against noise, per behavior, with
/// 95 % confidence intervals over the seeds. Returns the process exit code.
int run_sweep(const ExperimentOptions& options, const std::vector<double>& noise_scales);

/// The continuous setting (docs/simulator.md, "The continuous experiment"): starts augurd the same
/// way, streams a continuous simulation of `agents` for `minutes` to it over DDS, collects every
/// BehaviorDetection_ (rt/augur/detections) and every TruthSegment_ (rt/augur/truth) over DDS, and
/// writes into out_dir: truth.jsonl, detections.jsonl, continuous.json (continuous_metrics.hpp),
/// summary.md and, with figures, timeline-agent-<k>.png. Returns the process exit code.
int run_continuous_experiment(const ExperimentOptions& options);

}  // namespace augur::sim
