// agent_pages_test.cpp: list_agents's pages: each shard's part from a cursor, their merge and cut.
#include "agent_pages.hpp"

#include <gtest/gtest.h>

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <vector>

namespace augur::server {
// Named, not anonymous: the unit tests are unity-batched.
namespace agent_pages_test {

using nlohmann::json;

/// Agents spread over shards as augurd's would be, each with a JSON summary of a chosen size.
class FakeShards {
 public:
  explicit FakeShards(std::size_t shards) : ids_(shards) {}
  /// Agent `id` on shard `shard`, whose summary is about `bytes` long.
  void add(std::size_t shard, std::uint64_t id, std::size_t bytes = 60) {
    ids_[shard].push_back(id);
    json summary = {{"agent_id", id}, {"encoders", json::array()}};
    const std::size_t base = summary.dump().size() + sizeof(R"(,"pad":"")") - 1;
    summary["pad"] = std::string(bytes > base ? bytes - base : 0, 'x');
    summaries_[id] = summary.dump();
  }
  /// The page from `cursor`, as ControlService makes it; counts the summaries made.
  json page(std::uint64_t cursor, std::size_t max_bytes, std::size_t max_agents,
            std::string* text = nullptr) {
    std::vector<AgentsPart> parts;
    for (const auto& ids : ids_) {
      parts.push_back(agents_part(
          ids, cursor,
          [this](std::uint64_t id) {
            ++described;
            return summaries_.at(id);
          },
          max_bytes, max_agents));
    }
    const std::string payload = agents_page(std::move(parts), max_bytes, max_agents);
    if (text != nullptr) *text = payload;
    return json::parse(payload);
  }
  std::set<std::uint64_t> all_ids() const {
    std::set<std::uint64_t> all;
    for (const auto& ids : ids_) all.insert(ids.begin(), ids.end());
    return all;
  }
  std::size_t described = 0;

