// estimate_array_system_test.cpp: likelihood arrays carry exactly the single estimates, per worker;
// with three workers each agent is scored once; `augur record` and `augur replay` carry the
// arrays.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "augur/core/encoder.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
// A named namespace: the server system tests are unity-batched, so file-local helpers of
// different files share one translation unit.
namespace estimate_arrays {

using nlohmann::json;

constexpr std::uint32_t kBothDomain = 193;
constexpr std::uint32_t kArrayOnlyDomain = 194;
constexpr std::uint32_t kSplitDomain = 195;
constexpr std::uint32_t kThreeWorkersDomain = 199;
constexpr std::uint32_t kRecordDomain = 200;
constexpr std::size_t kAgents = 8;
constexpr std::uint64_t kFrames = 125;    // 12 legs of 10 frames and a few more
constexpr std::uint64_t kLegFrames = 10;  // frames per straight leg
constexpr double kFrameStep = 0.1;        // s of sensor time between frames
constexpr double kFirstStamp = 2000.0;

/// Two heading-change models, so that every estimate carries two scores. Their expected lengths
/// are long enough that no episode restarts (at 2 T_i) within the frames sent.
void write_array_test_models(const TempDir& models) {
  write_model(models.file("square.json"),
              {"square", {{"name", "heading_change"}}, 2, 12, 51, 20.0});
  write_model(models.file("zigzag.json"),
              {"zigzag", {{"name", "heading_change"}}, 3, 12, 52, 30.0});
}

/// `agents` agents (kAgents unless said) driving straight legs of kLegFrames frames at 0.5 m/s,
/// turning +90° and back, each from its own heading; the same heading-change encoder augurd runs
/// says in which frames an agent's track completes an event (one estimate each in the episodes
/// mode).
class ZigzagFleet {
 public:
  explicit ZigzagFleet(std::size_t agents = kAgents)
      : encoders_(agents, TrackEncoder(TrackEncoderParams{})), x_(agents, 0.0), y_(agents, 0.0) {}
  static double stamp(std::uint64_t frame) { return kFirstStamp + frame * kFrameStep; }
  /// The tracks of `frame`; adds to `events` the agents whose estimate this frame triggers.
  std::vector<TestBus::TrackState> frame(std::uint64_t frame, std::size_t& events) {
    std::vector<TestBus::TrackState> tracks;
    for (std::size_t a = 0; a < encoders_.size(); ++a) {
      const double pi = 3.14159265358979323846;
      const double heading = static_cast<double>(a) * 10.0 * pi / 180.0 +
                             ((frame / kLegFrames) % 2 == 0 ? 0.0 : pi / 2);
      TestBus::TrackState track{agent_id(a), 0, 0, 0.5 * std::cos(heading),
                                0.5 * std::sin(heading)};
      track.x = x_[a];
      track.y = y_[a];
      x_[a] += track.vx * kFrameStep;
      y_[a] += track.vy * kFrameStep;
      if (encoders_[a].observe(
              {seen_by_augurd(stamp(frame)), track.x, track.y, track.vx, track.vy})) {
        ++events;
      }
      tracks.push_back(track);
    }
    return tracks;
  }
  static std::uint64_t agent_id(std::size_t a) { return 301 + a; }
  /// `stamp_s` as augurd's encoder gets it: TestBus::publish_tracks's whole nanoseconds, read
  /// back as sec + nanosec * 1e-9.
  static double seen_by_augurd(double stamp_s) {
    const long long nanoseconds = std::llround(stamp_s * 1e9);
    return static_cast<std::int32_t>(nanoseconds / 1000000000) +
           static_cast<std::uint32_t>(nanoseconds % 1000000000) * 1e-9;
  }

