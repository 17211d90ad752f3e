// truth_segments.cpp: the segment boundaries of one agent's truth.
#include "augur/sim/truth_segments.hpp"

namespace augur::sim {

TruthSegmenter::TruthSegmenter(std::uint32_t agent, double t0, std::string behavior,
                               std::uint64_t track_id) {
  current_.agent = agent;
  current_.track_id = track_id;
  current_.behavior = std::move(behavior);
  current_.start = current_.end = t0;
}

std::optional<TruthSegment> TruthSegmenter::set(double t, const std::string& behavior,
                                                std::uint64_t track_id) {
  if (behavior == current_.behavior && track_id == current_.track_id) return std::nullopt;
  if (t <= current_.start) {  // nothing happened under the old label: relabel
    current_.behavior = behavior;
    current_.track_id = track_id;
    return std::nullopt;
  }
  TruthSegment ended = current_;
  ended.end = t;
  current_.behavior = behavior;
  current_.track_id = track_id;
  current_.start = current_.end = t;
  return ended;
}

TruthSegment TruthSegmenter::finish(double t) const {
  TruthSegment ended = current_;
  ended.end = t;
  return ended;
}

}  // namespace augur::sim
