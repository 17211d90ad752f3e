// laser_test.cpp: laser ray casting against analytic ranges in a square room with a round agent.
#include "augur/sim/laser.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "constants.hpp"

namespace augur::sim {
namespace {

using test::kPi;

World square_room() {
  return World::from_json(nlohmann::json::parse(R"({
    "format": "augur.world/1", "name": "room",
    "bounds": {"min": [-4, -4], "max": [4, 4]},
    "walls": [{"from": [-4, -4], "to": [4, -4]}, {"from": [4, -4], "to": [4, 4]},
              {"from": [4, 4], "to": [-4, 4]}, {"from": [-4, 4], "to": [-4, -4]}],
    "observer": {"x": 0, "y": 0}})"),
                          "room");
}

LaserParams noiseless(int beams) {
  LaserParams p;
  p.beams = beams;
  p.range_noise = 0.0;
  return p;
}

// Every beam in an empty 8 m square room reads 4 / max(|cos a|, |sin a|).
TEST(LaserCaster, SquareRoomRangesAreAnalytic) {
  const World w = square_room();
  LaserCaster laser(w, noiseless(360));
  LaserScan scan;
  laser.cast({0, 0, 0}, {}, scan);
  ASSERT_EQ(scan.ranges.size(), 360u);
  EXPECT_NEAR(scan.angle_min, -kPi, 1e-12);
  EXPECT_NEAR(scan.angle_increment, 2 * kPi / 360, 1e-12);
  for (size_t i = 0; i < scan.ranges.size(); ++i) {
    const double a = -kPi + i * 2 * kPi / 360;
    const double expected = 4.0 / std::max(std::abs(std::cos(a)), std::abs(std::sin(a)));
    EXPECT_NEAR(scan.ranges[i], expected, 1e-5) << "beam " << i;
  }
}

// The sensor's heading rotates the scan: beam angles are relative to the sensor.
TEST(LaserCaster, SensorHeadingRotatesBeams) {
  const World w = square_room();
  LaserCaster laser(w, noiseless(4));  // beams at -pi, -pi/2, 0, pi/2 in the sensor frame
  LaserScan scan;
  laser.cast({1.0, 0.5, kPi / 2}, {}, scan);
  // World directions: -pi/2 (down, y = -4), 0 (right, x = 4), pi/2 (up), pi (left).
  EXPECT_NEAR(scan.ranges[0], 4.5, 1e-6);
  EXPECT_NEAR(scan.ranges[1], 3.0, 1e-6);
  EXPECT_NEAR(scan.ranges[2], 3.5, 1e-6);
  EXPECT_NEAR(scan.ranges[3], 5.0, 1e-6);
}

// A robot of radius r at distance d in front reads d - r on the centre beam and shadows the wall.
TEST(LaserCaster, AgentCircleOccludesWall) {
  const World w = square_room();
  LaserCaster laser(w, noiseless(360));
  LaserScan scan;
  laser.cast({0, 0, 0}, {Circle{{2.0, 0.0}, 0.175}}, scan);
  EXPECT_NEAR(scan.ranges[180], 2.0 - 0.175, 1e-6);  // beam 180 points along +x
  // Beam 190 (10 deg) passes beside it (2 sin 10 deg = 0.35 > r) and reaches the wall x = 4.
  const double a = 10.0 * kPi / 180.0;
  EXPECT_NEAR(scan.ranges[190], 4.0 / std::cos(a), 1e-5);
  const double phi = 3.0 * kPi / 180.0;
  const double chord =
      2.0 * std::cos(phi) - std::sqrt(0.175 * 0.175 - std::pow(2.0 * std::sin(phi), 2));
  EXPECT_NEAR(scan.ranges[183], chord, 1e-6);
}

// Beyond range_max there is no return (+inf).
TEST(LaserCaster, BeyondRangeIsInfinite) {
  const World w = square_room();
  LaserParams p = noiseless(360);
  p.range_max = 3.0;
  LaserCaster laser(w, p);
  LaserScan scan;
  laser.cast({0, 0, 0}, {}, scan);
  for (float r : scan.ranges) EXPECT_TRUE(std::isinf(r));
}

// Range noise has the configured sigma and no bias (8 sigma-of-the-mean bounds).
TEST(LaserCaster, RangeNoiseHasConfiguredSigma) {
  const World w = square_room();
  LaserParams p = noiseless(360);
  p.range_noise = 0.01;
  LaserCaster laser(w, p);
  Rng rng(42);
  LaserScan scan;
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int k = 0; k < 50; ++k) {
    laser.scan({0, 0, 0}, {}, rng, scan);
    for (size_t i = 0; i < scan.ranges.size(); ++i) {
      const double a = -kPi + i * 2 * kPi / 360;
      const double e =
          scan.ranges[i] - 4.0 / std::max(std::abs(std::cos(a)), std::abs(std::sin(a)));
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  EXPECT_NEAR(sum / n, 0.0, 8 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.01, 0.0005);
}

}  // namespace
}  // namespace augur::sim
