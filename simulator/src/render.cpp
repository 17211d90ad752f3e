// render.cpp: one episode captured frame by frame into a scene file, drawn by plot_render.py.
#include "augur/sim/render.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "augur/core/recognizer.hpp"
#include "augur/sim/data_files.hpp"
#include "augur/sim/episode.hpp"
#include "augur/sim/error.hpp"
#include "augur/sim/experiment_support.hpp"
#include "augur/sim/experiment.hpp"
#include "augur/sim/model_set.hpp"
#include "augur/sim/simulation.hpp"

namespace augur::sim {
namespace {

namespace fs = std::filesystem;

/// Keeps what the pictures need of every frame, and scores the agent's track as it goes.
class SceneRecorder : public FrameSink {
 public:
  SceneRecorder(const ModelSet& set, std::size_t every) : set_(set), encoder_(set.encoder.track),
                                                          recognizers_(set.models), every_(every) {}

  void frame(const Frame& f) override {
    const TrackEstimate* track = nullptr;
    for (const auto& t : *f.tracks) {
      if (t.id == f.truth.agent_id) track = &t;
    }
    if (track != nullptr) {
      if (const auto symbol = encoder_.observe({f.t, track->x, track->y, track->vx, track->vy})) {
        recognizers_.observe(*symbol);
      }
      trail_.push_back({track->x, track->y});
    }
    if (count_++ % every_ != 0) return;
    nlohmann::json scan = nlohmann::json::array();
    for (std::size_t i = 0; i < f.scan->ranges.size(); i += 2) {
      const double r = f.scan->ranges[i];
      if (!std::isfinite(r) || r >= f.scan->range_max) continue;
      const double a = f.scan->sensor.theta + f.scan->angle_min + static_cast<double>(i) * f.scan->angle_increment;
      scan.push_back({f.scan->sensor.x + r * std::cos(a), f.scan->sensor.y + r * std::sin(a)});
    }
    nlohmann::json likelihood = nlohmann::json::object();
    for (std::size_t m = 0; m < set_.names.size(); ++m) likelihood[set_.names[m]] = recognizers_.scores()[m].likelihood;
    nlohmann::json frame = {{"t", f.t},
                            {"percent", 100.0 * f.truth.fraction},
                            {"agent", {f.truth.pose.x, f.truth.pose.y, f.truth.pose.theta}},
                            {"scan", scan},
                            {"trail", trail_},
                            {"likelihood", likelihood},
                            {"events", recognizers_.length()}};
    if (track != nullptr) {
      const auto& c = track->covariance;  // row-major 4x4 over (x, y, vx, vy)
      frame["track"] = {{"x", track->x}, {"y", track->y}, {"cov", {c[0], c[1], c[5]}}};
    }
    frames_.push_back(std::move(frame));
  }

  nlohmann::json take_frames() { return std::move(frames_); }

 private:
  const ModelSet& set_;
  TrackEncoder encoder_;
  RecognizerSet recognizers_;
  std::size_t every_;
  std::size_t count_ = 0;
  std::vector<std::array<double, 2>> trail_;
  nlohmann::json frames_ = nlohmann::json::array();
};

}  // namespace

int run_render(const RenderOptions& o) {
  const std::string extension = fs::path(o.out).extension().string();
  if (extension != (o.episode ? ".gif" : ".png")) {
    throw SimError(166, o.out,
                   o.episode
                       ? "--episode draws an animated GIF: name the output *.gif"
                       : "a still is a PNG: name the output *.png (or pass --episode for a *.gif)");
  }
  const World world = World::load(resolve_world(o.world));
  const BehaviorLibrary library =
      BehaviorLibrary::load(o.behaviors_file.empty() ? default_behaviors_file() : o.behaviors_file);
  const SimConfig config = experiment_setting(SimConfig{}, o.setting, o.noise_scale);
  const ModelSet set = load_model_set(o.models_dir.empty() ? default_models_dir(o.encoder.empty() ? kDefaultEncoder : o.encoder)
                                                           : o.models_dir);
  if (set.models.empty()) {
    throw SimError(162, set.dir, "render draws the likelihoods of discrete model sets only");
  }
  Simulation sim(world, config);
  EpisodeGenerator generator(world, library, config.experiment, o.seed);
  const EpisodeSpec spec = generator.next(o.behavior);
  SceneRecorder recorder(set, o.episode ? 8 : 1);
  sim.run_episode(spec, &recorder);

  nlohmann::json frames = recorder.take_frames();
  if (!o.episode) {  // the still: the frame nearest 60 % of the lap
    std::size_t best = 0;
    for (std::size_t i = 0; i < frames.size(); ++i) {
      if (std::abs(frames[i]["percent"].get<double>() - 60.0) < std::abs(frames[best]["percent"].get<double>() - 60.0)) best = i;
    }
    frames = nlohmann::json::array({frames[best]});
  }
  nlohmann::json segments = nlohmann::json::array(), circles = nlohmann::json::array(), path = nlohmann::json::array();
  for (const auto& s : world.segments()) segments.push_back({s.a.x, s.a.y, s.b.x, s.b.y});
  for (const auto& c : world.circles()) circles.push_back({c.center.x, c.center.y, c.radius});
  for (const auto& w : spec.path.waypoints) path.push_back({w.x, w.y});
  const nlohmann::json scene = {{"world", world.name()},  {"behavior", spec.behavior},
                                {"seed", o.seed},         {"segments", segments},
                                {"circles", circles},     {"path", path},
                                {"radius", config.robot.radius},
                                {"observer", {world.observer().x, world.observer().y, world.observer().theta}},
                                {"models", set.names},    {"frames", frames}};
  const std::string scene_file = o.out + ".scene.json";
  {
    std::ofstream out(scene_file);
    out << scene.dump();
    if (!out) throw SimError(164, scene_file, "cannot write");
  }
  const bool drawn = run_plot_script("plot_render.py", {scene_file, o.out});
  fs::remove(scene_file);
  if (!drawn) {
    std::fprintf(stderr, "augur-sim: drawing failed (needs /usr/bin/python3 with python3-matplotlib; see scripts/setup)\n");
    return 1;
  }
  std::fprintf(stderr, "augur-sim: %s: %s, seed %llu\n", o.out.c_str(), spec.behavior.c_str(),
               static_cast<unsigned long long>(o.seed));
  return 0;
}

}  // namespace augur::sim
