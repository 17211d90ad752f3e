// augurd_bench.cpp: augurd end-to-end latency and throughput, measured beside ddsperf in the same
// run.
//
// 1. ddsperf ping/pong round-trip time (loopback config, its own domain);
// 2. latency: one agent, 6 heading-change models; for every track sample that completes an
//    event (known in advance by running the same encoder here), the time from dds_write of the
//    track to receipt of its BehaviorEstimate;
// 3. ddsperf pub/sub throughput with samples the size of one TrackArray frame;
// 4. throughput: 1,000 agents per frame, 6 models, reliable; every estimate is counted against
//    the number this program predicts with the same encoder (none may be lost).
#include <sched.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "bench_support.hpp"
#include "track_traffic.hpp"

namespace {

namespace dds = augur::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
constexpr int kModels = 6;

using augur::bench::ChildProcess;
using augur::bench::connect;
using augur::bench::Endpoints;
using augur::bench::finish;
using augur::bench::frame_of;
using augur::bench::kFrameStep;
using augur::bench::load_average;
using augur::bench::read_text;
using augur::bench::take_all;
using augur::bench::Taken;
using augur::bench::velocity;

/// Every child of this benchmark uses the loopback-only DDS configuration.
ChildProcess spawn_loopback(const std::vector<std::string>& argv, const std::string& output_path) {
  return augur::bench::spawn(argv, output_path, "file://" AUGUR_LOOPBACK_CONFIG);
}

double median(std::vector<double> values) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const auto index =
      static_cast<std::size_t>(std::min<double>(values.size() - 1, std::floor(p * values.size())));
  return values[index];
}

/// The per-second p50 and p99 RTT lines of `ddsperf ping` ("50% 27.3us 90% ... 99% 74.1us"),
/// gathered over every interleaved ddsperf run of the benchmark.
struct DdsperfRtt {
  std::vector<double> p50_us, p99_us, mean_us;
  double p50() const { return median(p50_us); }
  double p99() const { return median(p99_us); }
  double mean() const { return median(mean_us); }
};

/// One `ddsperf ping`/`pong` run of `seconds`; its per-second lines (but the first, warm-up) join
/// `rtt`. `rate` "" pings back to back (the next ping when the pong arrives); "10Hz" pings as a
/// 10 Hz sensor publishes, so each ping finds both processes idle, like augurd's track frames.
void ddsperf_rtt(int domain, const std::string& dir, int seconds, const std::string& rate,
                 DdsperfRtt& rtt) {
  const auto pong = spawn_loopback({"ddsperf", "-i", std::to_string(domain), "-D",
                                    std::to_string(seconds + 2), "pong", "waitset"},
                                   dir + "/pong.txt");
  std::this_thread::sleep_for(300ms);
  std::vector<std::string> ping_argv{
      "ddsperf", "-i", std::to_string(domain), "-D", std::to_string(seconds), "ping"};
  if (!rate.empty()) ping_argv.push_back(rate);
  ping_argv.push_back("waitset");
  const auto ping = spawn_loopback(ping_argv, dir + "/ping.txt");
  finish(ping, false);
  finish(pong, true);
  const std::string text = read_text(dir + "/ping.txt");
  const std::regex line(
      R"(mean ([0-9.]+)us min [0-9.]+us 50% ([0-9.]+)us 90% [0-9.]+us 99% ([0-9.]+)us)");
  bool first = true;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), line); it != std::sregex_iterator();
       ++it) {
    if (first) {  // the first second holds discovery and warm-up
      first = false;
      continue;
    }
    // ddsperf prints half the round trip ((now - ping stamp) / 2, in update_roundtrip): the
    // true round trip is twice its figure.
    rtt.mean_us.push_back(2.0 * std::stod((*it)[1]));
    rtt.p50_us.push_back(2.0 * std::stod((*it)[2]));
    rtt.p99_us.push_back(2.0 * std::stod((*it)[3]));
  }
}

