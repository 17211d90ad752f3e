// failover_bench.cpp: hot-standby takeover and shard scaling of augurd across network namespaces
// (every augurd and the client on a "host" of its own: tests/server/netns_support.hpp; needs
// root, prints a skip line otherwise). Domain 120.
//
// Failover: a primary and its standby (lease 0.5 s), 20 agents each sending one observation per
// 50 ms round; the primary is killed with kill -9 and, 3 s later, started again. Measured: the
// gap from the kill to the standby's first estimate, the estimates lost (rounds after the kill
// that never got one) and after the gap, and the duplicates (all of them come from the window
// around the primary's return).
//
// Throughput: 1, 2 and 3 shards, each augurd scoring on its ingest thread (--workers 0, one
// core), 100 heading-change models; one writer sends frames of AGENTS tracks as fast as the
// readers' flow control lets it. The rate is the track updates the shards received per second,
// summed (tracks_received counts a shard's own agents; with --workers 0 an instance scores a
// batch before it takes the next). Every instance reads every frame: it is the scoring that
// shards, not the transport. As the machine may be shared, it also gives the track updates per
// CPU second of the busiest instance (/proc/PID/stat), what the shards reach with a core each.
//
// Usage: failover_bench [STEADY_SECONDS=6] [AGENTS=200]. Ends with one JSON line.
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "bench_support.hpp"
#include "failover_support.hpp"
#include "netns_support.hpp"
#include "system_support.hpp"
#include "track_traffic.hpp"

