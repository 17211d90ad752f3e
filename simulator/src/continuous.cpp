// continuous.cpp: the continuous-mode loop: K agents' activities, shared dynamics, laser, tracker
// and truth.
#include "augur/sim/continuous.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>

#include "augur/sim/aimless.hpp"
#include "augur/sim/detector.hpp"
#include "augur/sim/drive.hpp"
#include "augur/sim/dynamics.hpp"
#include "augur/sim/ekf.hpp"
#include "augur/sim/episode.hpp"
#include "augur/sim/error.hpp"
#include "augur/sim/identity.hpp"
#include "augur/sim/laser.hpp"
#include "augur/sim/path_follower.hpp"
#include "augur/sim/rng.hpp"
#include "augur/sim/sensors.hpp"
#include "augur/sim/tracker.hpp"
#include "augur/sim/truth_segments.hpp"

namespace augur::sim {
namespace {

constexpr double kTwoPi = 6.28318530717958647692;
constexpr const char* kNone = "none";

std::array<double, 2> draw_wheel_radii(const SimConfig& c, std::uint64_t seed) {
  Rng rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double first = c.robot.wheel_radius * (1.0 + c.odometry.wheel_radius_error * normal(rng));
  const double second = c.robot.wheel_radius * (1.0 + c.odometry.wheel_radius_error * normal(rng));
  return {first, second};
}

// Distance from `p` to the polyline through `path`'s waypoints.
double distance_to_path(const Path& path, Vec2 p) {
  double best = norm(p - path.waypoints.front());
  for (std::size_t i = 1; i < path.waypoints.size(); ++i)
    best = std::min(best, distance(Segment{path.waypoints[i - 1], path.waypoints[i]}, p));
  return best;
}

// The config of continuous mode: the tracker coasts for continuous.track_timeout.
SimConfig continuous_config(SimConfig c) {
  c.tracker.timeout = c.continuous.track_timeout;
  return c;
}

enum class Activity { kSettle, kPause, kAimless, kBehavior };

// One agent: its sensors, estimator, controllers, plan and truth.
struct ContinuousAgent {
  ContinuousAgent(std::uint32_t number, std::uint64_t seed, const World& world, const SimConfig& c)
      : number(number),
        seed(seed),
        plan_rng(derive_seed(seed, 5)),
        fix_rng(derive_seed(seed, 7)),
        drive(c.robot, draw_wheel_radii(c, derive_seed(seed, 1))),
        encoders(c.odometry, derive_seed(seed, 2)),
        gyro(c.odometry, derive_seed(seed, 3)),
        ekf(c.ekf, c.robot, c.odometry.ticks_per_rev),
        follower(c.follower, c.robot),
        walker(world, c, derive_seed(seed, 6)),
        segmenter(number, 0.0) {
    summary.agent = number;
  }

  std::uint32_t number;
  std::uint64_t seed;
  std::uint32_t instances = 0;  // behavior instances placed so far
  Rng plan_rng, fix_rng;
  DifferentialDrive drive;
  WheelEncoders encoders;
  Gyro gyro;
  OdometryEkf ekf;
  PathFollower follower;
  AimlessWalker walker;
  TruthSegmenter segmenter;
  AgentSummary summary;

  Activity activity = Activity::kSettle;
  std::deque<Activity> upcoming;
  double activity_until = 0.0;  // s, end of a settle or pause
  std::vector<const BehaviorShape*>
      bag;                  // behaviors still to drive in this round, next at the back
  EpisodeSpec spec;         // the behavior being driven
  std::size_t lap_end = 0;  // waypoint index of the lap's return to the start vertex
  bool leg_started = false, lap_done = false;
  double behavior_deadline = 0.0;
  double wait_since = -1.0;
  double distance_in_behavior = 0.0;
  std::string label = kNone;
  Pose2 truth;
  Vec2 velocity;
  double yaw_rate = 0.0;
  std::uint64_t track = 0;
};

}  // namespace

struct ContinuousSimulation::Impl {
  Impl(const World& w, const BehaviorLibrary& l, const SimConfig& config, std::size_t n,
       std::uint64_t s)
      : world(&w),
        library(&l),
        c(continuous_config(config)),
        seed(s),
        dynamics(w, c.robot, c.experiment.integrator_accuracy, static_cast<int>(n)),
        laser(w, c.laser),
        detector(w, c.laser, tracker_for_laser(c.tracker, c.laser), c.robot.radius),
        tracker(tracker_for_laser(c.tracker, c.laser)),
        identities(n),
        laser_rng(derive_seed(s, 4)) {
    for (std::size_t a = 0; a < n; ++a)
      agents.push_back(std::make_unique<ContinuousAgent>(static_cast<std::uint32_t>(a + 1),
                                                         derive_seed(s, 1000 + a), w, c));
    place_agents();
  }

