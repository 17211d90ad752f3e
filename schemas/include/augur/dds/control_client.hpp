// control_client.hpp: the client side of augurd's request/reply over rt/augur/control/*.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "augur/dds/participant.hpp"

namespace augur::dds {

struct ControlResult {
  int status_code = 0;       ///< ReplyStatus; 0 = ok
  std::string message;       ///< "ok" or the error
  std::string payload_json;  ///< the result, JSON text
};

/// The replies of several augurd instances that share the agents (shards, docs/protocol.md
/// "Sharding") to one request: list_agents pages and stats carry `"shard": {"index", "count"}`.
struct ShardReplies {
  /// The shards there are, as the replies say; 1 for an unsharded augurd (or a reply without
  /// "shard", e.g. an error), 0 when no reply came.
  std::uint32_t count = 0;
  std::map<std::uint32_t, ControlResult> by_shard;  ///< each shard's reply, by its index
  /// Two replies named different shard counts (instances started with different --shard N), or
  /// an unsharded augurd answered besides shards: the replies cannot be put together.
  bool counts_disagree = false;

  bool complete() const { return count > 0 && by_shard.size() == count; }
  /// The shard indexes (below count) that did not reply.
  std::vector<std::uint32_t> missing() const;
};

/// Sends control requests to augurd and waits for the one reply meant for this client.
///
/// Every client has a unique id (host, pid and a random part). Replies travel on one shared
/// topic; this client keeps those that carry its id and the sequence number it is waiting for,
/// and drops every other (counted in foreign_replies_dropped()). A request that gets no reply
/// within retry_interval is sent again with the same sequence number: augurd answers a repeat
/// from its reply cache without executing it twice, and a late duplicate reply is dropped here.
/// That covers a reply writer that had not matched this client's reader yet.
///
/// State-changing commands (changes_state(): reset_agent) go to rt/augur/control/admin_request.
/// Its writer is made on first use; when DDS Security does not let this participant write that
/// topic (it is not `admin`), the request goes to rt/augur/control/request instead, where augurd
/// refuses it with kReplyNotPermitted and counts it (docs/security.md).
///
/// Not thread-safe: one request at a time per client.
///
/// Example:
///   augur::dds::Participant participant(60, "");
///   augur::dds::ControlClient client(participant);
///   auto reply = client.request(augur::dds::kListAgents, 0, std::chrono::seconds(5));
class ControlClient {
 public:
  explicit ControlClient(const Participant& participant);
  ~ControlClient();
  ControlClient(const ControlClient&) = delete;
  ControlClient& operator=(const ControlClient&) = delete;

  /// Waits until a daemon's control endpoints match this client's (true) or `timeout` passes.
  bool wait_for_daemon(std::chrono::milliseconds timeout) const;

  /// Sends one request and returns its reply, or nothing after `timeout`.
  std::optional<ControlResult> request(
      const std::string& command, std::uint64_t agent_id, std::chrono::milliseconds timeout,
      std::chrono::milliseconds retry_interval = std::chrono::milliseconds(300));

  /// Sends one request that every shard answers (list_agents, stats) and gathers the replies
  /// until one has come from each of the shards they name, or `timeout` (then what came). A
  /// reply without "shard" (an unsharded augurd, or an error reply) is the whole answer: it is
  /// returned alone, as shard 0 of 1. Unsharded, this is request() with one reply.
  ShardReplies request_shards(
      const std::string& command, std::uint64_t agent_id, std::chrono::milliseconds timeout,
      std::chrono::milliseconds retry_interval = std::chrono::milliseconds(300));

  const std::string& client_id() const { return client_id_; }
  std::uint64_t foreign_replies_dropped() const { return foreign_replies_dropped_; }

 private:
  void send(const std::string& command, std::uint64_t agent_id, std::uint64_t sequence_number);
  /// Sends the request (again every retry_interval) and hands each reply to it, in order of
  /// arrival, to `take` until `take` returns true (done) or `timeout` passes.
  void exchange(const std::string& command, std::uint64_t agent_id,
                std::chrono::milliseconds timeout, std::chrono::milliseconds retry_interval,
                const std::function<bool(ControlResult)>& take);
  /// The writer for `command`: the admin writer (made on first use) for state-changing
  /// commands when this participant may write the admin topic, the request writer otherwise.
  dds_entity_t writer_for(const std::string& command);

  std::string client_id_;
  std::uint64_t next_sequence_number_ = 1;
  std::uint64_t foreign_replies_dropped_ = 0;
  const Participant& participant_;
  dds_entity_t request_writer_ = 0;
  dds_entity_t admin_writer_ = 0;  // 0 until first needed; < 0 when security forbids it
  dds_entity_t reply_reader_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t reply_available_ = 0;
};

/// A client id unique to this process: "<host>/<pid>/<random hex>".
std::string make_client_id();

/// Every agent augurd tracks, however many: list_agents page by page (agent_id is the cursor,
/// each reply's next_agent_id the next page's; docs/protocol.md) until a reply has none. With
/// several shards every one answers each page with its own agents from the cursor: the round
/// keeps the agents below the smallest next_agent_id of them, which is the next cursor, so
/// every agent of every shard is listed exactly once.
/// Returns them as one reply: payload_json {"agents": [...]}, in ascending id order. An error
/// reply to any page is returned as it came; a reply that is not a page, or whose
/// next_agent_id is not above the cursor it answered, shards that did not all reply within
/// `timeout`, or shards that disagree on their count give kReplyInternalError instead (naming
/// the shards). Nothing when a page gets no reply at all within `timeout`.
std::optional<ControlResult> list_all_agents(ControlClient& client,
                                             std::chrono::milliseconds timeout);

/// stats from every augurd instance on the domain (`augur stats --json`, Python's
/// `Client.stats()`): the one reply of an unsharded augurd as it came; for shards one reply whose
/// payload_json is {"shard_count": N, "shards": [each shard's stats, by index], "missing_shards":
/// [the indexes that did not reply within `timeout`], "shard_counts_disagree": bool}, status ok.
/// A shard's error reply is returned as it came. Nothing when no reply came at all.
std::optional<ControlResult> stats_of_every_shard(ControlClient& client,
                                                  std::chrono::milliseconds timeout);

}  // namespace augur::dds
