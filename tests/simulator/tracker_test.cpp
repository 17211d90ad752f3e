// tracker_test.cpp: track life cycle: confirmation, coasting on missed detections, timeout, new ids.
#include "augur/sim/tracker.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace augur::sim {
namespace {

// The target moves at constant velocity; position at time t.
Vec2 truth(double t) { return {1.0 + 0.3 * t, -2.0 + 0.1 * t}; }

std::vector<Detection> at(double t) { return {Detection{truth(t), 4, 0.0}}; }

// A track is published only after confirm_hits detections and then keeps one id.
TEST(Tracker, ConfirmsAfterHitsAndKeepsId) {
  TrackerParams p;
  Tracker tracker(p, 7);
  EXPECT_TRUE(tracker.update(0.0, at(0.0)).empty());
  EXPECT_TRUE(tracker.update(0.1, at(0.1)).empty());
  const auto& tracks = tracker.update(0.2, at(0.2));
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracks[0].id, 7u);
  for (int k = 3; k < 50; ++k) ASSERT_EQ(tracker.update(0.1 * k, at(0.1 * k)).at(0).id, 7u);
}

// Without detections the track coasts on constant velocity, its covariance growing, and is
// dropped once the timeout passes; the target's return starts a new track with a new id.
TEST(Tracker, MissedDetectionCoastsThenTimesOut) {
  TrackerParams p;
  p.timeout = 1.0;
  Tracker tracker(p);
  double t = 0.0;
  for (int k = 0; k <= 50; ++k) {
    t = 0.1 * k;
    tracker.update(t, at(t));
  }
  const std::uint64_t id = tracker.tracks().at(0).id;
  const double var0 = tracker.tracks()[0].covariance[0];
  const double t_last = t;
  for (int k = 1; k <= 9; ++k) {  // 0.9 s of misses: still there, on the extrapolated truth
    t = t_last + 0.1 * k;
    const auto& tracks = tracker.update(t, {});
    ASSERT_EQ(tracks.size(), 1u) << t;
    EXPECT_TRUE(tracks[0].coasting);
    EXPECT_EQ(tracks[0].id, id);
    EXPECT_NEAR(tracks[0].x, truth(t).x, 0.01);
    EXPECT_NEAR(tracks[0].y, truth(t).y, 0.01);
    EXPECT_NEAR(tracks[0].vx, 0.3, 0.01);
    EXPECT_DOUBLE_EQ(tracks[0].last_detection, t_last);
    EXPECT_GT(tracks[0].covariance[0], var0);
  }
  EXPECT_TRUE(tracker.update(t_last + 1.1, {}).empty());  // past the 1 s timeout
  for (int k = 0; k < 3; ++k) tracker.update(t_last + 1.2 + 0.1 * k, at(t_last + 1.2 + 0.1 * k));
  ASSERT_EQ(tracker.tracks().size(), 1u);
  EXPECT_GT(tracker.tracks()[0].id, id);
  EXPECT_FALSE(tracker.tracks()[0].coasting);
}

// A detection far outside the gate does not update the track; it starts its own tentative one.
TEST(Tracker, GateRejectsJumps) {
  TrackerParams p;
  Tracker tracker(p);
  for (int k = 0; k <= 20; ++k) tracker.update(0.1 * k, at(0.1 * k));
  const auto& tracks = tracker.update(2.1, {Detection{{truth(2.1).x + 1.0, truth(2.1).y}, 4, 0.0}});
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_TRUE(tracks[0].coasting);
  EXPECT_NEAR(tracks[0].x, truth(2.1).x, 0.01);
}

}  // namespace
}  // namespace augur::sim