 private:
  std::vector<std::vector<std::uint64_t>> ids_;
  std::map<std::uint64_t, std::string> summaries_;
};

std::vector<std::uint64_t> ids_of(const json& page) {
  std::vector<std::uint64_t> ids;
  for (const auto& agent : page.at("agents")) ids.push_back(agent.at("agent_id"));
  return ids;
}

/// Follows the pages from `cursor`; checks each page's bounds and cursor.
std::vector<std::uint64_t> every_page(FakeShards& shards, std::uint64_t cursor,
                                      std::size_t max_bytes, std::size_t max_agents,
                                      std::size_t* pages = nullptr) {
  std::vector<std::uint64_t> listed;
  for (std::size_t page_count = 1;; ++page_count) {
    std::string text;
    const json page = shards.page(cursor, max_bytes, max_agents, &text);
    const std::vector<std::uint64_t> ids = ids_of(page);
    EXPECT_LE(ids.size(), max_agents);
    if (ids.size() > 1) {
      EXPECT_LE(text.size(), max_bytes) << text;
    }
    for (std::uint64_t id : ids) EXPECT_GE(id, cursor);
    listed.insert(listed.end(), ids.begin(), ids.end());
    if (!page.contains("next_agent_id")) {
      if (pages != nullptr) *pages = page_count;
      return listed;
    }
    const std::uint64_t next = page.at("next_agent_id");
    EXPECT_FALSE(ids.empty());
    if (!ids.empty()) {
      EXPECT_GT(next, ids.back());
    }
    if (next <= cursor || page_count > 100000) {
      ADD_FAILURE() << "the cursor did not move on from " << cursor;
      return listed;
    }
    cursor = next;
  }
}

TEST(AgentPages, EveryAgentOfEveryShardOnceInAscendingOrder) {
  FakeShards shards(3);
  std::set<std::uint64_t> sent;
  for (std::uint64_t i = 0; i < 500; ++i) {
    const std::uint64_t id = 1 + i * 7919 % 100003;  // scattered, not in order
    shards.add(i % 3 == 0 ? 0 : (i % 5 == 0 ? 2 : 1), id, 40 + (i * 37) % 200);
    sent.insert(id);
  }
  std::size_t pages = 0;
  const std::vector<std::uint64_t> listed = every_page(shards, 0, 2000, 1024, &pages);
  EXPECT_EQ(listed, std::vector<std::uint64_t>(sent.begin(), sent.end()));
  EXPECT_GT(pages, 20u);  // some 60,000 bytes of summaries in pages of 2,000
}

TEST(AgentPages, CursorInTheMiddleStartsAtTheFirstIdNotBelowIt) {
  FakeShards shards(2);
  for (std::uint64_t id = 10; id <= 200; id += 10) shards.add(id % 20 == 0 ? 0 : 1, id);
  const json page = shards.page(95, 1 << 16, 1024);
  EXPECT_EQ(ids_of(page),
            (std::vector<std::uint64_t>{100, 110, 120, 130, 140, 150, 160, 170, 180, 190, 200}));
  EXPECT_FALSE(page.contains("next_agent_id"));
  // From an id that is there, and across several pages.
  std::vector<std::uint64_t> expected;
  for (std::uint64_t id = 70; id <= 200; id += 10) expected.push_back(id);
  EXPECT_EQ(every_page(shards, 70, 300, 1024), expected);
  EXPECT_EQ(ids_of(shards.page(201, 1 << 16, 1024)), std::vector<std::uint64_t>{});
}

TEST(AgentPages, PagesAreCutAtTheAgentCount) {
  FakeShards shards(2);
  std::set<std::uint64_t> sent;
  for (std::uint64_t id = 1; id <= 50; ++id) {
    shards.add(id % 2, id, 30);
    sent.insert(id);
  }
  const json first = shards.page(0, 1 << 16, 8);
  EXPECT_EQ(ids_of(first), (std::vector<std::uint64_t>{1, 2, 3, 4, 5, 6, 7, 8}));
  EXPECT_EQ(first.at("next_agent_id"), 9u);
  // Each shard describes only the agents that could be in the page, not all of its own.
  EXPECT_LE(shards.described, 2u * 8u);
  std::size_t pages = 0;
  EXPECT_EQ(every_page(shards, 0, 1 << 16, 8, &pages),
            std::vector<std::uint64_t>(sent.begin(), sent.end()));
  EXPECT_EQ(pages, 7u);
}

TEST(AgentPages, AnAgentLargerThanAPageHasAPageOfItsOwn) {
  FakeShards shards(2);
  shards.add(0, 1, 100);
  shards.add(1, 2, 100);
  shards.add(0, 3, 5000);  // its encoders alone are larger than a page
  shards.add(1, 4, 100);
  shards.add(1, 5, 100);
  std::string text;
  const json first = shards.page(0, 1000, 1024, &text);
  EXPECT_EQ(ids_of(first), (std::vector<std::uint64_t>{1, 2}));
  EXPECT_EQ(first.at("next_agent_id"), 3u);
  EXPECT_LE(text.size(), 1000u);
  const json large = shards.page(3, 1000, 1024);
  EXPECT_EQ(ids_of(large), std::vector<std::uint64_t>{3});
  EXPECT_EQ(large.at("next_agent_id"), 4u);
  const json last = shards.page(4, 1000, 1024);
  EXPECT_EQ(ids_of(last), (std::vector<std::uint64_t>{4, 5}));
  EXPECT_FALSE(last.contains("next_agent_id"));
}

TEST(AgentPages, AShardThatStopsEarlyCutsThePageWhereItStopped) {
  // Shard 0's agents are large, shard 1's small and above them: the page must not run on into
  // shard 1's agents past the one shard 0 left out (that agent would be skipped).
  FakeShards shards(2);
  shards.add(0, 1, 600);
  shards.add(0, 2, 600);
  shards.add(1, 10, 40);
  shards.add(1, 11, 40);
  const json first = shards.page(0, 1000, 1024);
  EXPECT_EQ(ids_of(first), std::vector<std::uint64_t>{1});
  EXPECT_EQ(first.at("next_agent_id"), 2u);
  EXPECT_EQ(every_page(shards, 0, 1000, 1024), (std::vector<std::uint64_t>{1, 2, 10, 11}));
}

TEST(AgentPages, NoAgentsIsAnEmptyListWithoutNextAgentId) {
  FakeShards shards(4);
  std::string text;
  shards.page(0, kAgentsPageBytes, kAgentsPageAgents, &text);
  EXPECT_EQ(text, R"({"agents":[]})");
  EXPECT_EQ(agents_page({}), R"({"agents":[]})");
}

TEST(AgentPages, ThePageIsTheJsonOfOneObject) {
  FakeShards shards(1);
  shards.add(0, 7, 60);
  shards.add(0, 8, 60);
  std::string text;
  const json page = shards.page(0, 100, 1024, &text);
  EXPECT_EQ(ids_of(page), std::vector<std::uint64_t>{7});
  EXPECT_EQ(text.rfind(R"({"agents":[{"agent_id":7,)", 0), 0u) << text;
  EXPECT_EQ(text.substr(text.size() - 20), R"(],"next_agent_id":8})");
}

}  // namespace agent_pages_test
}  // namespace augur::server
