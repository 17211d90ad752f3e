// world.cpp: loads augur.world/1 floor plans and answers free-space and line-of-sight queries.
#include "augur/sim/world.hpp"

#include <cmath>
#include <fstream>
#include <limits>

#include "augur/sim/error.hpp"

namespace augur::sim {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

const nlohmann::json& require(const nlohmann::json& j, const char* key, const std::string& where,
                              const std::string& path) {
  if (!j.is_object() || !j.contains(key)) throw SimError(102, where, path + "/" + key + ": missing, expected a value");
  return j.at(key);
}

double number(const nlohmann::json& j, const std::string& where, const std::string& path) {
  if (!j.is_number() || !std::isfinite(j.get<double>()))
    throw SimError(103, where, path + ": expected a finite number, got " + j.dump());
  return j.get<double>();
}

Vec2 point(const nlohmann::json& j, const std::string& where, const std::string& path) {
  if (!j.is_array() || j.size() != 2) throw SimError(104, where, path + ": expected [x, y], got " + j.dump());
  return {number(j[0], where, path + "/0"), number(j[1], where, path + "/1")};
}

const nlohmann::json& array_or_empty(const nlohmann::json& j, const char* key, const std::string& where) {
  static const nlohmann::json kEmpty = nlohmann::json::array();
  if (!j.contains(key)) return kEmpty;
  if (!j.at(key).is_array()) throw SimError(105, where, std::string("/") + key + ": expected an array");
  return j.at(key);
}

bool inside_polygon(const std::vector<Vec2>& v, Vec2 p) {
  // Even-odd crossing rule.
  bool inside = false;
  for (size_t i = 0, k = v.size() - 1; i < v.size(); k = i++) {
    if ((v[i].y > p.y) != (v[k].y > p.y) &&
        p.x < (v[k].x - v[i].x) * (p.y - v[i].y) / (v[k].y - v[i].y) + v[i].x)
      inside = !inside;
  }
  return inside;
}

}  // namespace

World World::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SimError(101, path, "cannot open the world file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::parse_error& e) {
    throw SimError(106, path, std::string("not valid JSON: ") + e.what());
  }
  return from_json(j, path);
}

World World::from_json(const nlohmann::json& j, const std::string& where) {
  World w;
  const auto& format = require(j, "format", where, "");
  if (format != "augur.world/1") throw SimError(107, where, "/format: expected \"augur.world/1\", got " + format.dump());
  const auto& name = require(j, "name", where, "");
  if (!name.is_string()) throw SimError(103, where, "/name: expected a string");
  w.name_ = name.get<std::string>();

  const auto& bounds = require(j, "bounds", where, "");
  w.min_ = point(require(bounds, "min", where, "/bounds"), where, "/bounds/min");
  w.max_ = point(require(bounds, "max", where, "/bounds"), where, "/bounds/max");
  if (!(w.min_.x < w.max_.x && w.min_.y < w.max_.y))
    throw SimError(108, where, "/bounds: expected min < max in both axes");

  const auto& walls = array_or_empty(j, "walls", where);
  for (size_t i = 0; i < walls.size(); ++i) {
    const std::string p = "/walls/" + std::to_string(i);
    w.segments_.push_back({point(require(walls[i], "from", where, p), where, p + "/from"),
                           point(require(walls[i], "to", where, p), where, p + "/to")});
  }
  const auto& boxes = array_or_empty(j, "boxes", where);
  for (size_t i = 0; i < boxes.size(); ++i) {
    const std::string p = "/boxes/" + std::to_string(i);
    const Vec2 c = point(require(boxes[i], "center", where, p), where, p + "/center");
    const Vec2 size = point(require(boxes[i], "size", where, p), where, p + "/size");
    if (!(size.x > 0 && size.y > 0)) throw SimError(108, where, p + "/size: expected positive width and depth");
    const double yaw = boxes[i].contains("yaw_deg") ? number(boxes[i]["yaw_deg"], where, p + "/yaw_deg") * kDegToRad : 0.0;
    Polygon poly;
    for (const Vec2 corner : {Vec2{-0.5, -0.5}, Vec2{0.5, -0.5}, Vec2{0.5, 0.5}, Vec2{-0.5, 0.5}})
      poly.vertices.push_back(c + rotate({corner.x * size.x, corner.y * size.y}, yaw));
    for (size_t k = 0; k < 4; ++k) w.segments_.push_back({poly.vertices[k], poly.vertices[(k + 1) % 4]});
    w.solids_.push_back(std::move(poly));
  }
  const auto& circles = array_or_empty(j, "circles", where);
  for (size_t i = 0; i < circles.size(); ++i) {
    const std::string p = "/circles/" + std::to_string(i);
    const Vec2 c = point(require(circles[i], "center", where, p), where, p + "/center");
    const double r = number(require(circles[i], "radius", where, p), where, p + "/radius");
    if (!(r > 0)) throw SimError(108, where, p + "/radius: expected a positive radius");
    w.circles_.push_back({c, r});
  }
  const auto& obs = require(j, "observer", where, "");
  w.observer_ = {number(require(obs, "x", where, "/observer"), where, "/observer/x"),
                 number(require(obs, "y", where, "/observer"), where, "/observer/y"),
                 obs.contains("theta_deg") ? number(obs["theta_deg"], where, "/observer/theta_deg") * kDegToRad : 0.0};
  if (!w.is_free({w.observer_.x, w.observer_.y}, 0.2))
    throw SimError(109, where, "/observer: the observer is not in free space");
  return w;
}

double World::clearance(Vec2 p) const {
  double d = std::numeric_limits<double>::infinity();
  for (const auto& s : segments_) d = std::min(d, distance(s, p));
  for (const auto& c : circles_) d = std::min(d, std::abs(norm(p - c.center) - c.radius));
  return d;
}

bool World::is_free(Vec2 p, double r) const {
  if (p.x - r < min_.x || p.x + r > max_.x || p.y - r < min_.y || p.y + r > max_.y) return false;
  for (const auto& c : circles_)
    if (norm(p - c.center) < c.radius + r) return false;
  for (const auto& s : solids_)
    if (inside_polygon(s.vertices, p)) return false;
  for (const auto& s : segments_)
    if (distance(s, p) < r) return false;
  return true;
}

bool World::line_of_sight(Vec2 a, Vec2 b) const {
  const Segment ab{a, b};
  for (const auto& s : segments_)
    if (segments_intersect(ab, s)) return false;
  for (const auto& c : circles_)
    if (distance(ab, c.center) < c.radius) return false;
  return true;
}

}  // namespace augur::sim
