// shard_bench.cpp: the scoring cost of augurd per event, without DDS: frames of tracks through one
// Shard (encoder, spotter or episodes, estimates built), timed; optionally every estimate and
// detection written out in full (hex floats), so that two builds can be compared bit for bit.
//
// Usage: shard_bench [--mode continuous|episodes] [--traffic ingest|wander] [--agents 1000]
//                    [--frames 600] [--models DIR] [--dump FILE] [--evict-mb MB]
// Without --models: the 6 random heading-change models of augurd_ingest_bench (seed 1000).
// "ingest" traffic is augurd_ingest_bench's (straight legs of 10 frames, turning ±90°); "wander"
// gives each agent legs of 2-12 s, turns of any size, now and then a stop, and rectangles
// (seeded). --evict-mb writes that many MB between frames, outside the timed part, so that each
// frame finds the shard's data out of the caches: with --agents 1, the cost of one event as a
// 10 Hz sensor's frame meets it in augurd (augurd_bench's score stage), without DDS.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "augur/registry/registry.hpp"
#include "bench_support.hpp"
#include "config.hpp"
#include "counters.hpp"
#include "shard.hpp"

namespace {

using augur::server::DetectionRecord;
using augur::server::EstimateRecord;
constexpr double kPi = 3.14159265358979323846;
constexpr double kFrameStep = 0.1;  // s, as augurd_ingest_bench

/// Counts what the shard publishes and, with a file, writes every field of it.
class DumpingSink : public augur::server::EstimateSink {
 public:
  void publish(const EstimateRecord& e) override {
    ++estimates;
    if (out == nullptr) return;
    std::fprintf(out, "E %a %llu %s %llu %u %u %s %a %llu |", e.stamp.seconds(),
                 static_cast<unsigned long long>(e.agent_id), e.encoder.c_str(),
                 static_cast<unsigned long long>(e.episode), e.t, e.symbol, e.most_likely.c_str(),
                 e.most_likely_fraction, static_cast<unsigned long long>(e.hypothesis));
    for (const auto& s : e.scores) {
      std::fprintf(out, " %s %a %a %a %a %d %d", s.model.c_str(), s.log_p, s.posterior,
                   s.likelihood, s.fraction, s.occurring ? 1 : 0, s.normalizer_exact ? 1 : 0);
    }
    std::fprintf(out, " |");
    for (double p : e.next_symbol_probabilities) std::fprintf(out, " %a", p);
    std::fprintf(out, "\n");
  }
  void publish(const DetectionRecord& d) override {
    ++detections;
    if (out == nullptr) return;
    std::fprintf(out, "D %a %llu %s %s %llu %s %a %a %u %a %a %a\n", d.stamp.seconds(),
                 static_cast<unsigned long long>(d.agent_id), d.encoder.c_str(), d.behavior.c_str(),
                 static_cast<unsigned long long>(d.hypothesis), d.state.c_str(), d.start.seconds(),
                 d.end.seconds(), d.t, d.likelihood, d.posterior, d.confidence);
  }
  std::FILE* out = nullptr;
  std::uint64_t estimates = 0, detections = 0;
};

/// One wandering agent: legs of 2-12 s at 0.5 m/s, turns of up to 180° in 1 s, stops of up to
/// 6 s after one leg in ten; half the time instead a 6 x 3 m rectangle (+90° turns) that ends
/// standing still for 4 s.
struct Wanderer {
  explicit Wanderer(unsigned seed) : rng(seed) {}
  /// The velocity of the next frame; moves x, y.
  std::pair<double, double> step() {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    double speed = 0.5;
    if (stop_left > 0.0) {
      speed = 0.0;
      stop_left -= kFrameStep;
    } else if (turn_left > 0.0) {
      heading += turn_rate * kFrameStep;
      turn_left -= kFrameStep;
      speed = 0.3;
    } else if ((leg_left -= kFrameStep) <= 0.0) {
      if (box_legs > 0) --box_legs;
      if (box_legs == 0 && unit(rng) < 0.5) box_legs = 4;
      if (box_legs > 0) {
        leg_left = box_legs % 2 == 0 ? 12.0 : 6.0;
        turn_left = 1.0;
        turn_rate = kPi / 2;
        if (box_legs == 1) stop_left = 4.0;
      } else {
        leg_left = 2.0 + 10.0 * unit(rng);
        turn_left = 1.0;
        turn_rate = (2.0 * unit(rng) - 1.0) * kPi;
        if (unit(rng) < 0.1) stop_left = 6.0 * unit(rng);
      }
    }
    const double vx = speed * std::cos(heading), vy = speed * std::sin(heading);
    x += vx * kFrameStep;
    y += vy * kFrameStep;
    return {vx, vy};
  }
  std::mt19937 rng;
  int box_legs = 0;
  double heading = 0.0, leg_left = 5.0, turn_left = 0.0, turn_rate = 0.0, stop_left = 0.0;
  double x = 0.0, y = 0.0;
};

/// augurd_ingest_bench's traffic (bench/server/track_traffic.cpp, velocity()).
std::pair<double, double> ingest_velocity(std::uint64_t agent, std::uint64_t frame) {
  constexpr std::uint64_t kPeriod = 10;
  const std::uint64_t leg = frame / kPeriod;
  const double heading =
      static_cast<double>(agent % 36) * 10.0 * kPi / 180.0 + (leg % 2 == 0 ? 0.0 : kPi / 2);
  return {0.5 * std::cos(heading), 0.5 * std::sin(heading)};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Times frames of tracks through one augurd shard (no DDS)"};
  std::string mode = "continuous", traffic = "ingest", models_dir, dump;
  std::size_t agents = 1000, frames = 600, warm_up = 100, evict_mb = 0;
  app.add_option("--mode", mode, "recognition mode: continuous or episodes");
  app.add_option("--traffic", traffic, "ingest or wander");
  app.add_option("--agents", agents, "tracks per frame");
  app.add_option("--frames", frames, "frames timed (after --warm-up frames)");
  app.add_option("--warm-up", warm_up, "frames before timing starts");
  app.add_option("--models", models_dir, "models directory (default: 6 random models)");
  app.add_option("--dump", dump, "write every estimate and detection to this file");
  app.add_option("--evict-mb", evict_mb, "MB written between frames (0: none), to time cold events");
  CLI11_PARSE(app, argc, argv);

  const std::string temp =
      std::filesystem::temp_directory_path() / ("augur-shard-bench-" + std::to_string(getpid()));
  if (models_dir.empty()) {
    std::filesystem::create_directories(temp);
    augur::bench::write_random_models(temp, "behavior", 6, 1000);
    models_dir = temp;
  }
  augur::server::DaemonConfig config;
  config.models_dir = models_dir;
  config.recognition.mode = mode;
  augur::registry::RegistryOptions options;
  options.watch = false;
  augur::registry::ModelRegistry registry(models_dir, options);
  registry.start();
  if (!temp.empty()) std::filesystem::remove_all(temp);

  DumpingSink sink;
  if (!dump.empty()) sink.out = std::fopen(dump.c_str(), "w");
  augur::server::ShardCounters counters;
  augur::server::AgentBudget budget(config.max_agents, 1);
  augur::server::Shard shard(config, budget, sink, counters);
  const auto now = std::chrono::steady_clock::now();
  augur::server::ShardMessage catalog = augur::server::CatalogUpdate{registry.snapshot()};
  shard.handle(catalog, now);

  std::vector<Wanderer> wanderers;
  for (std::size_t a = 0; a < agents; ++a) wanderers.emplace_back(static_cast<unsigned>(a + 1));
  const auto frame_id = std::make_shared<const std::string>("map");
  augur::server::TrackBatch frame;
  frame.tracks.resize(agents);
  frame.frame_ids.push_back(frame_id);
  std::vector<unsigned char> evictor(evict_mb << 20);
  std::chrono::steady_clock::duration timed{};
  std::uint64_t events_before = 0;
  for (std::size_t f = 0; f < warm_up + frames; ++f) {
    if (f == warm_up) events_before = sink.estimates;
    for (std::size_t a = 0; a < agents; ++a) {
      augur::server::TrackInput& track = frame.tracks[a];
      track = augur::server::TrackInput{};
      track.agent_id = 100000 + a;
      if (traffic == "wander") {
        std::tie(track.vx, track.vy) = wanderers[a].step();
        track.x = wanderers[a].x;
        track.y = wanderers[a].y;
      } else {
        std::tie(track.vx, track.vy) = ingest_velocity(a, f);  // at x = y = 0, as that bench
      }
      track.stamp = augur::server::Stamp::from_seconds(5000.0 + f * kFrameStep);
      track.frame_id = frame_id.get();
    }
    augur::server::ShardMessage message = frame;
    volatile unsigned char* evict = evictor.data();  // stores the compiler must keep
    for (std::size_t i = 0; i < evictor.size(); i += 64) evict[i] = static_cast<unsigned char>(f);
    const auto start = std::chrono::steady_clock::now();
    shard.handle(message, now);
    if (f >= warm_up) timed += std::chrono::steady_clock::now() - start;
  }
  if (sink.out != nullptr) std::fclose(sink.out);
  const double seconds = std::chrono::duration<double>(timed).count();
  const auto events = sink.estimates - events_before;
  std::printf(
      "%s %s: %zu agents, %zu frames: %.1f ns/track, %.2f us/event (%llu events), %.0f "
      "tracks/s, %llu detections in all\n",
      mode.c_str(), traffic.c_str(), agents, frames,
      1e9 * seconds / static_cast<double>(agents * frames),
      1e6 * seconds / static_cast<double>(std::max<std::uint64_t>(events, 1)),
      static_cast<unsigned long long>(events), static_cast<double>(agents * frames) / seconds,
      static_cast<unsigned long long>(sink.detections));
  return 0;
}
