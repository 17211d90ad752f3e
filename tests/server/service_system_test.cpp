// service_system_test.cpp: augurd as a service: signals, --check, logging format, config errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

// SIGTERM and SIGINT shut down gracefully (exit 0, "stopped" logged); every log line carries
// a journald priority prefix.
TEST(ServiceSystem, TermAndIntShutDownGracefully) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 111});
  for (int signal : {SIGTERM, SIGINT}) {
    Daemon daemon(85, models.path());
    TestBus bus(85);
    bus.wait_for_daemon();
    daemon.process().send(signal);
    ASSERT_EQ(daemon.process().wait(10s), 0) << daemon.log();
    const std::string log = daemon.log();
    EXPECT_THAT(log, HasSubstr(signal == SIGTERM ? "<5>received SIGTERM, shutting down"
                                                 : "<5>received SIGINT, shutting down"));
    EXPECT_THAT(log, HasSubstr("<5>augurd stopped"));
    std::istringstream lines(log);
    std::string line;
    while (std::getline(lines, line)) {
      ASSERT_GE(line.size(), 3u);
      EXPECT_EQ(line[0], '<') << line;
      EXPECT_EQ(line[2], '>') << line;
    }
  }
}

// augurd reports its state to systemd: READY=1 when serving, STATUS= lines, WATCHDOG=1 when
// WatchdogSec is set, RELOADING=1 with MONOTONIC_USEC and READY=1 again on SIGHUP, and
// STOPPING=1 on SIGTERM.
TEST(ServiceSystem, ReportsItsStateToSystemd) {
  TempDir models;
  TempDir run_dir;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 117});
  NotifySocket notify(run_dir.file("notify"));
  setenv("NOTIFY_SOCKET", run_dir.file("notify").c_str(), 1);
  setenv("WATCHDOG_USEC", "400000", 1);
  Daemon daemon(90, models.path());
  unsetenv("NOTIFY_SOCKET");
  unsetenv("WATCHDOG_USEC");
  std::string messages = notify.wait_for("WATCHDOG=1", 10s);
  EXPECT_THAT(messages, HasSubstr("READY=1"));
  EXPECT_THAT(messages, HasSubstr("STATUS=1 models (0 errors), 0 agents"));
  EXPECT_THAT(messages, HasSubstr("WATCHDOG=1"));
  daemon.process().send(SIGHUP);
  messages = notify.wait_for("MONOTONIC_USEC=", 10s);
  EXPECT_THAT(messages, HasSubstr("RELOADING=1\nMONOTONIC_USEC="));
  daemon.process().send(SIGTERM);
  messages = notify.wait_for("STOPPING=1", 10s);
  EXPECT_THAT(messages, HasSubstr("STOPPING=1"));
  EXPECT_EQ(daemon.process().wait(10s), 0);
}

// SIGHUP rescans the directory (picking up changes) and the daemon keeps serving.
TEST(ServiceSystem, HangupRescansTheModels) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 112});
  Daemon daemon(86, models.path());
  TestBus bus(86);
  bus.wait_for_daemon();
  write_model(models.file("beta.json"), {"beta", external_encoder(3), 2, 3, 113});
  daemon.process().send(SIGHUP);
  ASSERT_TRUE(bus.wait_for_catalog([](const nlohmann::json& c) { return c.at("models").size() == 2; }));
  ASSERT_TRUE(eventually([&] { return daemon.log().find("received SIGHUP, rescanning") != std::string::npos; }));
  EXPECT_TRUE(daemon.process().running());
  EXPECT_EQ(bus.control("stats").status_code, 0);
}

// --check validates the config and every model, prints them, and exits 0 only when all load.
TEST(ServiceSystem, CheckValidatesConfigAndModels) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 114});
  CommandResult good = run_daemon_to_exit({"--models", models.path(), "--check"});
  EXPECT_EQ(good.exit_code, 0) << good.err;
  EXPECT_THAT(good.out, HasSubstr("1 models loaded, 0 errors"));

  write_file(models.file("broken.json"), "[1, 2");
  CommandResult bad = run_daemon_to_exit({"--models", models.path(), "--check"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.out, HasSubstr("1 models loaded, 1 errors"));
  EXPECT_THAT(bad.out, HasSubstr("broken.json"));

  TempDir configs;
  write_file(configs.file("augurd.json"), R"({"models_dir": "/nowhere", "max_agentz": 5})");
  CommandResult typo = run_daemon_to_exit({"--config", configs.file("augurd.json"), "--check"});
  EXPECT_EQ(typo.exit_code, 1);
  EXPECT_THAT(typo.err, HasSubstr(configs.file("augurd.json") + ": /max_agentz: unknown setting [augur.server.103]"));

  CommandResult no_models = run_daemon_to_exit({"--domain", "86"});
  EXPECT_EQ(no_models.exit_code, 1);
  EXPECT_THAT(no_models.err,
              HasSubstr("<3>augurd: <command line>: /models_dir: no models directory: pass --models DIR "
                        "or set \"models_dir\" [augur.server.105]"));
}

