// aimless.cpp: aimless motion (wander, transit, turn, stop) that steers clear of walls, agents and
// blind spots.
#include "augur/sim/aimless.hpp"

#include <algorithm>
#include <cmath>

namespace augur::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The point of polyline `path` nearest `p`.
Vec2 nearest_on_path(const Path& path, Vec2 p) {
  Vec2 best = path.waypoints.front();
  double best_distance = norm(p - best);
  for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
    const Vec2 q = closest_point({path.waypoints[i - 1], path.waypoints[i]}, p);
    const double d = norm(p - q);
    if (d < best_distance) {
      best_distance = d;
      best = q;
    }
  }
  return best;
}

}  // namespace

AimlessWalker::AimlessWalker(const World& world, const SimConfig& config, std::uint64_t seed)
    : world_(&world), c_(config), rng_(seed) {}

void AimlessWalker::start(double duration) {
  remaining_ = duration;
  started_move_ = false;
}

void AimlessWalker::next_move(const Pose2& estimate) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double kind = unit(rng_);
  const double max_speed = c_.robot.max_speed;
  const auto speed = [&] {
    return c_.continuous.wander_speed_min +
           (max_speed - c_.continuous.wander_speed_min) * unit(rng_);
  };
  heading_ = estimate.theta;
  if (kind < 0.40) {
    move_ = Move::kWander;
    move_left_ = 3.0 + 7.0 * unit(rng_);
    speed_ = speed();
    yaw_rate_ = 0.0;
  } else if (kind < 0.65) {
    move_ = Move::kTransit;
    move_left_ = 1.0 + 3.0 * unit(rng_);
    speed_ = speed();
  } else if (kind < 0.85) {
    move_ = Move::kTurn;
    const double angle = (10.0 + 170.0 * unit(rng_)) * kPi / 180.0;
    heading_ = wrap_angle(estimate.theta + (unit(rng_) < 0.5 ? angle : -angle));
    move_left_ = 1.0;
    speed_ = 0.0;
  } else {
    move_ = Move::kStop;
    move_left_ = 0.5 + 2.5 * unit(rng_);
    speed_ = 0.0;
  }
  started_move_ = true;
}

Vec2 AimlessWalker::repulsion(Vec2 position, const Surroundings& around) const {
  const double r = c_.robot.radius;
  const ContinuousParams& p = c_.continuous;
  Vec2 push{};
  // A push away along `away` (unit), growing from 0 at `range` to 1 at contact.
  const auto add = [&](Vec2 away, double gap, double range) {
    if (gap < range) push = push + ((range - gap) / range) * away;
  };
  for (const auto& s : world_->segments()) {
    const Vec2 q = closest_point(s, position);
    const double d = norm(position - q);
    if (d > 1e-9) add((1.0 / d) * (position - q), d - r, p.wall_distance);
  }
  for (const auto& c : world_->circles()) {
    const double d = norm(position - c.center);
    if (d > 1e-9) add((1.0 / d) * (position - c.center), d - c.radius - r, p.wall_distance);
  }
  const Vec2 observer{world_->observer().x, world_->observer().y};
  std::vector<Vec2> bodies = around.others;
  bodies.push_back(observer);
  for (const Vec2 o : bodies) {
    const double d = norm(position - o);
    if (d > 1e-9) add((1.0 / d) * (position - o), d - 2.0 * r, p.avoid_distance);
  }
  for (const Path* path : around.claimed_paths) {
    const Vec2 q = nearest_on_path(*path, position);
    const double d = norm(position - q);
    if (d > 1e-9) add((1.0 / d) * (position - q), d, p.agent_separation);
  }
  // Back into the observer's view: inside max_range - 1 m and min_range + 0.5 m, in line of sight.
  const double range = norm(position - observer);
  if (range > 1e-9) {
    const Vec2 inward = (1.0 / range) * (observer - position);
    const double outer = c_.experiment.max_range - 1.0, inner = c_.experiment.min_range + 0.5;
    if (range > outer) push = push + (range - outer) * inward;
    if (range < inner) push = push + ((inner - range) / 0.5) * (-1.0 * inward);
    if (!world_->line_of_sight(observer, position)) push = push + inward;
  }
  return push;
}

DriveCommand AimlessWalker::update(const Pose2& estimate, const Surroundings& around, double dt) {
  remaining_ -= dt;
  if (!started_move_ || move_left_ <= 0.0) next_move(estimate);
  const double max_yaw = c_.robot.max_yaw_rate;
  switch (move_) {
    case Move::kStop:
      move_left_ -= dt;
      return {};
    case Move::kTurn: {
      const double error = wrap_angle(heading_ - estimate.theta);
      if (std::abs(error) < 0.03) {
        move_left_ = 0.0;
        return {};
      }
      const double omega = std::clamp(2.5 * error, -max_yaw, max_yaw);
      return {0.0, std::abs(omega) < 0.3 ? std::copysign(0.3, error) : omega};
    }
    case Move::kWander: {
      // Ornstein-Uhlenbeck yaw rate: stationary sigma wander_yaw_sigma, correlation time
      // wander_yaw_time.
      const double tau = c_.continuous.wander_yaw_time;
      std::normal_distribution<double> normal(0.0, 1.0);
      yaw_rate_ += -yaw_rate_ / tau * dt +
                   c_.continuous.wander_yaw_sigma * std::sqrt(2.0 * dt / tau) * normal(rng_);
      heading_ = wrap_angle(heading_ + yaw_rate_ * dt);
      move_left_ -= dt;
      break;
    }
    case Move::kTransit:
      break;
  }
  const Vec2 push = repulsion({estimate.x, estimate.y}, around);
  const Vec2 want = unit_from_angle(heading_) + 2.0 * push;
  const double wanted = std::atan2(want.y, want.x);
  if (norm(push) > 0.05) heading_ = wanted;  // the walk carries on from the deflected heading
  const double error = wrap_angle(wanted - estimate.theta);
  const double feedforward = move_ == Move::kWander ? yaw_rate_ : 0.0;
  const double omega = std::clamp(2.0 * error + feedforward, -max_yaw, max_yaw);
  const double v = std::abs(error) > 1.0 ? 0.0 : speed_ * std::cos(error);
  if (move_ == Move::kTransit) move_left_ -= v * dt;
  return {v, omega};
}

}  // namespace augur::sim
