// shard_system_test.cpp: three augurd instances (--shard 0/3, 1/3, 2/3) on one domain share a
// fleet: each agent is scored by the one instance the shard hash names, and the clients see one
// service (augur agents, query and stats); a shard that is down is named, in augur stats and on
// the status topic.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "agent_hash.hpp"  // server/src: the documented shard hash, header-only
#include "augur/core/encoder.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "system_support.hpp"

namespace augur::test {
// A named namespace: the server system tests are unity-batched.
namespace shards {

using nlohmann::json;
using server::shard_of_agent;

constexpr std::uint32_t kThreeShardsDomain = 114;
constexpr std::uint32_t kShardDownDomain = 115;
constexpr std::uint32_t kManyAgentsDomain = 116;
constexpr std::uint32_t kObservationsDomain = 117;
constexpr std::uint32_t kDownNoticeDomain = 156;
constexpr std::uint32_t kShards = 3;
constexpr std::size_t kAgents = 30;
constexpr std::uint64_t kFrames = 65;     // six legs of 10 frames and a few more
constexpr std::uint64_t kLegFrames = 10;  // frames per straight leg
constexpr double kFrameStep = 0.1;        // s of sensor time between frames
constexpr double kFirstStamp = 3000.0;

std::uint64_t agent_id(std::size_t a) {
  return 501 + a;
}

/// Stamps as augurd reads them back from TestBus::publish_tracks (whole nanoseconds).
double seen_by_augurd(double stamp_s) {
  const long long nanoseconds = std::llround(stamp_s * 1e9);
  return static_cast<std::int32_t>(nanoseconds / 1000000000) +
         static_cast<std::uint32_t>(nanoseconds % 1000000000) * 1e-9;
}

/// kAgents agents driving legs at 0.5 m/s, turning +90° and back, each from its own heading; the
/// heading-change encoder augurd runs says which frames complete an event of which agent (one
/// estimate each, in the episodes mode).
class Fleet {
 public:
  Fleet() : encoders_(kAgents, TrackEncoder(TrackEncoderParams{})), x_(kAgents), y_(kAgents) {}
  static double stamp(std::uint64_t frame) { return kFirstStamp + frame * kFrameStep; }
  std::vector<TestBus::TrackState> frame(std::uint64_t frame) {
    std::vector<TestBus::TrackState> tracks;
    for (std::size_t a = 0; a < kAgents; ++a) {
      const double pi = 3.14159265358979323846;
      const double heading = static_cast<double>(a) * 7.0 * pi / 180.0 +
                             ((frame / kLegFrames) % 2 == 0 ? 0.0 : pi / 2);
      TestBus::TrackState track{agent_id(a), x_[a], y_[a], 0.5 * std::cos(heading),
                                0.5 * std::sin(heading)};
      x_[a] += track.vx * kFrameStep;
      y_[a] += track.vy * kFrameStep;
      if (encoders_[a].observe(
              {seen_by_augurd(stamp(frame)), track.x, track.y, track.vx, track.vy})) {
        ++predicted[agent_id(a)];
        ++predicted_total;
      }
      tracks.push_back(track);
    }
    return tracks;
  }
  std::map<std::uint64_t, std::size_t> predicted;  ///< estimates each agent's events give
  std::size_t predicted_total = 0;

