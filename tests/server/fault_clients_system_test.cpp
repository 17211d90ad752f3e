// fault_clients_system_test.cpp: clients that misbehave and resources that run short, with a real
// augurd: a request flood, clients killed mid-request, samples far larger than any real one, and
// too small fd and memory limits (at start, and tightened while augurd runs), and a flood of agent
// ids with DDS Security on, from one participant and from several of one identity, and samples far
// above augurd's byte bound (domains 163-167, 170, 176-178 and 196).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
namespace {

using ::testing::HasSubstr;

/// A raw writer of control requests, as a hostile or broken client would have (no retries, no
/// waiting for replies), and a reader that counts the replies meant for it.
class RawControlClient {
 public:
  RawControlClient(const dds::Participant& participant, std::string client_id)
      : client_id_(std::move(client_id)) {
    const dds::Qos qos = dds::control_qos();
    writer_ = dds::check(
        dds_create_writer(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__ControlRequest__desc, dds::kControlRequestTopic),
            qos.get(), nullptr),
        "dds_create_writer(control/request)");
    reader_ = dds::check(
        dds_create_reader(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__ControlReply__desc, dds::kControlReplyTopic),
            qos.get(), nullptr),
        "dds_create_reader(control/reply)");
  }
  ~RawControlClient() {
    dds_delete(reader_);
    dds_delete(writer_);
  }
  bool wait_for_daemon() const {
    return eventually([&] {
      dds_publication_matched_status_t matched{};
      dds_get_publication_matched_status(writer_, &matched);
      return matched.current_count > 0;
    });
  }
  void send(const std::string& command, std::uint64_t sequence_number,
            const std::string& client_id) {
    dds::ControlRequest request{};
    request.client_id = const_cast<char*>(client_id.c_str());
    request.sequence_number = sequence_number;
    request.command = const_cast<char*>(command.c_str());
    dds::check_status(dds_write(writer_, &request), "dds_write(control/request)");
  }
  void send(const std::string& command, std::uint64_t sequence_number) {
    send(command, sequence_number, client_id_);
  }
  /// Replies carrying this client's id received so far.
  std::size_t replies() {
    while (true) {
      void* samples[64] = {};
      dds_sample_info_t infos[64];
      const int taken = dds_take(reader_, samples, infos, 64, 64);
      if (taken <= 0) break;
      for (int i = 0; i < taken; ++i) {
        const auto* reply = static_cast<const dds::ControlReply*>(samples[i]);
        if (infos[i].valid_data && reply->client_id != nullptr && client_id_ == reply->client_id)
          ++replies_;
      }
      dds_return_loan(reader_, samples, taken);
    }
    return replies_;
  }

 private:
  std::string client_id_;
  dds_entity_t writer_ = 0;
  dds_entity_t reader_ = 0;
  std::size_t replies_ = 0;
};

// 10,000 requests in one second from one client: augurd answers at most its per-client rate
// (the rest is dropped and counted as request_rate_limited), goes on scoring the other agents
// without losing an estimate, its memory does not grow with the flood, and the flooding client
// is answered again once it stops.
TEST(FaultClientsSystem, RequestFloodIsCountedAndBounded) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 191});
  Daemon daemon(163, models.path(), kEpisodeMode);
  TestBus bus(163);
  bus.wait_for_daemon();
  dds::Participant flooder_participant(163, "");
  RawControlClient flooder(flooder_participant, "flooder/1");
  ASSERT_TRUE(flooder.wait_for_daemon());
  bus.publish_observation(1, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);
  const long rss_before = daemon.process().rss_kib();

  std::atomic<bool> flooding{true};
  const auto flood_start = std::chrono::steady_clock::now();
  std::thread flood([&] {
    for (std::uint64_t i = 1; i <= 10000; ++i) {
      flooder.send(i % 2 == 0 ? dds::kStats : dds::kListAgents, i);
      if (i % 100 == 0) std::this_thread::sleep_for(10ms);  // 10,000 in about a second
    }
    flooding = false;
  });
  // Meanwhile 5 other agents (ids 2-6) stream 40 observations each.
  std::size_t sent = 0;
  std::thread stream([&] {
    for (int i = 2; i <= 41; ++i) {
      for (std::uint64_t agent = 2; agent <= 6; ++agent) {
        bus.publish_observation(agent, "test", i % 3, i, static_cast<double>(i));
        ++sent;
      }
      std::this_thread::sleep_for(25ms);
    }
  });
  stream.join();
  flood.join();
  const double flood_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - flood_start).count();
  const auto estimates = bus.take_estimates(sent, 20s);
  EXPECT_EQ(estimates.size(), sent) << "scoring stalled or lost input during the flood";

  const nlohmann::json stats = bus.stats();
  const auto limited = stats.at("rejected").at("request_rate_limited").get<std::uint64_t>();
  const auto received = stats.at("control_requests").get<std::uint64_t>();
  std::printf("flood: %.2f s, %llu requests reached augurd, %llu rate-limited, %zu answered\n",
              flood_s, static_cast<unsigned long long>(received),
              static_cast<unsigned long long>(limited), flooder.replies());
  EXPECT_GT(limited, 1000u);
  EXPECT_LE(limited, received);
  // Answered: at most the burst plus the rate for the time the flood lasted (and a margin).
  EXPECT_LE(static_cast<double>(flooder.replies()), 400 + 200 * (flood_s + 2.0));
  const long rss_after = daemon.process().rss_kib();
  std::printf("augurd RSS %ld KiB before the flood, %ld KiB after\n", rss_before, rss_after);
  EXPECT_LT(rss_after - rss_before, 64 * 1024) << "augurd's memory grew with the flood";

  // Once the flood stops the same client is answered again (its bucket refills).
  std::this_thread::sleep_for(2500ms);
  const std::size_t answered = flooder.replies();
  flooder.send(dds::kStats, 20001);
  EXPECT_TRUE(eventually([&] { return flooder.replies() > answered; }, 5s));
  EXPECT_TRUE(daemon.process().running());
}

