// recording_lines.hpp: the JSON Lines recordings the CLI reads, line by line: `augur record`
// files (and bare TrackArray lines) for replay and publish-tracks, and `augur-sim record` files
// for encode. Pure: no DDS, no files.
#pragma once

#include <cstddef>
#include <istream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "augur/core/encoder.hpp"

namespace augur::cli {

/// A line that is not what a recording holds: what() says why, without the file and line (the
/// caller names them).
class RecordingLineError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Recorded times are at most this many seconds after the first (about 31 years): replay paces
/// its samples by them, and a longer wait cannot be expressed in its clock.
inline constexpr double kMaxRecordedTimeS = 1e9;

/// One line of an `augur record` file: {"topic", "time_ns", "sample"}, or a bare TrackArray
/// ({"header": {"stamp": ...}, "tracks": [...]}, topic "tracks", timed by its stamp).
struct RecordedLine {
  std::string topic;
  nlohmann::json sample;
  double time_s = 0;  ///< finite, in [0, kMaxRecordedTimeS]
};

/// Parses one line; nothing for an empty line.
/// @throws RecordingLineError "not JSON", or "neither a recorded line {...} nor a TrackArray
///         (why)" naming the field at fault.
std::optional<RecordedLine> parse_recorded_line(const std::string& text);

/// One agent's track in one episode of an `augur-sim record` file.
struct EpisodeTrack {
  long long episode = 0;
  std::string behavior;
  std::vector<augur::TrackSample> samples;
};

/// What `augur encode` takes from an `augur-sim record` file.
struct SimRecording {
  std::map<std::pair<long long, long long>, EpisodeTrack> tracks;  ///< by (episode, agent id)
  std::set<long long> completed;                                   ///< episodes that completed
};

/// Reads the "episode", "episode_end" and "track" lines of an `augur-sim record` file named
/// `path` in errors; other line types are skipped.
/// @throws augur::Error [augur.cli.607] naming the file and line of the first bad line.
SimRecording read_sim_recording(std::istream& in, const std::string& path);

}  // namespace augur::cli
