// feature_encoder.hpp: the "track_features" encoder, which turns an agent's track into a feature
// vector at each settled turn (the observations of a DensityHmm).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "augur/core/encoder.hpp"

namespace augur {

/// Online feature encoder for one agent. It finds turns exactly as the symbol track encoders do
/// (TrackEncoder: the heading settles, a turn of at least min_turn_deg is an event) and, at each
/// one, emits the measurements the spec lists in EncoderSpec::features, unbinned (see
/// kTrackFeatures). There are no bins, so no edge for a measurement to fall on.
/// @pre spec.feature_based(); samples finite, time not decreasing (callers reject bad samples).
/// @throws std::invalid_argument from the constructor for any other spec.
///
/// Example:
///   augur::FeatureEncoder encoder(spec);  // {"name": "track_features", "features": [...]}
///   if (auto features = encoder.observe(sample)) filter.observe(*features);
class FeatureEncoder {
 public:
  explicit FeatureEncoder(const EncoderSpec& spec);
  /// Forgets everything: the next settled heading starts a new episode.
  void reset();
  /// A feature vector (D entries, in the spec's order) when a turn settles.
  std::optional<Eigen::VectorXd> observe(const TrackSample& sample);
  int dimensions() const { return static_cast<int>(features_.size()); }
  /// The timing of the turn observe() reported last (see EventTiming).
  const EventTiming& last_event() const { return turns_.last_event(); }

 private:
  enum class Feature { turn_deg, log_leg_ratio, leg_length_m, leg_duration_s };
  TrackEncoder turns_;
  std::vector<Feature> features_;
};

/// A feature vector as the first turn of an episode would have it: log_leg_ratio 0 (no earlier
/// leg), the rest unchanged. A behavior found in a continuous stream starts with the turn that
/// ends its first leg, and models learned that turn this way (TrackEncoderParams::as_first_turn).
Eigen::VectorXd as_first_turn(const EncoderSpec& spec, Eigen::VectorXd features);

}  // namespace augur
