// worker_track_reader.hpp: a worker's own reliable reader of rt/augur/tracks, with the waitset it
// sleeps on.
#pragma once

#include <dds/dds.h>

#include <cstdint>

#include "augur/dds/participant.hpp"
#include "input_admission.hpp"
#include "track_intake.hpp"
#include "worker_input.hpp"

namespace augur::server {

/// The reliable track reader of worker `shard` of `shards` (docs/protocol.md, "Threads"): it
/// receives every frame, as every worker's reader does, and keeps the tracks of its own shard's
/// agents (TrackIntake), of this instance's agents (`instance`, config "shard"). Its waitset holds
/// the reader's read condition and a guard condition that wake() sets, so that a message posted to
/// the worker's queue ends its wait.
///
/// Each reader holds at most `max_samples` samples (the input budget, docs/operations.md, is
/// split between the workers' readers). Reliable, keep-all: a worker that falls behind holds
/// back the writers (all workers' readers must accept a frame before its writer may drop it).
class WorkerTrackReader : public WorkerInput {
 public:
  /// @throws augur::Error [augur.dds.101] naming the DDS call that failed.
  WorkerTrackReader(const dds::Participant& participant, std::size_t shard, std::size_t shards,
                    std::int32_t max_samples, bool secured, InputCounters& counters,
                    InstanceShard instance = {});
  ~WorkerTrackReader() override;
  WorkerTrackReader(const WorkerTrackReader&) = delete;
  WorkerTrackReader& operator=(const WorkerTrackReader&) = delete;

  bool take(TrackBatch& batch) override;
  void wait(std::chrono::nanoseconds timeout) override;
  void wake() override;

  dds_entity_t reader() const { return reader_; }

 private:
  dds_entity_t reader_ = 0;
  dds_entity_t waitset_ = 0;
  dds_entity_t wakeup_ = 0;
  std::int64_t woke_ns_ = 0;  // latency trace: when wait() last returned
  TrackIntake intake_;
};

}  // namespace augur::server
