// continuous.hpp: continuous mode: K agents drive the behaviors back to back, with aimless motion
// between.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "augur/sim/behaviors.hpp"
#include "augur/sim/config.hpp"
#include "augur/sim/frame.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// The observer stands with its laser while K agents (1 to kMaxAgents) move about for a given
/// simulated time. Each agent, on its own random streams (derived from the seed and its number):
///  - stands for settle_time, then repeats: a pause (none with pause_none_probability, else
///    uniform in [pause_min, pause_max] s), an aimless stretch (none with
///    aimless_none_probability, else uniform in [aimless_min, aimless_max] s; aimless.hpp), and
///    a behavior: the next of the six in a freshly shuffled order, at a random heading, scale,
///    direction and start vertex, placed with its start vertex where the agent has come to a
///    stop (it turns there to face the first leg) and only where the whole lap and closing leg
///    meet the episodes' placement rules and keep agent_separation from every other agent and from
///    the paths the others are driving. When no draw of placement_draws fits, the agent wanders on
///    for 5 to 15 s and tries the same behavior again.
///  - At the start of every activity its odometry EKF takes a map-based position fix (the truth
///    plus localisation noise), so its drift stays that of one activity.
///  - While it drives a behavior it waits (up to wait_timeout) whenever another agent is within
///    wait_distance ahead of it (within 60 degrees of its heading).
/// Per control tick: every agent's controller on its EKF pose -> motors -> one Simbody step of all
/// 1 + K bodies (robot-robot contact among all) -> encoders, gyros, EKFs. Every laser period: one
/// scan with every agent's body (they occlude each other) -> detector -> tracker (timeout
/// continuous.track_timeout) -> TrackIdentities -> truth segments -> FrameSink::frame.
///
/// Truth: a behavior instance runs from the control tick at which the agent, aligned with the
/// first leg, starts driving it, to the tick at which it reaches the start vertex again at the end
/// of the lap; everything else (the turn to the first leg, the closing leg after the lap, pauses,
/// aimless motion) is "none". Segments split at every change of behavior or of the track id that
/// follows the agent, and tile each agent's time from the start to the end of the run.
///
/// Deterministic: the same world, config, agents and seed give bit-identical output.
class ContinuousSimulation {
 public:
  static constexpr std::size_t kMaxAgents = 8;
  /// Called after each control tick with the simulated time; return false to stop the run.
  using TickHook = std::function<bool(double t)>;

  /// @throws SimError 132 when the agents cannot be given free starting places in the
  ///         observer's view, 133 for a number of agents outside 1..kMaxAgents.
  ContinuousSimulation(const World& world, const BehaviorLibrary& library, const SimConfig& config,
                       std::size_t agents, std::uint64_t seed);
  ~ContinuousSimulation();
  ContinuousSimulation(const ContinuousSimulation&) = delete;
  ContinuousSimulation& operator=(const ContinuousSimulation&) = delete;

  /// Runs for `duration` simulated seconds (forever when <= 0) or until `hook` returns false.
  /// Every truth segment is passed to `sink` as it ends (the last ones at the end of the run).
  ContinuousSummary run(double duration, FrameSink* sink, const TickHook& hook = {});
  double time() const;
  std::size_t agents() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace augur::sim
