// continuous_metrics.hpp: scores detected behavior instances against the truth (segmental F1 at IoU
// thresholds, false alarms, delay).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace augur::sim {

/// One true stretch of one track id (a line of truth.jsonl): a behavior, or "none".
struct TrueInstance {
  std::uint64_t agent_id = 0;  ///< the track id (0: no track followed the agent)
  std::string behavior;
  double start = 0.0, end = 0.0;  ///< s
};

/// One BehaviorDetection_ sample as it arrived.
struct DetectionSample {
  std::uint64_t agent_id = 0;
  std::string behavior;
  std::uint64_t hypothesis = 0;
  std::string state;              ///< started, confirmed, ended, abandoned
  double start = 0.0, end = 0.0;  ///< s
  double stamp = 0.0;             ///< s, header.stamp: the time of the event behind the update
};

/// A detected instance: the final sample of one (agent, behavior, hypothesis) that reached
/// `confirmed`, with the stamp of its confirmation.
struct DetectedInstance {
  std::uint64_t agent_id = 0;
  std::string behavior;
  std::uint64_t hypothesis = 0;
  double start = 0.0, end = 0.0;
  double confirmed_at = 0.0;
};

/// The instances among `samples` that reached `confirmed`, each with its final start and end,
/// sorted by agent, then start.
std::vector<DetectedInstance> confirmed_instances(const std::vector<DetectionSample>& samples);

/// Intersection over union of [a0, a1] and [b0, b1]; negative when they are apart (as in
/// MS-TCN's evaluation, where such a pair can never match).
double interval_iou(double a0, double a1, double b0, double b1);

/// The figures at one IoU threshold.
struct SegmentalScore {
  int true_positives = 0, false_positives = 0, false_negatives = 0;
  double precision = 0.0, recall = 0.0, f1 = 0.0;
  /// For each true positive: confirmation time minus the true instance's end.
  std::vector<double> delays;
};

/// Segmental F1 as MS-TCN (Farha & Gall, CVPR 2019) computes it, per agent: each detection, in
/// order of start, is compared with every true instance of the same agent and behavior; the one
/// of highest IoU is its match, a true positive when the IoU is at least `threshold` and that
/// true instance is not matched yet, a false positive otherwise. True instances left unmatched
/// are false negatives. "none" is never scored (neither truth nor detection). Precision and
/// recall are 0 when their denominators are; F1 is 0 when both are.
SegmentalScore segmental_score(const std::vector<TrueInstance>& truth,
                               const std::vector<DetectedInstance>& detected, double threshold);

/// Detections overlapping (intersection > 0) no true instance of their behavior on their agent.
int false_detections(const std::vector<TrueInstance>& truth,
                     const std::vector<DetectedInstance>& detected);

/// The median of `values`, the mean of the middle two for an even count; nullopt when empty.
std::optional<double> median(std::vector<double> values);

/// A true instance that ends this close (s) to the end of the run was cut short by it.
inline constexpr double kCutTolerance = 0.5;

/// Takes out of scoring the true behavior instances the end of the run cut short (they end
/// within kCutTolerance of duration_s, so the behavior never completed), and the detections of
/// the same behavior on the same agent that overlap them; returns how many instances it took.
std::size_t drop_cut_instances(std::vector<TrueInstance>& truth,
                               std::vector<DetectedInstance>& detected, double duration_s);

/// continuous.json: f1 (at 0.5), f1_at {"0.10","0.25","0.50"}, precision, recall (at 0.5),
/// false_per_10min (false detections per agent per 10 min), delay_s (median over the true
/// positives at 0.5; null without one), identity_switches, counts, and per_behavior (the same
/// figures, less identity_switches, for each of `behaviors`), and cut_instances: the instances
/// left out of scoring because the end of the run cut them short (drop_cut_instances).
nlohmann::json continuous_metrics(std::vector<TrueInstance> truth,
                                  const std::vector<DetectionSample>& samples,
                                  const std::vector<std::string>& behaviors, std::size_t agents,
                                  double duration_s, int identity_switches);

}  // namespace augur::sim
