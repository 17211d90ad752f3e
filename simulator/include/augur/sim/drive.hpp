// drive.hpp: differential-drive kinematics and the wheel motors (lag, limits, true wheel radii).
#pragma once

#include <array>

#include "augur/sim/config.hpp"

namespace augur::sim {

/// Turns a body command (v, omega) into wheel speeds and models the motors behind them.
///
/// Conventions: index 0 is the left wheel, 1 the right; v = (v_r + v_l)/2 and
/// omega = (v_r - v_l)/track_width. Commands are converted with the *nominal* wheel radius (what
/// the robot believes); the rims then move at the commanded angular speed times the *true*
/// radius, which is what makes odometry drift. Each motor follows its command with a first-order
/// lag and an acceleration limit; commands beyond max_speed are scaled down together so the turn
/// radius is kept.
class DifferentialDrive {
 public:
  DifferentialDrive(const RobotParams& p, std::array<double, 2> true_radius);

  /// Sets the body command, m/s and rad/s.
  void command(double v, double omega);
  /// Advances the motors to the speed they hold over the next dt, and the wheel angles to the end
  /// of that interval. Call it, hand rim_speed() to the dynamics, then integrate dt.
  void step(double dt);
  /// Stops both wheels at once (new episode).
  void reset();

  /// Rim speed of wheel i (m/s) = wheel angular speed times its true radius.
  double rim_speed(int i) const { return omega_[i] * true_radius_[i]; }
  /// Accumulated wheel angle (rad), what the encoders count.
  double wheel_angle(int i) const { return angle_[i]; }

 private:
  RobotParams p_;
  std::array<double, 2> true_radius_;
  std::array<double, 2> target_{};  // wheel angular speed commands, rad/s
  std::array<double, 2> omega_{};   // wheel angular speeds, rad/s
  std::array<double, 2> angle_{};
};

}  // namespace augur::sim
