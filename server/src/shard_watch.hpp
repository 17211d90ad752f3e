// shard_watch.hpp: which shards of a sharded set are down, as one instance sees it on the status
// topic, apart from DDS (docs/protocol.md, "A shard that is down").
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "agent_hash.hpp"

namespace augur::server {

/// Who wrote a DaemonStatus_ sample, from its header.frame_id: "augur/shard/K/N" (a primary),
/// "augur/shard/K/N/standby/active" or ".../standby/passive" (a hot standby). `serving`: the
/// instance writes estimates for its shard (a primary or an active standby).
struct StatusSource {
  InstanceShard shard;
  bool serving = false;
};
/// The source of a status sample; nullopt for an unsharded augurd (""), a shard-down notice
/// (".../down") and anything else.
std::optional<StatusSource> parse_status_source(std::string_view frame_id);

/// "K/N" for shard K of N, as logs and frame ids write it.
std::string shard_text(InstanceShard shard);
/// header.frame_id of a sharded instance's status: "augur/shard/K/N" (a standby adds its role).
std::string status_frame_id(InstanceShard shard);
/// header.frame_id of the notice that shard `down` of the set is down: "augur/shard/K/N/down".
std::string shard_down_frame_id(InstanceShard down);

/// The rule: a shard of this instance's set (the same count) is *down* when no instance serving
/// it has written a status sample for `down_after`; this instance's own shard never is. A shard
/// never heard from counts from `start_grace` after this instance's start (the others' latest
/// status arrives at discovery: the topic is transient-local), so nothing is down before
/// start_grace + down_after.
class ShardWatch {
 public:
  using Clock = std::chrono::steady_clock;
  /// The start grace augurd uses: discovery takes a second or two (SPDP every second).
  static constexpr Clock::duration kDiscoveryGrace = std::chrono::seconds(2);

  ShardWatch(InstanceShard self, Clock::duration down_after, Clock::time_point started,
             Clock::duration start_grace = kDiscoveryGrace);

  /// A status sample with this frame id, received at `now` (samples of other sets, of passive
  /// standbys and notices are ignored).
  void status_seen(std::string_view frame_id, Clock::time_point now);
  /// The shards down at `now`, in index order.
  std::vector<std::uint32_t> down(Clock::time_point now) const;

 private:
  InstanceShard self_;
  Clock::duration down_after_;
  /// Per shard index: when a serving instance of it was last heard from (the start until then).
  std::vector<Clock::time_point> last_serving_;
};

}  // namespace augur::server
