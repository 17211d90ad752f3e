// cli_streams_system_test.cpp: the augur CLI on real DDS (loopback, domains 125-128):
// publish-tracks --format obsmat|trajnet|csv into a real augurd, record and replay of the
// detections and truth topics, and `augur detections`. Expected values are worked out by hand
// from the files and samples written here.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "augur/dds/json_views.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

/// Every sample of type T that arrives on `reader` within `timeout`, until `count` have.
template <class T>
std::vector<json> take_json(dds_entity_t reader, std::size_t count,
                            std::chrono::milliseconds timeout) {
  std::vector<json> taken;
  eventually(
      [&] {
        void* samples[16] = {};
        dds_sample_info_t infos[16];
        const int n = dds_take(reader, samples, infos, 16, 16);
        for (int i = 0; i < n; ++i) {
          if (infos[i].valid_data)
            taken.push_back(dds::to_json(*static_cast<const T*>(samples[i])));
        }
        if (n > 0) dds_return_loan(reader, samples, n);
        return taken.size() >= count;
      },
      timeout);
  return taken;
}

/// The frame of `frames` stamped (sec, nanosec), and its track of `agent_id`.
json track_at(const std::vector<json>& frames, int sec, long nanosec, std::uint64_t agent_id) {
  for (const json& frame : frames) {
    const json& stamp = frame.at("header").at("stamp");
    if (stamp.at("sec") != sec || stamp.at("nanosec") != nanosec) continue;
    for (const json& track : frame.at("tracks")) {
      if (track.at("agent_id") == agent_id) return track;
    }
  }
  return json();
}

void expect_track(const json& track, double x, double y, double vx, double vy) {
  ASSERT_FALSE(track.is_null());
  EXPECT_NEAR(track.at("x").get<double>(), x, 1e-9);
  EXPECT_NEAR(track.at("y").get<double>(), y, 1e-9);
  EXPECT_NEAR(track.at("vx").get<double>(), vx, 1e-9);
  EXPECT_NEAR(track.at("vy").get<double>(), vy, 1e-9);
}

std::set<std::uint64_t> agent_ids(std::uint32_t domain) {
  const CommandResult agents = run_cli({"agents", "--domain", std::to_string(domain), "--json"});
  std::set<std::uint64_t> ids;
  EXPECT_EQ(agents.exit_code, 0) << agents.err;
  if (agents.exit_code != 0) return ids;
  const json listed = json::parse(agents.out);
  for (const json& agent : listed.at("agents"))
    ids.insert(agent.at("agent_id").get<std::uint64_t>());
  return ids;
}

