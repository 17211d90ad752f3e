// path_follower.cpp: turn-then-drive polygon following with a heading PID and cross-track term.
#include "augur/sim/path_follower.hpp"

#include <algorithm>
#include <cmath>

namespace augur::sim {

PathFollower::PathFollower(const FollowerParams& p, const RobotParams& robot)
    : p_(p), robot_(robot), heading_pid_(p.heading_kp, p.heading_ki, p.heading_kd, robot.max_yaw_rate) {}

void PathFollower::start(const Path& path) {
  path_ = path;
  target_ = 1;
  turning_ = true;
  heading_pid_.reset();
}

DriveCommand PathFollower::update(const Pose2& estimate, double dt) {
  if (done()) return {};
  const Vec2 pos{estimate.x, estimate.y};
  Vec2 from = path_.waypoints[target_ - 1];
  Vec2 to = path_.waypoints[target_];
  Vec2 leg = to - from;
  double leg_len = norm(leg);
  Vec2 dir = (1.0 / leg_len) * leg;
  double along = dot(pos - from, dir);

  const bool reached = norm(to - pos) < p_.vertex_tolerance || along >= leg_len;
  if (reached && !turning_) {
    ++target_;
    heading_pid_.reset();
    turning_ = true;
    if (done()) return {};
    from = path_.waypoints[target_ - 1];
    to = path_.waypoints[target_];
    leg = to - from;
    leg_len = norm(leg);
    dir = (1.0 / leg_len) * leg;
    along = dot(pos - from, dir);
  }

  const double cross_track = cross(dir, pos - from);  // > 0: left of the leg
  const double leg_heading = std::atan2(dir.y, dir.x);
  const double correction = std::clamp(-p_.cross_track_gain * cross_track, -0.5, 0.5);
  const double error = wrap_angle(leg_heading + correction - estimate.theta);

  if (turning_) {
    if (std::abs(error) < p_.align_tolerance) {
      turning_ = false;
      heading_pid_.reset();
    } else {
      return {0.0, heading_pid_.update(error, dt)};
    }
  }
  if (std::abs(error) > p_.turn_threshold) {
    turning_ = true;
    return {0.0, heading_pid_.update(error, dt)};
  }
  const double to_go = std::max(0.0, leg_len - along);
  const double v = std::min(robot_.max_speed, p_.approach_gain * to_go + 0.02);
  return {v, heading_pid_.update(error, dt)};
}

}  // namespace augur::sim
