// track_files.hpp: pedestrian-annotation track files (obsmat, trajnet, csv) read and resampled
// into time-ordered frames, as `augur publish-tracks --format` publishes them. Pure: no DDS.
#pragma once

#include <cstdint>
#include <istream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace augur::cli {

/// The layouts `augur publish-tracks --format` reads besides Augur's JSON Lines.
enum class TrackFileFormat {
  kObsmat,   ///< whitespace columns: frame id x z y vx vz vy (ETH/BIWI obsmat), metres
  kTrajnet,  ///< frame id x y, whitespace or comma separated
  kCsv,      ///< a header row naming t, id, x, y and optionally vx, vy (any order)
};

/// "obsmat", "trajnet" or "csv"; nothing for any other name.
std::optional<TrackFileFormat> track_file_format(std::string_view name);

/// A bad line (or a file without samples): what() is "FILE:LINE: message" ("FILE: message"
/// when no single line is at fault).
class TrackFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One annotated position of one agent, in seconds and metres.
struct TrackPoint {
  std::uint64_t agent_id = 0;
  double t = 0;
  double x = 0;
  double y = 0;
  bool has_velocity = false;  ///< vx, vy come from the file
  double vx = 0;
  double vy = 0;
  std::size_t line = 0;  ///< where it was read, for messages
};

/// The latest time a sample may have, in seconds: a DDS stamp holds int32 seconds.
inline constexpr double kMaxTrackTimeS = 2147483647.0;

/// The default TrackFileOptions::max_samples: 10^7 samples, about 0.5 GB of frames.
inline constexpr std::size_t kMaxResampledSamples = 10000000;

struct TrackFileOptions {
  /// Frames per second: t = frame / fps. Required (> 0) for obsmat and trajnet; pass 1 when
  /// the frame column already holds seconds. Not used for csv, whose t column is seconds.
  double fps = 0;
  /// Resample every track to this rate (> 0), on the grid t = k / hz; 0 keeps the file's samples.
  double hz = 0;
  /// A track whose consecutive samples are more than this many seconds apart ends at the first
  /// and starts again at the second; nothing is made up in between. 0: three times the median
  /// interval between consecutive samples of one agent in the file.
  double max_gap_s = 0;
  /// At most this many samples come out of resampling (all agents together): a file whose times
  /// and --hz would make more is refused rather than filling memory. 0: no resampling limit.
  std::size_t max_samples = kMaxResampledSamples;
};

/// One tracked agent in one output frame.
struct TrackSample {
  std::uint64_t agent_id = 0;
  double x = 0;
  double y = 0;
  double vx = 0;
  double vy = 0;
};

/// Every agent's sample at one time, sorted by agent id.
struct TrackFrame {
  double t = 0;
  std::vector<TrackSample> tracks;
};

/// Reads every sample of `in` (named `file_name` in errors). Blank lines and lines starting with
/// '#' are skipped. Samples of one agent must come in increasing time.
/// @throws TrackFileError naming the file and line of the first bad line.
std::vector<TrackPoint> read_track_points(std::istream& in, const std::string& file_name,
                                          TrackFileFormat format, const TrackFileOptions& options);

/// The points as frames in time order: each agent's track is split at gaps longer than the
/// gap threshold, resampled when options.hz > 0 (positions interpolated linearly; velocity
/// interpolated from the file when it has one, else from finite differences of the positions:
/// central inside a piece, one-sided at its ends, 0 for a piece of one sample), then the samples
/// of every agent that share a time form one frame.
/// @throws TrackFileError "LINE: message" (the line of the piece at fault) when resampling would
///         make more than options.max_samples samples, a time is beyond the grid, or a
///         position or velocity it computes is not finite.
std::vector<TrackFrame> track_frames(std::vector<TrackPoint> points,
                                     const TrackFileOptions& options);

/// The gap threshold that track_frames uses for `points`: options.max_gap_s when set, else
/// three times the median interval between consecutive samples of one agent (infinite when no
/// agent has two samples).
double gap_threshold(const std::vector<TrackPoint>& points, const TrackFileOptions& options);

/// read_track_points then track_frames; @throws TrackFileError ("FILE: no track samples" for a
/// file without any, "FILE: resampling at H Hz leaves no samples" when every track is shorter
/// than one interval of the grid).
std::vector<TrackFrame> read_track_file(std::istream& in, const std::string& file_name,
                                        TrackFileFormat format, const TrackFileOptions& options);

}  // namespace augur::cli
