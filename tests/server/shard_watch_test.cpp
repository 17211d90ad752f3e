// shard_watch_test.cpp: the status topic's frame ids of a sharded set, and the rule by which one
// instance counts another shard as down (ShardWatch), with made-up times.
#include "shard_watch.hpp"

#include <gtest/gtest.h>

namespace augur::server {
namespace {

using namespace std::chrono_literals;
using Clock = ShardWatch::Clock;
using Shards = std::vector<std::uint32_t>;

constexpr auto kDownAfter = 3s;

TEST(StatusSource, ReadsPrimariesAndStandbysAndNothingElse) {
  const auto primary = parse_status_source("augur/shard/2/3");
  ASSERT_TRUE(primary.has_value());
  EXPECT_EQ(primary->shard.index, 2u);
  EXPECT_EQ(primary->shard.count, 3u);
  EXPECT_TRUE(primary->serving);

  const auto active = parse_status_source("augur/shard/0/1/standby/active");
  ASSERT_TRUE(active.has_value());
  EXPECT_EQ(active->shard.index, 0u);
  EXPECT_EQ(active->shard.count, 1u);
  EXPECT_TRUE(active->serving);

  const auto passive = parse_status_source("augur/shard/1/12/standby/passive");
  ASSERT_TRUE(passive.has_value());
  EXPECT_EQ(passive->shard.index, 1u);
  EXPECT_EQ(passive->shard.count, 12u);
  EXPECT_FALSE(passive->serving);

  for (const char* other :
       {"", "map", "augur/shard/", "augur/shard/1", "augur/shard/1/", "augur/shard/3/3",
        "augur/shard/1/0", "augur/shard/-1/3", "augur/shard/1/3/", "augur/shard/1/3x",
        "augur/shard/1/3/down", "augur/shard/1/3/standby", "augur/shard/1/3/standby/asleep",
        "augur/shards/1/3", "Augur/shard/1/3", "augur/shard/99999999999/3"}) {
    EXPECT_FALSE(parse_status_source(other).has_value()) << other;
  }
}

TEST(StatusSource, TheDownNoticeNamesTheShardAndIsNotASource) {
  EXPECT_EQ(status_frame_id(InstanceShard{1, 3}), "augur/shard/1/3");
  EXPECT_TRUE(parse_status_source(status_frame_id(InstanceShard{1, 3})).has_value());
  EXPECT_EQ(shard_down_frame_id(InstanceShard{1, 3}), "augur/shard/1/3/down");
  EXPECT_FALSE(parse_status_source(shard_down_frame_id(InstanceShard{0, 2})).has_value());
}

// Nothing is down before the start grace and down_after have passed since the start; a shard
// never heard from is down from then on; the instance's own shard never is.
TEST(ShardWatch, AShardNeverHeardFromIsDownAfterTheGrace) {
  const Clock::time_point start{};
  constexpr auto kGrace = 2s;
  ShardWatch watch(InstanceShard{1, 3}, kDownAfter, start, kGrace);
  EXPECT_EQ(watch.down(start), Shards{});
  EXPECT_EQ(watch.down(start + kGrace + kDownAfter - 1ms), Shards{});
  EXPECT_EQ(watch.down(start + kGrace + kDownAfter), (Shards{0, 2}));
  // Heard from during the grace: silent from the grace's end; after it: from then.
  ShardWatch seen(InstanceShard{1, 3}, kDownAfter, start, kGrace);
  seen.status_seen("augur/shard/0/3", start + 1s);
  seen.status_seen("augur/shard/2/3", start + 3s);
  EXPECT_EQ(seen.down(start + kGrace + kDownAfter - 1ms), Shards{});
  EXPECT_EQ(seen.down(start + kGrace + kDownAfter), Shards{0});
  EXPECT_EQ(seen.down(start + 3s + kDownAfter), (Shards{0, 2}));
}

// A shard is up while an instance serving it writes its status, and down once it has been silent
// for down_after; it is back at its next status.
TEST(ShardWatch, AShardGoesDownWhenItsStatusStopsAndComesBack) {
  const Clock::time_point start{};
  ShardWatch watch(InstanceShard{0, 2}, kDownAfter, start, 0s);
  for (auto t = 0s; t <= 10s; t += 1s) watch.status_seen("augur/shard/1/2", start + t);
  EXPECT_EQ(watch.down(start + 10s), Shards{});
  EXPECT_EQ(watch.down(start + 10s + kDownAfter - 1ms), Shards{});
  EXPECT_EQ(watch.down(start + 10s + kDownAfter), Shards{1});
  watch.status_seen("augur/shard/1/2", start + 20s);
  EXPECT_EQ(watch.down(start + 20s), Shards{});
  // A sample taken late with an older time does not move the last sighting back.
  watch.status_seen("augur/shard/1/2", start + 15s);
  EXPECT_EQ(watch.down(start + 20s + kDownAfter - 1ms), Shards{});
}

// An active standby serves its shard; a passive one does not (its primary does, or nobody);
// samples of another set (another count), shard-down notices and unsharded instances are ignored.
TEST(ShardWatch, OnlyServingInstancesOfTheSameSetCount) {
  const Clock::time_point start{};
  ShardWatch watch(InstanceShard{0, 3}, kDownAfter, start, 0s);
  const Clock::time_point later = start + 10s;
  watch.status_seen("augur/shard/1/3/standby/active", later);
  watch.status_seen("augur/shard/2/3/standby/passive", later);
  watch.status_seen("augur/shard/2/4", later);
  watch.status_seen("augur/shard/2/3/down", later);
  watch.status_seen("", later);
  EXPECT_EQ(watch.down(later), Shards{2});
}

// The watch's own shard is never reported, even when its own status is never seen.
TEST(ShardWatch, NeverReportsItsOwnShard) {
  const Clock::time_point start{};
  ShardWatch watch(InstanceShard{2, 3}, kDownAfter, start, 0s);
  watch.status_seen("augur/shard/0/3", start + 10s);
  watch.status_seen("augur/shard/1/3", start + 10s);
  EXPECT_EQ(watch.down(start + 10s), Shards{});
}

}  // namespace
}  // namespace augur::server
