// control_system_test.cpp: request/reply: query, reset, agents, stats; concurrent and killed clients.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <thread>

#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

// query prints the agent's latest estimate; reset starts a new episode (query then has nothing
// until the next event); agents lists every agent; unknown agents give exit code 2.
TEST(ControlSystem, QueryResetAndAgentsGiveCorrectReplies) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 71});
  Daemon daemon(70, models.path());
  TestBus bus(70);
  bus.wait_for_daemon();
  bus.publish_observation(5, "test", 0, 1, 1.0);
  bus.publish_observation(5, "test", 2, 2, 2.0);
  bus.publish_observation(6, "test", 1, 1, 1.5);
  const auto estimates = bus.take_estimates(3);
  ASSERT_EQ(estimates.size(), 3u);
  nlohmann::json latest_of_5;
  for (const auto& estimate : estimates) {
    if (estimate.at("agent_id") == 5) latest_of_5 = estimate;
  }

  const CommandResult query = run_cli({"query", "5", "--domain", "70", "--json"});
  ASSERT_EQ(query.exit_code, 0) << query.err;
  EXPECT_EQ(nlohmann::json::parse(query.out), latest_of_5);

  const CommandResult agents = run_cli({"agents", "--domain", "70", "--json"});
  ASSERT_EQ(agents.exit_code, 0) << agents.err;
  std::vector<std::uint64_t> ids;
  const auto listed = nlohmann::json::parse(agents.out);
  for (const auto& agent : listed.at("agents")) ids.push_back(agent.at("agent_id"));
  std::sort(ids.begin(), ids.end());
  EXPECT_EQ(ids, (std::vector<std::uint64_t>{5, 6}));

  const CommandResult reset = run_cli({"reset", "5", "--domain", "70", "--json"});
  ASSERT_EQ(reset.exit_code, 0) << reset.err;
  const auto episodes = nlohmann::json::parse(reset.out).at("episodes");
  ASSERT_EQ(episodes.size(), 1u);
  EXPECT_EQ(episodes.begin().value(), 2);

  const CommandResult after_reset = run_cli({"query", "5", "--domain", "70"});
  EXPECT_EQ(after_reset.exit_code, 3);
  EXPECT_THAT(after_reset.err, HasSubstr("agent 5 has no estimate in this episode yet"));

  bus.publish_observation(5, "test", 1, 3, 3.0);
  const auto next = bus.take_estimates(1);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].at("episode"), 2);
  EXPECT_EQ(next[0].at("t"), 1);

  const CommandResult unknown = run_cli({"query", "999", "--domain", "70"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("unknown agent 999"));
  EXPECT_EQ(run_cli({"reset", "999", "--domain", "70"}).exit_code, 2);

  const CommandResult stats = run_cli({"stats", "--domain", "70", "--json"});
  ASSERT_EQ(stats.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(stats.out).at("observations_received"), 4);
}

// Two clients asking at the same time each get only their own replies: every reply names the
// agent its request asked about, and each client dropped replies meant for the other.
TEST(ControlSystem, ConcurrentClientsNeverSeeEachOthersReplies) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 72});
  Daemon daemon(71, models.path());
  TestBus bus(71);
  bus.wait_for_daemon();
  bus.publish_observation(1, "test", 0, 1, 1.0);
  bus.publish_observation(2, "test", 1, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(2).size(), 2u);

  struct Outcome {
    int mismatched = 0;
    int answered = 0;
    std::uint64_t foreign = 0;
  };
  auto client = [](std::uint64_t agent, Outcome& outcome) {
    dds::Participant participant(71, "");
    dds::ControlClient control(participant);
    control.wait_for_daemon(10s);
    for (int i = 0; i < 100; ++i) {
      const auto reply = control.request(dds::kGetEstimate, agent, 10s);
      if (!reply.has_value()) continue;
      ++outcome.answered;
      const auto payload = nlohmann::json::parse(reply->payload_json);
      if (payload.at("estimate").at("agent_id") != agent) ++outcome.mismatched;
    }
    outcome.foreign = control.foreign_replies_dropped();
  };
  Outcome first, second;
  std::thread a(client, 1, std::ref(first));
  std::thread b(client, 2, std::ref(second));
  a.join();
  b.join();
  EXPECT_EQ(first.answered, 100);
  EXPECT_EQ(second.answered, 100);
  EXPECT_EQ(first.mismatched, 0);
  EXPECT_EQ(second.mismatched, 0);
  EXPECT_GT(first.foreign + second.foreign, 0u);  // the shared reply topic really carried both

  // The same with separate CLI processes.
  for (int round = 0; round < 3; ++round) {
    CommandResult one, two;
    std::thread x([&] { one = run_cli({"query", "1", "--domain", "71", "--json"}); });
    std::thread y([&] { two = run_cli({"query", "2", "--domain", "71", "--json"}); });
    x.join();
    y.join();
    ASSERT_EQ(one.exit_code, 0) << one.err;
    ASSERT_EQ(two.exit_code, 0) << two.err;
    EXPECT_EQ(nlohmann::json::parse(one.out).at("agent_id"), 1);
    EXPECT_EQ(nlohmann::json::parse(two.out).at("agent_id"), 2);
  }
}

// Clients killed while their request is in flight (or while watching) leave the daemon
// serving: it still answers, still scores, and exits cleanly on SIGTERM.
TEST(ControlSystem, KilledClientDoesNotAffectTheDaemon) {
  TempDir models;
  TempDir logs;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 73});
  Daemon daemon(72, models.path(), kEpisodeMode);
  TestBus bus(72);
  bus.wait_for_daemon();
  bus.publish_observation(1, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);

  int index = 0;
  for (auto delay : {0ms, 20ms, 60ms, 120ms, 250ms}) {
    for (const char* command : {"query", "agents", "watch"}) {
      std::vector<std::string> argv{AUGUR_CLI_PATH, command};
      if (std::string(command) == "query") argv.push_back("1");
      argv.insert(argv.end(), {"--domain", "72"});
      Process client(argv, logs.file("client" + std::to_string(index++)));
      std::this_thread::sleep_for(delay);
      client.send(SIGKILL);
      client.wait(5s);
    }
  }
  ASSERT_TRUE(daemon.process().running()) << daemon.log();
  bus.publish_observation(1, "test", 1, 2, 2.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);
  const CommandResult query = run_cli({"query", "1", "--domain", "72", "--json"});
  ASSERT_EQ(query.exit_code, 0) << query.err;
  EXPECT_EQ(nlohmann::json::parse(query.out).at("t"), 2);
  daemon.process().send(SIGTERM);
  EXPECT_EQ(daemon.process().wait(10s), 0);
}

// An unknown command gets exactly one error reply that names the valid commands.
TEST(ControlSystem, UnknownCommandGetsAnErrorReply) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 74});
  Daemon daemon(73, models.path());
  TestBus bus(73);
  bus.wait_for_daemon();
  const auto reply = bus.control("launch_rockets");
  EXPECT_EQ(reply.status_code, dds::kReplyUnknownCommand);
  EXPECT_EQ(reply.message,
            "unknown command \"launch_rockets\" (expected list_models, get_estimate, list_agents, "
            "reset_agent or stats)");
  const auto models_reply = bus.control(dds::kListModels);
  EXPECT_EQ(models_reply.status_code, 0);
  EXPECT_EQ(nlohmann::json::parse(models_reply.payload_json).at("models").size(), 1u);
}

}  // namespace
}  // namespace augur::test
