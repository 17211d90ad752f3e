// agent_table_test.cpp: AgentTable (the shard's agents) against the std::list-based bookkeeping
// it replaced, on random inserts, touches, erases, evictions and expiries.
#include "agent_table.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <list>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using augur::server::AgentTable;

/// The shard's bookkeeping before AgentTable: a map of agents, a std::list LRU and one std::list
/// per source, with its eviction rule, step for step.
class ReferenceAgents {
 public:
  bool contains(std::uint64_t id) const { return agents_.count(id) > 0; }
  std::size_t size() const { return agents_.size(); }
  void insert(std::uint64_t id, std::uint64_t source, int value) {
    lru_.push_front(id);
    auto& list = sources_[source];
    list.push_front(id);
    agents_[id] = Agent{lru_.begin(), source, list.begin(), value};
  }
  void touch(std::uint64_t id, std::uint64_t source) {
    Agent& agent = agents_.at(id);
    lru_.splice(lru_.begin(), lru_, agent.lru);
    if (agent.source == source) {
      auto& list = sources_.at(source);
      list.splice(list.begin(), list, agent.source_lru);
      return;
    }
    auto& old_list = sources_.at(agent.source);
    old_list.erase(agent.source_lru);
    if (old_list.empty()) sources_.erase(agent.source);
    auto& list = sources_[source];
    list.push_front(id);
    agent.source = source;
    agent.source_lru = list.begin();
  }
  void erase(std::uint64_t id) {
    const auto it = agents_.find(id);
    lru_.erase(it->second.lru);
    auto& list = sources_.at(it->second.source);
    list.erase(it->second.source_lru);
    if (list.empty()) sources_.erase(it->second.source);
    agents_.erase(it);
  }
  std::uint64_t eviction_victim(std::uint64_t source) const {
    const auto own = sources_.find(source);
    const std::list<std::uint64_t>* largest = own != sources_.end() ? &own->second : nullptr;
    for (const auto& [other, agents] : sources_) {
      if (largest == nullptr || agents.size() > largest->size()) largest = &agents;
    }
    return largest->back();
  }
  std::uint64_t least_recent() const { return lru_.back(); }
  std::vector<std::uint64_t> by_recency() const { return {lru_.begin(), lru_.end()}; }
  int value(std::uint64_t id) const { return agents_.at(id).value; }
  std::uint64_t source(std::uint64_t id) const { return agents_.at(id).source; }
  std::size_t agents_of(std::uint64_t source) const {
    const auto it = sources_.find(source);
    return it != sources_.end() ? it->second.size() : 0;
  }

 private:
  struct Agent {
    std::list<std::uint64_t>::iterator lru;
    std::uint64_t source = 0;
    std::list<std::uint64_t>::iterator source_lru;
    int value = 0;
  };
  std::unordered_map<std::uint64_t, Agent> agents_;
  std::list<std::uint64_t> lru_;
  std::unordered_map<std::uint64_t, std::list<std::uint64_t>> sources_;
};

std::vector<std::uint64_t> by_recency(const AgentTable<int>& table) {
  std::vector<std::uint64_t> ids;
  for (auto slot = table.most_recent(); slot != table.kNone; slot = table.older(slot)) {
    ids.push_back(table.id(slot));
  }
  return ids;
}