/// `ddsperf pub size S` into `ddsperf sub`: the median of the per-second sample rates (kS/s).
double ddsperf_throughput(int domain, const std::string& dir, std::size_t size) {
  const auto sub = spawn_loopback(
      {"ddsperf", "-i", std::to_string(domain), "-D", "8", "sub", "waitset"}, dir + "/sub.txt");
  std::this_thread::sleep_for(300ms);
  const auto pub = spawn_loopback(
      {"ddsperf", "-i", std::to_string(domain), "-D", "6", "pub", "size", std::to_string(size)},
      dir + "/pub.txt");
  finish(pub, false);
  finish(sub, true);
  const std::string text = read_text(dir + "/sub.txt");
  const std::regex line(R"(lost (\d+) rate ([0-9.]+) kS/s)");
  std::vector<double> rates;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), line); it != std::sregex_iterator();
       ++it) {
    rates.push_back(std::stod((*it)[2]));
  }
  if (rates.size() > 2) rates.erase(rates.begin());  // warm-up second
  return median(rates);
}

/// Waits up to 1 s for the estimate of one event; nothing when none came.
std::optional<Taken> await_estimate(const Endpoints& endpoints) {
  const std::int64_t deadline = dds_time() + DDS_SECS(1);
  while (dds_time() < deadline) {
    dds_waitset_wait(endpoints.waitset, nullptr, 0, DDS_MSECS(100));
    const Taken taken = take_all(endpoints.estimates_reader);
    if (taken.count > 0) return taken;
  }
  return std::nullopt;
}

/// One kind of latency (track or observation -> estimate), gathered over interleaved chunks.
struct Latency {
  std::vector<double> end_to_end_us;       // dds_write of the input -> receipt of the estimate
  std::vector<double> reader_delivery_us;  // the estimate's source timestamp -> its receipt
  std::size_t missing = 0;
  double p50() const { return percentile(end_to_end_us, 0.5); }
  double p99() const { return percentile(end_to_end_us, 0.99); }
  double mean() const {
    double sum = 0;
    for (double value : end_to_end_us) sum += value;
    return end_to_end_us.empty() ? NAN : sum / end_to_end_us.size();
  }
  double max() const {
    return end_to_end_us.empty() ? NAN
                                 : *std::max_element(end_to_end_us.begin(), end_to_end_us.end());
  }
  void add(std::int64_t sent_ns, const std::optional<Taken>& taken, bool keep) {
    if (!taken.has_value()) {
      ++missing;
      return;
    }
    if (!keep) return;
    end_to_end_us.push_back(static_cast<double>(taken->received_ns - sent_ns) / 1e3);
    reader_delivery_us.push_back(static_cast<double>(taken->received_ns - taken->source_ns) / 1e3);
  }
};

/// One agent driving straight legs of kPeriod frames with 90° turns, as a 10 Hz sensor sees it:
/// frames 0.1 s apart in sensor time and `interval` apart in wall time, so nothing is queued
/// when a frame arrives. Each frame that completes a heading-change event (known by running
/// the same encoder here) is timed from its dds_write to the receipt of its estimate.
class TrackLatencyRun {
 public:
  static constexpr std::uint64_t kPeriod = 6;
  /// `agent`: its own agent id, so that two runs against one augurd (10 Hz and 100 Hz) do not
  /// interleave their sensor stamps (augurd drops an agent's frame that goes back in time).
  TrackLatencyRun(std::chrono::milliseconds interval, std::uint64_t agent)
      : interval_(interval), encoder_(augur::TrackEncoderParams{}), track_(1) {
    track_[0] = augur::dds::Track{};
    track_[0].agent_id = agent;
  }
  void run(const Endpoints& endpoints, std::size_t events_wanted, Latency& latency) {
    for (std::size_t events = 0; events < events_wanted; ++frame_) {
      const double stamp = 1000.0 + frame_ * kFrameStep;
      const auto [vx, vy] = velocity(track_[0].agent_id, frame_, kPeriod);
      track_[0].vx = vx;
      track_[0].vy = vy;
      const bool triggers = encoder_.observe({stamp, 0, 0, vx, vy}).has_value();
      const auto message = frame_of(track_, stamp);
      std::this_thread::sleep_until(next_frame_);
      next_frame_ = Clock::now() + interval_;
      // The null echo answers every frame: its replies to the frames before are dropped here, so
      // that the reply timed is this frame's (augurd answers event frames only: nothing to drop).
      if (triggers) take_all(endpoints.estimates_reader);
      const std::int64_t sent = dds_time();
      dds_write(endpoints.tracks_writer, &message);
      if (!triggers) continue;
      ++events;
      ++total_events_;
      latency.add(sent, await_estimate(endpoints), total_events_ > kWarmUpEvents);
    }
  }

