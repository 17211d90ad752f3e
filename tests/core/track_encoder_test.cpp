// track_encoder_test.cpp: the heading-change encoder on synthetic tracks (clean, noisy, stops, drift).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/core/feature_encoder.hpp"

namespace {

constexpr double kPi = 3.14159265358979323846;
double deg(double degrees) { return degrees * kPi / 180.0; }

/// The six polygons of simulator/data/behaviors.json (vertices at scale 1, counter-clockwise
/// where simple) with their documented signed turns, copied here so the expected symbols do
/// not come from the encoder.
struct Polygon {
  std::string name;
  std::vector<std::pair<double, double>> vertices;
  std::vector<double> turns_deg;  // at vertices 1..n-1, then back at vertex 0
};

std::vector<Polygon> paper_polygons() {
  return {
      {"rectangle", {{0, 0}, {3, 0}, {3, 1.5}, {0, 1.5}}, {90, 90, 90, 90}},
      {"triangle", {{0, 0}, {3, 0}, {1.5, 2.5981}}, {120, 120, 120}},
      {"trapezoid", {{0, 0}, {3.5, 0}, {2.5, 1.7321}, {1.0, 1.7321}}, {120, 60, 60, 120}},
      {"convex_box", {{0, 0}, {2.5, 0}, {2.5, 1.5}, {1.25, 2.2217}, {0, 1.5}}, {90, 60, 60, 60, 90}},
      {"concave_box",
       {{0, 0}, {3, 0}, {3, 2}, {2, 2}, {2, 1}, {1, 1}, {1, 2}, {0, 2}},
       {90, 90, 90, -90, -90, 90, 90, 90}},
      {"hourglass", {{0, 0}, {2.0, 0}, {0, 3.4641}, {2.0, 3.4641}}, {120, -120, -120, 120}},
  };
}

/// The symbol each of the behaviors' turns must map to with the default 30° bins
/// (round(turn / 30) mod 12), written out by hand.
int expected_symbol(double turn_deg) {
  const int rounded = static_cast<int>(std::lround(turn_deg));
  switch (rounded) {
    case 60: return 2;
    case 90: return 3;
    case 120: return 4;
    case -60: return 10;
    case -90: return 9;
    case -120: return 8;
    default: ADD_FAILURE() << "no expected symbol for a turn of " << turn_deg; return -1;
  }
}

/// How the synthetic agent moves and how its track is corrupted.
struct Motion {
  double speed = 0.5;             // m/s on the legs
  double corner_speed = 0.2;      // m/s while turning at a corner
  double turn_rate_deg = 120.0;   // deg/s at the corners
  double sample_period = 0.05;    // s between track samples (20 Hz)
  double velocity_noise = 0.0;    // m/s, Gaussian on vx and vy (Kalman-filter noise)
  double wobble_deg = 0.0;        // deg, amplitude of a damped heading oscillation after corners
  double wobble_hz = 1.5;
  double wobble_decay_s = 1.0;
  double sample_jitter = 0.0;     // fraction of sample_period added at random (irregular sampling)
};

/// Builds a track: a sequence of (turn, then straight leg) moves sampled at Motion's rate.
class TrackBuilder {
 public:
  TrackBuilder(Motion motion, double initial_heading, std::uint64_t seed)
      : motion_(motion), heading_(initial_heading), rng_(seed) {}

  /// Drive straight at `speed` for `duration` seconds.
  void straight(double duration, double speed) {
    const double end = time_ + duration;
    while (next_sample_ < end) emit(heading_ + wobble(next_sample_), speed);
    time_ = end;
  }
  void straight(double duration) { straight(duration, motion_.speed); }

  /// Turn by `turn` radians at the corner turn rate, moving at the corner speed.
  void turn(double turn) {
    const double duration = std::abs(turn) / deg(motion_.turn_rate_deg);
    const double start = time_;
    const double start_heading = heading_;
    const double end = start + duration;
    while (next_sample_ < end) {
      const double progress = (next_sample_ - start) / duration;
      emit(start_heading + turn * progress, motion_.corner_speed);
    }
    heading_ = start_heading + turn;
    time_ = end;
    last_corner_end_ = end;
  }

  /// Stand still (true speed 0, the track still reports noise) for `duration` seconds.
  void stand(double duration) { straight(duration, 0.0); }

  /// A heading that drifts at `rate` rad/s for `duration` seconds.
  void drift(double duration, double rate) {
    const double end = time_ + duration;
    const double start = time_;
    const double start_heading = heading_;
    while (next_sample_ < end) {
      emit(start_heading + rate * (next_sample_ - start) + wobble(next_sample_), motion_.speed);
    }
    heading_ = start_heading + rate * duration;
    time_ = end;
  }

