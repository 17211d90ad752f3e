// episode.cpp: episode randomisation and rejection-sampled placement.
#include "augur/sim/episode.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "augur/sim/error.hpp"

namespace augur::sim {

EpisodeGenerator::EpisodeGenerator(const World& world, const BehaviorLibrary& library, const ExperimentParams& p,
                                   std::uint64_t seed)
    : world_(&world), library_(&library), p_(p), choice_rng_(derive_seed(seed, 100)), seed_(seed) {}

EpisodeGenerator::Stream& EpisodeGenerator::stream_of(const std::string& behavior) {
  auto it = streams_.find(behavior);
  if (it == streams_.end()) {
    std::uint64_t name_hash = 1469598103934665603ULL;  // FNV-1a: stable across runs and platforms
    for (const unsigned char ch : behavior) name_hash = (name_hash ^ ch) * 1099511628211ULL;
    it = streams_.emplace(behavior, Stream{Rng(derive_seed(seed_, name_hash)), 0}).first;
  }
  return it->second;
}

bool EpisodeGenerator::placement_ok(const Path& path) const {
  return path_placement_ok(*world_, p_, path);
}

bool path_placement_ok(const World& world, const ExperimentParams& p, const Path& path) {
  const Vec2 obs{world.observer().x, world.observer().y};
  for (size_t i = 1; i < path.waypoints.size(); ++i) {
    const Vec2 a = path.waypoints[i - 1], b = path.waypoints[i];
    const int steps = std::max(1, static_cast<int>(std::ceil(norm(b - a) / 0.05)));
    for (int k = 0; k <= steps; ++k) {
      const Vec2 q = a + (static_cast<double>(k) / steps) * (b - a);
      const double r = norm(q - obs);
      if (r < p.min_range || r > p.max_range) return false;
      if (!world.is_free(q, p.clearance)) return false;
      if (!world.line_of_sight(obs, q)) return false;
    }
  }
  return true;
}

EpisodeSpec EpisodeGenerator::next(const std::string& behavior) {
  constexpr double kTwoPi = 6.28318530717958647692;
  EpisodeSpec spec;
  spec.index = count_++;
  const auto& shapes = library_->shapes();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const BehaviorShape* shape = nullptr;
  if (behavior.empty()) {
    shape = &shapes[std::min(shapes.size() - 1, static_cast<size_t>(unit(choice_rng_) * shapes.size()))];
  } else {
    shape = &library_->find(behavior);
  }
  spec.behavior = shape->name;
  Stream& stream = stream_of(shape->name);
  Rng& rng = stream.rng;
  spec.seed = derive_seed(rng(), 1000 + stream.count++);
  const Vec2 obs{world_->observer().x, world_->observer().y};
  for (int draw = 0; draw < 200; ++draw) {
    PathParams pp;
    pp.heading = kTwoPi * unit(rng);
    pp.scale = p_.scale_min + (p_.scale_max - p_.scale_min) * unit(rng);
    pp.clockwise = unit(rng) < 0.5 && library_->mirror_invariant();  // handed behaviors: as listed
    if (p_.random_start_vertex) {
      pp.start_vertex = std::min(shape->vertices.size() - 1, static_cast<size_t>(unit(rng) * shape->vertices.size()));
    }
    const Path local = make_path(*shape, pp, p_.closing_leg);  // start vertex at the origin
    Vec2 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    Vec2 hi{-lo.x, -lo.y};
    for (const auto& w : local.waypoints) {
      lo = {std::min(lo.x, w.x), std::min(lo.y, w.y)};
      hi = {std::max(hi.x, w.x), std::max(hi.y, w.y)};
    }
    for (int attempt = 0; attempt < 60; ++attempt) {
      // Uniform over the offsets that keep the bounding box inside the max_range square.
      const double x0 = obs.x - p_.max_range - lo.x, x1 = obs.x + p_.max_range - hi.x;
      const double y0 = obs.y - p_.max_range - lo.y, y1 = obs.y + p_.max_range - hi.y;
      if (x1 <= x0 || y1 <= y0) break;
      pp.origin = {x0 + (x1 - x0) * unit(rng), y0 + (y1 - y0) * unit(rng)};
      Path placed = make_path(*shape, pp, p_.closing_leg);
      if (placement_ok(placed)) {
        spec.params = pp;
        spec.path = std::move(placed);
        return spec;
      }
    }
  }
  throw SimError(131, world_->name(),
                 "no free placement found for behavior \"" + spec.behavior + "\" within " +
                     std::to_string(p_.max_range) + " m of the observer; reduce clutter or experiment.max_range");
}

}  // namespace augur::sim