// Clients killed with SIGKILL while their request is in flight (augurd has received it: its
// control_requests counter moved) leave augurd serving: it answers, scores and exits cleanly.
TEST(FaultClientsSystem, ClientKilledMidRequestLeavesTheDaemonServing) {
  TempDir models;
  TempDir logs;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 192});
  Daemon daemon(164, models.path(), kEpisodeMode);
  TestBus bus(164);
  bus.wait_for_daemon();
  // 2,000 agents, so that list_agents has a large reply to build and send.
  for (std::uint64_t agent = 1; agent <= 2000; ++agent)
    bus.publish_observation(agent, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(2000, 30s).size(), 2000u);

  int killed_in_flight = 0;
  int index = 0;
  for (const char* command : {"agents", "query", "reset", "stats", "agents", "reset"}) {
    std::vector<std::string> argv{AUGUR_CLI_PATH, command};
    if (std::string(command) == "query" || std::string(command) == "reset") argv.push_back("7");
    argv.insert(argv.end(), {"--domain", "164"});
    std::uint64_t seen = bus.stats().at("control_requests");
    Process client(argv, logs.file("client" + std::to_string(index++)));
    // Our own stats request counts one; more than that is the client's request arriving.
    const bool arrived = eventually(
        [&] {
          const std::uint64_t now = bus.stats().at("control_requests");
          const bool other = now > seen + 1;
          seen = now;
          return other;
        },
        20s);
    client.send(SIGKILL);
    client.wait(5s);
    killed_in_flight += arrived ? 1 : 0;
    ASSERT_TRUE(daemon.process().running()) << daemon.log();
  }
  EXPECT_EQ(killed_in_flight, 6);
  bus.publish_observation(7, "test", 1, 2, 2.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);
  const CommandResult agents = run_cli({"agents", "--domain", "164", "--json"});
  ASSERT_EQ(agents.exit_code, 0) << agents.err;
  EXPECT_EQ(nlohmann::json::parse(agents.out).at("agents").size(), 2000u);
  daemon.process().send(SIGTERM);
  EXPECT_EQ(daemon.process().wait(20s), 0) << daemon.log();
}

/// Writers of tracks and observations that wait up to a minute for room in their history, so
/// that samples of hundreds of megabytes go out one after another (the test bus's writers give
/// up after 1 s, as a sensor should).
class BulkWriters {
 public:
  explicit BulkWriters(const dds::Participant& participant) {
    dds::Qos qos(dds_create_qos());
    dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(60));
    dds_qset_history(qos.get(), DDS_HISTORY_KEEP_ALL, 0);
    tracks_ = dds::check(dds_create_writer(participant.handle(),
                                           participant.topic(&augur_msgs_msg_dds__TrackArray__desc,
                                                             dds::kTracksTopic),
                                           qos.get(), nullptr),
                         "dds_create_writer(tracks)");
    observations_ = dds::check(
        dds_create_writer(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__ObservationArray__desc, dds::kObservationsTopic),
            qos.get(), nullptr),
        "dds_create_writer(observations)");
  }
  bool wait_for_daemon() const {
    return eventually([&] {
      dds_publication_matched_status_t tracks{}, observations{};
      dds_get_publication_matched_status(tracks_, &tracks);
      dds_get_publication_matched_status(observations_, &observations);
      return tracks.current_count > 0 && observations.current_count > 0;
    });
  }
  void tracks(std::vector<dds::Track>& tracks, std::int32_t sec, const std::string& frame_id) {
    dds::TrackArray frame{};
    frame.header.stamp.sec = sec;
    frame.header.frame_id = const_cast<char*>(frame_id.c_str());
    frame.tracks._buffer = tracks.data();
    frame.tracks._length = frame.tracks._maximum = static_cast<std::uint32_t>(tracks.size());
    dds::check_status(dds_write(tracks_, &frame), "dds_write(tracks)");
  }
  void observation(std::uint64_t agent_id, const std::string& channel, std::int32_t sec) {
    dds::Observation observation{};
    observation.agent_id = agent_id;
    observation.encoder = const_cast<char*>(channel.c_str());
    observation.sequence_number = 1;
    observation.stamp.sec = sec;
    dds::ObservationArray batch{};
    batch.header.stamp = observation.stamp;
    batch.header.frame_id = const_cast<char*>("test");
    batch.observations._buffer = &observation;
    batch.observations._length = batch.observations._maximum = 1;
    dds::check_status(dds_write(observations_, &batch), "dds_write(observations)");
  }

 private:
  dds_entity_t tracks_ = 0;
  dds_entity_t observations_ = 0;
};

