// laser.hpp: the observer's planar laser: a 2D ray caster against the floor plan and the agent.
#pragma once

#include <vector>

#include "augur/sim/config.hpp"
#include "augur/sim/rng.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// One scan in the sensor frame, in the layout of sensor_msgs/LaserScan: beam i points at
/// angle_min + i * angle_increment (rad, counter-clockwise from the sensor's +x). A range of
/// +infinity means no return within range_max.
struct LaserScan {
  double stamp = 0.0;  ///< s, simulated time of the scan
  Pose2 sensor;        ///< sensor pose in the world when the scan was taken
  double angle_min = 0.0;
  double angle_increment = 0.0;
  double range_min = 0.0;
  double range_max = 0.0;
  double scan_time = 0.0;  ///< s between scans
  std::vector<float> ranges;
};

/// Casts `beams` rays over a full turn from the sensor pose against every segment and circle of
/// the world plus the dynamic circles passed in (the agent), in plain 2D. The static part,
/// O(beams x obstacles), is cast once per sensor pose and cached (the observer stands still), so
/// a scan costs O(beams x dynamic circles). Not thread-safe: the cache is mutable. Gaussian range noise (sigma range_noise) is added to each hit; hits are clamped
/// to [range_min, range_max] and misses are +inf. The whole scan is taken at one instant.
class LaserCaster {
 public:
  LaserCaster(const World& world, const LaserParams& p);

  /// Exact ranges (no noise) for a sensor at `sensor` with the extra circles `dynamic`.
  void cast(const Pose2& sensor, const std::vector<Circle>& dynamic, LaserScan& out) const;
  /// cast() plus range noise from `rng`.
  void scan(const Pose2& sensor, const std::vector<Circle>& dynamic, Rng& rng, LaserScan& out) const;
  const LaserParams& params() const { return p_; }

 private:
  const World* world_;  // not owned; the World outlives the caster
  LaserParams p_;
  // Static-map ranges for cached_pose_ (range_max where static_hit_ is 0).
  mutable bool cache_valid_ = false;
  mutable Pose2 cached_pose_;
  mutable std::vector<double> static_ranges_;
  mutable std::vector<char> static_hit_;
};

}  // namespace augur::sim