/// Runs `steps` random operations on both, as the shard would (a lookup, then a touch or an
/// insert after evicting down to `max_agents`; now and then an expiry or a drop), checking
/// everything observable after each.
void run_random(unsigned seed, std::size_t steps, std::uint64_t id_range, std::uint64_t sources,
                std::size_t max_agents) {
  std::mt19937_64 rng(seed);
  AgentTable<int> table;
  ReferenceAgents reference;
  int next_value = 1;
  for (std::size_t step = 0; step < steps; ++step) {
    const std::string where = "seed " + std::to_string(seed) + ", step " + std::to_string(step);
    const std::uint64_t id = rng() % id_range;
    const std::uint64_t source = rng() % sources;
    const unsigned what = static_cast<unsigned>(rng() % 100);
    if (what < 80) {  // an input
      const auto slot = table.find(id);
      ASSERT_EQ(slot != table.kNone, reference.contains(id)) << where;
      if (slot != table.kNone) {
        ASSERT_EQ(table.value(slot), reference.value(id)) << where;
        table.touch(slot, source);
        reference.touch(id, source);
      } else {
        while (table.size() >= max_agents) {
          const auto victim = table.eviction_victim(source);
          ASSERT_NE(victim, table.kNone) << where;
          ASSERT_EQ(table.id(victim), reference.eviction_victim(source)) << where;
          reference.erase(table.id(victim));
          table.erase(victim);
        }
        const auto inserted = table.insert(id, source);
        table.value(inserted) = next_value;
        reference.insert(id, source, next_value);
        ++next_value;
      }
    } else if (what < 90 && !table.empty()) {  // the idle expiry takes the least recently seen
      const auto oldest = table.least_recent();
      ASSERT_EQ(table.id(oldest), reference.least_recent()) << where;
      reference.erase(table.id(oldest));
      table.erase(oldest);
    } else if (reference.contains(id)) {  // a drop by id
      table.erase(table.find(id));
      reference.erase(id);
    }
    ASSERT_EQ(table.size(), reference.size()) << where;
    ASSERT_EQ(by_recency(table), reference.by_recency()) << where;
    for (std::uint64_t s = 0; s < sources; ++s) {
      ASSERT_EQ(table.agents_of(s), reference.agents_of(s)) << where << ", source " << s;
      if (!table.empty()) {
        ASSERT_EQ(table.id(table.eviction_victim(s)), reference.eviction_victim(s))
            << where << ", source " << s;
      }
    }
    for (const std::uint64_t agent : reference.by_recency()) {
      const auto slot = table.find(agent);
      ASSERT_NE(slot, table.kNone) << where;
      ASSERT_EQ(table.id(slot), agent) << where;
      ASSERT_EQ(table.source(slot), reference.source(agent)) << where;
      ASSERT_EQ(table.value(slot), reference.value(agent)) << where;
    }
  }
}

TEST(AgentTable, MatchesTheListBookkeepingOnRandomOperations) {
  for (unsigned seed = 1; seed <= 20; ++seed) {
    run_random(seed, 3000, 64, 5, 24);  // many evictions, ties between sources
  }
}

TEST(AgentTable, MatchesWithOneSourceAndWithManyIds) {
  run_random(101, 5000, 1000, 1, 100);       // plain least-recently-seen eviction
  run_random(102, 5000, 1u << 20, 40, 300);  // sparse ids, the table grows and shrinks
  run_random(103, 5000, 200, 3, 1000);       // never full: expiry and drops only
}

TEST(AgentTable, ErasedSlotsAreReusedAndTheirValuesReleased) {
  AgentTable<std::vector<int>> table;
  const auto first = table.insert(7, 1);
  table.value(first).assign(1000, 3);
  table.erase(first);
  EXPECT_EQ(table.find(7), table.kNone);
  const auto second = table.insert(8, 1);
  EXPECT_EQ(second, first);
  EXPECT_TRUE(table.value(second).empty());
  EXPECT_EQ(table.eviction_victim(2), second);  // another source's only agent
}

TEST(AgentTable, FindsIdsThatCollideInTheTable) {
  AgentTable<int> table;
  // Enough ids for several rounds of growth; erase every other one and find the rest.
  for (std::uint64_t id = 0; id < 5000; ++id) table.value(table.insert(id * 1024, id % 3)) = 1;
  for (std::uint64_t id = 0; id < 5000; id += 2) table.erase(table.find(id * 1024));
  for (std::uint64_t id = 0; id < 5000; ++id) {
    EXPECT_EQ(table.find(id * 1024) != table.kNone, id % 2 == 1) << id;
  }
  EXPECT_EQ(table.size(), 2500u);
}

}  // namespace
