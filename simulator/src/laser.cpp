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
  const auto& segments = world_->segments();
  const auto& circles = world_->circles();
  for (int i = 0; i < p_.beams; ++i) {
    const Vec2 dir = unit_from_angle(sensor.theta + out.angle_min + i * out.angle_increment);
    double best = p_.range_max;
    bool hit = false;
    const auto consider = [&](const std::optional<double>& t) {
      if (t.has_value() && *t < best) {
        best = *t;
        hit = true;
      }
    };
    for (const auto& s : segments) consider(ray_segment(origin, dir, s));
    for (const auto& c : circles) consider(ray_circle(origin, dir, c));
    for (const auto& c : dynamic) consider(ray_circle(origin, dir, c));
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