 private:
  static constexpr std::size_t kWarmUpEvents = 10;
  std::chrono::milliseconds interval_;
  augur::TrackEncoder encoder_;
  std::vector<augur::dds::Track> track_;
  std::uint64_t frame_ = 0;
  std::size_t total_events_ = 0;
  Clock::time_point next_frame_ = Clock::now();
};

/// Like ddsperf ping/pong: one observation (every one is an event) at a time, the next sent as
/// soon as its estimate arrives. The same path as tracks minus the encoder.
class ObservationLatencyRun {
 public:
  void run(const Endpoints& endpoints, dds_entity_t observations_writer, std::size_t events_wanted,
           Latency& latency) {
    std::string channel = "heading_change";
    for (std::size_t i = 0; i < events_wanted; ++i, ++sent_) {
      dds::Observation observation{};
      observation.agent_id = 2;
      observation.encoder = channel.data();
      observation.symbol = static_cast<uint32_t>(sent_ % 12);
      observation.sequence_number = sent_ + 1;
      observation.stamp.sec = static_cast<int32_t>(sent_);
      dds::ObservationArray batch{};
      batch.header.frame_id = const_cast<char*>("map");
      batch.header.stamp = observation.stamp;
      batch.observations._buffer = &observation;
      batch.observations._length = 1;
      batch.observations._maximum = 1;
      const std::int64_t sent = dds_time();
      dds_write(observations_writer, &batch);
      latency.add(sent, await_estimate(endpoints), sent_ >= kWarmUpEvents);
    }
  }

 private:
  static constexpr std::size_t kWarmUpEvents = 50;
  std::uint64_t sent_ = 0;
};

/// The stages of one event inside augurd, from its --latency-trace CSV (see latency_trace.hpp).
struct StageTable {
  static constexpr int kStages = 9;  // columns after "agent"
  std::vector<std::array<std::int64_t, kStages>> rows;
};

StageTable read_trace(const std::string& path, std::uint64_t agent, std::size_t skip) {
  StageTable table;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::size_t seen = 0;
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string field;
    std::getline(fields, field, ',');
    if (std::stoull(field) != agent) continue;
    std::array<std::int64_t, StageTable::kStages> row{};
    for (auto& value : row) {
      std::getline(fields, field, ',');
      value = std::stoll(field);
    }
    if (seen++ >= skip) table.rows.push_back(row);
  }
  return table;
}

struct StageRow {
  std::string name;
  double p50_us, p99_us;
};

/// p50 and p99 of each stage (the time from one stamp to the next), then the estimate's
/// delivery to the reader as the bench measured it, then the whole path.
std::vector<StageRow> stage_rows(const StageTable& table, const Latency& latency) {
  static const char* names[] = {"DDS delivery (write -> in augurd's reader)",
                                "wake-up (-> ingest thread runs)",
                                "take",
                                "queue hop (-> worker; 0 inline)",
                                "encode",
                                "score (6 models)",
                                "build the estimate",
                                "write the estimate"};
  std::vector<StageRow> rows;
  for (int stage = 0; stage + 1 < StageTable::kStages; ++stage) {
    std::vector<double> values;
    for (const auto& row : table.rows)
      values.push_back(static_cast<double>(row[stage + 1] - row[stage]) / 1e3);
    rows.push_back({names[stage], percentile(values, 0.5), percentile(values, 0.99)});
  }
  rows.push_back({"delivery to the reader (estimate write -> taken)",
                  percentile(latency.reader_delivery_us, 0.5),
                  percentile(latency.reader_delivery_us, 0.99)});
  rows.push_back({"total (input write -> estimate taken)", latency.p50(), latency.p99()});
  return rows;
}

void print_stage_table(const std::string& title, const std::vector<StageRow>& rows,
                       std::size_t events) {
  std::printf("\n%s (%zu traced events)\n", title.c_str(), events);
  std::printf("| stage | p50 us | p99 us |\n|---|---:|---:|\n");
  for (const auto& row : rows)
    std::printf("| %s | %.1f | %.1f |\n", row.name.c_str(), row.p50_us, row.p99_us);
}

struct Throughput {
  double tracks_per_s;
  std::size_t tracks;
  std::size_t expected_estimates;
  std::size_t received_estimates;
  double seconds;
};

