// track_files_test.cpp: obsmat, trajnet and csv track files read and resampled into frames, on
// small files written here whose expected frames are worked out by hand in the comments.
#include "track_files.hpp"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

namespace augur::cli {
namespace {

std::vector<TrackFrame> read(const std::string& text, TrackFileFormat format,
                             const TrackFileOptions& options, const std::string& name = "f.txt") {
  std::istringstream in(text);
  return read_track_file(in, name, format, options);
}

/// The message of the TrackFileError that reading `text` throws ("" when it reads fine).
std::string error_of(const std::string& text, TrackFileFormat format, TrackFileOptions options,
                     const std::string& name = "f.txt") {
  try {
    read(text, format, options, name);
  } catch (const TrackFileError& e) {
    return e.what();
  }
  return "";
}

void expect_sample(const TrackSample& sample, std::uint64_t id, double x, double y, double vx,
                   double vy) {
  EXPECT_EQ(sample.agent_id, id);
  EXPECT_NEAR(sample.x, x, 1e-12) << "agent " << id;
  EXPECT_NEAR(sample.y, y, 1e-12) << "agent " << id;
  EXPECT_NEAR(sample.vx, vx, 1e-12) << "agent " << id;
  EXPECT_NEAR(sample.vy, vy, 1e-12) << "agent " << id;
}

TEST(TrackFileFormat, NamesTheThreeLayouts) {
  EXPECT_EQ(track_file_format("obsmat"), TrackFileFormat::kObsmat);
  EXPECT_EQ(track_file_format("trajnet"), TrackFileFormat::kTrajnet);
  EXPECT_EQ(track_file_format("csv"), TrackFileFormat::kCsv);
  EXPECT_FALSE(track_file_format("jsonl").has_value());
}

// obsmat: frame id x z y vx vz vy in scientific notation; y is the fifth column, z (height) and
// vz are ignored; the velocity is the file's. Frames 10 and 11 at 10 fps are t = 1.0 and 1.1 s.
TEST(TrackFiles, ObsmatTakesGroundPlaneColumnsAndFileVelocity) {
  const std::string text =
      "1.0000000e+01 1.0000000e+00 1.0000000e+00 1.7000000e+00 2.0000000e+00 5.0000000e-01 "
      "9.0000000e+00 -2.5000000e-01\n"
      "1.1000000e+01 1.0000000e+00 1.0500000e+00 1.7000000e+00 1.9750000e+00 5.0000000e-01 "
      "9.0000000e+00 -2.5000000e-01\n"
      "1.1000000e+01 2.0000000e+00 3.0 1.7 4.0 0.0 0.0 0.0\n";
  const auto frames = read(text, TrackFileFormat::kObsmat, {10, 0, 0});
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[0].t, 1.0);
  ASSERT_EQ(frames[0].tracks.size(), 1u);
  expect_sample(frames[0].tracks[0], 1, 1.0, 2.0, 0.5, -0.25);
  EXPECT_DOUBLE_EQ(frames[1].t, 1.1);
  ASSERT_EQ(frames[1].tracks.size(), 2u);
  expect_sample(frames[1].tracks[0], 1, 1.05, 1.975, 0.5, -0.25);
  expect_sample(frames[1].tracks[1], 2, 3.0, 4.0, 0.0, 0.0);
}

// trajnet, comma or whitespace separated, no velocity: finite differences of the positions.
// Agent 5 at t = 0, 1, 2 s (frames 0, 10, 20 at 10 fps), x = 0, 1, 3:
//   vx(0) = (1 - 0) / 1 = 1, vx(1) = (3 - 0) / 2 = 1.5, vx(2) = (3 - 1) / 1 = 2.
// Agent 6 has one sample (t = 1 s): velocity 0. Frames are sorted by agent id.
TEST(TrackFiles, TrajnetVelocityFromFiniteDifferences) {
  const std::string text =
      "0,5,0,0\n"
      "10 6 7 8\n"
      "10\t5\t1\t0\n"
      "\n"
      "# a comment\n"
      "20, 5, 3, 0\n";
  const auto frames = read(text, TrackFileFormat::kTrajnet, {10, 0, 0});
  ASSERT_EQ(frames.size(), 3u);
  expect_sample(frames[0].tracks.at(0), 5, 0, 0, 1, 0);
  ASSERT_EQ(frames[1].tracks.size(), 2u);
  expect_sample(frames[1].tracks[0], 5, 1, 0, 1.5, 0);
  expect_sample(frames[1].tracks[1], 6, 7, 8, 0, 0);
  expect_sample(frames[2].tracks.at(0), 5, 3, 0, 2, 0);
  EXPECT_DOUBLE_EQ(frames[2].t, 2.0);
}

// csv: columns in any order, names in any case, extra columns ignored, t in seconds.
TEST(TrackFiles, CsvFindsColumnsByHeaderName) {
  const std::string text =
      "label,Y,x,ID,t,vy,vx\n"
      "walker,2.5,1.5,4,0.5,-1,0.25\n"
      "walker,3.5,1.75,4,1.5,-1,0.25\n";
  const auto frames = read(text, TrackFileFormat::kCsv, {});
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_DOUBLE_EQ(frames[0].t, 0.5);
  expect_sample(frames[0].tracks.at(0), 4, 1.5, 2.5, 0.25, -1);
  EXPECT_DOUBLE_EQ(frames[1].t, 1.5);
  expect_sample(frames[1].tracks.at(0), 4, 1.75, 3.5, 0.25, -1);
}

// --hz 4: grid t = k / 4. Agent 1 goes (0,0) at 0 s, (1,2) at 1 s, (1,2) at 2 s: 9 samples,
// positions linear in between; velocities central differences over 0.5 s inside, one-sided
// over 0.25 s at the ends:
//   t 0: (0.25 - 0)/0.25 = 1, (0.5 - 0)/0.25 = 2    t 0.25: (0.5 - 0)/0.5 = 1, (1 - 0)/0.5 = 2
//   t 1: (1 - 0.75)/0.5 = 0.5, (2 - 1.5)/0.5 = 1     t 1.25 .. 2: 0, 0
// Agent 2 goes x = 10 (t - 0.1) from t = 0.1 to 0.6 s: on the grid at 0.25 (x 1.5) and 0.5 (x 4),
// velocity (4 - 1.5) / 0.25 = 10 at both (one-sided: a piece of two samples).
TEST(TrackFiles, ResamplesToTheGridWithFiniteDifferences) {
  const std::string text =
      "t,id,x,y\n"
      "0,1,0,0\n"
      "0.1,2,0,0\n"
      "0.6,2,5,0\n"
      "1,1,1,2\n"
      "2,1,1,2\n";
  const auto frames = read(text, TrackFileFormat::kCsv, {0, 4, 0});
  ASSERT_EQ(frames.size(), 9u);
  for (std::size_t k = 0; k < frames.size(); ++k) EXPECT_DOUBLE_EQ(frames[k].t, k * 0.25);
  expect_sample(frames[0].tracks.at(0), 1, 0, 0, 1, 2);
  ASSERT_EQ(frames[1].tracks.size(), 2u);
  expect_sample(frames[1].tracks[0], 1, 0.25, 0.5, 1, 2);
  expect_sample(frames[1].tracks[1], 2, 1.5, 0, 10, 0);
  ASSERT_EQ(frames[2].tracks.size(), 2u);
  expect_sample(frames[2].tracks[0], 1, 0.5, 1, 1, 2);
  expect_sample(frames[2].tracks[1], 2, 4, 0, 10, 0);
  ASSERT_EQ(frames[3].tracks.size(), 1u);
  expect_sample(frames[3].tracks[0], 1, 0.75, 1.5, 1, 2);
  expect_sample(frames[4].tracks.at(0), 1, 1, 2, 0.5, 1);
  expect_sample(frames[5].tracks.at(0), 1, 1, 2, 0, 0);
  expect_sample(frames[8].tracks.at(0), 1, 1, 2, 0, 0);
}

// With a velocity in the file, resampling interpolates it too: vx 0 at 0 s and 1 at 1 s give
// 0.5 at 0.5 s (obsmat, frames 0 and 25 at 25 fps, --hz 2).
TEST(TrackFiles, ResamplingInterpolatesFileVelocity) {
  const std::string text =
      "0 3 0 0 0 0 0 2\n"
      "25 3 1 0 1 1 0 0\n";
  const auto frames = read(text, TrackFileFormat::kObsmat, {25, 2, 0});
  ASSERT_EQ(frames.size(), 3u);
  expect_sample(frames[0].tracks.at(0), 3, 0, 0, 0, 2);
  expect_sample(frames[1].tracks.at(0), 3, 0.5, 0.5, 0.5, 1);
  expect_sample(frames[2].tracks.at(0), 3, 1, 1, 1, 0);
}

// The default gap threshold is 3 times the median interval. Agent 1 at t = 0, 1, 2, 3, 7, 8 with
// x = t, except x = 10, 11 after the gap: intervals 1, 1, 1, 4, 1 (median 1, threshold 3), so the
// 4 s gap splits the track: --hz 1 gives frames 0, 1, 2, 3, 7, 8 only, and the velocity at 3 is
// (3 - 2) / 1 = 1 (one-sided), not (10 - 2) / 5 across the gap; at 7 it is (11 - 10) / 1 = 1.
TEST(TrackFiles, GapLongerThanThreeIntervalsEndsTheTrack) {
  const std::string text = "0 1 0 0\n1 1 1 0\n2 1 2 0\n3 1 3 0\n7 1 10 0\n8 1 11 0\n";
  const auto frames = read(text, TrackFileFormat::kTrajnet, {1, 1, 0});
  ASSERT_EQ(frames.size(), 6u);
  const double times[] = {0, 1, 2, 3, 7, 8};
  for (std::size_t k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(frames[k].t, times[k]);
  expect_sample(frames[3].tracks.at(0), 1, 3, 0, 1, 0);
  expect_sample(frames[4].tracks.at(0), 1, 10, 0, 1, 0);
}

// A gap of exactly 3 intervals is not split: t = 0, 1, 2, 5 (intervals 1, 1, 3; median 1) at
// --hz 1 gives 6 frames, x(4) = 2 + (4 - 2) / 3 * (5 - 2) = 4. --max-gap 2 splits it: 4 frames.
TEST(TrackFiles, GapOfThreeIntervalsIsInterpolatedAndMaxGapOverrides) {
  const std::string text = "0 1 0 0\n1 1 1 0\n2 1 2 0\n5 1 5 0\n";
  const auto frames = read(text, TrackFileFormat::kTrajnet, {1, 1, 0});
  ASSERT_EQ(frames.size(), 6u);
  expect_sample(frames[4].tracks.at(0), 1, 4, 0, 1, 0);
  EXPECT_EQ(read(text, TrackFileFormat::kTrajnet, {1, 1, 2}).size(), 4u);
}

// The median of an even number of intervals is the mean of the middle two: 1, 2, 3, 10 -> 2.5.
TEST(TrackFiles, GapThresholdIsThreeMedianIntervals) {
  std::istringstream in("0 1 0 0\n1 1 0 0\n3 1 0 0\n6 1 0 0\n16 1 0 0\n");
  const auto points = read_track_points(in, "f", TrackFileFormat::kTrajnet, {1, 0, 0});
  EXPECT_DOUBLE_EQ(gap_threshold(points, {1, 0, 0}), 7.5);
  EXPECT_DOUBLE_EQ(gap_threshold(points, {1, 0, 4}), 4.0);
}

TEST(TrackFiles, BadLinesNameTheFileAndLine) {
  const TrackFileOptions fps{25, 0, 0};
  EXPECT_EQ(error_of("# header\n\n1 2 3 4 5\n", TrackFileFormat::kObsmat, fps, "walk.txt"),
            "walk.txt:3: expected 8 columns (frame id x z y vx vz vy), found 5");
  EXPECT_EQ(error_of("1 2 3\n", TrackFileFormat::kTrajnet, fps),
            "f.txt:1: expected 4 columns (frame id x y), found 3");
  EXPECT_EQ(error_of("1 2 3 4\n2 2 abc 4\n", TrackFileFormat::kTrajnet, fps),
            "f.txt:2: column 3 (x): 'abc' is not a number");
  EXPECT_EQ(error_of("1 2 nan 4\n", TrackFileFormat::kTrajnet, fps),
            "f.txt:1: column 3 (x) is NaN");
  EXPECT_EQ(error_of("1 2 3 inf\n", TrackFileFormat::kTrajnet, fps),
            "f.txt:1: column 4 (y) is not finite (inf)");
  EXPECT_EQ(error_of("-1 2 3 4\n", TrackFileFormat::kTrajnet, fps),
            "f.txt:1: column 1 (frame): -1 is negative");
  EXPECT_EQ(error_of("1 2.5 3 4\n", TrackFileFormat::kTrajnet, fps),
            "f.txt:1: column 2 (id): 2.5 is not a non-negative integer");
  EXPECT_EQ(error_of("1 1 0 0\n", TrackFileFormat::kTrajnet, fps), "");
  EXPECT_EQ(error_of("", TrackFileFormat::kTrajnet, fps), "f.txt: no track samples");
  EXPECT_EQ(error_of("# only a comment\n", TrackFileFormat::kTrajnet, fps),
            "f.txt: no track samples");
}

TEST(TrackFiles, CsvErrors) {
  EXPECT_EQ(error_of("t,id,x\n0,1,2\n", TrackFileFormat::kCsv, {}, "w.csv"),
            "w.csv:1: the header names no 'y' column (expected t, id, x, y and optionally vx, vy)");
  EXPECT_EQ(error_of("t,id,x,y,vx\n", TrackFileFormat::kCsv, {}, "w.csv"),
            "w.csv:1: the header names 'vx' but not 'vy'");
  EXPECT_EQ(error_of("t,id,x,y,x\n", TrackFileFormat::kCsv, {}, "w.csv"),
            "w.csv:1: the header names 'x' twice");
  EXPECT_EQ(error_of("t,id,x,y\n0,1,2\n", TrackFileFormat::kCsv, {}, "w.csv"),
            "w.csv:2: expected 4 columns as the header on line 1 names, found 3");
  EXPECT_EQ(error_of("t,id,x,y\n-0.5,1,2,3\n", TrackFileFormat::kCsv, {}, "w.csv"),
            "w.csv:2: column 1 (t): -0.5 is negative");
  // Time going backwards within one agent (other agents in between do not matter).
  EXPECT_EQ(error_of("t,id,x,y\n1,7,0,0\n2,7,0,0\n0.5,8,0,0\n1.5,7,0,0\n", TrackFileFormat::kCsv,
                     {}, "w.csv"),
            "w.csv:5: time 1.5 s of agent 7 is not after 2 s on line 3 (an agent's samples must "
            "come in increasing time)");
  EXPECT_EQ(error_of("t,id,x,y\n1,7,0,0\n1,7,0,0\n", TrackFileFormat::kCsv, {}, "w.csv"),
            "w.csv:3: time 1 s of agent 7 is not after 1 s on line 2 (an agent's samples must "
            "come in increasing time)");
}

}  // namespace
}  // namespace augur::cli
