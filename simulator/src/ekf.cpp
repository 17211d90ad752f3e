// ekf.cpp: odometry EKF (encoders + gyro), see ekf.hpp for the model.
#include "augur/sim/ekf.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "augur/sim/geometry.hpp"

namespace augur::sim {

OdometryEkf::OdometryEkf(const EkfParams& p, const RobotParams& robot, int ticks_per_rev)
    : p_(p),
      track_width_(robot.track_width),
      metres_per_tick_(2.0 * 3.14159265358979323846 * robot.wheel_radius / ticks_per_rev) {}

void OdometryEkf::reset(const Pose2& start, std::array<std::int64_t, 2> ticks) {
  last_ticks_ = ticks;
  still_intervals_ = 0;
  s_ = State::Zero();
  s_ << start.x, start.y, start.theta, 0.0, 0.0, 0.0;
  P_ = Cov::Zero();
  P_(5, 5) = p_.initial_bias_sigma * p_.initial_bias_sigma;
  P_(3, 3) = P_(4, 4) = 1e-6;
}

void OdometryEkf::relocalise(const Pose2& fix, double sigma_xy, double sigma_theta) {
  s_(0) = fix.x;
  s_(1) = fix.y;
  s_(2) = fix.theta;
  P_.topRows<3>().setZero();
  P_.leftCols<3>().setZero();
  P_(0, 0) = P_(1, 1) = std::max(1e-12, sigma_xy * sigma_xy);
  P_(2, 2) = std::max(1e-12, sigma_theta * sigma_theta);
}

void OdometryEkf::step(std::array<std::int64_t, 2> ticks, double gyro, double dt) {
  // 1. Velocity prediction (random walk).
  P_(3, 3) += std::pow(p_.accel_noise * dt, 2);
  P_(4, 4) += std::pow(p_.yaw_accel_noise * dt, 2);
  P_(5, 5) += p_.bias_walk * p_.bias_walk * dt;

  // 2. Update with the encoders' speed and yaw rate and the gyro.
  const double v_l = static_cast<double>(ticks[0] - last_ticks_[0]) * metres_per_tick_ / dt;
  const double v_r = static_cast<double>(ticks[1] - last_ticks_[1]) * metres_per_tick_ / dt;
  still_intervals_ = ticks == last_ticks_ ? still_intervals_ + 1 : 0;
  last_ticks_ = ticks;
  Eigen::Vector3d z(0.5 * (v_l + v_r), (v_r - v_l) / track_width_, gyro);
  Eigen::Matrix<double, 3, 6> H = Eigen::Matrix<double, 3, 6>::Zero();
  H(0, 3) = 1.0;
  H(1, 4) = 1.0;
  H(2, 4) = 1.0;
  H(2, 5) = 1.0;
  Eigen::Vector3d sigma(p_.speed_noise, p_.encoder_yaw_rate_noise, p_.gyro_noise);
  if (still_intervals_ >= p_.zupt_intervals) sigma.head<2>().setConstant(p_.zupt_noise);  // 2b. at rest
  update(z, H, sigma);

  // 3. Pose propagation with the midpoint heading.
  const double v = s_(3), w = s_(4);
  const double mid = s_(2) + 0.5 * w * dt;
  const double c = std::cos(mid), s = std::sin(mid);
  Cov J = Cov::Identity();
  J(0, 2) = -v * dt * s;
  J(0, 3) = dt * c;
  J(0, 4) = -0.5 * v * dt * dt * s;
  J(1, 2) = v * dt * c;
  J(1, 3) = dt * s;
  J(1, 4) = 0.5 * v * dt * dt * c;
  J(2, 4) = dt;
  s_(0) += v * dt * c;
  s_(1) += v * dt * s;
  s_(2) = wrap_angle(s_(2) + w * dt);
  P_ = J * P_ * J.transpose();
}

void OdometryEkf::update(const Eigen::Vector3d& z, const Eigen::Matrix<double, 3, 6>& H, const Eigen::Vector3d& sigma) {
  const Eigen::Matrix3d R = sigma.cwiseAbs2().asDiagonal();
  const Eigen::Vector3d innovation = z - H * s_;
  const Eigen::Matrix3d S = H * P_ * H.transpose() + R;
  const Eigen::Matrix<double, 6, 3> K = P_ * H.transpose() * S.inverse();
  s_ += K * innovation;
  const Cov I_KH = Cov::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();  // Joseph form, stays symmetric PSD
}

}  // namespace augur::sim
