// agent_pages_system_test.cpp: 10,000 agents (4 MB of JSON) in list_agents's pages (domain 179).
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <iostream>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
// A named namespace: the server system tests are unity-batched.
namespace agent_pages {

using nlohmann::json;

constexpr std::uint32_t kDomain = 179;
constexpr std::size_t kAgents = 10000;         // augurd's default max_agents
constexpr std::size_t kTracksPerFrame = 2500;  // TrackArray frames well within 4,096 tracks
constexpr int kFramesPerAgent = 3;
constexpr int kEncoders = 6;
/// The page bound of docs/protocol.md (list_agents): 64 KiB of payload_json.
constexpr std::size_t kPageBytes = 64 * 1024;
/// augurd's DDS sample limit (dds::kMaxSampleBytes): one reply with every agent would exceed it.
constexpr std::size_t kSampleLimitBytes = 1 << 20;

/// Six heading-change models, each with an encoder of its own (min_speed differs), so that an
/// agent has six recognisers and six entries in list_agents.
void write_six_encoder_models(const TempDir& models) {
  for (int i = 0; i < kEncoders; ++i) {
    const json encoder = {{"name", "heading_change"}, {"min_speed", 0.05 + 0.01 * i}};
    write_model(
        models.file("m" + std::to_string(i) + ".json"),
        {"model_" + std::to_string(i), encoder, 2, 12, 600 + static_cast<std::uint64_t>(i), 20.0});
  }
}

/// The ids of a page's agents, in the order listed.
std::vector<std::uint64_t> ids_of(const json& payload) {
  std::vector<std::uint64_t> ids;
  for (const auto& agent : payload.at("agents")) ids.push_back(agent.at("agent_id"));
  return ids;
}

TEST(AgentPagesSystem, TenThousandAgentsAreListedInPagesByTheCliAndPageByPage) {
  TempDir models;
  write_six_encoder_models(models);
  // augurd's default max_agents holds exactly the 10,000 agents, however unevenly the agent hash
  // splits them over the two workers (the bound is theirs together).
  Daemon daemon(kDomain, models.path(), {"--workers", "2"});
  TestBus bus(kDomain);
  bus.wait_for_daemon(30s);

  // Scattered ids (not 1..N), every one sent a few straight-line tracks.
  std::set<std::uint64_t> sent;
  std::vector<TestBus::TrackState> agents;
  for (std::uint64_t i = 0; i < kAgents; ++i) {
    const std::uint64_t id = 3 + i * 7919 % 1000003;
    sent.insert(id);
    agents.push_back({id, 0.0, static_cast<double>(i), 0.5, 0.0});
  }
  ASSERT_EQ(sent.size(), kAgents);
  for (int frame = 0; frame < kFramesPerAgent; ++frame) {
    for (std::size_t first = 0; first < agents.size(); first += kTracksPerFrame) {
      std::vector<TestBus::TrackState> tracks(
          agents.begin() + static_cast<std::ptrdiff_t>(first),
          agents.begin() +
              static_cast<std::ptrdiff_t>(std::min(agents.size(), first + kTracksPerFrame)));
      for (auto& track : tracks) track.x = 0.05 * frame;
      bus.publish_tracks(tracks, 100.0 + 0.1 * frame);
    }
  }
  ASSERT_TRUE(eventually(
      [&] {
        const json now = bus.stats();
        return now.at("tracks_received").get<std::uint64_t>() >= kAgents * kFramesPerAgent &&
               now.at("agents").get<std::uint64_t>() >= kAgents;
      },
      60s))
      << bus.stats().dump();
  const json stats = bus.stats();
  ASSERT_EQ(stats.at("agents"), kAgents) << stats.dump();
  ASSERT_EQ(stats.at("agents_evicted"), 0) << stats.dump();

  // Page by page: ascending ids, each page within the bound, the cursor always moving on.
  std::vector<std::uint64_t> paged;
  std::uint64_t cursor = 0;
  std::size_t pages = 0;
  std::size_t largest_page = 0;
  std::size_t total_bytes = 0;
  while (true) {
    const dds::ControlResult reply = bus.control(dds::kListAgents, cursor, 20s);
    ASSERT_EQ(reply.status_code, dds::kReplyOk) << reply.message;
    ++pages;
    largest_page = std::max(largest_page, reply.payload_json.size());
    total_bytes += reply.payload_json.size();
    EXPECT_LE(reply.payload_json.size(), kPageBytes);
    const json page = json::parse(reply.payload_json);
    const std::vector<std::uint64_t> ids = ids_of(page);
    ASSERT_FALSE(ids.empty());
    EXPECT_GE(ids.front(), cursor);
    for (const auto& agent : page.at("agents")) EXPECT_EQ(agent.at("encoders").size(), kEncoders);
    paged.insert(paged.end(), ids.begin(), ids.end());
    if (!page.contains("next_agent_id")) break;
    const std::uint64_t next = page.at("next_agent_id");
    ASSERT_GT(next, ids.back());
    ASSERT_LT(pages, kAgents) << "the pages do not end";
    cursor = next;
  }
  EXPECT_EQ(paged, std::vector<std::uint64_t>(sent.begin(), sent.end()));
  EXPECT_GT(total_bytes, 3 * kSampleLimitBytes) << "the agents would have fit in one reply";
  std::cout << "list_agents of " << kAgents << " agents: " << pages << " pages, " << total_bytes
            << " bytes of JSON, the largest page " << largest_page << " bytes\n";
  RecordProperty("pages", static_cast<int>(pages));
  RecordProperty("largest_page_bytes", static_cast<int>(largest_page));

  // The CLI follows the pages: one JSON object with every agent, and no cursor.
  const CommandResult listed =
      run_cli({"agents", "--domain", std::to_string(kDomain), "--json"}, 60s);
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_GT(listed.out.size(), 3 * kSampleLimitBytes);
  const json all = json::parse(listed.out);
  EXPECT_EQ(all.size(), 1u) << "only \"agents\"";
  EXPECT_FALSE(all.contains("next_agent_id"));
  EXPECT_EQ(ids_of(all), std::vector<std::uint64_t>(sent.begin(), sent.end()));

  const CommandResult text = run_cli({"agents", "--domain", std::to_string(kDomain)}, 60s);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  std::istringstream lines(text.out);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "10000 agents");
  std::set<std::uint64_t> printed;
  std::size_t rows = 0;
  while (std::getline(lines, line)) {
    printed.insert(std::stoull(line));
    ++rows;
  }
  EXPECT_EQ(rows, kAgents);
  EXPECT_EQ(printed, sent);

