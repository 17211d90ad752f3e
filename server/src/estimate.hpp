// estimate.hpp: one BehaviorEstimate as augurd builds it, and where it goes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace augur::server {

/// A point in sensor time: the stamp of the input that triggered an event.
struct Stamp {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  double seconds() const { return sec + nanosec * 1e-9; }
  /// The stamp of `seconds` (rounded to the nanosecond; negative times clamp to 0).
  static Stamp from_seconds(double seconds);
};

struct ModelScoreRecord {
  std::string model;
  double log_p = 0.0;
  double posterior = 0.0;
  double likelihood = 0.0;
  double fraction = 0.0;
  bool occurring = false;
  bool normalizer_exact = true;
};

/// The C++ side of augur_msgs::msg::BehaviorEstimate (field for field).
/// EstimateRecord::symbol of an event that has no symbol (a feature vector, for density models).
inline constexpr std::uint32_t kNoSymbol = 0xFFFFFFFFu;

struct EstimateRecord {
  Stamp stamp;
  std::string frame_id;
  std::uint64_t agent_id = 0;
  std::string encoder;
  std::uint64_t episode = 0;
  std::uint32_t t = 0;
  /// The event's symbol; kNoSymbol for an event of a feature encoder (density models).
  std::uint32_t symbol = 0;
  std::vector<ModelScoreRecord> scores;
  std::string most_likely;
  double most_likely_fraction = 0.0;
  std::vector<double> next_symbol_probabilities;
  std::uint64_t hypothesis = 0;  ///< the hypothesis these scores belong to; 0: none
};

/// The C++ side of augur_msgs::msg::BehaviorDetection (field for field).
struct DetectionRecord {
  Stamp stamp;
  std::string frame_id;
  std::uint64_t agent_id = 0;
  std::string encoder;
  std::string behavior;
  std::uint64_t hypothesis = 0;
  std::string state;  ///< augur::dds::kDetectionStarted, ...
  Stamp start;
  Stamp end;
  std::uint32_t t = 0;
  double likelihood = 0.0;
  double posterior = 0.0;
  double confidence = 0.0;
};

/// Receives every estimate and detection a shard produces. Called on the shard's thread.
class EstimateSink {
 public:
  virtual ~EstimateSink() = default;
  virtual void publish(const EstimateRecord& estimate) = 0;
  virtual void publish(const DetectionRecord& detection) = 0;
  /// The end of one input message (what one take round gave the shard): a sink that batches
  /// sends what it holds. Called after every message the shard handled.
  virtual void flush() {}
};

}  // namespace augur::server
