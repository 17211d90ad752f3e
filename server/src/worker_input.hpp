// worker_input.hpp: input a worker thread reads itself, beside its queue (the interface; the DDS
// reader behind it is WorkerTrackReader).
#pragma once

#include <chrono>
#include <cstdint>

#include "shard.hpp"

namespace augur::server {

/// What a worker of WorkerPool reads itself instead of receiving it through its queue: the
/// reliable track reader it owns. The worker waits on it (wait()), and post() wakes that wait
/// (wake()) whenever it queues a message for the worker.
class WorkerInput {
 public:
  virtual ~WorkerInput() = default;
  /// Appends to `batch` the tracks of one take of what has arrived (nothing when nothing has).
  /// Returns whether more may be waiting (the take was full).
  virtual bool take(TrackBatch& batch) = 0;
  /// Waits until input arrives, wake() is called, or `timeout` passes.
  virtual void wait(std::chrono::nanoseconds timeout) = 0;
  /// Ends a wait() now, or the next one at once. Called from other threads.
  virtual void wake() = 0;
};

}  // namespace augur::server