/// A Cyclone config for this process's participants: loopback as ever, but fragments of 60 kB
/// instead of Cyclone's 1344 bytes, so that samples of many megabytes take seconds to send
/// rather than a minute.
std::string big_fragments_config(const TempDir& dir) {
  const std::string path = dir.file("big-fragments.xml");
  std::ofstream(path) << R"(<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>60000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
)";
  return path;
}

// Samples within Cyclone's sample limit (1 MiB in augurd) but beyond augurd's own limits: a
// TrackArray of 4,097 tracks (688 KB), 64 KiB strings (a frame_id, an observation channel, a
// control request's client id) are rejected whole and counted (sample_too_large,
// string_too_long, request_too_large); augurd's resident memory stays where it was, and it goes
// on scoring ordinary input. (Samples above the sample limit never reach augurd: the next test.)
TEST(FaultClientsSystem, OversizedSamplesAreRejectedAndMemoryStaysBounded) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 193});
  std::vector<std::string> options = kEpisodeMode;
  options.insert(options.end(), {"--idle-timeout", "600"});
  Daemon daemon(165, models.path(), options);
  const std::string big_fragments = big_fragments_config(models);
  TestBus bus(165, big_fragments);
  bus.wait_for_daemon();
  bus.publish_observation(1, "test", 0, 1, 1.0);
  bus.publish_tracks({{1, 0, 0, 1, 0}}, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);
  ASSERT_TRUE(eventually([&] { return bus.stats().at("tracks_received") == 1; }));
  const long rss_before = daemon.process().rss_kib();

  dds::Participant hostile(165, big_fragments);
  BulkWriters bulk(hostile);
  RawControlClient raw(hostile, "raw/1");
  ASSERT_TRUE(bulk.wait_for_daemon());
  ASSERT_TRUE(raw.wait_for_daemon());
  {
    constexpr std::size_t kTracks = 4097;  // one more than augurd takes in one frame
    std::vector<dds::Track> oversized(kTracks);
    for (std::size_t i = 0; i < oversized.size(); ++i) {
      oversized[i] = dds::Track{};
      oversized[i].agent_id = i + 10;
      oversized[i].vx = 0.5;
    }
    bulk.tracks(oversized, 2, "map");
  }
  {
    const std::string long_string(64u * 1024, 'x');  // over 256 bytes, under Cyclone's limit
    std::vector<dds::Track> one(1, dds::Track{});
    one[0].agent_id = 2;
    one[0].vx = 1.0;
    bulk.tracks(one, 4, long_string);
    bulk.observation(3, long_string, 5);
    raw.send(dds::kStats, 1, long_string);
  }
  ASSERT_TRUE(eventually(
      [&] {
        const nlohmann::json rejected = bus.stats().at("rejected");
        return rejected.at("sample_too_large") == 1 && rejected.at("string_too_long") == 2 &&
               rejected.at("request_too_large") == 1;
      },
      60s))
      << bus.stats().dump() << "\n"
      << daemon.log();

  const nlohmann::json stats = bus.stats();
  EXPECT_EQ(stats.at("tracks_received"), 1) << "tracks of a rejected frame were taken in";
  EXPECT_EQ(stats.at("agents"), 1);
  const long rss_after = daemon.process().rss_kib();
  std::printf("augurd RSS %ld KiB before, %ld KiB after the oversized samples\n", rss_before,
              rss_after);
  EXPECT_LT(rss_after - rss_before, 64 * 1024) << "augurd kept the oversized samples' memory";
  bus.publish_observation(1, "test", 1, 2, 2.0);
  const auto next = bus.take_estimates(1);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].at("t"), 2);
  EXPECT_TRUE(daemon.process().running());
}

