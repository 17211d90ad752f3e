// failover_system_test.cpp: sharding and hot standby across separate "hosts": every augurd and
// the client in a network namespace of its own (NamespaceNetwork: one bridge, veth pairs,
// 198.51.100.0/24 inside the namespaces only), DDS on that one interface with unicast peers and
// no multicast. Three shards plus a standby of shard 1: each agent estimated exactly once; kill
// -9 of a primary and a cut link (ip link set down): the standby takes over within the bound,
// and after a mended link no duplicates last; a shard that restarts resumes its agents.
// Domain 119 (free before this test: grep of tests/, bench/, clients/). Needs root; skipped
// otherwise.
#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "failover_support.hpp"
#include "netns_support.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

constexpr std::uint32_t kFailoverDomain = 119;
constexpr std::uint32_t kShards = 3;
constexpr std::uint32_t kStandbyShard = 1;
constexpr std::size_t kClientHost = 0;
constexpr std::size_t kStandbyHost = 1 + kShards;  // hosts 1..3: the primaries of shards 0..2
constexpr std::size_t kHosts = 2 + kShards;
/// The bound the tests hold takeover to (docs/operations.md: lease + a poll, target <= 1 s).
constexpr long kTakeoverBoundMs = 1000;

/// Five hosts: the client (0), the primaries of shards 0..2 (1..3) and the standby of shard 1
/// (4), each augurd in the "episodes" mode with one model on channel "test".
class FailoverHosts {
 public:
  FailoverHosts() : network_("fo", kHosts) {
    if (!network_.failure().empty()) return;
    write_model(models_.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 119});
    for (std::size_t host = 0; host < kHosts; ++host)
      configs_.push_back(network_.dds_config(dir_, host));
  }
  const NamespaceNetwork& network() const { return network_; }
  NamespaceNetwork& network() { return network_; }
  std::size_t host_of_primary(std::uint32_t shard) const { return 1 + shard; }

  /// Starts the augurd of `host` (a primary of shard host - 1, or the standby).
  std::unique_ptr<HostedProcess> start(std::size_t host) {
    const bool standby = host == kStandbyHost;
    const std::uint32_t shard = standby ? kStandbyShard : static_cast<std::uint32_t>(host - 1);
    std::vector<std::string> args = {augurd_path(),
                                     "--models",
                                     models_.path(),
                                     "--domain",
                                     std::to_string(kFailoverDomain),
                                     "--dds-config",
                                     configs_[host],
                                     "--shard",
                                     std::to_string(shard) + "/" + std::to_string(kShards)};
    args.insert(args.end(), kEpisodeMode.begin(), kEpisodeMode.end());
    if (standby) args.push_back("--standby");
    const std::string log =
        dir_.file("augurd-host" + std::to_string(host) + "-" + std::to_string(++starts_) + ".log");
    logs_.push_back(log);
    return std::make_unique<HostedProcess>(network_, host, args, log);
  }
  /// The client's bus, inside host 0.
  std::unique_ptr<TestBus> client() {
    const NamespaceNetwork::ThreadInside inside(network_, kClientHost);
    return std::make_unique<TestBus>(kFailoverDomain, configs_[kClientHost]);
  }
  std::string logs() const {
    std::string all;
    for (const auto& path : logs_) {
      std::ifstream in(path);
      all += "--- " + path + "\n" + std::string(std::istreambuf_iterator<char>(in), {});
    }
    return all;
  }

 private:
  NamespaceNetwork network_;
  TempDir models_;
  TempDir dir_;
  std::vector<std::string> configs_;
  std::vector<std::string> logs_;
  int starts_ = 0;
};

std::vector<std::uint64_t> fleet() {
  std::vector<std::uint64_t> agents;
  for (std::uint64_t id = 1; id <= 30; ++id) agents.push_back(id);
  return agents;
}

/// All four daemons and the client, ready (the three shards answer, the standby is passive).
struct Deployment {
  std::vector<std::unique_ptr<HostedProcess>> primaries;
  std::unique_ptr<HostedProcess> standby;
  std::unique_ptr<TestBus> bus;
};

