// failover_bench.cpp: hot-standby takeover and shard scaling of augurd across network namespaces
// (every augurd and the client on a "host" of its own: tests/server/netns_support.hpp; needs
// root, prints a skip line otherwise). Domains 120 (failover) and 122-124 (throughput).
//
// Failover: a primary and its standby (lease 0.5 s), 20 agents each sending one observation per
// 50 ms round; the primary is killed with kill -9 and, 3 s later, started again. Measured: the
// gap from the kill to the standby's first estimate, the estimates lost (rounds after the kill
// that never got one) and after the gap, and the duplicates (all of them come from the window
// around the primary's return).
//
// Throughput: sets of 1, 2 and 3 shards, each on a domain of its own and each augurd scoring on
// its ingest thread (--workers 0, one core), 100 heading-change models; one writer sends frames
// of AGENTS tracks to one set at a time, as fast as the readers' flow control lets it. The sets
// are measured in turns, ROUNDS rounds of one WINDOW_SECONDS window each, so that a round's
// ratios compare windows seconds apart (this machine's speed drifts by tens of percent within a
// minute); between windows the last set drains what its readers hold. The rate is the track
// updates the shards received per second, summed (tracks_received counts a shard's own agents;
// with --workers 0 an instance scores a batch before it takes the next). Every instance reads
// every frame: it is the scoring that shards, not the transport. As the machine may be shared,
// it also gives the track updates per CPU second of the busiest instance (/proc/PID/stat), what
// the shards reach with a core each. The client reads no estimates (it shares the cores).
//
// The throughput part's links carry jumbo frames (MTU, default 9000): the namespaces' network
// stack runs on the same 2 cores as the shards (the writer's thread pays for every receiver's
// kernel path), and with 1500-byte frames Cyclone's 14,720-byte messages go out as IP fragments,
// a cost that separate hosts would not take from the shards' cores.
//
// Usage: failover_bench [WINDOW_SECONDS=3] [AGENTS=200] [ROUNDS=8] [MTU=9000]. Ends with one JSON
// line; the throughput figures in it are medians over the rounds.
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
/// The domains of the 1-, 2- and 3-shard sets (the failover part uses kBenchDomain).
constexpr std::uint32_t kThroughputDomains[] = {122, 123, 124};
constexpr std::uint64_t kLegFrames = 6;  // frames per straight leg (the encoder settles in 5)

std::vector<std::string> augurd_args(const std::string& models, const std::string& dds_config,
                                     std::uint32_t domain = kBenchDomain) {
  return {augur::test::augurd_path(), "--models",     models,    "--domain",
          std::to_string(domain),     "--dds-config", dds_config};
}

