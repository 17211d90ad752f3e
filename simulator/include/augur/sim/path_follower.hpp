// path_follower.hpp: drives a polygon path vertex by vertex with a PID on heading.
#pragma once

#include <cstddef>

#include "augur/sim/behaviors.hpp"
#include "augur/sim/config.hpp"
#include "augur/sim/pid.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// A body command, m/s and rad/s.
struct DriveCommand {
  double v = 0.0;
  double omega = 0.0;
};

/// Follows a closed polygon path on the robot's own pose estimate (its odometry, not the truth).
///
/// For each leg from vertex k-1 to vertex k: while the heading error to the leg exceeds
/// turn_threshold it turns in place; otherwise it drives with speed min(max_speed,
/// approach_gain * distance-to-go) and yaw rate from a PID on the heading error to the leg,
/// whose reference bends toward the leg by cross_track_gain * cross-track error. Vertex k is
/// reached when the estimate is within vertex_tolerance of it or has passed it along the leg.
/// At each vertex it turns in place to the next leg before driving on, so the path keeps its corners.
class PathFollower {
 public:
  PathFollower(const FollowerParams& p, const RobotParams& robot);

  /// Starts on `path` (its waypoint 0 is where the robot stands).
  void start(const Path& path);
  /// One control step on the current pose estimate.
  DriveCommand update(const Pose2& estimate, double dt);

  /// Index of the waypoint being driven to; waypoints before it have been reached.
  std::size_t target() const { return target_; }
  bool done() const { return target_ >= path_.waypoints.size(); }
  /// True while it turns in place toward the current leg (rather than driving along it).
  bool turning() const { return turning_; }
  const Path& path() const { return path_; }

 private:
  FollowerParams p_;
  RobotParams robot_;
  Path path_;
  std::size_t target_ = 0;
  bool turning_ = true;
  Pid heading_pid_;
};

}  // namespace augur::sim
