// config_test.cpp: JSON overrides of SimConfig and their error messages.
#include "augur/sim/config.hpp"

#include <gtest/gtest.h>

#include "augur/sim/error.hpp"

namespace augur::sim {
namespace {

std::string error_of(const char* text) {
  SimConfig c;
  try {
    c.apply(nlohmann::json::parse(text), "c.json");
  } catch (const SimError& e) {
    return e.what();
  }
  return "";
}

// An override changes only the named keys.
TEST(SimConfig, OverridesOnlyNamedKeys) {
  SimConfig c;
  c.apply(nlohmann::json::parse(R"({"laser": {"range_noise": 0.02, "beams": 720}})"), "c.json");
  EXPECT_DOUBLE_EQ(c.laser.range_noise, 0.02);
  EXPECT_EQ(c.laser.beams, 720);
  EXPECT_DOUBLE_EQ(c.laser.range_max, SimConfig{}.laser.range_max);
  EXPECT_DOUBLE_EQ(c.robot.radius, 0.175);
}

// Unknown sections and keys and wrong types are rejected, naming the path.
TEST(SimConfig, RejectsUnknownKeysAndWrongTypes) {
  EXPECT_EQ(error_of(R"({"lidar": {}})"), "[augur.sim.121] c.json: /lidar: unknown section");
  EXPECT_EQ(error_of(R"({"laser": {"rang_noise": 1}})"), "[augur.sim.121] c.json: /laser/rang_noise: unknown key");
  EXPECT_EQ(error_of(R"({"laser": {"beams": 1.5}})"), "[augur.sim.122] c.json: /laser/beams: expected an integer, got 1.5");
  EXPECT_EQ(error_of(R"({"laser": {"range_noise": "x"}})"),
            "[augur.sim.122] c.json: /laser/range_noise: expected a number, got \"x\"");
}

// The tracker is set up for its laser: four times the range noise gives 4x the fit gate and
// measurement sigma and 2.5x the cluster gap and map margin; a laser as quiet as the reference or
// quieter keeps the defaults exactly.
TEST(SimConfig, TrackerForLaserScalesTheNoiseDependentParameters) {
  const TrackerParams defaults;
  LaserParams laser;
  laser.range_noise = 0.04;
  const TrackerParams t = tracker_for_laser(defaults, laser);
  EXPECT_DOUBLE_EQ(t.max_fit_rms, 0.12);
  EXPECT_DOUBLE_EQ(t.measurement_sigma, 0.08);
  EXPECT_DOUBLE_EQ(t.cluster_gap, 0.25);
  EXPECT_DOUBLE_EQ(t.map_margin, 0.125);
  EXPECT_EQ(t.gate, defaults.gate);
  laser.range_noise = 0.005;
  const TrackerParams quiet = tracker_for_laser(defaults, laser);
  EXPECT_EQ(quiet.max_fit_rms, defaults.max_fit_rms);
  EXPECT_EQ(quiet.cluster_gap, defaults.cluster_gap);
}

// noiseless() zeroes every sensor noise and nothing else.
TEST(SimConfig, NoiselessZeroesSensorNoise) {
  const SimConfig c = SimConfig{}.noiseless();
  EXPECT_EQ(c.laser.range_noise, 0.0);
  EXPECT_EQ(c.odometry.gyro_bias, 0.0);
  EXPECT_EQ(c.odometry.wheel_radius_error, 0.0);
  EXPECT_EQ(c.robot.max_speed, SimConfig{}.robot.max_speed);
}

}  // namespace
}  // namespace augur::sim