std::unique_ptr<TestBus> client_bus(const NamespaceNetwork& network, const std::string& config,
                                    TestBus::Estimates estimates = TestBus::Estimates::read) {
  const NamespaceNetwork::ThreadInside inside(network, 0);
  return std::make_unique<TestBus>(kBenchDomain, config, estimates);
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

/// One set of augurd instances that share the agents (--shard K/N, --workers 0: each scores on
/// its ingest thread, one core), on a DDS domain of its own, with the client's writer for it.
class ShardSet {
 public:
  ShardSet(const NamespaceNetwork& network, const TempDir& dir, const std::string& models,
           std::uint32_t domain, std::uint32_t shards, std::size_t first_host)
      : shards_(shards) {
    const std::string client_config = network.dds_config(dir, 0);
    for (std::uint32_t k = 0; k < shards; ++k) {
      const std::size_t host = first_host + k;
      std::vector<std::string> args = augurd_args(models, network.dds_config(dir, host), domain);
      args.insert(args.end(),
                  {"--workers", "0", "--shard", std::to_string(k) + "/" + std::to_string(shards)});
      daemons_.push_back(std::make_unique<HostedProcess>(
          network, host, args,
          dir.file("t" + std::to_string(shards) + "-" + std::to_string(k) + ".log")));
    }
    // No estimate reader: the client shares the 2 cores with the shards, and receiving their
    // estimates would take CPU from them as the shards get faster. augurd still builds and
    // writes every estimate (estimates_published).
    const NamespaceNetwork::ThreadInside inside(network, 0);
    bus_ = std::make_unique<TestBus>(domain, client_config, TestBus::Estimates::ignore);
    bus_->wait_for_daemon(60s, true, shards);
    const augur::dds::Qos input = augur::dds::input_stream_qos();
    writer_ = augur::dds::check(
        dds_create_writer(bus_->participant().handle(),
                          bus_->participant().topic(&augur_msgs_msg_dds__TrackArray__desc,
                                                    augur::dds::kTracksTopic),
                          input.get(), nullptr),
        "dds_create_writer(tracks)");
  }
  ~ShardSet() { dds_delete(writer_); }

  std::uint32_t shards() const { return shards_; }
  /// Writes the next frame of `agents` tracks; false when the readers held it up past the
  /// input QoS's 1 s.
  bool write_frame(std::size_t agents) {
    tracks_.resize(agents);
    for (std::size_t a = 0; a < agents; ++a) {
      tracks_[a] = augur::dds::Track{};
      tracks_[a].agent_id = 100000 + a;
      std::tie(tracks_[a].vx, tracks_[a].vy) = augur::bench::velocity(a, frame_, kLegFrames);
    }
    const auto message =
        augur::bench::frame_of(tracks_, 5000.0 + frame_ * augur::bench::kFrameStep);
    if (dds_write(writer_, &message) != DDS_RETCODE_OK) return false;
    ++frame_;
    return true;
  }
  /// Track updates the shards have received, summed (each counts its own agents only).
  std::uint64_t tracks_received() {
    std::uint64_t total = 0;
    const std::vector<nlohmann::json> replies = shards_ == 1
                                                    ? std::vector<nlohmann::json>{bus_->stats(20s)}
                                                    : bus_->shard_stats(shards_, 20s);
    for (const auto& stats : replies) total += stats.at("tracks_received").get<std::uint64_t>();
    return total;
  }
  /// CPU seconds each instance has used so far.
  std::vector<double> cpu() const {
    std::vector<double> seconds;
    for (const auto& daemon : daemons_) seconds.push_back(cpu_seconds(daemon->process().pid()));
    return seconds;
  }

 private:
  std::uint32_t shards_;
  std::vector<std::unique_ptr<HostedProcess>> daemons_;
  std::unique_ptr<TestBus> bus_;
  dds_entity_t writer_ = 0;
  std::vector<augur::dds::Track> tracks_;
  std::uint64_t frame_ = 0;
};

/// One measuring window of one set.
struct Window {
  double track_updates_per_s = 0;  ///< as measured, on this (maybe shared) machine
  /// Track updates per CPU second of the busiest instance: what the shards would reach with a
  /// core each, whatever else the machine runs.
  double per_busiest_cpu_s = 0;
};

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n == 0 ? 0 : n % 2 == 1 ? values[n / 2] : (values[n / 2 - 1] + values[n / 2]) / 2;
}

