// detector.hpp: finds the agent in a laser scan: background subtraction, clustering, circle fit.
#pragma once

#include <vector>

#include "augur/sim/config.hpp"
#include "augur/sim/laser.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// One detection of a round robot: the fitted centre in the world frame.
struct Detection {
  Vec2 center;
  int points = 0;    ///< laser returns in the cluster
  double rms = 0.0;  ///< m, RMS of |p - c| - R over the cluster
};

/// Detects robots of a known radius in a scan.
///
/// 1. Background: each beam's range is compared with the range the static map gives for the
///    same beam from the same sensor pose (cast once and cached while the sensor stays put); a
///    return within map_margin of it is wall or furniture.
/// 2. Clustering: consecutive foreground returns closer than cluster_gap + 2 r angle_increment
///    (r the range, so the threshold follows the beam spacing) form a cluster (the scan is
///    circular, so the last and first beams may join).
/// 3. Circle fit: Gauss-Newton on sum (|p_i - c| - R)^2 with R known, started behind the
///    cluster's centroid as seen from the sensor. A cluster is kept when it has min_points,
///    spans no more than 2R + map_margin, fits within max_fit_rms, has its centre farther from
///    the sensor than its points (a convex arc facing the sensor) and lies within detection_range.
class AgentDetector {
 public:
  AgentDetector(const World& world, const LaserParams& laser, const TrackerParams& p, double radius);
  std::vector<Detection> detect(const LaserScan& scan);

 private:
  void refresh_background(const LaserScan& scan);

  LaserCaster background_caster_;
  TrackerParams p_;
  double radius_;
  bool have_background_ = false;
  LaserScan background_;
  std::vector<Vec2> points_;
  std::vector<char> foreground_;
};

}  // namespace augur::sim
