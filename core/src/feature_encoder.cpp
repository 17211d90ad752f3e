// feature_encoder.cpp: the "track_features" encoder: TrackEncoder's turn events, measured.
#include "augur/core/feature_encoder.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace augur {
namespace {

// The symbol encoder that finds the turns: the spec's settling parameters, and nothing that
// would emit anything but turns (no leg progress, no "stopped").
TrackEncoderParams turn_finder(const EncoderSpec& spec) {
  if (!spec.feature_based()) {
    throw std::invalid_argument("FeatureEncoder: encoder \"" + spec.name +
                                "\" emits symbols, not feature vectors");
  }
  TrackEncoderParams params = spec.track;
  params.leg_ratio_edges.clear();
  params.leg_progress_edges.clear();
  params.stop_time = 0.0;
  return params;
}

}  // namespace

FeatureEncoder::FeatureEncoder(const EncoderSpec& spec) : turns_(turn_finder(spec)) {
  for (const std::string& name : spec.features) {
    if (name == "turn_deg") {
      features_.push_back(Feature::turn_deg);
    } else if (name == "log_leg_ratio") {
      features_.push_back(Feature::log_leg_ratio);
    } else if (name == "leg_length_m") {
      features_.push_back(Feature::leg_length_m);
    } else if (name == "leg_duration_s") {
      features_.push_back(Feature::leg_duration_s);
    } else {
      throw std::invalid_argument("FeatureEncoder: unknown feature \"" + name + "\"");
    }
  }
  if (features_.empty()) throw std::invalid_argument("FeatureEncoder: no features");
}

void FeatureEncoder::reset() {
  turns_.reset();
}

std::optional<Eigen::VectorXd> FeatureEncoder::observe(const TrackSample& sample) {
  if (!turns_.observe(sample)) return std::nullopt;
  const TurnMeasurement& turn = turns_.last_turn();
  const EventTiming& timing = turns_.last_event();
  Eigen::VectorXd features(dimensions());
  for (int d = 0; d < dimensions(); ++d) {
    switch (features_[static_cast<std::size_t>(d)]) {
      case Feature::turn_deg:
        features(d) = turn.turn_deg;
        break;
      case Feature::log_leg_ratio:
        // 0 on the first turn (leg_ratio 0: no earlier leg); ratios are clamped to [1e-3, 1e3]
        // so that a leg of almost no length keeps the feature finite.
        features(d) = turn.leg_ratio > 0.0 ? std::log(std::clamp(turn.leg_ratio, 1e-3, 1e3)) : 0.0;
        break;
      case Feature::leg_length_m:
        features(d) = turn.leg_m;
        break;
      case Feature::leg_duration_s:
        features(d) = timing.leg_end - timing.leg_start;
        break;
    }
  }
  return features;
}

Eigen::VectorXd as_first_turn(const EncoderSpec& spec, Eigen::VectorXd features) {
  for (std::size_t d = 0; d < spec.features.size(); ++d) {
    if (spec.features[d] == "log_leg_ratio") features(static_cast<Eigen::Index>(d)) = 0.0;
  }
  return features;
}

}  // namespace augur