/// Throughput of 1, 2 and 3 shards, measured in turns: `rounds` rounds, each of which gives every
/// set one window of `window` seconds (in an order that rotates), so that each round's ratios
/// compare windows seconds apart. One writer thread feeds whichever set is measured; between
/// windows the last set drains what its readers hold, so that no set scores beside another.
nlohmann::json measure_throughput(const TempDir& dir, std::size_t agents,
                                  std::chrono::seconds window, int rounds, int mtu) {
  const std::string models = dir.file("models-100");
  std::filesystem::create_directories(models);
  augur::bench::write_random_models(models, "behavior", kThroughputModels, 1000);
  NamespaceNetwork network("ft", 1 + 1 + 2 + 3, mtu);  // the client, then the sets' hosts
  if (!network.failure().empty()) throw std::runtime_error(network.failure());
  std::vector<std::unique_ptr<ShardSet>> sets;
  std::size_t next_host = 1;
  for (std::uint32_t shards = 1; shards <= 3; ++shards) {
    sets.push_back(std::make_unique<ShardSet>(network, dir, models, kThroughputDomains[shards - 1],
                                              shards, next_host));
    next_host += shards;
  }
  std::this_thread::sleep_for(1s);  // the writers matched

  std::atomic<int> target{-1};  // the set being fed, -1: none
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> held_up{0};
  std::thread publisher([&] {
    while (!stop.load(std::memory_order_relaxed)) {
      const int set = target.load(std::memory_order_relaxed);
      if (set < 0) {
        std::this_thread::sleep_for(5ms);
      } else if (!sets[static_cast<std::size_t>(set)]->write_frame(agents)) {
        ++held_up;
      }
    }
  });
  // Stops feeding and waits until the set has scored everything its readers held.
  const auto drain = [&](ShardSet& set) {
    target = -1;
    std::uint64_t last = set.tracks_received();
    for (int i = 0; i < 100; ++i) {
      std::this_thread::sleep_for(200ms);
      const std::uint64_t now = set.tracks_received();
      if (now == last) return;
      last = now;
    }
  };
  const auto measure = [&](std::size_t index, std::chrono::milliseconds warm_up) {
    ShardSet& set = *sets[index];
    target = static_cast<int>(index);
    std::this_thread::sleep_for(warm_up);
    // Each CPU reading right after a counters reply: a reply may wait for the batch the
    // instance is scoring, and the CPU window must be the counters' window.
    const std::uint64_t before = set.tracks_received();
    const std::vector<double> cpu_before = set.cpu();
    const auto begin = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(window);
    const std::uint64_t after = set.tracks_received();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    const std::vector<double> cpu_after = set.cpu();
    drain(set);
    double busiest = 0;
    for (std::size_t k = 0; k < cpu_after.size(); ++k)
      busiest = std::max(busiest, cpu_after[k] - cpu_before[k]);
    const double updates = static_cast<double>(after - before);
    return Window{updates / seconds, busiest > 0 ? updates / busiest : 0};
  };

  for (std::size_t index = 0; index < sets.size(); ++index) measure(index, 3s);  // warm-up
  std::vector<std::vector<Window>> windows(sets.size());
  nlohmann::json per_round = nlohmann::json::array();
  std::vector<double> ratio_2, ratio_3;
  for (int round = 0; round < rounds; ++round) {
    std::vector<Window> this_round(sets.size());
    for (std::size_t turn = 0; turn < sets.size(); ++turn) {
      const std::size_t index = (static_cast<std::size_t>(round) + turn) % sets.size();
      this_round[index] = measure(index, 1s);
      windows[index].push_back(this_round[index]);
    }
    const double one = this_round[0].track_updates_per_s;
    ratio_2.push_back(this_round[1].track_updates_per_s / one);
    ratio_3.push_back(this_round[2].track_updates_per_s / one);
    std::printf(
        "round %d: 1 shard %.0f, 2 shards %.0f (%.2f x), 3 shards %.0f (%.2f x) track "
        "updates/s; per CPU second of the busiest %.0f, %.0f, %.0f\n",
        round + 1, one, this_round[1].track_updates_per_s, ratio_2.back(),
        this_round[2].track_updates_per_s, ratio_3.back(), this_round[0].per_busiest_cpu_s,
        this_round[1].per_busiest_cpu_s, this_round[2].per_busiest_cpu_s);
    std::fflush(stdout);
    per_round.push_back({{"throughput_1_shard", std::round(one)},
                         {"throughput_2_shards", std::round(this_round[1].track_updates_per_s)},
                         {"throughput_3_shards", std::round(this_round[2].track_updates_per_s)}});
  }
  stop = true;
  publisher.join();

  nlohmann::json report;
  for (std::size_t index = 0; index < sets.size(); ++index) {
    const std::string suffix = index == 0 ? "1_shard" : std::to_string(index + 1) + "_shards";
    std::vector<double> rates, per_cpu;
    for (const Window& w : windows[index]) {
      rates.push_back(w.track_updates_per_s);
      per_cpu.push_back(w.per_busiest_cpu_s);
    }
    report["throughput_" + suffix] = std::round(median(rates));
    report["cpu_bound_throughput_" + suffix] = std::round(median(per_cpu));
  }
  const auto rounded = [](double ratio) { return std::round(ratio * 100) / 100; };
  report["throughput_2_shards_per_1_shard"] = rounded(median(ratio_2));
  report["throughput_3_shards_per_1_shard"] = rounded(median(ratio_3));
  report["throughput_rounds"] = per_round;
  report["throughput_frames_held_up"] = held_up.load();
  return report;
}

}  // namespace

int main(int argc, char** argv) {
  const std::chrono::seconds window(argc > 1 ? std::stoi(argv[1]) : 3);
  const std::size_t agents = argc > 2 ? std::stoul(argv[2]) : 200;
  const int rounds = argc > 3 ? std::stoi(argv[3]) : 8;
  const int mtu = argc > 4 ? std::stoi(argv[4]) : 9000;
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
    report.update(measure_throughput(dir, agents, window, rounds, mtu));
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
  report["link_mtu"] = mtu;
  report["load_average"] = augur::bench::load_average();
  std::printf("%s\n", report.dump().c_str());
  return 0;
}
