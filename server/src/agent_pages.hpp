// agent_pages.hpp: list_agents in pages: each shard's part from a cursor, and the page from them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace augur::server {

/// A list_agents reply (its payload_json) holds at most this many bytes, whatever the number of
/// agents: far below augurd's 1 MiB DDS sample limit (dds::kMaxSampleBytes). Only a page of one
/// agent whose encoders alone take more is larger (an agent is never split across pages).
inline constexpr std::size_t kAgentsPageBytes = 64 * 1024;
/// ... and at most this many agents (what one shard sorts per page, whatever its size).
inline constexpr std::size_t kAgentsPageAgents = 1024;

/// One agent of a page: its id and its JSON object, serialized.
struct AgentEntry {
  std::uint64_t agent_id = 0;
  std::string json;
};

/// What one shard contributes to a page: its agents with ids from the cursor on, in ascending
/// id order, as many as could be in the page; and the id of its first agent left out, if any.
struct AgentsPart {
  std::vector<AgentEntry> agents;
  std::optional<std::uint64_t> next_agent_id;
};

/// The part of a shard whose agents have the ids `agent_ids` (any order, each once): those
/// >= `from_agent_id`, smallest first, at most `max_agents` of them and no more than fit in a
/// page of `max_bytes` (at least one). `describe(id)` is called for those only and gives an
/// agent's JSON object, serialized.
AgentsPart agents_part(std::vector<std::uint64_t> agent_ids, std::uint64_t from_agent_id,
                       const std::function<std::string(std::uint64_t)>& describe,
                       std::size_t max_bytes = kAgentsPageBytes,
                       std::size_t max_agents = kAgentsPageAgents);

/// The reply's payload: {"agents": [...], "next_agent_id": N}, the shards' parts merged in
/// ascending id order and cut to `max_bytes` of JSON and `max_agents` agents (at least one
/// agent when there is any). next_agent_id, the id of the first agent not included, is present
/// only when more agents remain: every agent with an id below it is in this page or an earlier
/// one. `extra_members`, when not empty, is appended to the object as it is (e.g.
/// `,"shard":{"index":1,"count":3}`), and counted in `max_bytes`.
std::string agents_page(std::vector<AgentsPart> parts, std::size_t max_bytes = kAgentsPageBytes,
                        std::size_t max_agents = kAgentsPageAgents,
                        const std::string& extra_members = "");

}  // namespace augur::server
