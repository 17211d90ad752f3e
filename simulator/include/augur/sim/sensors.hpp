// sensors.hpp: the agent's proprioceptive sensors: wheel encoders and a yaw-rate gyro.
#pragma once

#include <array>
#include <cstdint>

#include "augur/sim/config.hpp"
#include "augur/sim/rng.hpp"

namespace augur::sim {

/// Quadrature wheel encoders. read() turns the true wheel angles into integer tick counts with
/// Gaussian noise added to each increment, of sigma tick_noise * min(1, |increment in ticks|), so
/// a wheel at rest emits no ticks; the fractional remainder carries over, so there is no
/// systematic quantisation drift.
class WheelEncoders {
 public:
  WheelEncoders(const OdometryNoise& p, std::uint64_t seed);
  /// Tick counts for the current wheel angles (left, right).
  std::array<std::int64_t, 2> read(std::array<double, 2> wheel_angle);
  int ticks_per_rev() const { return p_.ticks_per_rev; }

 private:
  OdometryNoise p_;
  Rng rng_;
  std::array<double, 2> last_angle_{};
  std::array<double, 2> count_{};  // continuous count, ticks
};

/// A yaw-rate gyro: true rate + bias + white noise, the bias drawn once per episode and then
/// random-walking.
class Gyro {
 public:
  Gyro(const OdometryNoise& p, std::uint64_t seed);
  /// One sample for the true yaw rate, dt seconds after the previous one.
  double read(double true_rate, double dt);
  double bias() const { return bias_; }

 private:
  OdometryNoise p_;
  Rng rng_;
  double bias_ = 0.0;
};

}  // namespace augur::sim
