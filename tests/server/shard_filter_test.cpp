// shard_filter_test.cpp: the stable shard hash of agent ids (values computed independently, with
// Python), its independence from the worker split, and TrackIntake keeping only its instance's
// and its worker's agents, counting the other shards' tracks once.
#include <dds/dds.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <map>
#include <set>
#include <stdexcept>
#include <vector>

#include "agent_hash.hpp"
#include "augur/dds/participant.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "track_intake.hpp"

namespace augur::server {
namespace {

// docs/protocol.md, "Sharding": shard = fmix64(agent_id) mod N. The hashes were computed with
// Python (not with this code):
//   def fmix64(k):
//       M = 2**64 - 1
//       k ^= k >> 33; k = (k * 0xff51afd7ed558ccd) & M; k ^= k >> 33
//       k = (k * 0xc4ceb9fe1a85ec53) & M; k ^= k >> 33; return k
TEST(ShardHash, IsMurmur3Fmix64OfTheAgentIdModN) {
  struct Example {
    std::uint64_t agent_id;
    std::uint64_t hash;
    std::uint32_t of_two;
    std::uint32_t of_three;
  };
  const Example examples[] = {
      {0, 0x0000000000000000ULL, 0, 0},
      {1, 0xb456bcfc34c2cb2cULL, 0, 2},
      {2, 0x3abf2a20650683e7ULL, 1, 0},
      {3, 0x0b5181c509f8d8ceULL, 0, 2},
      {4, 0x47900468a8f01875ULL, 1, 2},
      {5, 0xd66ad737d54c5575ULL, 1, 1},
      {6, 0xe8b4b3b1c77c4573ULL, 1, 0},
      {7, 0x740729cbe468d1ddULL, 1, 1},
      {42, 0x810879608e4259ccULL, 0, 0},
      {1000, 0xaf002c114878da41ULL, 1, 0},
      {1001, 0x59505935b2c498acULL, 0, 1},
      {9223372036854775808ULL, 0x8f780810af31a493ULL, 1, 0},
      {18446744073709551615ULL, 0x64b5720b4b825f21ULL, 1, 1},
  };
  for (const Example& example : examples) {
    SCOPED_TRACE(example.agent_id);
    EXPECT_EQ(shard_hash(example.agent_id), example.hash);
    EXPECT_EQ(shard_of_agent(example.agent_id, 1), 0u);
    EXPECT_EQ(shard_of_agent(example.agent_id, 2), example.of_two);
    EXPECT_EQ(shard_of_agent(example.agent_id, 3), example.of_three);
    EXPECT_TRUE((InstanceShard{example.of_three, 3}.owns(example.agent_id)));
    EXPECT_FALSE((InstanceShard{(example.of_three + 1) % 3, 3}.owns(example.agent_id)));
    EXPECT_TRUE(InstanceShard{}.owns(example.agent_id));  // unsharded: every agent
  }
}

// The shard and the worker inside it come from different mixers: the agents of every shard
// spread evenly over that instance's workers (each (shard, worker) cell within 10 % of its share,
// over 30,000 sequential ids), so that sharding never leaves a worker idle.
TEST(ShardHash, TheAgentsOfOneShardSpreadOverItsWorkers) {
  constexpr std::uint64_t kAgents = 30000;
  for (std::uint32_t shards : {2u, 3u, 4u}) {
    for (std::uint64_t workers : {2u, 3u, 4u}) {
      std::map<std::pair<std::uint32_t, std::uint64_t>, std::uint64_t> cells;
      for (std::uint64_t id = 1; id <= kAgents; ++id) {
        ++cells[{shard_of_agent(id, shards), spread_agent_id(id) % workers}];
      }
      ASSERT_EQ(cells.size(), shards * workers);
      const double share = static_cast<double>(kAgents) / static_cast<double>(shards * workers);
      for (const auto& [cell, count] : cells) {
        EXPECT_NEAR(static_cast<double>(count), share, 0.1 * share)
            << "shard " << cell.first << " of " << shards << ", worker " << cell.second << " of "
            << workers;
      }
    }
  }
}

/// One frame of tracks written and read on one participant (domain 231), each reader a
/// TrackIntake's.
class IntakeBench {
 public:
  IntakeBench() : participant_(231, "") {
    topic_ = participant_.topic(&augur_msgs_msg_dds__TrackArray__desc, "shard_filter_test");
    const dds::Qos qos = dds::lossless_reader_qos();
    writer_ = dds::check(dds_create_writer(participant_.handle(), topic_, qos.get(), nullptr),
                         "dds_create_writer");
  }
  dds_entity_t reader() {
    const dds::Qos qos = dds::lossless_reader_qos();
    return dds::check(dds_create_reader(participant_.handle(), topic_, qos.get(), nullptr),
                      "dds_create_reader");
  }
  void write(const std::vector<std::uint64_t>& agent_ids) {
    std::vector<dds::Track> tracks(agent_ids.size());
    for (std::size_t i = 0; i < agent_ids.size(); ++i) {
      tracks[i] = dds::Track{};
      tracks[i].agent_id = agent_ids[i];
      tracks[i].x = static_cast<double>(i);
    }
    dds::TrackArray frame{};
    frame.header.stamp.sec = 100;
    frame.header.frame_id = const_cast<char*>("map");
    frame.tracks._buffer = tracks.data();
    frame.tracks._length = frame.tracks._maximum = static_cast<std::uint32_t>(tracks.size());
    dds::check_status(dds_write(writer_, &frame), "dds_write");
  }
  /// Waits until `reader` holds a sample.
  static void wait_for_sample(dds_entity_t reader) {
    for (int attempt = 0; attempt < 2000; ++attempt) {
      void* samples[1] = {};
      dds_sample_info_t info;
      if (dds_read(reader, samples, &info, 1, 1) == 1) {
        dds_return_loan(reader, samples, 1);
        return;
      }
      dds_sleepfor(DDS_MSECS(1));
    }
    throw std::runtime_error("no sample");
  }

