// detector.cpp: background subtraction against the map, clustering and known-radius circle fit.
#include "augur/sim/detector.hpp"

#include <cmath>

#include <Eigen/Dense>

namespace augur::sim {

AgentDetector::AgentDetector(const World& world, const LaserParams& laser, const TrackerParams& p, double radius)
    : background_caster_(world, laser), p_(p), radius_(radius) {}

void AgentDetector::refresh_background(const LaserScan& scan) {
  const Pose2& s = scan.sensor;
  const Pose2& b = background_.sensor;
  if (have_background_ && std::abs(s.x - b.x) < 1e-3 && std::abs(s.y - b.y) < 1e-3 &&
      std::abs(wrap_angle(s.theta - b.theta)) < 1e-3 && background_.ranges.size() == scan.ranges.size())
    return;
  background_caster_.cast(s, {}, background_);
  have_background_ = true;
}

namespace {

// Gauss-Newton fit of a circle of known radius R: minimise sum (|p_i - c| - R)^2 over c.
bool fit_circle(const Vec2* pts, int n, double R, Vec2 sensor, Vec2& c, double& rms) {
  Vec2 centroid{};
  for (int i = 0; i < n; ++i) centroid = centroid + pts[i];
  centroid = (1.0 / n) * centroid;
  const Vec2 away = centroid - sensor;
  const double d = norm(away);
  if (d < 1e-9) return false;
  c = centroid + (0.7 * R / d) * away;
  for (int iter = 0; iter < 20; ++iter) {
    Eigen::Matrix2d JtJ = Eigen::Matrix2d::Zero();
    Eigen::Vector2d Jtr = Eigen::Vector2d::Zero();
    for (int i = 0; i < n; ++i) {
      const Vec2 diff = c - pts[i];
      const double dist = norm(diff);
      if (dist < 1e-9) return false;
      const Eigen::Vector2d J(diff.x / dist, diff.y / dist);  // d(|c - p| - R)/dc
      JtJ += J * J.transpose();
      Jtr += J * (dist - R);
    }
    JtJ += 1e-9 * Eigen::Matrix2d::Identity();
    const Eigen::Vector2d step = -JtJ.ldlt().solve(Jtr);
    c = c + Vec2{step(0), step(1)};
    if (step.norm() < 1e-7) break;
  }
  double ss = 0.0;
  for (int i = 0; i < n; ++i) ss += std::pow(norm(c - pts[i]) - R, 2);
  rms = std::sqrt(ss / n);
  // The arc must face the sensor: the centre lies beyond the points' centroid.
  return norm(c - sensor) > d;
}

}  // namespace

std::vector<Detection> AgentDetector::detect(const LaserScan& scan) {
  refresh_background(scan);
  const size_t n = scan.ranges.size();
  points_.assign(n, Vec2{});
  foreground_.assign(n, 0);
  const Vec2 sensor{scan.sensor.x, scan.sensor.y};
  for (size_t i = 0; i < n; ++i) {
    const float r = scan.ranges[i];
    if (!std::isfinite(r) || r < scan.range_min || r >= scan.range_max) continue;
    const float r_map = background_.ranges[i];
    if (std::isfinite(r_map) && r > r_map - p_.map_margin) continue;  // wall or furniture (or behind it)
    const double angle = scan.sensor.theta + scan.angle_min + static_cast<double>(i) * scan.angle_increment;
    points_[i] = sensor + static_cast<double>(r) * unit_from_angle(angle);
    foreground_[i] = 1;
  }
  // Neighbouring returns on one object lie about r * angle_increment apart, more at grazing angles.
  const auto gap = [&](size_t i) {
    return p_.cluster_gap + 2.0 * static_cast<double>(scan.ranges[i]) * scan.angle_increment;
  };
  // Find a beam that starts a cluster so that a cluster across the wrap-around is not split.
  size_t start = 0;
  bool any = false;
  for (size_t i = 0; i < n; ++i) {
    const size_t prev = (i + n - 1) % n;
    if (foreground_[i] != 0) any = true;
    if (foreground_[i] != 0 && (foreground_[prev] == 0 || norm(points_[i] - points_[prev]) > gap(i))) {
      start = i;
      break;
    }
  }
  std::vector<Detection> detections;
  if (!any) return detections;
  std::vector<Vec2> cluster;
  const auto flush = [&]() {
    const int m = static_cast<int>(cluster.size());
    if (m >= p_.min_points && norm(cluster.back() - cluster.front()) <= 2.0 * radius_ + p_.map_margin) {
      Detection det;
      if (fit_circle(cluster.data(), m, radius_, sensor, det.center, det.rms) && det.rms <= p_.max_fit_rms &&
          norm(det.center - sensor) <= p_.detection_range) {
        det.points = m;
        detections.push_back(det);
      }
    }
    cluster.clear();
  };
  for (size_t k = 0; k < n; ++k) {
    const size_t i = (start + k) % n;
    if (foreground_[i] == 0) {
      if (!cluster.empty()) flush();
      continue;
    }
    if (!cluster.empty() && norm(points_[i] - cluster.back()) > gap(i)) flush();
    cluster.push_back(points_[i]);
  }
  if (!cluster.empty()) flush();
  return detections;
}

}  // namespace augur::sim
