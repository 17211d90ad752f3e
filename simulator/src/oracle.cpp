// oracle.cpp: ideal laps through the real encoder, and the earliest unambiguous prefix.
#include "augur/sim/oracle.hpp"

#include <algorithm>
#include <cmath>

namespace augur::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kPeriod = 0.1;  // s, the laser's frame period

// A feature encoder's event as a token the prefix comparison can use: its turn to 0.1° and log
// leg ratio to 0.001 (the events of the ideal laps of two behaviors are equal exactly when their
// measurements are).
int feature_token(const TurnMeasurement& turn) {
  const double log_ratio = turn.leg_ratio > 0.0 ? std::log(turn.leg_ratio) : 0.0;
  return static_cast<int>(std::lround(turn.turn_deg * 10.0) * 100003 +
                          std::lround(log_ratio * 1000.0));
}

// The symbol encoder that finds a spec's events: its own, or for a feature encoder the turn
// finder the feature encoder runs (no leg progress, no stop).
TrackEncoderParams event_params(const EncoderSpec& spec) {
  TrackEncoderParams params = spec.track;
  if (spec.feature_based()) {
    params.leg_ratio_edges.clear();
    params.leg_progress_edges.clear();
    params.stop_time = 0.0;
  }
  return params;
}

struct IdealDriver {
  IdealDriver(const EncoderSpec& spec, double perimeter, double speed)
      : params(event_params(spec)),
        features(spec.feature_based()),
        encoder(params),
        perimeter(perimeter),
        speed(speed) {}
  TrackEncoderParams params;
  bool features;  // a feature encoder: record its events as feature tokens, not symbols
  TrackEncoder encoder;
  double perimeter;
  double speed;
  double t = 0.0;
  std::vector<int> symbols;
  std::vector<double> symbol_percent;
  double corner_percent = 0.0;  // turns (and the stop) count at the corner that caused them
  double driven = 0.0;          // m along the path: leg progress counts where it happens

  void sample(Vec2 p, Vec2 v) {
    if (auto s = encoder.observe({t, p.x, p.y, v.x, v.y})) {
      symbols.push_back(features ? feature_token(encoder.last_turn()) : *s);
      symbol_percent.push_back(params.is_progress_symbol(*s)
                                   ? std::min(100.0, 100.0 * driven / perimeter)
                                   : corner_percent);
    }
    t += kPeriod;
  }
  void stand(Vec2 p, double seconds) {
    for (double s = 0.0; s < seconds; s += kPeriod) sample(p, {0.0, 0.0});
  }
  void leg(Vec2 a, Vec2 b) {
    const double length = norm(b - a);
    const Vec2 v = (speed / length) * (b - a);
    const double start = driven;
    for (double d = 0.0; d < length; d += speed * kPeriod) {
      driven = start + d;
      sample(a + (d / length) * (b - a), v);
    }
    driven = start + length;
  }
};

}  // namespace

OracleSetup oracle_setup(const SimConfig& config, const BehaviorLibrary& library) {
  OracleSetup setup;
  setup.speed = config.robot.max_speed;
  setup.closing_leg = config.experiment.closing_leg;
  setup.end_stop = config.experiment.end_pause;
  setup.scale_min = config.experiment.scale_min;
  setup.scale_max = config.experiment.scale_max;
  setup.random_start_vertex = config.experiment.random_start_vertex;
  setup.both_directions = library.mirror_invariant();
  return setup;
}

IdealSymbols ideal_symbols(const BehaviorShape& shape, const PathParams& params, const EncoderSpec& spec,
                           const OracleSetup& setup) {
  const Path path = make_path(shape, params, setup.closing_leg);
  const std::size_t n = shape.vertices.size();
  IdealDriver driver(spec, path.perimeter, setup.speed);
  driver.stand(path.waypoints[0], 1.0);
  for (std::size_t i = 1; i < path.waypoints.size(); ++i) {
    driver.leg(path.waypoints[i - 1], path.waypoints[i]);
    // The turn at this waypoint shows once the next leg settles: attribute it to this corner.
    driver.corner_percent = std::min(100.0, 100.0 * driver.driven / path.perimeter);
    if (i <= n) driver.stand(path.waypoints[i], 1.0);  // turning in place
  }
  driver.corner_percent = 100.0;
  driver.stand(path.waypoints.back(), setup.end_stop);
  return {driver.symbols, driver.symbol_percent};
}

std::map<std::string, std::optional<double>> oracle_percent(const std::vector<BehaviorShape>& shapes,
                                                            const EncoderSpec& spec, const OracleSetup& setup) {
  std::map<std::string, std::vector<IdealSymbols>> variants;
  for (const auto& shape : shapes) {
    const std::size_t starts = setup.random_start_vertex ? shape.vertices.size() : 1;
    for (std::size_t start = 0; start < starts; ++start) {
      for (const bool clockwise : {false, true}) {
        if (clockwise && !setup.both_directions) continue;
        for (const double heading : {0.0, 1.3, 2.9, 4.4}) {
          for (const double scale : {setup.scale_min, (setup.scale_min + setup.scale_max) / 2, setup.scale_max}) {
            PathParams p;
            p.heading = heading;
            p.scale = scale;
            p.clockwise = clockwise;
            p.start_vertex = start;
            variants[shape.name].push_back(ideal_symbols(shape, p, spec, setup));
          }
        }
      }
    }
  }
  const auto is_prefix = [](const std::vector<int>& prefix, std::size_t k, const std::vector<int>& of) {
    return k <= of.size() && std::equal(prefix.begin(), prefix.begin() + static_cast<std::ptrdiff_t>(k), of.begin());
  };
  std::map<std::string, std::optional<double>> result;
  for (const auto& [name, own] : variants) {
    std::optional<double> worst = 0.0;
    for (const auto& v : own) {
      std::optional<double> at;
      for (std::size_t k = 1; k <= v.symbols.size() && !at; ++k) {
        bool shared = false;
        for (const auto& [other, theirs] : variants) {
          if (other == name) continue;
          for (const auto& w : theirs) shared = shared || is_prefix(v.symbols, k, w.symbols);
        }
        if (!shared) at = v.percent[k - 1];
      }
      if (!at) {
        worst.reset();
        break;
      }
      worst = std::max(*worst, *at);
    }
    result[name] = worst;
  }
  return result;
}

}  // namespace augur::sim