// Each annotation layout reaches augurd: the frames on rt/augur/tracks carry the file's
// positions (resampled where asked), augurd counts every track sample and knows every agent id.
TEST(CliStreamsSystem, PublishTracksReadsObsmatTrajnetAndCsv) {
  TempDir models;
  TempDir files;
  write_model(models.file("square.json"), {"square", {{"name", "heading_change"}}, 2, 12, 125});
  Daemon daemon(125, models.path());
  TestBus bus(125);
  bus.wait_for_daemon();
  const dds::Qos input = dds::input_stream_qos();
  const dds_entity_t tracks = dds::check(
      dds_create_reader(
          bus.participant().handle(),
          bus.participant().topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic),
          input.get(), nullptr),
      "reader");
  // augurd reads tracks twice (reliable and sensor-data readers), and this test once.
  const std::vector<std::string> publish = {"--domain",      "125", "--rate", "0", "--json",
                                            "--subscribers", "3",   "--wait", "10"};
  const auto run_publish = [&](std::vector<std::string> args) {
    args.insert(args.end(), publish.begin(), publish.end());
    return run_cli(args);
  };

  // obsmat at 2.5 fps: frames 0, 1, 2 are t = 0, 0.4, 0.8 s; y is the fifth column and the
  // velocity the file's. 3 frames, 5 track samples (agents 3 and 4).
  write_file(files.file("walk.obsmat"),
             "# frame id x z y vx vz vy\n"
             "0.0000000e+00 3.0000000e+00 1.0000000e+00 0.0000000e+00 2.0000000e+00 5.0000000e-01 "
             "0.0000000e+00 0.0000000e+00\n"
             "0.0000000e+00 4.0000000e+00 5.0000000e+00 0.0000000e+00 5.0000000e+00 0.0000000e+00 "
             "0.0000000e+00 5.0000000e-01\n"
             "1.0000000e+00 3.0000000e+00 1.2000000e+00 0.0000000e+00 2.0000000e+00 5.0000000e-01 "
             "0.0000000e+00 0.0000000e+00\n"
             "1.0000000e+00 4.0000000e+00 5.0000000e+00 0.0000000e+00 5.2000000e+00 0.0000000e+00 "
             "0.0000000e+00 5.0000000e-01\n"
             "2.0000000e+00 3.0000000e+00 1.4000000e+00 0.0000000e+00 2.0000000e+00 5.0000000e-01 "
             "0.0000000e+00 0.0000000e+00\n");
  const CommandResult obsmat = run_publish(
      {"publish-tracks", files.file("walk.obsmat"), "--format", "obsmat", "--fps", "2.5"});
  ASSERT_EQ(obsmat.exit_code, 0) << obsmat.err;
  const std::vector<json> obsmat_frames = take_json<dds::TrackArray>(tracks, 3, 10s);
  ASSERT_EQ(obsmat_frames.size(), 3u);
  expect_track(track_at(obsmat_frames, 0, 400000000, 4), 5.0, 5.2, 0.0, 0.5);
  expect_track(track_at(obsmat_frames, 0, 800000000, 3), 1.4, 2.0, 0.5, 0.0);
  EXPECT_EQ(obsmat_frames[2].at("tracks").size(), 1u);
  ASSERT_TRUE(eventually([&] { return bus.stats().at("tracks_received") == 5; }))
      << bus.stats().dump();

  // trajnet at 10 fps (t = 0, 1, 2 s), comma separated, resampled to 2 Hz: agent 7 at
  // (0,0) (1,0) (1,1) gives t 0, 0.5, 1, 1.5, 2; agent 8 at (3,3) (3,4) from t 1 gives 1, 1.5, 2.
  // 5 frames, 8 samples. At t = 1 s: agent 7 at (1, 0) with central differences over 1 s,
  // ((1 - 0.5), (0.5 - 0)) / 1 = (0.5, 0.5); agent 8 at (3, 3), one-sided (0, 0.5 / 0.5 = 1).
  write_file(files.file("walk.trajnet"),
             "0,7,0.0,0.0\n10,7,1.0,0.0\n10,8,3.0,3.0\n20,7,1.0,1.0\n20,8,3.0,4.0\n");
  const CommandResult trajnet = run_publish({"publish-tracks", files.file("walk.trajnet"),
                                             "--format", "trajnet", "--fps", "10", "--hz", "2"});
  ASSERT_EQ(trajnet.exit_code, 0) << trajnet.err;
  const std::vector<json> trajnet_frames = take_json<dds::TrackArray>(tracks, 5, 10s);
  ASSERT_EQ(trajnet_frames.size(), 5u);
  expect_track(track_at(trajnet_frames, 1, 0, 7), 1.0, 0.0, 0.5, 0.5);
  expect_track(track_at(trajnet_frames, 1, 0, 8), 3.0, 3.0, 0.0, 1.0);
  expect_track(track_at(trajnet_frames, 0, 500000000, 7), 0.5, 0.0, 1.0, 0.0);
  ASSERT_TRUE(eventually([&] { return bus.stats().at("tracks_received") == 13; }))
      << bus.stats().dump();

  // csv with the columns in another order and an extra one: 2 frames of agent 9, velocity
  // (10.5 - 10) / 0.5 = 1 at both.
  write_file(files.file("walk.csv"),
             "x,y,id,t,comment\n10.0,20.0,9,0.0,start\n10.5,20.0,9,0.5,end\n");
  const CommandResult csv =
      run_publish({"publish-tracks", files.file("walk.csv"), "--format", "csv"});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  const std::vector<json> csv_frames = take_json<dds::TrackArray>(tracks, 2, 10s);
  ASSERT_EQ(csv_frames.size(), 2u);
  expect_track(track_at(csv_frames, 0, 500000000, 9), 10.5, 20.0, 1.0, 0.0);
  ASSERT_TRUE(eventually([&] { return bus.stats().at("tracks_received") == 15; }))
      << bus.stats().dump();
  EXPECT_EQ(agent_ids(125), (std::set<std::uint64_t>{3, 4, 7, 8, 9})) << daemon.log();

  // A bad line is an error naming the file and line, and nothing is published.
  write_file(files.file("bad.obsmat"), "0 1 0 0 0 0 0 0\n\n1 1 0 0 0\n");
  const CommandResult bad = run_publish(
      {"publish-tracks", files.file("bad.obsmat"), "--format", "obsmat", "--fps", "25"});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.err, HasSubstr("augur publish-tracks: " + files.file("bad.obsmat") +
                                 ":3: expected 8 columns (frame id x z y vx vz vy), found 5"));
  write_file(files.file("bad.csv"), "t,id,x\n0,1,2\n");
  const CommandResult bad_csv =
      run_publish({"publish-tracks", files.file("bad.csv"), "--format", "csv"});
  EXPECT_EQ(bad_csv.exit_code, 1);
  EXPECT_THAT(bad_csv.err, HasSubstr(files.file("bad.csv") + ":1: the header names no 'y' column"));
  const CommandResult no_fps =
      run_publish({"publish-tracks", files.file("walk.trajnet"), "--format", "trajnet"});
  EXPECT_EQ(no_fps.exit_code, 1);
  EXPECT_THAT(no_fps.err, HasSubstr("needs --fps"));
  EXPECT_EQ(bus.stats().at("tracks_received"), 15);
}

