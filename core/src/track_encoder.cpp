// track_encoder.cpp: the event-based track encoders (velocity direction settles -> symbol;
// standing still after moving -> "stopped").
//
// The encoder is a small state machine over the direction of the velocity:
//
//   - Samples slower than min_speed carry no heading and are skipped; they also discard the
//     candidate being settled, so a stop, a slow start or an in-place rotation emits nothing
//     until the agent moves again and its new heading settles.
//   - A *candidate* heading collects consecutive samples whose heading stays within
//     settle_tolerance_deg of the candidate's running circular mean. A sample outside the band
//     starts a new candidate.
//   - Once a candidate has lasted settle_time it *settles*: the signed turn from the reference
//     (the previous settled heading) is measured. A turn of at least min_turn_deg emits
//     round(turn / bin_width) mod M; a smaller one emits nothing. Either way the candidate
//     becomes the new reference, and while the heading stays in the band the reference keeps
//     following the candidate's mean (so the reference is the average of the whole leg).
//
// Consequences, which the tests pin:
//   - PID wobble and Kalman noise inside the band never emit: they average out in the mean.
//   - A slow drift is absorbed step by step (each settled step is smaller than min_turn_deg), so
//     it never emits. The price: a deliberate turn slower than about
//     2 * settle_tolerance_deg / settle_time (32°/s with the defaults) settles part-way and is
//     also absorbed. Agents following polygons turn far faster than that at their corners.
//   - The very first settled heading of an episode only sets the reference; turns are events.
//   - Legs run from corner to corner. A corner is where the last settled heading before the
//     turn was last seen (the first leg begins where the first settled heading began).
//     turn_leg_ratio uses the ratio of the leg just ended to the one before it.
//   - With leg_progress_edges, a settled leg is measured from its corner at every sample: the
//     first sample beyond edge * (the leg before) emits that edge's progress symbol, one edge per
//     sample, each once per leg.
//   - With stop_time > 0, standing still (below min_speed) for stop_time after a settled heading
//     emits "stopped" once and then starts afresh, as reset() does: a stop ends a behavior.
//     Corners where the agent turns in place are shorter stops than stop_time.
#include <cmath>
#include <stdexcept>
#include <string>

#include "augur/core/encoder.hpp"

