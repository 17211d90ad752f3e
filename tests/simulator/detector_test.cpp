// detector_test.cpp: finding a round robot in a scan, and rejecting walls, furniture and far targets.
#include "augur/sim/detector.hpp"

#include "augur/sim/config.hpp"
#include "augur/sim/error.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace augur::sim {
namespace {

World hall() {
  return World::from_json(nlohmann::json::parse(R"({
    "format": "augur.world/1", "name": "hall",
    "bounds": {"min": [-10, -10], "max": [10, 10]},
    "walls": [{"from": [-10, -10], "to": [10, -10]}, {"from": [10, -10], "to": [10, 10]},
              {"from": [10, 10], "to": [-10, 10]}, {"from": [-10, 10], "to": [-10, -10]}],
    "boxes": [{"center": [0, 3], "size": [0.4, 0.4]}],
    "circles": [{"center": [-3, 0], "radius": 0.175}],
    "observer": {"x": 0, "y": 0}})"),
                          "hall");
}

struct Fixture {
  World world = hall();
  LaserParams laser = [] {
    LaserParams p;
    p.range_noise = 0.0;
    return p;
  }();
  TrackerParams tracker;
  double radius = 0.175;
  std::vector<Detection> detect(const std::vector<Circle>& agents, Pose2 sensor = {}) {
    LaserCaster caster(world, laser);
    AgentDetector detector(world, laser, tracker, radius);
    LaserScan scan;
    caster.cast(sensor, agents, scan);
    return detector.detect(scan);
  }
};

// With exact ranges the fitted centre is the true centre, at any bearing up to 7 m.
TEST(AgentDetector, FindsTrueCentreWithoutNoise) {
  Fixture f;
  for (const Vec2 c : {Vec2{1.5, 0.2}, Vec2{-2.0, -3.0}, Vec2{4.0, -4.5}, Vec2{-6.9, -1.5}, Vec2{0.3, -7.0}}) {
    const auto d = f.detect({Circle{c, 0.175}});
    ASSERT_EQ(d.size(), 1u) << c.x << "," << c.y;
    EXPECT_NEAR(d[0].center.x, c.x, 1e-3);
    EXPECT_NEAR(d[0].center.y, c.y, 1e-3);
    EXPECT_GE(d[0].points, 2);
  }
}

// Walls, a box and a pillar of the robot's own size that are in the map give no detection.
TEST(AgentDetector, MapObstaclesAreBackground) {
  Fixture f;
  EXPECT_TRUE(f.detect({}).empty());
  EXPECT_TRUE(f.detect({}, {0.5, -0.5, 0.7}).empty());  // after the sensor moved: background recast
}

// A robot beyond detection_range (7.5 m) is not reported; two robots give two detections.
TEST(AgentDetector, RespectsRangeAndSeparatesTargets) {
  Fixture f;
  EXPECT_TRUE(f.detect({Circle{{7.8, 0.0}, 0.175}}).empty());
  EXPECT_EQ(f.detect({Circle{{2.0, 0.0}, 0.175}, Circle{{0.0, -2.0}, 0.175}}).size(), 2u);
}

// An unmapped object much larger than the robot (a 1 m wide crate) is rejected by its span.
TEST(AgentDetector, RejectsLargeUnmappedObject) {
  Fixture f;
  World with_crate = World::from_json(nlohmann::json::parse(R"({
    "format": "augur.world/1", "name": "crate", "bounds": {"min": [-10, -10], "max": [10, 10]},
    "boxes": [{"center": [3, 0], "size": [0.3, 1.0]}], "observer": {"x": 0, "y": 0}})"),
                                      "crate");
  LaserCaster caster(with_crate, f.laser);
  AgentDetector detector(f.world, f.laser, f.tracker, f.radius);
  LaserScan scan;
  caster.cast({}, {}, scan);
  EXPECT_TRUE(detector.detect(scan).empty());
}

// A cluster of two points always fits a circle of known radius exactly, so the residual gate
// cannot reject it: two isolated returns (two thin posts 8 cm apart, not in the map) are no
// agent, and a config asking for fewer than 3 points is refused.
TEST(AgentDetector, TwoPointClustersAreNoDetection) {
  Fixture f;
  World with_posts = World::from_json(nlohmann::json::parse(R"({
    "format": "augur.world/1", "name": "posts", "bounds": {"min": [-10, -10], "max": [10, 10]},
    "circles": [{"center": [5, 0.0], "radius": 0.01}, {"center": [5, 0.045], "radius": 0.01}],
    "observer": {"x": 0, "y": 0}})"),
                                      "posts");
  LaserCaster caster(with_posts, f.laser);
  AgentDetector detector(f.world, f.laser, f.tracker, f.radius);
  LaserScan scan;
  caster.cast({}, {}, scan);
  int hits = 0;
  for (const float r : scan.ranges) hits += (std::isfinite(r) && r < 5.2f) ? 1 : 0;
  ASSERT_EQ(hits, 2) << "the posts give two returns";
  EXPECT_TRUE(detector.detect(scan).empty());
  SimConfig config;
  EXPECT_THROW(config.apply(nlohmann::json::parse(R"({"tracker": {"min_points": 2}})"), "test"), SimError);
}

// The agent at the paper's 7.5 m still gives at least 3 returns with the 0.5° laser.
TEST(AgentDetector, SeesTheAgentAtSevenAndAHalfMetres) {
  Fixture f;
  for (const double bearing : {0.0, 0.3, 1.1, 2.0, -2.9}) {
    const Vec2 c{7.4 * std::cos(bearing), 7.4 * std::sin(bearing)};
    const auto d = f.detect({Circle{c, 0.175}});
    ASSERT_EQ(d.size(), 1u) << bearing;
    EXPECT_GE(d[0].points, 3);
  }
}

}  // namespace
}  // namespace augur::sim
