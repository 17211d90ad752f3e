// ingest_bench.cpp: augurd's sustained ingest throughput in steady state, with the CPU of every
// thread of augurd and of the publisher, and every estimate counted.
//
// Per configuration (--workers 2, --workers 0, --workers 0 --recognition episodes; on request
// each of the first two with --estimate-topics array, read from rt/augur/likelihood_arrays, and
// --workers 2 with DDS Security on both sides), one augurd with 6 heading-change models on its
// own loopback domain. A publisher thread writes frames of AGENTS tracks (reliable, augurd's
// input QoS) as fast as flow control allows, never more than 200 frames ahead of augurd's
// estimates, for WARM-UP + SECONDS. The rate is augurd's own: it is
// read from the sensor stamps of the estimates it publishes (frame f is stamped 5000 + f / 10 s),
// so a backlog in augurd's reader does not count. After the publisher stops, the estimates still in
// flight are taken; every one is checked against the number this program predicts by running the
// same encoder over the frames sent.
#include <dirent.h>
#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/dds/participant.hpp"
#include "bench_support.hpp"
#include "track_traffic.hpp"

namespace {

namespace bench = augur::bench;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
constexpr int kModels = 6;
constexpr std::uint64_t kPeriod = 10;  // frames per straight leg
constexpr double kFirstStamp = 5000.0;
constexpr auto kWarmUp = 2s;
constexpr long kMaxLead = 200;  // frames the publisher may run ahead of augurd's estimates

/// CPU time (user + system, in clock ticks) of each thread of `pid`, summed by thread name.
std::map<std::string, long> thread_ticks(pid_t pid) {
  std::map<std::string, long> ticks;
  const std::string tasks = "/proc/" + std::to_string(pid) + "/task";
  DIR* dir = opendir(tasks.c_str());
  if (dir == nullptr) return ticks;
  while (const dirent* entry = readdir(dir)) {
    if (entry->d_name[0] == '.') continue;
    std::ifstream in(tasks + "/" + entry->d_name + "/stat");
    std::string line;
    if (!std::getline(in, line)) continue;
    // "tid (name) state ppid ...": the name may hold spaces; fields 14 and 15 are utime, stime.
    const auto open = line.find('('), close = line.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    std::string field;
    long utime = 0, stime = 0;
    for (int index = 3; rest >> field; ++index) {
      if (index == 14) utime = std::stol(field);
      if (index == 15) {
        stime = std::stol(field);
        break;
      }
    }
    ticks[line.substr(open + 1, close - open - 1)] += utime + stime;
  }
  closedir(dir);
  return ticks;
}

/// Per thread name, the share of one core used between the two readings (percent).
std::map<std::string, double> cpu_percent(const std::map<std::string, long>& before,
                                          const std::map<std::string, long>& after,
                                          double seconds) {
  const double ticks_per_s = static_cast<double>(sysconf(_SC_CLK_TCK));
  std::map<std::string, double> percent;
  for (const auto& [name, ticks] : after) {
    const auto earlier = before.find(name);
    const long used = ticks - (earlier != before.end() ? earlier->second : 0);
    if (used > 0) percent[name] = 100.0 * used / ticks_per_s / seconds;
  }
  return percent;
}

double total(const std::map<std::string, double>& percent) {
  double sum = 0;
  for (const auto& entry : percent) sum += entry.second;
  return sum;
}

struct Result {
  double tracks_per_s = 0;     // augurd's processing rate over the steady-state window
  double published_per_s = 0;  // the publisher's rate over the same window
  std::size_t frames_sent = 0;
  std::size_t expected = 0;
  std::size_t received = 0;
  std::size_t samples = 0;  // estimate samples received: = received, or the arrays
  std::map<std::string, double> augurd_cpu, publisher_cpu;  // % of one core per thread name
};

/// The frame an estimate's sensor stamp belongs to.
double frame_at(double stamp_s) {
  return stamp_s > 0 ? (stamp_s - kFirstStamp) / bench::kFrameStep : -1;
}

Result measure(const bench::Endpoints& endpoints, pid_t daemon, std::size_t agents,
               std::chrono::seconds seconds) {
  Result result;
  std::atomic<bool> stop{false};
  std::atomic<std::size_t> frames_sent{0};
  // The frame of the latest estimate: the publisher keeps at most kMaxLead frames ahead of it,
  // enough to keep augurd busy without filling its reader (and this process's CPU) for nothing.
  std::atomic<long> processed_frame{-1};
  std::thread publisher([&] {
    pthread_setname_np(pthread_self(), "publisher");
    std::vector<augur::dds::Track> tracks(agents);
    for (std::uint64_t frame = 0; !stop.load(std::memory_order_relaxed); ++frame) {
      while (static_cast<long>(frame) > processed_frame.load() + kMaxLead) {
        if (stop.load(std::memory_order_relaxed)) return;
        std::this_thread::sleep_for(1ms);
      }
      for (std::size_t a = 0; a < agents; ++a) {
        tracks[a] = augur::dds::Track{};
        tracks[a].agent_id = 100000 + a;
        std::tie(tracks[a].vx, tracks[a].vy) = bench::velocity(a, frame, kPeriod);
      }
      const auto message = bench::frame_of(tracks, kFirstStamp + frame * bench::kFrameStep);
      while (dds_write(endpoints.tracks_writer, &message) == DDS_RETCODE_TIMEOUT) {
        if (stop.load(std::memory_order_relaxed)) return;
      }
      frames_sent.store(frame + 1, std::memory_order_relaxed);
    }
  });
  double latest_frame = -1;
  const auto take = [&] {
    dds_waitset_wait(endpoints.waitset, nullptr, 0, DDS_MSECS(50));
    const bench::Taken taken = bench::take_all(endpoints);
    result.received += taken.count;
    result.samples += taken.samples;
    latest_frame = std::max(latest_frame, frame_at(taken.latest_stamp_s));
    processed_frame.store(std::lround(latest_frame));
    return taken.count;
  };
  const auto start = Clock::now();
  while (Clock::now() - start < kWarmUp) take();
  const auto window_start = Clock::now();
  const double first_frame = latest_frame;
  const std::size_t first_sent = frames_sent.load();
  const auto daemon_before = thread_ticks(daemon);
  const auto self_before = thread_ticks(getpid());
  while (Clock::now() - window_start < seconds) take();
  const double window_s = std::chrono::duration<double>(Clock::now() - window_start).count();
  result.augurd_cpu = cpu_percent(daemon_before, thread_ticks(daemon), window_s);
  result.publisher_cpu = cpu_percent(self_before, thread_ticks(getpid()), window_s);
  result.tracks_per_s = (latest_frame - first_frame) * agents / window_s;
  result.published_per_s = static_cast<double>(frames_sent.load() - first_sent) * agents / window_s;
  stop = true;
  publisher.join();
  result.frames_sent = frames_sent.load();
  std::vector<augur::TrackEncoder> encoders(agents,
                                            augur::TrackEncoder(augur::TrackEncoderParams{}));
  for (std::size_t frame = 0; frame < result.frames_sent; ++frame) {
    for (std::size_t a = 0; a < agents; ++a) {
      const auto [vx, vy] = bench::velocity(a, frame, kPeriod);
      if (encoders[a].observe({kFirstStamp + frame * bench::kFrameStep, 0, 0, vx, vy})) {
        ++result.expected;
      }
    }
  }
  // What augurd still holds: taken until 5 s pass without an estimate.
  for (auto last = Clock::now(); result.received < result.expected && Clock::now() - last < 5s;) {
    if (take() > 0) last = Clock::now();
  }
  return result;
}

void print_cpu(const char* title, const std::map<std::string, double>& percent) {
  std::printf("  %s CPU, %% of one core, by thread: total %.0f", title, total(percent));
  for (const auto& [name, value] : percent) {
    if (value >= 0.5) std::printf(", %s %.0f", name.c_str(), value);
  }
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  const int domain = argc > 1 ? std::atoi(argv[1]) : 180;
  const std::chrono::seconds seconds(argc > 2 ? std::atoi(argv[2]) : 10);
  const std::size_t agents = argc > 3 ? std::stoul(argv[3]) : 1000;
  const std::vector<std::string> extra_daemon_args(argv + std::min(argc, 4), argv + argc);

  // AUGURD=PATH runs another build of augurd (to compare two builds in one session).
  const char* augurd_override = std::getenv("AUGURD");
  const std::string augurd_path = augurd_override != nullptr ? augurd_override : AUGURD_PATH;
  char dir_template[] = "/tmp/augurd-ingest-bench-XXXXXX";
  const std::string dir = mkdtemp(dir_template);
  std::filesystem::create_directories(dir + "/models");
  bench::write_random_models(dir + "/models", "behavior", kModels, 1000);
  std::cout << "load average before: " << bench::load_average() << "\n";
  std::printf("%zu agents per frame, %d models, %lld s steady state after %lld s warm-up\n", agents,
              kModels, static_cast<long long>(seconds.count()),
              static_cast<long long>(std::chrono::seconds(kWarmUp).count()));

  struct Configuration {
    const char* name;
    const char* prefix;
    std::vector<std::string> args;
    bench::EstimateForm form;
    /// DDS Security, with the profile made by `augur security init --protection PROTECTION`
    /// ("layered" or "message"; empty: no security): augurd with the augurd role, the
    /// publisher with admin.
    std::string protection = {};
    /// A second estimate reader (`augur watch`, in the same role as the bench) that matches
    /// augurd's writers and is then frozen with SIGSTOP for the whole run: a reader that stops
    /// acknowledging must not slow ingest down.
    bool stopped_reader = false;
    bool secure() const { return !protection.empty(); }
  };
  const std::vector<Configuration> all_configurations = {
      {"--workers 2", "workers2_", {"--workers", "2"}, bench::EstimateForm::single},
      {"--workers 0", "workers0_", {"--workers", "0"}, bench::EstimateForm::single},
      {"--workers 0 --recognition episodes",
       "workers0_episodes_",
       {"--workers", "0", "--recognition", "episodes"},
       bench::EstimateForm::single},
      {"--workers 2 --estimate-topics array",
       "workers2_array_",
       {"--workers", "2", "--estimate-topics", "array"},
       bench::EstimateForm::arrays},
      {"--workers 0 --estimate-topics array",
       "workers0_array_",
       {"--workers", "0", "--estimate-topics", "array"},
       bench::EstimateForm::arrays},
      {"--workers 2, DDS Security",
       "secure_workers2_",
       {"--workers", "2"},
       bench::EstimateForm::single,
       "layered"},
      {"--workers 2, DDS Security, one encryption per message",
       "secure_message_workers2_",
       {"--workers", "2"},
       bench::EstimateForm::single,
       "message"},
      {"--workers 2, a frozen estimate reader",
       "workers2_stopped_reader_",
       {"--workers", "2"},
       bench::EstimateForm::single,
       "",
       true},
      {"--workers 2, DDS Security, one encryption per message, a frozen estimate reader",
       "secure_message_workers2_stopped_reader_",
       {"--workers", "2"},
       bench::EstimateForm::single,
       "message",
       true}};
  // By default the first three (one BehaviorEstimate per estimate). CONFIGURATIONS=workers2_,
  // workers2_array_ runs those (by JSON prefix) in that order, on DOMAIN, DOMAIN+1, ...
  const char* only = std::getenv("CONFIGURATIONS");
  std::vector<Configuration> configurations;
  if (only == nullptr) {
    configurations.assign(all_configurations.begin(), all_configurations.begin() + 3);
  } else {
    std::istringstream names(only);
    std::string name;
    while (std::getline(names, name, ',')) {
      const auto found = std::find_if(
          all_configurations.begin(), all_configurations.end(),
          [&](const Configuration& configuration) { return name == configuration.prefix; });
      if (found == all_configurations.end()) {
        std::cerr << "augurd_ingest_bench: unknown configuration \"" << name
                  << "\" in CONFIGURATIONS (workers2_, workers0_, workers0_episodes_, "
                     "workers2_array_, workers0_array_, secure_workers2_, "
                     "secure_message_workers2_, workers2_stopped_reader_, "
                     "secure_message_workers2_stopped_reader_)\n";
        return 2;
      }
      configurations.push_back(*found);
    }
  }
  // The secured configurations' profiles, made by the real `augur security init` (the roles of
  // docs/security.md: authentication, access control, encryption of discovery and of RTPS
  // messages, and with "layered" protection of each sample's data and submessage too).
  const auto profile_of = [&](const Configuration& configuration) {
    return dir + "/dds-" + configuration.protection;
  };
  for (const Configuration& configuration : configurations) {
    if (!configuration.secure() || std::filesystem::exists(profile_of(configuration))) continue;
    if (std::string(AUGUR_CLI_PATH).empty() ||
        bench::run_to_exit({AUGUR_CLI_PATH, "security", "init", profile_of(configuration),
                            "--protection", configuration.protection},
                           dir + "/security-init.log") != 0) {
      std::fprintf(stderr, "augurd_ingest_bench: augur security init failed (%s)\n",
                   std::string(AUGUR_CLI_PATH).empty() ? "no augur CLI in this build"
                                                       : (dir + "/security-init.log").c_str());
      std::filesystem::remove_all(dir);
      return 2;
    }
  }
  nlohmann::json report = {
      {"agents_per_frame", agents}, {"models", kModels}, {"steady_state_s", seconds.count()}};
  bool none_lost = true;
  for (std::size_t c = 0; c < configurations.size(); ++c) {
    const Configuration& configuration = configurations[c];
    const int run_domain = domain + static_cast<int>(c);
    std::vector<std::string> daemon_argv{
        augurd_path,    "--models", dir + "/models", "--domain", std::to_string(run_domain),
        "--max-agents", "20000",    "--log-level",   "warning"};
    daemon_argv.insert(daemon_argv.end(), configuration.args.begin(), configuration.args.end());
    if (configuration.secure()) {
      daemon_argv.insert(daemon_argv.end(),
                         {"--dds-config", profile_of(configuration) + "/augurd/cyclonedds.xml"});
    }
    daemon_argv.insert(daemon_argv.end(), extra_daemon_args.begin(), extra_daemon_args.end());
    const auto daemon =
        bench::spawn(daemon_argv, dir + "/augurd.log", "file://" AUGUR_LOOPBACK_CONFIG);
    std::optional<bench::ChildProcess> frozen_reader;
    if (configuration.stopped_reader) {
      std::vector<std::string> watch{AUGUR_CLI_PATH, "watch", "--domain",
                                     std::to_string(run_domain), "--json"};
      if (configuration.secure()) {
        watch.insert(watch.end(),
                     {"--dds-config", profile_of(configuration) + "/admin/cyclonedds.xml"});
      }
      frozen_reader =
          bench::spawn(watch, dir + "/frozen-watch.log", "file://" AUGUR_LOOPBACK_CONFIG);
      std::this_thread::sleep_for(3s);  // discovery, and the secured handshake, are done
      kill(frozen_reader->pid, SIGSTOP);
    }
    Result result;
    {
      augur::dds::Participant participant(static_cast<std::uint32_t>(run_domain),
                                          configuration.secure()
                                              ? profile_of(configuration) + "/admin/cyclonedds.xml"
                                              : std::string());
      const bench::Endpoints endpoints = bench::connect(participant, configuration.form);
      result = measure(endpoints, daemon.pid, agents, seconds);
    }
    bench::finish(daemon, true);
    if (frozen_reader.has_value()) {
      kill(frozen_reader->pid, SIGKILL);
      bench::finish(*frozen_reader, false);
    }
    const auto lost =
        static_cast<std::ptrdiff_t>(result.expected) - static_cast<std::ptrdiff_t>(result.received);
    const double cpu_us_per_track =
        result.tracks_per_s > 0 ? total(result.augurd_cpu) * 1e4 / result.tracks_per_s : 0.0;
    std::printf(
        "augurd %s: %.0f track updates/s processed (published %.0f/s), %zu frames sent, "
        "estimates %zu of %zu (lost %td) in %zu samples; augurd CPU %.2f us per track\n",
        configuration.name, result.tracks_per_s, result.published_per_s, result.frames_sent,
        result.received, result.expected, lost, result.samples, cpu_us_per_track);
    print_cpu("augurd", result.augurd_cpu);
    print_cpu("publisher (this process)", result.publisher_cpu);
    const std::string prefix = configuration.prefix;
    report[prefix + "throughput_tracks_per_s"] = result.tracks_per_s;
    report[prefix + "published_tracks_per_s"] = result.published_per_s;
    report[prefix + "estimates_expected"] = result.expected;
    report[prefix + "estimates_received"] = result.received;
    report[prefix + "estimates_lost"] = lost;
    report[prefix + "estimate_samples_received"] = result.samples;
    report[prefix + "augurd_cpu_us_per_track"] = cpu_us_per_track;
    report[prefix + "augurd_cpu_percent"] = result.augurd_cpu;
    report[prefix + "publisher_cpu_percent"] = result.publisher_cpu;
    none_lost = none_lost && lost == 0;
  }
  // Security's share: each secured run against the unsecured one with the same workers.
  for (const std::string secured : {"secure_", "secure_message_"}) {
    if (!report.contains(secured + "workers2_throughput_tracks_per_s") ||
        !report.contains("workers2_throughput_tracks_per_s") ||
        report["workers2_throughput_tracks_per_s"].get<double>() <= 0 ||
        report["workers2_augurd_cpu_us_per_track"].get<double>() <= 0)
      continue;
    const double ratio = report[secured + "workers2_throughput_tracks_per_s"].get<double>() /
                         report["workers2_throughput_tracks_per_s"].get<double>();
    const double cpu_ratio = report[secured + "workers2_augurd_cpu_us_per_track"].get<double>() /
                             report["workers2_augurd_cpu_us_per_track"].get<double>();
    report[secured + "over_unsecured_throughput"] = ratio;
    report[secured + "over_unsecured_augurd_cpu_per_track"] = cpu_ratio;
    std::printf(
        "DDS Security (%s): throughput %.2f of the unsecured run's, augurd CPU per track %.2f "
        "times it\n",
        secured == "secure_" ? "layered" : "message", ratio, cpu_ratio);
  }
  report["load_average_after"] = bench::load_average();
  std::cout << "load average after: " << bench::load_average() << "\n" << report.dump() << "\n";
  std::filesystem::remove_all(dir);
  return none_lost ? 0 : 1;
}