// Samples far above augurd's byte bound (TrackArrays of 10^6 tracks, 168 MB each, against
// Cyclone's sample limit of 1 MiB in augurd), each followed at once by an ordinary frame on the
// same writer: Cyclone drops each oversized sample in augurd's process as its fragments arrive,
// before it is reassembled or stored (a warning "dropping oversize" in augurd's log; nothing
// reaches augurd, so nothing counts it), the writer's stream goes on past the gap, augurd scores
// every ordinary frame and observation, and its resident memory never grows by more than
// 64 MiB, polled throughout and by its peak (VmHWM). Before the limit, Cyclone reassembled and
// stored each 168 MB sample in augurd's reader before augurd rejected it (sample_too_large).
// augurd runs on a --dds-config file here; the other tests run it on the built-in config.
TEST(FaultClientsSystem, SamplesAboveTheByteBoundAreDroppedOnReceiptAndMemoryStaysBounded) {
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 196});
  TempDir config_dir;
  const std::string big_fragments = big_fragments_config(config_dir);
  // augurd on a config file of its own too (an XML declaration, a trailing newline): its limits
  // are laid over whatever config it is given, not only over the built-in one.
  std::vector<std::string> options = kEpisodeMode;
  options.insert(options.end(), {"--idle-timeout", "600", "--dds-config", big_fragments});
  Daemon daemon(196, models.path(), options);
  TestBus bus(196, big_fragments);
  bus.wait_for_daemon();
  dds::Participant hostile(196, big_fragments);
  BulkWriters bulk(hostile);
  ASSERT_TRUE(bulk.wait_for_daemon());
  std::vector<dds::Track> ordinary(1, dds::Track{});
  ordinary[0].agent_id = 2;
  ordinary[0].vx = 1.0;
  bulk.tracks(ordinary, 1, "map");
  bus.publish_observation(1, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);
  ASSERT_TRUE(eventually([&] { return bus.stats().at("tracks_received") == 1; }));
  const long rss_before = daemon.process().rss_kib();
  const long peak_before = daemon.process().peak_rss_kib();
  ASSERT_GT(rss_before, 0);

  std::atomic<bool> polling{true};
  std::atomic<long> rss_max{rss_before};
  std::thread poller([&] {
    while (polling.load()) {
      rss_max = std::max(rss_max.load(), daemon.process().rss_kib());
      std::this_thread::sleep_for(10ms);
    }
  });
#if defined(__SANITIZE_ADDRESS__)
  // ASan's realloc copies on every step of Cyclone's serialisation buffer: 10^6 tracks would
  // take the test's writer minutes. 7,000 tracks (1.18 MB) are over the limit all the same.
  constexpr std::size_t kTracks = 7000;
#else
  constexpr std::size_t kTracks = 1000000;
#endif
  std::vector<dds::Track> oversized(kTracks);
  for (std::size_t i = 0; i < oversized.size(); ++i) {
    oversized[i] = dds::Track{};
    oversized[i].agent_id = i + 10;
    oversized[i].vx = 0.5;
  }
  constexpr int kRounds = 3;
  const auto start = std::chrono::steady_clock::now();
  for (int round = 1; round <= kRounds; ++round) {
    bulk.tracks(oversized, 2 * round, "map");
    ordinary[0].x = round;
    bulk.tracks(ordinary, 2 * round + 1, "map");
    bus.publish_observation(1, "test", static_cast<std::uint32_t>(round % 3),
                            static_cast<std::uint64_t>(round + 1), 1.0 + round);
    const auto estimates = bus.take_estimates(1, 60s);
    ASSERT_EQ(estimates.size(), 1u)
        << "no estimate while oversized samples arrived, round " << round << "\n"
        << daemon.log();
    EXPECT_EQ(estimates[0].at("t"), round + 1);
  }
  ASSERT_TRUE(eventually([&] { return bus.stats().at("tracks_received") == 1 + kRounds; }, 60s))
      << "the ordinary frames behind the oversized ones on the same writer did not all arrive: "
      << bus.stats().dump() << "\n"
      << daemon.log();
  polling = false;
  poller.join();
  std::printf("%d samples of %zu tracks and their ordinary frames written in %.1f s\n", kRounds,
              kTracks,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());

  const nlohmann::json stats = bus.stats();
  EXPECT_EQ(stats.at("tracks_received"), 1 + kRounds)
      << "tracks of an oversized frame were taken in";
  EXPECT_EQ(stats.at("agents"), 2);
  EXPECT_EQ(stats.at("rejected").at("sample_too_large"), 0)
      << "an oversized sample reached augurd: Cyclone's sample limit is not in force";
  const long peak_after = daemon.process().peak_rss_kib();
  std::printf(
      "augurd RSS %ld KiB before, at most %ld KiB while the oversized samples arrived; "
      "peak (VmHWM) %ld KiB before, %ld KiB after\n",
      rss_before, rss_max.load(), peak_before, peak_after);
  EXPECT_LT(rss_max.load() - rss_before, 64 * 1024) << "augurd took in oversized samples";
  EXPECT_LT(peak_after - peak_before, 64 * 1024) << "augurd took in oversized samples";
  EXPECT_THAT(daemon.log(), HasSubstr("dropping oversize"))
      << "Cyclone did not log the dropped samples";
  EXPECT_TRUE(daemon.process().running());
}

