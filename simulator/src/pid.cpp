// pid.cpp: scalar PID with conditional integration.
#include "augur/sim/pid.hpp"

#include <algorithm>

namespace augur::sim {

double Pid::update(double error, double dt) {
  const double derivative = has_previous_ ? (error - previous_) / dt : 0.0;
  previous_ = error;
  has_previous_ = true;
  const double unclamped = kp_ * error + ki_ * (integral_ + error * dt) + kd_ * derivative;
  const double u = std::clamp(unclamped, -limit_, limit_);
  if (u == unclamped) integral_ += error * dt;
  return u;
}

void Pid::reset() {
  integral_ = 0.0;
  previous_ = 0.0;
  has_previous_ = false;
}

}  // namespace augur::sim
