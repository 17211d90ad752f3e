// kalman.hpp: the constant-velocity Kalman filter behind each laser track.
#pragma once

#include <Eigen/Core>

#include "augur/sim/geometry.hpp"

namespace augur::sim {

/// Linear Kalman filter with state s = (x, y, vx, vy) and the discrete white-noise acceleration
/// model (Bar-Shalom, Li & Kirubarajan 2001, sec. 6.3.2): s' = F s, F = [I dt I; 0 I],
/// Q = G G^T sigma_a^2 per axis with G = (dt^2/2, dt). Position is measured directly, H = [I 0],
/// R = sigma_z^2 I. The covariance update uses the Joseph form.
///
/// Usage:
///   ConstantVelocityKf kf; kf.init({1, 2}, 0.02, 0.5);
///   kf.predict(0.1, 1.0); if (kf.mahalanobis2(z, 0.02) < 13.8) kf.update(z, 0.02);
class ConstantVelocityKf {
 public:
  using State = Eigen::Vector4d;
  using Cov = Eigen::Matrix4d;

  /// Starts at `position` at rest, with the given position and velocity sigmas.
  void init(Vec2 position, double position_sigma, double velocity_sigma);
  /// Propagates by dt >= 0 with acceleration sigma `accel_sigma` (m/s^2).
  void predict(double dt, double accel_sigma);
  /// Squared Mahalanobis distance of the innovation of a position measurement `z`.
  double mahalanobis2(Vec2 z, double z_sigma) const;
  /// Fuses a position measurement.
  void update(Vec2 z, double z_sigma);

  const State& state() const { return s_; }
  const Cov& covariance() const { return P_; }

 private:
  State s_ = State::Zero();
  Cov P_ = Cov::Identity();
};

}  // namespace augur::sim
