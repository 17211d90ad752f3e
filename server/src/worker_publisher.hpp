// worker_publisher.hpp: one worker's own estimate and detection writers, and its reused messages.
#pragma once

#include <dds/dds.h>

#include "augur/dds/participant.hpp"
#include "estimate.hpp"
#include "estimate_message.hpp"

namespace augur::server {

/// Where one worker publishes: its own writers of rt/augur/likelihoods and rt/augur/detections
/// on the daemon's participant (same topics, same QoS as any other augurd writer of them), so
/// that workers never wait on one another's writer lock. The wire messages are built in buffers
/// kept from one estimate to the next (no allocation per estimate once they have grown).
///
/// flush() ends one input message (what one take round handed this worker): it sends what
/// Cyclone DDS has batched, which it does only while write batching is on (augurd's
/// `write_batch`, on by default: Daemon switches it on with dds_write_set_batch before any
/// writer exists; without it every dds_write sends at once and flush() does nothing).
///
/// Not thread-safe: used by its worker alone.
class WorkerPublisher : public EstimateSink {
 public:
  /// @throws augur::Error [augur.dds.101] naming the DDS call that failed.
  explicit WorkerPublisher(const dds::Participant& participant);
  ~WorkerPublisher() override;
  WorkerPublisher(const WorkerPublisher&) = delete;
  WorkerPublisher& operator=(const WorkerPublisher&) = delete;

  void publish(const EstimateRecord& estimate) override;
  void publish(const DetectionRecord& detection) override;
  void flush() override;

 private:
  dds_entity_t estimate_writer_ = 0;
  dds_entity_t detection_writer_ = 0;
  EstimateMessage estimate_message_;
  bool estimates_pending_ = false;   // written since the last flush
  bool detections_pending_ = false;  // written since the last flush
};

}  // namespace augur::server
