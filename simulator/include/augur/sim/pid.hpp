// pid.hpp: a scalar PID controller with output limit and integrator anti-windup.
#pragma once

namespace augur::sim {

/// u = kp e + ki integral(e) + kd de/dt, clamped to [-limit, limit]. The integral only grows
/// while the output is not saturated (conditional integration), and the derivative acts on the
/// error of the previous call (the first call after reset() has no derivative kick).
class Pid {
 public:
  Pid(double kp, double ki, double kd, double limit) : kp_(kp), ki_(ki), kd_(kd), limit_(limit) {}
  double update(double error, double dt);
  void reset();

 private:
  double kp_, ki_, kd_, limit_;
  double integral_ = 0.0;
  double previous_ = 0.0;
  bool has_previous_ = false;
};

}  // namespace augur::sim