 private:
  std::vector<TrackEncoder> encoders_;
  std::vector<double> x_;
  std::vector<double> y_;
};

/// A participant's GUID as a string of its 16 bytes (a map key).
std::string guid_key(const dds_guid_t& guid) {
  return std::string(reinterpret_cast<const char*>(guid.v), sizeof guid.v);
}

/// The participant that wrote through `writer`, a publication matched by `reader`.
std::string participant_of(dds_entity_t reader, dds_instance_handle_t writer) {
  dds_builtintopic_endpoint_t* endpoint = dds_get_matched_publication_data(reader, writer);
  if (endpoint == nullptr) throw std::runtime_error("a writer that is not matched");
  const std::string key = guid_key(endpoint->participant_key);
  dds_builtintopic_free_endpoint(endpoint);
  return key;
}

/// The test's own readers of estimates (lossless) and of rt/augur/status (every sample of every
/// instance), keeping the writer of each.
class ShardReaders {
 public:
  explicit ShardReaders(const dds::Participant& participant) {
    const dds::Qos lossless = dds::lossless_reader_qos();
    estimates_ = dds::check(
        dds_create_reader(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
            lossless.get(), nullptr),
        "reader(likelihoods)");
    dds::Qos status_qos = dds::latest_state_qos();
    dds_qset_history(status_qos.get(), DDS_HISTORY_KEEP_LAST, 64);
    status_ = dds::check(
        dds_create_reader(
            participant.handle(),
            participant.topic(&augur_msgs_msg_dds__DaemonStatus__desc, dds::kStatusTopic),
            status_qos.get(), nullptr),
        "reader(status)");
  }
  void take() {
    while (true) {
      void* samples[64] = {};
      dds_sample_info_t infos[64];
      const int taken = dds_take(estimates_, samples, infos, 64, 64);
      if (taken <= 0) break;
      for (int i = 0; i < taken; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& estimate = *static_cast<const dds::BehaviorEstimate*>(samples[i]);
        estimates.push_back({estimate.agent_id, infos[i].publication_handle});
      }
      dds_return_loan(estimates_, samples, taken);
    }
  }
  /// The instance each participant is, from the frame_id of its status samples.
  std::map<std::string, std::string> status_frame_ids() {
    while (true) {
      void* samples[16] = {};
      dds_sample_info_t infos[16];
      const int taken = dds_take(status_, samples, infos, 16, 16);
      if (taken <= 0) break;
      for (int i = 0; i < taken; ++i) {
        if (!infos[i].valid_data) continue;
        const auto& status = *static_cast<const dds::DaemonStatus*>(samples[i]);
        frame_ids_[participant_of(status_, infos[i].publication_handle)] =
            status.header.frame_id != nullptr ? status.header.frame_id : "";
      }
      dds_return_loan(status_, samples, taken);
    }
    return frame_ids_;
  }
  std::string writer_participant(dds_instance_handle_t writer) const {
    return participant_of(estimates_, writer);
  }

  struct Received {
    std::uint64_t agent_id;
    dds_instance_handle_t writer;
  };
  std::vector<Received> estimates;