  void place_agents();
  void start_next_activity(ContinuousAgent& agent, double t, FrameSink* sink);
  bool place_behavior(ContinuousAgent& agent, double t);
  DriveCommand control(ContinuousAgent& agent, double t, double dt, FrameSink* sink);
  Surroundings surroundings_of(const ContinuousAgent& agent) const;
  bool blocked_ahead(const ContinuousAgent& agent) const;
  void relabel(ContinuousAgent& agent, double t, const std::string& label, FrameSink* sink);
  void emit(const std::optional<TruthSegment>& segment, FrameSink* sink);
  void laser_frame(double t, FrameSink* sink);

  const World* world;
  const BehaviorLibrary* library;
  SimConfig c;
  std::uint64_t seed;
  RobotDynamics dynamics;
  LaserCaster laser;
  AgentDetector detector;
  Tracker tracker;
  TrackIdentities identities;
  Rng laser_rng;
  LaserScan scan;
  std::vector<std::unique_ptr<ContinuousAgent>> agents;
  std::vector<GroundTruthSample> truths;
  int frames = 0;
  bool started = false;
};

void ContinuousSimulation::Impl::place_agents() {
  const Vec2 observer{world->observer().x, world->observer().y};
  const ExperimentParams& e = c.experiment;
  std::vector<Pose2> poses{world->observer()};
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (auto& agent : agents) {
    bool placed = false;
    for (int attempt = 0; attempt < 5000 && !placed; ++attempt) {
      const Vec2 p{observer.x + e.max_range * (2.0 * unit(agent->plan_rng) - 1.0),
                   observer.y + e.max_range * (2.0 * unit(agent->plan_rng) - 1.0)};
      const double heading = kTwoPi * unit(agent->plan_rng);
      const double range = norm(p - observer);
      if (range < e.min_range + 0.5 || range > e.max_range - 1.0) continue;
      if (!world->is_free(p, 0.5) || !world->line_of_sight(observer, p)) continue;
      bool apart = true;
      for (std::size_t k = 1; k < poses.size(); ++k)
        apart = apart && norm(p - Vec2{poses[k].x, poses[k].y}) >= c.continuous.agent_separation;
      if (!apart) continue;
      poses.push_back({p.x, p.y, heading});
      placed = true;
    }
    if (!placed)
      throw SimError(132, world->name(),
                     "no free starting place for agent " + std::to_string(agent->number) +
                         " in the observer's view; use fewer --agents or a less cluttered world");
  }
  dynamics.reset(poses);
  for (std::size_t a = 0; a < agents.size(); ++a) {
    ContinuousAgent& agent = *agents[a];
    agent.truth = poses[a + 1];
    agent.ekf.reset(agent.truth, agent.encoders.read({0.0, 0.0}));
  }
}

void ContinuousSimulation::Impl::emit(const std::optional<TruthSegment>& segment, FrameSink* sink) {
  if (segment && sink != nullptr) sink->segment(*segment);
}

void ContinuousSimulation::Impl::relabel(ContinuousAgent& agent, double t, const std::string& label,
                                         FrameSink* sink) {
  agent.label = label;
  emit(agent.segmenter.set(t, label, agent.track), sink);
}

Surroundings ContinuousSimulation::Impl::surroundings_of(const ContinuousAgent& agent) const {
  Surroundings around;
  for (const auto& other : agents) {
    if (other.get() == &agent) continue;
    around.others.push_back({other->truth.x, other->truth.y});
    if (other->activity == Activity::kBehavior) around.claimed_paths.push_back(&other->spec.path);
  }
  return around;
}

bool ContinuousSimulation::Impl::blocked_ahead(const ContinuousAgent& agent) const {
  const Vec2 self{agent.truth.x, agent.truth.y};
  const Vec2 forward = unit_from_angle(agent.truth.theta);
  for (const auto& other : agents) {
    if (other.get() == &agent) continue;
    const Vec2 d = Vec2{other->truth.x, other->truth.y} - self;
    const double gap = norm(d);
    if (gap < c.continuous.wait_distance && dot(d, forward) > 0.5 * gap)
      return true;  // within 60 deg
  }
  return false;
}

bool ContinuousSimulation::Impl::place_behavior(ContinuousAgent& agent, double t) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (agent.bag.empty()) {
    for (const auto& shape : library->shapes()) agent.bag.push_back(&shape);
    std::shuffle(agent.bag.begin(), agent.bag.end(), agent.plan_rng);
  }
  const BehaviorShape& shape = *agent.bag.back();
  const Vec2 origin{agent.ekf.pose().x, agent.ekf.pose().y};
  const ExperimentParams& e = c.experiment;
  for (int draw = 0; draw < c.continuous.placement_draws; ++draw) {
    PathParams pp;
    pp.heading = kTwoPi * unit(agent.plan_rng);
    pp.scale = e.scale_min + (e.scale_max - e.scale_min) * unit(agent.plan_rng);
    pp.clockwise = unit(agent.plan_rng) < 0.5 && library->mirror_invariant();
    pp.start_vertex =
        std::min(shape.vertices.size() - 1,
                 static_cast<std::size_t>(unit(agent.plan_rng) * shape.vertices.size()));
    pp.origin = origin;
    Path path = make_path(shape, pp, e.closing_leg);
    // Clear of the other agents and of the paths they are driving, checked every 10 cm.
    bool clear = true;
    for (std::size_t i = 1; i < path.waypoints.size() && clear; ++i) {
      const Vec2 a = path.waypoints[i - 1], b = path.waypoints[i];
      const int steps = std::max(1, static_cast<int>(std::ceil(norm(b - a) / 0.10)));
      for (int k = 0; k <= steps && clear; ++k) {
        const Vec2 q = a + (static_cast<double>(k) / steps) * (b - a);
        for (const auto& other : agents) {
          if (other.get() == &agent) continue;
          if (norm(q - Vec2{other->truth.x, other->truth.y}) < c.continuous.agent_separation ||
              (other->activity == Activity::kBehavior &&
               distance_to_path(other->spec.path, q) < c.continuous.agent_separation)) {
            clear = false;
            break;
          }
        }
      }
    }
    if (!clear || !path_placement_ok(*world, e, path)) continue;
    agent.bag.pop_back();
    agent.spec = EpisodeSpec{};
    agent.spec.index = ++agent.instances;
    agent.spec.behavior = shape.name;
    agent.spec.params = pp;
    agent.spec.path = std::move(path);
    agent.spec.seed = agent.seed;
    agent.lap_end = shape.vertices.size();
    agent.leg_started = agent.lap_done = false;
    agent.distance_in_behavior = 0.0;
    agent.wait_since = -1.0;
    agent.behavior_deadline = t + e.timeout_per_metre * agent.spec.path.length() + 10.0;
    agent.follower.start(agent.spec.path);
    return true;
  }
  return false;
}