 private:
  std::vector<TrackEncoder> encoders_;
  std::vector<double> x_;
  std::vector<double> y_;
};

/// A sample as received, with the writer that wrote it (each augurd worker has its own).
struct FromWriter {
  json sample;
  dds_instance_handle_t writer = 0;
};

/// The test's own lossless readers of both estimate topics on the bus's participant.
class EstimateTopicReaders {
 public:
  explicit EstimateTopicReaders(const dds::Participant& participant) {
    const dds::Qos lossless = dds::lossless_reader_qos();
    singles_reader_ = dds::check(
        dds_create_reader(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
            lossless.get(), nullptr),
        "reader(likelihoods)");
    arrays_reader_ = dds::check(
        dds_create_reader(participant.handle(),
                          participant.topic(&augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                                            dds::kLikelihoodArraysTopic),
                          lossless.get(), nullptr),
        "reader(likelihood_arrays)");
  }
  /// Matched writers of rt/augur/likelihood_arrays and of rt/augur/likelihoods.
  int array_writers() const { return matched(arrays_reader_); }
  int single_writers() const { return matched(singles_reader_); }
  void take() {
    take_from(singles_reader_, singles, [](const void* sample) {
      return dds::to_json(*static_cast<const dds::BehaviorEstimate*>(sample));
    });
    take_from(arrays_reader_, arrays, [](const void* sample) {
      return dds::to_json(*static_cast<const dds::BehaviorEstimateArray*>(sample));
    });
  }
  std::size_t estimates_in_arrays() const {
    std::size_t count = 0;
    for (const FromWriter& array : arrays) count += array.sample.at("estimates").size();
    return count;
  }

  std::vector<FromWriter> singles;
  std::vector<FromWriter> arrays;