namespace {

using namespace std::chrono_literals;
using augur::test::FailoverTraffic;
using augur::test::HostedProcess;
using augur::test::NamespaceNetwork;
using augur::test::TempDir;
using augur::test::TestBus;

constexpr std::uint32_t kBenchDomain = 120;
constexpr int kThroughputModels = 100;
constexpr std::uint64_t kLegFrames = 6;  // frames per straight leg (the encoder settles in 5)

std::vector<std::string> augurd_args(const std::string& models, const std::string& dds_config) {
  return {augur::test::augurd_path(),   "--models",     models,    "--domain",
          std::to_string(kBenchDomain), "--dds-config", dds_config};
}

std::unique_ptr<TestBus> client_bus(const NamespaceNetwork& network, const std::string& config) {
  const NamespaceNetwork::ThreadInside inside(network, 0);
  return std::make_unique<TestBus>(kBenchDomain, config);
}

nlohmann::json measure_failover(const TempDir& dir) {
  NamespaceNetwork network("fb", 3);  // client, primary, standby
  if (!network.failure().empty()) throw std::runtime_error(network.failure());
  TempDir models;
  augur::test::write_model(models.file("alpha.json"),
                           {"alpha", augur::test::external_encoder(3), 2, 3, 120});
  std::vector<std::string> configs;
  for (std::size_t host = 0; host < 3; ++host) configs.push_back(network.dds_config(dir, host));
  auto args_of = [&](std::size_t host, bool standby) {
    std::vector<std::string> args = augurd_args(models.path(), configs[host]);
    args.insert(args.end(), {"--recognition", "episodes"});
    if (standby) args.push_back("--standby");
    return args;
  };
  auto primary = std::make_unique<HostedProcess>(network, 1, args_of(1, false), dir.file("p1.log"));
  HostedProcess standby(network, 2, args_of(2, true), dir.file("s.log"));
  auto bus = client_bus(network, configs[0]);
  bus->wait_for_daemon(40s);
  std::vector<std::uint64_t> agents;
  for (std::uint64_t id = 1; id <= 20; ++id) agents.push_back(id);
  FailoverTraffic traffic(*bus, agents);
  traffic.run_for(3s);
  primary->process().send(SIGKILL);
  const auto killed = FailoverTraffic::Clock::now();
  traffic.run_for(3s);
  primary = std::make_unique<HostedProcess>(network, 1, args_of(1, false), dir.file("p2.log"));
  const auto restarted = FailoverTraffic::Clock::now();
  traffic.run_for(5s);
  traffic.drain(500ms);
  const auto first = traffic.first_arrival_after(agents, killed);
  if (!first) throw std::runtime_error("the standby never took over");
  const int kill_round = traffic.first_round_after(killed);
  const int gap_end = traffic.first_round_after(*first);
  const auto lost = traffic.tally(agents, kill_round, traffic.first_round_after(restarted));
  const auto after_gap = traffic.tally(agents, gap_end, traffic.rounds());
  const auto all = traffic.tally(agents, 10, traffic.rounds());
  const auto settled =
      traffic.tally(agents, traffic.first_round_after(restarted + 3s), traffic.rounds());
  return {{"takeover_gap_ms",
           std::chrono::duration_cast<std::chrono::milliseconds>(*first - killed).count()},
          {"estimates_lost", lost.missing},
          {"estimates_lost_after_gap", after_gap.missing},
          {"estimates_duplicated", all.duplicated},
          {"estimates_duplicated_after_return_window", settled.duplicated},
          {"failover_estimates_expected", all.expected},
          {"failover_input_rounds_timed_out", all.undelivered_rounds}};
}

/// CPU seconds (user + system) process `pid` has used, from /proc/PID/stat.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));  // after "pid (comm) "
  std::string field;
  double ticks = 0;
  for (int index = 3; fields >> field; ++index) {
    if (index == 14 || index == 15) ticks += std::stod(field);  // utime, stime
    if (index == 15) break;
  }
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct Throughput {
  double track_updates_per_s = 0;  ///< as measured, on this (maybe shared) machine
  /// Track updates per CPU second of the busiest instance: what the shards would reach with a
  /// core each, whatever else the machine runs.
  double per_busiest_cpu_s = 0;
};

/// Track updates per second the shards received, summed, with `shards` augurd instances.
Throughput measure_throughput(const TempDir& dir, std::uint32_t shards, std::size_t agents,
                              std::chrono::seconds steady) {
  NamespaceNetwork network("ft", shards + 1);
  if (!network.failure().empty()) throw std::runtime_error(network.failure());
  const std::string models = dir.file("models-100");
  if (!std::filesystem::exists(models)) {
    std::filesystem::create_directories(models);
    augur::bench::write_random_models(models, "behavior", kThroughputModels, 1000);
  }
  std::vector<std::string> configs;
  for (std::size_t host = 0; host <= shards; ++host)
    configs.push_back(network.dds_config(dir, host));
  std::vector<std::unique_ptr<HostedProcess>> daemons;
  for (std::uint32_t k = 0; k < shards; ++k) {
    std::vector<std::string> args = augurd_args(models, configs[k + 1]);
    args.insert(args.end(),
                {"--workers", "0", "--shard", std::to_string(k) + "/" + std::to_string(shards)});
    daemons.push_back(std::make_unique<HostedProcess>(
        network, k + 1, args,
        dir.file("t" + std::to_string(shards) + "-" + std::to_string(k) + ".log")));
  }
  auto bus = client_bus(network, configs[0]);
  bus->wait_for_daemon(60s, true, shards);
  const augur::dds::Qos input = augur::dds::input_stream_qos();
  const dds_entity_t writer = augur::dds::check(
      dds_create_writer(
          bus->participant().handle(),
          bus->participant().topic(&augur_msgs_msg_dds__TrackArray__desc, augur::dds::kTracksTopic),
          input.get(), nullptr),
      "dds_create_writer(tracks)");
  std::this_thread::sleep_for(1s);  // the writer matched
  std::atomic<bool> stop{false};
  std::thread publisher([&] {
    std::vector<augur::dds::Track> tracks(agents);
    for (std::uint64_t frame = 0; !stop.load(std::memory_order_relaxed); ++frame) {
      for (std::size_t a = 0; a < agents; ++a) {
        tracks[a] = augur::dds::Track{};
        tracks[a].agent_id = 100000 + a;
        std::tie(tracks[a].vx, tracks[a].vy) = augur::bench::velocity(a, frame, kLegFrames);
      }
      const auto message =
          augur::bench::frame_of(tracks, 5000.0 + frame * augur::bench::kFrameStep);
      while (dds_write(writer, &message) == DDS_RETCODE_TIMEOUT) {
        if (stop.load(std::memory_order_relaxed)) return;
      }
    }
  });
  // Track updates received and estimates published, summed over the shards.
  const auto counters = [&] {
    std::pair<std::uint64_t, std::uint64_t> total{0, 0};
    const std::vector<nlohmann::json> replies =
        shards == 1 ? std::vector<nlohmann::json>{bus->stats(20s)} : bus->shard_stats(shards, 20s);
    for (const auto& stats : replies) {
      total.first += stats.at("tracks_received").get<std::uint64_t>();
      total.second += stats.at("estimates_published").get<std::uint64_t>();
    }
    return total;
  };
  std::this_thread::sleep_for(3s);  // warm-up
  const auto begin = std::chrono::steady_clock::now();
  std::vector<double> cpu_before;
  for (auto& daemon : daemons) cpu_before.push_back(cpu_seconds(daemon->process().pid()));
  const auto before = counters();
  std::this_thread::sleep_for(steady);
  const auto after = counters();
  double busiest_cpu_s = 0;
  for (std::size_t k = 0; k < daemons.size(); ++k) {
    busiest_cpu_s =
        std::max(busiest_cpu_s, cpu_seconds(daemons[k]->process().pid()) - cpu_before[k]);
  }
  const auto end = std::chrono::steady_clock::now();
  stop = true;
  publisher.join();
  dds_delete(writer);
  const double seconds = std::chrono::duration<double>(end - begin).count();
  const double updates = static_cast<double>(after.first - before.first);
  std::printf("%u shard(s): %.0f estimates/s, busiest instance %.2f CPU s in %.2f s\n", shards,
              static_cast<double>(after.second - before.second) / seconds, busiest_cpu_s, seconds);
  return {updates / seconds, busiest_cpu_s > 0 ? updates / busiest_cpu_s : 0};
}

}  // namespace

