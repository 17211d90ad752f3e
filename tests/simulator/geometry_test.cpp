// geometry_test.cpp: ray/segment, ray/circle and distance queries against closed forms.
#include "augur/sim/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "constants.hpp"

namespace augur::sim {
namespace {

using test::kPi;

// A ray at angle a toward the wall x = 5 hits at distance 5 / cos(a).
TEST(RaySegment, HitsWallAtSecant) {
  const Segment wall{{5, -10}, {5, 10}};
  for (double a : {0.0, 0.3, -0.7, 1.0}) {
    const auto t = ray_segment({0, 0}, unit_from_angle(a), wall);
    ASSERT_TRUE(t.has_value()) << a;
    EXPECT_NEAR(*t, 5.0 / std::cos(a), 1e-12) << a;
  }
}

// Rays that point away, pass the end or run parallel miss.
TEST(RaySegment, MissesBehindBeyondAndParallel) {
  const Segment wall{{5, -1}, {5, 1}};
  EXPECT_FALSE(ray_segment({0, 0}, unit_from_angle(kPi), wall).has_value());
  EXPECT_FALSE(ray_segment({0, 0}, unit_from_angle(0.5), wall).has_value());  // y = 5 tan 0.5 > 1
  EXPECT_FALSE(ray_segment({0, 0}, {0, 1}, wall).has_value());
}

// A ray through a circle's centre hits at d - r; an offset ray at d cos(phi) - sqrt(r^2 - (d
// sin(phi))^2).
TEST(RayCircle, MatchesChordGeometry) {
  const Circle c{{4, 0}, 0.5};
  EXPECT_NEAR(*ray_circle({0, 0}, {1, 0}, c), 3.5, 1e-12);
  const double phi = 0.1;
  const double expected = 4 * std::cos(phi) - std::sqrt(0.25 - std::pow(4 * std::sin(phi), 2));
  EXPECT_NEAR(*ray_circle({0, 0}, unit_from_angle(phi), c), expected, 1e-12);
  EXPECT_FALSE(ray_circle({0, 0}, unit_from_angle(0.2), c).has_value());  // 4 sin 0.2 = 0.79 > 0.5
  EXPECT_FALSE(ray_circle({0, 0}, {-1, 0}, c).has_value());
  EXPECT_FALSE(ray_circle({4.1, 0}, {1, 0}, c).has_value());  // from inside: the sensor's own body
}

// Distance to a segment is perpendicular inside it and to the nearer end outside it.
TEST(SegmentDistance, PerpendicularOrEndpoint) {
  const Segment s{{0, 0}, {2, 0}};
  EXPECT_DOUBLE_EQ(distance(s, {1, 3}), 3.0);
  EXPECT_DOUBLE_EQ(distance(s, {5, 4}), 5.0);
  EXPECT_TRUE(segments_intersect(s, {{1, -1}, {1, 1}}));
  EXPECT_FALSE(segments_intersect(s, {{3, -1}, {3, 1}}));
}

// wrap_angle maps to (-pi, pi].
TEST(WrapAngle, MapsIntoHalfOpenInterval) {
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(2 * kPi + 0.25), 0.25, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.25), -0.25, 1e-12);
}

}  // namespace
}  // namespace augur::sim
