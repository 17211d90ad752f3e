// config.hpp: every physical, sensor, controller and tracker parameter, with its default and unit.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace augur::sim {

/// A TurtleBot-like differential-drive robot.
struct RobotParams {
  double radius = 0.175;         ///< m, body radius (0.35 m diameter)
  double mass = 6.0;             ///< kg
  double wheel_radius = 0.035;   ///< m, nominal (what odometry assumes)
  double track_width = 0.23;     ///< m, distance between the two driven wheels
  double max_speed = 0.3;        ///< m/s
  double max_yaw_rate = 1.5;     ///< rad/s
  double max_accel = 0.8;        ///< m/s^2, per wheel
  double motor_time_constant = 0.04;  ///< s, first-order lag of the wheel speed loop
  double traction_gain = 300.0;  ///< N/(m/s), longitudinal wheel force per unit slip speed
  double lateral_gain = 600.0;   ///< N/(m/s), lateral friction force per unit side-slip speed
  double friction_coeff = 0.8;   ///< Coulomb limit on each wheel force, times its normal load
  double contact_stiffness = 2.0e4;  ///< N/m, penalty contact against walls and the other robot
  double contact_damping = 200.0;    ///< N/(m/s)
};

/// Noise of the agent's proprioceptive sensors.
struct OdometryNoise {
  int ticks_per_rev = 2578;           ///< wheel encoder resolution (Kobuki)
  double wheel_radius_error = 0.004;  ///< relative sigma of each true wheel radius vs nominal
  double tick_noise = 0.5;            ///< ticks, sigma of the noise on an increment of one tick or more
  double gyro_noise = 0.002;          ///< rad/s, sigma of white noise on each gyro sample
  double gyro_bias = 0.002;           ///< rad/s, sigma of the constant per-episode bias
  double gyro_bias_walk = 1e-5;       ///< rad/s per sqrt(s), random walk of the bias
};

/// The observer's planar laser (an LDS-like scanner with a longer range).
struct LaserParams {
  int beams = 720;             ///< over a full turn (0.5°), angle_min = -pi: 4+ returns on the agent at 7.5 m
  double range_min = 0.12;     ///< m
  double range_max = 10.0;     ///< m
  double rate_hz = 10.0;       ///< scans per second
  double range_noise = 0.01;   ///< m, sigma of the Gaussian range noise
};

/// Odometry EKF process and measurement noise.
struct EkfParams {
  double accel_noise = 1.0;      ///< m/s^2, process noise on v
  double yaw_accel_noise = 4.0;  ///< rad/s^2, process noise on omega
  double bias_walk = 1e-5;       ///< rad/s per sqrt(s), process noise on the gyro bias
  double speed_noise = 0.01;     ///< m/s, sigma of the encoders' mean wheel speed
  double encoder_yaw_rate_noise = 0.2;  ///< rad/s, sigma of (v_r - v_l)/w: large, because unequal
                                        ///< wheel radii bias it for good (the gyro is trusted for yaw)
  double gyro_noise = 0.002;     ///< rad/s, measurement sigma of the gyro
  double initial_bias_sigma = 0.003;  ///< rad/s
  int zupt_intervals = 10;       ///< control intervals with no tick on either wheel that mean "at rest"
  double zupt_noise = 0.001;     ///< m/s and rad/s, sigma of the zero-velocity pseudo-measurement
};

/// The trajectory follower of the agent.
struct FollowerParams {
  double vertex_tolerance = 0.03;  ///< m, a vertex is reached within this distance
  double align_tolerance = 0.04;   ///< rad, turn in place until the heading error is below this
  double turn_threshold = 0.35;    ///< rad, stop and turn in place above this heading error
  double heading_kp = 3.0, heading_ki = 0.2, heading_kd = 0.1;  ///< PID on heading error (rad -> rad/s)
  double cross_track_gain = 2.0;   ///< rad per m of cross-track error, added to the heading reference
  double approach_gain = 1.2;      ///< 1/s, v <= gain * distance to the vertex near the end of a leg
};

/// The observer's laser tracker.
struct TrackerParams {
  double detection_range = 7.5;   ///< m, the agent is only detected up to this range
  double cluster_gap = 0.10;      ///< m, plus 2 r dtheta: neighbouring points further apart start a new cluster
  double map_margin = 0.05;       ///< m, points this close to the map are wall/furniture, not agent
  double max_fit_rms = 0.03;      ///< m, circle fit residual above this rejects the cluster
  /// Points a cluster needs to be a detection. At least 3: two points always fit a circle of
  /// known radius exactly, so the residual gate could not reject anything.
  int min_points = 3;
  double measurement_sigma = 0.02;   ///< m, detection position sigma given to the Kalman filter
  double accel_noise = 1.0;       ///< m/s^2, white-acceleration process noise of the CV model
  double gate = 13.8;             ///< chi-square gate on the 2-dof innovation (99.9 %)
  double timeout = 1.0;           ///< s, a track with no detection for this long is dropped
  int confirm_hits = 3;           ///< detections before a track is published
  double initial_speed_sigma = 0.5;  ///< m/s, velocity sigma of a new track
};