void ContinuousSimulation::Impl::start_next_activity(ContinuousAgent& agent, double t,
                                                     FrameSink* sink) {
  const ContinuousParams& p = c.continuous;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  if (agent.upcoming.empty()) {
    if (unit(agent.plan_rng) >= p.pause_none_probability)
      agent.upcoming.push_back(Activity::kPause);
    if (unit(agent.plan_rng) >= p.aimless_none_probability)
      agent.upcoming.push_back(Activity::kAimless);
    agent.upcoming.push_back(Activity::kBehavior);
  }
  const Activity next = agent.upcoming.front();
  // A behavior is placed where the agent stands still: while it is still moving it stops first.
  if (next == Activity::kBehavior &&
      (std::abs(agent.ekf.speed()) > 0.005 || std::abs(agent.ekf.yaw_rate()) > 0.02)) {
    agent.activity = Activity::kPause;
    agent.activity_until = t;
    relabel(agent, t, kNone, sink);
    return;
  }
  agent.upcoming.pop_front();
  // A map-based position fix, so odometry drift stays that of one activity.
  std::normal_distribution<double> normal(0.0, 1.0);
  const Pose2 fix{
      agent.truth.x + p.localisation_sigma * normal(agent.fix_rng),
      agent.truth.y + p.localisation_sigma * normal(agent.fix_rng),
      wrap_angle(agent.truth.theta + p.localisation_heading_sigma * normal(agent.fix_rng))};
  agent.ekf.relocalise(fix, p.localisation_sigma, p.localisation_heading_sigma);
  switch (next) {
    case Activity::kSettle:
    case Activity::kPause:
      agent.activity = Activity::kPause;
      agent.activity_until = t + p.pause_min + (p.pause_max - p.pause_min) * unit(agent.plan_rng);
      break;
    case Activity::kAimless:
      agent.activity = Activity::kAimless;
      agent.walker.start(p.aimless_min + (p.aimless_max - p.aimless_min) * unit(agent.plan_rng));
      break;
    case Activity::kBehavior:
      if (place_behavior(agent, t)) {
        agent.activity = Activity::kBehavior;
        if (sink != nullptr) sink->begin_instance(agent.number, agent.spec, t);
      } else {
        ++agent.summary.placement_retries;
        agent.activity = Activity::kAimless;
        agent.walker.start(5.0 + 10.0 * unit(agent.plan_rng));
        agent.upcoming.push_front(Activity::kBehavior);
      }
      break;
  }
  relabel(agent, t, kNone, sink);
}

