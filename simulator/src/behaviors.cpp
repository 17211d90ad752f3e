// behaviors.cpp: loads behaviors.json and turns a polygon plus its randomisation into a path.
#include "augur/sim/behaviors.hpp"

#include <algorithm>
#include <fstream>

#include <nlohmann/json.hpp>

#include "augur/sim/error.hpp"

namespace augur::sim {

double Path::length() const {
  double len = 0.0;
  for (size_t i = 1; i < waypoints.size(); ++i) len += norm(waypoints[i] - waypoints[i - 1]);
  return len;
}

Path make_path(const BehaviorShape& shape, const PathParams& params, double closing_leg) {
  Path path;
  const std::size_t n = shape.vertices.size();
  const Vec2 first = shape.vertices[params.start_vertex % n];
  for (size_t i = 0; i <= n; ++i) {
    Vec2 v = shape.vertices[(params.start_vertex + i) % n] - first;
    if (params.clockwise) v.y = -v.y;
    path.waypoints.push_back(params.origin + rotate(params.scale * v, params.heading));
  }
  path.perimeter = path.length();
  if (closing_leg > 0.0) {
    const Vec2 leg = path.waypoints[1] - path.waypoints[0];
    const double along = std::min(closing_leg, 0.5 * norm(leg));
    path.waypoints.push_back(path.waypoints[0] + (along / norm(leg)) * leg);
  }
  return path;
}

BehaviorLibrary BehaviorLibrary::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SimError(111, path, "cannot open the behaviors file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::parse_error& e) {
    throw SimError(112, path, std::string("not valid JSON: ") + e.what());
  }
  if (!j.contains("behaviors") || !j["behaviors"].is_object())
    throw SimError(113, path, "/behaviors: missing, expected an object of named polygons");
  BehaviorLibrary lib;
  if (j.contains("mirror_invariant")) {
    if (!j["mirror_invariant"].is_boolean())
      throw SimError(113, path, "/mirror_invariant: expected true or false");
    lib.mirror_invariant_ = j["mirror_invariant"].get<bool>();
  }
  for (const auto& [name, b] : j["behaviors"].items()) {
    const std::string where = "/behaviors/" + name + "/vertices";
    if (!b.contains("vertices") || !b["vertices"].is_array() || b["vertices"].size() < 3)
      throw SimError(114, path, where + ": expected an array of at least 3 [x, y] vertices");
    BehaviorShape shape{name, {}};
    for (const auto& v : b["vertices"]) {
      if (!v.is_array() || v.size() != 2 || !v[0].is_number() || !v[1].is_number())
        throw SimError(114, path, where + ": expected [x, y] numbers, got " + v.dump());
      shape.vertices.push_back({v[0].get<double>(), v[1].get<double>()});
    }
    lib.shapes_.push_back(std::move(shape));
  }
  return lib;
}

const BehaviorShape& BehaviorLibrary::find(const std::string& name) const {
  std::string known;
  for (const auto& s : shapes_) {
    if (s.name == name) return s;
    known += (known.empty() ? "" : ", ") + s.name;
  }
  throw SimError(115, "--behavior", "unknown behavior \"" + name + "\", expected one of: " + known);
}

}  // namespace augur::sim
