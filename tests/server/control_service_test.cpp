// control_service_test.cpp: ControlService without DDS: list_agents's pages, the reply cache bound.
#include "control_service.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "agent_pages.hpp"

namespace augur::server {
// Named, not anonymous: the unit tests are unity-batched.
namespace control_service_test {

using nlohmann::json;
using namespace std::chrono_literals;

/// Every reply, from whichever thread sends it.
class RecordedReplies : public ReplySink {
 public:
  struct Sent {
    std::string client_id;
    int status_code = 0;
    std::string payload;
  };
  void publish_reply(const std::string& client_id, std::uint64_t sequence_number, int status_code,
                     const std::string&, const std::string& payload_json) override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      replies_.push_back({client_id, status_code, payload_json});
      last_[sequence_number] = replies_.back();
    }
    arrived_.notify_all();
  }
  /// The reply to `sequence_number`, waiting up to 10 s for it.
  Sent wait_for(std::uint64_t sequence_number) {
    std::unique_lock<std::mutex> lock(mutex_);
    arrived_.wait_for(lock, 10s, [&] { return last_.count(sequence_number) > 0; });
    return last_.count(sequence_number) > 0 ? last_.at(sequence_number) : Sent{"", -1, ""};
  }
  std::size_t count() {
    std::lock_guard<std::mutex> lock(mutex_);
    return replies_.size();
  }

 private:
  std::mutex mutex_;
  std::condition_variable arrived_;
  std::vector<Sent> replies_;
  std::map<std::uint64_t, Sent> last_;
};

class NoEstimates : public EstimateSink {
 public:
  void publish(const EstimateRecord&) override {}
  void publish(const DetectionRecord&) override {}
};

DaemonConfig with_workers(int workers) {
  DaemonConfig config;
  config.models_dir = "unused";
  config.workers = workers;
  config.max_agents = 100000;
  return config;
}

void send(ControlService& control, const std::string& client_id, std::uint64_t sequence_number,
          const char* command, std::uint64_t agent_id = 0) {
  dds::ControlRequest request{};
  request.client_id = const_cast<char*>(client_id.c_str());
  request.sequence_number = sequence_number;
  request.command = const_cast<char*>(command);
  request.agent_id = agent_id;
  control.handle(request);
}

TEST(ControlService, ListAgentsPagesEveryAgentOfEveryWorker) {
  NoEstimates estimates;
  WorkerPool pool(with_workers(3), estimates);
  RecordedReplies replies;
  ControlService control(
      replies, pool, [] { return registry::Snapshot{}; }, [] { return json::object(); });
  // 3,000 agents (no model is loaded: they have no encoders), scattered over the workers.
  std::set<std::uint64_t> sent;
  std::vector<TrackBatch> batches(pool.size());
  for (std::uint64_t i = 0; i < 3000; ++i) {
    const std::uint64_t id = 5 + i * 104729 % 1000003;
    TrackInput track;
    track.agent_id = id;
    batches[pool.shard_of(id)].add(track, nullptr);
    sent.insert(id);
  }
  for (std::size_t worker = 0; worker < pool.size(); ++worker)
    pool.post(worker, std::move(batches[worker]));

  std::vector<std::uint64_t> listed;
  std::uint64_t cursor = 0;
  std::uint64_t sequence_number = 1;
  std::size_t pages = 0;
  while (true) {
    send(control, "pager", sequence_number, dds::kListAgents, cursor);
    const RecordedReplies::Sent reply = replies.wait_for(sequence_number++);
    ASSERT_EQ(reply.status_code, dds::kReplyOk) << reply.payload;
    EXPECT_LE(reply.payload.size(), kAgentsPageBytes);
    const json page = json::parse(reply.payload);
    ++pages;
    EXPECT_LE(page.at("agents").size(), kAgentsPageAgents);
    for (const auto& agent : page.at("agents")) {
      listed.push_back(agent.at("agent_id"));
      EXPECT_EQ(agent.at("encoders"), json::array());
    }
    if (!page.contains("next_agent_id")) break;
    ASSERT_GT(page.at("next_agent_id").get<std::uint64_t>(), cursor);
    cursor = page.at("next_agent_id");
  }
  EXPECT_EQ(listed, std::vector<std::uint64_t>(sent.begin(), sent.end()));
  EXPECT_EQ(pages, 3u);  // 1,024 agents a page, each some 35 bytes: the count bounds them
}