namespace augur {
namespace {

constexpr double kPi = 3.14159265358979323846;

double degrees_to_radians(double degrees) { return degrees * kPi / 180.0; }
double radians_to_degrees(double radians) { return radians * 180.0 / kPi; }

/// Wraps an angle to (-pi, pi].
double wrap_angle(double radians) {
  double wrapped = std::remainder(radians, 2.0 * kPi);  // in [-pi, pi]
  if (wrapped <= -kPi) wrapped += 2.0 * kPi;
  return wrapped;
}

}  // namespace

int TrackEncoderParams::turn_bins() const { return static_cast<int>(std::lround(360.0 / bin_width_deg)); }

int TrackEncoderParams::ratio_bins() const {
  return leg_ratio_edges.empty() ? 1 : static_cast<int>(leg_ratio_edges.size()) + 2;
}

int TrackEncoderParams::alphabet_size() const {
  return turn_bins() * ratio_bins() + static_cast<int>(leg_progress_edges.size()) +
         (stop_time > 0.0 ? 1 : 0);
}

int TrackEncoderParams::stop_symbol() const {
  return stop_time > 0.0 ? turn_bins() * ratio_bins() + static_cast<int>(leg_progress_edges.size())
                         : -1;
}

bool TrackEncoderParams::is_turn_symbol(int symbol) const {
  return symbol >= 0 && symbol < turn_bins() * ratio_bins();
}

int TrackEncoderParams::as_first_turn(int symbol) const {
  if (!is_turn_symbol(symbol)) return symbol;
  return symbol - symbol % ratio_bins();
}

int TrackEncoderParams::progress_symbol(std::size_t k) const {
  return turn_bins() * ratio_bins() + static_cast<int>(k);
}

bool TrackEncoderParams::is_progress_symbol(int symbol) const {
  const int first = turn_bins() * ratio_bins();
  return symbol >= first && symbol < first + static_cast<int>(leg_progress_edges.size());
}

int TrackEncoderParams::turn_symbol(double turn_deg, double leg, double previous_leg) const {
  const int bins = turn_bins();
  const long bin = std::lround(turn_deg / bin_width_deg);
  const int turn_bin = static_cast<int>(((bin % bins) + bins) % bins);
  if (leg_ratio_edges.empty()) return turn_bin;
  int ratio_bin = 0;  // the first turn of an episode: no earlier leg to compare with
  if (previous_leg > 0.0) {
    const double ratio = leg / previous_leg;
    ratio_bin = 1;
    for (const double edge : leg_ratio_edges) {
      if (ratio >= edge) ++ratio_bin;
    }
  }
  return turn_bin * ratio_bins() + ratio_bin;
}

int TrackEncoderParams::mirror_symbol(int symbol) const {
  if (!is_turn_symbol(symbol)) return symbol;
  const int bins = turn_bins();
  const int turn_bin = symbol / ratio_bins();
  return ((bins - turn_bin) % bins) * ratio_bins() + symbol % ratio_bins();
}

TrackEncoder::TrackEncoder(const TrackEncoderParams& params) : params_(params) {
  // parse_encoder_spec() validates model files by the same rules; this guards direct construction.
  if (const auto invalid = invalid_parameter(params)) {
    throw std::invalid_argument("TrackEncoder: " + invalid->first + ": " + invalid->second);
  }
}

void TrackEncoder::reset() {
  has_reference_ = false;
  reference_heading_ = 0.0;
  has_candidate_ = false;
  candidate_heading_ = 0.0;
  candidate_since_ = 0.0;
  candidate_sum_x_ = 0.0;
  candidate_sum_y_ = 0.0;
  candidate_committed_ = false;
  has_outlier_ = false;  // a held-back sample must not seed the next episode's first candidate
  corner_x_ = corner_y_ = leg_end_x_ = leg_end_y_ = 0.0;
  corner_t_ = leg_end_t_ = 0.0;
  previous_leg_ = 0.0;
  last_turn_ = {};
  progress_edges_passed_ = 0;
  // still_ is kept: a stop in progress does not emit "stopped" again after a reset.
}

int TrackEncoder::alphabet_size() const { return params_.alphabet_size(); }

void TrackEncoder::end_candidate() {
  if (has_candidate_ && candidate_committed_) {
    leg_end_x_ = candidate_last_x_;  // the settled heading ended here: the next corner, so far
    leg_end_y_ = candidate_last_y_;
    leg_end_t_ = candidate_last_t_;
  }
  has_candidate_ = false;
}

std::optional<int> TrackEncoder::observe_still(double now) {
  end_candidate();  // no heading while (nearly) still: settle afresh once moving
  has_outlier_ = false;
  if (!still_) {
    still_ = true;
    still_since_ = now;
  }
  if (params_.stop_time > 0.0 && has_reference_ && now - still_since_ >= params_.stop_time) {
    reset();  // the behavior has ended; the next motion starts a new one
    last_event_ = {still_since_, still_since_};
    return params_.stop_symbol();
  }
  return std::nullopt;
}

std::optional<int> TrackEncoder::observe(const TrackSample& sample) {
  const double speed = std::hypot(sample.vx, sample.vy);
  if (!(speed >= params_.min_speed) || speed == 0.0) return observe_still(sample.t);
  still_ = false;
  const double heading = std::atan2(sample.vy, sample.vx);
  const double tolerance = degrees_to_radians(params_.settle_tolerance_deg);

  const bool in_band =
      has_candidate_ && std::abs(wrap_angle(heading - candidate_heading_)) <= tolerance;
  if (in_band) {
    has_outlier_ = false;  // a lone sample outside the band was noise
    add_to_candidate(sample);
    if (auto turn = settle(sample.t)) return turn;
    return leg_progress(sample);
  }
  if (has_candidate_ && !has_outlier_) {
    has_outlier_ = true;  // hold it back: noise, or the start of a turn?
    outlier_ = sample;
    return std::nullopt;
  }
  // A second sample outside the band (or no candidate yet): the heading has moved on, and the
  // new candidate starts at the held-back sample when there is one.
  if (has_outlier_) {
    has_outlier_ = false;
    start_candidate(outlier_);
    if (std::abs(wrap_angle(heading - candidate_heading_)) <= tolerance) {
      add_to_candidate(sample);
    } else {
      start_candidate(sample);
    }
  } else {
    start_candidate(sample);
  }
  return settle(sample.t);
}

void TrackEncoder::start_candidate(const TrackSample& first) {
  end_candidate();
  has_candidate_ = true;
  candidate_since_ = first.t;
  candidate_x_ = first.x;
  candidate_y_ = first.y;
  candidate_sum_x_ = 0.0;
  candidate_sum_y_ = 0.0;
  candidate_committed_ = false;
  add_to_candidate(first);
}

void TrackEncoder::add_to_candidate(const TrackSample& sample) {
  const double heading = std::atan2(sample.vy, sample.vx);
  candidate_last_x_ = sample.x;
  candidate_last_y_ = sample.y;
  candidate_last_t_ = sample.t;
  candidate_sum_x_ += std::cos(heading);
  candidate_sum_y_ += std::sin(heading);
  candidate_heading_ = std::atan2(candidate_sum_y_, candidate_sum_x_);
}

std::optional<int> TrackEncoder::settle(double now) {
  if (candidate_committed_) {
    reference_heading_ = candidate_heading_;  // the reference is the mean of the current leg
    return std::nullopt;
  }
  if (now - candidate_since_ < params_.settle_time) return std::nullopt;

  // The candidate has settled: compare it with the previous settled heading.
  candidate_committed_ = true;
  const bool had_reference = has_reference_;
  const double turn_deg = radians_to_degrees(wrap_angle(candidate_heading_ - reference_heading_));
  has_reference_ = true;
  reference_heading_ = candidate_heading_;
  if (!had_reference) {
    corner_x_ = candidate_x_;  // the first leg begins where the agent began to move
    corner_y_ = candidate_y_;
    corner_t_ = candidate_since_;
    return std::nullopt;
  }
  if (std::abs(turn_deg) < params_.min_turn_deg) return std::nullopt;

  // The corner is where the previous settled heading was last seen: the agent slows into a
  // corner along its leg, so this is steadier than where the new heading began to settle.
  const double leg = std::hypot(leg_end_x_ - corner_x_, leg_end_y_ - corner_y_);
  const int symbol = params_.turn_symbol(turn_deg, leg, previous_leg_);
  last_turn_ = {turn_deg, previous_leg_ > 0.0 ? leg / previous_leg_ : 0.0, leg};
  previous_leg_ = leg;
  progress_edges_passed_ = 0;
  last_event_ = {corner_t_, leg_end_t_};
  corner_x_ = leg_end_x_;
  corner_y_ = leg_end_y_;
  corner_t_ = candidate_since_;  // the new leg began when its heading was first seen
  return symbol;
}

std::optional<int> TrackEncoder::leg_progress(const TrackSample& sample) {
  const auto& edges = params_.leg_progress_edges;
  if (!candidate_committed_ || !(previous_leg_ > 0.0) || progress_edges_passed_ >= edges.size()) {
    return std::nullopt;
  }
  const double driven = std::hypot(sample.x - corner_x_, sample.y - corner_y_);
  if (driven <= edges[progress_edges_passed_] * previous_leg_) return std::nullopt;
  last_event_ = {corner_t_, sample.t};
  return params_.progress_symbol(progress_edges_passed_++);
}

}  // namespace augur
