// kalman.cpp: constant-velocity Kalman filter (predict, gate, update).
#include "augur/sim/kalman.hpp"

#include <Eigen/Dense>

namespace augur::sim {

void ConstantVelocityKf::init(Vec2 position, double position_sigma, double velocity_sigma) {
  s_ << position.x, position.y, 0.0, 0.0;
  P_ = Cov::Zero();
  P_(0, 0) = P_(1, 1) = position_sigma * position_sigma;
  P_(2, 2) = P_(3, 3) = velocity_sigma * velocity_sigma;
}

void ConstantVelocityKf::predict(double dt, double accel_sigma) {
  if (dt <= 0.0) return;
  Cov F = Cov::Identity();
  F(0, 2) = F(1, 3) = dt;
  const double q = accel_sigma * accel_sigma;
  const double q11 = 0.25 * dt * dt * dt * dt * q, q12 = 0.5 * dt * dt * dt * q, q22 = dt * dt * q;
  Cov Q = Cov::Zero();
  Q(0, 0) = Q(1, 1) = q11;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = q12;
  Q(2, 2) = Q(3, 3) = q22;
  s_ = F * s_;
  P_ = F * P_ * F.transpose() + Q;
}

double ConstantVelocityKf::mahalanobis2(Vec2 z, double z_sigma) const {
  const Eigen::Vector2d nu(z.x - s_(0), z.y - s_(1));
  const Eigen::Matrix2d S = P_.topLeftCorner<2, 2>() + z_sigma * z_sigma * Eigen::Matrix2d::Identity();
  return nu.dot(S.ldlt().solve(nu));
}

void ConstantVelocityKf::update(Vec2 z, double z_sigma) {
  Eigen::Matrix<double, 2, 4> H = Eigen::Matrix<double, 2, 4>::Zero();
  H(0, 0) = H(1, 1) = 1.0;
  const Eigen::Matrix2d R = z_sigma * z_sigma * Eigen::Matrix2d::Identity();
  const Eigen::Vector2d nu(z.x - s_(0), z.y - s_(1));
  const Eigen::Matrix2d S = H * P_ * H.transpose() + R;
  const Eigen::Matrix<double, 4, 2> K = P_ * H.transpose() * S.inverse();
  s_ += K * nu;
  const Cov I_KH = Cov::Identity() - K * H;
  P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
}

}  // namespace augur::sim
