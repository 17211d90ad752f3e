// aimless.hpp: the aimless motion of a continuous-mode agent: smooth wander, transits, turns,
// stops.
#pragma once

#include <vector>

#include "augur/sim/behaviors.hpp"
#include "augur/sim/config.hpp"
#include "augur/sim/path_follower.hpp"
#include "augur/sim/rng.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// What an agent knows of the others when it steers: their true positions (it sees them) and the
/// behavior paths they are driving now (docs/simulator.md, "Continuous mode").
struct Surroundings {
  std::vector<Vec2> others;                ///< the other agents' centres
  std::vector<const Path*> claimed_paths;  ///< the other agents' behavior paths under way
};

/// A stretch of motion that is none of the behaviors, as a sequence of moves drawn at random:
///  - wander: a smooth random walk, speed uniform in [wander_speed_min, max_speed] and a yaw rate
///    that follows an Ornstein-Uhlenbeck process (sigma wander_yaw_sigma, correlation time
///    wander_yaw_time), so its turns come in every size, 3 to 10 s;
///  - transit: straight ahead for 1 to 4 m;
///  - turn: in place by an angle uniform in 10 to 180 degrees, either way;
///  - stop: 0.5 to 3 s standing still.
/// While moving it steers away from obstacles nearer than wall_distance, from other agents (and
/// the observer) nearer than avoid_distance, from the paths other agents are driving nearer than
/// agent_separation, and back into the observer's view (range and line of sight): each hazard
/// adds a push away from it, growing linearly as the distance shrinks; the heading wanted is that
/// of the wander direction plus the pushes. The stretch ends after its duration.
class AimlessWalker {
 public:
  AimlessWalker(const World& world, const SimConfig& config, std::uint64_t seed);

  /// Begins a stretch of `duration` seconds.
  void start(double duration);
  /// One control step on the agent's pose estimate.
  DriveCommand update(const Pose2& estimate, const Surroundings& around, double dt);
  bool done() const { return remaining_ <= 0.0; }

  /// The sum of the pushes away from every hazard at `position` (zero when none is near).
  Vec2 repulsion(Vec2 position, const Surroundings& around) const;

 private:
  enum class Move { kWander, kTransit, kTurn, kStop };
  void next_move(const Pose2& estimate);

  const World* world_;  // not owned; outlives the walker
  SimConfig c_;
  Rng rng_;
  double remaining_ = 0.0;  // s left in the stretch
  Move move_ = Move::kStop;
  double move_left_ = 0.0;  // s (wander, stop) or m (transit) left in the move
  double speed_ = 0.0;      // m/s of the move
  double heading_ = 0.0;    // rad, the heading the move wants
  double yaw_rate_ = 0.0;   // rad/s, the wander's random yaw rate
  bool started_move_ = false;
};

}  // namespace augur::sim
