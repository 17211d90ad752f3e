// behaviors_test.cpp: loading behaviors.json and placing a polygon by heading, scale and direction.
#include "augur/sim/behaviors.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "augur/sim/error.hpp"
#include "constants.hpp"

namespace augur::sim {
namespace {

using test::kPi;

// The library holds the six behaviors of the file, each path as long as its perimeter_m.
TEST(BehaviorLibrary, LoadsSixBehaviorsWithFilePerimeters) {
  const auto lib = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  ASSERT_EQ(lib.shapes().size(), 6u);
  nlohmann::json j;
  std::ifstream(AUGUR_SIM_DIR "/data/behaviors.json") >> j;
  for (const auto& shape : lib.shapes()) {
    const double perimeter = j["behaviors"][shape.name]["perimeter_m"].get<double>();
    EXPECT_NEAR(make_path(shape, {}).length(), perimeter, 2e-3) << shape.name;
    EXPECT_NEAR(make_path(shape, {0.0, 1.5, false, {}}).length(), 1.5 * perimeter, 3e-3)
        << shape.name;
  }
  EXPECT_THROW(lib.find("circle"), SimError);
}

// A path starts and ends at the origin; heading rotates it and clockwise mirrors it (negated
// turns).
TEST(MakePath, RotatesScalesAndMirrors) {
  const BehaviorShape rect{"rectangle", {{0, 0}, {3, 0}, {3, 1.5}, {0, 1.5}}};
  const Path p = make_path(rect, {kPi / 2, 2.0, false, {1.0, 1.0}});
  ASSERT_EQ(p.waypoints.size(), 5u);
  EXPECT_NEAR(p.waypoints[0].x, 1.0, 1e-12);
  EXPECT_NEAR(p.waypoints[4].y, 1.0, 1e-12);
  // (3, 0) * 2 rotated by 90 deg = (0, 6); (3, 1.5) * 2 -> (-3, 6).
  EXPECT_NEAR(p.waypoints[1].x, 1.0, 1e-12);
  EXPECT_NEAR(p.waypoints[1].y, 7.0, 1e-12);
  EXPECT_NEAR(p.waypoints[2].x, -2.0, 1e-12);
  const Path cw = make_path(rect, {0.0, 1.0, true, {}});
  EXPECT_NEAR(cw.waypoints[2].y, -1.5, 1e-12);
  // Signed turn at vertex 1: +90 deg counter-clockwise, -90 deg mirrored.
  const auto turn = [](const Path& q) {
    const Vec2 a = q.waypoints[1] - q.waypoints[0], b = q.waypoints[2] - q.waypoints[1];
    return std::atan2(cross(a, b), dot(a, b));
  };
  EXPECT_NEAR(turn(make_path(rect, {})), kPi / 2, 1e-12);
  EXPECT_NEAR(turn(cw), -kPi / 2, 1e-12);
}

}  // namespace
}  // namespace augur::sim
