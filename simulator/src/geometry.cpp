// geometry.cpp: ray/segment, ray/circle and distance queries in 2D.
#include "augur/sim/geometry.hpp"

#include <algorithm>

namespace augur::sim {

double wrap_angle(double angle) {
  constexpr double kPi = 3.14159265358979323846;
  angle = std::fmod(angle + kPi, 2.0 * kPi);
  if (angle <= 0.0) angle += 2.0 * kPi;
  return angle - kPi;
}

std::optional<double> ray_segment(Vec2 origin, Vec2 dir, const Segment& s) {
  // Solve origin + t*dir = a + u*(b - a) for t >= 0 and u in [0, 1] (Cramer's rule).
  const Vec2 e = s.b - s.a;
  const double denom = cross(dir, e);
  if (std::abs(denom) < 1e-12) return std::nullopt;
  const Vec2 w = s.a - origin;
  const double t = cross(w, e) / denom;
  const double u = cross(w, dir) / denom;
  if (t < 0.0 || u < 0.0 || u > 1.0) return std::nullopt;
  return t;
}

std::optional<double> ray_circle(Vec2 origin, Vec2 dir, const Circle& c) {
  // |origin + t*dir - center|^2 = r^2  =>  t^2 + 2 b t + k = 0 with b = dir.(origin - center).
  const Vec2 m = origin - c.center;
  const double b = dot(m, dir);
  const double k = dot(m, m) - c.radius * c.radius;
  if (k <= 0.0) return std::nullopt;  // origin inside or on the circle
  if (b > 0.0) return std::nullopt;   // circle behind the origin
  const double disc = b * b - k;
  if (disc < 0.0) return std::nullopt;
  return -b - std::sqrt(disc);
}

Vec2 closest_point(const Segment& s, Vec2 p) {
  const Vec2 e = s.b - s.a;
  const double len2 = dot(e, e);
  if (len2 <= 0.0) return s.a;
  const double u = std::clamp(dot(p - s.a, e) / len2, 0.0, 1.0);
  return s.a + u * e;
}

bool segments_intersect(const Segment& s, const Segment& t) {
  const auto orient = [](Vec2 a, Vec2 b, Vec2 c) { return cross(b - a, c - a); };
  const auto on_segment = [](Vec2 a, Vec2 b, Vec2 p) {
    return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
           p.y <= std::max(a.y, b.y);
  };
  const double d1 = orient(t.a, t.b, s.a), d2 = orient(t.a, t.b, s.b);
  const double d3 = orient(s.a, s.b, t.a), d4 = orient(s.a, s.b, t.b);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  if (d1 == 0 && on_segment(t.a, t.b, s.a)) return true;
  if (d2 == 0 && on_segment(t.a, t.b, s.b)) return true;
  if (d3 == 0 && on_segment(s.a, s.b, t.a)) return true;
  if (d4 == 0 && on_segment(s.a, s.b, t.b)) return true;
  return false;
}

}  // namespace augur::sim
