// config.cpp: JSON overrides and serialisation of SimConfig.
#include "augur/sim/config.hpp"

#include <fstream>

#include "augur/sim/error.hpp"

namespace augur::sim {

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RobotParams, radius, mass, wheel_radius, track_width, max_speed, max_yaw_rate,
                                   max_accel, motor_time_constant, traction_gain, lateral_gain, friction_coeff,
                                   contact_stiffness, contact_damping)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(OdometryNoise, ticks_per_rev, wheel_radius_error, tick_noise, gyro_noise,
                                   gyro_bias, gyro_bias_walk)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LaserParams, beams, range_min, range_max, rate_hz, range_noise)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(EkfParams, accel_noise, yaw_accel_noise, bias_walk, speed_noise,
                                   encoder_yaw_rate_noise, gyro_noise, initial_bias_sigma, zupt_intervals, zupt_noise)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(FollowerParams, vertex_tolerance, align_tolerance, turn_threshold, heading_kp,
                                   heading_ki, heading_kd, cross_track_gain, approach_gain)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(TrackerParams, detection_range, cluster_gap, map_margin, max_fit_rms,
                                   min_points, measurement_sigma, accel_noise, gate, timeout, confirm_hits,
                                   initial_speed_sigma)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ExperimentParams, control_rate_hz, integrator_accuracy, max_range, min_range,
                                   clearance, scale_min, scale_max, settle_time, timeout_per_metre, closing_leg,
                                   end_pause, random_start_vertex)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ContinuousParams, pause_none_probability, pause_min, pause_max,
                                   aimless_none_probability, aimless_min, aimless_max,
                                   wander_speed_min, wander_yaw_sigma, wander_yaw_time,
                                   agent_separation, avoid_distance, wall_distance, wait_distance,
                                   wait_timeout, localisation_sigma, localisation_heading_sigma,
                                   track_timeout, placement_draws)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SimConfig, robot, odometry, laser, ekf, follower, tracker,
                                   experiment, continuous)

nlohmann::json SimConfig::to_json() const { return *this; }

void SimConfig::apply(const nlohmann::json& j, const std::string& where) {
  nlohmann::json full = to_json();
  if (!j.is_object()) throw SimError(122, where, "/: expected an object of sections");
  for (const auto& [section, fields] : j.items()) {
    if (!full.contains(section)) throw SimError(121, where, "/" + section + ": unknown section");
    if (!fields.is_object()) throw SimError(122, where, "/" + section + ": expected an object");
    for (const auto& [key, value] : fields.items()) {
      const std::string path = "/" + section + "/" + key;
      if (!full[section].contains(key)) throw SimError(121, where, path + ": unknown key");
      const auto& current = full[section][key];
      if (current.is_boolean()) {
        if (!value.is_boolean()) throw SimError(122, where, path + ": expected true or false, got " + value.dump());
        full[section][key] = value;
        continue;
      }
      const bool integer = current.is_number_integer();
      if (!value.is_number() || (integer && !value.is_number_integer()))
        throw SimError(122, where, path + ": expected " + (integer ? "an integer" : "a number") + ", got " + value.dump());
      full[section][key] = value;
    }
  }
  const SimConfig applied = full.get<SimConfig>();
  if (applied.tracker.min_points < 3) {
    throw SimError(122, where, "/tracker/min_points: must be >= 3 (two points always fit a circle of known radius)");
  }
  *this = applied;
}

void SimConfig::apply_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SimError(120, path, "cannot open the config file");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::parse_error& e) {
    throw SimError(120, path, std::string("not valid JSON: ") + e.what());
  }
  apply(j, path);
}

SimConfig SimConfig::noiseless() const {
  SimConfig c = *this;
  c.odometry.wheel_radius_error = 0.0;
  c.odometry.tick_noise = 0.0;
  c.odometry.gyro_noise = 0.0;
  c.odometry.gyro_bias = 0.0;
  c.odometry.gyro_bias_walk = 0.0;
  c.laser.range_noise = 0.0;
  return c;
}

TrackerParams tracker_for_laser(const TrackerParams& tracker, const LaserParams& laser) {
  const double k = laser.range_noise / kTrackerReferenceRangeNoise;
  if (!(k > 1.0)) return tracker;
  TrackerParams t = tracker;
  t.max_fit_rms *= k;
  t.measurement_sigma *= k;
  t.cluster_gap *= (k + 1.0) / 2.0;
  t.map_margin *= (k + 1.0) / 2.0;
  return t;
}

double default_noise_scale(const std::string& setting) { return setting == "hard" ? 2.0 : 1.0; }

SimConfig experiment_setting(const SimConfig& config, const std::string& setting,
                             std::optional<double> noise_scale) {
  SimConfig c = config.with_noise_scaled(noise_scale.value_or(default_noise_scale(setting)));
  if (setting == "hard") c.experiment.random_start_vertex = true;
  return c;
}

SimConfig SimConfig::with_noise_scaled(double factor) const {
  SimConfig c = *this;
  c.odometry.wheel_radius_error *= factor;
  c.odometry.tick_noise *= factor;
  c.odometry.gyro_noise *= factor;
  c.odometry.gyro_bias *= factor;
  c.odometry.gyro_bias_walk *= factor;
  c.laser.range_noise *= factor;
  return c;
}

}  // namespace augur::sim
