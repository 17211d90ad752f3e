// track_intake.hpp: takes TrackArray samples from one reader in their serialized form, admits
// them, keeps this instance's agents (config "shard") and hands out their tracks by the worker
// (shard) that owns each agent.
#pragma once

#include <dds/dds.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "agent_hash.hpp"
#include "input_admission.hpp"
#include "publication_sources.hpp"
#include "shard.hpp"

namespace augur::server {

/// One reader of rt/augur/tracks, read with dds_takecdr: only the five fields augurd scores are
/// read, in place (TrackFrameCdr), and nothing is copied before a frame is admitted
/// (admit_sample). Used from one thread.
///
/// Two ways to use it:
/// - a worker that owns its reader keeps only its own shard's agents (`own_shard`): every
///   worker's reader receives every frame (Cyclone DDS hands all of a process's readers the same
///   stored copy), and each worker reads the agents it owns, with no hop through a queue;
/// - the ingest thread (best-effort input, and `--workers 0`) routes every track to the batch of
///   the shard that owns it.
///
/// Either way only the agents of this augurd instance (`instance`, config "shard") are kept; the
/// others' tracks are dropped before anything is copied and counted in tracks_other_shards (by
/// the intake that `counts_samples`), never in tracks_received.
class TrackIntake {
 public:
  /// `shards` is the number of shards (workers, at least 1); tracks go to shard
  /// spread_agent_id(agent_id) % shards, as WorkerPool::shard_of. With `own_shard`, only that
  /// shard's tracks are kept. What is per sample (sample_too_large, string_too_long,
  /// sample_unreadable, and tracks_other_shards) is counted only when `counts_samples`: where
  /// several intakes see the same samples, one of them counts. Each intake counts the tracks it
  /// keeps in tracks_received.
  TrackIntake(dds_entity_t reader, bool secured, InputCounters& counters, std::size_t shards,
              std::optional<std::size_t> own_shard, bool counts_samples,
              InstanceShard instance = {});

  /// The most samples one take_* call takes.
  static constexpr int kBatch = 64;

  /// Takes up to kBatch samples and appends the own shard's tracks to `batch`. `woke_ns` is when
  /// the caller's wait returned (for the latency trace). Returns the number of samples taken:
  /// kBatch means there may be more.
  int take_own(std::int64_t woke_ns, TrackBatch& batch);
  /// Takes up to kBatch samples and appends each track to `per_shard[its shard]` (`per_shard`
  /// has one batch per shard). Returns the number of samples taken.
  int take_routed(std::int64_t woke_ns, std::vector<TrackBatch>& per_shard);

  dds_entity_t reader() const { return reader_; }

 private:
  template <class BatchOf>
  int take(std::int64_t woke_ns, const BatchOf& batch_of);

  dds_entity_t reader_ = 0;
  InputCounters& counters_;
  std::size_t shards_ = 1;
  std::optional<std::size_t> own_shard_;
  bool counts_samples_ = false;
  InstanceShard instance_;
  PublicationSources sources_;
  std::vector<unsigned char> scratch_;  // a sample whose bytes are not in one piece
};

}  // namespace augur::server
