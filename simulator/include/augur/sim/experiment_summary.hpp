// experiment_summary.hpp: the experiment's figures over seeds: means with 95 % confidence
// intervals, the paper's claims on the mean curves, and summary.json / summary.md (pure, no I/O).
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace augur::sim {

/// A mean over seeds with its 95 % confidence interval: Student's t on the per-seed values
/// (mean ± t(0.975, n-1) · s / √n), clipped to [low_limit, high_limit]; no interval for n < 2.
struct Interval {
  double mean = 0.0;
  std::optional<double> low, high;
  std::size_t n = 0;
};
Interval mean_interval(const std::vector<double>& values, double low_limit, double high_limit);
/// {"mean", "ci95": [low, high] or null, "seeds"}.
nlohmann::json interval_json(const Interval& interval);
/// "0.93 [0.85, 1.00]" (numbers by printf `pattern`), or "0.93" without an interval.
std::string interval_text(const Interval& interval, const char* pattern);

/// One behavior's figures on one seed.
struct BehaviorSeedFigures {
  std::size_t episodes = 0;    ///< scored episodes: a lap whose track was lost and found is two
  std::size_t laps_split = 0;  ///< laps whose track was lost and found again
  std::map<int, double> accuracy;  ///< percent executed (25, 40, 100) -> fraction most likely right
  std::vector<std::vector<double>> mean_curve;  ///< [percent][model], the mean L over episodes
  std::vector<std::optional<int>> episodes_highest_from;  ///< per episode
  int episodes_highest_from_first = 0;  ///< episodes whose true L is highest at every event
};

/// Everything the experiment measured on one seed.
struct SeedFigures {
  std::uint64_t seed = 0;
  std::map<std::string, BehaviorSeedFigures> behaviors;
  std::vector<std::vector<int>> confusion;  ///< [truth][most likely at 100 %, or "none" last]
  std::size_t laps = 0, spurious = 0, missed = 0;
  std::vector<double> latencies;  ///< s, true corner -> symbol
  std::size_t estimates_received = 0;
  std::size_t estimates_unmatched_agent = 0;  ///< for a track id no lap had
  std::size_t estimates_unmatched_frame = 0;  ///< stamped with no frame of their lap
};

/// What the experiment is, for the summary's heading.
struct ExperimentDescription {
  std::string setting;
  std::string encoder;
  double noise_scale = 1.0;
  std::size_t episodes_per_behavior = 0;
  std::vector<std::string> models;  ///< the model set, in curve order
  std::map<std::string, std::optional<double>> oracle_percent;
};

/// The figures of one or more seeds combined.
struct BehaviorSummary {
  std::optional<double> oracle_percent;
  std::vector<std::vector<double>> mean_curve;  ///< over every episode of every seed
  std::optional<int> mean_curve_highest_from;
  bool mean_curve_highest_from_first_event = false;
  /// True when the mean curve leads before the oracle (its whole 1 % bin before it): the symbols
  /// so far fit other behaviors as well, and L leads through t / T_i (a shorter model's L grows
  /// faster), not evidence.
  bool leads_before_oracle = false;
  Interval highest_from;  ///< per-seed mean-curve highest-from ("never" counts as 100)
  std::size_t seeds_never_highest = 0;
  std::map<int, Interval> accuracy;
  std::size_t episodes = 0, laps_split = 0;
  int episodes_highest_from_first = 0;
};

struct ExperimentSummary {
  ExperimentDescription description;
  std::vector<std::uint64_t> seeds;
  std::map<std::string, BehaviorSummary> behaviors;
  std::vector<std::vector<int>> confusion;
  Interval accuracy_100;  ///< every behavior's episodes together, per seed
  double spurious_per_lap = 0.0, missed_per_lap = 0.0;
  double latency_median_s = 0.0, latency_p95_s = 0.0;
  std::size_t estimates_received = 0, estimates_unmatched_agent = 0, estimates_unmatched_frame = 0;
};

/// Combines seeds (at least one, all measured on the same description).
ExperimentSummary summarize(const ExperimentDescription& description,
                            const std::vector<SeedFigures>& seeds);

/// summary.json (documented in docs/simulator.md).
nlohmann::json summary_json(const ExperimentSummary& summary);
/// curves.json: the mean curves and the confusion counts, for the figures.
nlohmann::json curves_json(const ExperimentSummary& summary);
/// encoder.json: the encoder's symbols against the ideal ones, and the estimates' bookkeeping.
nlohmann::json encoder_json(const ExperimentSummary& summary);
/// summary.md: the table with intervals, then the paper's claims measured on the mean curves,
/// with the oracle beside them (never in the verdict).
std::string summary_markdown(const ExperimentSummary& summary);

}  // namespace augur::sim