/// A detection and a truth segment with values chosen here.
struct StreamWriters {
  explicit StreamWriters(const dds::Participant& participant) {
    const dds::Qos qos = dds::event_writer_qos();
    detections = dds::check(
        dds_create_writer(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__BehaviorDetection__desc, dds::kDetectionsTopic),
            qos.get(), nullptr),
        "writer");
    truth = dds::check(dds_create_writer(participant.handle(),
                                         participant.topic(&augur_msgs_msg_dds__TruthSegment__desc,
                                                           dds::kTruthTopic),
                                         qos.get(), nullptr),
                       "writer");
  }
  bool matched(dds_entity_t writer, std::uint32_t readers) const {
    dds_publication_matched_status_t status{};
    dds_get_publication_matched_status(writer, &status);
    return status.current_count >= readers;
  }
  void publish_detection() const {
    dds::BehaviorDetection detection{};
    detection.header.stamp = {12, 400000000};
    detection.header.frame_id = const_cast<char*>("map");
    detection.agent_id = 3;
    detection.encoder = const_cast<char*>("heading_change");
    detection.behavior = const_cast<char*>("square");
    detection.hypothesis = 17;
    detection.state = const_cast<char*>("confirmed");
    detection.start = {10, 0};
    detection.end = {12, 400000000};
    detection.t = 7;
    detection.likelihood = 0.25;
    detection.posterior = 0.75;
    detection.confidence = 0.5;
    dds::check_status(dds_write(detections, &detection), "dds_write");
  }
  void publish_segment() const {
    dds::TruthSegment segment{};
    segment.header.stamp = {20, 0};
    segment.header.frame_id = const_cast<char*>("map");
    segment.agent = 2;
    segment.track_id = 3;
    segment.behavior = const_cast<char*>("none");
    segment.start = {14, 250000000};
    segment.end = {20, 0};
    dds::check_status(dds_write(truth, &segment), "dds_write");
  }
  dds_entity_t detections = 0;
  dds_entity_t truth = 0;
};

void expect_detection(const json& detection) {
  EXPECT_EQ(detection.at("agent_id"), 3);
  EXPECT_EQ(detection.at("encoder"), "heading_change");
  EXPECT_EQ(detection.at("behavior"), "square");
  EXPECT_EQ(detection.at("hypothesis"), 17);
  EXPECT_EQ(detection.at("state"), "confirmed");
  EXPECT_EQ(detection.at("start"), (json{{"sec", 10}, {"nanosec", 0}}));
  EXPECT_EQ(detection.at("end"), (json{{"sec", 12}, {"nanosec", 400000000}}));
  EXPECT_EQ(detection.at("t"), 7);
  EXPECT_EQ(detection.at("likelihood"), 0.25);
  EXPECT_EQ(detection.at("posterior"), 0.75);
  EXPECT_EQ(detection.at("confidence"), 0.5);
}

void expect_segment(const json& segment) {
  EXPECT_EQ(segment.at("agent"), 2);
  EXPECT_EQ(segment.at("track_id"), 3);
  EXPECT_EQ(segment.at("behavior"), "none");
  EXPECT_EQ(segment.at("start"), (json{{"sec", 14}, {"nanosec", 250000000}}));
  EXPECT_EQ(segment.at("end"), (json{{"sec", 20}, {"nanosec", 0}}));
}