Throughput measure_throughput(const Endpoints& endpoints, std::size_t agents, std::size_t frames) {
  constexpr std::uint64_t kPeriod = 10;
  std::vector<augur::TrackEncoder> encoders(agents,
                                            augur::TrackEncoder(augur::TrackEncoderParams{}));
  std::size_t expected = 0;
  std::vector<std::vector<augur::dds::Track>> storage(frames,
                                                      std::vector<augur::dds::Track>(agents));
  for (std::size_t f = 0; f < frames; ++f) {
    const double stamp = 5000.0 + f * kFrameStep;
    for (std::size_t a = 0; a < agents; ++a) {
      auto& track = storage[f][a];
      track = augur::dds::Track{};
      track.agent_id = 100000 + a;
      std::tie(track.vx, track.vy) = velocity(a, f, kPeriod);
      if (encoders[a].observe({stamp, 0, 0, track.vx, track.vy}).has_value()) ++expected;
    }
  }
  std::atomic<bool> done{false};
  const auto start = Clock::now();
  std::thread publisher([&] {
    for (std::size_t f = 0; f < frames; ++f) {
      const auto message = frame_of(storage[f], 5000.0 + f * kFrameStep);
      while (dds_write(endpoints.tracks_writer, &message) == DDS_RETCODE_TIMEOUT) {
      }
    }
    done = true;
  });
  std::size_t received = 0;
  auto last = Clock::now();
  while (received < expected && Clock::now() - last < 5s) {
    dds_waitset_wait(endpoints.waitset, nullptr, 0, DDS_MSECS(100));
    const std::size_t got = take_all(endpoints.estimates_reader).count;
    if (got > 0) last = Clock::now();
    received += got;
  }
  publisher.join();
  const double seconds = std::chrono::duration<double>(last - start).count();
  return {static_cast<double>(agents * frames) / seconds, agents * frames, expected, received,
          seconds};
}

}  // namespace

