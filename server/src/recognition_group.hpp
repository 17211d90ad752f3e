// recognition_group.hpp: one agent's online recognition under the models that share one encoder.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/core/feature_encoder.hpp"
#include "augur/registry/registry.hpp"
#include "config.hpp"
#include "estimate.hpp"
#include "spotter.hpp"

namespace augur::server {

/// A run of estimates held by their producer (std::span's role; the project is C++17).
struct EstimateSpan {
  const EstimateRecord* first = nullptr;
  std::size_t count = 0;
  const EstimateRecord* begin() const { return first; }
  const EstimateRecord* end() const { return first + count; }
  std::size_t size() const { return count; }
  bool empty() const { return count == 0; }
};

/// The recognisers of one agent for one encoder key: a scoring session per model, the episode
/// they belong to, and (for track-fed encoders) the agent's encoder state.
///
/// Hot reload (reconcile()): a model removed from the catalogue stops being scored at once; a
/// model added joins at once, replaying this episode's symbols so its t matches the others
/// (when the episode is longer than kMaxHistory it joins at the next episode); a model replaced
/// by a new version keeps its old session until the episode restarts, then the new version
/// takes over.
///
/// In the "continuous" recognition mode (the default) the group has no episodes of its own
/// beyond restarts (a new or lost track, a reset): a Spotter searches the stream for behavior
/// instances, the detections it finds wait in take_detections(), and each estimate reports the
/// spotter's leading hypothesis. A catalogue change closes what is under way and starts afresh.
///
/// Not thread-safe: owned by one shard thread.
class RecognitionGroup {
 public:
  /// Symbols kept per episode so that a model added mid-episode can catch up.
  static constexpr std::size_t kMaxHistory = 4096;

  RecognitionGroup(std::string encoder_key, std::optional<EncoderSpec> encoder,
                   const registry::Catalog& catalog, const RecognitionPolicy& recognition = {},
                   double max_length_factor = EpisodePolicy{}.max_length_factor);

  const std::string& encoder_key() const { return encoder_key_; }
  /// What estimates and control replies call this group: the channel name (e.g.
  /// "heading_change"), or "raw" for raw-sample plugins.
  const std::string& encoder_name() const { return raw_ ? encoder_key_ : channel_; }
  /// The channel name observations carry for this group ("" for raw-sample plugins).
  const std::string& channel() const { return channel_; }
  bool consumes_raw_samples() const { return raw_; }
  bool track_fed() const {
    return heading_encoder_.has_value() || feature_encoder_.has_value() || raw_;
  }
  /// True for the groups of density models, fed feature vectors by a feature encoder.
  bool feature_fed() const { return feature_encoder_.has_value(); }
  int num_symbols() const { return num_symbols_; }
  std::uint64_t episode() const { return episode_; }
  std::size_t length() const { return length_; }
  std::size_t num_models() const {
    return spotter_.has_value() ? spotter_->models().size() : models_.size();
  }
  bool spotting() const { return spotter_.has_value(); }
  /// Hypotheses the spotter holds now (0 in the episodes mode).
  std::size_t live_hypotheses() const {
    return spotter_.has_value() ? spotter_->num_hypotheses() : 0;
  }
  /// The detections made since the last call (agent_id and frame_id are the caller's to set).
  std::vector<DetectionRecord> take_detections() { return std::move(detections_); }
  /// The same detections in place, for a caller that clears them when done (the vector keeps
  /// its storage for the next event's).
  std::vector<DetectionRecord>& pending_detections() { return detections_; }
  /// Ends the instances under way (the agent is dropped); they wait in take_detections().
  void close();
  /// The estimate of the last event, or nullptr before the first event of this episode.
  const EstimateRecord* latest() const { return has_latest_ ? &latest_ : nullptr; }

  /// Applies a new catalogue (see the class comment). Cheap when the revision is unchanged.
  /// Returns how many of the agent's model sessions ended because their model is no longer in
  /// the catalogue (deleted from the models directory).
  std::size_t reconcile(const registry::Catalog& catalog);
  /// Starts a new episode now: fresh sessions from `catalog`, t = 0, the estimate cleared.
  /// `reset_encoder` also forgets the track encoder's heading (a new track, lost, standstill).
  void restart(const registry::Catalog& catalog, bool reset_encoder);

