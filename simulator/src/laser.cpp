// laser.cpp: 2D ray casting of the planar laser, with range noise.
#include "augur/sim/laser.hpp"

#include <cmath>
#include <limits>

namespace augur::sim {

LaserCaster::LaserCaster(const World& world, const LaserParams& p) : world_(&world), p_(p) {}

void LaserCaster::cast(const Pose2& sensor, const std::vector<Circle>& dynamic, LaserScan& out) const {
  constexpr double kPi = 3.14159265358979323846;
  out.sensor = sensor;
  out.angle_min = -kPi;
  out.angle_increment = 2.0 * kPi / p_.beams;
  out.range_min = p_.range_min;
  out.range_max = p_.range_max;
  out.scan_time = 1.0 / p_.rate_hz;
  out.ranges.assign(static_cast<size_t>(p_.beams), std::numeric_limits<float>::infinity());
  const Vec2 origin{sensor.x, sensor.y};
  // The floor plan is static: its ranges only change when the sensor moves, so they are cast once
  // per sensor pose and reused (the observer stands still; a bump recasts).
  if (!cache_valid_ || sensor.x != cached_pose_.x || sensor.y != cached_pose_.y || sensor.theta != cached_pose_.theta) {
    static_ranges_.assign(static_cast<size_t>(p_.beams), p_.range_max);
    static_hit_.assign(static_cast<size_t>(p_.beams), 0);
    for (int i = 0; i < p_.beams; ++i) {
      const Vec2 dir = unit_from_angle(sensor.theta + out.angle_min + i * out.angle_increment);
      double& best = static_ranges_[static_cast<size_t>(i)];
      const auto consider = [&](const std::optional<double>& t) {
        if (t.has_value() && *t < best) {
          best = *t;
          static_hit_[static_cast<size_t>(i)] = 1;
        }
      };
      for (const auto& s : world_->segments()) consider(ray_segment(origin, dir, s));
      for (const auto& c : world_->circles()) consider(ray_circle(origin, dir, c));
    }
    cached_pose_ = sensor;
    cache_valid_ = true;
  }
  for (int i = 0; i < p_.beams; ++i) {
    double best = static_ranges_[static_cast<size_t>(i)];
    bool hit = static_hit_[static_cast<size_t>(i)] != 0;
    if (!dynamic.empty()) {
      const Vec2 dir = unit_from_angle(sensor.theta + out.angle_min + i * out.angle_increment);
      for (const auto& c : dynamic) {
        const auto t = ray_circle(origin, dir, c);
        if (t.has_value() && *t < best) {
          best = *t;
          hit = true;
        }
      }
    }
    if (hit) out.ranges[static_cast<size_t>(i)] = static_cast<float>(best);
  }
}

void LaserCaster::scan(const Pose2& sensor, const std::vector<Circle>& dynamic, Rng& rng, LaserScan& out) const {
  cast(sensor, dynamic, out);
  if (p_.range_noise <= 0.0) return;
  std::normal_distribution<double> noise(0.0, p_.range_noise);
  for (auto& r : out.ranges) {
    if (!std::isfinite(r)) continue;
    const double noisy = r + noise(rng);
    r = static_cast<float>(std::min(std::max(noisy, p_.range_min), p_.range_max));
  }
}

}  // namespace augur::sim
