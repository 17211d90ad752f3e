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
  /// The id of the track that follows the agent (the nearest confirmed track within 0.5 m), so
  /// truth joins tracks and estimates by agent id; 0 while no track follows it.
  std::uint64_t agent_id = 0;
  Pose2 pose;
  Vec2 velocity;               ///< m/s, world frame
  std::string behavior;        ///< "" while the agent stands still before its behavior
  double fraction = 0.0;       ///< distance driven / lap perimeter, capped to [0, 1]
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
  GroundTruthSample truth;
};

/// Receives the simulator's output (JSONL writer, DDS publisher, tests). Called on the
/// simulation thread.
class FrameSink {
 public:
  virtual ~FrameSink() = default;
  virtual void begin_episode(const EpisodeSpec& /*spec*/, double /*t*/) {}
  virtual void frame(const Frame& frame) = 0;
  virtual void end_episode(const EpisodeSpec& /*spec*/, const EpisodeResult& /*result*/) {}
};

}  // namespace augur::sim
