// agent_hash.hpp: spreads agent ids over workers and buckets (splitmix64's finaliser), and names
// the augurd instance (shard) that owns an agent (MurmurHash3's fmix64, docs/protocol.md).
#pragma once

#include <cstdint>

namespace augur::server {

/// splitmix64's finaliser: a bijection on 64 bits in which sequential ids differ in every bit.
/// For the worker an agent goes to inside one augurd and for AgentTable's buckets; free to
/// change between releases (nothing outside one process depends on it).
inline std::uint64_t spread_agent_id(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

/// MurmurHash3's 64-bit finaliser (fmix64): the stable shard hash of an agent id. Part of the
/// protocol between augurd instances and their clients (docs/protocol.md, "Sharding"): it must
/// never change between releases or platforms. A different mixer from spread_agent_id, so that
/// an instance's agents still spread over its workers.
inline std::uint64_t shard_hash(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  x ^= x >> 33;
  return x;
}

/// The shard (augurd instance, 0..count-1) that owns `agent_id` among `count` instances:
/// shard_hash(agent_id) mod count. Every shard when `count` is 0 or 1 is shard 0.
inline std::uint32_t shard_of_agent(std::uint64_t agent_id, std::uint32_t count) {
  return count <= 1 ? 0 : static_cast<std::uint32_t>(shard_hash(agent_id) % count);
}

/// Which share of the agents one augurd instance handles: those whose shard_of_agent(id, count)
/// is `index` (config "shard", --shard K/N). count 1 (the default): every agent.
struct InstanceShard {
  std::uint32_t index = 0;
  std::uint32_t count = 1;

  bool sharded() const { return count > 1; }
  bool owns(std::uint64_t agent_id) const { return shard_of_agent(agent_id, count) == index; }
};

}  // namespace augur::server
