// control_service.hpp: augurd's answers to rt/augur/control/request (exactly one reply per request).
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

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
/// ignored. The cache keeps the last kReplyCacheSize requests.
///
/// Permissions: a state-changing command (reset_agent) is executed only when it arrived on
/// rt/augur/control/admin_request, which DDS Security lets only the admin role write
/// (docs/security.md). On rt/augur/control/request it is refused with kReplyNotPermitted and
/// counted (not_permitted()).
///
/// handle() runs on the ingest thread; replies may be sent from worker threads.
class ControlService {
 public:
  static constexpr std::size_t kReplyCacheSize = 1024;

  /// The topic a request arrived on.
  enum class Channel { request, admin_request };

  /// Replies go to `replies` (augurd: its DaemonEndpoints).
  ControlService(ReplySink& replies, WorkerPool& pool, std::function<registry::Snapshot()> snapshot,
                 std::function<nlohmann::json()> stats);

  void handle(const dds::ControlRequest& request, Channel channel = Channel::request);

  /// State-changing requests refused because they did not come on the admin topic.
  std::uint64_t not_permitted() const { return not_permitted_.load(std::memory_order_relaxed); }

 private:
  using Key = std::pair<std::string, std::uint64_t>;
  struct Reply {
    int status_code = 0;
    std::string message;
    std::string payload;
  };
  void reply(const Key& key, int status_code, const std::string& message,
             const nlohmann::json& payload);
  /// Inserts `key` as in flight; false when it was seen before (the cached reply is resent).
  bool admit(const Key& key);
  /// Replies kReplyNotPermitted (and counts it) when `command` changes state and `channel` is
  /// not the admin topic; true when it did.
  bool refuse_unpermitted(const Key& key, const std::string& command, Channel channel);

  ReplySink& replies_;
  WorkerPool& pool_;
  std::function<registry::Snapshot()> snapshot_;
  std::function<nlohmann::json()> stats_;
  std::mutex mutex_;  // control path only: the cache is touched by ingest and worker threads
  std::map<Key, std::optional<Reply>> cache_;
  std::deque<Key> order_;
  std::atomic<std::uint64_t> not_permitted_{0};
};

}  // namespace augur::server