/// A JSONL file of TrackArray frames for `augur publish-tracks`: `frames` frames at 10 Hz, frame k
/// holding agents first_id + k * per_frame_new ... (each frame new ids when per_frame_new > 0,
/// else the same `count` agents every frame).
std::string frames_file(const TempDir& dir, const std::string& name, std::uint64_t first_id,
                        int count, int frames, bool new_ids_each_frame) {
  const std::string path = dir.file(name);
  std::ofstream out(path);
  for (int i = 0; i < frames; ++i) {
    nlohmann::json tracks = nlohmann::json::array();
    for (int k = 0; k < count; ++k) {
      const std::uint64_t id = first_id + static_cast<std::uint64_t>(k) +
                               (new_ids_each_frame ? static_cast<std::uint64_t>(i) * count : 0);
      tracks.push_back({{"agent_id", id}, {"x", 0.1 * i}, {"y", 0.0}, {"vx", 1.0}, {"vy", 0.0}});
    }
    const nlohmann::json frame = {
        {"header",
         {{"stamp", {{"sec", 1 + i / 10}, {"nanosec", (i % 10) * 100000000}}},
          {"frame_id", "map"}}},
        {"tracks", tracks}};
    out << frame.dump() << "\n";
  }
  return path;
}

/// The agent ids `augur agents --json` lists.
std::set<std::uint64_t> listed_agents(const CommandResult& agents) {
  std::set<std::uint64_t> ids;
  const nlohmann::json listed = nlohmann::json::parse(agents.out);
  for (const auto& agent : listed.at("agents"))
    ids.insert(agent.at("agent_id").get<std::uint64_t>());
  return ids;
}

// With DDS Security on, one authenticated tracker that floods new agent ids (5,000 of them, with
// max_agents 100) evicts its own agents, never those of another authenticated identity (here the
// admin role, which may publish tracks too): eviction takes the least recently seen agent of the
// source with the most agents.
TEST(FaultClientsSystem, AgentIdFloodDoesNotEvictOtherTrackersAgents) {
  const SecurityProfile profile;
  TempDir files;
  Daemon daemon(
      170, std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio",
      {"--dds-config", profile.config("augurd"), "--max-agents", "100", "--workers", "2"});
  const auto publish = [&](const std::string& file) {
    return run_cli({"publish-tracks", file, "--rate", "0", "--wait", "10", "--domain", "170",
                    "--dds-config", profile.config("tracker")},
                   60s);
  };
  const auto agents = [&] {
    return run_cli({"agents", "--domain", "170", "--dds-config", profile.config("admin"), "--json"},
                   30s);
  };
  std::set<std::uint64_t> own;
  for (std::uint64_t id = 1; id <= 20; ++id) own.insert(id);

  const CommandResult tracker =
      run_cli({"publish-tracks", frames_file(files, "tracker.jsonl", 1, 20, 5, false), "--rate",
               "0", "--wait", "10", "--domain", "170", "--dds-config", profile.config("admin")},
              60s);
  ASSERT_EQ(tracker.exit_code, 0) << tracker.err;
  CommandResult first;
  ASSERT_TRUE(eventually(
      [&] {
        first = agents();
        return first.exit_code == 0 && listed_agents(first) == own;
      },
      30s))
      << "exit " << first.exit_code << first.out << first.err << tracker.out << tracker.err
      << daemon.log();

  const CommandResult flood = publish(frames_file(files, "flood.jsonl", 100000, 50, 100, true));
  ASSERT_EQ(flood.exit_code, 0) << flood.err;
  ASSERT_TRUE(eventually(
      [&] {
        const CommandResult stats = run_cli(
            {"stats", "--domain", "170", "--dds-config", profile.config("admin"), "--json"}, 30s);
        return stats.exit_code == 0 &&
               nlohmann::json::parse(stats.out).at("tracks_received") == 5100;
      },
      60s))
      << daemon.log();
  const CommandResult listed = agents();
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const std::set<std::uint64_t> ids = listed_agents(listed);
  for (const std::uint64_t id : own)
    EXPECT_EQ(ids.count(id), 1u) << "agent " << id << " was evicted";
  EXPECT_LE(ids.size(), 100u);
  const CommandResult stats =
      run_cli({"stats", "--domain", "170", "--dds-config", profile.config("admin"), "--json"}, 30s);
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_GE(nlohmann::json::parse(stats.out).at("agents_evicted").get<std::uint64_t>(), 4900u);
}