Deployment deploy(FailoverHosts& hosts) {
  Deployment deployment;
  for (std::uint32_t shard = 0; shard < kShards; ++shard)
    deployment.primaries.push_back(hosts.start(hosts.host_of_primary(shard)));
  deployment.standby = hosts.start(kStandbyHost);
  deployment.bus = hosts.client();
  deployment.bus->wait_for_daemon(40s, true, kShards);
  return deployment;
}

/// Every case starts from the same deployment on five hosts; skipped where namespaces cannot be
/// made (not root, no iproute2).
class FailoverNetnsSystem : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = NamespaceNetwork::unavailable(); !why.empty()) GTEST_SKIP() << why;
    hosts_ = std::make_unique<FailoverHosts>();
    if (!hosts_->network().failure().empty())
      GTEST_SKIP() << "cannot make network namespaces here: " << hosts_->network().failure();
    ASSERT_NO_THROW(deployment_ = deploy(*hosts_)) << hosts_->logs();
  }

  std::unique_ptr<FailoverHosts> hosts_;
  Deployment deployment_;  // after hosts_: its daemons stop before the namespaces go
};

// (a) 3 shards and a standby of shard 1, 30 agents spread over the shards: every (agent, round)
// estimated exactly once, the standby's included in none.
TEST_F(FailoverNetnsSystem, ThreeShardsAndAStandbyEstimateEachAgentExactlyOnce) {
  const auto agents = fleet();
  for (std::uint32_t shard = 0; shard < kShards; ++shard)
    ASSERT_GE(agents_of_shard(agents, shard, kShards).size(), 3u) << "shard " << shard;
  FailoverTraffic traffic(*deployment_.bus, agents);
  traffic.run_for(5s);
  traffic.drain(500ms);
  const auto tally = traffic.tally(agents, 20, traffic.rounds());
  EXPECT_GT(tally.expected, 2000u);
  EXPECT_EQ(tally.missing, 0u) << hosts_->logs();
  EXPECT_EQ(tally.duplicated, 0u) << hosts_->logs();
  const auto shards = deployment_.bus->shard_stats(kShards);
  ASSERT_EQ(shards.size(), kShards);
  for (const auto& stats : shards) EXPECT_EQ(stats["failover"]["role"], "primary") << stats.dump();
}

// (b) kill -9 of shard 1's primary: the standby's first estimate of shard 1's agents within the
// bound, none lost after it, none twice; the other shards never notice.
TEST_F(FailoverNetnsSystem, KillOfAPrimaryTheStandbyTakesOverWithinTheBound) {
  const auto agents = fleet();
  const auto shard_agents = agents_of_shard(agents, kStandbyShard, kShards);
  FailoverTraffic traffic(*deployment_.bus, agents);
  traffic.run_for(3s);
  deployment_.primaries[kStandbyShard]->process().send(SIGKILL);
  const auto killed = FailoverTraffic::Clock::now();
  traffic.run_for(4s);
  traffic.drain(500ms);
  const auto first = traffic.first_arrival_after(shard_agents, killed);
  ASSERT_TRUE(first.has_value()) << "the standby never took over\n" << hosts_->logs();
  const long gap_ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(*first - killed).count();
  std::printf("takeover gap after kill -9: %ld ms\n", gap_ms);
  EXPECT_LE(gap_ms, kTakeoverBoundMs) << hosts_->logs();
  const auto after =
      traffic.tally(shard_agents, traffic.first_round_after(*first), traffic.rounds());
  EXPECT_GT(after.expected, 150u);
  EXPECT_EQ(after.missing, 0u) << hosts_->logs();
  EXPECT_EQ(after.duplicated, 0u);
  for (std::uint32_t shard : {0u, 2u}) {
    const auto others =
        traffic.tally(agents_of_shard(agents, shard, kShards), 20, traffic.rounds());
    EXPECT_EQ(others.missing, 0u) << "shard " << shard;
    EXPECT_EQ(others.duplicated, 0u) << "shard " << shard;
  }
}

