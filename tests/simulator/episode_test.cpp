// episode_test.cpp: episode randomisation and placement rules, checked with the test's own
// geometry.
#include "augur/sim/episode.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "constants.hpp"

namespace augur::sim {
namespace {

using test::kPi;

double point_segment(Vec2 p, Segment s) {
  const double ex = s.b.x - s.a.x, ey = s.b.y - s.a.y;
  double u = ((p.x - s.a.x) * ex + (p.y - s.a.y) * ey) / (ex * ex + ey * ey);
  u = std::fmin(1.0, std::fmax(0.0, u));
  return std::hypot(p.x - s.a.x - u * ex, p.y - s.a.y - u * ey);
}

// The generator checks points every 5 cm; between two of them the clearance (a 1-Lipschitz
// function) can be at most 2.5 cm lower, so the test samples more finely and allows that.
constexpr double kSampling = 0.025;

void expect_placed_correctly(const World& w, const EpisodeSpec& spec, const ExperimentParams& p) {
  const Vec2 obs{w.observer().x, w.observer().y};
  for (size_t i = 1; i < spec.path.waypoints.size(); ++i) {
    for (int k = 0; k <= 20; ++k) {
      const Vec2 a = spec.path.waypoints[i - 1], b = spec.path.waypoints[i];
      const Vec2 q{a.x + (b.x - a.x) * k / 20.0, a.y + (b.y - a.y) * k / 20.0};
      const double r = std::hypot(q.x - obs.x, q.y - obs.y);
      ASSERT_LE(r, p.max_range + kSampling);
      ASSERT_GE(r, p.min_range - kSampling);
      for (const auto& s : w.segments()) ASSERT_GE(point_segment(q, s), p.clearance - kSampling);
      for (const auto& c : w.circles())
        ASSERT_GE(std::hypot(q.x - c.center.x, q.y - c.center.y),
                  c.radius + p.clearance - kSampling);
    }
  }
}

// Every behavior can be placed in both shipped worlds, within range, clear of every obstacle.
TEST(EpisodeGenerator, PlacesEveryBehaviorInBothWorlds) {
  const auto lib = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  ExperimentParams p;
  for (const char* file : {"/worlds/office.json", "/worlds/cluttered.json"}) {
    const World w = World::load(std::string(AUGUR_SIM_DIR) + file);
    EpisodeGenerator gen(w, lib, p, 3);
    for (const auto& shape : lib.shapes())
      for (int k = 0; k < 3; ++k) {
        const auto spec = gen.next(shape.name);
        EXPECT_EQ(spec.behavior, shape.name);
        expect_placed_correctly(w, spec, p);
      }
  }
}

// Random episodes cover the behaviors, both directions and scales in [0.5, 1.5]; the first leg's
// direction equals the heading parameter (mirroring keeps the first edge, which lies on +x).
TEST(EpisodeGenerator, RandomisesWithinTheDocumentedRanges) {
  const auto lib = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  const World w = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  EpisodeGenerator gen(w, lib, {}, 11);
  std::set<std::string> names;
  int clockwise = 0;
  for (int k = 0; k < 60; ++k) {
    const auto s = gen.next();
    names.insert(s.behavior);
    clockwise += s.params.clockwise ? 1 : 0;
    EXPECT_GE(s.params.scale, 0.5);
    EXPECT_LE(s.params.scale, 1.5);
    const Vec2 leg = s.path.waypoints[1] - s.path.waypoints[0];
    EXPECT_NEAR(std::remainder(std::atan2(leg.y, leg.x) - s.params.heading, 2 * kPi), 0.0, 1e-9);
  }
  EXPECT_EQ(names.size(), 6u);
  EXPECT_GT(clockwise, 15);
  EXPECT_LT(clockwise, 45);
}

// The same seed gives the same episodes.
TEST(EpisodeGenerator, SameSeedSameEpisodes) {
  const auto lib = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  const World w = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  EpisodeGenerator a(w, lib, {}, 5), b(w, lib, {}, 5);
  for (int k = 0; k < 5; ++k) {
    const auto x = a.next(), y = b.next();
    EXPECT_EQ(x.behavior, y.behavior);
    EXPECT_EQ(x.params.origin.x, y.params.origin.x);
    EXPECT_EQ(x.seed, y.seed);
  }
}

// Every behavior draws from its own stream: with one seed, the rectangle's and the triangle's
// first episodes differ in heading, scale and noise seed (before, every behavior got the same
// draws), and a behavior's k-th episode is the same whatever was drawn before it.
TEST(EpisodeGenerator, EveryBehaviorHasItsOwnRandomStream) {
  const auto lib = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  const World w = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  std::set<double> headings, scales;
  std::set<std::uint64_t> seeds;
  for (const auto& shape : lib.shapes()) {
    EpisodeGenerator gen(w, lib, {}, 7);
    const auto spec = gen.next(shape.name);
    headings.insert(spec.params.heading);
    scales.insert(spec.params.scale);
    seeds.insert(spec.seed);
  }
  EXPECT_EQ(headings.size(), 6u);
  EXPECT_EQ(scales.size(), 6u);
  EXPECT_EQ(seeds.size(), 6u);

  EpisodeGenerator alone(w, lib, {}, 7), mixed(w, lib, {}, 7);
  (void)mixed.next("hourglass");
  (void)mixed.next("triangle");
  const auto a = alone.next("rectangle"), b = mixed.next("rectangle");
  EXPECT_EQ(a.params.heading, b.params.heading);
  EXPECT_EQ(a.params.origin.x, b.params.origin.x);
  EXPECT_EQ(a.seed, b.seed);
}

// With random_start_vertex the lap starts at each vertex of the polygon (the hard setting); the
// path is still a closed lap whose perimeter is the polygon's, plus the closing leg.
TEST(EpisodeGenerator, RandomStartVertexCoversEveryVertex) {
  const auto lib = BehaviorLibrary::load(AUGUR_SIM_DIR "/data/behaviors.json");
  const World w = World::load(AUGUR_SIM_DIR "/worlds/office.json");
  ExperimentParams p;
  p.random_start_vertex = true;
  EpisodeGenerator gen(w, lib, p, 9);
  std::set<std::size_t> starts;
  for (int k = 0; k < 40; ++k) {
    const auto spec = gen.next("trapezoid");
    starts.insert(spec.params.start_vertex);
    const auto& wp = spec.path.waypoints;
    ASSERT_EQ(wp.size(), 4u + 2u);
    EXPECT_NEAR(norm(wp[4] - wp[0]), 0.0, 1e-9);
    EXPECT_NEAR(spec.path.perimeter, 9.0 * spec.params.scale, 1e-3);
    expect_placed_correctly(w, spec, p);
  }
  EXPECT_EQ(starts.size(), 4u);
}

}  // namespace
}  // namespace augur::sim
