// shard.hpp: one worker's share of the agents: their recognisers, episodes, limits and counters.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "agent_budget.hpp"
#include "agent_pages.hpp"
#include "agent_table.hpp"
#include "augur/registry/registry.hpp"
#include "config.hpp"
#include "counters.hpp"
#include "estimate.hpp"
#include "recognition_group.hpp"

namespace augur::server {

using SteadyTime = std::chrono::steady_clock::time_point;

/// One track of one sensor frame, addressed to the shard that owns the agent.
struct TrackInput {
  std::uint64_t agent_id = 0;
  double x = 0, y = 0, vx = 0, vy = 0;
  Stamp stamp;
  /// The frame's id, owned by the TrackBatch that carries the track (nullptr: "").
  const std::string* frame_id = nullptr;
  std::uint32_t trace_slot = 0;  ///< latency trace record of its frame (0: not traced)
  std::uint64_t source = 0;      ///< the publishing participant or identity (Shard, "Limits")
};

/// Tracks for one shard and the frame ids they point to. The ids are held once per input
/// sample and batch, not once per track: a reference count per track would be changed by the
/// ingest thread and again by the worker, moving its cache line between them for every track.
struct TrackBatch {
  std::vector<TrackInput> tracks;
  std::vector<std::shared_ptr<const std::string>> frame_ids;
  /// Adds a track of the frame `frame_id` (held here unless it is the last one held).
  void add(TrackInput track, const std::shared_ptr<const std::string>& frame_id) {
    if (frame_id != nullptr && (frame_ids.empty() || frame_ids.back() != frame_id))
      frame_ids.push_back(frame_id);
    track.frame_id = frame_id.get();
    tracks.push_back(track);
  }
};

/// One pre-encoded observation.
struct ObservationInput {
  std::uint64_t agent_id = 0;
  std::string channel;
  std::uint32_t symbol = 0;
  std::uint64_t sequence_number = 0;
  Stamp stamp;
  std::shared_ptr<const std::string> frame_id;
  std::uint32_t trace_slot = 0;  ///< latency trace record of its batch (0: not traced)
  std::uint64_t source = 0;      ///< the publishing participant or identity (Shard, "Limits")
};

class Shard;
/// Work that must run on the shard's own thread (control requests).
struct ShardTask {
  std::function<void(Shard&)> run;
};
struct CatalogUpdate {
  registry::Snapshot snapshot;
};
/// What a worker receives, in order. std::monostate asks the worker to stop.
using ShardMessage = std::variant<std::monostate, TrackBatch, std::vector<ObservationInput>,
                                  CatalogUpdate, ShardTask>;

/// The agents whose ids hash to this shard, and everything about them.
///
/// Episode rules (docs/operations.md, "Episodes"): an agent's recognisers restart when it is
/// first seen (a new track id), when its previous track sample is older than
/// track_lost_timeout_s, on reset_agent, and, in the "episodes" recognition mode only, when it
/// has stood still for standstill_time_s and, per encoder, when no model fits the newest symbol
/// or the episode outgrows max_length_factor · max T_i. In the "continuous" mode (the default)
/// the spotter finds behaviors in the stream instead (docs/recognition.md); a dropped agent's
/// instances under way end, and are published, first.
///
/// Limits: at most `max_agents` agents and none idle for longer than idle_timeout_s (wall
/// clock). When a new agent needs room, the least recently seen agent *of the source with the
/// most agents* is evicted (a source is what published the agent's latest input: the DDS
/// participant, or with DDS Security its authenticated identity, see Daemon::source_of; ties go
/// against the new agent's own source). One tracker that floods new agent ids thus evicts its
/// own agents, never those of other trackers, also when it spreads the flood over several
/// participants of one identity; with a single source this is plain least-recently-seen
/// eviction.
///
/// Bad input is counted in ShardCounters and dropped (Rejection); nothing here throws on input.
/// Not thread-safe: everything runs on the owning worker thread.
class Shard {
 public:
  /// `budget` bounds the agents of every shard that shares it (max_agents); it must outlive the
  /// shard.
  Shard(const DaemonConfig& config, AgentBudget& budget, EstimateSink& sink,
        ShardCounters& counters);