 private:
  static int matched(dds_entity_t reader) {
    dds_subscription_matched_status_t status{};
    dds_get_subscription_matched_status(reader, &status);
    return static_cast<int>(status.current_count);
  }
  template <class ToJson>
  static void take_from(dds_entity_t reader, std::vector<FromWriter>& into, const ToJson& to_json) {
    while (true) {
      void* samples[64] = {};
      dds_sample_info_t infos[64];
      const int taken = dds_take(reader, samples, infos, 64, 64);
      if (taken <= 0) return;
      for (int i = 0; i < taken; ++i) {
        if (infos[i].valid_data) into.push_back({to_json(samples[i]), infos[i].publication_handle});
      }
      dds_return_loan(reader, samples, taken);
      if (taken < 64) return;
    }
  }
  dds_entity_t singles_reader_ = 0;
  dds_entity_t arrays_reader_ = 0;
};

/// Publishes the fleet's frames; after each frame that triggers estimates, waits until `received`
/// says that all of them so far have arrived, so that no two frames with estimates are ever in
/// one input message. Returns the number of estimates the encoder predicts.
template <class Received>
std::size_t drive_fleet(TestBus& bus, EstimateTopicReaders& readers, const Received& received,
                        const Daemon& daemon, std::size_t agents = kAgents,
                        std::uint64_t frames = kFrames) {
  ZigzagFleet fleet(agents);
  std::size_t expected = 0;
  for (std::uint64_t frame = 0; frame < frames; ++frame) {
    std::size_t events = 0;
    const auto tracks = fleet.frame(frame, events);
    bus.publish_tracks(tracks, ZigzagFleet::stamp(frame));
    expected += events;
    if (events == 0) continue;
    const bool arrived = eventually(
        [&] {
          readers.take();
          return received() >= expected;
        },
        15s);
    EXPECT_TRUE(arrived) << "frame " << frame << ": " << received() << " of " << expected
                         << " estimates\n"
                         << daemon.log();
    if (!arrived) break;
  }
  // Anything beyond the prediction would still be on its way: give it time to show.
  std::this_thread::sleep_for(300ms);
  readers.take();
  return expected;
}

std::vector<std::string> sorted_dumps(const std::vector<json>& estimates) {
  std::vector<std::string> dumps;
  for (const json& estimate : estimates) dumps.push_back(estimate.dump());
  std::sort(dumps.begin(), dumps.end());
  return dumps;
}

// With "both", every estimate augurd publishes on rt/augur/likelihoods is in exactly one array on
// rt/augur/likelihood_arrays, field for field (the multisets are equal), and a worker writes one
// array per input message: for each frame, one array per worker that scored an agent of it,
// holding exactly that worker's estimates of the frame. (Episodes mode: one estimate per event,
// as many as the encoder run here predicts; two workers.)
TEST(EstimateArraySystem, ArraysCarryTheSameEstimatesOneArrayPerWorkerPerInputMessage) {
  TempDir models;
  write_array_test_models(models);
  std::vector<std::string> args = kEpisodeMode;
  args.insert(args.end(), {"--workers", "2", "--estimate-topics", "both"});
  Daemon daemon(kBothDomain, models.path(), args);
  TestBus bus(kBothDomain);
  EstimateTopicReaders readers(bus.participant());
  bus.wait_for_daemon();
  ASSERT_TRUE(eventually(
      [&] { return readers.array_writers() == 2 && readers.single_writers() == 2; }, 15s))
      << daemon.log();

  const std::size_t expected = drive_fleet(
      bus, readers, [&] { return std::min(readers.singles.size(), readers.estimates_in_arrays()); },
      daemon);
  ASSERT_GT(expected, 8 * kAgents);  // an event per leg and agent, give or take the first
  ASSERT_EQ(readers.singles.size(), expected) << daemon.log();
  ASSERT_EQ(readers.estimates_in_arrays(), expected) << daemon.log();

  // The same estimates, every field, as multisets.
  std::vector<json> singles;
  std::vector<json> in_arrays;
  for (const FromWriter& single : readers.singles) singles.push_back(single.sample);
  for (const FromWriter& array : readers.arrays) {
    for (const json& estimate : array.sample.at("estimates")) in_arrays.push_back(estimate);
  }
  EXPECT_EQ(sorted_dumps(in_arrays), sorted_dumps(singles));
  for (const json& estimate : singles) {
    EXPECT_EQ(estimate.at("scores").size(), 2u);
    EXPECT_EQ(estimate.at("header").at("frame_id"), "map");
  }

  // Per frame (stamp): the single estimates grouped by the worker (writer) that wrote them.
  std::map<std::string, std::map<dds_instance_handle_t, std::vector<json>>> by_frame;
  for (const FromWriter& single : readers.singles) {
    by_frame[single.sample.at("header").at("stamp").dump()][single.writer].push_back(single.sample);
  }
  std::map<std::string, std::vector<const FromWriter*>> arrays_by_frame;
  std::map<std::uint64_t, std::set<dds_instance_handle_t>> array_writers_of_agent;
  std::set<dds_instance_handle_t> array_writers;
  for (const FromWriter& array : readers.arrays) {
    const json& estimates = array.sample.at("estimates");
    ASSERT_FALSE(estimates.empty());
    // One input message, one frame: the header is the frame's, as in each element.
    for (const json& estimate : estimates) {
      EXPECT_EQ(estimate.at("header"), array.sample.at("header"));
      array_writers_of_agent[estimate.at("agent_id").get<std::uint64_t>()].insert(array.writer);
    }
    arrays_by_frame[array.sample.at("header").at("stamp").dump()].push_back(&array);
    array_writers.insert(array.writer);
  }
  EXPECT_EQ(array_writers.size(), 2u) << "the agents should be spread over both workers";
  for (const auto& [agent, writers] : array_writers_of_agent) {
    EXPECT_EQ(writers.size(), 1u) << "agent " << agent << "'s arrays come from one worker";
  }
  ASSERT_EQ(arrays_by_frame.size(), by_frame.size());
  std::size_t frames_on_both_workers = 0;
  for (const auto& [stamp, groups] : by_frame) {
    const auto& arrays = arrays_by_frame[stamp];
    ASSERT_EQ(arrays.size(), groups.size()) << "frame " << stamp << ": one array per worker";
    if (groups.size() == 2) ++frames_on_both_workers;
    // Each array holds exactly one worker's estimates of the frame.
    std::vector<std::vector<std::string>> from_singles;
    std::vector<std::vector<std::string>> from_arrays;
    for (const auto& [writer, estimates] : groups) from_singles.push_back(sorted_dumps(estimates));
    for (const FromWriter* array : arrays) {
      from_arrays.push_back(sorted_dumps(array->sample.at("estimates").get<std::vector<json>>()));
    }
    std::sort(from_singles.begin(), from_singles.end());
    std::sort(from_arrays.begin(), from_arrays.end());
    EXPECT_EQ(from_arrays, from_singles) << "frame " << stamp;
  }
  EXPECT_GT(frames_on_both_workers, 0u);

  // augurd counts estimates (once each, whichever topics carry them) and arrays.
  const json stats = bus.stats();
  EXPECT_EQ(stats.at("estimates_published").get<std::size_t>(), expected);
  EXPECT_EQ(stats.at("estimate_arrays_published").get<std::size_t>(), readers.arrays.size());
}

// An input message of 400 agents gives one worker some 400 estimates at each turn, well over
// WorkerPublisher::kMaxArrayBytes (64 KiB) of them: augurd splits them into several arrays, which
// together hold exactly the frame's single estimates (every field), so that no array meets
// augurd's 1 MiB sample limit and none is lost.
TEST(EstimateArraySystem, ALargeInputMessageIsSplitIntoSeveralArrays) {
  constexpr std::size_t kManyAgents = 400;
  TempDir models;
  write_array_test_models(models);
  std::vector<std::string> args = kEpisodeMode;
  args.insert(args.end(), {"--workers", "0", "--estimate-topics", "both"});
  Daemon daemon(kSplitDomain, models.path(), args);
  TestBus bus(kSplitDomain);
  EstimateTopicReaders readers(bus.participant());
  bus.wait_for_daemon();
  ASSERT_TRUE(eventually(
      [&] { return readers.array_writers() == 1 && readers.single_writers() == 1; }, 15s))
      << daemon.log();

  const std::size_t expected = drive_fleet(
      bus, readers, [&] { return std::min(readers.singles.size(), readers.estimates_in_arrays()); },
      daemon, kManyAgents, 3 * kLegFrames + 2);
  ASSERT_GE(expected, 2 * kManyAgents);  // at least two turns of every agent
  ASSERT_EQ(readers.singles.size(), expected) << daemon.log();
  ASSERT_EQ(readers.estimates_in_arrays(), expected) << daemon.log();

  std::map<std::string, std::vector<json>> singles_by_frame;
  for (const FromWriter& single : readers.singles) {
    singles_by_frame[single.sample.at("header").at("stamp").dump()].push_back(single.sample);
  }
  std::map<std::string, std::vector<json>> arrayed_by_frame;
  std::map<std::string, std::size_t> arrays_per_frame;
  for (const FromWriter& array : readers.arrays) {
    const std::string stamp = array.sample.at("header").at("stamp").dump();
    ++arrays_per_frame[stamp];
    for (const json& estimate : array.sample.at("estimates")) {
      arrayed_by_frame[stamp].push_back(estimate);
    }
  }
  ASSERT_EQ(arrayed_by_frame.size(), singles_by_frame.size());
  std::size_t split_frames = 0;
  for (const auto& [stamp, estimates] : singles_by_frame) {
    EXPECT_EQ(sorted_dumps(arrayed_by_frame[stamp]), sorted_dumps(estimates)) << "frame " << stamp;
    if (estimates.size() >= kManyAgents) {
      EXPECT_GE(arrays_per_frame[stamp], 2u)
          << "frame " << stamp << ": " << estimates.size() << " estimates in one array";
      ++split_frames;
    }
  }
  EXPECT_GE(split_frames, 2u);
  EXPECT_EQ(bus.stats().at("estimate_arrays_published").get<std::size_t>(), readers.arrays.size());
}

// With "array" augurd writes no single estimates, only arrays, one per input message with one
// worker (--workers 0), holding as many estimates as the encoder predicts; `augur watch --json
// --estimates array` prints each estimate of the arrays, as this test received them.
TEST(EstimateArraySystem, ArrayOnlyDaemonWritesArraysThatWatchReads) {
  TempDir models;
  TempDir logs;
  write_array_test_models(models);
  std::vector<std::string> args = kEpisodeMode;
  args.insert(args.end(), {"--workers", "0", "--estimate-topics", "array"});
  Daemon daemon(kArrayOnlyDomain, models.path(), args);
  TestBus bus(kArrayOnlyDomain);
  EstimateTopicReaders readers(bus.participant());
  bus.wait_for_daemon(15s, false);
  ASSERT_TRUE(eventually(
      [&] { return readers.array_writers() == 1 && readers.single_writers() == 0; }, 15s))
      << daemon.log();

  // The watch's reader is up once a writer of the array topic (this test's, never used) sees it
  // besides this test's own reader.
  const dds::Qos qos = dds::estimate_array_writer_qos();
  const dds_entity_t probe = dds::check(
      dds_create_writer(bus.participant().handle(),
                        bus.participant().topic(&augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                                                dds::kLikelihoodArraysTopic),
                        qos.get(), nullptr),
      "writer(probe)");
  // The count is known only once the frames are sent, so watch runs until its duration ends.
  Process watch({AUGUR_CLI_PATH, "watch", "--domain", std::to_string(kArrayOnlyDomain), "--json",
                 "--estimates", "array", "--duration", "25"},
                logs.file("watch.txt"));
  ASSERT_TRUE(eventually(
      [&] {
        dds_publication_matched_status_t status{};
        dds_get_publication_matched_status(probe, &status);
        return status.current_count >= 2;
      },
      15s))
      << watch.log();
  std::this_thread::sleep_for(500ms);  // the watch reader's side of discovery with augurd

  const std::size_t expected = drive_fleet(
      bus, readers, [&] { return readers.estimates_in_arrays(); }, daemon);
  ASSERT_GT(expected, 8 * kAgents);
  EXPECT_TRUE(readers.singles.empty());
  ASSERT_EQ(readers.estimates_in_arrays(), expected) << daemon.log();
  std::vector<json> in_arrays;
  for (const FromWriter& array : readers.arrays) {
    ASSERT_FALSE(array.sample.at("estimates").empty());
    for (const json& estimate : array.sample.at("estimates")) {
      EXPECT_EQ(estimate.at("header"), array.sample.at("header"));
      in_arrays.push_back(estimate);
    }
  }
  // One worker, one frame with events per input message: one array per such frame.
  std::set<std::string> frames;
  for (const json& estimate : in_arrays) frames.insert(estimate.at("header").at("stamp").dump());
  EXPECT_EQ(readers.arrays.size(), frames.size());
  const json stats = bus.stats();
  EXPECT_EQ(stats.at("estimates_published").get<std::size_t>(), expected);
  EXPECT_EQ(stats.at("estimate_arrays_published").get<std::size_t>(), readers.arrays.size());

  // Until its duration ends, the watch prints every estimate it has read, one per line.
  ASSERT_TRUE(eventually(
      [&] {
        const std::string printed = watch.log();
        return static_cast<std::size_t>(std::count(printed.begin(), printed.end(), '\n')) >=
               expected;
      },
      10s))
      << watch.log();
  watch.send(SIGTERM);
  watch.wait(10s);
  std::istringstream lines(watch.log());
  std::string line;
  std::vector<json> printed;
  while (std::getline(lines, line)) printed.push_back(json::parse(line));
  EXPECT_EQ(printed, in_arrays);  // in the order of the arrays, and within each
}

// A bad value of "estimate_topics" (or --estimate-topics) stops augurd before it starts, naming
// the setting, the source and the values allowed.
TEST(EstimateArraySystem, BadEstimateTopicsIsRefusedAtStart) {
  TempDir dir;
  write_file(dir.file("augurd.json"),
             R"({"models_dir": "/nonexistent", "estimate_topics": "arrays"})");
  const CommandResult from_file = run_daemon_to_exit({"--config", dir.file("augurd.json")});
  EXPECT_EQ(from_file.exit_code, 1);
  EXPECT_NE(from_file.err.find(dir.file("augurd.json") +
                               ": /estimate_topics: must be \"single\" (rt/augur/likelihoods), "
                               "\"array\" (rt/augur/likelihood_arrays) or \"both\" "
                               "[augur.server.104]"),
            std::string::npos)
      << from_file.err;
  const CommandResult from_flag =
      run_daemon_to_exit({"--models", dir.path(), "--estimate-topics", "none"});
  EXPECT_EQ(from_flag.exit_code, 1);
  EXPECT_NE(from_flag.err.find("<command line>: /estimate_topics: must be \"single\""),
            std::string::npos)
      << from_flag.err;
}

// With three workers every agent is scored by exactly one of them, exactly once per track: the
// single estimates are exactly those the encoder predicts, each agent's from one writer, and all
// three workers score; each track is counted once in tracks_received, and a rejected frame once.
TEST(EstimateArraySystem, ThreeWorkersScoreEachAgentOnceAndCountEachInputOnce) {
  constexpr std::size_t kFleet = 24;
  constexpr std::uint64_t kFleetFrames = 4 * kLegFrames + 2;
  TempDir models;
  write_array_test_models(models);
  std::vector<std::string> args = kEpisodeMode;
  args.insert(args.end(), {"--workers", "3"});
  Daemon daemon(kThreeWorkersDomain, models.path(), args);
  TestBus bus(kThreeWorkersDomain);
  EstimateTopicReaders readers(bus.participant());
  bus.wait_for_daemon();
  ASSERT_TRUE(eventually([&] { return readers.single_writers() == 3; }, 15s)) << daemon.log();
  EXPECT_EQ(bus.stats().at("workers"), 3);

  const std::size_t expected = drive_fleet(
      bus, readers, [&] { return readers.singles.size(); }, daemon, kFleet, kFleetFrames);
  ASSERT_GE(expected, 3 * kFleet);
  ASSERT_EQ(readers.singles.size(), expected) << daemon.log();
  std::map<std::uint64_t, std::set<dds_instance_handle_t>> writers_of_agent;
  std::set<dds_instance_handle_t> writers;
  for (const FromWriter& single : readers.singles) {
    writers_of_agent[single.sample.at("agent_id").get<std::uint64_t>()].insert(single.writer);
    writers.insert(single.writer);
  }
  EXPECT_EQ(writers_of_agent.size(), kFleet);
  for (const auto& [agent, its_writers] : writers_of_agent) {
    EXPECT_EQ(its_writers.size(), 1u) << "agent " << agent << " is scored by one worker";
  }
  EXPECT_EQ(writers.size(), 3u) << "the agents should be spread over the three workers";
  EXPECT_EQ(bus.stats().at("tracks_received").get<std::uint64_t>(), kFleet * kFleetFrames);

  // One frame above kMaxEntriesPerSample and one with an over-long frame id: each counted once.
  std::vector<TestBus::TrackState> too_many(4097, TestBus::TrackState{1, 0, 0, 0, 0});
  for (std::size_t i = 0; i < too_many.size(); ++i) too_many[i].agent_id = 10000 + i;
  bus.publish_tracks_raw(too_many, 9000, 0);
  bus.publish_tracks_raw({TestBus::TrackState{1, 0, 0, 0, 0}}, 9000, 0, std::string(300, 'f'));
  json rejected;
  EXPECT_TRUE(eventually(
      [&] {
        rejected = bus.stats().at("rejected");
        return rejected.at("sample_too_large") == 1 && rejected.at("string_too_long") == 1;
      },
      10s))
      << rejected.dump();
  std::this_thread::sleep_for(300ms);  // a second count, if there were one, would show by now
  rejected = bus.stats().at("rejected");
  EXPECT_EQ(rejected.at("sample_too_large"), 1);
  EXPECT_EQ(rejected.at("string_too_long"), 1);
  EXPECT_EQ(bus.stats().at("tracks_received").get<std::uint64_t>(), kFleet * kFleetFrames);
}

/// The lines of a recording, parsed.
std::vector<json> read_recording(const std::string& path) {
  std::ifstream in(path);
  std::vector<json> lines;
  std::string text;
  while (std::getline(in, text)) lines.push_back(json::parse(text));
  return lines;
}

std::vector<std::string> sorted_array_dumps(const std::vector<FromWriter>& arrays) {
  std::vector<json> samples;
  for (const FromWriter& array : arrays) samples.push_back(array.sample);
  return sorted_dumps(samples);
}

// `augur record` against an array-only augurd writes each array it receives as a
// "likelihood_arrays" line, holding, taken together, exactly the estimates the encoder predicts
// and this test's own reader received, field for field; `augur replay` of that recording
// publishes the same arrays again on rt/augur/likelihood_arrays, with augurd's QoS for it.
TEST(EstimateArraySystem, RecordAndReplayCarryTheArrays) {
  TempDir models;
  TempDir files;
  TempDir logs;
  write_array_test_models(models);
  const std::string recording = files.file("session.jsonl");
  std::size_t expected = 0;
  std::vector<FromWriter> received;
  {
    std::vector<std::string> args = kEpisodeMode;
    args.insert(args.end(), {"--workers", "2", "--estimate-topics", "array"});
    Daemon daemon(kRecordDomain, models.path(), args);
    TestBus bus(kRecordDomain);
    EstimateTopicReaders readers(bus.participant());
    bus.wait_for_daemon(15s, false);
    ASSERT_TRUE(eventually([&] { return readers.array_writers() == 2; }, 15s)) << daemon.log();

    // The recorder's reader is up once a writer of the array topic (this test's, never used)
    // sees it besides this test's own reader.
    const dds::Qos qos = dds::estimate_array_writer_qos();
    const dds_entity_t probe = dds::check(
        dds_create_writer(bus.participant().handle(),
                          bus.participant().topic(&augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                                                  dds::kLikelihoodArraysTopic),
                          qos.get(), nullptr),
        "writer(probe)");
    Process record({AUGUR_CLI_PATH, "record", "--domain", std::to_string(kRecordDomain), "-o",
                    recording, "--duration", "60"},
                   logs.file("record.txt"));
    ASSERT_TRUE(eventually(
        [&] {
          dds_publication_matched_status_t status{};
          dds_get_publication_matched_status(probe, &status);
          return status.current_count >= 2;
        },
        15s))
        << record.log();
    std::this_thread::sleep_for(500ms);  // the recorder's side of discovery with augurd

    expected = drive_fleet(
        bus, readers, [&] { return readers.estimates_in_arrays(); }, daemon);
    ASSERT_GT(expected, 8 * kAgents);
    ASSERT_EQ(readers.estimates_in_arrays(), expected) << daemon.log();
    received = readers.arrays;

    // Once the file holds every estimate, SIGTERM ends the recording after whole lines.
    const auto recorded_estimates = [&] {
      std::size_t count = 0;
      std::ifstream in(recording);
      std::string text;
      while (std::getline(in, text)) {
        const json line = json::parse(text, nullptr, false);
        if (!line.is_discarded() && line.value("topic", "") == "likelihood_arrays") {
          count += line.at("sample").at("estimates").size();
        }
      }
      return count;
    };
    EXPECT_TRUE(eventually([&] { return recorded_estimates() >= expected; }, 10s))
        << recorded_estimates() << " of " << expected << "\n"
        << record.log();
    record.send(SIGTERM);
    ASSERT_EQ(record.wait(10s), 0) << record.log();
  }  // augurd stops: the replay below is the only writer of the arrays

  std::vector<json> lines = read_recording(recording);
  std::vector<json> recorded_arrays;
  std::vector<json> recorded_estimates;
  std::map<std::string, std::size_t> lines_per_topic;
  for (const json& line : lines) {
    ++lines_per_topic[line.at("topic").get<std::string>()];
    if (line.at("topic") != "likelihood_arrays") continue;
    recorded_arrays.push_back(line.at("sample"));
    for (const json& estimate : line.at("sample").at("estimates")) {
      recorded_estimates.push_back(estimate);
    }
  }
  EXPECT_EQ(lines_per_topic.count("likelihoods"), 0u) << "an array-only augurd";
  EXPECT_EQ(lines_per_topic["tracks"], kFrames);
  ASSERT_EQ(recorded_estimates.size(), expected);
  EXPECT_EQ(sorted_dumps(recorded_arrays), sorted_array_dumps(received));

  // Replay on the same domain, to readers of every topic the recording holds but status.
  dds::Participant listener(kRecordDomain, "");
  EstimateTopicReaders replayed(listener);
  const auto reader = [&](const dds_topic_descriptor_t* type, const char* topic,
                          const dds::Qos& qos) {
    return dds::check(
        dds_create_reader(listener.handle(), listener.topic(type, topic), qos.get(), nullptr),
        "reader");
  };
  reader(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic, dds::input_stream_qos());
  reader(&augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic, dds::latest_state_qos());
  reader(&augur_msgs_msg_dds__BehaviorDetection__desc, dds::kDetectionsTopic,
         dds::lossless_reader_qos());
  for (const auto& [topic, count] : lines_per_topic) {
    EXPECT_TRUE(topic == "tracks" || topic == "likelihood_arrays" || topic == "models" ||
                topic == "detections" || topic == "status")
        << topic << ": " << count << " lines";
  }
  const CommandResult replay =
      run_cli({"replay", recording, "--domain", std::to_string(kRecordDomain), "--rate", "0",
               "--wait", "10", "--json"},
              60s);
  ASSERT_EQ(replay.exit_code, 0) << replay.err;
  EXPECT_EQ(json::parse(replay.out).at("published"), lines.size() - lines_per_topic["status"]);
  ASSERT_TRUE(eventually(
      [&] {
        replayed.take();
        return replayed.arrays.size() >= recorded_arrays.size();
      },
      10s))
      << replayed.arrays.size() << " of " << recorded_arrays.size();
  std::this_thread::sleep_for(300ms);  // an extra array, if any, would show by now
  replayed.take();
  EXPECT_TRUE(replayed.singles.empty());
  ASSERT_EQ(replayed.arrays.size(), recorded_arrays.size());
  // Replay keeps the recording's order (one writer), and every field.
  for (std::size_t i = 0; i < recorded_arrays.size(); ++i) {
    EXPECT_EQ(replayed.arrays[i].sample, recorded_arrays[i]) << "array " << i;
  }
  EXPECT_EQ(sorted_array_dumps(replayed.arrays), sorted_array_dumps(received));
}

}  // namespace estimate_arrays
}  // namespace augur::test
