// episode.hpp: draws randomised episodes and places each path in free space in the observer's view.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "augur/sim/behaviors.hpp"
#include "augur/sim/config.hpp"
#include "augur/sim/rng.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// Everything that defines one episode; with the same spec and config a run is identical.
struct EpisodeSpec {
  std::uint32_t index = 0;     ///< 0-based episode number within the run
  std::string behavior;        ///< behavior name (a key of behaviors.json)
  PathParams params;           ///< heading, scale, direction, origin
  Path path;                   ///< the placed, closed polygon
  std::uint64_t seed = 0;      ///< seed of this episode's sensor noise
};

/// The placement rules of a path: every point (closing leg included), sampled every 5 cm, keeps
/// `p.clearance` from all obstacles, lies between p.min_range and p.max_range of the observer and
/// is in its line of sight.
bool path_placement_ok(const World& world, const ExperimentParams& p, const Path& path);

/// Draws episodes: a behavior (the requested one, or uniform over the library), a heading
/// uniform in [0, 2 pi), a scale uniform in [scale_min, scale_max], the direction (clockwise
/// with probability 1/2) and, with random_start_vertex, the start vertex; then a position by
/// rejection sampling such that every point of the path (closing leg included), sampled every
/// 5 cm, keeps `clearance` from all obstacles, lies between min_range and max_range of the
/// observer and is in its line of sight.
///
/// Every behavior has its own random stream, derived from the seed and the behavior's name: the
/// k-th episode of a behavior (its draws and its sensor noise) is the same whichever other
/// behaviors are drawn before it, and two behaviors never share draws.
///
/// @throws SimError 131 when no placement is found (the world is too cluttered for the path).
class EpisodeGenerator {
 public:
  EpisodeGenerator(const World& world, const BehaviorLibrary& library, const ExperimentParams& p, std::uint64_t seed);

  /// The next episode; `behavior` empty means a random one.
  EpisodeSpec next(const std::string& behavior = "");
  /// True when every sampled point of `path` satisfies the placement rules.
  bool placement_ok(const Path& path) const;

 private:
  const World* world_;            // not owned; outlives the generator
  const BehaviorLibrary* library_;  // not owned; outlives the generator
  ExperimentParams p_;
  struct Stream {
    Rng rng;
    std::uint32_t count = 0;  // episodes drawn from it
  };
  Stream& stream_of(const std::string& behavior);

  Rng choice_rng_;  // picks the behavior when none is requested
  std::uint64_t seed_;
  std::uint32_t count_ = 0;
  std::map<std::string, Stream> streams_;
};

}  // namespace augur::sim
