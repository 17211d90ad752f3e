// frame.hpp: what the simulator emits each sensor frame, and the sink interface that receives it.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "augur/sim/episode.hpp"
#include "augur/sim/laser.hpp"
#include "augur/sim/tracker.hpp"
#include "augur/sim/world.hpp"

namespace augur::sim {

/// The truth about the agent at a frame.
struct GroundTruthSample {
  /// The id of the track that follows the agent, so truth joins tracks and estimates by agent
  /// id; 0 while no track follows it. Episodes: the nearest confirmed track within 0.5 m.
  /// Continuous mode: the track fed by the agent's own detections (identity.hpp).
  std::uint64_t agent_id = 0;
  std::uint32_t agent = 1;     ///< the simulator's agent number, 1..K
  std::uint32_t instance = 0;  ///< continuous mode: behavior instances the agent has begun
  Pose2 pose;
  Vec2 velocity;               ///< m/s, world frame
  std::string behavior;        ///< "" while the agent stands still before its behavior
  double fraction = 0.0;       ///< distance driven / lap perimeter, capped to [0, 1]
};

/// What one agent did from `start` to `end` (simulated seconds) under one track id: a behavior
/// or "none" (pauses, aimless motion, the turn to a behavior's first leg). An agent's segments
/// tile its time; a change of behavior or of track id ends one (rt/augur/truth).
struct TruthSegment {
  std::uint32_t agent = 1;
  std::uint64_t track_id = 0;  ///< 0 while no track followed the agent
  std::string behavior;        ///< a behavior name, or "none"
  double start = 0.0, end = 0.0;
};

/// Per agent, at the end of a continuous run.
struct AgentSummary {
  std::uint32_t agent = 1;
  int behaviors_completed = 0;  ///< laps driven back to the start vertex
  int behaviors_abandoned = 0;  ///< laps given up after their time limit (timeout_per_metre)
  int placement_retries = 0;    ///< times no behavior fitted where the agent stood (it wandered on)
  int identity_switches =
      0;                ///< times the agent's track id changed to another id (a loss or a swap)
  int tracks_lost = 0;  ///< times the agent went from a track to none
  int frames = 0, frames_tracked = 0;
  std::set<std::uint64_t> track_ids;  ///< every track id that followed the agent
};

/// The run summary of continuous mode.
struct ContinuousSummary {
  double t_start = 0.0, t_end = 0.0;
  int frames = 0;
  std::vector<AgentSummary> agents;
  int identity_switches() const {
    int n = 0;
    for (const auto& a : agents) n += a.identity_switches;
    return n;
  }
};

/// A vertex the follower reached, with the truth and the odometry at that moment.
struct VertexArrival {
  std::size_t index = 0;  ///< waypoint index in the path (1 .. vertices)
  double t = 0.0;
  Pose2 truth;
  Pose2 odometry;
};

/// Summary of a finished episode.
struct EpisodeResult {
  bool completed = false;      ///< the lap, closing leg and end pause were all driven; false on the time limit or a stop
  double t_start = 0.0, t_end = 0.0;
  double distance = 0.0;       ///< m driven (truth)
  std::vector<VertexArrival> arrivals;
  Pose2 final_truth, final_odometry;
  int frames = 0, frames_tracked = 0;
  std::set<std::uint64_t> track_ids;  ///< ids of the tracks that followed the agent (1 unless it was lost)
};

/// One laser frame (10 Hz by default).
struct Frame {
  double t = 0.0;
  std::uint32_t episode = 0;
  const LaserScan* scan = nullptr;                       ///< valid during the call only
  const std::vector<TrackEstimate>* tracks = nullptr;    ///< valid during the call only
  GroundTruthSample truth;                               ///< episodes: the agent
  /// Continuous mode: every agent, in agent order (valid during the call only); null in episodes.
  const std::vector<GroundTruthSample>* agents = nullptr;
};

/// Receives the simulator's output (JSONL writer, DDS publisher, tests). Called on the
/// simulation thread.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void begin_episode(const EpisodeSpec& /*spec*/, double /*t*/) {}
  virtual void frame(const Frame& frame) = 0;
  virtual void end_episode(const EpisodeSpec& /*spec*/, const EpisodeResult& /*result*/) {}
  /// Continuous mode: agent `agent` placed behavior instance `spec` (spec.index: its instance
  /// number) at time t; it begins when the agent starts the first leg.
  virtual void begin_instance(std::uint32_t /*agent*/, const EpisodeSpec& /*spec*/, double /*t*/) {}
  /// Continuous mode: a truth segment has ended.
  virtual void segment(const TruthSegment& /*segment*/) {}
  /// Continuous mode: the run is over (after the last segments).
  virtual void end_run(const ContinuousSummary& /*summary*/) {}
};

}  // namespace augur::sim