  /// Encodes one track sample (symbol or feature encoder groups) or hands it to raw-sample
  /// plugins, and returns the estimates of the events it completed (usually none). They are the
  /// group's own buffers, valid until its next call.
  EstimateSpan observe_sample(const TrackSample& sample, const Stamp& stamp,
                              const std::string& frame_id, std::uint64_t agent_id,
                              const EpisodePolicy& policy, const registry::Catalog& catalog,
                              std::uint64_t& scoring_failures);
  /// Scores one symbol and returns its estimate (latest(), valid until the group's next call).
  /// @pre 0 <= symbol < num_symbols().
  const EstimateRecord& observe_symbol(int symbol, const Stamp& stamp, const std::string& frame_id,
                                       std::uint64_t agent_id, const EpisodePolicy& policy,
                                       const registry::Catalog& catalog,
                                       std::uint64_t& scoring_failures);

 private:
  struct Scored {
    std::shared_ptr<const registry::Model> model;
    std::unique_ptr<registry::ScoringSession> session;
  };
  /// One event in the episodes mode: `feed` adds it to a session (a symbol, or a feature vector
  /// with symbol -1); the episode rules, the history and the estimate are the same for both.
  template <class Feed>
  const EstimateRecord& score_event(const Feed& feed, int symbol, const Stamp& stamp,
                                    const std::string& frame_id, std::uint64_t agent_id,
                                    const EpisodePolicy& policy, const registry::Catalog& catalog,
                                    std::uint64_t& scoring_failures);
  /// Sessions for `models`, dropping (and counting) any that fails to create.
  void open_sessions(const std::vector<std::shared_ptr<const registry::Model>>& models,
                     bool replay_history);
  /// Writes into `estimate` (every field, reusing its storage) the current scores of
  /// estimate_sessions_, named by estimate_names_, and the prediction of the most likely.
  void fill_estimate(EstimateRecord& estimate, int symbol, const Stamp& stamp,
                     const std::string& frame_id, std::uint64_t agent_id);
  /// One event in the continuous mode: the spotter's detections and the leading estimate. A
  /// feature encoder's event has `features` (and symbol -1); a symbol event has nullptr.
  const EstimateRecord& spot(int symbol, const Eigen::VectorXd* features,
                             const std::optional<EventTiming>& timing, const Stamp& stamp,
                             const std::string& frame_id, std::uint64_t agent_id,
                             std::uint64_t& scoring_failures);
  void open_spotter(const registry::Catalog& catalog);
  double longest_expected_length() const;

  std::string encoder_key_;
  std::string channel_;
  bool raw_ = false;
  int num_symbols_ = 0;
  std::optional<EncoderSpec> encoder_spec_;
  std::optional<TrackEncoder> heading_encoder_;
  std::optional<FeatureEncoder> feature_encoder_;
  std::vector<Scored> models_;  // sorted by name
  std::uint64_t revision_ = 0;
  std::uint64_t episode_ = 0;
  std::size_t length_ = 0;
  std::vector<int> history_;
  bool history_complete_ = true;
  std::uint64_t pending_failures_ = 0;
  EstimateRecord latest_;  ///< valid while has_latest_; its storage is reused by every event
  bool has_latest_ = false;
  // Buffers of the estimates, reused from event to event so that an event allocates nothing.
  std::vector<const registry::ScoringSession*> estimate_sessions_;
  std::vector<const std::string*> estimate_names_;
  std::vector<double> log_p_scratch_;
  std::vector<double> posterior_scratch_;
  std::vector<EstimateRecord> raw_estimates_;  ///< raw-sample plugins: the last sample's events
  SpotEvent spot_event_;
  // Continuous mode (recognition_.continuous() and not raw).
  RecognitionPolicy recognition_;
  double max_length_factor_ = 0.0;
  std::optional<Spotter> spotter_;
  std::vector<DetectionRecord> detections_;
  double last_event_time_ = 0.0;
};

}  // namespace augur::server