  /// Handles one message; `now` is the wall-clock time of receipt (for idle timeouts and LRU).
  void handle(ShardMessage& message, SteadyTime now);
  /// Drops agents idle for longer than idle_timeout_s.
  void expire_idle(SteadyTime now);

  std::size_t num_agents() const { return agents_.size(); }
  /// The latest estimate of each of the agent's encoders (JSON of BehaviorEstimate), or
  /// nothing when the agent is unknown. An empty array means no event yet in this episode.
  std::optional<nlohmann::json> latest_estimates(std::uint64_t agent_id) const;
  /// Restarts the agent's recognisers; returns the new episode per encoder, or nothing when
  /// the agent is unknown.
  std::optional<nlohmann::json> reset_agent(std::uint64_t agent_id);
  /// This shard's share of the list_agents page that starts at `from_agent_id`: its agents with
  /// ids from there on, smallest first, as many as could be in the page (agent_pages.hpp). One
  /// summary object per agent: id, episode and t per encoder, most likely behavior.
  AgentsPart list_agents(std::uint64_t from_agent_id) const;

 private:
  struct ChannelState {
    std::string channel;
    bool has_sequence = false;
    std::uint64_t last_sequence = 0;
    bool has_stamp = false;
    double last_stamp = 0.0;
  };
  struct Agent {
    SteadyTime last_seen;
    std::vector<RecognitionGroup> groups;
    std::uint64_t revision = 0;
    /// catalog_generation_ when the agent last got a group for every track-fed encoder.
    std::uint64_t track_groups_generation = 0;
    bool has_track_stamp = false;
    double last_track_stamp = 0.0;
    bool standing = false;
    double standing_since = 0.0;
    bool standstill_ended = false;
    std::vector<ChannelState> channels;
    /// Detections of groups removed with their models, waiting to be published.
    std::vector<DetectionRecord> ended_detections;
  };
  struct EncoderInfo {
    std::string key;
    std::optional<EncoderSpec> spec;
    std::string channel;
    bool track_fed = false;
  };

  void apply_catalog(registry::Snapshot snapshot);
  void handle_track(const TrackInput& track, SteadyTime now);
  void handle_observation(const ObservationInput& observation, SteadyTime now);
  using AgentSlot = AgentTable<Agent>::Slot;
  /// The agent in `slot` (found by the caller's one lookup), seen now from `source`; for
  /// AgentTable::kNone a new agent `agent_id`, made room for by eviction (the least recently
  /// seen agent of the source with the most agents, AgentTable::eviction_victim).
  Agent& touch(AgentSlot slot, std::uint64_t agent_id, SteadyTime now, std::uint64_t source);
  void sync_groups(Agent& agent);
  RecognitionGroup& group_for(Agent& agent, const EncoderInfo& info);
  void restart_all(Agent& agent, bool reset_encoders);
  void publish_detections(RecognitionGroup& group, std::uint64_t agent_id);
  void publish_detections(Agent& agent, std::uint64_t agent_id);
  /// Forgets the agent, first ending (and publishing) the instances under way.
  void drop_agent(AgentSlot slot);
  /// Evicts while the budget says this shard must (AgentBudget::must_evict): the least recently
  /// seen agent of the source with the most agents, ties going against `source`.
  void make_room(std::uint64_t source);
  static constexpr std::uint64_t kNoSource = 0;
  void publish(const EstimateRecord& estimate);
  void count_failures(std::uint64_t failures);

  EpisodePolicy policy_;
  RecognitionPolicy recognition_;
  AgentBudget& budget_;
  std::chrono::nanoseconds idle_timeout_;
  EstimateSink& sink_;
  ShardCounters& counters_;
  registry::Snapshot catalog_;
  std::vector<EncoderInfo> encoders_;
  std::uint64_t catalog_generation_ = 1;  ///< counts apply_catalog() calls (Agent's groups)
  /// The agents, least recently seen overall and per source (eviction and idle expiry).
  AgentTable<Agent> agents_;
};

}  // namespace augur::server
