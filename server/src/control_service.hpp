// control_service.hpp: augurd's answers to rt/augur/control/request (exactly one reply per
// request).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>

#include "agent_hash.hpp"
#include "augur/dds/topics.hpp"
#include "augur/registry/registry.hpp"
#include "reply_sink.hpp"
#include "worker_pool.hpp"

namespace augur::server {

/// Executes control requests and replies to the client that asked.
///
/// Commands (docs/protocol.md): list_models, get_estimate, list_agents, reset_agent, stats.
/// Agent commands run on the shard that owns the agent, in order with its data; list_agents
/// gathers every shard and replies when the last one has answered.
///
/// Exactly-once: requests are keyed by (client_id, sequence_number). A repeat of a request
/// already answered gets the cached reply again without being executed twice (a client
/// retries when its reply reader had not matched yet); a repeat of one still being executed is
/// ignored. The cache keeps the last kReplyCacheSize requests, and replies of at most
/// kReplyCacheBytes together (the oldest go first).
///
/// list_agents is paged (docs/protocol.md): agent_id is the cursor, and each shard hands in only
/// its smallest agents from there that could be in the page (agent_pages.hpp).
///
/// Permissions: a state-changing command (reset_agent) is executed only when it arrived on
/// rt/augur/control/admin_request, which DDS Security lets only the admin role write
/// (docs/security.md). On rt/augur/control/request it is refused with kReplyNotPermitted and
/// counted (not_permitted()).
///
/// Floods: each client id may send kClientRate requests a second (bursts of up to
/// kClientBurst), and all clients together kTotalRate (bursts of kTotalBurst). A request beyond
/// that is dropped unanswered and counted (rate_limited()); the client's own retry, 300 ms later
/// with the same sequence number, gets through once the flood stops. The table of clients is
/// bounded (kMaxClients; beyond it the idle ones go, then all), so a flood of made-up client ids
/// cannot grow it. A request with a client id or command longer than kMaxRequestStringBytes is
/// dropped and counted (too_large()).
///
/// Shards (config "shard", docs/protocol.md "Sharding"): where several augurd instances share
/// the agents, every instance reads every request. get_estimate and reset_agent are answered
/// only by the instance that owns the agent (the others drop them, uncached and unanswered);
/// list_agents pages and stats carry `"shard": {"index", "count"}`, so that a client gathers one
/// reply per shard (dds::ControlClient::request_shards); list_models and an unknown command are
/// answered by every instance (a client keeps the first reply).
///
/// handle() runs on the ingest thread; replies may be sent from worker threads.
class ControlService {
 public:
  static constexpr std::size_t kReplyCacheSize = 1024;
  /// What the cached replies may hold together: their client ids, messages and payloads.
  static constexpr std::size_t kReplyCacheBytes = std::size_t{32} << 20;
  static constexpr double kClientRate = 200.0;
  static constexpr double kClientBurst = 400.0;
  static constexpr double kTotalRate = 2000.0;
  static constexpr double kTotalBurst = 2000.0;
  static constexpr std::size_t kMaxClients = 4096;
  static constexpr std::size_t kMaxRequestStringBytes = 256;

  /// The topic a request arrived on.
  enum class Channel { request, admin_request };

  /// Replies go to `replies` (augurd: its DaemonEndpoints).
  /// `instance`: this augurd's shard (the default: unsharded, every agent).
  ControlService(ReplySink& replies, WorkerPool& pool, std::function<registry::Snapshot()> snapshot,
                 std::function<nlohmann::json()> stats, InstanceShard instance = {});

  void handle(const dds::ControlRequest& request, Channel channel = Channel::request);

  /// State-changing requests refused because they did not come on the admin topic.
  std::uint64_t not_permitted() const { return not_permitted_.load(std::memory_order_relaxed); }
  /// Requests dropped because their client, or all clients together, sent too many.
  std::uint64_t rate_limited() const { return rate_limited_.load(std::memory_order_relaxed); }
  /// Requests dropped because a string in them was longer than kMaxRequestStringBytes.
  std::uint64_t too_large() const { return too_large_.load(std::memory_order_relaxed); }
  /// Every request handed to handle(), dropped ones included.
  std::uint64_t received() const { return received_.load(std::memory_order_relaxed); }
  /// The requests in the reply cache (answered or in flight), and the bytes of their replies.
  std::size_t cached_requests() const;
  std::size_t cached_reply_bytes() const;

 private:
  using Key = std::pair<std::string, std::uint64_t>;
  using Clock = std::chrono::steady_clock;
  /// A token bucket: `tokens` requests may be sent now; it refills at its rate up to its burst.
  struct Bucket {
    double tokens = 0;
    Clock::time_point refilled;
  };
  /// Takes one token from `bucket` (refilled first); false when it is empty.
  static bool take_token(Bucket& bucket, double rate, double burst, Clock::time_point now);
  /// True when the client may send this request now (the ingest thread only).
  bool within_rate(const std::string& client_id, Clock::time_point now);
  struct Reply {
    int status_code = 0;
    std::string message;
    std::string payload;
  };
  /// What a cached reply counts against kReplyCacheBytes.
  static std::size_t bytes_of(const Key& key, const Reply& reply);
  void reply(const Key& key, int status_code, const std::string& message,
             const nlohmann::json& payload);
  /// The same with the payload already serialized.
  void reply_serialized(const Key& key, int status_code, const std::string& message,
                        std::string payload_json);
  /// Drops the oldest request from the cache (mutex_ held).
  void evict_oldest();
  /// Inserts `key` as in flight; false when it was seen before (the cached reply is resent).
  bool admit(const Key& key);
  /// Replies kReplyNotPermitted (and counts it) when `command` changes state and `channel` is
  /// not the admin topic; true when it did.
  bool refuse_unpermitted(const Key& key, const std::string& command, Channel channel);

  ReplySink& replies_;
  WorkerPool& pool_;
  std::function<registry::Snapshot()> snapshot_;
  std::function<nlohmann::json()> stats_;
  InstanceShard instance_;
  std::string page_shard_member_;  // appended to each list_agents page of a shard ("" unsharded)
  mutable std::mutex mutex_;       // control path only: the cache is touched by ingest and workers
  std::map<Key, std::optional<Reply>> cache_;
  std::deque<Key> order_;
  std::size_t cached_bytes_ = 0;  // bytes_of every reply in cache_
  std::atomic<std::uint64_t> not_permitted_{0};
  std::atomic<std::uint64_t> rate_limited_{0};
  std::atomic<std::uint64_t> too_large_{0};
  std::atomic<std::uint64_t> received_{0};
  std::unordered_map<std::string, Bucket> clients_;  // ingest thread only
  Bucket total_{kTotalBurst, Clock::now()};
};

}  // namespace augur::server
