// simulation.cpp: the episode loop tying dynamics, sensors, EKF, follower, laser and tracker together.
#include "augur/sim/simulation.hpp"

#include <cmath>

#include "augur/sim/drive.hpp"
#include "augur/sim/ekf.hpp"
#include "augur/sim/path_follower.hpp"
#include "augur/sim/sensors.hpp"

namespace augur::sim {
namespace {

// The confirmed track nearest the agent's true position, within 0.5 m; 0 when there is none.
std::uint64_t track_of_agent(const std::vector<TrackEstimate>& tracks, Vec2 agent) {
  std::uint64_t id = 0;
  double best = 0.5;
  for (const auto& track : tracks) {
    const double d = std::hypot(track.x - agent.x, track.y - agent.y);
    if (d <= best) {
      best = d;
      id = track.id;
    }
  }
  return id;
}

}  // namespace

Simulation::Simulation(const World& world, const SimConfig& config)
    : world_(&world),
      config_(config),
      dynamics_(world, config.robot, config.experiment.integrator_accuracy),
      laser_(world, config.laser),
      detector_(world, config.laser, tracker_for_laser(config.tracker, config.laser), config.robot.radius),
      tracker_(tracker_for_laser(config.tracker, config.laser)) {}

EpisodeResult Simulation::run_episode(const EpisodeSpec& spec, FrameSink* sink, const TickHook& hook) {
  const SimConfig& c = config_;
  const double dt = 1.0 / c.experiment.control_rate_hz;
  const int ticks_per_scan = std::max(1, static_cast<int>(std::lround(c.experiment.control_rate_hz / c.laser.rate_hz)));

  Rng radius_rng(derive_seed(spec.seed, 1));
  Rng laser_rng(derive_seed(spec.seed, 4));
  std::normal_distribution<double> normal(0.0, 1.0);
  const std::array<double, 2> true_radius{c.robot.wheel_radius * (1.0 + c.odometry.wheel_radius_error * normal(radius_rng)),
                                          c.robot.wheel_radius * (1.0 + c.odometry.wheel_radius_error * normal(radius_rng))};
  DifferentialDrive drive(c.robot, true_radius);
  WheelEncoders encoders(c.odometry, derive_seed(spec.seed, 2));
  Gyro gyro(c.odometry, derive_seed(spec.seed, 3));
  OdometryEkf ekf(c.ekf, c.robot, c.odometry.ticks_per_rev);
  PathFollower follower(c.follower, c.robot);

  const Vec2 p0 = spec.path.waypoints[0];
  const Vec2 first_leg = spec.path.waypoints[1] - p0;
  const Pose2 start{p0.x, p0.y, std::atan2(first_leg.y, first_leg.x)};
  dynamics_.reset(world_->observer(), start);
  ekf.reset(start, encoders.read({0.0, 0.0}));
  follower.start(spec.path);
  tracker_.clear();

  EpisodeResult result;
  result.t_start = dynamics_.time();
  const double perimeter = spec.path.perimeter > 0.0 ? spec.path.perimeter : spec.path.length();
  const double t_limit = result.t_start + c.experiment.settle_time +
                         c.experiment.timeout_per_metre * spec.path.length() + c.experiment.end_pause;
  if (sink != nullptr) sink->begin_episode(spec, result.t_start);

  Pose2 truth = start;
  bool following = false;
  double pause_since = -1.0;  // when the follower arrived and the end pause began
  std::uint64_t agent_track = 0;
  for (long tick = 1;; ++tick) {
    // Control on the odometry estimate.
    DriveCommand cmd;
    if (!following && dynamics_.time() - result.t_start >= c.experiment.settle_time - 1e-9) following = true;
    if (following && !follower.done()) {
      const std::size_t before = follower.target();
      cmd = follower.update(ekf.pose(), dt);
      if (follower.target() != before) result.arrivals.push_back({before, dynamics_.time(), truth, ekf.pose()});
    }
    if (follower.done()) {
      cmd = DriveCommand{};  // stand still: the end of the behavior is a stop
      if (pause_since < 0.0) pause_since = dynamics_.time();
      if (dynamics_.time() - pause_since >= c.experiment.end_pause - 1e-9) {
        result.completed = true;
        break;
      }
    }
    drive.command(cmd.v, cmd.omega);
    drive.step(dt);
    dynamics_.set_rim_speeds(RobotDynamics::kAgent, drive.rim_speed(0), drive.rim_speed(1));
    dynamics_.advance(dt);

    // Proprioception and odometry.
    const double t = dynamics_.time();
    const Pose2 now = dynamics_.pose(RobotDynamics::kAgent);
    result.distance += std::hypot(now.x - truth.x, now.y - truth.y);
    truth = now;
    const auto ticks = encoders.read({drive.wheel_angle(0), drive.wheel_angle(1)});
    ekf.step(ticks, gyro.read(dynamics_.yaw_rate(RobotDynamics::kAgent), dt), dt);

    // The observer's laser and tracker.
    if (tick % ticks_per_scan == 0) {
      const Pose2 observer = dynamics_.pose(RobotDynamics::kObserver);
      laser_.scan(observer, {Circle{{truth.x, truth.y}, c.robot.radius}}, laser_rng, scan_);
      scan_.stamp = t;
      const auto& tracks = tracker_.update(t, detector_.detect(scan_));
      ++result.frames;
      if (!tracks.empty()) ++result.frames_tracked;
      agent_track = track_of_agent(tracks, {truth.x, truth.y});
      if (agent_track != 0) result.track_ids.insert(agent_track);
      if (sink != nullptr) {
        Frame f;
        f.t = t;
        f.episode = spec.index;
        f.scan = &scan_;
        f.tracks = &tracks;
        f.truth.pose = truth;
        f.truth.velocity = dynamics_.velocity(RobotDynamics::kAgent);
        f.truth.behavior = following ? spec.behavior : "";
        f.truth.agent_id = agent_track;
        f.truth.fraction = std::min(1.0, result.distance / perimeter);
        sink->frame(f);
      }
    }
    if (hook && !hook(t)) break;
    if (t > t_limit) break;
  }
  result.t_end = dynamics_.time();
  result.final_truth = truth;
  result.final_odometry = ekf.pose();
  if (sink != nullptr) sink->end_episode(spec, result);
  return result;
}

}  // namespace augur::sim
