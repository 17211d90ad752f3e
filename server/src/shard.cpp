// shard.cpp: per-agent routing, episode rules, input checks, LRU and idle limits of one worker.
#include "shard.hpp"

#include <algorithm>
#include <cmath>

#include "augur/core/json_numbers.hpp"
#include "estimate_message.hpp"
#include "latency_trace.hpp"

namespace augur::server {
namespace {

bool finite(double value) {
  return std::isfinite(value);
}

}  // namespace

Shard::Shard(const DaemonConfig& config, AgentBudget& budget, EstimateSink& sink,
             ShardCounters& counters)
    : policy_(config.episode),
      recognition_(config.recognition),
      budget_(budget),
      idle_timeout_(
          std::chrono::nanoseconds(static_cast<std::int64_t>(config.idle_timeout_s * 1e9))),
      sink_(sink),
      counters_(counters),
      catalog_(std::make_shared<const registry::Catalog>()) {}

void Shard::handle(ShardMessage& message, SteadyTime now) {
  make_room(kNoSource);  // agents beyond max_agents that other shards' new agents left here
  if (auto* batch = std::get_if<TrackBatch>(&message)) {
    for (const auto& track : batch->tracks) handle_track(track, now);
  } else if (auto* observations = std::get_if<std::vector<ObservationInput>>(&message)) {
    for (const auto& observation : *observations) handle_observation(observation, now);
  } else if (auto* update = std::get_if<CatalogUpdate>(&message)) {
    apply_catalog(std::move(update->snapshot));
  } else if (auto* task = std::get_if<ShardTask>(&message)) {
    task->run(*this);
  }
  counters_.agents.store(static_cast<std::uint32_t>(agents_.size()), std::memory_order_relaxed);
}

void Shard::apply_catalog(registry::Snapshot snapshot) {
  if (snapshot == nullptr) return;
  catalog_ = std::move(snapshot);
  ++catalog_generation_;
  encoders_.clear();
  for (const auto& key : catalog_->encoder_keys()) {
    EncoderInfo info;
    info.key = key;
    const auto models = catalog_->with_encoder(key);
    if (!models.empty()) info.spec = models.front()->encoder();
    if (info.spec.has_value()) info.channel = info.spec->observation_channel();
    info.track_fed =
        key == registry::kRawEncoderKey ||
        (info.spec.has_value() && (info.spec->tracks_based() || info.spec->feature_based()));
    encoders_.push_back(std::move(info));
  }
  // Every agent catches up now, so that a model deleted from the directory ends its sessions
  // at once (counted in sessions_ended, "model_removed") and what it had under way is published
  // as ended, also for agents that send nothing more.
  for (AgentSlot slot = agents_.most_recent(); slot != agents_.kNone; slot = agents_.older(slot)) {
    Agent& agent = agents_.value(slot);
    sync_groups(agent);
    publish_detections(agent, agents_.id(slot));
  }
}

Shard::Agent& Shard::touch(AgentSlot slot, std::uint64_t agent_id, SteadyTime now,
                           std::uint64_t source) {
  if (slot != agents_.kNone) {
    agents_.touch(slot, source);
    Agent& agent = agents_.value(slot);
    agent.last_seen = now;
    return agent;
  }
  budget_.add();
  make_room(source);
  Agent& agent = agents_.value(agents_.insert(agent_id, source));
  agent.last_seen = now;
  agent.revision = catalog_->revision;
  return agent;
}

RecognitionGroup& Shard::group_for(Agent& agent, const EncoderInfo& info) {
  for (auto& group : agent.groups) {
    if (group.encoder_key() == info.key) return group;
  }
  agent.groups.emplace_back(info.key, info.spec, *catalog_, recognition_,
                            policy_.max_length_factor);
  ShardCounters::bump(counters_.episodes_started);
  return agent.groups.back();
}

void Shard::sync_groups(Agent& agent) {
  if (agent.revision == catalog_->revision) return;
  agent.revision = catalog_->revision;
  const auto keys = catalog_->encoder_keys();
  std::uint64_t ended = 0;
  for (auto it = agent.groups.begin(); it != agent.groups.end();) {
    if (std::find(keys.begin(), keys.end(), it->encoder_key()) != keys.end()) {
      ended += it->reconcile(*catalog_);
      ++it;
      continue;
    }
    // Every model of this encoder is gone: its sessions end, and so does what was under way
    // (the detections wait in the group; keep them for the caller to publish).
    it->close();
    ended += it->num_models();
    for (auto& detection : it->take_detections()) agent.ended_detections.push_back(detection);
    it = agent.groups.erase(it);
  }
  counters_.add_sessions_ended(ended);
}

void Shard::restart_all(Agent& agent, bool reset_encoders) {
  for (auto& group : agent.groups) {
    group.restart(*catalog_, reset_encoders);
    ShardCounters::bump(counters_.episodes_started);
  }
}

void Shard::publish_detections(RecognitionGroup& group, std::uint64_t agent_id) {
  std::vector<DetectionRecord>& detections = group.pending_detections();
  for (auto& detection : detections) {
    detection.agent_id = agent_id;
    sink_.publish(detection);
    ShardCounters::bump(counters_.detections);
  }
  detections.clear();
}

void Shard::publish_detections(Agent& agent, std::uint64_t agent_id) {
  for (auto& detection : agent.ended_detections) {
    detection.agent_id = agent_id;
    sink_.publish(detection);
    ShardCounters::bump(counters_.detections);
  }
  agent.ended_detections.clear();
  for (auto& group : agent.groups) publish_detections(group, agent_id);
}

void Shard::drop_agent(AgentSlot slot) {
  Agent& agent = agents_.value(slot);
  for (auto& group : agent.groups) group.close();  // what is under way ends, and says so
  publish_detections(agent, agents_.id(slot));
  agents_.erase(slot);
  budget_.remove();
}

void Shard::make_room(std::uint64_t source) {
  while (budget_.must_evict(agents_.size())) {
    drop_agent(agents_.eviction_victim(source));
    ShardCounters::bump(counters_.agents_evicted);
  }
}

void Shard::publish(const EstimateRecord& estimate) {
  sink_.publish(estimate);
  ShardCounters::bump(counters_.estimates);
}

void Shard::count_failures(std::uint64_t failures) {
  for (std::uint64_t i = 0; i < failures; ++i) counters_.add(Rejection::scoring_failed);
}

void Shard::handle_track(const TrackInput& track, SteadyTime now) {
  trace::set_current(track.trace_slot);
  trace::mark(trace::kDequeued);
  ShardCounters::bump(counters_.tracks);
  if (!finite(track.x) || !finite(track.y) || !finite(track.vx) || !finite(track.vy)) {
    counters_.add(Rejection::track_not_finite);
    return;
  }
  if (track.stamp.nanosec >= 1000000000u) {
    counters_.add(Rejection::bad_stamp);
    return;
  }
  const double t = track.stamp.seconds();
  const AgentSlot slot = agents_.find(track.agent_id);  // the one lookup of this track
  if (slot != agents_.kNone) {
    const Agent& existing = agents_.value(slot);
    if (existing.has_track_stamp && t < existing.last_track_stamp) {
      counters_.add(Rejection::timestamp_backwards);
      return;
    }
  }
  Agent& agent = touch(slot, track.agent_id, now, track.source);
  sync_groups(agent);
  if (agent.track_groups_generation != catalog_generation_) {
    // Groups go only when the catalogue changes (sync_groups), so once per catalogue is enough.
    for (const auto& info : encoders_) {
      if (info.track_fed) group_for(agent, info);
    }
    agent.track_groups_generation = catalog_generation_;
  }
  if (agent.has_track_stamp && t - agent.last_track_stamp > policy_.track_lost_timeout_s) {
    restart_all(agent, true);  // the track was lost and found again
    publish_detections(agent, track.agent_id);
  }
  agent.has_track_stamp = true;
  agent.last_track_stamp = t;

  const double speed = std::hypot(track.vx, track.vy);
  if (speed < policy_.standstill_speed) {
    if (!agent.standing) {
      agent.standing = true;
      agent.standing_since = t;
      agent.standstill_ended = false;
    } else if (!recognition_.continuous() && !agent.standstill_ended &&
               t - agent.standing_since >= policy_.standstill_time_s) {
      agent.standstill_ended = true;
      restart_all(agent, true);
    }
  } else {
    agent.standing = false;
  }

  const TrackSample sample{t, track.x, track.y, track.vx, track.vy};
  static const std::string no_frame;
  const std::string& frame_id = track.frame_id != nullptr ? *track.frame_id : no_frame;
  for (auto& group : agent.groups) {
    if (!group.track_fed()) continue;
    std::uint64_t failures = 0;
    for (const auto& estimate : group.observe_sample(sample, track.stamp, frame_id, track.agent_id,
                                                     policy_, *catalog_, failures)) {
      publish(estimate);
    }
    publish_detections(group, track.agent_id);
    count_failures(failures);
  }
}

void Shard::handle_observation(const ObservationInput& observation, SteadyTime now) {
  trace::set_current(observation.trace_slot);
  trace::mark(trace::kDequeued);
  trace::mark(trace::kEncoded);  // pre-encoded
  ShardCounters::bump(counters_.observations);
  if (observation.stamp.nanosec >= 1000000000u) {
    counters_.add(Rejection::bad_stamp);
    return;
  }
  std::vector<const EncoderInfo*> targets;
  for (const auto& info : encoders_) {
    if (!info.channel.empty() && info.channel == observation.channel) targets.push_back(&info);
  }
  if (targets.empty()) {
    counters_.add(Rejection::unknown_encoder);
    return;
  }
  const bool in_range = std::any_of(targets.begin(), targets.end(), [&](const EncoderInfo* info) {
    return info->spec.has_value() &&
           observation.symbol < static_cast<std::uint32_t>(info->spec->alphabet_size());
  });
  if (!in_range) {
    counters_.add(Rejection::symbol_out_of_range);
    return;
  }
  const double t = observation.stamp.seconds();
  const AgentSlot slot = agents_.find(observation.agent_id);
  if (slot != agents_.kNone) {
    for (const auto& state : agents_.value(slot).channels) {
      if (state.channel != observation.channel) continue;
      if (state.has_stamp && t < state.last_stamp) {
        counters_.add(Rejection::timestamp_backwards);
        return;
      }
      if (state.has_sequence && observation.sequence_number <= state.last_sequence) {
        counters_.add(Rejection::sequence_repeated);
        return;
      }
    }
  }
  Agent& agent = touch(slot, observation.agent_id, now, observation.source);
  sync_groups(agent);
  ChannelState* state = nullptr;
  for (auto& candidate : agent.channels) {
    if (candidate.channel == observation.channel) state = &candidate;
  }
  if (state == nullptr) {
    agent.channels.push_back(ChannelState{observation.channel});
    state = &agent.channels.back();
  }
  if (state->has_sequence && observation.sequence_number > state->last_sequence + 1) {
    counters_.add(Rejection::sequence_gap);  // counted; the symbol is still scored
  }
  state->has_sequence = true;
  state->last_sequence = observation.sequence_number;
  state->has_stamp = true;
  state->last_stamp = t;

  static const std::string no_frame;
  const std::string& frame_id = observation.frame_id != nullptr ? *observation.frame_id : no_frame;
  for (const EncoderInfo* info : targets) {
    if (observation.symbol >= static_cast<std::uint32_t>(info->spec->alphabet_size())) continue;
    RecognitionGroup& group = group_for(agent, *info);
    std::uint64_t failures = 0;
    publish(group.observe_symbol(static_cast<int>(observation.symbol), observation.stamp, frame_id,
                                 observation.agent_id, policy_, *catalog_, failures));
    publish_detections(group, observation.agent_id);
    count_failures(failures);
  }
}

void Shard::expire_idle(SteadyTime now) {
  make_room(kNoSource);
  while (!agents_.empty()) {
    const AgentSlot oldest = agents_.least_recent();
    if (now - agents_.value(oldest).last_seen <= idle_timeout_) break;
    drop_agent(oldest);
    ShardCounters::bump(counters_.agents_expired);
  }
  counters_.agents.store(static_cast<std::uint32_t>(agents_.size()), std::memory_order_relaxed);
}

std::optional<nlohmann::json> Shard::latest_estimates(std::uint64_t agent_id) const {
  const AgentSlot slot = agents_.find(agent_id);
  if (slot == agents_.kNone) return std::nullopt;
  nlohmann::json estimates = nlohmann::json::array();
  for (const auto& group : agents_.value(slot).groups) {
    if (const EstimateRecord* latest = group.latest()) estimates.push_back(to_json(*latest));
  }
  return estimates;
}

std::optional<nlohmann::json> Shard::reset_agent(std::uint64_t agent_id) {
  const AgentSlot slot = agents_.find(agent_id);
  if (slot == agents_.kNone) return std::nullopt;
  Agent& agent = agents_.value(slot);
  sync_groups(agent);
  restart_all(agent, true);
  publish_detections(agent, agent_id);
  agent.standstill_ended = agent.standing;  // a standstill in progress does not restart again
  nlohmann::json episodes = nlohmann::json::object();
  for (const auto& group : agent.groups) episodes[group.encoder_name()] = group.episode();
  return nlohmann::json{{"agent_id", agent_id}, {"episodes", episodes}};
}

AgentsPart Shard::list_agents(std::uint64_t from_agent_id) const {
  std::vector<std::uint64_t> agent_ids;
  agent_ids.reserve(agents_.size());
  for (AgentSlot slot = agents_.most_recent(); slot != agents_.kNone; slot = agents_.older(slot)) {
    agent_ids.push_back(agents_.id(slot));
  }
  return agents_part(std::move(agent_ids), from_agent_id, [this](std::uint64_t agent_id) {
    const Agent& agent = agents_.value(agents_.find(agent_id));
    nlohmann::json encoders = nlohmann::json::array();
    for (const auto& group : agent.groups) {
      encoders.push_back(
          {{"encoder", group.encoder_name()},
           {"episode", group.episode()},
           {"t", group.length()},
           {"most_likely", group.latest() != nullptr ? group.latest()->most_likely : ""}});
    }
    return dump_json({{"agent_id", agent_id}, {"encoders", encoders}});
  });
}

}  // namespace augur::server