// A config file sets the daemon up; flags override it.
TEST(ServiceSystem, ConfigFileAndFlagsCombine) {
  TempDir models;
  TempDir configs;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 115});
  write_file(configs.file("augurd.json"),
             nlohmann::json{{"_comment", "test"}, {"models_dir", models.path()}, {"domain", 3},
                            {"max_agents", 7}, {"episode", {{"standstill_time_s", 9.0}}}}
                 .dump());
  Daemon daemon(87, models.path(), {"--config", configs.file("augurd.json")});
  TestBus bus(87);
  bus.wait_for_daemon();  // --domain 87 overrode "domain": 3
  EXPECT_EQ(bus.stats().at("max_agents"), 7);
}

// publish-tracks feeds a JSON Lines file of tracks to augurd; watch --json prints the
// estimates; record captures them; replay publishes the recording again.
TEST(ServiceSystem, PublishTracksWatchRecordAndReplay) {
  TempDir models;
  TempDir files;
  write_model(models.file("square.json"), {"square", {{"name", "heading_change"}}, 2, 12, 116});
  Daemon daemon(88, models.path());
  TestBus bus(88);
  bus.wait_for_daemon();
  {
    std::ofstream out(files.file("tracks.jsonl"));
    const double pi = 3.14159265358979323846;
    double t = 100.0;
    for (int leg = 0; leg < 3; ++leg) {
      for (int i = 0; i < 40; ++i, t += 0.05) {
        const double sec = std::floor(t);
        out << nlohmann::json{{"header", {{"stamp", {{"sec", static_cast<int>(sec)}, {"nanosec", static_cast<long>(std::lround((t - sec) * 1e9)) % 1000000000}}}, {"frame_id", "map"}}},
                              {"tracks", {{{"agent_id", 42}, {"x", 0}, {"y", 0}, {"vx", 0.5 * std::cos(leg * pi / 2)}, {"vy", 0.5 * std::sin(leg * pi / 2)}}}}}
                   .dump()
            << "\n";
      }
    }
  }
  TempDir logs;
  Process watch({AUGUR_CLI_PATH, "watch", "--domain", "88", "--json", "--count", "2", "--duration", "20"},
                logs.file("watch.txt"));
  Process record({AUGUR_CLI_PATH, "record", "--domain", "88", "-o", files.file("session.jsonl"), "--duration", "12"},
                 logs.file("record.txt"));
  // A silent writer on rt/augur/likelihoods shows when watch and record (and this bus) subscribe.
  const dds::Qos qos = dds::estimate_writer_qos();
  const dds_entity_t probe = dds_create_writer(
      bus.participant().handle(),
      bus.participant().topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic), qos.get(), nullptr);
  ASSERT_TRUE(eventually([&] {
    dds_publication_matched_status_t status{};
    dds_get_publication_matched_status(probe, &status);
    return status.current_count >= 3;
  }, 15s));
  const CommandResult published = run_cli({"publish-tracks", files.file("tracks.jsonl"), "--domain", "88", "--rate",
                                           "0", "--json", "--subscribers", "2", "--wait", "10"});
  ASSERT_EQ(published.exit_code, 0) << published.err;
  EXPECT_EQ(nlohmann::json::parse(published.out).at("published"), 120);
  ASSERT_EQ(watch.wait(15s), 0);
  std::istringstream watched(watch.log());
  std::string line;
  int estimates = 0;
  while (std::getline(watched, line)) {
    const auto estimate = nlohmann::json::parse(line);
    EXPECT_EQ(estimate.at("agent_id"), 42);
    EXPECT_EQ(estimate.at("symbol"), 3);
    ++estimates;
  }
  EXPECT_EQ(estimates, 2);
  ASSERT_EQ(record.wait(15s), 0);
  std::ifstream recorded(files.file("session.jsonl"));
  std::map<std::string, int> topics;
  while (std::getline(recorded, line)) ++topics[nlohmann::json::parse(line).at("topic").get<std::string>()];
  EXPECT_EQ(topics["tracks"], 120);
  EXPECT_EQ(topics["likelihoods"], 2);
  EXPECT_GE(topics["models"], 1);

  // Replaying the recording's likelihoods reaches a subscriber on another domain.
  TestBus listener(89);
  const CommandResult replayed = run_cli({"replay", files.file("session.jsonl"), "--domain", "89", "--rate", "0", "--wait", "2"});
  ASSERT_EQ(replayed.exit_code, 0) << replayed.err;
  const auto replayed_estimates = listener.take_estimates(2, 5s);
  ASSERT_EQ(replayed_estimates.size(), 2u);
  EXPECT_EQ(replayed_estimates[0].at("agent_id"), 42);
}

}  // namespace
}  // namespace augur::test
