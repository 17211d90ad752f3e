// ekf.hpp: the agent's odometry EKF, fusing wheel encoders and the gyro.
#pragma once

#include <array>
#include <cstdint>

#include <Eigen/Core>

#include "augur/sim/config.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// Extended Kalman filter for planar odometry.
///
/// State s = (x, y, theta, v, omega, b): pose in the odometry (= world at start) frame, the body
/// speed and yaw rate over the most recent control interval, and the gyro bias b. Each step,
/// with interval dt:
///  1. velocity prediction: v, omega, b random-walk (Q from accel_noise, yaw_accel_noise, bias_walk);
///  2. update with z = (v_enc, omega_enc, g): the encoders' mean wheel speed (v_l + v_r)/2 and
///     yaw rate (v_r - v_l)/w from tick increments, and the gyro sample; h(s) = (v, omega,
///     omega + b), linear, so H is constant. omega_enc gets a large sigma because unequal wheel
///     radii bias it for the whole run; the gyro carries the yaw rate;
///  2b. zero-velocity update: after zupt_intervals intervals without a tick on either wheel the
///     robot is at rest, and v = 0, omega = 0 are fused with sigma zupt_noise. This is where the
///     gyro bias is learnt (the agent stands still before each behavior);
///  3. pose propagation with the midpoint heading theta + omega dt / 2 (Thrun et al.,
///     Probabilistic Robotics, 2005, sec. 5.4), P <- J P J^T with J its Jacobian.
/// Ordering 2 before 3 uses each interval's measured speed for that same interval, so the pose
/// never lags the encoders by a tick.
///
/// @pre step(): dt > 0 and ticks from the same encoder stream as the previous call.
class OdometryEkf {
 public:
  using State = Eigen::Matrix<double, 6, 1>;
  using Cov = Eigen::Matrix<double, 6, 6>;

  OdometryEkf(const EkfParams& p, const RobotParams& robot, int ticks_per_rev);

  /// Starts at a known pose, at rest, with the encoder counts at `ticks`.
  void reset(const Pose2& start, std::array<std::int64_t, 2> ticks);
  /// A map-based position fix (continuous mode, at each activity start): the pose becomes `fix`
  /// with sigmas `sigma_xy` (m) and `sigma_theta` (rad), uncorrelated with the rest; the speed,
  /// yaw rate and gyro bias keep their estimates.
  void relocalise(const Pose2& fix, double sigma_xy, double sigma_theta);
  /// One control interval: encoder counts at its end and one gyro sample.
  void step(std::array<std::int64_t, 2> ticks, double gyro, double dt);

  Pose2 pose() const { return {s_(0), s_(1), s_(2)}; }
  double speed() const { return s_(3); }
  double yaw_rate() const { return s_(4); }
  double gyro_bias() const { return s_(5); }
  const State& state() const { return s_; }
  const Cov& covariance() const { return P_; }

 private:
  void update(const Eigen::Vector3d& z, const Eigen::Matrix<double, 3, 6>& H, const Eigen::Vector3d& sigma);

  EkfParams p_;
  double track_width_;
  double metres_per_tick_;
  int still_intervals_ = 0;
  std::array<std::int64_t, 2> last_ticks_{};
  State s_ = State::Zero();
  Cov P_ = Cov::Zero();
};

}  // namespace augur::sim
