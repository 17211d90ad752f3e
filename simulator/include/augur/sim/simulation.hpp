// simulation.hpp: the paper's experiment: runs episodes of dynamics, sensors, EKF, follower and tracker.
#pragma once

#include <functional>
#include <memory>

#include "augur/sim/config.hpp"
#include "augur/sim/detector.hpp"
#include "augur/sim/dynamics.hpp"
#include "augur/sim/episode.hpp"
#include "augur/sim/frame.hpp"
#include "augur/sim/laser.hpp"
#include "augur/sim/tracker.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// Runs episodes one after another in one world. Per control tick (control_rate_hz):
/// follower on the EKF pose -> wheel motors -> Simbody step -> encoders and gyro -> EKF.
/// Every control_rate/laser_rate ticks: laser scan from the observer -> detector -> tracker ->
/// FrameSink::frame. Simulated time runs on across episodes; the tracker is cleared between
/// episodes (the agent is moved), so each episode's track has a new id.
///
/// Deterministic: the same world, config and episode specs give bit-identical output.
///
/// Usage:
///   Simulation sim(world, config);
///   EpisodeGenerator gen(world, library, config.experiment, seed);
///   EpisodeResult r = sim.run_episode(gen.next("triangle"), &sink);
class Simulation {
 public:
  /// Called after each control tick with the simulated time; return false to stop the episode.
  using TickHook = std::function<bool(double t)>;

  Simulation(const World& world, const SimConfig& config);

  EpisodeResult run_episode(const EpisodeSpec& spec, FrameSink* sink, const TickHook& hook = {});
  double time() const { return dynamics_.time(); }
  const SimConfig& config() const { return config_; }

 private:
  const World* world_;  // not owned; outlives the simulation
  SimConfig config_;
  RobotDynamics dynamics_;
  LaserCaster laser_;
  AgentDetector detector_;
  Tracker tracker_;
  LaserScan scan_;
};

}  // namespace augur::sim
