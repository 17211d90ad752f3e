// tracker.cpp: gating, global-nearest-neighbour assignment and the track life cycle.
#include "augur/sim/tracker.hpp"

#include <algorithm>
#include <tuple>

namespace augur::sim {

Tracker::Tracker(const TrackerParams& p, std::uint64_t first_id) : p_(p), next_id_(first_id) {}

void Tracker::clear() {
  tracks_.clear();
  published_.clear();
}

const std::vector<TrackEstimate>& Tracker::update(double t, const std::vector<Detection>& detections) {
  for (auto& tr : tracks_) {
    tr.kf.predict(t - tr.last_time, p_.accel_noise);
    tr.last_time = t;
    tr.missed = true;
    tr.detection = -1;
  }
  // Global nearest neighbour: take gated (track, detection) pairs cheapest first.
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t i = 0; i < tracks_.size(); ++i)
    for (size_t j = 0; j < detections.size(); ++j) {
      const double d2 = tracks_[i].kf.mahalanobis2(detections[j].center, p_.measurement_sigma);
      if (d2 < p_.gate) pairs.emplace_back(d2, i, j);
    }
  std::sort(pairs.begin(), pairs.end());
  std::vector<char> detection_used(detections.size(), 0);
  for (const auto& [d2, i, j] : pairs) {
    if (!tracks_[i].missed || detection_used[j] != 0) continue;
    tracks_[i].kf.update(detections[j].center, p_.measurement_sigma);
    tracks_[i].missed = false;
    tracks_[i].last_detection = t;
    ++tracks_[i].hits;
    tracks_[i].detection = static_cast<int>(j);
    detection_used[j] = 1;
  }
  // Drop tentative tracks at their first miss, and any track past the timeout.
  tracks_.erase(std::remove_if(tracks_.begin(), tracks_.end(),
                               [&](const Track& tr) {
                                 return (tr.missed && tr.hits < p_.confirm_hits) || t - tr.last_detection > p_.timeout;
                               }),
                tracks_.end());
  for (size_t j = 0; j < detections.size(); ++j) {
    if (detection_used[j] != 0) continue;
    Track tr{next_id_++, {}, t, t, 1, false, static_cast<int>(j)};
    tr.kf.init(detections[j].center, p_.measurement_sigma, p_.initial_speed_sigma);
    tracks_.push_back(tr);
  }
  published_.clear();
  for (const auto& tr : tracks_) {
    if (tr.hits < p_.confirm_hits) continue;
    TrackEstimate e;
    e.id = tr.id;
    const auto& s = tr.kf.state();
    e.x = s(0);
    e.y = s(1);
    e.vx = s(2);
    e.vy = s(3);
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) e.covariance[static_cast<size_t>(4 * r + c)] = tr.kf.covariance()(r, c);
    e.last_detection = tr.last_detection;
    e.coasting = tr.missed;
    e.detection = tr.detection;
    published_.push_back(e);
  }
  return published_;
}

}  // namespace augur::sim
