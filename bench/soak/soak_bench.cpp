// soak_bench.cpp: a long run at a steady load: AGENTS agents at RATE Hz through a real augurd for
// SECONDS, sampling augurd's RSS every second; checks that RSS stays flat and no estimate is lost.
// Writes a CSV that bench/soak/plot_soak.py turns into a plot (bench/soak/README.md).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "bench_support.hpp"
#include "track_traffic.hpp"

namespace {

namespace dds = augur::dds;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
constexpr double kPi = 3.14159265358979323846;

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

std::size_t take_all(dds_entity_t reader) {
  std::size_t valid = 0;
  while (true) {
    constexpr int kBatch = 256;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader, samples, infos, kBatch, kBatch);
    if (count <= 0) return valid;
    for (int i = 0; i < count; ++i) valid += infos[i].valid_data ? 1 : 0;
    dds_return_loan(reader, samples, count);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::stod(argv[1]) : 600;
  const std::size_t agents = argc > 2 ? std::stoul(argv[2]) : 1000;
  const double rate_hz = argc > 3 ? std::stod(argv[3]) : 10;
  const std::string csv_path = argc > 4 ? argv[4] : "soak.csv";
  const std::uint32_t domain = argc > 5 ? static_cast<std::uint32_t>(std::stoul(argv[5])) : 155;

  char pattern[] = "/tmp/augur-soak-XXXXXX";
  const std::string dir = mkdtemp(pattern);
  augur::bench::write_random_models(dir, "soak", 6, 2000);
  const augur::bench::ChildProcess daemon =
      augur::bench::spawn({AUGURD_PATH, "--models", dir, "--domain", std::to_string(domain),
                           "--max-agents", std::to_string(agents * 2)},
                          dir + ".log");
  int exit_code = 0;
  {
    dds::Participant participant(domain, "");
    const dds::Qos input = dds::input_stream_qos();
    const dds::Qos lossless = dds::lossless_reader_qos();
    const dds_entity_t writer =
        dds::check(dds_create_writer(
                       participant.handle(),
                       participant.topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic),
                       input.get(), nullptr),
                   "dds_create_writer(tracks)");
    const dds_entity_t reader = dds::check(
        dds_create_reader(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
            lossless.get(), nullptr),
        "dds_create_reader(likelihoods)");
    const auto match_deadline = Clock::now() + std::chrono::seconds(20);
    dds_publication_matched_status_t matched{};
    while (Clock::now() < match_deadline &&
           (dds_get_publication_matched_status(writer, &matched), matched.current_count == 0)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(
        std::chrono::seconds(1));  // the models are loaded, the reader matched

    // Each agent drives straight legs of 2 s, turning +-90 deg: an event about every 2.5 s.
    std::vector<augur::TrackEncoder> encoders(
        agents, augur::TrackEncoder(augur::TrackEncoderParams{}));
    std::vector<dds::Track> tracks(agents);
    std::size_t expected = 0, received = 0;
    std::ofstream csv(csv_path);
    csv << "time_s,rss_kib,estimates_expected,estimates_received\n";
    const auto frames = static_cast<std::uint64_t>(seconds * rate_hz);
    const auto period = std::chrono::duration<double>(1.0 / rate_hz);
    const auto start = Clock::now();
    auto next_sample = start;
    long halfway_rss = -1, max_rss = 0, last_rss = 0;
    for (std::uint64_t frame = 0; frame < frames; ++frame) {
      std::this_thread::sleep_until(start +
                                    std::chrono::duration_cast<Clock::duration>(period * frame));
      const double stamp = 1000.0 + static_cast<double>(frame) / rate_hz;
      const std::uint64_t leg = static_cast<std::uint64_t>(stamp / 2.0);
      for (std::size_t a = 0; a < agents; ++a) {
        const double heading =
            static_cast<double>(a % 36) * 10.0 * kPi / 180.0 + (leg % 2 == 0 ? 0.0 : kPi / 2);
        tracks[a] = dds::Track{};
        tracks[a].agent_id = 500000 + a;
        tracks[a].vx = 0.5 * std::cos(heading);
        tracks[a].vy = 0.5 * std::sin(heading);
        if (encoders[a].observe({stamp, 0, 0, tracks[a].vx, tracks[a].vy}).has_value()) ++expected;
      }
      const dds::TrackArray message = augur::bench::frame_of(tracks, stamp);
      dds::check_status(dds_write(writer, &message), "dds_write(tracks)");
      received += take_all(reader);
      if (Clock::now() >= next_sample) {
        last_rss = rss_kib(daemon.pid);
        // By half time every agent's symbol history has filled: from there RSS must stay flat.
        if (halfway_rss < 0 && frame >= frames / 2) halfway_rss = last_rss;
        max_rss = std::max(max_rss, last_rss);
        csv << std::chrono::duration<double>(Clock::now() - start).count() << "," << last_rss << ","
            << expected << "," << received << "\n";
        next_sample += std::chrono::seconds(1);
      }
    }
    const auto drain_deadline = Clock::now() + std::chrono::seconds(5);
    while (received < expected && Clock::now() < drain_deadline) {
      received += take_all(reader);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (halfway_rss < 0) halfway_rss = last_rss;
    const double growth =
        halfway_rss > 0 ? static_cast<double>(last_rss - halfway_rss) / halfway_rss : 0.0;
    std::printf(
        "soak_bench: %zu agents at %.0f Hz for %.0f s: estimates %zu of %zu expected (lost %zd); "
        "augurd RSS %ld KiB halfway, %ld at the end (%+.1f %%), max %ld\n",
        agents, rate_hz, seconds, received, expected,
        static_cast<std::ptrdiff_t>(expected - received), halfway_rss, last_rss, growth * 100,
        max_rss);
    // Flat: less than 5 % growth over the second half. None lost.
    if (received != expected || growth > 0.05) exit_code = 1;
  }
  augur::bench::finish(daemon, true);
  fs::remove_all(dir);
  return exit_code;
}
