// truth_segments.hpp: cuts one agent's timeline into truth segments (behavior or none, under one
// track id).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "augur/sim/frame.hpp"

namespace augur::sim {

/// One agent's timeline as consecutive segments: the label (behavior, track id) is set whenever
/// either part may have changed, and a change ends the segment under way at that time and begins
/// the next one there, so segments tile the time with no gap and no overlap. A label that changes
/// twice at the same instant leaves no empty segment: the later label wins.
class TruthSegmenter {
 public:
  TruthSegmenter(std::uint32_t agent, double t0, std::string behavior = "none",
                 std::uint64_t track_id = 0);

  /// The label from time t on. Returns the segment that ended at t, if the label changed.
  std::optional<TruthSegment> set(double t, const std::string& behavior, std::uint64_t track_id);
  /// Ends the segment under way at t (the end of the run).
  TruthSegment finish(double t) const;
  const TruthSegment& current() const { return current_; }

 private:
  TruthSegment current_;
};

}  // namespace augur::sim
