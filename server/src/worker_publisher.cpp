// worker_publisher.cpp: writing one worker's estimates and detections on its own DDS writers.
#include "worker_publisher.hpp"

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "latency_trace.hpp"
#include "log.hpp"

namespace augur::server {

WorkerPublisher::WorkerPublisher(const dds::Participant& participant) {
  const dds_entity_t p = participant.handle();
  const dds::Qos estimates = dds::estimate_writer_qos();
  const dds::Qos events = dds::event_writer_qos();
  estimate_writer_ = dds::check(
      dds_create_writer(
          p, participant.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
          estimates.get(), nullptr),
      "dds_create_writer(likelihoods)");
  detection_writer_ = dds::check(
      dds_create_writer(
          p, participant.topic(&augur_msgs_msg_dds__BehaviorDetection__desc, dds::kDetectionsTopic),
          events.get(), nullptr),
      "dds_create_writer(detections)");
}

WorkerPublisher::~WorkerPublisher() {
  flush();
  dds_delete(detection_writer_);
  dds_delete(estimate_writer_);
}

void WorkerPublisher::publish(const EstimateRecord& estimate) {
  estimate_message_.assign(estimate);
  trace::mark(trace::kBuilt);
  const dds_return_t result = dds_write(estimate_writer_, &estimate_message_.get());
  trace::mark(trace::kWritten);
  estimates_pending_ = true;
  if (result < 0)
    log(LogLevel::warning, "dds_write(likelihoods) failed: {}", dds_strretcode(result));
}

void WorkerPublisher::publish(const DetectionRecord& detection) {
  const DetectionMessage message(detection);
  const dds_return_t result = dds_write(detection_writer_, &message.get());
  detections_pending_ = true;
  if (result < 0)
    log(LogLevel::warning, "dds_write(detections) failed: {}", dds_strretcode(result));
}

void WorkerPublisher::flush() {
  if (estimates_pending_) dds_write_flush(estimate_writer_);
  if (detections_pending_) dds_write_flush(detection_writer_);
  estimates_pending_ = false;
  detections_pending_ = false;
}

}  // namespace augur::server
