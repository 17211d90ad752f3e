// ekf_test.cpp: the odometry EKF on exact encoder and gyro inputs with known motion.
#include "augur/sim/ekf.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "constants.hpp"

namespace augur::sim {
namespace {

using test::kPi;

struct Rig {
  RobotParams robot;
  EkfParams ekf;
  int tpr = 2578;
  std::int64_t ticks(double distance) const {
    return static_cast<std::int64_t>(std::llround(distance / (2 * kPi * robot.wheel_radius) * tpr));
  }
};

// Driving straight at v for T seconds along heading 30 deg ends at v T (cos, sin) 30 deg.
TEST(OdometryEkf, StraightLineMatchesKinematics) {
  Rig rig;
  OdometryEkf ekf(rig.ekf, rig.robot, rig.tpr);
  const double heading = kPi / 6, v = 0.3, dt = 0.02;
  ekf.reset({1.0, -1.0, heading}, {0, 0});
  for (int k = 1; k <= 500; ++k) {
    const auto n = rig.ticks(v * k * dt);
    ekf.step({n, n}, 0.0, dt);
  }
  EXPECT_NEAR(ekf.pose().x, 1.0 + 3.0 * std::cos(heading), 2e-3);
  EXPECT_NEAR(ekf.pose().y, -1.0 + 3.0 * std::sin(heading), 2e-3);
  EXPECT_NEAR(ekf.pose().theta, heading, 1e-3);
  EXPECT_NEAR(ekf.speed(), v, 5e-3);
}

// Turning in place at omega for T seconds turns by omega T and does not move.
TEST(OdometryEkf, TurnInPlaceMatchesKinematics) {
  Rig rig;
  OdometryEkf ekf(rig.ekf, rig.robot, rig.tpr);
  const double w = 1.0, dt = 0.02;
  ekf.reset({0.0, 0.0, 0.0}, {0, 0});
  for (int k = 1; k <= 100; ++k) {  // 2 s -> 2 rad
    const double rim = w * rig.robot.track_width / 2 * k * dt;
    ekf.step({rig.ticks(-rim), rig.ticks(rim)}, w, dt);
  }
  EXPECT_NEAR(ekf.pose().theta, 2.0, 5e-3);  // 0.25 %: the gyro bias prior absorbs a little
  EXPECT_NEAR(ekf.pose().x, 0.0, 1e-3);
  EXPECT_NEAR(ekf.pose().y, 0.0, 1e-3);
}

// Standing still, a gyro that reads a constant b is its bias: the EKF learns it and the heading
// does not drift by b * T.
TEST(OdometryEkf, LearnsGyroBiasAtRest) {
  Rig rig;
  OdometryEkf ekf(rig.ekf, rig.robot, rig.tpr);
  const double b = 0.004, dt = 0.02;
  ekf.reset({0.0, 0.0, 0.0}, {0, 0});
  for (int k = 1; k <= 1500; ++k) ekf.step({0, 0}, b, dt);  // 30 s
  EXPECT_NEAR(ekf.gyro_bias(), b, 2e-4);
  EXPECT_LT(std::abs(ekf.pose().theta), 0.2 * b * 30.0);
}

}  // namespace
}  // namespace augur::sim
