// geometry.hpp: plain 2D geometry (points, segments, circles, rays) for the floor plan and the laser.
#pragma once

#include <cmath>
#include <optional>

namespace augur::sim {

/// A 2D point or vector in metres, in the world ("map") frame unless stated otherwise.
struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline double norm(Vec2 a) { return std::hypot(a.x, a.y); }
inline Vec2 unit_from_angle(double angle) { return {std::cos(angle), std::sin(angle)}; }
inline Vec2 rotate(Vec2 a, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {c * a.x - s * a.y, s * a.x + c * a.y};
}

/// Wraps an angle to (-pi, pi].
double wrap_angle(double angle);

/// A wall or furniture edge from `a` to `b`.
struct Segment {
  Vec2 a;
  Vec2 b;
};

/// A round obstacle (a pillar, a bin, a robot body).
struct Circle {
  Vec2 center;
  double radius = 0.0;
};

/// Distance along the ray `origin + t * dir` (|dir| = 1) to the first hit of segment `s`, if any.
/// A ray that runs along a segment (parallel and collinear) is treated as a miss: the neighbouring
/// segment of a closed outline catches it.
std::optional<double> ray_segment(Vec2 origin, Vec2 dir, const Segment& s);

/// Distance along the ray `origin + t * dir` (|dir| = 1, t >= 0) to the nearer hit of circle `c`.
/// An origin inside the circle gives no hit: the sensor never sees its own body.
std::optional<double> ray_circle(Vec2 origin, Vec2 dir, const Circle& c);

/// Closest point of segment `s` to `p`.
Vec2 closest_point(const Segment& s, Vec2 p);

/// Euclidean distance from `p` to segment `s`.
inline double distance(const Segment& s, Vec2 p) { return norm(p - closest_point(s, p)); }

/// True when segments `s` and `t` cross or touch.
bool segments_intersect(const Segment& s, const Segment& t);

}  // namespace augur::sim
