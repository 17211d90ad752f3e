// agent_hash.hpp: spreads agent ids over a power of two or a small count (splitmix64's
// finaliser), for the worker an agent goes to and for AgentTable's buckets.
#pragma once

#include <cstdint>

namespace augur::server {

/// splitmix64's finaliser: a bijection on 64 bits in which sequential ids differ in every bit.
inline std::uint64_t spread_agent_id(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

}  // namespace augur::server
