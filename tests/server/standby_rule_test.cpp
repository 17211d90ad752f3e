// standby_rule_test.cpp: the hot standby's rule (StandbyRule) with made-up times: when it takes
// over, when it yields, and how long two instances can write at once.
#include <gtest/gtest.h>

#include "standby.hpp"

namespace augur::server {
namespace {

using namespace std::chrono_literals;
using Clock = StandbyRule::Clock;

constexpr auto kLease = 500ms;

// A fresh standby waits the lease plus the discovery grace before it takes over a shard whose
// primary it never saw.
TEST(StandbyRule, TakesOverAfterTheStartGraceWhenNoPrimaryIsSeen) {
  const Clock::time_point start{};
  StandbyRule rule(kLease, start);
  EXPECT_FALSE(rule.update(start));
  EXPECT_FALSE(rule.update(start + kLease));
  EXPECT_FALSE(rule.update(start + kLease + StandbyRule::kDiscoveryGrace - 1ms));
  EXPECT_TRUE(rule.update(start + kLease + StandbyRule::kDiscoveryGrace));
  EXPECT_EQ(rule.takeovers(), 1u);
  EXPECT_EQ(rule.yields(), 0u);
}

// With a primary writing every lease / 4, the standby stays passive; once the heartbeats stop it
// takes over exactly one lease after the last one, and not before.
TEST(StandbyRule, TakesOverOneLeaseAfterTheLastHeartbeat) {
  const Clock::time_point start{};
  StandbyRule rule(kLease, start);
  rule.alive_writers(1);
  Clock::time_point now = start;
  for (int i = 0; i < 40; ++i) {  // 5 s of heartbeats
    now = start + i * (kLease / 4);
    rule.heartbeat(now, 7);
    EXPECT_FALSE(rule.update(now + kLease / 8)) << i;
  }
  EXPECT_FALSE(rule.update(now + kLease - 1ms));
  EXPECT_TRUE(rule.update(now + kLease));
  EXPECT_EQ(rule.takeovers(), 1u);
}

// DDS reporting the writer's liveliness lost (alive_count from 1 to 0) ends the primary at once.
// A count of 0 before any writer matched is not a loss.
TEST(StandbyRule, LivelinessLostTakesOverWithoutWaitingForTheLease) {
  const Clock::time_point start{};
  StandbyRule rule(kLease, start);
  rule.alive_writers(0);
  const auto after_grace = start + kLease + StandbyRule::kDiscoveryGrace;
  rule.heartbeat(after_grace, 7);
  EXPECT_FALSE(rule.update(after_grace + 1ms)) << "a count of 0 before a match counted as a loss";
  rule.alive_writers(1);
  EXPECT_FALSE(rule.update(after_grace + 100ms));
  rule.alive_writers(0);
  EXPECT_TRUE(rule.update(after_grace + 110ms));
  EXPECT_EQ(rule.takeovers(), 1u);
}

// The first heartbeat of a primary (the same instance back, or a restarted one) makes an active
// standby passive at once, and each such yield ends one window of possible duplicates.
TEST(StandbyRule, YieldsAtTheFirstHeartbeatOfAPrimary) {
  const Clock::time_point start{};
  StandbyRule rule(kLease, start);
  rule.alive_writers(1);
  rule.heartbeat(start + 2s, 7);
  ASSERT_FALSE(rule.update(start + 2s));
  ASSERT_TRUE(rule.update(start + 2s + kLease));  // instance 7 went silent
  rule.heartbeat(start + 3s, 7);                  // ... and is back (a cut link mended)
  EXPECT_FALSE(rule.active());
  EXPECT_FALSE(rule.update(start + 3s));
  ASSERT_TRUE(rule.update(start + 3s + kLease));  // silent again
  rule.heartbeat(start + 5s, 8);                  // a restarted primary, a new instance
  EXPECT_FALSE(rule.update(start + 5s + 1ms));
  EXPECT_EQ(rule.takeovers(), 2u);
  EXPECT_EQ(rule.yields(), 2u);
  EXPECT_EQ(rule.duplicate_windows(), 2u);
  EXPECT_EQ(rule.yields_to_new_instance(), 1u);
}

// The bound: with heartbeats every lease / 4, a primary that comes back writes at most one
// heartbeat period before the standby has yielded (its next heartbeat), whatever its phase.
TEST(StandbyRule, TwoWritersOverlapAtMostOneHeartbeatPeriod) {
  for (const auto phase : {0ms, 30ms, 90ms, 124ms}) {
    const Clock::time_point start{};
    StandbyRule rule(kLease, start);
    ASSERT_TRUE(rule.update(start + 2s));  // no primary: active
    // The primary starts writing estimates at `back`, its first heartbeat arrives at `back + phase`
    // (phase < lease / 4, the heartbeat period); the standby is active until then, not after.
    const auto back = start + 3s;
    Clock::time_point passive_at{};
    for (auto now = back; now <= back + kLease; now += 1ms) {
      if (now == back + phase) rule.heartbeat(now, 9);
      if (!rule.update(now)) {
        passive_at = now;
        break;
      }
    }
    ASSERT_NE(passive_at, Clock::time_point{}) << "never yielded, phase " << phase.count();
    EXPECT_LE(passive_at - back, kLease / 4) << "phase " << phase.count();
  }
}

}  // namespace
}  // namespace augur::server
