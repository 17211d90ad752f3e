// encoder.hpp: encoders that turn an agent's track into event-based observation symbols.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "augur/core/error.hpp"

namespace augur {

/// Parameters of the heading-change encoder (all in the model's "encoder" section).
/// It emits one symbol each time the direction of the velocity has changed and then settled:
/// symbol = round(turn / bin_width) mod (360 / bin_width), with turn the signed heading change
/// in degrees, counter-clockwise positive. With the default 30° bins, ±60°, ±90° and ±120° turns
/// sit in the centres of bins 2/10, 3/9 and 4/8, 15° from either edge.
struct HeadingChangeParams {
  double bin_width_deg = 30.0;        ///< must divide 360; M = 360 / bin_width_deg
  double min_speed = 0.08;            ///< m/s; below it the heading is undefined and ignored
  double min_turn_deg = 30.0;         ///< settled turns smaller than this emit nothing
  double settle_time = 0.5;           ///< s the heading must stay within settle_tolerance_deg
  double settle_tolerance_deg = 8.0;  ///< deg; the band that counts as "settled"
};

/// An encoder spec as written in a model file, e.g.
///   {"name": "heading_change", "bin_width_deg": 30, ...} or
///   {"name": "external", "channel": "gestures", "alphabet_size": 8}.
/// Models that share an encoder spec (same key()) form one recogniser set.
struct EncoderSpec {
  std::string name;                    ///< "heading_change" or "external"
  HeadingChangeParams heading_change;  ///< used when name == "heading_change"
  std::string channel;                 ///< used when name == "external"
  int external_alphabet_size = 0;      ///< used when name == "external"

  /// Number of symbols M this encoder emits.
  int alphabet_size() const;
  /// The name observations carry on rt/augur/observations to feed models with this encoder:
  /// "heading_change" or the external channel.
  std::string observation_channel() const;
  /// A canonical string; equal keys mean identical encoders.
  std::string key() const;
  nlohmann::json to_json() const;
};

/// Parses and validates an encoder spec; unknown names, unknown keys and bad values throw
/// augur::Error with the location under `path` (e.g. "/encoder/bin_width_deg").
/// @throws augur::Error
EncoderSpec parse_encoder_spec(const nlohmann::json& json, const std::string& path = "/encoder");

/// One track sample: time in seconds and planar position/velocity.
struct TrackSample {
  double t;
  double x;
  double y;
  double vx;
  double vy;
};

/// Online heading-change encoder for one agent (see HeadingChangeParams).
/// Feed samples in time order; observe() returns a symbol when an event completes.
/// @pre samples are finite and t does not decrease (callers reject bad samples first).
class HeadingChangeEncoder {
 public:
  explicit HeadingChangeEncoder(const HeadingChangeParams& params);
  void reset();
  std::optional<int> observe(const TrackSample& sample);
  int alphabet_size() const;

 private:
  void start_candidate(const TrackSample& first);
  void add_to_candidate(double heading);
  std::optional<int> settle(double now);

  HeadingChangeParams params_;
  bool has_reference_ = false;   // a settled heading exists
  double reference_heading_ = 0; // rad, the last settled heading
  bool has_candidate_ = false;
  double candidate_heading_ = 0; // rad, heading being checked for settling
  double candidate_since_ = 0;   // s
  // Running circular mean of the candidate's headings (sum of unit vectors), so noise averages out.
  double candidate_sum_x_ = 0;
  double candidate_sum_y_ = 0;
  bool candidate_committed_ = false;  // the candidate has settled and been compared to the reference
  // One sample outside the band is held back as a possible outlier; a second one starts a new
  // candidate from it, an in-band one discards it (so single noise spikes do not break settling).
  bool has_outlier_ = false;
  TrackSample outlier_{};
};

}  // namespace augur
