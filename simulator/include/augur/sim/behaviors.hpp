// behaviors.hpp: the paper's six behavior polygons and the randomised paths built from them.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "augur/sim/geometry.hpp"

namespace augur::sim {

/// One behavior polygon at scale 1, vertices in metres, traversed in order and closed back to the
/// first vertex (the format of simulator/data/behaviors.json).
struct BehaviorShape {
  std::string name;
  std::vector<Vec2> vertices;
};

/// The per-episode randomisation of DESIGN.md / behaviors.json: the polygon is mirrored when
/// clockwise (y -> -y, which negates every turn), scaled, rotated by `heading` and moved so
/// that its first vertex lands on `origin`.
struct PathParams {
  double heading = 0.0;   ///< rad, rotation of the polygon, uniform in [0, 2 pi)
  double scale = 1.0;     ///< uniform in [0.5, 1.5]
  bool clockwise = false; ///< mirror image
  Vec2 origin{};          ///< world position of the start vertex
  std::size_t start_vertex = 0;  ///< the lap starts (and ends) at this vertex of the polygon
};

/// A lap of the polygon through world-frame waypoints: waypoints[0] is the start vertex and
/// waypoints[vertices] is the start vertex again; after it come the closing-leg waypoints (at
/// most one), driven so that the closing turn at the start vertex can be seen.
struct Path {
  std::vector<Vec2> waypoints;
  double perimeter = 0.0;  ///< m, the lap alone (what "percent executed" is measured against)
  double length() const;   ///< m, every waypoint, the closing leg included
};

/// The polygon of `shape` placed by `params`, as a lap plus a closing leg of `closing_leg` m
/// along the first leg (capped at half of it; 0 for none).
Path make_path(const BehaviorShape& shape, const PathParams& params, double closing_leg = 0.0);

/// The six behaviors, sorted by name (nlohmann::json objects iterate in key order).
/// @throws SimError (ids 111-114) when the file is missing or malformed.
class BehaviorLibrary {
 public:
  static BehaviorLibrary load(const std::string& path);
  const std::vector<BehaviorShape>& shapes() const { return shapes_; }
  /// "mirror_invariant" in the file (default true): each behavior may be driven either way round,
  /// and a lap and its mirror image are the same behavior (the paper's). False for handed
  /// behaviors ("turn left at the door"): they are always driven as listed.
  bool mirror_invariant() const { return mirror_invariant_; }
  /// @throws SimError 115 for an unknown name, listing the known ones.
  const BehaviorShape& find(const std::string& name) const;

 private:
  std::vector<BehaviorShape> shapes_;
  bool mirror_invariant_ = true;
};

}  // namespace augur::sim
