// identity.hpp: which track follows which agent, frame by frame, and how often an agent's track id
// changes.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "augur/sim/detector.hpp"
#include "augur/sim/tracker.hpp"

namespace augur::sim {

/// Joins the tracker's confirmed tracks to the simulated agents through the detections they fuse.
///
/// Each detection comes from the agent whose true centre is within `match_distance` of it (none
/// otherwise: clutter). A track belongs to the agent of the last detection it fused, and keeps
/// belonging to it while it coasts, so a short occlusion never takes the id from the agent.
/// An agent is followed by one of the confirmed tracks that belong to it: one fed this frame
/// before a coasting one, the one that followed it before over another, else the oldest (lowest
/// id).
///
/// Counted per agent, never hidden:
///  - an identity switch each time the agent is followed by an id other than the last id that
///    followed it (the tracker lost it and a new track picked it up, or a track jumped agents);
///  - a loss each time the agent goes from a track to none.
class TrackIdentities {
 public:
  explicit TrackIdentities(std::size_t agents, double match_distance = 0.3);

  /// One frame: the detections given to the tracker, the confirmed tracks it returned for them
  /// (TrackEstimate::detection indexes `detections`), and the agents' true centres. Returns the
  /// id of the track that follows each agent (0: none), in agent order.
  const std::vector<std::uint64_t>& update(const std::vector<Detection>& detections,
                                           const std::vector<TrackEstimate>& tracks,
                                           const std::vector<Vec2>& agents);

  const std::vector<std::uint64_t>& following() const { return following_; }
  int identity_switches(std::size_t agent) const { return switches_[agent]; }
  int losses(std::size_t agent) const { return losses_[agent]; }

 private:
  double match_distance_;
  std::map<std::uint64_t, std::size_t> owner_;  // track id -> agent index
  std::vector<std::uint64_t> following_;        // per agent, 0 = none
  std::vector<std::uint64_t> last_followed_;    // per agent, the last non-zero id
  std::vector<int> switches_, losses_;
};

}  // namespace augur::sim
