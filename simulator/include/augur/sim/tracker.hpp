// tracker.hpp: multi-target track management over laser detections (gating, coasting, timeout).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "augur/sim/config.hpp"
#include "augur/sim/detector.hpp"
#include "augur/sim/kalman.hpp"

namespace augur::sim {

/// A published track: the Kalman estimate in the world frame.
struct TrackEstimate {
  std::uint64_t id = 0;   ///< stable for the life of the track; a new track gets a new id
  double x = 0, y = 0, vx = 0, vy = 0;
  std::array<double, 16> covariance{};  ///< 4x4 row-major over (x, y, vx, vy)
  double last_detection = 0.0;          ///< s, time of the last detection fused
  bool coasting = false;                ///< true when this frame had no detection for it
  int detection = -1;  ///< index of the detection fused this frame; -1 when coasting
};

/// Keeps one constant-velocity Kalman filter per target.
///
/// Each frame: every track is predicted to the frame time; detections are assigned to tracks by
/// global nearest neighbour on the squared Mahalanobis distance, within the chi-square `gate`;
/// assigned tracks are updated; an unassigned detection starts a tentative track; a track is
/// confirmed (and published) after `confirm_hits` detections. A track with no detection coasts
/// on its prediction, its covariance growing, and is dropped once `timeout` seconds pass since
/// its last detection (a tentative track is dropped at its first miss).
///
/// @pre frame times passed to update() never decrease.
class Tracker {
 public:
  explicit Tracker(const TrackerParams& p, std::uint64_t first_id = 1);

  /// Processes one frame; returns the confirmed tracks, in id order.
  const std::vector<TrackEstimate>& update(double t, const std::vector<Detection>& detections);
  /// Drops every track (ids keep counting up, so a later track never reuses an id).
  void clear();
  const std::vector<TrackEstimate>& tracks() const { return published_; }

 private:
  struct Track {
    std::uint64_t id;
    ConstantVelocityKf kf;
    double last_detection;
    double last_time;
    int hits;
    bool missed;
    int detection;  // fused this frame, -1 for none
  };
  TrackerParams p_;
  std::uint64_t next_id_;
  std::vector<Track> tracks_;
  std::vector<TrackEstimate> published_;
};

}  // namespace augur::sim
