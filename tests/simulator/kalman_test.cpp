// kalman_test.cpp: the constant-velocity Kalman filter against closed forms.
#include "augur/sim/kalman.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace augur::sim {
namespace {

// One prediction from a diagonal P0 gives P_xx = p + dt^2 v + dt^4/4 q, P_xv = dt v + dt^3/2 q,
// P_vv = v + dt^2 q (F P F^T + G G^T q).
TEST(ConstantVelocityKf, PredictCovarianceMatchesClosedForm) {
  ConstantVelocityKf kf;
  kf.init({1.0, 2.0}, 0.1, 0.5);
  const double dt = 0.2, sa = 1.5, p = 0.01, v = 0.25, q = sa * sa;
  kf.predict(dt, sa);
  const auto& P = kf.covariance();
  EXPECT_NEAR(P(0, 0), p + dt * dt * v + std::pow(dt, 4) / 4 * q, 1e-15);
  EXPECT_NEAR(P(0, 2), dt * v + std::pow(dt, 3) / 2 * q, 1e-15);
  EXPECT_NEAR(P(2, 2), v + dt * dt * q, 1e-15);
  EXPECT_NEAR(P(0, 1), 0.0, 1e-15);
  EXPECT_NEAR(kf.state()(0), 1.0, 1e-15);  // starts at rest
}

// Exact position fixes of a target at constant velocity drive the estimate to that velocity.
TEST(ConstantVelocityKf, ConvergesToConstantVelocity) {
  ConstantVelocityKf kf;
  kf.init({0.0, 0.0}, 0.02, 0.5);
  const double vx = 0.3, vy = -0.1, dt = 0.1;
  for (int k = 1; k <= 100; ++k) {
    kf.predict(dt, 0.5);
    kf.update({vx * k * dt, vy * k * dt}, 0.02);
  }
  EXPECT_NEAR(kf.state()(0), vx * 10.0, 2e-3);
  EXPECT_NEAR(kf.state()(2), vx, 2e-3);
  EXPECT_NEAR(kf.state()(3), vy, 2e-3);
  // The gate statistic of the true next position is small; of a 1 m jump, huge.
  kf.predict(dt, 0.5);
  EXPECT_LT(kf.mahalanobis2({vx * 10.1, vy * 10.1}, 0.02), 1.0);
  EXPECT_GT(kf.mahalanobis2({vx * 10.1 + 1.0, vy * 10.1}, 0.02), 100.0);
}

}  // namespace
}  // namespace augur::sim
