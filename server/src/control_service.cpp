// control_service.cpp: dispatching control requests to shards and caching their replies.
#include "control_service.hpp"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <iterator>
#include <memory>

#include "agent_pages.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/dds/input_limits.hpp"
#include "dds_endpoints.hpp"

namespace augur::server {

ControlService::ControlService(ReplySink& replies, WorkerPool& pool,
                               std::function<registry::Snapshot()> snapshot,
                               std::function<nlohmann::json()> stats, InstanceShard instance)
    : replies_(replies),
      pool_(pool),
      snapshot_(std::move(snapshot)),
      stats_(std::move(stats)),
      instance_(instance) {
  if (instance_.sharded()) {
    page_shard_member_ = R"(,"shard":{"index":)" + std::to_string(instance_.index) +
                         R"(,"count":)" + std::to_string(instance_.count) + "}";
  }
}

std::size_t ControlService::cached_requests() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cache_.size();
}

std::size_t ControlService::cached_reply_bytes() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cached_bytes_;
}

std::size_t ControlService::bytes_of(const Key& key, const Reply& reply) {
  return key.first.size() + reply.message.size() + reply.payload.size();
}

void ControlService::evict_oldest() {
  const auto it = cache_.find(order_.front());
  if (it != cache_.end()) {
    if (it->second.has_value()) cached_bytes_ -= bytes_of(it->first, *it->second);
    cache_.erase(it);
  }
  order_.pop_front();
}

bool ControlService::admit(const Key& key) {
  std::optional<Reply> cached;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = cache_.find(key);
    if (it == cache_.end()) {
      cache_.emplace(key, std::nullopt);
      order_.push_back(key);
      while (order_.size() > kReplyCacheSize) evict_oldest();
      return true;
    }
    cached = it->second;
  }
  if (cached.has_value()) {
    replies_.publish_reply(key.first, key.second, cached->status_code, cached->message,
                           cached->payload);
  }
  return false;
}

void ControlService::reply(const Key& key, int status_code, const std::string& message,
                           const nlohmann::json& payload) {
  reply_serialized(key, status_code, message, dump_json(payload));
}

void ControlService::reply_serialized(const Key& key, int status_code, const std::string& message,
                                      std::string payload_json) {
  Reply stored{status_code, message, std::move(payload_json)};
  // Cyclone refuses to write a sample above augurd's sample limit (dds::kMaxSampleBytes, in
  // both directions): say so instead of leaving the client to time out. No reply gets there
  // now that list_agents is paged, unless one agent's encoders alone took that much.
  constexpr std::size_t kReplyOverhead = 1024;  // the reply's other fields and CDR framing
  if (stored.payload.size() + key.first.size() + kReplyOverhead > dds::kMaxSampleBytes) {
    stored = Reply{dds::kReplyInternalError,
                   "the reply (" + std::to_string(stored.payload.size()) +
                       " bytes of JSON) exceeds augurd's DDS sample limit of " +
                       std::to_string(dds::kMaxSampleBytes) +
                       " bytes (Internal/MaxSampleSize, docs/operations.md)",
                   "{}"};
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto it = cache_.find(key);
    if (it != cache_.end()) {
      if (it->second.has_value()) cached_bytes_ -= bytes_of(key, *it->second);
      it->second = stored;
      cached_bytes_ += bytes_of(key, stored);
      // The oldest go first; never this one (a reply is far smaller than the bound).
      while (cached_bytes_ > kReplyCacheBytes && order_.front() != key) evict_oldest();
    }
  }
  replies_.publish_reply(key.first, key.second, stored.status_code, stored.message, stored.payload);
}

bool ControlService::refuse_unpermitted(const Key& key, const std::string& command,
                                        Channel channel) {
  if (channel == Channel::admin_request || !dds::changes_state(command.c_str())) return false;
  not_permitted_.fetch_add(1, std::memory_order_relaxed);
  reply(key, dds::kReplyNotPermitted,
        command + " changes state and is accepted only on " + dds::kControlAdminRequestTopic +
            ", which this client could not write (with DDS Security only the admin role may; "
            "see docs/security.md)",
        nlohmann::json::object());
  return true;
}

bool ControlService::take_token(Bucket& bucket, double rate, double burst, Clock::time_point now) {
  const double elapsed = std::chrono::duration<double>(now - bucket.refilled).count();
  bucket.tokens = std::min(burst, bucket.tokens + std::max(0.0, elapsed) * rate);
  bucket.refilled = now;
  if (bucket.tokens < 1.0) return false;
  bucket.tokens -= 1.0;
  return true;
}