/// The experiment: timing and episode placement.
struct ExperimentParams {
  double control_rate_hz = 50.0;  ///< wheel commands, sensors and EKF
  double integrator_accuracy = 1e-4;  ///< Simbody integrator relative accuracy
  double max_range = 7.5;         ///< m, every path point stays this close to the observer
  double min_range = 0.8;         ///< m, and at least this far from it
  double clearance = 0.30;        ///< m, free space kept around the agent's centre along the path
  double scale_min = 0.5, scale_max = 1.5;
  double settle_time = 1.0;       ///< s, the agent stands still before it starts the behavior
  double timeout_per_metre = 12.0;  ///< s, an episode is abandoned after this many s per metre of path
  /// m, driven along the first leg again after the lap, so that the closing turn at the first
  /// vertex is seen (capped at half the first leg). 0: the episode ends at the first vertex.
  double closing_leg = 0.6;
  /// s, the agent stands still at the end of the behavior (the stop an encoder can observe).
  double end_pause = 4.0;
  /// Start the lap at a random vertex of the polygon (the experiment's hard setting).
  bool random_start_vertex = false;
};

/// Continuous mode (`--continuous`): what the agents do between behaviors, and how they keep apart.
/// docs/simulator.md, "Continuous mode", describes the scheme.
struct ContinuousParams {
  double pause_none_probability = 0.3;  ///< chance that a pause between activities has length zero
  double pause_min = 0.5, pause_max = 8.0;  ///< s, a pause's length otherwise, uniform
  double aimless_none_probability =
      0.2;  ///< chance that no aimless stretch comes before a behavior
  double aimless_min = 5.0,
         aimless_max = 40.0;      ///< s, an aimless stretch's length otherwise, uniform
  double wander_speed_min = 0.1;  ///< m/s, slowest aimless speed (the fastest is robot.max_speed)
  double wander_yaw_sigma = 0.6;  ///< rad/s, stationary sigma of the smooth wander's yaw rate
  double wander_yaw_time = 2.0;   ///< s, correlation time of that yaw rate
  double agent_separation =
      1.0;  ///< m, a new behavior path keeps this far from other agents' paths and bodies
  double avoid_distance = 1.2;  ///< m, aimless motion steers away from agents nearer than this
  double wall_distance = 0.7;   ///< m, aimless motion steers away from obstacles nearer than this
  double wait_distance = 0.9;   ///< m, an agent waits while another is this close ahead
  double wait_timeout = 10.0;   ///< s, after waiting this long it drives on regardless
  double localisation_sigma =
      0.02;  ///< m, noise of the map-based position fix at each activity start
  double localisation_heading_sigma = 0.01;  ///< rad, and of its heading
  double track_timeout =
      6.0;  ///< s, tracker.timeout in continuous mode, so tracks coast through occlusions
  int placement_draws =
      300;  ///< behavior placements tried at the agent's position before more aimless motion
};

/// All parameters. Every field has a default; a JSON config may override any subset, e.g.
/// {"laser": {"range_noise": 0.02}, "odometry": {"gyro_bias": 0}}.
struct SimConfig {
  RobotParams robot;
  OdometryNoise odometry;
  LaserParams laser;
  EkfParams ekf;
  FollowerParams follower;
  TrackerParams tracker;
  ExperimentParams experiment;
  ContinuousParams continuous;

  /// Applies the overrides in `j` on top of the current values.
  /// @throws SimError 121 on an unknown section or key, 122 on a value of the wrong type.
  void apply(const nlohmann::json& j, const std::string& where);
  /// Reads a JSON config file and applies it. @throws SimError 120 when it cannot be read.
  void apply_file(const std::string& path);
  /// The whole configuration as JSON (the header line of a recording carries it).
  nlohmann::json to_json() const;
  /// A copy with every sensor noise set to zero (for tests of control and geometry).
  SimConfig noiseless() const;
  /// A copy with every sensor noise (laser range, wheel encoders, gyro, wheel radius) times `factor`.
  SimConfig with_noise_scaled(double factor) const;
};

/// The laser range noise the tracker's defaults are set for (LaserParams::range_noise's default).
inline constexpr double kTrackerReferenceRangeNoise = 0.01;

/// `tracker` configured for `laser`, as a tracker is set up for the scanner it runs on: with a
/// laser k = range_noise / kTrackerReferenceRangeNoise times noisier (k > 1), the circle-fit gate
/// (max_fit_rms) and the Kalman filter's measurement_sigma grow k times, and the cluster gap and
/// map margin (part beam geometry, part noise) (k + 1) / 2 times. Quieter lasers keep the defaults.
/// Without it a 4 cm laser breaks the agent into clusters the fit rejects, and the track is lost
/// every few seconds (docs/simulator.md, "Sensor noise and the tracker").
TrackerParams tracker_for_laser(const TrackerParams& tracker, const LaserParams& laser);

/// The sensor noise scale a setting uses unless told otherwise: 1 for "paper", 2 for "hard".
double default_noise_scale(const std::string& setting);

/// `config` in an experiment setting: "paper" (laps start at the first vertex) or "hard" (a random
/// start vertex), with every sensor noise times `noise_scale` (default_noise_scale() if unset).
SimConfig experiment_setting(const SimConfig& config, const std::string& setting,
                             std::optional<double> noise_scale = std::nullopt);

}  // namespace augur::sim