  /// Speed rises linearly from 0 to `speed` over `duration` (a slow start).
  void accelerate(double duration, double speed) {
    const double start = time_;
    const double end = start + duration;
    while (next_sample_ < end) emit(heading_, speed * (next_sample_ - start) / duration);
    time_ = end;
  }

  std::vector<augur::TrackSample> samples() const { return samples_; }

 private:
  double wobble(double t) const {
    if (motion_.wobble_deg == 0.0 || last_corner_end_ < 0.0) return 0.0;
    const double since = t - last_corner_end_;
    return deg(motion_.wobble_deg) * std::exp(-since / motion_.wobble_decay_s) *
           std::sin(2.0 * kPi * motion_.wobble_hz * since);
  }

  void emit(double heading, double speed) {
    double vx = speed * std::cos(heading);
    double vy = speed * std::sin(heading);
    const double true_vx = vx, true_vy = vy;
    if (motion_.velocity_noise > 0.0) {
      std::normal_distribution<double> noise(0.0, motion_.velocity_noise);
      vx += noise(rng_);
      vy += noise(rng_);
    }
    samples_.push_back({next_sample_, x_, y_, vx, vy});
    double step = motion_.sample_period;
    if (motion_.sample_jitter > 0.0) {
      std::uniform_real_distribution<double> jitter(0.0, motion_.sample_jitter);
      step *= 1.0 + jitter(rng_);
    }
    next_sample_ += step;
    x_ += true_vx * step;  // the true path, so leg lengths are exact
    y_ += true_vy * step;
  }