bool ControlService::within_rate(const std::string& client_id, Clock::time_point now) {
  auto it = clients_.find(client_id);
  if (it == clients_.end()) {
    if (clients_.size() >= kMaxClients) {
      // Forget the clients whose buckets have refilled (they are idle: nothing is lost), and
      // all of them when that is not enough (a flood of made-up ids).
      const auto refill_time = std::chrono::duration<double>(kClientBurst / kClientRate);
      for (auto idle = clients_.begin(); idle != clients_.end();) {
        idle = now - idle->second.refilled >= refill_time ? clients_.erase(idle) : std::next(idle);
      }
      if (clients_.size() >= kMaxClients) clients_.clear();
    }
    it = clients_.emplace(client_id, Bucket{kClientBurst, now}).first;
  }
  // The client's own limit first, so that one client's flood does not use up the total.
  return take_token(it->second, kClientRate, kClientBurst, now) &&
         take_token(total_, kTotalRate, kTotalBurst, now);
}

void ControlService::handle(const dds::ControlRequest& request, Channel channel) {
  received_.fetch_add(1, std::memory_order_relaxed);
  const auto longer_than_allowed = [](const char* value) {
    return value != nullptr &&
           ::strnlen(value, kMaxRequestStringBytes + 1) > kMaxRequestStringBytes;
  };
  if (longer_than_allowed(request.client_id) || longer_than_allowed(request.command)) {
    too_large_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (!within_rate(request.client_id != nullptr ? request.client_id : "", Clock::now())) {
    rate_limited_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const Key key{request.client_id != nullptr ? request.client_id : "", request.sequence_number};
  const std::string command = request.command != nullptr ? request.command : "";
  // Another augurd instance owns the agent and answers for it (docs/protocol.md, "Sharding").
  if ((command == dds::kGetEstimate || command == dds::kResetAgent) &&
      !instance_.owns(request.agent_id))
    return;
  if (!admit(key)) return;
  if (refuse_unpermitted(key, command, channel)) return;
  const std::uint64_t agent_id = request.agent_id;

  if (command == dds::kListModels) {
    reply(key, dds::kReplyOk, "ok", catalog_to_json(*snapshot_()));
  } else if (command == dds::kStats) {
    reply(key, dds::kReplyOk, "ok", stats_());
  } else if (command == dds::kGetEstimate || command == dds::kResetAgent) {
    const bool reset = command == dds::kResetAgent;
    pool_.post(pool_.shard_of(agent_id), ShardTask{[this, key, agent_id, reset](Shard& shard) {
                 const auto result =
                     reset ? shard.reset_agent(agent_id) : shard.latest_estimates(agent_id);
                 if (!result.has_value()) {
                   reply(key, dds::kReplyUnknownAgent, "unknown agent " + std::to_string(agent_id),
                         nlohmann::json::object());
                 } else if (!reset && result->empty()) {
                   reply(
                       key, dds::kReplyNoEstimateYet,
                       "agent " + std::to_string(agent_id) + " has no estimate in this episode yet",
                       nlohmann::json::object());
                 } else if (reset) {
                   reply(key, dds::kReplyOk, "ok", *result);
                 } else {
                   // "estimate" is the most recent BehaviorEstimate; "estimates" the latest per
                   // encoder.
                   const nlohmann::json* newest = &result->front();
                   auto stamp_of = [](const nlohmann::json& e) {
                     const auto& stamp = e.at("header").at("stamp");
                     return std::make_pair(stamp.at("sec").get<std::int64_t>(),
                                           stamp.at("nanosec").get<std::int64_t>());
                   };
                   for (const auto& estimate : *result) {
                     if (stamp_of(estimate) > stamp_of(*newest)) newest = &estimate;
                   }
                   reply(key, dds::kReplyOk, "ok", {{"estimate", *newest}, {"estimates", *result}});
                 }
               }});
  } else if (command == dds::kListAgents) {
    // One page from the cursor agent_id: every shard hands in what of it could be its own,
    // and the last to answer merges the parts and cuts the page.
    struct Gather {
      std::mutex mutex;
      std::vector<AgentsPart> parts;
      std::size_t remaining;
    };
    auto gather = std::make_shared<Gather>();
    gather->remaining = pool_.size();
    for (std::size_t worker = 0; worker < pool_.size(); ++worker) {
      pool_.post(worker, ShardTask{[this, key, gather, agent_id](Shard& shard) {
                   AgentsPart part = shard.list_agents(agent_id);
                   std::vector<AgentsPart> parts;
                   bool last = false;
                   {
                     std::lock_guard<std::mutex> lock(gather->mutex);
                     gather->parts.push_back(std::move(part));
                     last = --gather->remaining == 0;
                     if (last) parts = std::move(gather->parts);
                   }
                   if (last) {
                     reply_serialized(key, dds::kReplyOk, "ok",
                                      agents_page(std::move(parts), kAgentsPageBytes,
                                                  kAgentsPageAgents, page_shard_member_));
                   }
                 }});
    }
  } else {
    reply(key, dds::kReplyUnknownCommand,
          "unknown command \"" + command +
              "\" (expected list_models, get_estimate, list_agents, reset_agent or stats)",
          nlohmann::json::object());
  }
}

}  // namespace augur::server