// (c) shard 1's primary loses its link (ip link set down): the standby takes over within the
// bound; the link mended, the primary is heard again, the standby yields, and duplicates stop.
TEST_F(FailoverNetnsSystem, ACutLinkTheStandbyTakesOverAndYieldsWhenTheLinkIsBack) {
  const auto agents = fleet();
  const auto shard_agents = agents_of_shard(agents, kStandbyShard, kShards);
  FailoverTraffic traffic(*deployment_.bus, agents);
  traffic.run_for(3s);
  const std::size_t cut_host = hosts_->host_of_primary(kStandbyShard);
  ASSERT_TRUE(hosts_->network().set_link(cut_host, false)) << hosts_->network().failure();
  const auto cut = FailoverTraffic::Clock::now();
  traffic.run_for(3s);
  const auto first = traffic.first_arrival_after(shard_agents, cut);
  ASSERT_TRUE(first.has_value()) << "the standby never took over\n" << hosts_->logs();
  const long gap_ms = std::chrono::duration_cast<std::chrono::milliseconds>(*first - cut).count();
  std::printf("takeover gap after a cut link: %ld ms\n", gap_ms);
  EXPECT_LE(gap_ms, kTakeoverBoundMs) << hosts_->logs();
  const int cut_rounds_end = traffic.rounds();
  const auto during =
      traffic.tally(shard_agents, traffic.first_round_after(*first), cut_rounds_end);
  EXPECT_EQ(during.missing, 0u) << "the standby lost estimates while the link was down";

  ASSERT_TRUE(hosts_->network().set_link(cut_host, true)) << hosts_->network().failure();
  const auto mended = FailoverTraffic::Clock::now();
  traffic.run_for(7s);
  traffic.drain(500ms);
  const auto settled =
      traffic.tally(shard_agents, traffic.first_round_after(mended + 4s), traffic.rounds());
  EXPECT_GT(settled.expected, 200u);
  EXPECT_EQ(settled.missing, 0u) << hosts_->logs();
  EXPECT_EQ(settled.duplicated, 0u) << "duplicates lasted after the link came back\n"
                                    << hosts_->logs();
  const auto window = traffic.tally(shard_agents, traffic.first_round_after(mended),
                                    traffic.first_round_after(mended + 4s));
  std::printf("after the mended link: %zu duplicates within the window\n", window.duplicated);
  EXPECT_NE(hosts_->logs().find("yielding, passive"), std::string::npos) << hosts_->logs();
}

// (d) shard 2 (no standby) restarts: its agents get no estimates while it is down (the test can
// see a loss), and every one again once it is back.
TEST_F(FailoverNetnsSystem, AShardThatRestartsResumesItsAgents) {
  const auto agents = fleet();
  const auto shard_agents = agents_of_shard(agents, 2, kShards);
  FailoverTraffic traffic(*deployment_.bus, agents);
  traffic.run_for(2s);
  deployment_.primaries[2].reset();  // SIGTERM
  const auto stopped = FailoverTraffic::Clock::now();
  traffic.run_for(2s);
  const int down_end = traffic.rounds();
  deployment_.primaries[2] = hosts_->start(hosts_->host_of_primary(2));
  const auto restarted = FailoverTraffic::Clock::now();
  traffic.run_for(7s);
  traffic.drain(500ms);
  const auto down =
      traffic.tally(shard_agents, traffic.first_round_after(stopped + 500ms), down_end);
  EXPECT_EQ(down.missing, down.expected) << "estimates of a stopped shard's agents";
  const auto resumed =
      traffic.tally(shard_agents, traffic.first_round_after(restarted + 4s), traffic.rounds());
  EXPECT_GT(resumed.expected, 200u);
  EXPECT_EQ(resumed.missing, 0u) << hosts_->logs();
  EXPECT_EQ(resumed.duplicated, 0u);
}

}  // namespace
}  // namespace augur::test