DriveCommand ContinuousSimulation::Impl::control(ContinuousAgent& agent, double t, double dt,
                                                 FrameSink* sink) {
  switch (agent.activity) {
    case Activity::kSettle:
    case Activity::kPause:
      if (t >= agent.activity_until - 1e-9) start_next_activity(agent, t, sink);
      if (agent.activity == Activity::kPause || agent.activity == Activity::kSettle) return {};
      return control(agent, t, dt, sink);
    case Activity::kAimless: {
      if (agent.walker.done()) {
        start_next_activity(agent, t, sink);
        return agent.activity == Activity::kAimless
                   ? agent.walker.update(agent.ekf.pose(), surroundings_of(agent), dt)
                   : control(agent, t, dt, sink);
      }
      return agent.walker.update(agent.ekf.pose(), surroundings_of(agent), dt);
    }
    case Activity::kBehavior: {
      DriveCommand cmd = agent.follower.update(agent.ekf.pose(), dt);
      if (!agent.leg_started && agent.follower.target() == 1 && !agent.follower.turning() &&
          cmd.v > 0.0) {
        agent.leg_started = true;
        relabel(agent, t, agent.spec.behavior, sink);
      }
      if (agent.leg_started && !agent.lap_done && agent.follower.target() > agent.lap_end) {
        agent.lap_done = true;
        ++agent.summary.behaviors_completed;
        relabel(agent, t, kNone, sink);
      }
      const bool timed_out = t > agent.behavior_deadline;
      if (agent.follower.done() || timed_out) {
        if (timed_out && !agent.lap_done) ++agent.summary.behaviors_abandoned;
        start_next_activity(agent, t, sink);
        return agent.activity == Activity::kBehavior ? DriveCommand{} : control(agent, t, dt, sink);
      }
      if (cmd.v > 0.0 && blocked_ahead(agent)) {
        if (agent.wait_since < 0.0) agent.wait_since = t;
        if (t - agent.wait_since < c.continuous.wait_timeout) return {};
      } else {
        agent.wait_since = -1.0;
      }
      return cmd;
    }
  }
  return {};
}

void ContinuousSimulation::Impl::laser_frame(double t, FrameSink* sink) {
  std::vector<Circle> bodies;
  std::vector<Vec2> centres;
  for (const auto& agent : agents) {
    bodies.push_back({{agent->truth.x, agent->truth.y}, c.robot.radius});
    centres.push_back({agent->truth.x, agent->truth.y});
  }
  laser.scan(dynamics.pose(RobotDynamics::kObserver), bodies, laser_rng, scan);
  scan.stamp = t;
  const std::vector<Detection> detections = detector.detect(scan);
  const auto& tracks = tracker.update(t, detections);
  const auto& following = identities.update(detections, tracks, centres);
  ++frames;
  truths.resize(agents.size());
  for (std::size_t a = 0; a < agents.size(); ++a) {
    ContinuousAgent& agent = *agents[a];
    agent.track = following[a];
    emit(agent.segmenter.set(t, agent.label, agent.track), sink);
    agent.summary.identity_switches = identities.identity_switches(a);
    agent.summary.tracks_lost = identities.losses(a);
    ++agent.summary.frames;
    if (agent.track != 0) {
      ++agent.summary.frames_tracked;
      agent.summary.track_ids.insert(agent.track);
    }
    GroundTruthSample& truth = truths[a];
    truth.agent = agent.number;
    truth.agent_id = agent.track;
    truth.pose = agent.truth;
    truth.velocity = agent.velocity;
    truth.behavior = agent.label == kNone ? "" : agent.label;
    truth.instance = agent.spec.index;
    const double perimeter = agent.spec.path.perimeter > 0.0 ? agent.spec.path.perimeter : 1.0;
    truth.fraction =
        agent.label == kNone ? 0.0 : std::min(1.0, agent.distance_in_behavior / perimeter);
  }
  if (sink != nullptr) {
    Frame f;
    f.t = t;
    f.episode = 0;
    f.scan = &scan;
    f.tracks = &tracks;
    f.agents = &truths;
    if (!truths.empty()) f.truth = truths.front();
    sink->frame(f);
  }
}

