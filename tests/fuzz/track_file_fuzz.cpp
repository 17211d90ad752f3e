// track_file_fuzz.cpp: libFuzzer target: `augur publish-tracks --format obsmat|trajnet|csv`'s
// reader (read_track_file: parse, check, split at gaps, resample) on arbitrary file bytes, under
// options drawn from the first bytes (any --fps and --hz the CLI accepts, gaps on or off).
// Only TrackFileError may escape, naming the file; the frames it returns come in increasing
// time, each with its agents sorted and distinct, and every figure finite.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "fuzz_support.hpp"
#include "track_files.hpp"

namespace {

namespace cli = augur::cli;

/// What `--fps` and `--hz` might be given: ordinary rates, and extremes the CLI accepts (> 0).
constexpr double kRates[] = {1.0, 2.5, 10.0, 25.0, 1e-3, 1e-300, 1e300, 0.7};
/// A file of at most a few kilobytes must not become more samples than this.
constexpr std::size_t kMostSamples = 1000000;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 3) return 0;
  const cli::TrackFileFormat format = static_cast<cli::TrackFileFormat>(data[0] % 3);
  cli::TrackFileOptions options;
  options.fps = format == cli::TrackFileFormat::kCsv ? 0.0 : kRates[data[1] % 8];
  options.hz = data[1] & 0x80 ? kRates[(data[2] >> 4) % 8] : 0.0;
  options.max_gap_s = data[2] & 1 ? 0.0 : (data[2] & 0x0e) * 0.5;
  options.max_samples = 100000;  // the fuzzer's memory and speed; the CLI's limit is larger
  const std::string file_name = "fuzz/tracks.txt";
  std::istringstream in(std::string(reinterpret_cast<const char*>(data) + 3, size - 3));
  try {
    const auto frames = cli::read_track_file(in, file_name, format, options);
    augur::fuzz::require(!frames.empty(), "a file with samples gives frames");
    std::size_t samples = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const cli::TrackFrame& frame = frames[k];
      augur::fuzz::require(std::isfinite(frame.t) && frame.t >= 0, "frame times are finite, >= 0",
                           std::to_string(frame.t));
      // publish-tracks stamps each frame with dds::time_from_seconds (an int32 of seconds).
      augur::fuzz::require(frame.t <= cli::kMaxTrackTimeS, "a frame time fits a DDS stamp",
                           std::to_string(frame.t));
      if (k > 0) augur::fuzz::require(frame.t > frames[k - 1].t, "frames in increasing time");
      augur::fuzz::require(!frame.tracks.empty(), "a frame has at least one track");
      for (std::size_t i = 0; i < frame.tracks.size(); ++i) {
        const cli::TrackSample& track = frame.tracks[i];
        if (i > 0) {
          augur::fuzz::require(track.agent_id > frame.tracks[i - 1].agent_id,
                               "a frame's agents are sorted and distinct");
        }
        augur::fuzz::require(std::isfinite(track.x) && std::isfinite(track.y) &&
                                 std::isfinite(track.vx) && std::isfinite(track.vy),
                             "positions and velocities are finite",
                             std::to_string(track.vx) + " " + std::to_string(track.vy));
      }
      samples += frame.tracks.size();
    }
    augur::fuzz::require(samples <= std::max(kMostSamples, options.max_samples),
                         "resampling stays within max_samples", std::to_string(samples));
  } catch (const cli::TrackFileError& error) {
    augur::fuzz::require(std::string(error.what()).rfind(file_name + ":", 0) == 0,
                         "a track file error names the file", error.what());
  }
  return 0;
}
