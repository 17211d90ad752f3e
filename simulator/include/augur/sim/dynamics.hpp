// dynamics.hpp: rigid-body dynamics of the planar robots, observer and agents (Simbody, behind a
// pimpl).
#pragma once

#include <memory>
#include <vector>

#include "augur/sim/config.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// The observer and K agents as 1 + K `MobilizedBody::Planar` bodies on the floor, each driven by
/// a `Force::Custom` wheel traction force: at each of the two wheel contact points a longitudinal
/// force k_t (v_rim - v_long) and a lateral friction force -k_l v_lat, both capped by the Coulomb
/// limit mu * m g / 2. A compliant penalty force (stiffness k, damping c) acts against the floor
/// plan's segments and circles and between every pair of robot bodies.
///
/// Simbody stays inside dynamics.cpp: this header includes none of it, so callers may use Eigen
/// freely. Integration uses an error-controlled Runge-Kutta-Merson integrator with interpolation
/// off; after new wheel commands the integrator is reinitialised at Stage::Dynamics, because the
/// commands live outside the Simbody state.
///
/// @pre robot indices are kObserver (0) or an agent, kAgent (1) .. agents(); dt > 0.
class RobotDynamics {
 public:
  static constexpr int kObserver = 0;
  static constexpr int kAgent = 1;  ///< the first (in episodes, the only) agent; agent k is robot k

  /// `agents` agent bodies (1 to 8) beside the observer.
  RobotDynamics(const World& world, const RobotParams& params, double accuracy, int agents = 1);
  ~RobotDynamics();
  RobotDynamics(const RobotDynamics&) = delete;
  RobotDynamics& operator=(const RobotDynamics&) = delete;

  /// Places both robots at rest at the given poses (one agent only). Simulated time carries on.
  void reset(const Pose2& observer, const Pose2& agent);
  /// Places every robot at rest: poses[0] is the observer, poses[k] agent k. @pre size 1 +
  /// agents().
  void reset(const std::vector<Pose2>& poses);
  int agents() const;
  /// Sets the rim speeds (wheel angular speed times true wheel radius, m/s) of one robot's wheels.
  void set_rim_speeds(int robot, double left, double right);
  /// Integrates the dynamics forward by dt seconds.
  void advance(double dt);

  double time() const;
  Pose2 pose(int robot) const;
  /// Velocity of the body centre in the world frame, m/s.
  Vec2 velocity(int robot) const;
  /// Yaw rate, rad/s.
  double yaw_rate(int robot) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace augur::sim
