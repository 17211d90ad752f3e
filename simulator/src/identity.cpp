// identity.cpp: track-to-agent attribution through the detections, with switch and loss counts.
#include "augur/sim/identity.hpp"

#include <limits>

namespace augur::sim {

TrackIdentities::TrackIdentities(std::size_t agents, double match_distance)
    : match_distance_(match_distance),
      following_(agents, 0),
      last_followed_(agents, 0),
      switches_(agents, 0),
      losses_(agents, 0) {}

const std::vector<std::uint64_t>& TrackIdentities::update(const std::vector<Detection>& detections,
                                                          const std::vector<TrackEstimate>& tracks,
                                                          const std::vector<Vec2>& agents) {
  constexpr std::size_t kNoAgent = std::numeric_limits<std::size_t>::max();
  // The agent behind each detection.
  std::vector<std::size_t> source(detections.size(), kNoAgent);
  for (std::size_t j = 0; j < detections.size(); ++j) {
    double best = match_distance_;
    for (std::size_t a = 0; a < agents.size(); ++a) {
      const double d = norm(detections[j].center - agents[a]);
      if (d <= best) {
        best = d;
        source[j] = a;
      }
    }
  }
  std::map<std::uint64_t, std::size_t> owner;  // only the tracks still alive
  for (const auto& track : tracks) {
    const auto known = owner_.find(track.id);
    std::size_t agent = known == owner_.end() ? kNoAgent : known->second;
    if (track.detection >= 0 && source[static_cast<std::size_t>(track.detection)] != kNoAgent)
      agent = source[static_cast<std::size_t>(track.detection)];
    if (agent != kNoAgent) owner[track.id] = agent;
  }
  owner_ = std::move(owner);
  for (std::size_t a = 0; a < agents.size(); ++a) {
    // Rank: fed this frame first, then the id that followed before, then the oldest.
    std::uint64_t chosen = 0;
    int chosen_rank = -1;
    for (const auto& track : tracks) {
      const auto it = owner_.find(track.id);
      if (it == owner_.end() || it->second != a) continue;
      const int rank = (track.coasting ? 0 : 2) + (track.id == following_[a] ? 1 : 0);
      if (rank > chosen_rank) {  // tracks come in id order, so ties keep the oldest
        chosen_rank = rank;
        chosen = track.id;
      }
    }
    if (chosen == 0 && following_[a] != 0) ++losses_[a];
    if (chosen != 0 && last_followed_[a] != 0 && chosen != last_followed_[a]) ++switches_[a];
    if (chosen != 0) last_followed_[a] = chosen;
    following_[a] = chosen;
  }
  return following_;
}

}  // namespace augur::sim