ContinuousSimulation::ContinuousSimulation(const World& world, const BehaviorLibrary& library,
                                           const SimConfig& config, std::size_t agents,
                                           std::uint64_t seed) {
  if (agents < 1 || agents > kMaxAgents)
    throw SimError(
        133, "--agents",
        "expected 1 to " + std::to_string(kMaxAgents) + " agents, got " + std::to_string(agents));
  impl_ = std::make_unique<Impl>(world, library, config, agents, seed);
}

ContinuousSimulation::~ContinuousSimulation() = default;

double ContinuousSimulation::time() const {
  return impl_->dynamics.time();
}
std::size_t ContinuousSimulation::agents() const {
  return impl_->agents.size();
}

ContinuousSummary ContinuousSimulation::run(double duration, FrameSink* sink,
                                            const TickHook& hook) {
  Impl& s = *impl_;
  const SimConfig& c = s.c;
  const double dt = 1.0 / c.experiment.control_rate_hz;
  const int ticks_per_scan =
      std::max(1, static_cast<int>(std::lround(c.experiment.control_rate_hz / c.laser.rate_hz)));
  ContinuousSummary summary;
  summary.t_start = s.dynamics.time();
  if (!s.started) {  // every agent stands for settle_time first (the EKF learns its gyro bias)
    for (auto& agent : s.agents) {
      agent->activity = Activity::kSettle;
      agent->activity_until = summary.t_start + c.experiment.settle_time;
      agent->segmenter = TruthSegmenter(agent->number, summary.t_start);
    }
    s.started = true;
  }
  const double t_end =
      duration > 0.0 ? summary.t_start + duration : std::numeric_limits<double>::infinity();
  for (long tick = 1;; ++tick) {
    const double t0 = s.dynamics.time();
    if (t0 >= t_end - 1e-9) break;
    for (std::size_t a = 0; a < s.agents.size(); ++a) {
      ContinuousAgent& agent = *s.agents[a];
      const DriveCommand cmd = s.control(agent, t0, dt, sink);
      agent.drive.command(cmd.v, cmd.omega);
      agent.drive.step(dt);
      s.dynamics.set_rim_speeds(static_cast<int>(a) + 1, agent.drive.rim_speed(0),
                                agent.drive.rim_speed(1));
    }
    s.dynamics.advance(dt);
    for (std::size_t a = 0; a < s.agents.size(); ++a) {
      ContinuousAgent& agent = *s.agents[a];
      const int robot = static_cast<int>(a) + 1;
      const Pose2 now = s.dynamics.pose(robot);
      if (agent.leg_started && !agent.lap_done)
        agent.distance_in_behavior += std::hypot(now.x - agent.truth.x, now.y - agent.truth.y);
      agent.truth = now;
      agent.velocity = s.dynamics.velocity(robot);
      agent.yaw_rate = s.dynamics.yaw_rate(robot);
      const auto ticks =
          agent.encoders.read({agent.drive.wheel_angle(0), agent.drive.wheel_angle(1)});
      agent.ekf.step(ticks, agent.gyro.read(agent.yaw_rate, dt), dt);
    }
    const double t = s.dynamics.time();
    if (tick % ticks_per_scan == 0) s.laser_frame(t, sink);
    if (hook && !hook(t)) break;
  }
  summary.t_end = s.dynamics.time();
  summary.frames = s.frames;
  for (auto& agent : s.agents) {
    const TruthSegment last = agent->segmenter.finish(summary.t_end);
    if (last.end > last.start && sink != nullptr) sink->segment(last);
    agent->segmenter = TruthSegmenter(agent->number, summary.t_end, agent->label, agent->track);
    summary.agents.push_back(agent->summary);
  }
  if (sink != nullptr) sink->end_run(summary);
  return summary;
}

}  // namespace augur::sim
