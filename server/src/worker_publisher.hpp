// worker_publisher.hpp: one worker's own estimate and detection writers, and its reused messages.
#pragma once

#include <dds/dds.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "augur/dds/participant.hpp"
#include "estimate.hpp"
#include "estimate_message.hpp"
#include "standby.hpp"

namespace augur::server {

/// Which estimate topics a WorkerPublisher writes (augurd's "estimate_topics").
struct EstimateTopics {
  bool single = true;  ///< one BehaviorEstimate_ per estimate on rt/augur/likelihoods
  bool arrays =
      false;  ///< one BehaviorEstimateArray_ per input message on rt/augur/likelihood_arrays
};

/// Where one worker publishes: its own writers of rt/augur/likelihoods (and/or
/// rt/augur/likelihood_arrays) and rt/augur/detections on the daemon's participant (same topics,
/// same QoS as any other augurd writer of them), so that workers never wait on one another's
/// writer lock. The wire messages are built in buffers kept from one estimate to the next (no
/// allocation per estimate once they have grown).
///
/// flush() ends one input message (what one take round handed this worker). With arrays on, it
/// first writes the BehaviorEstimateArray_ that holds every estimate published since the last
/// flush (none when there was none). An array whose estimates would pass kMaxArrayBytes is
/// written before the estimate that would pass it, which starts the next array: an input
/// message of many agents can give several arrays, each well below augurd's sample limit. Then it
/// sends what Cyclone DDS has batched, which it does only while write batching is on (augurd's
/// `write_batch`, on by default: Daemon switches it on with dds_write_set_batch before any writer
/// exists; without it every dds_write sends at once and flush() sends nothing more).
///
/// With a `gate` (a hot standby's, docs/protocol.md "Hot standby"), nothing is written while the
/// gate is closed: each estimate and detection is counted as withheld instead.
///
/// Not thread-safe: used by its worker alone (the counters may be read from any thread).
class WorkerPublisher : public EstimateSink {
 public:
  /// @throws augur::Error [augur.dds.101] naming the DDS call that failed.
  explicit WorkerPublisher(const dds::Participant& participant, EstimateTopics topics = {},
                           const WriteGate* gate = nullptr);
  ~WorkerPublisher() override;
  WorkerPublisher(const WorkerPublisher&) = delete;
  WorkerPublisher& operator=(const WorkerPublisher&) = delete;

  void publish(const EstimateRecord& estimate) override;
  void publish(const DetectionRecord& detection) override;
  void flush() override;

  /// The most serialized bytes of estimates in one array (counted from above): 64 KiB, so that
  /// an array never meets Cyclone's sample limit (dds::kMaxSampleBytes, 1 MiB) and a stuck
  /// reader holds at most 1,024 x 64 KiB of one writer's arrays.
  static constexpr std::size_t kMaxArrayBytes = 64 * 1024;

  /// BehaviorEstimateArray_ samples written so far.
  std::uint64_t arrays_published() const {
    return arrays_published_.load(std::memory_order_relaxed);
  }
  /// Estimates and detections not written because the gate was closed.
  std::uint64_t estimates_withheld() const {
    return estimates_withheld_.load(std::memory_order_relaxed);
  }
  std::uint64_t detections_withheld() const {
    return detections_withheld_.load(std::memory_order_relaxed);
  }

 private:
  /// Writes the array of the estimates appended since the last flush, if there are any.
  void write_array();

  dds_entity_t estimate_writer_ = 0;        // 0 when single estimates are off
  dds_entity_t estimate_array_writer_ = 0;  // 0 when arrays are off
  dds_entity_t detection_writer_ = 0;
  EstimateMessage estimate_message_;
  bool estimates_pending_ = false;   // written since the last flush
  bool detections_pending_ = false;  // written since the last flush

  // The array under construction: copies of the estimates of this input message (the records a
  // shard publishes do not outlive the call), their wire views and the contiguous element
  // buffer the array's sequence points at. All three only grow, so once they are as large as
  // the largest message, appending and writing allocate nothing.
  std::vector<EstimateRecord> array_records_;
  std::vector<EstimateMessage> array_views_;
  std::vector<dds::BehaviorEstimate> array_elements_;
  std::size_t array_size_ = 0;      // records in use
  std::size_t array_bytes_ = 0;     // their cdr_bytes_at_most(), summed
  bool array_frame_shared_ = true;  // every record in use has the first one's frame_id
  Stamp array_latest_;              // the latest stamp of the records in use
  std::atomic<std::uint64_t> arrays_published_{0};
  const WriteGate* gate_ = nullptr;  // none: always written
  std::atomic<std::uint64_t> estimates_withheld_{0};
  std::atomic<std::uint64_t> detections_withheld_{0};
};

}  // namespace augur::server
