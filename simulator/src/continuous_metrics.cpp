// continuous_metrics.cpp: segmental F1 (MS-TCN), false detections per agent per 10 min, and
// confirmation delay.
#include "augur/sim/continuous_metrics.hpp"

#include <algorithm>
#include <map>
#include <tuple>

#include "json_optional.hpp"

namespace augur::sim {
namespace {

constexpr const char* kNone = "none";
constexpr const char* kConfirmed = "confirmed";

// The figures of one set (everything, or one behavior).
nlohmann::json figures(const std::vector<TrueInstance>& truth,
                       const std::vector<DetectedInstance>& detected, std::size_t agents,
                       double duration_s) {
  nlohmann::json f1_at = nlohmann::json::object();
  SegmentalScore at_half;
  for (const auto& [key, threshold] :
       {std::pair{"0.10", 0.10}, std::pair{"0.25", 0.25}, std::pair{"0.50", 0.50}}) {
    const SegmentalScore score = segmental_score(truth, detected, threshold);
    f1_at[key] = score.f1;
    if (threshold == 0.50) at_half = score;
  }
  const double agent_10min = static_cast<double>(agents) * duration_s / 600.0;
  const int false_count = false_detections(truth, detected);
  int true_count = 0;
  for (const auto& t : truth) true_count += t.behavior != kNone ? 1 : 0;
  return {{"f1", at_half.f1},
          {"f1_at", f1_at},
          {"precision", at_half.precision},
          {"recall", at_half.recall},
          {"false_per_10min", agent_10min > 0.0 ? false_count / agent_10min : 0.0},
          {"delay_s", optional_json(median(at_half.delays))},
          {"true_instances", true_count},
          {"detections", detected.size()},
          {"true_positives", at_half.true_positives},
          {"false_detections", false_count}};
}

}  // namespace

std::vector<DetectedInstance> confirmed_instances(const std::vector<DetectionSample>& samples) {
  struct Progress {
    DetectionSample last;
    std::optional<double> confirmed_at;
  };
  std::map<std::tuple<std::uint64_t, std::string, std::uint64_t>, Progress> by_instance;
  for (const auto& s : samples) {
    Progress& p = by_instance[{s.agent_id, s.behavior, s.hypothesis}];
    p.last = s;
    if (s.state == kConfirmed && !p.confirmed_at) p.confirmed_at = s.stamp;
  }
  std::vector<DetectedInstance> out;
  for (const auto& [key, p] : by_instance) {
    if (!p.confirmed_at || p.last.behavior == kNone) continue;
    out.push_back({p.last.agent_id, p.last.behavior, p.last.hypothesis, p.last.start, p.last.end,
                   *p.confirmed_at});
  }
  std::sort(out.begin(), out.end(), [](const DetectedInstance& a, const DetectedInstance& b) {
    return std::tie(a.agent_id, a.start, a.behavior, a.hypothesis) <
           std::tie(b.agent_id, b.start, b.behavior, b.hypothesis);
  });
  return out;
}

double interval_iou(double a0, double a1, double b0, double b1) {
  const double intersection = std::min(a1, b1) - std::max(a0, b0);
  const double hull = std::max(a1, b1) - std::min(a0, b0);
  return hull > 0.0 ? intersection / hull : 0.0;
}

SegmentalScore segmental_score(const std::vector<TrueInstance>& truth,
                               const std::vector<DetectedInstance>& detected, double threshold) {
  SegmentalScore score;
  std::vector<const TrueInstance*> scored;
  for (const auto& t : truth)
    if (t.behavior != kNone) scored.push_back(&t);
  std::vector<char> hit(scored.size(), 0);
  for (const auto& d : detected) {
    if (d.behavior == kNone) continue;
    double best = -1.0;
    std::size_t best_index = scored.size();
    for (std::size_t i = 0; i < scored.size(); ++i) {
      if (scored[i]->agent_id != d.agent_id || scored[i]->behavior != d.behavior) continue;
      const double iou = interval_iou(d.start, d.end, scored[i]->start, scored[i]->end);
      if (iou > best) {
        best = iou;
        best_index = i;
      }
    }
    if (best_index < scored.size() && best >= threshold && hit[best_index] == 0) {
      hit[best_index] = 1;
      ++score.true_positives;
      score.delays.push_back(d.confirmed_at - scored[best_index]->end);
    } else {
      ++score.false_positives;
    }
  }
  score.false_negatives = static_cast<int>(scored.size()) - score.true_positives;
  const int predicted = score.true_positives + score.false_positives;
  const int actual = score.true_positives + score.false_negatives;
  score.precision = predicted > 0 ? static_cast<double>(score.true_positives) / predicted : 0.0;
  score.recall = actual > 0 ? static_cast<double>(score.true_positives) / actual : 0.0;
  const double sum = score.precision + score.recall;
  score.f1 = sum > 0.0 ? 2.0 * score.precision * score.recall / sum : 0.0;
  return score;
}

int false_detections(const std::vector<TrueInstance>& truth,
                     const std::vector<DetectedInstance>& detected) {
  int count = 0;
  for (const auto& d : detected) {
    if (d.behavior == kNone) continue;
    const bool overlaps = std::any_of(truth.begin(), truth.end(), [&](const TrueInstance& t) {
      return t.agent_id == d.agent_id && t.behavior == d.behavior &&
             std::min(d.end, t.end) > std::max(d.start, t.start);
    });
    count += overlaps ? 0 : 1;
  }
  return count;
}

std::optional<double> median(std::vector<double> values) {
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::size_t drop_cut_instances(std::vector<TrueInstance>& truth,
                               std::vector<DetectedInstance>& detected, double duration_s) {
  std::vector<TrueInstance> cut;
  const auto is_cut = [&](const TrueInstance& t) {
    return t.behavior != kNone && t.end >= duration_s - kCutTolerance;
  };
  for (const auto& t : truth)
    if (is_cut(t)) cut.push_back(t);
  truth.erase(std::remove_if(truth.begin(), truth.end(), is_cut), truth.end());
  detected.erase(std::remove_if(detected.begin(), detected.end(),
                                [&](const DetectedInstance& d) {
                                  return std::any_of(
                                      cut.begin(), cut.end(), [&](const TrueInstance& t) {
                                        return t.agent_id == d.agent_id &&
                                               t.behavior == d.behavior && d.end > t.start;
                                      });
                                }),
                 detected.end());
  return cut.size();
}

nlohmann::json continuous_metrics(std::vector<TrueInstance> truth,
                                  const std::vector<DetectionSample>& samples,
                                  const std::vector<std::string>& behaviors, std::size_t agents,
                                  double duration_s, int identity_switches) {
  std::vector<DetectedInstance> detected = confirmed_instances(samples);
  const std::size_t cut = drop_cut_instances(truth, detected, duration_s);
  nlohmann::json result = figures(truth, detected, agents, duration_s);
  result["identity_switches"] = identity_switches;
  result["agents"] = agents;
  result["duration_s"] = duration_s;
  result["detection_samples"] = samples.size();
  result["cut_instances"] = cut;
  nlohmann::json per_behavior = nlohmann::json::object();
  for (const auto& behavior : behaviors) {
    std::vector<TrueInstance> t;
    std::vector<DetectedInstance> d;
    for (const auto& x : truth)
      if (x.behavior == behavior) t.push_back(x);
    for (const auto& x : detected)
      if (x.behavior == behavior) d.push_back(x);
    per_behavior[behavior] = figures(t, d, agents, duration_s);
  }
  result["per_behavior"] = per_behavior;
  return result;
}

}  // namespace augur::sim