  daemon.process().send(SIGTERM);
  EXPECT_EQ(daemon.process().wait(20s), 0) << daemon.log();
}

/// Stands in for augurd's control endpoints: answers every list_agents request with one agent and
/// a next_agent_id that does not move on from 7, as a broken daemon could.
class StuckCursorDaemon {
 public:
  StuckCursorDaemon() {
    claim_domain(kDomain);
    participant_ = std::make_unique<dds::Participant>(kDomain, "");
    const dds::Qos qos = dds::control_qos();
    requests_ =
        dds::check(dds_create_reader(participant_->handle(),
                                     participant_->topic(&augur_msgs_msg_dds__ControlRequest__desc,
                                                         dds::kControlRequestTopic),
                                     qos.get(), nullptr),
                   "dds_create_reader(control/request)");
    replies_ = dds::check(
        dds_create_writer(
            participant_->handle(),
            participant_->topic(&augur_msgs_msg_dds__ControlReply__desc, dds::kControlReplyTopic),
            qos.get(), nullptr),
        "dds_create_writer(control/reply)");
    answering_ = std::thread([this] { answer_until_stopped(); });
  }
  ~StuckCursorDaemon() {
    stop_ = true;
    answering_.join();
  }
  /// The cursors asked for, in order.
  std::vector<std::uint64_t> cursors() {
    std::lock_guard<std::mutex> lock(mutex_);
    return cursors_;
  }

 private:
  void answer_until_stopped() {
    while (!stop_) {
      void* samples[16] = {};
      dds_sample_info_t infos[16];
      const int count = dds_take(requests_, samples, infos, 16, 16);
      for (int i = 0; i < count; ++i) {
        if (!infos[i].valid_data) continue;
        const auto* request = static_cast<const dds::ControlRequest*>(samples[i]);
        {
          std::lock_guard<std::mutex> lock(mutex_);
          cursors_.push_back(request->agent_id);
        }
        const std::string payload = R"({"agents":[{"agent_id":)" +
                                    std::to_string(request->agent_id + 1) +
                                    R"(,"encoders":[]}],"next_agent_id":7})";
        dds::ControlReply reply{};
        reply.client_id = request->client_id;
        reply.sequence_number = request->sequence_number;
        reply.status_code = dds::kReplyOk;
        reply.message = const_cast<char*>("ok");
        reply.payload_json = const_cast<char*>(payload.c_str());
        dds_write(replies_, &reply);
      }
      if (count > 0) dds_return_loan(requests_, samples, count);
      std::this_thread::sleep_for(2ms);
    }
  }

  std::unique_ptr<dds::Participant> participant_;
  dds_entity_t requests_ = 0;
  dds_entity_t replies_ = 0;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::vector<std::uint64_t> cursors_;
  std::thread answering_;
};

// A daemon whose next_agent_id does not move on ends `augur agents` with an error, not a loop.
TEST(AgentPagesSystem, ACursorThatDoesNotMoveOnIsAnError) {
  StuckCursorDaemon daemon;
  const CommandResult listed =
      run_cli({"agents", "--domain", std::to_string(kDomain), "--json"}, 30s);
  EXPECT_EQ(listed.exit_code, 1) << listed.out << listed.err;
  EXPECT_NE(listed.out.find("next_agent_id 7, not above the cursor"), std::string::npos)
      << listed.out;
  const std::vector<std::uint64_t> cursors = daemon.cursors();
  ASSERT_GE(cursors.size(), 2u);
  EXPECT_EQ(cursors.front(), 0u);
  EXPECT_EQ(cursors.back(), 7u);
  EXPECT_LE(cursors.size(), 6u) << "one request a page, and retries";
}

}  // namespace agent_pages
}  // namespace augur::test