TEST(ControlService, ListAgentsOfAnEmptyDaemonIsAnEmptyPage) {
  NoEstimates estimates;
  WorkerPool pool(with_workers(2), estimates);
  RecordedReplies replies;
  ControlService control(
      replies, pool, [] { return registry::Snapshot{}; }, [] { return json::object(); });
  send(control, "pager", 1, dds::kListAgents, 0);
  const RecordedReplies::Sent reply = replies.wait_for(1);
  EXPECT_EQ(reply.status_code, dds::kReplyOk);
  EXPECT_EQ(reply.payload, R"({"agents":[]})");
}

// Shard 1 of 3 (inline: each reply is sent within handle()): get_estimate and reset_agent of
// another shard's agent get no reply at all (its owner answers), its own agents' do; a
// list_agents page says which shard it is.
TEST(ControlService, AShardAnswersForItsOwnAgentsOnly) {
  NoEstimates estimates;
  WorkerPool pool(with_workers(0), estimates);
  RecordedReplies replies;
  ControlService control(
      replies, pool, [] { return registry::Snapshot{}; }, [] { return json::object(); },
      InstanceShard{1, 3});
  // agent 5 is shard 1 of 3, agent 1 shard 2 (docs/protocol.md, "Sharding").
  ASSERT_EQ(shard_of_agent(5, 3), 1u);
  ASSERT_EQ(shard_of_agent(1, 3), 2u);
  send(control, "shards", 1, dds::kGetEstimate, 1);
  send(control, "shards", 2, dds::kResetAgent, 1);
  EXPECT_EQ(replies.count(), 0u);
  send(control, "shards", 3, dds::kGetEstimate, 5);
  EXPECT_EQ(replies.wait_for(3).status_code, dds::kReplyUnknownAgent);
  send(control, "shards", 4, dds::kListAgents, 0);
  EXPECT_EQ(replies.wait_for(4).payload, R"({"agents":[],"shard":{"index":1,"count":3}})");
  EXPECT_EQ(replies.count(), 2u);
}

TEST(ControlService, ReplyCacheIsBoundedInBytes) {
  NoEstimates estimates;
  WorkerPool pool(with_workers(0), estimates);  // inline: each reply is sent within handle()
  RecordedReplies replies;
  std::atomic<int> executed{0};
  const std::string filler(256 * 1024, 'x');
  ControlService control(
      replies, pool, [] { return registry::Snapshot{}; },
      [&] {
        ++executed;
        return json{{"filler", filler}, {"call", executed.load()}};
      });
  // 200 replies of 256 KiB: 50 MiB, more than the cache may hold.
  for (std::uint64_t sequence_number = 1; sequence_number <= 200; ++sequence_number)
    send(control, "stats-client", sequence_number, dds::kStats);
  ASSERT_EQ(executed, 200);
  EXPECT_LE(control.cached_reply_bytes(), ControlService::kReplyCacheBytes);
  EXPECT_GT(control.cached_reply_bytes(), ControlService::kReplyCacheBytes - 2 * filler.size());
  EXPECT_LT(control.cached_requests(), 200u);
  EXPECT_GT(control.cached_requests(), 100u);

  // The newest is still answered from the cache, the same reply again, not executed twice.
  const std::string newest = replies.wait_for(200).payload;
  send(control, "stats-client", 200, dds::kStats);
  EXPECT_EQ(executed, 200);
  EXPECT_EQ(replies.count(), 201u);
  EXPECT_EQ(replies.wait_for(200).payload, newest);
  // The oldest went first: a repeat of it is a new request.
  send(control, "stats-client", 1, dds::kStats);
  EXPECT_EQ(executed, 201);
  EXPECT_LE(control.cached_reply_bytes(), ControlService::kReplyCacheBytes);
}

TEST(ControlService, ReplyCacheKeepsTheLastRequestsWhenRepliesAreSmall) {
  NoEstimates estimates;
  WorkerPool pool(with_workers(0), estimates);
  RecordedReplies replies;
  std::atomic<int> executed{0};
  ControlService control(
      replies, pool, [] { return registry::Snapshot{}; },
      [&] {
        return json{{"call", ++executed}};
      });
  // 1,100 requests from 11 clients (within each client's burst of 400).
  for (std::uint64_t sequence_number = 1; sequence_number <= 1100; ++sequence_number)
    send(control, "client-" + std::to_string(sequence_number % 11), sequence_number, dds::kStats);
  EXPECT_EQ(control.cached_requests(), ControlService::kReplyCacheSize);
  EXPECT_LT(control.cached_reply_bytes(), std::size_t{1} << 20);
  send(control, "client-0", 1100, dds::kStats);  // still cached
  EXPECT_EQ(executed, 1100);
}

}  // namespace control_service_test
}  // namespace augur::server
