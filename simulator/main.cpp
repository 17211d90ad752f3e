// main.cpp: the augur-sim command line: the live demo over DDS and `record` to JSON Lines.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "augur/dds/topics.hpp"
#include "augur/sim/behaviors.hpp"
#include "augur/sim/config.hpp"
#include "augur/sim/continuous.hpp"
#include "augur/sim/data_files.hpp"
#include "augur/sim/dds_publisher.hpp"
#include "augur/sim/episode.hpp"
#include "augur/sim/error.hpp"
#include "augur/sim/experiment.hpp"
#include "augur/sim/jsonl_writer.hpp"
#include "augur/sim/progress.hpp"
#include "augur/sim/render.hpp"
#include "augur/sim/simulation.hpp"
#include "augur/sim/world.hpp"

namespace {

// Set by SIGINT/SIGTERM; the episode loop checks it after every control tick.
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

struct Common {
  std::string world = "office";
  std::string behaviors;
  std::string config;
  std::string behavior;
  bool random = false;
  std::string setting = "paper";
  std::uint64_t seed = 1;
  std::size_t episodes = 0;
  std::optional<double> noise_scale;
  bool continuous = false;
  std::size_t agents = 1;
  double minutes = 0.0;
};

void add_common(CLI::App& app, Common& c) {
  app.add_option("--world", c.world, "World file, or the name of one in the data directory (office, cluttered)")
      ->capture_default_str();
  app.add_option("--behaviors", c.behaviors, "Behavior polygons (default: the data directory's behaviors.json)");
  app.add_option("--config", c.config, "JSON file overriding simulation parameters (see docs/simulator.md)");
  auto* b = app.add_option("--behavior", c.behavior, "Drive only this behavior (rectangle, triangle, trapezoid, "
                                                      "convex_box, concave_box, hourglass)");
  app.add_flag("--random", c.random, "Draw a random behavior each episode (the default)")->excludes(b);
  app.add_option("--seed", c.seed, "Seed; a seed gives identical output every run")->capture_default_str();
  app.add_option("--setting", c.setting,
                 "paper: laps start at the first vertex; hard: a random start vertex and twice the sensor noise")
      ->check(CLI::IsMember({"paper", "hard"}))
      ->capture_default_str();
  app.add_option("--noise-scale", c.noise_scale,
                 "Every sensor noise times this (default: 1 in the paper setting, 2 in the hard one)")
      ->check(CLI::NonNegativeNumber);
  auto* continuous =
      app.add_flag("--continuous", c.continuous,
                   "Continuous mode: --agents agents drive the behaviors back to back, with pauses "
                   "and aimless motion between (docs/simulator.md)");
  app.add_option("--agents", c.agents, "Continuous mode: agents, 1 to 8")
      ->check(CLI::Range(1, 8))
      ->needs(continuous)
      ->capture_default_str();
  app.add_option("--minutes", c.minutes,
                 "Continuous mode: simulated minutes to run (live: 0 runs until interrupted)")
      ->check(CLI::NonNegativeNumber)
      ->needs(continuous)
      ->capture_default_str();
  continuous->excludes(b);
}

// The run summary of continuous mode on stderr: every identity the tracker lost is counted.
void print_summary(const augur::sim::ContinuousSummary& summary, double wall_s) {
  const double simulated = summary.t_end - summary.t_start;
  std::fprintf(
      stderr,
      "augur-sim: %.0f simulated s in %.1f wall s (%.0fx real time); identity switches %d\n",
      simulated, wall_s, wall_s > 0.0 ? simulated / wall_s : 0.0, summary.identity_switches());
  for (const auto& a : summary.agents) {
    std::fprintf(stderr,
                 "  agent %u: %d behaviors completed, %d abandoned; tracked in %d of %d frames; "
                 "%zu track ids, "
                 "%d identity switches, %d losses\n",
                 a.agent, a.behaviors_completed, a.behaviors_abandoned, a.frames_tracked, a.frames,
                 a.track_ids.size(), a.identity_switches, a.tracks_lost);
  }
}

struct Loaded {
  augur::sim::World world;
  augur::sim::BehaviorLibrary library;
  augur::sim::SimConfig config;
};

Loaded load(const Common& c) {
  Loaded l{augur::sim::World::load(augur::sim::resolve_world(c.world)),
           augur::sim::BehaviorLibrary::load(c.behaviors.empty() ? augur::sim::default_behaviors_file() : c.behaviors),
           {}};
  if (!c.config.empty()) l.config.apply_file(c.config);
  l.config = augur::sim::experiment_setting(l.config, c.setting, c.noise_scale);
  if (!c.behavior.empty()) (void)l.library.find(c.behavior);  // fail early on an unknown name
  return l;
}

int run_live(const Common& c, bool realtime, std::uint32_t domain, const std::string& dds_config, bool no_scan) {
  Loaded l = load(c);
  augur::sim::Simulation sim(l.world, l.config);
  augur::sim::EpisodeGenerator gen(l.world, l.library, l.config.experiment, c.seed);
  augur::sim::DdsPublisher publisher(domain, dds_config, !no_scan);
  std::fprintf(stderr, "augur-sim: world %s, domain %u, seed %llu, %s; publishing %s, %s%s%s\n",
               l.world.name().c_str(), domain, static_cast<unsigned long long>(c.seed),
               realtime ? "real time" : "as fast as possible", augur::dds::kTracksTopic,
               no_scan ? "" : augur::dds::kScanTopic, no_scan ? "" : ", ", augur::dds::kGroundTruthTopic);
  const auto wall0 = std::chrono::steady_clock::now();
  const double sim0 = sim.time();
  const auto hook = [&](double t) {
    if (realtime)
      std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(t - sim0)));
    return !g_stop.load();
  };
  if (c.continuous) {
    augur::sim::ContinuousSimulation continuous(l.world, l.library, l.config, c.agents, c.seed);
    std::fprintf(stderr, "augur-sim: continuous, %zu agents, %s; truth segments on %s\n", c.agents,
                 c.minutes > 0.0 ? (std::to_string(c.minutes) + " simulated minutes").c_str()
                                 : "until interrupted",
                 augur::dds::kTruthTopic);
    const auto summary = continuous.run(60.0 * c.minutes, &publisher, hook);
    print_summary(summary,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
    return 0;
  }
  for (std::size_t e = 0; (c.episodes == 0 || e < c.episodes) && !g_stop.load(); ++e) {
    const auto spec = gen.next(c.behavior);
    std::fprintf(stderr, "episode %u: %s, scale %.2f, %s, heading %.0f deg, start (%.2f, %.2f)\n", spec.index,
                 spec.behavior.c_str(), spec.params.scale, spec.params.clockwise ? "cw" : "ccw",
                 spec.params.heading * 57.29577951308232, spec.params.origin.x, spec.params.origin.y);
    const auto r = sim.run_episode(spec, &publisher, hook);
    std::fprintf(stderr, "episode %u: %s after %.1f s, tracked in %d of %d frames\n", spec.index,
                 r.completed ? "done" : "stopped", r.t_end - r.t_start, r.frames_tracked, r.frames);
  }
  return 0;
}