  Motion motion_;
  double heading_;
  double time_ = 0.0;
  double next_sample_ = 0.0;
  double x_ = 0.0, y_ = 0.0;
  double last_corner_end_ = -1.0;
  std::mt19937_64 rng_;
  std::vector<augur::TrackSample> samples_;
};

/// Drives `polygon` once around (scaled, rotated, optionally mirrored) and then along its first
/// leg again, so every vertex including the closing one is turned once.
std::vector<augur::TrackSample> drive_polygon(const Polygon& polygon, double scale,
                                              double rotation, bool clockwise,
                                              const Motion& motion, std::uint64_t seed) {
  const auto& v = polygon.vertices;
  const std::size_t n = v.size();
  auto leg_heading = [&](std::size_t i) {
    const auto& a = v[i % n];
    const auto& b = v[(i + 1) % n];
    const double h = std::atan2(b.second - a.second, b.first - a.first);
    return (clockwise ? -h : h) + rotation;  // mirroring about x negates every heading
  };
  auto leg_length = [&](std::size_t i) {
    const auto& a = v[i % n];
    const auto& b = v[(i + 1) % n];
    return scale * std::hypot(b.first - a.first, b.second - a.second);
  };
  TrackBuilder builder(motion, leg_heading(0), seed);
  for (std::size_t i = 0; i <= n; ++i) {
    if (i > 0) {
      const double turn = std::remainder(leg_heading(i) - leg_heading(i - 1), 2.0 * kPi);
      builder.turn(turn);
    }
    builder.straight(leg_length(i) / motion.speed);
  }
  return builder.samples();
}

std::vector<int> encode(const std::vector<augur::TrackSample>& samples,
                        const augur::TrackEncoderParams& params = {}) {
  augur::TrackEncoder encoder(params);
  std::vector<int> symbols;
  for (const auto& sample : samples) {
    if (auto symbol = encoder.observe(sample)) symbols.push_back(*symbol);
  }
  return symbols;
}

std::vector<int> expected_symbols(const Polygon& polygon, bool clockwise) {
  std::vector<int> symbols;
  for (double turn : polygon.turns_deg) symbols.push_back(expected_symbol(clockwise ? -turn : turn));
  return symbols;
}

// The geometry copied above agrees with the documented turns (guards the test's own data).
TEST(TrackEncoder, PolygonDataMatchesDocumentedTurns) {
  for (const auto& polygon : paper_polygons()) {
    const std::size_t n = polygon.vertices.size();
    ASSERT_EQ(polygon.turns_deg.size(), n) << polygon.name;
    for (std::size_t i = 1; i <= n; ++i) {
      const auto& a = polygon.vertices[(i - 1) % n];
      const auto& b = polygon.vertices[i % n];
      const auto& c = polygon.vertices[(i + 1) % n];
      const double turn = std::remainder(std::atan2(c.second - b.second, c.first - b.first) -
                                             std::atan2(b.second - a.second, b.first - a.first),
                                         2.0 * kPi);
      EXPECT_NEAR(turn * 180.0 / kPi, polygon.turns_deg[i - 1], 0.05) << polygon.name << " " << i;
    }
  }
}

// The default parameters give M = 12 symbols; other bin widths give 360 / width.
TEST(TrackEncoder, AlphabetSizeIsBinsPerCircle) {
  EXPECT_EQ(augur::TrackEncoder(augur::TrackEncoderParams{}).alphabet_size(), 12);
  augur::TrackEncoderParams params;
  params.bin_width_deg = 45.0;
  EXPECT_EQ(augur::TrackEncoder(params).alphabet_size(), 8);
}

// Bin widths that do not divide the circle are rejected at construction.
TEST(TrackEncoder, RejectsBinWidthThatDoesNotDivideTheCircle) {
  augur::TrackEncoderParams params;
  params.bin_width_deg = 35.0;
  EXPECT_THROW(augur::TrackEncoder{params}, std::invalid_argument);
}

// Every clean polygon, at three scales, four headings and both directions, emits exactly one
// symbol per corner, and each symbol is the documented turn's bin.
TEST(TrackEncoder, CleanPolygonsEmitOneSymbolPerCorner) {
  const Motion motion;
  for (const auto& polygon : paper_polygons()) {
    for (double scale : {0.5, 1.0, 1.5}) {
      for (double rotation_deg : {0.0, 37.0, 200.0, 315.0}) {
        for (bool clockwise : {false, true}) {
          const auto samples = drive_polygon(polygon, scale, deg(rotation_deg), clockwise, motion, 1);
          EXPECT_EQ(encode(samples), expected_symbols(polygon, clockwise))
              << polygon.name << " scale " << scale << " rotation " << rotation_deg
              << (clockwise ? " clockwise" : " counter-clockwise");
        }
      }
    }
  }
}

// With Kalman-like velocity noise, PID-like overshoot after corners and irregular sampling,
// random episodes (the paper's randomisation) still give exactly the documented symbols.
TEST(TrackEncoder, NoisyPolygonsEmitTheDocumentedSymbols) {
  Motion motion;
  motion.velocity_noise = 0.02;  // ~2.3° of heading noise at 0.5 m/s
  motion.wobble_deg = 6.0;
  motion.sample_jitter = 0.5;
  std::mt19937_64 rng(20240501);
  std::uniform_real_distribution<double> scale(0.5, 1.5);
  std::uniform_real_distribution<double> rotation(0.0, 2.0 * kPi);
  std::bernoulli_distribution clockwise(0.5);
  for (const auto& polygon : paper_polygons()) {
    for (int episode = 0; episode < 25; ++episode) {
      const double s = scale(rng);
      const double r = rotation(rng);
      const bool cw = clockwise(rng);
      const auto samples = drive_polygon(polygon, s, r, cw, motion, rng());
      EXPECT_EQ(encode(samples), expected_symbols(polygon, cw))
          << polygon.name << " episode " << episode << " scale " << s << " rotation " << r;
    }
  }
}

// Stopping and restarting in the same direction emits nothing; restarting after a turn in
// place emits that turn's symbol once the new heading settles.
TEST(TrackEncoder, StopsAndStartsEmitOnlyRealTurns) {
  Motion motion;
  motion.velocity_noise = 0.01;
  TrackBuilder same_direction(motion, deg(30), 7);
  same_direction.straight(2.0);
  same_direction.stand(3.0);
  same_direction.accelerate(1.0, 0.5);
  same_direction.straight(2.0);
  EXPECT_TRUE(encode(same_direction.samples()).empty());

  TrackBuilder turned_in_place(motion, deg(30), 8);
  turned_in_place.straight(2.0);
  turned_in_place.stand(1.0);
  turned_in_place.turn(deg(-90));  // corner speed 0.2 m/s: still above min_speed
  turned_in_place.stand(1.0);
  turned_in_place.accelerate(1.0, 0.5);
  turned_in_place.straight(2.0);
  EXPECT_EQ(encode(turned_in_place.samples()), std::vector<int>{9});
}

// A slow start, in which the heading of a nearly still agent is pure noise, emits nothing.
TEST(TrackEncoder, SlowStartEmitsNothing) {
  Motion motion;
  motion.velocity_noise = 0.03;
  TrackBuilder builder(motion, deg(100), 9);
  builder.stand(5.0);
  builder.accelerate(4.0, 0.5);
  builder.straight(3.0);
  EXPECT_TRUE(encode(builder.samples()).empty());
}

// A slow drift of the heading (5°/s for a minute: 300° in all) never emits.
TEST(TrackEncoder, SlowDriftEmitsNothing) {
  Motion motion;
  motion.velocity_noise = 0.01;
  for (double rate_deg : {2.0, 5.0, -5.0, 10.0}) {
    TrackBuilder builder(motion, deg(10), 11);
    builder.straight(2.0);
    builder.drift(60.0, deg(rate_deg));
    EXPECT_TRUE(encode(builder.samples()).empty()) << rate_deg << " deg/s";
  }
}

// PID wobble of ±5° around a straight line, sustained for a minute, emits nothing.
TEST(TrackEncoder, SustainedWobbleEmitsNothing) {
  Motion motion;
  motion.wobble_deg = 5.0;
  motion.wobble_decay_s = 1e9;  // no decay
  motion.velocity_noise = 0.01;
  TrackBuilder builder(motion, deg(-45), 13);
  builder.straight(1.0);
  builder.turn(0.0);  // starts the wobble clock
  builder.straight(60.0);
  EXPECT_TRUE(encode(builder.samples()).empty());
}

// Turns map to round(turn / 30) mod 12 near the bin edges (within the encoder's ~1° precision); turns below min_turn_deg emit nothing.
TEST(TrackEncoder, TurnsMapToNearestBin) {
  const Motion motion;
  const std::vector<std::pair<double, int>> cases = {
      {40.0, 1}, {50.0, 2}, {-40.0, 11}, {-50.0, 10}, {175.0, 6}, {-170.0, 6}, {33.0, 1}};
  for (const auto& [turn_deg, symbol] : cases) {
    TrackBuilder builder(motion, deg(75), 17);
    builder.straight(1.0);
    builder.turn(deg(turn_deg));
    builder.straight(1.0);
    EXPECT_EQ(encode(builder.samples()), std::vector<int>{symbol}) << turn_deg;
  }
  for (double small_turn : {10.0, -20.0, 28.0}) {
    TrackBuilder builder(motion, deg(75), 19);
    builder.straight(1.0);
    builder.turn(deg(small_turn));
    builder.straight(1.0);
    EXPECT_TRUE(encode(builder.samples()).empty()) << small_turn;
  }
}

// reset() forgets the reference heading: the first settled heading after it emits nothing.
TEST(TrackEncoder, ResetForgetsTheReferenceHeading) {
  const Motion motion;
  TrackBuilder first(motion, deg(0), 23);
  first.straight(1.0);
  TrackBuilder second(motion, deg(90), 29);
  second.straight(1.0);
  augur::TrackEncoder encoder(augur::TrackEncoderParams{});
  for (const auto& sample : first.samples()) EXPECT_FALSE(encoder.observe(sample).has_value());
  encoder.reset();
  for (auto sample : second.samples()) {
    sample.t += 10.0;
    EXPECT_FALSE(encoder.observe(sample).has_value());
  }
}

// A coarser quantisation (45° bins, M = 8) still separates the behaviors' turns where it can.
TEST(TrackEncoder, CoarserBinsQuantiseTurns) {
  augur::TrackEncoderParams params;
  params.bin_width_deg = 45.0;
  const Motion motion;
  TrackBuilder builder(motion, deg(10), 31);
  builder.straight(1.0);
  builder.turn(deg(90));
  builder.straight(1.0);
  builder.turn(deg(-135));
  builder.straight(1.0);
  EXPECT_EQ(encode(builder.samples(), params), (std::vector<int>{2, 5}));
}


// ---- The end of a behavior: the "stopped" symbol ------------------------------------------

augur::TrackEncoderParams with_stop(double stop_time = 3.0) {
  augur::TrackEncoderParams params;
  params.stop_time = stop_time;
  return params;
}

// A lap with its closing turn, then a stand longer than stop_time, ends with "stopped" (the
// last symbol, 12 with 30° bins), and the alphabet grows by one.
TEST(TrackEncoder, StandingStillAfterABehaviorEmitsStopped) {
  const auto params = with_stop();
  EXPECT_EQ(augur::TrackEncoder(params).alphabet_size(), 13);
  for (const auto& polygon : paper_polygons()) {
    Motion motion;
    auto samples = drive_polygon(polygon, 1.0, 0.3, false, motion, 5);
    TrackBuilder tail(motion, 0.0, 6);
    tail.stand(3.5);
    const double t0 = samples.back().t + motion.sample_period;
    for (auto s : tail.samples()) {
      s.t += t0;
      samples.push_back(s);
    }
    auto expected = expected_symbols(polygon, false);
    expected.push_back(12);
    EXPECT_EQ(encode(samples, params), expected) << polygon.name;
  }
}

// Stops shorter than stop_time (a corner turned in place) emit nothing; a stop before any
// motion emits nothing; after "stopped" the next motion starts afresh (its first settled
// heading is a reference, not a turn).
TEST(TrackEncoder, ShortStopsAndStopsBeforeMotionEmitNothing) {
  Motion motion;
  TrackBuilder builder(motion, 0.0, 9);
  builder.stand(5.0);         // standing before moving: nothing to end
  builder.straight(3.0);
  builder.stand(2.5);         // shorter than 3 s
  builder.turn(deg(90));
  builder.straight(3.0);      // turn: 3
  builder.stand(4.0);         // stopped: 12
  builder.turn(deg(90));
  builder.straight(3.0);      // a new episode: reference only
  builder.turn(deg(-90));
  builder.straight(3.0);      // turn: 9
  EXPECT_EQ(encode(builder.samples(), with_stop()), (std::vector<int>{3, 12, 9}));
  // Without a stop_time the same track never says "stopped".
  EXPECT_EQ(encode(builder.samples()), (std::vector<int>{3, 3, 9}));
}

// reset() also forgets a sample held back as a possible outlier: before the fix it seeded the
// next episode's first candidate with its old time stamp, so a first leg shorter than
// settle_time settled at once and the next corner emitted a turn.
TEST(TrackEncoder, ResetForgetsAHeldBackOutlier) {
  augur::TrackEncoder encoder(augur::TrackEncoderParams{});
  double t = 0.0;
  auto feed = [&](double heading, double duration) {
    std::vector<int> out;
    for (const double end = t + duration; t < end; t += 0.05) {
      if (auto s = encoder.observe({t, 0.0, 0.0, 0.5 * std::cos(heading), 0.5 * std::sin(heading)})) out.push_back(*s);
    }
    return out;
  };
  EXPECT_TRUE(feed(0.0, 2.0).empty());
  EXPECT_TRUE(feed(deg(90), 0.05).empty());  // one sample outside the band: held back
  encoder.reset();
  t += 10.0;
  EXPECT_TRUE(feed(deg(92), 0.3).empty());   // shorter than settle_time: never settles
  EXPECT_TRUE(feed(deg(182), 2.0).empty()) << "the first settled heading of an episode is no turn";
}

// ---- turn_leg_ratio ---------------------------------------------------------------------

/// The turn_leg_ratio symbol, written out by hand for edges {0.56, 0.8, 1.2, 1.83}: R = 6,
/// symbol = turn_bin * 6 + ratio_bin, ratio_bin 0 for the first turn.
int expected_ratio_symbol(double turn_deg, double ratio) {
  const int turn_bin = expected_symbol(turn_deg);
  int ratio_bin = 0;
  if (ratio > 0.0) ratio_bin = ratio < 0.56 ? 1 : ratio < 0.8 ? 2 : ratio < 1.2 ? 3 : ratio < 1.83 ? 4 : 5;
  return turn_bin * 6 + ratio_bin;
}

augur::TrackEncoderParams leg_ratio_params() {
  augur::TrackEncoderParams params = with_stop();
  params.leg_ratio_edges = {0.56, 0.8, 1.2, 1.83};
  return params;
}

/// Length of leg i (from vertex i to i + 1, closing back to 0) at scale 1.
double leg_length(const Polygon& polygon, std::size_t i) {
  const auto& v = polygon.vertices;
  const auto& a = v[i % v.size()];
  const auto& b = v[(i + 1) % v.size()];
  return std::hypot(b.first - a.first, b.second - a.second);
}

/// Drives `polygon` at scales 0.5-1.5 and three rotations, turning in place at its corners as
/// the simulated robot does, and expects the same symbols each time.
void expect_symbols_at_every_scale_and_rotation(const Polygon& polygon, bool clockwise,
                                                const augur::TrackEncoderParams& params,
                                                const std::vector<int>& expected) {
  Motion in_place;
  in_place.corner_speed = 0.0;
  for (const double scale : {0.5, 1.0, 1.5}) {
    for (const double rotation : {0.0, 2.0, 4.5}) {
      EXPECT_EQ(encode(drive_polygon(polygon, scale, rotation, clockwise, in_place, 3), params),
                expected)
          << polygon.name << " scale " << scale << " rotation " << rotation
          << (clockwise ? " cw" : " ccw");
    }
  }
}

// Every polygon, at several scales, rotations and both directions, gives the same symbols: the
// turn and the ratio of each leg to the one before, from the polygon's own geometry. The agent
// turns in place at corners, as the simulated robot does.
TEST(TurnLegRatioEncoder, SymbolsAreInvariantToHeadingScaleAndDirection) {
  const auto params = leg_ratio_params();
  EXPECT_EQ(augur::TrackEncoder(params).alphabet_size(), 12 * 6 + 1);
  for (const auto& polygon : paper_polygons()) {
    const std::size_t n = polygon.vertices.size();
    const auto length = [&](std::size_t i) { return leg_length(polygon, i); };
    for (const bool clockwise : {false, true}) {
      std::vector<int> expected;
      for (std::size_t k = 0; k < n; ++k) {
        const double turn = clockwise ? -polygon.turns_deg[k] : polygon.turns_deg[k];
        expected.push_back(expected_ratio_symbol(turn, k == 0 ? 0.0 : length(k) / length(k - 1)));
      }
      expect_symbols_at_every_scale_and_rotation(polygon, clockwise, params, expected);
    }
  }
}

// last_turn() reports what each turn symbol measured before binning: the polygon's own turn and
// the ratio of the leg it ends to the one before (0 on the first turn), to a few percent.
TEST(TurnLegRatioEncoder, LastTurnReportsTheMeasuredTurnAndLegRatio) {
  Motion in_place;
  in_place.corner_speed = 0.0;
  for (const auto& polygon : paper_polygons()) {
    const std::size_t n = polygon.vertices.size();
    augur::TrackEncoder encoder(leg_ratio_params());
    std::size_t k = 0;
    for (const auto& sample : drive_polygon(polygon, 1.2, 0.7, false, in_place, 3)) {
      const auto symbol = encoder.observe(sample);
      if (!symbol || !leg_ratio_params().is_turn_symbol(*symbol)) continue;
      ASSERT_LT(k, n) << polygon.name;
      EXPECT_NEAR(encoder.last_turn().turn_deg, polygon.turns_deg[k], 3.0) << polygon.name << " turn " << k;
      if (k == 0) {
        EXPECT_EQ(encoder.last_turn().leg_ratio, 0.0) << polygon.name;
      } else {
        const double ratio = leg_length(polygon, k) / leg_length(polygon, k - 1);
        EXPECT_NEAR(encoder.last_turn().leg_ratio, ratio, 0.05 * ratio) << polygon.name << " turn " << k;
      }
      ++k;
    }
    EXPECT_EQ(k, n) << polygon.name;
  }
}

// With leg_progress_edges {1.2}, a leg more than 1.2 times as long as the one before is
// announced while it is driven (symbol 72, before the turn that ends it), in every polygon at
// every scale, rotation and direction; legs up to 1.2 times the last announce nothing.
TEST(TurnLegRatioEncoder, LegProgressIsAnnouncedBeforeTheLegEnds) {
  auto params = leg_ratio_params();
  params.leg_progress_edges = {1.2};
  constexpr int kLongerThanTheLast = 12 * 6;
  EXPECT_EQ(augur::TrackEncoder(params).alphabet_size(), 12 * 6 + 1 + 1);
  EXPECT_EQ(params.stop_symbol(), 12 * 6 + 1);
  EXPECT_TRUE(params.is_progress_symbol(kLongerThanTheLast));
  EXPECT_FALSE(params.is_progress_symbol(params.stop_symbol()));
  int announced = 0;
  for (const auto& polygon : paper_polygons()) {
    const std::size_t n = polygon.vertices.size();
    const auto length = [&](std::size_t i) { return leg_length(polygon, i); };
    for (const bool clockwise : {false, true}) {
      // Legs 0 .. n-1, each ended by its turn, then leg 0 again (drive_polygon's closing leg).
      std::vector<int> expected;
      for (std::size_t k = 0; k <= n; ++k) {
        if (k > 0 && length(k) / length(k - 1) > 1.2) expected.push_back(kLongerThanTheLast);
        if (k == n) break;
        const double turn = clockwise ? -polygon.turns_deg[k] : polygon.turns_deg[k];
        expected.push_back(expected_ratio_symbol(turn, k == 0 ? 0.0 : length(k) / length(k - 1)));
      }
      announced +=
          static_cast<int>(std::count(expected.begin(), expected.end(), kLongerThanTheLast));
      expect_symbols_at_every_scale_and_rotation(polygon, clockwise, params, expected);
    }
  }
  EXPECT_GT(announced, 0) << "the polygons have legs longer than 1.2 times the last";
}

// A reset forgets the leg being measured: no progress symbol against the last episode's leg.
TEST(TurnLegRatioEncoder, ResetForgetsTheLegBeingMeasured) {
  auto params = leg_ratio_params();
  params.leg_progress_edges = {1.2};
  // A 1 m leg, a 90° turn and 0.5 m of the next leg, then (after a reset or not) 2 m more.
  const auto symbols_of_the_last_2_m = [&](bool reset) {
    augur::TrackEncoder encoder(params);
    double t = 0.0, x = 0.0, y = 0.0;
    std::vector<int> symbols;
    const auto drive = [&](double heading, double seconds) {
      symbols.clear();
      for (const double end = t + seconds; t < end; t += 0.1) {
        const double vx = 0.5 * std::cos(heading), vy = 0.5 * std::sin(heading);
        if (auto s = encoder.observe({t, x, y, vx, vy})) symbols.push_back(*s);
        x += 0.1 * vx;
        y += 0.1 * vy;
      }
    };
    drive(0.0, 2.0);
    drive(deg(90), 1.0);
    EXPECT_EQ(symbols, std::vector<int>{expected_ratio_symbol(90, 0.0)});
    if (reset) encoder.reset();
    drive(deg(90), 4.0);
    return symbols;
  };
  EXPECT_EQ(symbols_of_the_last_2_m(false), std::vector<int>{12 * 6}) << "2.5 m after a 1 m leg";
  EXPECT_TRUE(symbols_of_the_last_2_m(true).empty()) << "after a reset there is no leg before";
}

// The encoder spec round-trips through JSON and rejects bad edges with the JSON path.
TEST(TurnLegRatioEncoder, SpecParsesAndRejectsBadEdges) {
  const auto spec = augur::parse_encoder_spec(
      nlohmann::json::parse(R"({"name": "turn_leg_ratio", "stop_time": 3, "leg_ratio_edges": [0.56, 0.8, 1.2, 1.83]})"));
  EXPECT_TRUE(spec.tracks_based());
  EXPECT_EQ(spec.alphabet_size(), 73);
  EXPECT_EQ(spec.observation_channel(), "turn_leg_ratio");
  EXPECT_EQ(augur::parse_encoder_spec(spec.to_json()).key(), spec.key());
  const auto error_of = [](const char* text) {
    try {
      augur::parse_encoder_spec(nlohmann::json::parse(text));
    } catch (const augur::Error& e) {
      return std::string(e.location()) + " " + e.id();
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of(R"({"name": "turn_leg_ratio", "leg_ratio_edges": [1.0, 0.5]})"),
            "/encoder/leg_ratio_edges/1 augur.model.301");
  EXPECT_EQ(error_of(R"({"name": "turn_leg_ratio", "leg_ratio_edges": [-1]})"), "/encoder/leg_ratio_edges/0 augur.model.301");
  EXPECT_EQ(error_of(R"({"name": "turn_leg_ratio"})"), "/encoder/leg_ratio_edges augur.model.101");
  EXPECT_EQ(error_of(R"({"name": "heading_change", "leg_ratio_edges": [1]})"), "/encoder/leg_ratio_edges augur.model.103");
  EXPECT_EQ(error_of(R"({"name": "heading_change", "stop_time": -1})"), "/encoder/stop_time augur.model.301");
  EXPECT_EQ(
      error_of(
          R"({"name": "turn_leg_ratio", "leg_ratio_edges": [1], "leg_progress_edges": [1.5, 1.2]})"),
      "/encoder/leg_progress_edges/1 augur.model.301");
  EXPECT_EQ(
      error_of(R"({"name": "turn_leg_ratio", "leg_ratio_edges": [1], "leg_progress_edges": []})"),
      "/encoder/leg_progress_edges augur.model.301");
  EXPECT_EQ(error_of(R"({"name": "heading_change", "leg_progress_edges": [1.2]})"),
            "/encoder/leg_progress_edges augur.model.103");
  const auto with_progress = augur::parse_encoder_spec(nlohmann::json::parse(
      R"({"name": "turn_leg_ratio", "stop_time": 3, "leg_ratio_edges": [0.56, 0.8, 1.2, 1.83], "leg_progress_edges": [1.2]})"));
  EXPECT_EQ(with_progress.alphabet_size(), 74);
  EXPECT_EQ(with_progress.track.stop_symbol(), 73);
  EXPECT_EQ(augur::parse_encoder_spec(with_progress.to_json()).key(), with_progress.key());
  EXPECT_NE(with_progress.key(), spec.key()) << "different encoders form different recogniser sets";
}

}  // namespace

namespace {

augur::EncoderSpec feature_spec(const std::vector<std::string>& features) {
  return augur::parse_encoder_spec({{"name", "track_features"}, {"features", features}});
}

// The feature encoder emits one vector per corner, at the same events as the symbol encoders,
// holding each corner's unbinned turn, log leg ratio (0 first), leg length and duration, in the
// order the spec lists them; mirrored, every turn changes sign and nothing else does.
TEST(FeatureEncoder, MeasuresEveryCornerOfEveryPolygon) {
  Motion in_place;
  in_place.corner_speed = 0.0;
  const auto spec = feature_spec({"leg_length_m", "turn_deg", "log_leg_ratio", "leg_duration_s"});
  for (const auto& polygon : paper_polygons()) {
    for (bool clockwise : {false, true}) {
      const std::size_t n = polygon.vertices.size();
      augur::FeatureEncoder encoder(spec);
      std::size_t k = 0;
      for (const auto& sample : drive_polygon(polygon, 1.2, 0.7, clockwise, in_place, 3)) {
        const auto features = encoder.observe(sample);
        if (!features) continue;
        ASSERT_LT(k, n) << polygon.name;
        ASSERT_EQ(features->size(), 4);
        const double leg = 1.2 * leg_length(polygon, k);
        const double sign = clockwise ? -1.0 : 1.0;
        EXPECT_NEAR((*features)(0), leg, 0.05 * leg) << polygon.name << " turn " << k;
        EXPECT_NEAR((*features)(1), sign * polygon.turns_deg[k], 3.0) << polygon.name << " turn " << k;
        const double log_ratio = k == 0 ? 0.0 : std::log(leg_length(polygon, k) / leg_length(polygon, k - 1));
        EXPECT_NEAR((*features)(2), log_ratio, 0.05) << polygon.name << " turn " << k;
        EXPECT_NEAR((*features)(3), leg / in_place.speed, 0.1 * leg / in_place.speed + 0.6)
            << polygon.name << " turn " << k;
        ++k;
      }
      EXPECT_EQ(k, n) << polygon.name;
    }
  }
  EXPECT_EQ(spec.mirror_feature_signs(), (std::vector<double>{1.0, -1.0, 1.0, 1.0}));
  EXPECT_EQ(spec.alphabet_size(), 0);
  EXPECT_EQ(spec.feature_dimensions(), 4);
}

TEST(FeatureEncoder, SpecRoundTripsAndRejectsBadFeatures) {
  const auto spec = feature_spec({"turn_deg", "log_leg_ratio"});
  EXPECT_EQ(augur::parse_encoder_spec(spec.to_json()).key(), spec.key());
  EXPECT_NE(feature_spec({"log_leg_ratio", "turn_deg"}).key(), spec.key());
  auto error_of = [](const nlohmann::json& json) {
    try {
      augur::parse_encoder_spec(json);
    } catch (const augur::Error& error) {
      return error.location() + ": " + error.rule();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error_of({{"name", "track_features"}, {"features", {"turn_deg", "speed"}}}),
            "/encoder/features/1: unknown feature \"speed\", expected turn_deg, log_leg_ratio, "
            "leg_length_m or leg_duration_s");
  EXPECT_EQ(error_of({{"name", "track_features"}, {"features", {"turn_deg", "turn_deg"}}}),
            "/encoder/features/1: feature \"turn_deg\" is listed twice");
  EXPECT_EQ(error_of({{"name", "track_features"}, {"features", nlohmann::json::array()}}),
            "/encoder/features: must be an array of 1 to 4 distinct feature names (turn_deg, "
            "log_leg_ratio, leg_length_m, leg_duration_s)");
  EXPECT_EQ(error_of({{"name", "track_features"}, {"features", {"turn_deg"}}, {"bin_width_deg", 30}})
                .substr(0, 40),
            "/encoder/bin_width_deg: unknown key \"bin");
  EXPECT_THROW(augur::FeatureEncoder(augur::parse_encoder_spec({{"name", "heading_change"}})),
               std::invalid_argument);
  Eigen::VectorXd first = augur::as_first_turn(spec, Eigen::Vector2d(90.0, 0.4));
  EXPECT_EQ(first, Eigen::Vector2d(90.0, 0.0));
}

}  // namespace
