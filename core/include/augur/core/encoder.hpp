// encoder.hpp: encoders that turn an agent's track into event-based observation symbols.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "augur/core/error.hpp"

namespace augur {

/// Parameters of the track encoders (all in the model's "encoder" section); see
/// docs/model-format.md for the symbols.
///
/// Both track encoders emit one symbol each time the direction of the velocity has changed and
/// then settled, with turn the signed heading change in degrees, counter-clockwise positive,
/// and turn_bin = round(turn / bin_width) mod (360 / bin_width). With the default 30° bins,
/// ±60°, ±90° and ±120° turns sit in the centres of bins 2/10, 3/9 and 4/8.
///  - "heading_change" (the paper's encoder): symbol = turn_bin.
///  - "turn_leg_ratio" (Augur's own): symbol = turn_bin * R + ratio_bin, where R =
///    leg_ratio_edges.size() + 2, ratio_bin is 0 for the first turn of an episode (no earlier
///    leg) and otherwise 1 + the number of edges below length(leg just ended) / length(leg
///    before it). Ratios are invariant to the behavior's heading, scale and direction.
///    With leg_progress_edges, turn_leg_ratio also tells how a leg is going before it ends:
///    symbol T * R + k (T turn bins) once the leg being driven has become longer than
///    leg_progress_edges[k] times the leg before it (each edge once per leg, never on the
///    first leg). A leg twice as long as the last is then known half-way along, not at its end.
/// With stop_time > 0 both add one last symbol, "stopped": the agent stood still (slower than
/// min_speed) for stop_time after moving, which is how a behavior ends.
struct TrackEncoderParams {
  double bin_width_deg = 30.0;        ///< must divide 360
  double min_speed = 0.08;            ///< m/s; below it the heading is undefined and ignored
  double min_turn_deg = 30.0;         ///< settled turns smaller than this emit nothing
  double settle_time = 0.5;           ///< s the heading must stay within settle_tolerance_deg
  double settle_tolerance_deg = 8.0;  ///< deg; the band that counts as "settled"
  double stop_time = 0.0;             ///< s standing still that emits "stopped"; 0: never
  std::vector<double> leg_ratio_edges;  ///< increasing, > 0; non-empty only for turn_leg_ratio
  std::vector<double> leg_progress_edges;  ///< increasing, > 0; optional, turn_leg_ratio only

  /// Turn bins per circle: 360 / bin_width_deg.
  int turn_bins() const;
  /// Symbols per turn bin: 1, or leg_ratio_edges.size() + 2 with leg ratios.
  int ratio_bins() const;
  /// M: turn_bins() * ratio_bins(), plus one per leg progress edge, plus 1 with a stop symbol.
  int alphabet_size() const;
  /// The symbol "the current leg is longer than leg_progress_edges[k] times the last".
  int progress_symbol(std::size_t k) const;
  /// True for the symbols progress_symbol() gives (they happen mid-leg, not at a corner).
  bool is_progress_symbol(int symbol) const;
  /// The "stopped" symbol (the last one), or -1 when stop_time is 0.
  int stop_symbol() const;
  /// True for turn symbols (the ones a settled turn emits), false for progress and "stopped".
  bool is_turn_symbol(int symbol) const;
  /// A turn symbol as the first turn of an episode would be written (ratio bin 0: no earlier
  /// leg to compare with); other symbols unchanged. A behavior found in a continuous stream
  /// starts with the turn that ends its first leg, and the models learned that turn this way.
  int as_first_turn(int symbol) const;
  /// The symbol of a settled turn; previous_leg <= 0 means there was no earlier leg.
  int turn_symbol(double turn_deg, double leg, double previous_leg) const;
  /// The symbol the mirror image of the track emits instead (the track reflected in a line):
  /// a turn's bin b becomes (turn_bins() - b) mod turn_bins(), its ratio bin stays; leg progress
  /// and "stopped" are their own mirror images.
  int mirror_symbol(int symbol) const;
};

/// The first parameter of `params` that is out of range, as {key, rule} (e.g. {"bin_width_deg",
/// "bin width must divide 360 and lie in (0, 180]"}); nothing when every one is valid. The one
/// set of rules that parse_encoder_spec() and TrackEncoder both apply.
std::optional<std::pair<std::string, std::string>> invalid_parameter(const TrackEncoderParams& params);

/// An encoder spec as written in a model file, e.g.
///   {"name": "heading_change", "bin_width_deg": 30, ...} or
///   {"name": "external", "channel": "gestures", "alphabet_size": 8}.
/// Models that share an encoder spec (same key()) form one recogniser set.
struct EncoderSpec {
  std::string name;  ///< "heading_change", "turn_leg_ratio", "track_features" or "external"
  /// Used by the track encoders (tracks_based()) and by "track_features" (its settling
  /// parameters; the bins, edges and stop_time do not apply to it).
  TrackEncoderParams track;
  std::string channel;                 ///< used when name == "external"
  int external_alphabet_size = 0;      ///< used when name == "external"
  /// "track_features" only: what each feature vector holds, in order (see kTrackFeatures).
  std::vector<std::string> features;