// With DDS Security on, one identity (the tracker role) that spreads a flood of new agent ids
// over several participants (7 runs of `augur publish-tracks`, 15 new ids each, each run its
// own participant, with max_agents 100) evicts only its own agents: the source of an agent is
// the authenticated identity, not the participant. Keyed per participant, each flooding
// participant holds fewer agents than the other identity's 20, so those would be evicted.
TEST(FaultClientsSystem, AgentIdFloodOverManyParticipantsOfOneIdentityEvictsOnlyItsOwn) {
  const SecurityProfile profile;
  TempDir files;
  Daemon daemon(176, std::string(AUGUR_SOURCE_DIR) + "/plugins/models/turn_leg_ratio",
                {"--dds-config", profile.config("augurd"), "--max-agents", "100", "--workers", "1",
                 "--idle-timeout", "600"});
  const auto publish = [&](const std::string& file, const std::string& role) {
    return run_cli({"publish-tracks", file, "--rate", "0", "--wait", "10", "--domain", "176",
                    "--dds-config", profile.config(role)},
                   60s);
  };
  const auto admin = [&](const std::string& verb) {
    return run_cli({verb, "--domain", "176", "--dds-config", profile.config("admin"), "--json"},
                   30s);
  };
  std::set<std::uint64_t> own;
  for (std::uint64_t id = 1; id <= 20; ++id) own.insert(id);
  const CommandResult other = publish(frames_file(files, "other.jsonl", 1, 20, 3, false), "admin");
  ASSERT_EQ(other.exit_code, 0) << other.err;
  CommandResult first;
  ASSERT_TRUE(eventually(
      [&] {
        first = admin("agents");
        return first.exit_code == 0 && listed_agents(first) == own;
      },
      30s))
      << first.out << first.err << daemon.log();

  constexpr int kRuns = 7;
  constexpr int kPerRun = 15;
  for (int run = 0; run < kRuns; ++run) {
    const std::uint64_t first_id = 1000 + static_cast<std::uint64_t>(run) * 100;
    const CommandResult flood = publish(
        frames_file(files, "flood" + std::to_string(run) + ".jsonl", first_id, kPerRun, 3, false),
        "tracker");
    ASSERT_EQ(flood.exit_code, 0) << flood.err;
  }
  const std::uint64_t expected_tracks = 20 * 3 + kRuns * kPerRun * 3;
  ASSERT_TRUE(eventually(
      [&] {
        const CommandResult stats = admin("stats");
        return stats.exit_code == 0 &&
               nlohmann::json::parse(stats.out).at("tracks_received") == expected_tracks;
      },
      60s))
      << daemon.log();
  const CommandResult listed = admin("agents");
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const std::set<std::uint64_t> ids = listed_agents(listed);
  for (const std::uint64_t id : own)
    EXPECT_EQ(ids.count(id), 1u) << "agent " << id << " was evicted";
  EXPECT_EQ(ids.size(), 100u);
  const CommandResult stats = admin("stats");
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_EQ(nlohmann::json::parse(stats.out).at("agents_evicted"), 20 + kRuns * kPerRun - 100);
  EXPECT_THAT(daemon.log(), HasSubstr("DDS Security on (evictions per authenticated identity)"));
}

/// augurd started through prlimit(1) with `limit` (e.g. "--nofile=32:32"), run to its exit.
CommandResult run_daemon_with_limit(const std::string& limit, const std::string& models,
                                    std::uint32_t domain) {
  return run_program("/usr/bin/prlimit",
                     {limit, AUGURD_PATH, "--models", models, "--domain", std::to_string(domain)},
                     30s);
}

// Too few open files (ulimit -n 32, soft and hard): augurd refuses to start with a message that
// names the limit and its id. With a soft limit of 32 under a higher hard limit, augurd raises
// the soft limit itself and serves.
TEST(FaultClientsSystem, TooFewOpenFilesFailAtStartNamingTheLimit) {
  if (!std::filesystem::exists("/usr/bin/prlimit"))
    GTEST_SKIP() << "no /usr/bin/prlimit (util-linux)";
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 194});
  const CommandResult refused = run_daemon_with_limit("--nofile=32:32", models.path(), 166);
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_THAT(refused.err, HasSubstr("the open-file limit (RLIMIT_NOFILE, `ulimit -n`) is 32"));
  EXPECT_THAT(refused.err, HasSubstr("augurd needs at least 64"));
  EXPECT_THAT(refused.err, HasSubstr("[augur.server.106]"));

  TempDir logs;
  Process raised({"/usr/bin/prlimit", "--nofile=32:4096", AUGURD_PATH, "--models", models.path(),
                  "--domain", "166"},
                 logs.file("augurd.log"));
  TestBus bus(166);
  bus.wait_for_daemon(30s);
  bus.publish_observation(1, "test", 0, 1, 1.0);
  EXPECT_EQ(bus.take_estimates(1).size(), 1u) << raised.log();
  std::ifstream limits("/proc/" + std::to_string(raised.pid()) + "/limits");
  std::string line;
  std::string open_files;
  while (std::getline(limits, line)) {
    if (line.rfind("Max open files", 0) == 0) open_files = line;
  }
  EXPECT_THAT(open_files, HasSubstr("1024")) << "augurd did not raise its soft limit";
}