// record writes a detection and a truth segment as "detections" and "truth" lines; replay
// publishes them again, with the binding's QoS, to readers on another domain.
TEST(CliStreamsSystem, RecordAndReplayCarryDetectionsAndTruth) {
  TempDir files;
  TempDir logs;
  dds::Participant participant(126, "");
  const StreamWriters writers(participant);
  Process record({AUGUR_CLI_PATH, "record", "--domain", "126", "-o", files.file("session.jsonl"),
                  "--count", "2", "--duration", "20"},
                 logs.file("record.txt"));
  ASSERT_TRUE(eventually(
      [&] { return writers.matched(writers.detections, 1) && writers.matched(writers.truth, 1); },
      15s));
  std::this_thread::sleep_for(500ms);  // the recorder's side of discovery
  writers.publish_detection();
  writers.publish_segment();
  ASSERT_EQ(record.wait(15s), 0) << record.log();
  std::ifstream recorded(files.file("session.jsonl"));
  std::string line;
  std::map<std::string, json> samples;
  while (std::getline(recorded, line)) {
    const json parsed = json::parse(line);
    EXPECT_TRUE(parsed.contains("time_ns")) << line;
    samples[parsed.at("topic").get<std::string>()] = parsed.at("sample");
  }
  ASSERT_EQ(samples.size(), 2u);
  ASSERT_EQ(samples.count("detections"), 1u);
  ASSERT_EQ(samples.count("truth"), 1u);
  expect_detection(samples["detections"]);
  expect_segment(samples["truth"]);

  dds::Participant listener(127, "");
  const dds::Qos lossless = dds::lossless_reader_qos();
  const dds_entity_t detections = dds::check(
      dds_create_reader(
          listener.handle(),
          listener.topic(&augur_msgs_msg_dds__BehaviorDetection__desc, dds::kDetectionsTopic),
          lossless.get(), nullptr),
      "reader");
  const dds_entity_t truth = dds::check(
      dds_create_reader(listener.handle(),
                        listener.topic(&augur_msgs_msg_dds__TruthSegment__desc, dds::kTruthTopic),
                        lossless.get(), nullptr),
      "reader");
  const CommandResult replayed = run_cli({"replay", files.file("session.jsonl"), "--domain", "127",
                                          "--rate", "0", "--wait", "10", "--json"});
  ASSERT_EQ(replayed.exit_code, 0) << replayed.err;
  EXPECT_EQ(json::parse(replayed.out).at("published"), 2);
  const auto replayed_detections = take_json<dds::BehaviorDetection>(detections, 1, 5s);
  const auto replayed_truth = take_json<dds::TruthSegment>(truth, 1, 5s);
  ASSERT_EQ(replayed_detections.size(), 1u);
  ASSERT_EQ(replayed_truth.size(), 1u);
  expect_detection(replayed_detections[0]);
  expect_segment(replayed_truth[0]);
}

// `augur detections` prints each detection as it arrives: JSON with --json, else a line.
TEST(CliStreamsSystem, DetectionsPrintsTheStream) {
  TempDir logs;
  dds::Participant participant(128, "");
  const StreamWriters writers(participant);
  Process as_json({AUGUR_CLI_PATH, "detections", "--domain", "128", "--json", "--count", "1",
                   "--duration", "20"},
                  logs.file("json.txt"));
  Process as_text({AUGUR_CLI_PATH, "detections", "--domain", "128", "--agent", "3", "--count", "1",
                   "--duration", "20"},
                  logs.file("text.txt"));
  ASSERT_TRUE(eventually([&] { return writers.matched(writers.detections, 2); }, 15s));
  std::this_thread::sleep_for(500ms);  // the readers' side of discovery
  writers.publish_detection();
  ASSERT_EQ(as_json.wait(15s), 0) << as_json.log();
  ASSERT_EQ(as_text.wait(15s), 0) << as_text.log();
  std::istringstream lines(as_json.log());
  std::string line;
  std::vector<json> printed;
  while (std::getline(lines, line)) printed.push_back(json::parse(line));
  ASSERT_EQ(printed.size(), 1u);
  expect_detection(printed[0]);
  EXPECT_EQ(printed[0].at("header").at("stamp"), (json{{"sec", 12}, {"nanosec", 400000000}}));
  EXPECT_EQ(
      as_text.log(),
      "12.400  agent 3  square         confirmed  10.000–12.400 s  t 7  L 0.25  posterior 0.75  "
      "confidence 0.50\n");
}

}  // namespace
}  // namespace augur::test