  /// Number of symbols M this encoder emits; 0 for "track_features" (it emits feature vectors).
  int alphabet_size() const;
  /// True for the encoders that turn tracks into symbols ("heading_change", "turn_leg_ratio").
  bool tracks_based() const;
  /// True for "track_features", which turns tracks into feature vectors (feature_encoder.hpp).
  bool feature_based() const { return name == "track_features"; }
  /// D, the length of the feature vectors; 0 for the symbol encoders.
  int feature_dimensions() const { return static_cast<int>(features.size()); }
  /// Per feature, +1 or -1: how the feature changes when the track is mirrored (a reflected
  /// track turns the other way, so turn_deg changes sign; lengths and ratios do not). Empty for
  /// the symbol encoders.
  std::vector<double> mirror_feature_signs() const;
  /// The name observations carry on rt/augur/observations to feed models with this encoder:
  /// the track encoder's name, or the external channel.
  std::string observation_channel() const;
  /// mirror_symbols()[k]: the symbol a reflected track emits where the track emits k (see
  /// TrackEncoderParams::mirror_symbol); empty for "external", whose symbols have no known mirror.
  std::vector<int> mirror_symbols() const;
  /// A canonical string; equal keys mean identical encoders.
  std::string key() const;
  nlohmann::json to_json() const;
};

/// The features a "track_features" encoder can measure at each settled turn:
///  - "turn_deg": the signed heading change, counter-clockwise positive, in (-180, 180];
///  - "log_leg_ratio": ln(leg the turn ends / leg before it); 0 on the first turn of an episode
///    (no earlier leg: as if the two were equal);
///  - "leg_length_m": the length of the leg the turn ends, corner to corner;
///  - "leg_duration_s": how long that leg took.
inline const std::vector<std::string> kTrackFeatures = {"turn_deg", "log_leg_ratio", "leg_length_m",
                                                        "leg_duration_s"};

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

/// When the event of the last symbol happened, in sample time (seconds).
///  - a turn: the leg it ends, from when its heading was first seen (after the turn before it,
///    or when the agent began to move) to when it was last seen (the corner of this turn);
///  - a leg progress symbol: the leg under way, from its corner to the sample that emitted it;
///  - "stopped": when the stop began (both).
struct EventTiming {
  double leg_start = 0.0;
  double leg_end = 0.0;
};

/// What the last turn symbol measured, before binning (augur train-set derives bin edges from it).
struct TurnMeasurement {
  double turn_deg = 0.0;   ///< the settled heading change, counter-clockwise positive
  double leg_ratio = 0.0;  ///< the leg the turn ends over the leg before it; 0 on the first turn
  double leg_m = 0.0;      ///< the length of the leg the turn ends, corner to corner (m)
};

/// Online track encoder for one agent: "heading_change" or "turn_leg_ratio" (see
/// TrackEncoderParams). Feed samples in time order; observe() returns a symbol when an event
/// completes.
/// @pre samples are finite and t does not decrease (callers reject bad samples first).
class TrackEncoder {
 public:
  explicit TrackEncoder(const TrackEncoderParams& params);
  /// Forgets everything: the next settled heading starts a new episode.
  void reset();
  std::optional<int> observe(const TrackSample& sample);
  int alphabet_size() const;
  /// The timing of the symbol observe() returned last (see EventTiming).
  const EventTiming& last_event() const { return last_event_; }
  /// The measurements behind the last turn symbol observe() returned.
  const TurnMeasurement& last_turn() const { return last_turn_; }

 private:
  void start_candidate(const TrackSample& first);
  void add_to_candidate(const TrackSample& sample);
  void end_candidate();
  std::optional<int> settle(double now);
  std::optional<int> observe_still(double now);
  std::optional<int> leg_progress(const TrackSample& sample);

  TrackEncoderParams params_;
  bool has_reference_ = false;   // a settled heading exists
  double reference_heading_ = 0; // rad, the last settled heading
  bool has_candidate_ = false;
  double candidate_heading_ = 0; // rad, heading being checked for settling
  double candidate_since_ = 0;   // s
  double candidate_x_ = 0, candidate_y_ = 0;  // m, where the candidate began
  double candidate_last_x_ = 0, candidate_last_y_ = 0;  // m, its latest in-band sample
  double candidate_last_t_ = 0;                          // s, and when it was taken
  // Running circular mean of the candidate's headings (sum of unit vectors), so noise averages out.
  double candidate_sum_x_ = 0;
  double candidate_sum_y_ = 0;
  bool candidate_committed_ = false;  // the candidate has settled and been compared to the reference
  // One sample outside the band is held back as a possible outlier; a second one starts a new
  // candidate from it, an in-band one discards it (so single noise spikes do not break settling).
  bool has_outlier_ = false;
  TrackSample outlier_{};
  // Legs: the corner where the current leg began, where the latest settled heading ended (the
  // next corner, once a turn settles), and the length of the leg before (0: none yet).
  double corner_x_ = 0, corner_y_ = 0;
  double leg_end_x_ = 0, leg_end_y_ = 0;
  double corner_t_ = 0;   // s, when the current leg's heading was first seen
  double leg_end_t_ = 0;  // s, when the agent was at leg_end
  EventTiming last_event_;
  TurnMeasurement last_turn_;
  double previous_leg_ = 0;
  std::size_t progress_edges_passed_ = 0;  // of leg_progress_edges, on the current leg
  // Standing still: since when, and whether "stopped" was already emitted for this stop.
  bool still_ = false;
  double still_since_ = 0;
};

}  // namespace augur
