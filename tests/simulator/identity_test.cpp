// identity_test.cpp: track identities through a crossing with occlusion, a forced loss, and the
// truth segmenter.
#include "augur/sim/identity.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "augur/sim/laser.hpp"
#include "augur/sim/truth_segments.hpp"

namespace augur::sim {
namespace {

struct Scene {
  World world = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  SimConfig config;
  LaserCaster laser{world, config.laser};
  AgentDetector detector{world, config.laser, config.tracker, config.robot.radius};
  Rng rng{5};
  LaserScan scan;

  // Laser -> detector for the agents at `centres` (those with `visible` false are left out of
  // the scan altogether, as if gone).
  std::vector<Detection> detect(const std::vector<Vec2>& centres,
                                const std::vector<bool>& visible) {
    std::vector<Circle> bodies;
    for (std::size_t i = 0; i < centres.size(); ++i)
      if (visible[i]) bodies.push_back({centres[i], config.robot.radius});
    laser.scan(world.observer(), bodies, rng, scan);
    return detector.detect(scan);
  }
};

// Agent 1 walks across at 2.5 m from the observer (at the origin), agent 2 the other way at 5 m:
// as they pass, agent 1 hides agent 2 from the laser for several frames. With the continuous
// mode's coasting (3 s), each agent keeps the one id it had before the crossing.
TEST(TrackIdentities, OneIdPerAgentThroughACrossingWithOcclusion) {
  Scene scene;
  TrackerParams params = scene.config.tracker;
  params.timeout = scene.config.continuous.track_timeout;
  Tracker tracker(params);
  TrackIdentities identities(2);
  const auto position = [](int agent, double t) {
    return agent == 0 ? Vec2{2.5, -1.5 + 0.25 * t}
                      : Vec2{5.0, 3.0 - 0.5 * t};  // both cross y = 0 at t = 6
  };
  int frames_agent2_hidden = 0;
  std::uint64_t id1 = 0, id2 = 0;
  for (int k = 0; k <= 120; ++k) {
    const double t = 0.1 * k;
    const std::vector<Vec2> centres{position(0, t), position(1, t)};
    const auto detections = scene.detect(centres, {true, true});
    bool agent2_seen = false;
    for (const auto& d : detections)
      agent2_seen =
          agent2_seen || std::hypot(d.center.x - centres[1].x, d.center.y - centres[1].y) < 0.2;
    frames_agent2_hidden += agent2_seen ? 0 : 1;
    const auto& following = identities.update(detections, tracker.update(t, detections), centres);
    if (k == 10) {  // confirmed well before the crossing
      id1 = following[0];
      id2 = following[1];
      ASSERT_NE(id1, 0u);
      ASSERT_NE(id2, 0u);
      ASSERT_NE(id1, id2);
    }
    if (k > 10) {
      EXPECT_EQ(following[0], id1) << "t = " << t;
      EXPECT_EQ(following[1], id2) << "t = " << t;
    }
  }
  EXPECT_GE(frames_agent2_hidden, 5) << "the scenario must occlude agent 2";
  EXPECT_EQ(identities.identity_switches(0), 0);
  EXPECT_EQ(identities.identity_switches(1), 0);
  EXPECT_EQ(identities.losses(1), 0);
}

// An agent out of sight for longer than the tracker's timeout is lost; when it comes back a
// new track picks it up: one loss and one identity switch, for that agent only.
TEST(TrackIdentities, ForcedLossIsCountedAsASwitch) {
  Scene scene;
  TrackerParams params = scene.config.tracker;
  params.timeout = 1.0;
  Tracker tracker(params);
  TrackIdentities identities(2);
  std::uint64_t before = 0, after = 0;
  for (int k = 0; k <= 80; ++k) {
    const double t = 0.1 * k;
    const std::vector<Vec2> centres{{3.0, 1.0}, {-2.0 + 0.1 * t, -3.0}};
    const bool gone = t >= 2.0 && t < 4.0;  // 2 s away, twice the timeout
    const auto detections = scene.detect(centres, {true, !gone});
    const auto& following = identities.update(detections, tracker.update(t, detections), centres);
    if (k == 15) before = following[1];
    if (gone && t > 3.2) {
      EXPECT_EQ(following[1], 0u) << "t = " << t;
    }
    after = following[1];
  }
  ASSERT_NE(before, 0u);
  ASSERT_NE(after, 0u);
  EXPECT_NE(after, before);
  EXPECT_EQ(identities.losses(1), 1);
  EXPECT_EQ(identities.identity_switches(1), 1);
  EXPECT_EQ(identities.identity_switches(0), 0);
  EXPECT_EQ(identities.losses(0), 0);
}

// A track keeps the agent whose detections it fused while it coasts; a track fed by another
// agent's detection moves to that agent (a swap), which counts for both.
TEST(TrackIdentities, OwnershipFollowsTheFusedDetections) {
  TrackIdentities identities(2);
  const std::vector<Vec2> agents{{0.0, 0.0}, {3.0, 0.0}};
  const auto track = [](std::uint64_t id, int detection) {
    TrackEstimate e;
    e.id = id;
    e.detection = detection;
    e.coasting = detection < 0;
    return e;
  };
  const std::vector<Detection> both{{{0.01, 0.0}, 4, 0.0}, {{3.0, 0.02}, 4, 0.0}};
  EXPECT_EQ(identities.update(both, {track(7, 0), track(8, 1)}, agents),
            (std::vector<std::uint64_t>{7, 8}));
  // Agent 1 unseen: track 7 coasts and still follows it.
  EXPECT_EQ(identities.update({both[1]}, {track(7, -1), track(8, 0)}, agents),
            (std::vector<std::uint64_t>{7, 8}));
  // Track 7 takes agent 2's detection while track 8 coasts: both now belong to agent 2, which
  // switches to the fed one (7); agent 1 has no track left, a loss.
  EXPECT_EQ(identities.update({both[1]}, {track(7, 0), track(8, -1)}, agents),
            (std::vector<std::uint64_t>{0, 7}));
  EXPECT_EQ(identities.losses(0), 1);
  EXPECT_EQ(identities.identity_switches(1), 1);
  EXPECT_EQ(identities.identity_switches(0), 0);
}

// Segments end at every change of behavior or track id; simultaneous changes leave no empty one.
TEST(TruthSegmenter, EndsASegmentAtEveryChange) {
  TruthSegmenter seg(2, 10.0);
  EXPECT_FALSE(seg.set(10.5, "none", 0).has_value());
  const auto first = seg.set(11.0, "none", 5);  // a track picks the agent up
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->agent, 2u);
  EXPECT_EQ(first->track_id, 0u);
  EXPECT_EQ(first->start, 10.0);
  EXPECT_EQ(first->end, 11.0);
  const auto second = seg.set(12.0, "triangle", 5);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->behavior, "none");
  EXPECT_EQ(second->start, 11.0);
  EXPECT_EQ(second->end, 12.0);
  const auto third = seg.set(20.0, "triangle", 9);  // the track is lost and a new one takes over
  ASSERT_TRUE(third.has_value());
  EXPECT_EQ(third->behavior, "triangle");
  EXPECT_EQ(third->track_id, 5u);
  EXPECT_FALSE(seg.set(20.0, "none", 9).has_value()) << "same instant: relabel, no empty segment";
  const TruthSegment last = seg.finish(25.0);
  EXPECT_EQ(last.behavior, "none");
  EXPECT_EQ(last.track_id, 9u);
  EXPECT_EQ(last.start, 20.0);
  EXPECT_EQ(last.end, 25.0);
}

}  // namespace
}  // namespace augur::sim
