// sim_bench.cpp: simulated seconds per wall second for full episodes, and the cost of one scan.
#include <benchmark/benchmark.h>

#include <chrono>
#include <ctime>

#include "augur/sim/continuous.hpp"
#include "augur/sim/simulation.hpp"

namespace augur::sim {
namespace {

struct Inputs {
  World world = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  BehaviorLibrary library = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  SimConfig config;
};

const Inputs& inputs() {
  static const Inputs in;
  return in;
}

// Full episodes (random behaviors, office world): Simbody dynamics at 50 Hz control, encoders,
// gyro, EKF, PID follower, and at 10 Hz the 360-beam laser, detector and tracker.
// sim_s_per_wall_s is the real-time factor.
void BM_Episode(benchmark::State& state) {
  const auto& in = inputs();
  Simulation sim(in.world, in.config);
  EpisodeGenerator gen(in.world, in.library, in.config.experiment, 1);
  double simulated = 0.0;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  for (auto _ : state) {
    const auto r = sim.run_episode(gen.next(), nullptr);
    simulated += r.t_end - r.t_start;
    benchmark::DoNotOptimize(r.final_truth.x);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  // On a shared machine wall time includes waiting for a core; CPU time is what one core costs.
  state.counters["sim_s_per_wall_s"] = simulated / wall;
  state.counters["sim_s_per_cpu_s"] = simulated / cpu;
  state.counters["sim_s_per_episode"] = simulated / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Episode)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Continuous mode, Arg agents in the office: 1 + K Simbody bodies with contact among all, every
// agent's encoders, gyro, EKF and controller, and at 10 Hz the laser with every body, detector,
// tracker and identities. One iteration is one simulated minute; sim_s_per_cpu_s is the
// real-time factor of one core (the issue asks for >= 100 with 4 agents).
void BM_Continuous(benchmark::State& state) {
  const auto& in = inputs();
  ContinuousSimulation sim(in.world, in.library, in.config,
                           static_cast<std::size_t>(state.range(0)), 1);
  double simulated = 0.0;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  for (auto _ : state) {
    const auto summary = sim.run(60.0, nullptr);
    simulated += summary.t_end - summary.t_start;
    benchmark::DoNotOptimize(summary.frames);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  state.counters["sim_s_per_wall_s"] = simulated / wall;
  state.counters["sim_s_per_cpu_s"] = simulated / cpu;
}
BENCHMARK(BM_Continuous)->Arg(1)->Arg(4)->Arg(8)->Unit(benchmark::kMillisecond)->Iterations(5);

// The agent 4 m from the observer, in the office.
const std::vector<Circle> kAgent{Circle{{3.0, 2.6}, 0.175}};

// Ray casting one 360-beam scan with noise, from the standing observer (static map cached).
void BM_ScanCast(benchmark::State& state) {
  const auto& in = inputs();
  LaserCaster laser(in.world, in.config.laser);
  Rng rng(1);
  LaserScan scan;
  for (auto _ : state) {
    laser.scan(in.world.observer(), kAgent, rng, scan);
    benchmark::DoNotOptimize(scan.ranges.data());
  }
}
BENCHMARK(BM_ScanCast)->Unit(benchmark::kMicrosecond);

// The same with the static-map cache defeated (the sensor pose changes every scan), i.e. the full
// O(beams x obstacles) cast a moving observer would pay.
void BM_ScanCastMovingSensor(benchmark::State& state) {
  const auto& in = inputs();
  LaserCaster laser(in.world, in.config.laser);
  Rng rng(1);
  LaserScan scan;
  Pose2 pose = in.world.observer();
  for (auto _ : state) {
    pose.theta = pose.theta == 0.0 ? 1e-9 : 0.0;
    laser.scan(pose, kAgent, rng, scan);
    benchmark::DoNotOptimize(scan.ranges.data());
  }
}
BENCHMARK(BM_ScanCastMovingSensor)->Unit(benchmark::kMicrosecond);

// Detection (background subtraction, clustering, circle fit) and tracking of one scan.
void BM_ScanDetectTrack(benchmark::State& state) {
  const auto& in = inputs();
  LaserCaster laser(in.world, in.config.laser);
  AgentDetector detector(in.world, in.config.laser, in.config.tracker, in.config.robot.radius);
  Tracker tracker(in.config.tracker);
  Rng rng(1);
  LaserScan scan;
  laser.scan(in.world.observer(), kAgent, rng, scan);
  double t = 0.0;
  for (auto _ : state) {
    t += 0.1;
    const auto& tracks = tracker.update(t, detector.detect(scan));
    benchmark::DoNotOptimize(tracks.data());
  }
}
BENCHMARK(BM_ScanDetectTrack)->Unit(benchmark::kMicrosecond);

// One whole scan: ray cast + detect + track.
void BM_ScanCastAndTrack(benchmark::State& state) {
  const auto& in = inputs();
  LaserCaster laser(in.world, in.config.laser);
  AgentDetector detector(in.world, in.config.laser, in.config.tracker, in.config.robot.radius);
  Tracker tracker(in.config.tracker);
  Rng rng(1);
  LaserScan scan;
  double t = 0.0;
  for (auto _ : state) {
    t += 0.1;
    laser.scan(in.world.observer(), kAgent, rng, scan);
    const auto& tracks = tracker.update(t, detector.detect(scan));
    benchmark::DoNotOptimize(tracks.data());
  }
}
BENCHMARK(BM_ScanCastAndTrack)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace augur::sim

BENCHMARK_MAIN();
