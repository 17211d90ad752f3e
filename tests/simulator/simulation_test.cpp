// simulation_test.cpp: whole episodes: vertices reached, EKF drift per lap, tracker accuracy,
// determinism.
#include "augur/sim/simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "constants.hpp"

namespace augur::sim {
namespace {

using test::kPi;

#if defined(__SANITIZE_ADDRESS__)
constexpr int kEpisodes = 2;  // ASan is ~10x slower; two episodes still exercise every path
#else
constexpr int kEpisodes = 6;
#endif

struct EpisodeRecorder : FrameSink {
  struct Row {
    double t;
    GroundTruthSample truth;
    std::vector<TrackEstimate> tracks;
  };
  std::vector<Row> rows;
  void frame(const Frame& f) override { rows.push_back({f.t, f.truth, *f.tracks}); }
};

struct Inputs {
  World world = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  BehaviorLibrary library = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
};

// The polygon vertex k of an episode, computed here from behaviors.json itself:
// mirror (cw), scale, rotate by heading, translate to origin.
Vec2 expected_vertex(const std::string& behavior, const PathParams& pp, size_t k) {
  nlohmann::json j;
  std::ifstream(AUGUR_SIM_DIR "/data/behaviors.json") >> j;
  const auto& v = j["behaviors"][behavior]["vertices"];
  const size_t n = v.size();
  double x = v[k % n][0].get<double>() - v[0][0].get<double>();
  double y = v[k % n][1].get<double>() - v[0][1].get<double>();
  if (pp.clockwise) y = -y;
  x *= pp.scale;
  y *= pp.scale;
  return {pp.origin.x + std::cos(pp.heading) * x - std::sin(pp.heading) * y,
          pp.origin.y + std::sin(pp.heading) * x + std::cos(pp.heading) * y};
}

// With exact sensors the robot physically reaches every vertex of every behavior within 5 cm
// (the follower's 3 cm tolerance plus wheel slip), is back at the start, and then drives the
// closing leg (so the closing turn can be seen) to its end point before the end pause.
TEST(Simulation, ReachesEveryVertexWithinTolerance) {
  Inputs s;
  const SimConfig config = SimConfig{}.noiseless();
  Simulation sim(s.world, config);
  EpisodeGenerator gen(s.world, s.library, config.experiment, 21);
  for (const auto& shape : s.library.shapes()) {
    const auto spec = gen.next(shape.name);
    const auto r = sim.run_episode(spec, nullptr);
    ASSERT_TRUE(r.completed) << shape.name;
    ASSERT_EQ(r.arrivals.size(), shape.vertices.size() + 1)
        << shape.name << ": every vertex, then the closing leg";
    for (const auto& a : r.arrivals) {
      Vec2 v = expected_vertex(shape.name, spec.params, a.index);
      if (a.index >
          shape.vertices
              .size()) {  // the closing leg ends 0.6 m (at most half the first leg) along it
        const Vec2 v0 = expected_vertex(shape.name, spec.params, 0),
                   v1 = expected_vertex(shape.name, spec.params, 1);
        const double along = std::min(0.6, 0.5 * std::hypot(v1.x - v0.x, v1.y - v0.y));
        const double leg = std::hypot(v1.x - v0.x, v1.y - v0.y);
        v = {v0.x + along / leg * (v1.x - v0.x), v0.y + along / leg * (v1.y - v0.y)};
      }
      EXPECT_LT(std::hypot(a.truth.x - v.x, a.truth.y - v.y), 0.05)
          << shape.name << " waypoint " << a.index;
    }
    EXPECT_GE(r.t_end - r.arrivals.back().t, config.experiment.end_pause - 0.05)
        << "the agent stands at the end";
  }
}

// With noisy encoders (wheel radius error, tick noise) and a biased, noisy gyro, the EKF's
// position error after one lap stays under 2 % of the distance driven and its heading error under
// 3 deg; the true vertices stay within that drift plus the follower tolerance.
TEST(Simulation, EkfDriftPerLapIsBounded) {
  Inputs s;
  const SimConfig config;
  Simulation sim(s.world, config);
  EpisodeGenerator gen(s.world, s.library, config.experiment, 22);
  for (int e = 0; e < kEpisodes; ++e) {
    const auto spec = gen.next();
    const auto r = sim.run_episode(spec, nullptr);
    ASSERT_TRUE(r.completed) << spec.behavior;
    const double drift =
        std::hypot(r.final_odometry.x - r.final_truth.x, r.final_odometry.y - r.final_truth.y);
    EXPECT_LT(drift, 0.02 * r.distance) << spec.behavior << " drove " << r.distance << " m";
    EXPECT_LT(std::abs(std::remainder(r.final_odometry.theta - r.final_truth.theta, 2 * kPi)),
              3.0 * kPi / 180)
        << spec.behavior;
    for (const auto& a : r.arrivals) {
      if (a.index > spec.path.waypoints.size() - 2) continue;  // the closing leg's end is no vertex
      const Vec2 v = expected_vertex(spec.behavior, spec.params, a.index);
      EXPECT_LT(std::hypot(a.truth.x - v.x, a.truth.y - v.y), 0.05 + 0.02 * r.distance)
          << spec.behavior << " vertex " << a.index;
    }
  }
}

// Out to the paper's 7.5 m, the track's position RMSE against the truth is at most 5 cm and
// its velocity RMSE at most 0.1 m/s (the agent's top speed is 0.3 m/s); the agent is tracked
// in nearly every frame, under a single track id per episode, and truth carries that id.
TEST(Simulation, TrackerRmseOutToSevenAndAHalfMetres) {
  Inputs s;
  SimConfig config;
  ASSERT_EQ(config.experiment.max_range, 7.5);
  Simulation sim(s.world, config);
  EpisodeGenerator gen(s.world, s.library, config.experiment, 23);
  double se_pos = 0, se_vel = 0;
  long n = 0, frames = 0;
  for (int e = 0; e < kEpisodes; ++e) {
    EpisodeRecorder rec;
    sim.run_episode(gen.next(), &rec);
    std::set<std::uint64_t> ids;
    for (const auto& row : rec.rows) {
      ++frames;
      ASSERT_LE(row.tracks.size(), 1u) << "t = " << row.t;
      for (const auto& tr : row.tracks) {
        ids.insert(tr.id);
        EXPECT_EQ(row.truth.agent_id, tr.id) << "truth joins the track by agent id";
        se_pos += std::pow(tr.x - row.truth.pose.x, 2) + std::pow(tr.y - row.truth.pose.y, 2);
        se_vel +=
            std::pow(tr.vx - row.truth.velocity.x, 2) + std::pow(tr.vy - row.truth.velocity.y, 2);
        ++n;
      }
    }
    EXPECT_EQ(ids.size(), 1u) << "episode " << e;
    EXPECT_GE(rec.rows.back().truth.fraction, 0.97);
  }
  EXPECT_GT(n, frames * 95 / 100);
  EXPECT_LE(std::sqrt(se_pos / n), 0.05);
  EXPECT_LE(std::sqrt(se_vel / n), 0.10);
}

// With six times the laser noise (6 cm) the tracker, configured for its laser
// (tracker_for_laser), still follows the agent under one track id per episode, within 12 cm.
TEST(Simulation, ATrackerMatchedToItsLaserKeepsTheAgentAtSixTimesTheNoise) {
  Inputs s;
  const SimConfig config = SimConfig{}.with_noise_scaled(6.0);
  Simulation sim(s.world, config);
  EpisodeGenerator gen(s.world, s.library, config.experiment, 29);
  for (int e = 0; e < 3; ++e) {
    EpisodeRecorder rec;
    sim.run_episode(gen.next(), &rec);
    std::set<std::uint64_t> ids;
    double se_pos = 0;
    long n = 0;
    for (const auto& row : rec.rows) {
      for (const auto& tr : row.tracks) {
        ids.insert(tr.id);
        se_pos += std::pow(tr.x - row.truth.pose.x, 2) + std::pow(tr.y - row.truth.pose.y, 2);
        ++n;
      }
    }
    EXPECT_EQ(ids.size(), 1u) << "episode " << e;
    EXPECT_GT(n, static_cast<long>(rec.rows.size()) * 90 / 100) << "episode " << e;
    EXPECT_LE(std::sqrt(se_pos / std::max(1L, n)), 0.12) << "episode " << e;
  }
}

// The same seed gives bit-identical tracks and truth; another seed gives different ones.
TEST(Simulation, SameSeedGivesIdenticalTracks) {
  Inputs s;
  const SimConfig config;
  const auto run = [&](std::uint64_t seed) {
    Simulation sim(s.world, config);
    EpisodeGenerator gen(s.world, s.library, config.experiment, seed);
    EpisodeRecorder rec;
    sim.run_episode(gen.next("triangle"), &rec);
    return rec.rows;
  };
  const auto a = run(31), b = run(31), c = run(32);
  ASSERT_EQ(a.size(), b.size());
  size_t tracked = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].t, b[i].t);
    ASSERT_EQ(a[i].truth.pose.x, b[i].truth.pose.x);
    ASSERT_EQ(a[i].tracks.size(), b[i].tracks.size()) << i;
    for (size_t k = 0; k < a[i].tracks.size(); ++k) {
      ASSERT_EQ(a[i].tracks[k].id, b[i].tracks[k].id);
      ASSERT_EQ(a[i].tracks[k].x, b[i].tracks[k].x);
      ASSERT_EQ(a[i].tracks[k].vy, b[i].tracks[k].vy);
      ASSERT_EQ(a[i].tracks[k].covariance, b[i].tracks[k].covariance);
      ++tracked;
    }
  }
  EXPECT_GT(tracked, a.size() / 2);
  EXPECT_FALSE(a.size() == c.size() && a.back().truth.pose.x == c.back().truth.pose.x);
}

}  // namespace
}  // namespace augur::sim