int main(int argc, char** argv) {
  const std::chrono::seconds steady(argc > 1 ? std::stoi(argv[1]) : 6);
  const std::size_t agents = argc > 2 ? std::stoul(argv[2]) : 200;
  if (const std::string why = NamespaceNetwork::unavailable(); !why.empty()) {
    std::printf("failover_bench: skipped: %s\n", why.c_str());
    std::printf("%s\n", nlohmann::json{{"skipped", why}}.dump().c_str());
    return 0;
  }
  std::printf("failover_bench: load average %s\n", augur::bench::load_average().c_str());
  TempDir dir;
  nlohmann::json report;
  try {
    report = measure_failover(dir);
    std::printf("failover: %s\n", report.dump().c_str());
    std::fflush(stdout);
    for (std::uint32_t shards = 1; shards <= 3; ++shards) {
      const Throughput rate = measure_throughput(dir, shards, agents, steady);
      std::printf("%u shard(s): %.0f track updates/s (%.0f per CPU second of the busiest)\n",
                  shards, rate.track_updates_per_s, rate.per_busiest_cpu_s);
      std::fflush(stdout);
      const std::string suffix = shards == 1 ? "1_shard" : std::to_string(shards) + "_shards";
      report["throughput_" + suffix] = std::round(rate.track_updates_per_s);
      report["cpu_bound_throughput_" + suffix] = std::round(rate.per_busiest_cpu_s);
    }
  } catch (const std::exception& e) {
    // The temporary directory goes with `dir`: its logs are kept in a copy.
    const std::string kept = "/tmp/failover_bench-logs-" + std::to_string(getpid());
    std::error_code ignored;
    std::filesystem::copy(dir.path(), kept, std::filesystem::copy_options::recursive, ignored);
    std::fprintf(stderr, "failover_bench: %s (augurd logs in %s)\n", e.what(), kept.c_str());
    return 1;
  }
  report["agents_per_frame"] = agents;
  report["models"] = kThroughputModels;
  report["load_average"] = augur::bench::load_average();
  std::printf("%s\n", report.dump().c_str());
  return 0;
}