// Too little address space (ulimit -v 256 MiB): augurd refuses to start with a message that names
// the limit and its id, instead of failing somewhere inside DDS or a thread start.
TEST(FaultClientsSystem, TooLittleMemoryFailsAtStartNamingTheLimit) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: no RLIMIT_AS under ASan";
#endif
  if (!std::filesystem::exists("/usr/bin/prlimit"))
    GTEST_SKIP() << "no /usr/bin/prlimit (util-linux)";
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 195});
  const std::string limit = std::to_string(256u * 1024 * 1024);
  const CommandResult refused =
      run_daemon_with_limit("--as=" + limit + ":" + limit, models.path(), 167);
  EXPECT_EQ(refused.exit_code, 1) << refused.err;
  EXPECT_THAT(refused.err,
              HasSubstr("the address-space limit (RLIMIT_AS, `ulimit -v`) is 256 MiB"));
  EXPECT_THAT(refused.err, HasSubstr("[augur.server.107]"));
}

/// Sets the soft limit of `resource` of process `pid` (prlimit(2), as `prlimit --pid` does);
/// returns the limits it had.
rlimit set_soft_limit(pid_t pid, __rlimit_resource resource, rlim_t soft) {
  rlimit old{};
  if (::prlimit(pid, resource, nullptr, &old) != 0) throw std::runtime_error("prlimit(get) failed");
  const rlimit lowered{soft, old.rlim_max};
  if (::prlimit(pid, resource, &lowered, nullptr) != 0)
    throw std::runtime_error("prlimit(set) failed");
  return old;
}

/// The lowest file descriptor number `pid` has free: with RLIMIT_NOFILE at this value, the
/// process cannot open one more file.
rlim_t lowest_free_fd(pid_t pid) {
  std::set<long> open;
  for (const auto& entry :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd")) {
    open.insert(std::stol(entry.path().filename().string()));
  }
  rlim_t fd = 0;
  while (open.count(static_cast<long>(fd)) > 0) ++fd;
  return fd;
}

/// The catalogue entry of `name`, or null.
nlohmann::json catalog_entry(const nlohmann::json& catalog, const std::string& name) {
  for (const auto& entry : catalog.at("models")) {
    if (entry.at("name") == name) return entry;
  }
  return nullptr;
}

// The open-file limit lowered while augurd runs (prlimit on its pid, soft limit at its lowest
// free descriptor): a new model file and a new plugin .so in the models directory are rejected
// with a message that names the file, the limit and its id; augurd keeps running and keeps
// scoring with the model it had; once the limit is raised again both load, with no further
// change to the directory.
TEST(FaultClientsSystem, OpenFileLimitLoweredWhileRunningRejectsNewModelsUntilRaised) {
#if defined(__SANITIZE_ADDRESS__)
  // Seen: "registry.cpp:322: runtime error: member call ... object has invalid vptr" with augurd
  // at its limit. UBSan's vptr check probes memory through a pipe, which needs a descriptor.
  GTEST_SKIP() << "the sanitizers' vptr check needs a free file descriptor: no RLIMIT_NOFILE at "
                  "the edge under ASan + UBSan";
#endif
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 196});
  Daemon daemon(177, models.path(), kEpisodeMode);
  TestBus bus(177);
  bus.wait_for_daemon();
  bus.publish_observation(1, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);

  const pid_t pid = daemon.process().pid();
  const rlim_t limit = lowest_free_fd(pid);
  const rlimit old = set_soft_limit(pid, RLIMIT_NOFILE, limit);
  std::printf("augurd's RLIMIT_NOFILE lowered from %llu to %llu\n",
              static_cast<unsigned long long>(old.rlim_cur),
              static_cast<unsigned long long>(limit));
  write_model(models.file("beta.json"), {"beta", external_encoder(3), 2, 3, 197});
#if defined(AUGUR_SYMBOL_PLUGIN_PATH)
  std::filesystem::copy_file(AUGUR_SYMBOL_PLUGIN_PATH, models.file(".zigzag_demo.so.part"));
  std::filesystem::rename(models.file(".zigzag_demo.so.part"), models.file("zigzag_demo.so"));
#endif
  const std::string files_limit =
      "too many open files (RLIMIT_NOFILE " + std::to_string(limit) + ")";
  ASSERT_TRUE(eventually(
      [&] {
        const std::string log = daemon.log();
        return log.find(models.file("beta.json") + ": ") != std::string::npos &&
               log.find(files_limit) != std::string::npos;
      },
      10s))
      << daemon.log();
  EXPECT_THAT(daemon.log(), HasSubstr("[augur.registry.106]"));
  const auto rejected = bus.wait_for_catalog([](const nlohmann::json& catalog) {
    const nlohmann::json beta = catalog_entry(catalog, "beta");
    return !beta.is_null() && beta.at("status") == "error";
  });
  ASSERT_TRUE(rejected.has_value());
  EXPECT_THAT(catalog_entry(*rejected, "beta").at("error").get<std::string>(),
              HasSubstr(files_limit));
