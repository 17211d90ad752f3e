// agent_pages.cpp: choosing a shard's agents for a list_agents page and merging the shards' parts.
#include "agent_pages.hpp"

#include <algorithm>
#include <iterator>

namespace augur::server {
namespace {

/// The page's own text, with the longest next_agent_id: {"agents":[],"next_agent_id":N}.
constexpr std::size_t kPageFrameBytes =
    sizeof(R"({"agents":[]})") - 1 + sizeof(R"(,"next_agent_id":)") - 1 + 20;

/// Counts what the agents taken so far occupy in a page; an agent fits while the page stays
/// within the bounds, and the first one always does.
class PageBudget {
 public:
  PageBudget(std::size_t max_bytes, std::size_t max_agents, std::size_t extra_bytes = 0)
      : max_bytes_(max_bytes), max_agents_(max_agents), bytes_(kPageFrameBytes + extra_bytes) {}
  bool take(const AgentEntry& agent) {
    const std::size_t bytes = bytes_ + agent.json.size() + 1;  // and its comma
    if (agents_ > 0 && (agents_ >= max_agents_ || bytes > max_bytes_)) return false;
    bytes_ = bytes;
    ++agents_;
    return true;
  }

 private:
  std::size_t max_bytes_;
  std::size_t max_agents_;
  std::size_t bytes_;
  std::size_t agents_ = 0;
};

}  // namespace

AgentsPart agents_part(std::vector<std::uint64_t> agent_ids, std::uint64_t from_agent_id,
                       const std::function<std::string(std::uint64_t)>& describe,
                       std::size_t max_bytes, std::size_t max_agents) {
  AgentsPart part;
  agent_ids.erase(std::remove_if(agent_ids.begin(), agent_ids.end(),
                                 [from_agent_id](std::uint64_t id) { return id < from_agent_id; }),
                  agent_ids.end());
  // Only the max_agents smallest ids can be in the page; sort those alone.
  auto candidates_end = agent_ids.end();
  if (agent_ids.size() > max_agents) {
    candidates_end = agent_ids.begin() + static_cast<std::ptrdiff_t>(max_agents);
    std::nth_element(agent_ids.begin(), candidates_end, agent_ids.end());
    part.next_agent_id = *candidates_end;  // the smallest id after them
  }
  std::sort(agent_ids.begin(), candidates_end);
  PageBudget budget(max_bytes, max_agents);
  for (auto it = agent_ids.begin(); it != candidates_end; ++it) {
    AgentEntry agent{*it, describe(*it)};
    if (!budget.take(agent)) {
      part.next_agent_id = *it;
      break;
    }
    part.agents.push_back(std::move(agent));
  }
  return part;
}

std::string agents_page(std::vector<AgentsPart> parts, std::size_t max_bytes,
                        std::size_t max_agents, const std::string& extra_members) {
  // Past the smallest id a shard left out, the other shards' agents cannot be in this page:
  // the page would skip it.
  std::optional<std::uint64_t> next_agent_id;
  std::vector<AgentEntry> agents;
  for (auto& part : parts) {
    if (part.next_agent_id.has_value() && (!next_agent_id || *part.next_agent_id < *next_agent_id))
      next_agent_id = part.next_agent_id;
    std::move(part.agents.begin(), part.agents.end(), std::back_inserter(agents));
  }
  if (next_agent_id.has_value()) {
    agents.erase(
        std::remove_if(agents.begin(), agents.end(),
                       [&](const AgentEntry& agent) { return agent.agent_id >= *next_agent_id; }),
        agents.end());
  }
  std::sort(agents.begin(), agents.end(),
            [](const AgentEntry& a, const AgentEntry& b) { return a.agent_id < b.agent_id; });

  std::string page = R"({"agents":[)";
  PageBudget budget(max_bytes, max_agents, extra_members.size());
  for (std::size_t i = 0; i < agents.size(); ++i) {
    if (!budget.take(agents[i])) {
      next_agent_id = agents[i].agent_id;
      break;
    }
    if (i > 0) page += ',';
    page += agents[i].json;
  }
  page += ']';
  if (next_agent_id.has_value()) page += R"(,"next_agent_id":)" + std::to_string(*next_agent_id);
  page += extra_members;
  page += '}';
  return page;
}

}  // namespace augur::server
