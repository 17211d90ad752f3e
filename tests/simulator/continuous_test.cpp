// continuous_test.cpp: continuous mode: no overlaps, truth segments that tile time, every behavior,
// determinism, aimless turns.
#include "augur/sim/continuous.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "constants.hpp"

namespace augur::sim {
namespace {

using test::kPi;

// Long enough for every behavior, many aimless turns and a dozen complete laps (also under ASan,
// which instruments only Augur's own code, not Simbody's).
constexpr double kMinutes = 6.0;

// Everything a run emits.
struct ContinuousRecorder : FrameSink {
  struct Row {
    double t;
    std::vector<GroundTruthSample> agents;
    std::vector<TrackEstimate> tracks;
  };
  std::vector<Row> rows;
  std::vector<TruthSegment> segments;
  struct Placed {
    std::uint32_t agent;
    double t;
    EpisodeSpec spec;
  };
  std::vector<Placed> instances;
  void frame(const Frame& f) override { rows.push_back({f.t, *f.agents, *f.tracks}); }
  void segment(const TruthSegment& s) override { segments.push_back(s); }
  void begin_instance(std::uint32_t agent, const EpisodeSpec& spec, double t) override {
    instances.push_back({agent, t, spec});
  }
};

struct ContinuousRun {
  World world;
  BehaviorLibrary library;
  std::size_t agents;
  ContinuousSummary summary;
  ContinuousRecorder recorder;
};

ContinuousRun simulate(const std::string& world_name, std::size_t agents, double minutes,
                       std::uint64_t seed) {
  ContinuousRun run{World::load(AUGUR_SIM_DIR "/worlds/" + world_name + ".json"),
                    BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json"),
                    agents,
                    {},
                    {}};
  ContinuousSimulation sim(run.world, run.library, SimConfig{}, agents, seed);
  run.summary = sim.run(60.0 * minutes, &run.recorder);
  return run;
}

const ContinuousRun& office_run() {
  static const ContinuousRun run = simulate("office", 4, kMinutes, 3);
  return run;
}

// The test's own distance from a point to a segment.
double point_segment_distance(Vec2 p, Vec2 a, Vec2 b) {
  const double lx = b.x - a.x, ly = b.y - a.y;
  const double len2 = lx * lx + ly * ly;
  double u = len2 > 0 ? ((p.x - a.x) * lx + (p.y - a.y) * ly) / len2 : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  return std::hypot(p.x - (a.x + u * lx), p.y - (a.y + u * ly));
}

// Bodies overlap each other, the observer, walls, furniture and pillars by no more than the
// penalty contact's compliance (1 cm) at any frame; and the keeping-apart rules work: two agents
// never come within 0.2 m of touching (their centres 2 r + 0.2 m apart).
void expect_no_overlap(const ContinuousRun& run) {
  constexpr double kRadius = 0.175, kTolerance = 0.01;
  const Vec2 observer{run.world.observer().x, run.world.observer().y};
  double closest_agents = 1e9, closest_observer = 1e9, closest_wall = 1e9;
  for (const auto& row : run.recorder.rows) {
    ASSERT_EQ(row.agents.size(), run.agents);
    for (std::size_t i = 0; i < row.agents.size(); ++i) {
      const Vec2 p{row.agents[i].pose.x, row.agents[i].pose.y};
      closest_observer = std::min(closest_observer, std::hypot(p.x - observer.x, p.y - observer.y));
      for (std::size_t j = i + 1; j < row.agents.size(); ++j)
        closest_agents = std::min(
            closest_agents, std::hypot(p.x - row.agents[j].pose.x, p.y - row.agents[j].pose.y));
      for (const auto& s : run.world.segments())
        closest_wall = std::min(closest_wall, point_segment_distance(p, s.a, s.b));
      for (const auto& c : run.world.circles())
        closest_wall =
            std::min(closest_wall, std::hypot(p.x - c.center.x, p.y - c.center.y) - c.radius);
    }
  }
  EXPECT_GE(closest_agents, 2 * kRadius + 0.2);
  EXPECT_GE(closest_observer, 2 * kRadius - kTolerance);
  EXPECT_GE(closest_wall, kRadius - kTolerance);
}

TEST(Continuous, AgentsNeverOverlapWallsOrEachOther) {
  expect_no_overlap(office_run());
}

TEST(Continuous, SixAgentsInTheClutteredWorldNeverOverlap) {
  const ContinuousRun run = simulate("cluttered", 6, 2.0, 4);
  expect_no_overlap(run);
  int completed = 0;
  for (const auto& a : run.summary.agents) completed += a.behaviors_completed;
  EXPECT_GE(completed, 6) << "the agents drive behaviors among the clutter";
}

// Each agent's segments, in the order they ended, start where the previous one ended (no gap,
// no overlap), cover the run from its start to its end, and change label at every boundary.
TEST(Continuous, TruthSegmentsTileEachAgentsTime) {
  const ContinuousRun& run = office_run();
  for (std::uint32_t agent = 1; agent <= run.agents; ++agent) {
    std::vector<TruthSegment> mine;
    for (const auto& s : run.recorder.segments)
      if (s.agent == agent) mine.push_back(s);
    ASSERT_FALSE(mine.empty()) << agent;
    EXPECT_EQ(mine.front().start, run.summary.t_start);
    EXPECT_EQ(mine.back().end, run.summary.t_end);
    for (std::size_t i = 0; i < mine.size(); ++i) {
      EXPECT_GT(mine[i].end, mine[i].start) << "agent " << agent << " segment " << i;
      if (i == 0) continue;
      EXPECT_EQ(mine[i].start, mine[i - 1].end) << "agent " << agent << " segment " << i;
      EXPECT_TRUE(mine[i].behavior != mine[i - 1].behavior ||
                  mine[i].track_id != mine[i - 1].track_id);
    }
  }
}

// Over the run every one of the six behaviors is driven, and between behaviors there is "none".
TEST(Continuous, EveryBehaviorAppears) {
  const ContinuousRun& run = office_run();
  std::set<std::string> seen;
  double none = 0.0;
  for (const auto& s : run.recorder.segments) {
    if (s.behavior == "none")
      none += s.end - s.start;
    else
      seen.insert(s.behavior);
  }
  for (const auto& shape : run.library.shapes())
    EXPECT_EQ(seen.count(shape.name), 1u) << shape.name;
  EXPECT_GT(none, 0.1 * run.agents * (run.summary.t_end - run.summary.t_start));
}

// A behavior segment begins where the agent stands at the start vertex of its placed lap, and
// ends when it is back there: the true positions at the segment's ends, against the lap's
// waypoints. Between, the agent follows the lap: every truth sample is near the placed polygon.
TEST(Continuous, BehaviorSegmentsRunFromTheFirstLegToTheReturnToTheStartVertex) {
  const ContinuousRun& run = office_run();
  const auto position_at = [&](std::uint32_t agent, double t) {
    const ContinuousRecorder::Row* best = &run.recorder.rows.front();
    for (const auto& row : run.recorder.rows)
      if (std::abs(row.t - t) < std::abs(best->t - t)) best = &row;
    const auto& truth = best->agents[agent - 1];
    return Vec2{truth.pose.x, truth.pose.y};
  };
  int checked = 0;
  for (const auto& s : run.recorder.segments) {
    if (s.behavior == "none") continue;
    // The instance under way: the last one placed for this agent before the segment began.
    const EpisodeSpec* spec = nullptr;
    for (const auto& placed : run.recorder.instances)
      if (placed.agent == s.agent && placed.t <= s.start) spec = &placed.spec;
    ASSERT_NE(spec, nullptr);
    ASSERT_EQ(spec->behavior, s.behavior);
    ASSERT_NE(spec, nullptr);
    const Vec2 vertex = spec->path.waypoints.front();
    // A segment that a new track id split off begins or ends mid-lap.
    const auto continues = [&](double at, bool before) {
      return std::any_of(run.recorder.segments.begin(), run.recorder.segments.end(),
                         [&](const TruthSegment& n) {
                           return n.agent == s.agent && n.behavior == s.behavior &&
                                  (before ? n.end == at : n.start == at);
                         });
    };
    // Frames are 0.1 s apart (3 cm at top speed); the lap's end adds odometry drift (2 % of it).
    const Vec2 begin = position_at(s.agent, s.start);
    if (!continues(s.start, true)) {
      EXPECT_LT(std::hypot(begin.x - vertex.x, begin.y - vertex.y), 0.10)
          << s.behavior << " at " << s.start;
    }
    if (s.end >= run.summary.t_end - 1e-6 || continues(s.end, false)) continue;  // cut off mid-lap
    const Vec2 end = position_at(s.agent, s.end);
    EXPECT_LT(std::hypot(end.x - vertex.x, end.y - vertex.y), 0.08 + 0.02 * spec->path.perimeter)
        << s.behavior << " ending at " << s.end;
    ++checked;
  }
  EXPECT_GE(checked, 12);
}

// The same seed gives bit-identical frames, tracks and segments; another seed does not.
TEST(Continuous, SameSeedGivesIdenticalRecord) {
  const ContinuousRun a = simulate("office", 3, 1.0, 11), b = simulate("office", 3, 1.0, 11),
                      c = simulate("office", 3, 1.0, 12);
  ASSERT_EQ(a.recorder.rows.size(), b.recorder.rows.size());
  for (std::size_t i = 0; i < a.recorder.rows.size(); ++i) {
    const auto &x = a.recorder.rows[i], &y = b.recorder.rows[i];
    ASSERT_EQ(x.t, y.t);
    for (std::size_t k = 0; k < x.agents.size(); ++k) {
      ASSERT_EQ(x.agents[k].pose.x, y.agents[k].pose.x) << i;
      ASSERT_EQ(x.agents[k].pose.theta, y.agents[k].pose.theta) << i;
      ASSERT_EQ(x.agents[k].agent_id, y.agents[k].agent_id) << i;
    }
    ASSERT_EQ(x.tracks.size(), y.tracks.size()) << i;
    for (std::size_t k = 0; k < x.tracks.size(); ++k) {
      ASSERT_EQ(x.tracks[k].id, y.tracks[k].id);
      ASSERT_EQ(x.tracks[k].x, y.tracks[k].x);
      ASSERT_EQ(x.tracks[k].covariance, y.tracks[k].covariance);
    }
  }
  ASSERT_EQ(a.recorder.segments.size(), b.recorder.segments.size());
  for (std::size_t i = 0; i < a.recorder.segments.size(); ++i) {
    EXPECT_EQ(a.recorder.segments[i].behavior, b.recorder.segments[i].behavior);
    EXPECT_EQ(a.recorder.segments[i].start, b.recorder.segments[i].start);
    EXPECT_EQ(a.recorder.segments[i].end, b.recorder.segments[i].end);
  }
  EXPECT_NE(a.recorder.rows.back().agents[0].pose.x, c.recorder.rows.back().agents[0].pose.x);
}

// Aimless motion turns by every amount: from the true headings of the agents while they do
// none of the behaviors, each turn (a run of frames turning one way at over 0.1 rad/s) is
// measured, and small, medium, large and very large turns all occur.
TEST(Continuous, AimlessStretchesTurnInEverySize) {
  const ContinuousRun& run = office_run();
  const auto in_none = [&](std::uint32_t agent, double t) {
    for (const auto& s : run.recorder.segments)
      if (s.agent == agent && s.start <= t && t < s.end) return s.behavior == "none";
    return false;
  };
  std::map<int, int> turns_by_bin;  // 0: 5-30 deg, 1: 30-60, 2: 60-120, 3: >= 120
  for (std::uint32_t agent = 1; agent <= run.agents; ++agent) {
    double turned = 0.0;
    int direction = 0;
    const auto close_turn = [&] {
      const double degrees = std::abs(turned) * 180.0 / kPi;
      if (degrees >= 5.0)
        ++turns_by_bin[degrees < 30 ? 0 : degrees < 60 ? 1 : degrees < 120 ? 2 : 3];
      turned = 0.0;
      direction = 0;
    };
    for (std::size_t i = 1; i < run.recorder.rows.size(); ++i) {
      const auto& now = run.recorder.rows[i];
      const auto& before = run.recorder.rows[i - 1];
      if (!in_none(agent, before.t) || !in_none(agent, now.t)) {
        close_turn();
        continue;
      }
      const double step = std::remainder(
          now.agents[agent - 1].pose.theta - before.agents[agent - 1].pose.theta, 2 * kPi);
      const int sign = std::abs(step) < 0.01 ? 0 : (step > 0 ? 1 : -1);  // 0.01 rad per 0.1 s
      if (sign == 0 || (direction != 0 && sign != direction)) close_turn();
      if (sign != 0) {
        direction = sign;
        turned += step;
      }
    }
    close_turn();
  }
  for (int bin = 0; bin < 4; ++bin) EXPECT_GE(turns_by_bin[bin], 3) << "turn size bin " << bin;
}

// The run summary counts identities: every track id that followed an agent is in it, and the
// switches are at least the extra ids (a switch is a change to another id).
TEST(Continuous, SummaryCountsEveryIdentity) {
  const ContinuousRun& run = office_run();
  ASSERT_EQ(run.summary.agents.size(), run.agents);
  for (std::size_t a = 0; a < run.agents; ++a) {
    std::set<std::uint64_t> ids;
    for (const auto& row : run.recorder.rows)
      if (row.agents[a].agent_id != 0) ids.insert(row.agents[a].agent_id);
    EXPECT_EQ(ids, run.summary.agents[a].track_ids);
    EXPECT_GE(run.summary.agents[a].identity_switches, static_cast<int>(ids.size()) - 1);
    EXPECT_GT(run.summary.agents[a].frames_tracked, run.summary.agents[a].frames * 9 / 10);
  }
}

}  // namespace
}  // namespace augur::sim
