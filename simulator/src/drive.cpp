// drive.cpp: differential-drive kinematics and first-order motor model.
#include "augur/sim/drive.hpp"

#include <algorithm>
#include <cmath>

namespace augur::sim {

DifferentialDrive::DifferentialDrive(const RobotParams& p, std::array<double, 2> true_radius)
    : p_(p), true_radius_(true_radius) {}

void DifferentialDrive::command(double v, double omega) {
  double vl = v - omega * p_.track_width / 2.0;
  double vr = v + omega * p_.track_width / 2.0;
  const double peak = std::max(std::abs(vl), std::abs(vr));
  const double limit = p_.max_speed + p_.max_yaw_rate * p_.track_width / 2.0;
  if (peak > limit) {
    vl *= limit / peak;
    vr *= limit / peak;
  }
  target_ = {vl / p_.wheel_radius, vr / p_.wheel_radius};
}

void DifferentialDrive::step(double dt) {
  const double max_dw = p_.max_accel / p_.wheel_radius * dt;
  const double alpha = 1.0 - std::exp(-dt / p_.motor_time_constant);
  for (int i = 0; i < 2; ++i) {
    omega_[i] += std::clamp(alpha * (target_[i] - omega_[i]), -max_dw, max_dw);
    // The new speed holds for the dynamics interval that follows, so it is what the wheel turns.
    angle_[i] += omega_[i] * dt;
  }
}

void DifferentialDrive::reset() {
  target_ = {0.0, 0.0};
  omega_ = {0.0, 0.0};
}

}  // namespace augur::sim