 private:
  dds_entity_t estimates_ = 0;
  dds_entity_t status_ = 0;
  std::map<std::string, std::string> frame_ids_;
};

/// Two heading-change models (every estimate carries both), long enough that no episode restarts.
void write_shard_test_models(const TempDir& models) {
  write_model(models.file("square.json"),
              {"square", {{"name", "heading_change"}}, 2, 12, 51, 20.0});
  write_model(models.file("zigzag.json"),
              {"zigzag", {{"name", "heading_change"}}, 3, 12, 52, 30.0});
}

std::vector<std::string> shard_args(std::uint32_t index, std::uint32_t count) {
  std::vector<std::string> args = kEpisodeMode;
  args.insert(args.end(),
              {"--workers", "2", "--shard", std::to_string(index) + "/" + std::to_string(count)});
  return args;
}

std::string logs_of(const std::vector<std::unique_ptr<Daemon>>& daemons) {
  std::string logs;
  for (std::size_t i = 0; i < daemons.size(); ++i)
    logs += "--- shard " + std::to_string(i) + ":\n" + daemons[i]->log();
  return logs;
}

// Three instances, 30 agents: every agent's estimates come from exactly the instance that
// shard_of_agent(id, 3) names (told apart by the participant of the writer and the frame_id
// "augur/shard/K/3" of that participant's status), as many as the encoder predicts (none twice,
// none missing), spread over that instance's two workers; each instance counts exactly its own
// agents' tracks as received and the others' as tracks_other_shards; and augur agents, query and
// stats, the real CLI, see one service.
TEST(ShardSystem, ThreeInstancesScoreEachAgentOnceAndListEveryAgentOnce) {
  TempDir models;
  write_shard_test_models(models);
  std::vector<std::unique_ptr<Daemon>> daemons;
  for (std::uint32_t k = 0; k < kShards; ++k) {
    daemons.push_back(
        std::make_unique<Daemon>(kThreeShardsDomain, models.path(), shard_args(k, kShards)));
  }
  TestBus bus(kThreeShardsDomain);
  ShardReaders readers(bus.participant());
  try {
    bus.wait_for_daemon(20s, true, kShards);
  } catch (const std::exception& e) {
    FAIL() << e.what() << "\n" << logs_of(daemons);
  }

  std::map<std::uint32_t, std::set<std::uint64_t>> agents_of_shard;
  for (std::size_t a = 0; a < kAgents; ++a)
    agents_of_shard[shard_of_agent(agent_id(a), kShards)].insert(agent_id(a));
  ASSERT_EQ(agents_of_shard.size(), kShards) << "every shard should have agents";

  // One frame with events at a time: all its estimates arrive before the next is sent.
  Fleet fleet;
  for (std::uint64_t frame = 0; frame < kFrames; ++frame) {
    const std::size_t before = fleet.predicted_total;
    bus.publish_tracks(fleet.frame(frame), Fleet::stamp(frame));
    if (fleet.predicted_total == before) continue;
    const bool arrived = eventually(
        [&] {
          readers.take();
          return readers.estimates.size() >= fleet.predicted_total;
        },
        15s);
    ASSERT_TRUE(arrived) << "frame " << frame << ": " << readers.estimates.size() << " of "
                         << fleet.predicted_total << " estimates\n"
                         << logs_of(daemons);
  }
  std::this_thread::sleep_for(300ms);  // anything beyond the prediction would show now
  readers.take();
  ASSERT_GT(fleet.predicted_total, 4 * kAgents);
  EXPECT_EQ(readers.estimates.size(), fleet.predicted_total);

  // Which instance each participant is: its status says so.
  std::map<std::string, std::string> frame_ids;
  ASSERT_TRUE(eventually(
      [&] {
        frame_ids = readers.status_frame_ids();
        return frame_ids.size() >= kShards;
      },
      5s));
  std::map<std::string, std::uint32_t> shard_of_participant;
  for (const auto& [participant, frame_id] : frame_ids) {
    for (std::uint32_t k = 0; k < kShards; ++k) {
      if (frame_id == "augur/shard/" + std::to_string(k) + "/3")
        shard_of_participant[participant] = k;
    }
  }
  ASSERT_EQ(shard_of_participant.size(), kShards);

  std::map<std::uint64_t, std::size_t> received;
  std::map<std::uint32_t, std::set<dds_instance_handle_t>> writers_of_shard;
  std::map<std::uint32_t, std::set<std::uint64_t>> workers_of_shard;  // as spread_agent_id says
  for (const auto& estimate : readers.estimates) {
    ++received[estimate.agent_id];
    const std::string participant = readers.writer_participant(estimate.writer);
    ASSERT_EQ(shard_of_participant.count(participant), 1u);
    const std::uint32_t shard = shard_of_participant[participant];
    EXPECT_EQ(shard, shard_of_agent(estimate.agent_id, kShards))
        << "agent " << estimate.agent_id << " scored by shard " << shard;
    writers_of_shard[shard].insert(estimate.writer);
    workers_of_shard[shard].insert(server::spread_agent_id(estimate.agent_id) % 2);
  }
  EXPECT_EQ(received, fleet.predicted) << "every agent's estimates, once each";
  for (std::uint32_t k = 0; k < kShards; ++k) {
    EXPECT_EQ(workers_of_shard[k].size(), 2u) << "shard " << k << "'s agents span both workers";
    EXPECT_EQ(writers_of_shard[k].size(), workers_of_shard[k].size())
        << "shard " << k << ": one writer per worker that scored";
  }

  // Each instance received exactly its own agents' tracks, and scored and counts only those.
  const std::vector<json> stats = bus.shard_stats(kShards);
  for (std::uint32_t k = 0; k < kShards; ++k) {
    SCOPED_TRACE("shard " + std::to_string(k));
    const std::size_t own = agents_of_shard[k].size();
    std::size_t own_estimates = 0;
    for (std::uint64_t id : agents_of_shard[k]) own_estimates += fleet.predicted[id];
    EXPECT_EQ(stats[k].at("shard"), (json{{"index", k}, {"count", kShards}}));
    EXPECT_EQ(stats[k].at("tracks_received").get<std::uint64_t>(), kFrames * own);
    EXPECT_EQ(stats[k].at("tracks_other_shards").get<std::uint64_t>(), kFrames * (kAgents - own));
    EXPECT_EQ(stats[k].at("agents").get<std::size_t>(), own);
    EXPECT_EQ(stats[k].at("estimates_published").get<std::size_t>(), own_estimates);
    for (const auto& [reason, count] : stats[k].at("rejected").items())
      EXPECT_EQ(count.get<std::uint64_t>(), 0u) << reason;
  }

  // augur agents lists every agent of every shard exactly once, in ascending id order.
  const CommandResult agents =
      run_cli({"agents", "--domain", std::to_string(kThreeShardsDomain), "--json"});
  ASSERT_EQ(agents.exit_code, 0) << agents.err;
  std::vector<std::uint64_t> listed;
  const json agents_listed = json::parse(agents.out);
  for (const json& agent : agents_listed.at("agents"))
    listed.push_back(agent.at("agent_id").get<std::uint64_t>());
  std::vector<std::uint64_t> all;
  for (std::size_t a = 0; a < kAgents; ++a) all.push_back(agent_id(a));
  EXPECT_EQ(listed, all) << agents.out << agents.err;

  // augur query reaches the agents of every shard (only the owner answers).
  for (const auto& [shard, ids] : agents_of_shard) {
    const std::uint64_t id = *ids.begin();
    const CommandResult query = run_cli(
        {"query", std::to_string(id), "--domain", std::to_string(kThreeShardsDomain), "--json"});
    ASSERT_EQ(query.exit_code, 0) << "shard " << shard << ": " << query.err;
    EXPECT_EQ(json::parse(query.out).at("agent_id").get<std::uint64_t>(), id);
  }

  // augur stats shows every shard's counters.
  const CommandResult cli_stats =
      run_cli({"stats", "--domain", std::to_string(kThreeShardsDomain), "--json"});
  ASSERT_EQ(cli_stats.exit_code, 0) << cli_stats.err;
  const json shown = json::parse(cli_stats.out);
  EXPECT_EQ(shown.at("shard_count"), kShards);
  ASSERT_EQ(shown.at("shards").size(), kShards);
  EXPECT_TRUE(shown.at("missing_shards").empty());
  for (std::uint32_t k = 0; k < kShards; ++k)
    EXPECT_EQ(shown.at("shards")[k].at("shard").at("index"), k);
}

// More agents than one page of list_agents holds (1,024), on every shard: each instance answers
// each page with its own agents, and augur agents still lists every agent exactly once, in
// ascending id order (the round keeps what is below the smallest next_agent_id of the shards).
TEST(ShardSystem, ManyAgentsAreListedOnceAcrossTheShardsPages) {
  constexpr std::uint64_t kManyAgents = 3300;
  TempDir models;
  write_shard_test_models(models);
  std::vector<std::unique_ptr<Daemon>> daemons;
  for (std::uint32_t k = 0; k < kShards; ++k) {
    daemons.push_back(
        std::make_unique<Daemon>(kManyAgentsDomain, models.path(), shard_args(k, kShards)));
  }
  TestBus bus(kManyAgentsDomain);
  try {
    bus.wait_for_daemon(20s, true, kShards);
  } catch (const std::exception& e) {
    FAIL() << e.what() << "\n" << logs_of(daemons);
  }
  std::vector<TestBus::TrackState> tracks;
  std::map<std::uint32_t, std::uint64_t> per_shard;
  for (std::uint64_t i = 0; i < kManyAgents; ++i) {
    const std::uint64_t id = 7 + i * 7919;  // scattered ids
    tracks.push_back({id, 0.0, 0.0, 0.5, 0.0});
    ++per_shard[shard_of_agent(id, kShards)];
  }
  for (const auto& [shard, count] : per_shard) ASSERT_GT(count, 1024u) << "shard " << shard;
  bus.publish_tracks(tracks, 100.0);
  ASSERT_TRUE(eventually(
      [&] {
        std::uint64_t agents = 0;
        for (const json& stats : bus.shard_stats(kShards))
          agents += stats.at("agents").get<std::uint64_t>();
        return agents == kManyAgents;
      },
      15s))
      << logs_of(daemons);
  const CommandResult listed =
      run_cli({"agents", "--domain", std::to_string(kManyAgentsDomain), "--json"}, 60s);
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  const json payload = json::parse(listed.out);
  std::vector<std::uint64_t> ids;
  for (const json& agent : payload.at("agents")) ids.push_back(agent.at("agent_id"));
  std::vector<std::uint64_t> expected;
  for (const auto& track : tracks) expected.push_back(track.agent_id);
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(ids, expected);
}

// Observations, and scoring on the ingest thread (--workers 0, whose one reliable track reader
// routes the tracks): shard 0 of 2 inline and shard 1 of 2 with two workers each keep only their
// own agents' observations and tracks, count the others' as *_other_shards, and every agent's
// observations are scored once.
TEST(ShardSystem, ObservationsAndInlineScoringKeepOnlyTheShardsAgents) {
  constexpr std::uint64_t kObservedAgents = 20;
  constexpr std::uint64_t kPerAgent = 3;
  TempDir models;
  write_model(models.file("obs.json"), {"obs", external_encoder(3), 2, 3, 7, 4.0});
  std::vector<std::string> inline_args = kEpisodeMode;
  inline_args.insert(inline_args.end(), {"--workers", "0", "--shard", "0/2"});
  Daemon inline_shard(kObservationsDomain, models.path(), inline_args);
  Daemon worker_shard(kObservationsDomain, models.path(), shard_args(1, 2));
  TestBus bus(kObservationsDomain);
  try {
    bus.wait_for_daemon(20s, true, 2);
  } catch (const std::exception& e) {
    FAIL() << e.what() << "\n" << inline_shard.log() << worker_shard.log();
  }
  std::vector<TestBus::TrackState> tracks;
  std::map<std::uint32_t, std::uint64_t> own;
  for (std::uint64_t id = 1; id <= kObservedAgents; ++id) {
    tracks.push_back({id, 0.0, 0.0, 0.5, 0.0});
    ++own[shard_of_agent(id, 2)];
    for (std::uint64_t k = 1; k <= kPerAgent; ++k)
      bus.publish_observation(id, "test", static_cast<std::uint32_t>(k % 3), k, 50.0 + k);
  }
  bus.publish_tracks(tracks, 60.0);
  const std::vector<json> estimates = bus.take_estimates(kObservedAgents * kPerAgent + 1, 3s);
  std::map<std::uint64_t, std::size_t> per_agent;
  for (const json& estimate : estimates) ++per_agent[estimate.at("agent_id").get<std::uint64_t>()];
  EXPECT_EQ(estimates.size(), kObservedAgents * kPerAgent);
  for (std::uint64_t id = 1; id <= kObservedAgents; ++id)
    EXPECT_EQ(per_agent[id], kPerAgent) << "agent " << id;

  const std::vector<json> stats = bus.shard_stats(2);
  for (std::uint32_t k = 0; k < 2; ++k) {
    SCOPED_TRACE("shard " + std::to_string(k));
    const std::uint64_t others = kObservedAgents - own[k];
    EXPECT_EQ(stats[k].at("workers"), k == 0 ? 0 : 2);
    EXPECT_EQ(stats[k].at("observations_received"), own[k] * kPerAgent);
    EXPECT_EQ(stats[k].at("observations_other_shards"), others * kPerAgent);
    EXPECT_EQ(stats[k].at("tracks_received"), own[k]);
    EXPECT_EQ(stats[k].at("tracks_other_shards"), others);
    EXPECT_EQ(stats[k].at("estimates_published"), own[k] * kPerAgent);
  }
}

// Shard 1 of 2 is not running: augur agents refuses to list half the agents and names the
// missing shard, augur stats shows the shard that answered and the one that did not (exit 1),
// and the running shard still answers for its own agents.
TEST(ShardSystem, AShardThatIsDownIsNamed) {
  TempDir models;
  write_shard_test_models(models);
  Daemon only(kShardDownDomain, models.path(), shard_args(0, 2));
  TestBus bus(kShardDownDomain);
  bus.wait_for_daemon(20s, true, 1);
  const std::string domain = std::to_string(kShardDownDomain);

  const CommandResult agents = run_cli({"agents", "--domain", domain, "--timeout", "2"});
  EXPECT_EQ(agents.exit_code, 1);
  EXPECT_NE(agents.err.find("did not come from shard 1 of 2"), std::string::npos) << agents.err;

  const CommandResult stats = run_cli({"stats", "--domain", domain, "--json", "--timeout", "2"});
  EXPECT_EQ(stats.exit_code, 1) << stats.err;
  const json shown = json::parse(stats.out);
  EXPECT_EQ(shown.at("shard_count"), 2);
  EXPECT_EQ(shown.at("missing_shards"), json::array({1}));
  ASSERT_EQ(shown.at("shards").size(), 1u);
  EXPECT_EQ(shown.at("shards")[0].at("shard").at("index"), 0);

  // An agent of shard 0 (id 1 hashes to 0 of 2): its owner answers, here "unknown agent" (2).
  ASSERT_EQ(shard_of_agent(1, 2), 0u);
  const CommandResult known = run_cli({"query", "1", "--domain", domain, "--timeout", "2"});
  EXPECT_EQ(known.exit_code, 2) << known.err;
  // An agent of shard 1 (id 2): nobody answers.
  ASSERT_EQ(shard_of_agent(2, 2), 1u);
  const CommandResult orphan = run_cli({"query", "2", "--domain", domain, "--timeout", "2"});
  EXPECT_EQ(orphan.exit_code, 1) << orphan.err;
  EXPECT_NE(orphan.err.find("no reply"), std::string::npos) << orphan.err;
  EXPECT_NE(only.log().find("shard 0/2"), std::string::npos) << only.log();
}

// With a status period of 0.5 s (down after 3 periods): shard 0 of 2, alone, announces on
// rt/augur/status that shard 1 is down (frame id augur/shard/1/2/down); once shard 1 runs the
// notice stops; after a kill -9 of shard 1 it comes back.
TEST(ShardSystem, AShardThatIsDownIsAnnouncedOnTheStatusTopic) {
  TempDir models;
  write_shard_test_models(models);
  TempDir configs;
  write_file(configs.file("augurd.json"), R"({"status_period_s": 0.5})");
  const auto args = [&](std::uint32_t index) {
    std::vector<std::string> with_config = shard_args(index, 2);
    with_config.insert(with_config.end(), {"--config", configs.file("augurd.json")});
    return with_config;
  };
  const std::string notice = "augur/shard/1/2/down";
  Daemon first(kDownNoticeDomain, models.path(), args(0));
  TestBus bus(kDownNoticeDomain);
  StatusFrames status(bus.participant());
  ASSERT_TRUE(status.wait_for(notice, 15s)) << first.log();
  EXPECT_NE(first.log().find("shard 1/2 is down"), std::string::npos) << first.log();

  auto second = std::make_unique<Daemon>(kDownNoticeDomain, models.path(), args(1));
  ASSERT_TRUE(status.wait_for("augur/shard/1/2", 20s)) << second->log();
  // The first instance sees it at its next status at the latest; after that, no notice.
  ASSERT_TRUE(
      eventually([&] { return first.log().find("shard 1/2 is back") != std::string::npos; }, 5s))
      << first.log();
  std::this_thread::sleep_for(500ms);  // a notice written just before is in flight
  status.take();
  std::this_thread::sleep_for(3s);  // six status periods
  const std::set<std::string> while_up = status.take();
  EXPECT_EQ(while_up.count(notice), 0u);
  EXPECT_EQ(while_up.count("augur/shard/0/2"), 1u);
  EXPECT_EQ(while_up.count("augur/shard/1/2"), 1u);

  second->process().send(SIGKILL);
  second->process().wait(5s);
  EXPECT_TRUE(status.wait_for(notice, 10s)) << first.log();
  second.reset();
}

}  // namespace shards
}  // namespace augur::test
