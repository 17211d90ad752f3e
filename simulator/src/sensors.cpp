// sensors.cpp: noise models of the wheel encoders and the gyro.
#include "augur/sim/sensors.hpp"

#include <algorithm>
#include <cmath>

namespace augur::sim {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;
}

WheelEncoders::WheelEncoders(const OdometryNoise& p, std::uint64_t seed) : p_(p), rng_(seed) {}

std::array<std::int64_t, 2> WheelEncoders::read(std::array<double, 2> wheel_angle) {
  std::normal_distribution<double> noise(0.0, 1.0);
  std::array<std::int64_t, 2> ticks{};
  for (int i = 0; i < 2; ++i) {
    const double increment = (wheel_angle[i] - last_angle_[i]) * p_.ticks_per_rev / kTwoPi;
    last_angle_[i] = wheel_angle[i];
    // Slip-like noise that grows with the motion up to one tick: a wheel at rest emits no ticks.
    const double sigma = p_.tick_noise * std::min(1.0, std::abs(increment));
    count_[i] += increment + (sigma > 0.0 ? sigma * noise(rng_) : 0.0);
    ticks[i] = static_cast<std::int64_t>(std::floor(count_[i]));
  }
  return ticks;
}

Gyro::Gyro(const OdometryNoise& p, std::uint64_t seed) : p_(p), rng_(seed) {
  std::normal_distribution<double> noise(0.0, 1.0);
  bias_ = p_.gyro_bias * noise(rng_);
}

double Gyro::read(double true_rate, double dt) {
  std::normal_distribution<double> noise(0.0, 1.0);
  bias_ += p_.gyro_bias_walk * std::sqrt(dt) * noise(rng_);
  return true_rate + bias_ + p_.gyro_noise * noise(rng_);
}

}  // namespace augur::sim
