// world.hpp: the floor plan (walls, furniture, pillars) and the observer's place in it.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "augur/sim/geometry.hpp"

namespace augur::sim {

/// A pose in the plane: position in metres, heading in radians (counter-clockwise from +x).
struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

/// A static floor plan, loaded from a `augur.world/1` JSON file (format in docs/simulator.md).
///
/// Every obstacle is kept as line segments (boxes become their four edges) plus circles, which is
/// all the laser and the contact model need. Solid obstacles (boxes, circles) also answer
/// "is this point inside", so that free-space checks do not accept a point deep inside a desk.
///
/// @throws SimError (ids 101-109) on a file that cannot be read or a field that is missing or
///         malformed, naming the file and the JSON path.
class World {
 public:
  /// Reads a world file.
  static World load(const std::string& path);
  /// Builds a world from parsed JSON; `where` names the source in error messages.
  static World from_json(const nlohmann::json& j, const std::string& where);

  const std::string& name() const { return name_; }
  const std::vector<Segment>& segments() const { return segments_; }
  const std::vector<Circle>& circles() const { return circles_; }
  /// The observer robot's pose; the laser sits at its centre.
  const Pose2& observer() const { return observer_; }

  /// Distance from `p` to the nearest obstacle surface (segment or circle edge).
  double clearance(Vec2 p) const;
  /// True when a disc of radius `r` centred at `p` is inside the bounds and touches no obstacle.
  bool is_free(Vec2 p, double r) const;
  /// True when the straight line from `a` to `b` crosses no segment and no circle.
  bool line_of_sight(Vec2 a, Vec2 b) const;

 private:
  struct Polygon {
    std::vector<Vec2> vertices;
  };
  std::string name_;
  Vec2 min_{}, max_{};
  std::vector<Segment> segments_;
  std::vector<Circle> circles_;
  std::vector<Polygon> solids_;
  Pose2 observer_{};
};

}  // namespace augur::sim
