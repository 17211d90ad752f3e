// spot_replay.cpp: replays an `augur-sim record` file through augurd's shard (no DDS) and prints
// every detection as JSON Lines, so the spotter can be studied and tuned offline on training seeds.
//
// Usage: spot_replay --models DIR --input RECORD.jsonl [--config augurd.json] > detections.jsonl
// The config's "recognition" and "episode" sections apply (docs/recognition.md).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "augur/registry/registry.hpp"
#include "config.hpp"
#include "counters.hpp"
#include "shard.hpp"

namespace {

using augur::server::DetectionRecord;
using augur::server::EstimateRecord;

/// Prints detections in the form of the experiment's detections.jsonl (times in seconds).
class PrintingSink : public augur::server::EstimateSink {
 public:
  void publish(const EstimateRecord& e) override {
    ++estimates;
    if (!print_events) return;
    const nlohmann::json line = {{"event", e.stamp.seconds()},
                                 {"agent_id", e.agent_id},
                                 {"symbol", e.symbol},
                                 {"hypothesis", e.hypothesis},
                                 {"t", e.t},
                                 {"most_likely", e.most_likely}};
    std::cout << line.dump() << "\n";
  }
  bool print_events = false;
  void publish(const DetectionRecord& d) override {
    const nlohmann::json line = {{"agent_id", d.agent_id},     {"behavior", d.behavior},
                                 {"state", d.state},           {"hypothesis", d.hypothesis},
                                 {"start", d.start.seconds()}, {"end", d.end.seconds()},
                                 {"stamp", d.stamp.seconds()}, {"t", d.t},
                                 {"likelihood", d.likelihood}, {"posterior", d.posterior},
                                 {"confidence", d.confidence}};
    std::cout << line.dump() << "\n";
  }
  std::uint64_t estimates = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Replays an augur-sim recording through augurd's spotter and prints the detections"};
  std::string models_dir, input, config_file;
  app.add_option("--models", models_dir, "models directory")->required();
  app.add_option("--input", input, "augur-sim record output (.jsonl)")->required();
  app.add_option("--config", config_file, "augurd config (its recognition and episode sections)");
  bool events = false;
  app.add_flag("--events", events, "also print every estimate (event time, symbol, hypothesis)");
  CLI11_PARSE(app, argc, argv);

  augur::server::DaemonConfig config;
  if (!config_file.empty()) config = augur::server::load_config_file(config_file);
  config.models_dir = models_dir;
  augur::registry::RegistryOptions options;
  options.watch = false;
  augur::registry::ModelRegistry registry(models_dir, options);
  registry.start();

  PrintingSink sink;
  sink.print_events = events;
  augur::server::ShardCounters counters;
  augur::server::AgentBudget budget(config.max_agents, 1);
  augur::server::Shard shard(config, budget, sink, counters);
  augur::server::ShardMessage catalog = augur::server::CatalogUpdate{registry.snapshot()};
  const auto now = std::chrono::steady_clock::now();
  shard.handle(catalog, now);

  std::ifstream in(input);
  if (!in) {
    std::fprintf(stderr, "spot_replay: cannot read %s\n", input.c_str());
    return 1;
  }
  std::string text;
  augur::server::TrackBatch frame;
  double frame_time = -1.0;
  const auto flush = [&] {
    if (frame.tracks.empty()) return;
    augur::server::ShardMessage message = std::move(frame);
    shard.handle(message, now);
    frame = {};
  };
  while (std::getline(in, text)) {
    const auto line = nlohmann::json::parse(text);
    if (line.value("type", "") != "track") continue;
    const double t = line.at("t").get<double>();
    if (t != frame_time) flush();
    frame_time = t;
    augur::server::TrackInput track;
    track.agent_id = line.at("agent_id").get<std::uint64_t>();
    track.x = line.at("x").get<double>();
    track.y = line.at("y").get<double>();
    track.vx = line.at("vx").get<double>();
    track.vy = line.at("vy").get<double>();
    track.stamp = augur::server::Stamp::from_seconds(t);
    frame.tracks.push_back(track);
  }
  flush();
  std::fprintf(stderr, "spot_replay: %llu estimates\n",
               static_cast<unsigned long long>(sink.estimates));
  return 0;
}
