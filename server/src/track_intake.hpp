// track_intake.hpp: takes TrackArray samples from one reader in their serialized form, admits
// them, keeps this instance's agents (config "shard") and hands out their tracks by the worker
// that owns each agent.
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "agent_hash.hpp"
#include "input_admission.hpp"
#include "publication_sources.hpp"
#include "shard.hpp"

namespace augur::server {

/// One reader of rt/augur/tracks, read with dds_takecdr: only the five fields augurd scores are
/// read, in place (TrackFrameCdr), and nothing is copied before a frame is admitted
/// (admit_sample). The ingest thread has one for the reliable reader and one for the sensor-data
/// reader. Used from one thread.
///
/// Only the agents of this augurd instance (`instance`, config "shard") are kept; the others'
/// tracks are dropped before anything is copied and counted in tracks_other_shards, never in
/// tracks_received.
class TrackIntake {
 public:
  /// `shards` is the number of shards (workers, at least 1); a track goes to shard
  /// spread_agent_id(agent_id) % shards, as WorkerPool::shard_of.
  TrackIntake(dds_entity_t reader, bool secured, InputCounters& counters, std::size_t shards,
              InstanceShard instance = {});

  /// The most samples one take() takes.
  static constexpr int kBatch = 64;

  /// Takes up to `max_samples` (at most kBatch) samples and appends each track to
  /// `per_shard[its shard]` (`per_shard` has one batch per shard). `woke_ns` is when the
  /// caller's wait returned (for the latency trace). Returns the number of samples taken:
  /// `max_samples` means there may be more.
  int take(std::int64_t woke_ns, std::vector<TrackBatch>& per_shard, int max_samples = kBatch);

  dds_entity_t reader() const { return reader_; }

 private:
  dds_entity_t reader_ = 0;
  InputCounters& counters_;
  std::size_t shards_ = 1;
  InstanceShard instance_;
  PublicationSources sources_;
  std::vector<unsigned char> scratch_;  // a sample whose bytes are not in one piece
};

}  // namespace augur::server
