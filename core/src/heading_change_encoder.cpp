// heading_change_encoder.cpp: the event-based heading-change encoder (velocity direction settles -> symbol).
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

int symbol_count(const HeadingChangeParams& params) {
  return static_cast<int>(std::lround(360.0 / params.bin_width_deg));
}

}  // namespace

HeadingChangeEncoder::HeadingChangeEncoder(const HeadingChangeParams& params) : params_(params) {
  // parse_encoder_spec() validates model files; this guards direct construction.
  const bool bins_divide_circle =
      params.bin_width_deg > 0.0 &&
      std::abs(360.0 / params.bin_width_deg - std::round(360.0 / params.bin_width_deg)) < 1e-9;
  if (!bins_divide_circle || !(params.min_speed >= 0.0) || !(params.min_turn_deg >= 0.0) ||
      !(params.settle_time >= 0.0) || !(params.settle_tolerance_deg > 0.0)) {
    throw std::invalid_argument(
        "HeadingChangeEncoder: bin_width_deg must divide 360, min_speed, min_turn_deg and "
        "settle_time must be >= 0 and settle_tolerance_deg > 0");
  }
}

void HeadingChangeEncoder::reset() {
  has_reference_ = false;
  reference_heading_ = 0.0;
  has_candidate_ = false;
  candidate_heading_ = 0.0;
  candidate_since_ = 0.0;
  candidate_sum_x_ = 0.0;
  candidate_sum_y_ = 0.0;
  candidate_committed_ = false;
}

int HeadingChangeEncoder::alphabet_size() const { return symbol_count(params_); }

std::optional<int> HeadingChangeEncoder::observe(const TrackSample& sample) {
  const double speed = std::hypot(sample.vx, sample.vy);
  if (!(speed >= params_.min_speed) || speed == 0.0) {
    has_candidate_ = false;  // no heading while (nearly) still: settle afresh once moving
    has_outlier_ = false;
    return std::nullopt;
  }
  const double heading = std::atan2(sample.vy, sample.vx);
  const double tolerance = degrees_to_radians(params_.settle_tolerance_deg);

  const bool in_band =
      has_candidate_ && std::abs(wrap_angle(heading - candidate_heading_)) <= tolerance;
  if (in_band) {
    has_outlier_ = false;  // a lone sample outside the band was noise
    add_to_candidate(heading);
    return settle(sample.t);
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
      add_to_candidate(heading);
    } else {
      start_candidate(sample);
    }
  } else {
    start_candidate(sample);
  }
  return settle(sample.t);
}

void HeadingChangeEncoder::start_candidate(const TrackSample& first) {
  has_candidate_ = true;
  candidate_since_ = first.t;
  candidate_sum_x_ = 0.0;
  candidate_sum_y_ = 0.0;
  candidate_committed_ = false;
  add_to_candidate(std::atan2(first.vy, first.vx));
}

void HeadingChangeEncoder::add_to_candidate(double heading) {
  candidate_sum_x_ += std::cos(heading);
  candidate_sum_y_ += std::sin(heading);
  candidate_heading_ = std::atan2(candidate_sum_y_, candidate_sum_x_);
}

std::optional<int> HeadingChangeEncoder::settle(double now) {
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
  if (!had_reference || std::abs(turn_deg) < params_.min_turn_deg) return std::nullopt;

  const int symbols = symbol_count(params_);
  const long bin = std::lround(turn_deg / params_.bin_width_deg);
  return static_cast<int>(((bin % symbols) + symbols) % symbols);
}

}  // namespace augur