int main(int argc, char** argv) {
  const int domain = argc > 1 ? std::atoi(argv[1]) : 96;
  const std::size_t latency_events = argc > 2 ? std::stoul(argv[2]) : 150;
  const std::size_t frames = argc > 3 ? std::stoul(argv[3]) : 400;
  const auto frame_interval = std::chrono::milliseconds(argc > 4 ? std::stoi(argv[4]) : 100);
  const std::size_t rounds = argc > 5 ? std::stoul(argv[5]) : 5;
  // "rt": the benchmark, augurd and ddsperf (children inherit it) run SCHED_FIFO 20 during the
  // latency rounds; "-": as they are. Arguments after it go to augurd (e.g. --spin-us 200).
  const bool realtime = argc > 6 && std::string(argv[6]) == "rt";
  const std::vector<std::string> extra_daemon_args(argv + std::min(argc, 7), argv + argc);
  if (realtime) {
    const sched_param priority{20};
    if (sched_setscheduler(0, SCHED_FIFO, &priority) != 0) std::perror("sched_setscheduler");
  }
  constexpr std::size_t kAgents = 1000;
  constexpr std::size_t kObservationEventsPerRound = 400;

  char dir_template[] = "/tmp/augurd-bench-XXXXXX";
  const std::string dir = mkdtemp(dir_template);
  std::filesystem::create_directories(dir + "/models");
  augur::bench::write_random_models(dir + "/models", "behavior", kModels, 1000);
  std::cout << "load average before: " << load_average() << "\n";
  std::printf(
      "track frames every %lld ms (a 10 Hz sensor: 100), %zu rounds of ddsperf ping/pong "
      "interleaved with "
      "augurd's latency runs\n",
      static_cast<long long>(frame_interval.count()), rounds);

  struct Run {
    std::string name;       // how augurd ran, e.g. "--workers 2"
    std::string prefix;     // its keys in the JSON line, e.g. "workers2_"
    Latency latency;        // track -> estimate at the frame interval (10 Hz by default)
    Latency latency_100hz;  // the same with frames 10 ms apart
    Latency observation_latency;
    Throughput throughput;
    std::vector<StageRow> track_stages, observation_stages;
  };
  DdsperfRtt rtt, rtt_10hz;
  std::vector<Run> runs;
  // The null echo (null_echo.cpp): augurd's topics, types and QoS and nothing else, on its own
  // domain, timed like augurd in every round of every configuration, at both pacings.
  const int echo_domain = domain + 5;
  const auto echo =
      spawn_loopback({AUGUR_NULL_ECHO_PATH, std::to_string(echo_domain)}, dir + "/null_echo.log");
  augur::dds::Participant echo_participant(static_cast<std::uint32_t>(echo_domain), "");
  const Endpoints echo_endpoints = connect(echo_participant);
  Latency echo_latency, echo_latency_100hz;
  TrackLatencyRun echo_tracks(frame_interval, 1), echo_tracks_100hz(10ms, 3);
  // Two workers and inline in the default (continuous spotting) mode, each with listener
  // intake (the default) and without it, and inline in episodic mode, which scores 6 models
  // per event instead of every live hypothesis under each.
  struct Configuration {
    int workers;
    bool episodes;
    bool listener_intake;  // false: --listener-intake false (the ingest thread takes everything)
  };
  // AUGURD=PATH runs another build of augurd (to compare two builds, run after run).
  const char* augurd_override = std::getenv("AUGURD");
  const std::string augurd_path = augurd_override != nullptr ? augurd_override : AUGURD_PATH;
  for (const Configuration configuration :
       {Configuration{2, false, true}, Configuration{2, false, false},
        Configuration{0, false, true}, Configuration{0, false, false},
        Configuration{0, true, true}}) {
    const int workers = configuration.workers;
    const std::string mode = configuration.episodes ? "episodes" : "continuous";
    const int run_domain = domain + 10 + workers + (configuration.episodes ? 5 : 0) +
                           (configuration.listener_intake ? 0 : 1);
    const std::string trace_path = dir + "/trace" + std::to_string(run_domain) + ".csv";
    std::vector<std::string> daemon_argv{augurd_path,
                                         "--models",
                                         dir + "/models",
                                         "--domain",
                                         std::to_string(run_domain),
                                         "--workers",
                                         std::to_string(workers),
                                         "--max-agents",
                                         "20000",
                                         "--log-level",
                                         "warning",
                                         "--latency-trace",
                                         trace_path,
                                         "--recognition",
                                         mode};
    if (!configuration.listener_intake)
      daemon_argv.insert(daemon_argv.end(), {"--listener-intake", "false"});
    daemon_argv.insert(daemon_argv.end(), extra_daemon_args.begin(), extra_daemon_args.end());
    const auto daemon = spawn_loopback(daemon_argv, dir + "/augurd.log");
    Run run{"--workers " + std::to_string(workers) +
                (configuration.episodes ? " --recognition episodes" : "") +
                (configuration.listener_intake ? "" : " --listener-intake false"),
            "workers" + std::to_string(workers) + (configuration.episodes ? "_episodes" : "") +
                (configuration.listener_intake ? "_" : "_no_listener_"),
            {},
            {},
            {},
            {},
            {},
            {}};
    {
      augur::dds::Participant participant(static_cast<std::uint32_t>(run_domain), "");
      const Endpoints endpoints = connect(participant);
      const dds::Qos input = dds::input_stream_qos();
      const dds_entity_t observations_writer = dds::check(
          dds_create_writer(participant.handle(),
                            participant.topic(&augur_msgs_msg_dds__ObservationArray__desc,
                                              dds::kObservationsTopic),
                            input.get(), nullptr),
          "writer");
      std::this_thread::sleep_for(500ms);
      TrackLatencyRun tracks(frame_interval, 1), tracks_100hz(10ms, 3);
      ObservationLatencyRun observations;
      const std::size_t events_per_round = (latency_events + rounds - 1) / rounds;
      for (std::size_t round = 0; round < rounds; ++round) {
        ddsperf_rtt(domain + 1, dir, 3, "", rtt);
        ddsperf_rtt(domain + 1, dir, 3, "10Hz", rtt_10hz);
        echo_tracks.run(echo_endpoints, events_per_round, echo_latency);
        echo_tracks_100hz.run(echo_endpoints, events_per_round, echo_latency_100hz);
        tracks.run(endpoints, events_per_round, run.latency);
        tracks_100hz.run(endpoints, events_per_round, run.latency_100hz);
        observations.run(endpoints, observations_writer, kObservationEventsPerRound,
                         run.observation_latency);
      }
      std::printf(
          "augurd %s: track->estimate latency (1 agent, %d models, %zu events): p50 %.1f "
          "us, "
          "p99 %.1f us, mean %.1f us, max %.1f us, missing %zu\n",
          run.name.c_str(), kModels, run.latency.end_to_end_us.size(), run.latency.p50(),
          run.latency.p99(), run.latency.mean(), run.latency.max(), run.latency.missing);
      std::printf(
          "augurd %s: track->estimate latency at 100 Hz (%zu events): p50 %.1f us, p99 "
          "%.1f us, missing %zu\n",
          run.name.c_str(), run.latency_100hz.end_to_end_us.size(), run.latency_100hz.p50(),
          run.latency_100hz.p99(), run.latency_100hz.missing);
      std::printf(
          "augurd %s: observation->estimate latency (back to back, %zu events): p50 %.1f "
          "us, "
          "p99 %.1f us, mean %.1f us, missing %zu\n",
          run.name.c_str(), run.observation_latency.end_to_end_us.size(),
          run.observation_latency.p50(), run.observation_latency.p99(),
          run.observation_latency.mean(), run.observation_latency.missing);
      run.throughput = measure_throughput(endpoints, kAgents, frames);
      const Throughput& throughput = run.throughput;
      std::printf(
          "augurd %s: throughput (%zu agents/frame, %d models, reliable): %.0f track "
          "updates/s "
          "(%zu tracks in %.2f s), estimates %zu of %zu expected (lost %zd)\n",
          run.name.c_str(), kAgents, kModels, throughput.tracks_per_s, throughput.tracks,
          throughput.seconds, throughput.received_estimates, throughput.expected_estimates,
          static_cast<std::ptrdiff_t>(throughput.expected_estimates) -
              static_cast<std::ptrdiff_t>(throughput.received_estimates));
    }
    finish(daemon, true);
    const StageTable track_trace = read_trace(trace_path, 1, 10);
    const StageTable observation_trace = read_trace(trace_path, 2, 50);
    run.track_stages = stage_rows(track_trace, run.latency);
    run.observation_stages = stage_rows(observation_trace, run.observation_latency);
    print_stage_table("augurd " + run.name + ": track -> estimate, per stage", run.track_stages,
                      track_trace.rows.size());
    print_stage_table("augurd " + run.name + ": observation -> estimate, per stage",
                      run.observation_stages, observation_trace.rows.size());
    runs.push_back(std::move(run));
  }
  finish(echo, true);
  std::printf(
      "\nnull echo, track->estimate at the frame interval (%zu events, interleaved with augurd's "
      "runs): p50 %.1f us, p99 %.1f us, missing %zu\n",
      echo_latency.end_to_end_us.size(), echo_latency.p50(), echo_latency.p99(),
      echo_latency.missing);
  std::printf(
      "null echo, track->estimate at 100 Hz (%zu events): p50 %.1f us, p99 %.1f us, missing %zu\n",
      echo_latency_100hz.end_to_end_us.size(), echo_latency_100hz.p50(), echo_latency_100hz.p99(),
      echo_latency_100hz.missing);
  std::printf(
      "ddsperf ping/pong RTT (twice ddsperf's printed figure) over %zu interleaved seconds: p50 "
      "%.1f us, p99 %.1f us, mean %.1f us\n",
      rtt.p50_us.size(), rtt.p50(), rtt.p99(), rtt.mean());
  std::printf(
      "ddsperf ping/pong RTT at 10 Hz over %zu interleaved seconds: p50 %.1f us, p99 %.1f us\n",
      rtt_10hz.p50_us.size(), rtt_10hz.p50(), rtt_10hz.p99());
  for (const Run& run : runs) {
    std::printf(
        "augurd %s: track p50 / null echo p50: %.2f at the frame interval, %.2f at "
        "100 Hz; p99 / null echo p99: %.2f, %.2f; track p50 / ddsperf RTT p50: %.2f (%.2f of "
        "the 10 Hz RTT)\n",
        run.name.c_str(), run.latency.p50() / echo_latency.p50(),
        run.latency_100hz.p50() / echo_latency_100hz.p50(), run.latency.p99() / echo_latency.p99(),
        run.latency_100hz.p99() / echo_latency_100hz.p99(), run.latency.p50() / rtt.p50(),
        run.latency.p50() / rtt_10hz.p50());
  }

  if (realtime) {  // the throughput runs saturate the cores: not at real-time priority
    const sched_param normal{0};
    sched_setscheduler(0, SCHED_OTHER, &normal);
  }
  const std::size_t frame_bytes = 4 + 4 + 4 + 4 + kAgents * sizeof(augur::dds::Track);
  const double ddsperf_frames_k = ddsperf_throughput(domain + 2, dir, frame_bytes);
  const double ddsperf_small_k = ddsperf_throughput(domain + 3, dir, sizeof(augur::dds::Track));
  std::printf(
      "ddsperf pub/sub, %zu-byte samples (one frame of %zu tracks): %.2f kS/s = %.0f track "
      "updates/s\n",
      frame_bytes, kAgents, ddsperf_frames_k, ddsperf_frames_k * 1000 * kAgents);
  std::printf("ddsperf pub/sub, %zu-byte samples (one track each): %.1f kS/s\n",
              sizeof(augur::dds::Track), ddsperf_small_k);
  std::cout << "load average after: " << load_average() << "\n";

  nlohmann::json report = {{"ddsperf_rtt_p50_us", rtt.p50()},
                           {"ddsperf_rtt_p99_us", rtt.p99()},
                           {"ddsperf_rtt_10hz_p50_us", rtt_10hz.p50()},
                           {"ddsperf_rtt_10hz_p99_us", rtt_10hz.p99()},
                           {"frame_interval_ms", frame_interval.count()},
                           {"realtime", realtime},
                           {"ddsperf_frame_kSps", ddsperf_frames_k},
                           {"ddsperf_track_sized_kSps", ddsperf_small_k},
                           {"null_echo_10hz_p50_us", echo_latency.p50()},
                           {"null_echo_10hz_p99_us", echo_latency.p99()},
                           {"null_echo_100hz_p50_us", echo_latency_100hz.p50()},
                           {"null_echo_100hz_p99_us", echo_latency_100hz.p99()}};
  bool all_delivered = true;
  for (const Run& run : runs) {
    const std::string& prefix = run.prefix;
    // "10hz": at the frame interval, 100 ms unless INTERVAL_MS says otherwise.
    report[prefix + "track_10hz_p50_us"] = run.latency.p50();
    report[prefix + "track_10hz_p99_us"] = run.latency.p99();
    report[prefix + "track_100hz_p50_us"] = run.latency_100hz.p50();
    report[prefix + "track_100hz_p99_us"] = run.latency_100hz.p99();
    report[prefix + "track_10hz_p50_over_null_echo"] = run.latency.p50() / echo_latency.p50();
    report[prefix + "track_100hz_p50_over_null_echo"] =
        run.latency_100hz.p50() / echo_latency_100hz.p50();
    report[prefix + "track_10hz_p99_over_null_echo"] = run.latency.p99() / echo_latency.p99();
    report[prefix + "latency_p50_us"] = run.latency.p50();
    report[prefix + "latency_p99_us"] = run.latency.p99();
    report[prefix + "latency_ratio_p50"] = run.latency.p50() / rtt.p50();
    report[prefix + "latency_ratio_10hz_p50"] = run.latency.p50() / rtt_10hz.p50();
    report[prefix + "observation_latency_p50_us"] = run.observation_latency.p50();
    report[prefix + "observation_latency_p99_us"] = run.observation_latency.p99();
    report[prefix + "observation_latency_ratio_p50"] = run.observation_latency.p50() / rtt.p50();
    report[prefix + "throughput_tracks_per_s"] = run.throughput.tracks_per_s;
    report[prefix + "estimates_expected"] = run.throughput.expected_estimates;
    report[prefix + "estimates_received"] = run.throughput.received_estimates;
    nlohmann::json stages = nlohmann::json::object();
    for (const StageRow& row : run.track_stages) stages[row.name] = row.p50_us;
    report[prefix + "track_stage_p50_us"] = stages;
    all_delivered = all_delivered && run.latency.missing == 0 && run.latency_100hz.missing == 0 &&
                    run.observation_latency.missing == 0 &&
                    run.throughput.received_estimates == run.throughput.expected_estimates;
  }
  all_delivered = all_delivered && echo_latency.missing == 0 && echo_latency_100hz.missing == 0;
  std::cout << report.dump() << "\n";
  std::filesystem::remove_all(dir);
  return all_delivered ? 0 : 1;
}