// `record --continuous`: the run as JSON Lines, with a progress bar over simulated minutes.
int record_continuous(const Common& c, const Loaded& l, augur::sim::JsonlWriter& writer,
                      std::ofstream& out, const std::string& out_path) {
  augur::sim::ContinuousSimulation sim(l.world, l.library, l.config, c.agents, c.seed);
  const std::size_t minutes = static_cast<std::size_t>(std::ceil(c.minutes));
  augur::sim::ProgressBar bar(stderr, minutes, "record", "minutes");
  const double sim0 = sim.time();
  const auto wall0 = std::chrono::steady_clock::now();
  long shown = -1;  // the bar is redrawn every 10 simulated seconds
  const auto hook = [&](double t) {
    if (static_cast<long>((t - sim0) / 10.0) != shown) {
      shown = static_cast<long>((t - sim0) / 10.0);
      bar.update(static_cast<std::size_t>((t - sim0) / 60.0), t - sim0);
    }
    return !g_stop.load();
  };
  const auto summary = sim.run(60.0 * c.minutes, &writer, hook);
  bar.update(minutes, sim.time() - sim0);
  bar.finish();
  out.flush();
  if (!out) throw augur::sim::SimError(152, out_path, "write failed (disk full?)");
  print_summary(summary,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
  std::fprintf(stderr, "augur-sim: wrote %zu agents (%.0f simulated s) to %s\n", c.agents,
               sim.time() - sim0, out_path.c_str());
  return g_stop.load() ? 130 : 0;
}

int run_record(const Common& c, const std::string& out_path) {
  Loaded l = load(c);
  std::ofstream out(out_path);
  if (!out) throw augur::sim::SimError(151, out_path, "cannot open the output file for writing");
  augur::sim::Simulation sim(l.world, l.config);
  augur::sim::EpisodeGenerator gen(l.world, l.library, l.config.experiment, c.seed);
  augur::sim::JsonlWriter writer(out);
  writer.write_header({{"seed", c.seed},
                       {"mode", c.continuous ? "continuous" : "episodes"},
                       {"agents", c.continuous ? c.agents : 1},
                       {"minutes", c.minutes},
                       {"episodes", c.continuous ? 0 : c.episodes},
                       {"world", l.world.name()},
                       {"behavior", c.behavior.empty() ? "random" : c.behavior},
                       {"setting", c.setting},
                       {"frame_id", "map"},
                       {"observer",
                        {{"x", l.world.observer().x},
                         {"y", l.world.observer().y},
                         {"theta", l.world.observer().theta}}},
                       {"config", l.config.to_json()}});
  if (c.continuous) return record_continuous(c, l, writer, out, out_path);
  augur::sim::ProgressBar bar(stderr, c.episodes, "record");
  const double sim0 = sim.time();
  const auto hook = [&](double) { return !g_stop.load(); };
  std::size_t e = 0;
  for (; e < c.episodes && !g_stop.load(); ++e) {
    bar.update(e, sim.time() - sim0);
    sim.run_episode(gen.next(c.behavior), &writer, hook);
  }
  bar.update(e, sim.time() - sim0);
  bar.finish();
  out.flush();
  if (!out) throw augur::sim::SimError(152, out_path, "write failed (disk full?)");
  std::fprintf(stderr, "augur-sim: wrote %zu episodes (%.0f simulated s) to %s\n", e, sim.time() - sim0, out_path.c_str());
  return g_stop.load() ? 130 : 0;
}

// The options the lap experiment and the sweep share; returns the --domain option.
CLI::Option* add_experiment_options(CLI::App& app, augur::sim::ExperimentOptions& o, std::uint32_t& domain,
                                    bool& no_figures) {
  app.add_option("--episodes", o.episodes, "Episodes per behavior and seed")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", o.seed, "First seed (never a training seed: see the models' \"training\")")
      ->capture_default_str();
  auto* runs = app.add_option("--runs", o.runs, "Seeds --seed, --seed + 1, ...: every figure gets a 95 % interval")
                   ->check(CLI::PositiveNumber)
                   ->capture_default_str();
  app.add_option("--seeds", o.seeds, "Seeds, comma-separated (instead of --seed and --runs)")
      ->delimiter(',')
      ->excludes(runs);
  app.add_option("-o,--output", o.out_dir, "Output directory")->required();
  app.add_option("--encoder", o.encoder,
                 std::string("Model set: plugins/models/ENCODER (heading_change, turn_leg_ratio); default ") +
                     augur::sim::kDefaultEncoder);
  app.add_option("--models", o.models_dir, "Model directory (overrides --encoder's set)");
  app.add_option("--augurd", o.augurd, "augurd executable (default: the one beside augur-sim)");
  app.add_option("--world", o.world, "World file or name")->capture_default_str();
  app.add_option("--behaviors", o.behaviors_file,
                 "Behavior polygons (default: the data directory's behaviors.json)");
  app.add_option("--config", o.config_file, "JSON file overriding simulation parameters");
  app.add_flag("--no-figures", no_figures, "Skip the matplotlib figures");
  return app.add_option("--domain", domain,
                        "DDS domain for augurd and the experiment (default: a free one of 201-230)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "augur-sim: the Simbody two-robot simulator and laser tracker of Augur.\n"
      "An observer robot tracks an agent robot driving the paper's six behaviors with a planar "
      "laser.\n\n"
      "Examples:\n"
      "  augur-sim --realtime --domain 0 --behavior triangle    live demo over DDS (loopback)\n"
      "  augur-sim --episodes 20 --seed 7                       20 episodes as fast as possible\n"
      "  augur-sim record -o runs.jsonl --episodes 100 --seed 1 record tracks and ground truth\n"
      "  augur-sim --continuous --agents 4 --realtime           four agents, behaviors back to "
      "back\n"};
  app.set_version_flag("--version", "augur-sim 0.1.0");
  Common live;
  bool realtime = false;
  bool no_scan = false;
  std::uint32_t domain = 0;
  std::string dds_config;
  add_common(app, live);
  app.add_flag("--realtime", realtime, "Pace the simulation to the wall clock (the demo); default: as fast as possible");
  app.add_option("--domain", domain, "DDS domain id")->capture_default_str();
  app.add_option("--dds-config", dds_config,
                 "Cyclone DDS config file; default: the built-in loopback-only config, no multicast");
  app.add_option("--episodes", live.episodes, "Episodes to run; 0 runs until interrupted")->capture_default_str();
  app.add_flag("--no-scan", no_scan, "Do not publish the laser scan (rt/augur/scan)");

  Common rec;
  rec.episodes = 10;
  rec.minutes = 10.0;
  std::string out_path;
  auto* record = app.add_subcommand("record", "Record episodes as JSON Lines (tracks, ground truth), as fast as possible");
  add_common(*record, rec);
  record->add_option("-o,--output", out_path, "Output file (.jsonl)")->required();
  record->add_option("--episodes", rec.episodes, "Episodes to record")->capture_default_str()->check(CLI::PositiveNumber);
  record->footer(
      "Examples:\n  augur-sim record -o runs.jsonl --episodes 100 --seed 1 --world office\n"
      "  augur-sim record -o stream.jsonl --continuous --agents 4 --minutes 10 --seed 1");

  augur::sim::ExperimentOptions experiment_options;
  auto* experiment = app.add_subcommand(
      "experiment", "The paper's experiment: every behavior x --episodes through augurd over DDS, with figures");
  std::uint32_t experiment_domain = 0;
  bool no_figures = false;
  CLI::Option* experiment_domain_option =
      add_experiment_options(*experiment, experiment_options, experiment_domain, no_figures);
  experiment
      ->add_option(
          "--setting", experiment_options.setting,
          "paper: laps start at the first vertex; hard: a random start vertex and twice the sensor "
          "noise; continuous: --agents agents drive behaviors back to back, scored by segmental F1")
      ->check(CLI::IsMember({"paper", "hard", "continuous"}))
      ->capture_default_str();
  experiment
      ->add_option("--agents", experiment_options.agents, "Continuous setting: agents, 1 to 8")
      ->check(CLI::Range(1, 8))
      ->capture_default_str();
  experiment
      ->add_option("--minutes", experiment_options.minutes, "Continuous setting: simulated minutes")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  experiment
      ->add_option("--noise-scale", experiment_options.noise_scale,
                   "Every sensor noise times this (default: 1 in the paper setting, 2 in the hard one)")
      ->check(CLI::NonNegativeNumber);
  experiment->footer(
      "Example:\n  augur-sim experiment --episodes 10 --seed 1 -o results/paper\n"
      "  augur-sim experiment --setting hard --seeds 1,2,3,4,5 -o results/hard   (95 % intervals)\n"
      "  augur-sim experiment --setting hard --encoder heading_change --seed 2 -o results/hard-hc\n"
      "  augur-sim experiment --setting continuous --agents 3 --minutes 10 --seed 5 -o "
      "results/continuous");

  augur::sim::ExperimentOptions sweep_options;
  sweep_options.setting = "hard";
  sweep_options.runs = 5;
  std::vector<double> sweep_noise = {1, 2, 3, 4, 6};
  auto* sweep = app.add_subcommand(
      "sweep", "The experiment against sensor noise: accuracy and mean-L highest-from per noise scale");
  std::uint32_t sweep_domain = 0;
  bool sweep_no_figures = false;
  CLI::Option* sweep_domain_option = add_experiment_options(*sweep, sweep_options, sweep_domain, sweep_no_figures);
  sweep->add_option("--setting", sweep_options.setting, "paper or hard")
      ->check(CLI::IsMember({"paper", "hard"}))
      ->capture_default_str();
  sweep->add_option("--noise", sweep_noise, "Noise scales, comma-separated")
      ->delimiter(',')
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  sweep->footer("Example:\n  augur-sim sweep --noise 1,2,3,4,6 --seeds 1,2,3,4,5 -o results/sweep");

  augur::sim::RenderOptions render_options;
  auto* render = app.add_subcommand("render", "Draw an episode top-down: a PNG, or with --episode an animated GIF");
  render->add_option("-o,--output", render_options.out, "FILE.png (or FILE.gif with --episode)")->required();
  render->add_option("--seed", render_options.seed, "Seed")->capture_default_str();
  render->add_flag("--episode", render_options.episode, "Animate the whole episode with the live L bars (GIF)");
  render->add_option("--behavior", render_options.behavior, "Behavior (default: a random one)");
  render->add_option("--setting", render_options.setting, "paper or hard")
      ->check(CLI::IsMember({"paper", "hard"}))
      ->capture_default_str();
  render->add_option("--world", render_options.world, "World file or name")->capture_default_str();
  render->add_option("--behaviors", render_options.behaviors_file,
                     "Behavior polygons (default: the data directory's behaviors.json)");
  render->add_option("--noise-scale", render_options.noise_scale, "Every sensor noise times this")
      ->check(CLI::NonNegativeNumber);
  render->add_option("--encoder", render_options.encoder, "Model set for the L bars");
  render->add_option("--models", render_options.models_dir, "Model directory for the L bars");
  render->footer("Example:\n  augur-sim render --seed 4 -o scene.png\n  augur-sim render --episode --behavior hourglass -o episode.gif");

  CLI11_PARSE(app, argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    if (record->parsed()) return run_record(rec, out_path);
    if (render->parsed()) return augur::sim::run_render(render_options);
    if (experiment->parsed()) {
      experiment_options.figures = !no_figures;
      if (experiment_domain_option->count() > 0) experiment_options.domain = experiment_domain;
      return augur::sim::run_experiment(experiment_options);
    }
    if (sweep->parsed()) {
      sweep_options.figures = !sweep_no_figures;
      if (sweep_domain_option->count() > 0) sweep_options.domain = sweep_domain;
      return augur::sim::run_sweep(sweep_options, sweep_noise);
    }
    return run_live(live, realtime, domain, dds_config, no_scan);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "augur-sim: %s\n", e.what());
    return 1;
  }
}