 private:
  dds::Participant participant_;
  dds_entity_t topic_ = 0;
  dds_entity_t writer_ = 0;
};

std::set<std::uint64_t> ids_of(const TrackBatch& batch) {
  std::set<std::uint64_t> ids;
  for (const TrackInput& track : batch.tracks) ids.insert(track.agent_id);
  return ids;
}

// Shard 1 of 3 with two workers: the intake hands each worker the agents that are both the
// instance's and that worker's, together exactly the instance's; the other shards' tracks are
// counted in tracks_other_shards, never as received.
TEST(ShardFilter, EachWorkerGetsItsInstancesAgentsOfItsOwn) {
  IntakeBench bench;
  const dds_entity_t reader = bench.reader();
  InputCounters counters;
  TrackIntake intake(reader, false, counters, 2, InstanceShard{1, 3});
  std::vector<std::uint64_t> agent_ids;
  for (std::uint64_t id = 1; id <= 60; ++id) agent_ids.push_back(id);
  bench.write(agent_ids);
  IntakeBench::wait_for_sample(reader);

  std::vector<TrackBatch> per_worker(2);
  EXPECT_EQ(intake.take(0, per_worker), 1);
  std::set<std::uint64_t> instance_ids, first_ids, second_ids;
  for (std::uint64_t id : agent_ids) {
    if (shard_of_agent(id, 3) != 1) continue;
    instance_ids.insert(id);
    (spread_agent_id(id) % 2 == 0 ? first_ids : second_ids).insert(id);
  }
  ASSERT_FALSE(first_ids.empty());
  ASSERT_FALSE(second_ids.empty());
  EXPECT_EQ(ids_of(per_worker[0]), first_ids);
  EXPECT_EQ(ids_of(per_worker[1]), second_ids);
  EXPECT_EQ(counters.tracks_received.load(), instance_ids.size());
  EXPECT_EQ(counters.tracks_other_shards.load(), agent_ids.size() - instance_ids.size());
}

// With three workers and two shards, the routing drops the other shards' agents
// before they reach any worker's batch.
TEST(ShardFilter, RoutedTracksHoldOnlyTheInstancesAgents) {
  IntakeBench bench;
  const dds_entity_t reader = bench.reader();
  InputCounters counters;
  TrackIntake intake(reader, false, counters, 3, InstanceShard{0, 2});
  std::vector<std::uint64_t> agent_ids;
  for (std::uint64_t id = 1000; id < 1100; ++id) agent_ids.push_back(id);
  bench.write(agent_ids);
  IntakeBench::wait_for_sample(reader);
  std::vector<TrackBatch> per_worker(3);
  EXPECT_EQ(intake.take(0, per_worker), 1);
  std::uint64_t own = 0;
  for (std::uint64_t id : agent_ids) own += shard_of_agent(id, 2) == 0 ? 1 : 0;
  std::size_t routed = 0;
  for (std::size_t worker = 0; worker < per_worker.size(); ++worker) {
    for (std::uint64_t id : ids_of(per_worker[worker])) {
      EXPECT_EQ(shard_of_agent(id, 2), 0u) << id;
      EXPECT_EQ(spread_agent_id(id) % 3, worker) << id;
    }
    routed += per_worker[worker].tracks.size();
  }
  EXPECT_EQ(routed, own);
  EXPECT_EQ(counters.tracks_received.load(), own);
  EXPECT_EQ(counters.tracks_other_shards.load(), agent_ids.size() - own);
}

}  // namespace
}  // namespace augur::server