#if defined(AUGUR_SYMBOL_PLUGIN_PATH)
  ASSERT_TRUE(eventually(
      [&] {
        const std::string log = daemon.log();
        return log.find(models.file("zigzag_demo.so") + ": ") != std::string::npos;
      },
      10s))
      << daemon.log();
  EXPECT_THAT(daemon.log(),
              HasSubstr("rejected " + models.file("zigzag_demo.so") + ": " +
                        models.file("zigzag_demo.so") + ": cannot open: " + files_limit));
#endif
  // Still serving with what it had.
  bus.publish_observation(1, "test", 1, 2, 2.0);
  const auto next = bus.take_estimates(1);
  ASSERT_EQ(next.size(), 1u);
  EXPECT_EQ(next[0].at("t"), 2);
  EXPECT_TRUE(daemon.process().running());

  set_soft_limit(pid, RLIMIT_NOFILE, old.rlim_cur);
  const auto loaded = bus.wait_for_catalog(
      [](const nlohmann::json& catalog) {
        const nlohmann::json beta = catalog_entry(catalog, "beta");
        bool all = !beta.is_null() && beta.at("status") == "loaded";
#if defined(AUGUR_SYMBOL_PLUGIN_PATH)
        const nlohmann::json plugin = catalog_entry(catalog, "zigzag_demo");
        all = all && !plugin.is_null() && plugin.at("status") == "loaded";
#endif
        return all;
      },
      20s);
  EXPECT_TRUE(loaded.has_value()) << "the new models did not load once the limit was raised\n"
                                  << daemon.log();
  EXPECT_TRUE(daemon.process().running());
}

// The address-space limit tightened while augurd runs (prlimit on its pid: what it has mapped
// plus 4 MiB) so that a large new model file (7 MB, its description) cannot be read: the file is
// rejected with a message that names it, the limit and its id; augurd keeps running and scoring
// with the model it had; once the limit is raised again the file loads. Cyclone DDS aborts on
// an allocation that fails (ddsrt_malloc); this passes because its own allocations still fit.
TEST(FaultClientsSystem, AddressSpaceLimitTightenedWhileRunningRejectsALargeModel) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves terabytes of address space: no RLIMIT_AS under ASan";
#endif
  TempDir models;
  write_model(models.file("alpha.json"), {"alpha", external_encoder(3), 2, 3, 198});
  Daemon daemon(178, models.path(), kEpisodeMode);
  TestBus bus(178);
  bus.wait_for_daemon();
  bus.publish_observation(1, "test", 0, 1, 1.0);
  ASSERT_EQ(bus.take_estimates(1).size(), 1u);

  const pid_t pid = daemon.process().pid();
  long mapped_kib = 0;
  {
    std::ifstream status("/proc/" + std::to_string(pid) + "/status");
    std::string line;
    while (std::getline(status, line)) {
      if (line.rfind("VmSize:", 0) == 0) mapped_kib = std::stol(line.substr(7));
    }
  }
  ASSERT_GT(mapped_kib, 0);
  const rlim_t limit = (static_cast<rlim_t>(mapped_kib) / 1024 + 4) * 1024 * 1024;
  const rlimit old = set_soft_limit(pid, RLIMIT_AS, limit);
  nlohmann::json large = model_json({"large", external_encoder(3), 2, 3, 199});
  large["description"] = std::string(7u * 1024 * 1024, 'x');
  write_file(models.file("large.json"), large.dump());
  const std::string memory_limit =
      "out of memory (RLIMIT_AS " + std::to_string(limit / (1024 * 1024)) + " MiB)";
  ASSERT_TRUE(eventually(
      [&] {
        const std::string log = daemon.log();
        return log.find(models.file("large.json") + ": ") != std::string::npos &&
               log.find(memory_limit) != std::string::npos;
      },
      10s))
      << daemon.log();
  EXPECT_THAT(daemon.log(), HasSubstr("[augur.registry.107]"));
  bus.publish_observation(1, "test", 1, 2, 2.0);
  const auto next = bus.take_estimates(1);
  ASSERT_EQ(next.size(), 1u) << daemon.log();
  EXPECT_EQ(next[0].at("t"), 2);
  EXPECT_TRUE(daemon.process().running());

  set_soft_limit(pid, RLIMIT_AS, old.rlim_cur);
  const auto loaded = bus.wait_for_catalog(
      [](const nlohmann::json& catalog) {
        const nlohmann::json entry = catalog_entry(catalog, "large");
        return !entry.is_null() && entry.at("status") == "loaded";
      },
      20s);
  EXPECT_TRUE(loaded.has_value()) << "the large model did not load once the limit was raised\n"
                                  << daemon.log();
  EXPECT_TRUE(daemon.process().running());
}

}  // namespace
}  // namespace augur::test
