// standby_system_test.cpp: a primary augurd and its hot standby (--standby) on loopback: the
// standby scores everything but writes nothing while the primary lives, takes over within the
// bound when the primary is killed (kill -9), and yields when a primary is back, without lasting
// duplicate estimates; and the same with DDS Security on. Domains 118 and 121 (free before these
// tests: grep of tests/, bench/, clients/).
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "failover_support.hpp"
#include "system_support.hpp"

namespace augur::test {
// A named namespace: the server system tests are unity-batched.
namespace standby {

constexpr std::uint32_t kStandbyDomain = 118;

std::vector<std::uint64_t> some_agents(std::size_t count) {
  std::vector<std::uint64_t> agents;
  for (std::size_t i = 0; i < count; ++i) agents.push_back(1001 + i);
  return agents;
}

std::vector<std::string> daemon_args(bool standby) {
  std::vector<std::string> args = kEpisodeMode;
  if (standby) args.push_back("--standby");
  return args;
}

/// Kills `primary` with kill -9 and runs the traffic for 3 s more: when it was killed, and the
/// first estimate of the standby after it (none: the standby never took over).
struct Takeover {
  FailoverTraffic::Clock::time_point killed;
  std::optional<FailoverTraffic::Clock::time_point> first;
};
Takeover kill_primary(Daemon& primary, FailoverTraffic& traffic,
                      const std::vector<std::uint64_t>& agents) {
  primary.process().send(SIGKILL);
  const auto killed = FailoverTraffic::Clock::now();
  traffic.run_for(3s);
  traffic.drain(300ms);
  return {killed, traffic.first_arrival_after(agents, killed)};
}

/// Augur's loopback-only config (config/cyclonedds-loopback.xml) with a DDS participant lease
/// of 3 s instead of Cyclone's 10 s. A primary killed with kill -9 stays matched to the test's
/// reliable writer until its lease expires, and its unacknowledged samples then hold the writer
/// up once they pass the history's high-water mark (docs/operations.md, "Hot standby"). With
/// 10 s that happened, at times, before the lease expired, while the test counted the rounds
/// after the primary's return.
std::string short_lease_config(const TempDir& dir) {
  const std::string path = dir.file("cyclonedds-short-lease.xml");
  write_file(path, R"(<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
      <LeaseDuration>3s</LeaseDuration>
    </Discovery>
  </Domain>
</CycloneDDS>
)");
  return path;
}

// The whole life of a standby on loopback, lease 0.5 s (the default).
TEST(StandbySystem, SilentWhileThePrimaryLivesTakesOverOnKillYieldsWhenItReturns) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 118});
  TempDir config_dir;
  const std::string dds_config = short_lease_config(config_dir);
  const auto args = [&](bool standby) {
    std::vector<std::string> with_config = daemon_args(standby);
    with_config.insert(with_config.end(), {"--dds-config", dds_config});
    return with_config;
  };
  auto primary = std::make_unique<Daemon>(kStandbyDomain, models.path(), args(false));
  Daemon standby(kStandbyDomain, models.path(), args(true));
  TestBus bus(kStandbyDomain, dds_config);
  StatusFrames status(bus.participant());
  ASSERT_NO_THROW(bus.wait_for_daemon(20s)) << primary->log() << standby.log();
  const std::vector<std::uint64_t> agents = some_agents(12);
  FailoverTraffic traffic(bus, agents);

  // Both score; only the primary writes: every estimate exactly once.
  traffic.run_for(3s);
  traffic.drain(300ms);
  const auto warm = traffic.tally(agents, 10, traffic.rounds());
  EXPECT_GT(warm.expected, 400u);
  EXPECT_EQ(warm.missing, 0u) << primary->log();
  EXPECT_EQ(warm.duplicated, 0u) << standby.log();
  EXPECT_TRUE(status.wait_for("augur/shard/0/1/standby/passive", 5s)) << standby.log();

  // kill -9: the standby's first estimate within the bound (lease 0.5 s, target <= 1 s), and
  // from then on every estimate exactly once.
  const Takeover takeover = kill_primary(*primary, traffic, agents);
  const auto& first = takeover.first;
  ASSERT_TRUE(first.has_value()) << "the standby never took over\n" << standby.log();
  const auto gap = std::chrono::duration_cast<std::chrono::milliseconds>(*first - takeover.killed);
  std::printf("takeover gap after kill -9 on loopback: %lld ms\n",
              static_cast<long long>(gap.count()));
  EXPECT_LE(gap.count(), 1000) << standby.log();
  EXPECT_GE(gap.count(), 300) << "taken over before the lease could have expired";
  const int after_gap = traffic.first_round_after(*first);
  const auto taken_over = traffic.tally(agents, after_gap, traffic.rounds());
  EXPECT_GT(taken_over.expected, 300u);
  EXPECT_EQ(taken_over.missing, 0u) << standby.log();
  EXPECT_EQ(taken_over.duplicated, 0u);
  const nlohmann::json stats = bus.stats();
  ASSERT_TRUE(stats.contains("failover")) << stats.dump();
  EXPECT_EQ(stats["failover"]["role"], "standby");
  EXPECT_EQ(stats["failover"]["active"], true);
  EXPECT_EQ(stats["failover"]["takeovers"], 1);
  EXPECT_EQ(stats["failover"]["yields"], 0);
  EXPECT_GT(stats["failover"]["estimates_withheld"].get<std::uint64_t>(), warm.expected / 2);
  EXPECT_TRUE(status.wait_for("augur/shard/0/1/standby/active", 5s));

  // A primary starts again: the standby yields at its first heartbeat; duplicates only in that
  // window, none once it has passed.
  primary = std::make_unique<Daemon>(kStandbyDomain, models.path(), args(false));
  const auto restarted = FailoverTraffic::Clock::now();
  traffic.run_for(6s);
  traffic.drain(300ms);
  EXPECT_TRUE(
      eventually([&] { return standby.log().find("yielding, passive") != std::string::npos; }, 5s))
      << standby.log();
  const int settled = traffic.first_round_after(restarted + 4s);
  const auto resumed = traffic.tally(agents, settled, traffic.rounds());
  EXPECT_GT(resumed.expected, 200u);
  EXPECT_EQ(resumed.missing, 0u) << primary->log() << standby.log();
  EXPECT_EQ(resumed.duplicated, 0u) << standby.log();
  EXPECT_TRUE(status.wait_for("augur/shard/0/1/standby/passive", 5s));
  const nlohmann::json primary_stats = bus.stats();
  EXPECT_EQ(primary_stats["failover"]["role"], "primary") << primary_stats.dump();
  EXPECT_GT(primary_stats["failover"]["heartbeats_sent"].get<std::uint64_t>(), 4u);
}

// With DDS Security on (the augurd role of one `augur security init` profile for both instances,
// the admin role for the test's client), started side by side: the secured handshake must not
// make the standby take over while the primary lives, and it takes over on kill -9 as without
// security. (The heartbeat topic is in the augurd role's permissions.)
TEST(StandbySystem, SecuredStandbyIsSilentBesideItsPrimaryAndTakesOverOnKill) {
  constexpr std::uint32_t kSecuredDomain = 121;
  const SecurityProfile profile;
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 121});
  const auto secured_args = [&](bool standby) {
    std::vector<std::string> args = daemon_args(standby);
    args.insert(args.end(), {"--dds-config", profile.config("augurd")});
    return args;
  };
  auto primary = std::make_unique<Daemon>(kSecuredDomain, models.path(), secured_args(false));
  Daemon standby(kSecuredDomain, models.path(), secured_args(true));
  TestBus bus(kSecuredDomain, profile.config("admin"));
  ASSERT_NO_THROW(bus.wait_for_daemon(30s)) << primary->log() << standby.log();
  const std::vector<std::uint64_t> agents = some_agents(8);
  FailoverTraffic traffic(bus, agents);
  traffic.run_for(3s);
  traffic.drain(300ms);
  const auto warm = traffic.tally(agents, 10, traffic.rounds());
  EXPECT_GT(warm.expected, 250u);
  EXPECT_EQ(warm.missing, 0u) << primary->log();
  EXPECT_EQ(warm.duplicated, 0u) << standby.log();
  EXPECT_EQ(standby.log().find("taking over"), std::string::npos) << standby.log();

  const Takeover takeover = kill_primary(*primary, traffic, agents);
  const auto& first = takeover.first;
  ASSERT_TRUE(first.has_value()) << "the secured standby never took over\n" << standby.log();
  const auto gap = std::chrono::duration_cast<std::chrono::milliseconds>(*first - takeover.killed);
  std::printf("takeover gap after kill -9, DDS Security on: %lld ms\n",
              static_cast<long long>(gap.count()));
  EXPECT_LE(gap.count(), 1000) << standby.log();
  const auto taken_over =
      traffic.tally(agents, traffic.first_round_after(*first), traffic.rounds());
  EXPECT_GT(taken_over.expected, 150u);
  EXPECT_EQ(taken_over.missing, 0u) << standby.log();
  EXPECT_EQ(taken_over.duplicated, 0u);
}

// A standby whose primary never comes takes over once the start grace (lease + 1 s) has passed,
// and not before; "standby_lease_s" sets the lease.
TEST(StandbySystem, AStandbyAloneTakesOverAfterItsStartGrace) {
  TempDir models;
  TempDir dir;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 118});
  write_file(dir.file("standby.json"), R"({"standby": true, "standby_lease_s": 0.2})");
  std::vector<std::string> args = daemon_args(false);
  args.insert(args.end(), {"--config", dir.file("standby.json")});
  const auto started = FailoverTraffic::Clock::now();
  Daemon standby(kStandbyDomain, models.path(), args);
  TestBus bus(kStandbyDomain);
  StatusFrames status(bus.participant());
  ASSERT_TRUE(status.wait_for("augur/shard/0/1/standby/active", 10s)) << standby.log();
  EXPECT_GE(FailoverTraffic::Clock::now() - started, 1200ms);
  const nlohmann::json stats = bus.stats();
  EXPECT_EQ(stats["failover"]["takeovers"], 1) << stats.dump();
  EXPECT_DOUBLE_EQ(stats["failover"]["lease_s"].get<double>(), 0.2);
  const std::vector<std::uint64_t> agents = some_agents(4);
  FailoverTraffic traffic(bus, agents);
  traffic.run_for(1s);
  traffic.drain(300ms);
  const auto tally = traffic.tally(agents, 0, traffic.rounds());
  EXPECT_EQ(tally.missing, 0u) << standby.log();
  EXPECT_EQ(tally.duplicated, 0u);
}

}  // namespace standby
}  // namespace augur::test
