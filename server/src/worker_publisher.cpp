// worker_publisher.cpp: one worker's estimates (single and/or arrays) and detections, written.
#include "worker_publisher.hpp"

#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"
#include "latency_trace.hpp"
#include "log.hpp"

namespace augur::server {
namespace {
bool later(const Stamp& a, const Stamp& b) {
  return a.sec != b.sec ? a.sec > b.sec : a.nanosec > b.nanosec;
}

/// At least the serialized (CDR) size of one estimate inside an array: its fixed fields with
/// their alignment, each string's length word, terminator and padding, each score, and the
/// next-symbol distribution.
std::size_t cdr_bytes_at_most(const EstimateRecord& estimate) {
  constexpr std::size_t kFixed = 128;     // stamps, ids, counters, lengths, padding
  constexpr std::size_t kPerScore = 56;   // length word, terminator, padding, 4 doubles, 2 flags
  constexpr std::size_t kPerString = 12;  // length word, terminator, padding to 8
  std::size_t bytes = kFixed + 3 * kPerString + estimate.frame_id.size() + estimate.encoder.size() +
                      estimate.most_likely.size() + 8 * estimate.next_symbol_probabilities.size();
  for (const ModelScoreRecord& score : estimate.scores) bytes += kPerScore + score.model.size();
  return bytes;
}

/// One more in a counter only its worker writes (others read it).
void count_withheld_one(std::atomic<std::uint64_t>& counter) {
  counter.store(counter.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}
}  // namespace

WorkerPublisher::WorkerPublisher(const dds::Participant& participant, EstimateTopics topics,
                                 const WriteGate* gate)
    : gate_(gate) {
  const dds_entity_t p = participant.handle();
  const dds::Qos events = dds::event_writer_qos();
  if (topics.single) {
    const dds::Qos estimates = dds::estimate_writer_qos();
    estimate_writer_ = dds::check(
        dds_create_writer(
            p,
            participant.topic(&augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic),
            estimates.get(), nullptr),
        "dds_create_writer(likelihoods)");
  }
  if (topics.arrays) {
    const dds::Qos arrays = dds::estimate_array_writer_qos();
    estimate_array_writer_ = dds::check(
        dds_create_writer(p,
                          participant.topic(&augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                                            dds::kLikelihoodArraysTopic),
                          arrays.get(), nullptr),
        "dds_create_writer(likelihood_arrays)");
  }
  detection_writer_ = dds::check(
      dds_create_writer(
          p, participant.topic(&augur_msgs_msg_dds__BehaviorDetection__desc, dds::kDetectionsTopic),
          events.get(), nullptr),
      "dds_create_writer(detections)");
}

WorkerPublisher::~WorkerPublisher() {
  flush();
  dds_delete(detection_writer_);
  if (estimate_array_writer_ != 0) dds_delete(estimate_array_writer_);
  if (estimate_writer_ != 0) dds_delete(estimate_writer_);
}

void WorkerPublisher::publish(const EstimateRecord& estimate) {
  if (gate_ != nullptr && !gate_->open()) {
    count_withheld_one(estimates_withheld_);  // a passive standby: scored, not written
    return;
  }
  if (estimate_array_writer_ != 0) {
    // An array that would pass kMaxArrayBytes is written first: this estimate starts the next.
    const std::size_t bytes = cdr_bytes_at_most(estimate);
    if (array_size_ > 0 && array_bytes_ + bytes > kMaxArrayBytes) write_array();
    array_bytes_ += bytes;
    if (array_size_ == array_records_.size()) array_records_.emplace_back();
    // Copy-assignment reuses the slot's strings and vectors: no allocation once they are as
    // large as this estimate's.
    array_records_[array_size_] = estimate;
    if (array_size_ == 0) {
      array_frame_shared_ = true;
      array_latest_ = estimate.stamp;
    } else {
      array_frame_shared_ = array_frame_shared_ && estimate.frame_id == array_records_[0].frame_id;
      if (later(estimate.stamp, array_latest_)) array_latest_ = estimate.stamp;
    }
    ++array_size_;
    if (estimate_writer_ == 0) trace::mark(trace::kBuilt);  // written at flush (kWritten there)
  }
  if (estimate_writer_ == 0) return;
  estimate_message_.assign(estimate);
  trace::mark(trace::kBuilt);
  const dds_return_t result = dds_write(estimate_writer_, &estimate_message_.get());
  trace::mark(trace::kWritten);
  estimates_pending_ = true;
  if (result < 0)
    log(LogLevel::warning, "dds_write(likelihoods) failed: {}", dds_strretcode(result));
}

void WorkerPublisher::publish(const DetectionRecord& detection) {
  if (gate_ != nullptr && !gate_->open()) {
    count_withheld_one(detections_withheld_);
    return;
  }
  const DetectionMessage message(detection);
  const dds_return_t result = dds_write(detection_writer_, &message.get());
  detections_pending_ = true;
  if (result < 0)
    log(LogLevel::warning, "dds_write(detections) failed: {}", dds_strretcode(result));
}

void WorkerPublisher::write_array() {
  if (array_size_ == 0) return;
  // The views are made now, once every record of the message is in place: appending may have
  // moved the records (and so their short strings) as the vector grew.
  if (array_views_.size() < array_size_) array_views_.resize(array_size_);
  if (array_elements_.size() < array_size_) array_elements_.resize(array_size_);
  for (std::size_t i = 0; i < array_size_; ++i) {
    array_views_[i].assign(array_records_[i]);
    array_elements_[i] = array_views_[i].get();
  }
  static const std::string kNoSharedFrame;
  dds::BehaviorEstimateArray message{};
  message.header.stamp.sec = array_latest_.sec;
  message.header.stamp.nanosec = array_latest_.nanosec;
  message.header.frame_id =
      c_text(array_frame_shared_ ? array_records_[0].frame_id : kNoSharedFrame);
  message.estimates._buffer = array_elements_.data();
  message.estimates._length = static_cast<uint32_t>(array_size_);
  message.estimates._maximum = message.estimates._length;
  message.estimates._release = false;
  const dds_return_t result = dds_write(estimate_array_writer_, &message);
  // With single estimates off, the traced sample of this message (the last one) is written here.
  if (estimate_writer_ == 0) trace::mark(trace::kWritten);
  array_size_ = 0;
  array_bytes_ = 0;
  if (result < 0) {
    log(LogLevel::warning, "dds_write(likelihood_arrays) failed: {}", dds_strretcode(result));
    return;
  }
  arrays_published_.store(arrays_published_.load(std::memory_order_relaxed) + 1,
                          std::memory_order_relaxed);
  dds_write_flush(estimate_array_writer_);
}

void WorkerPublisher::flush() {
  if (estimate_array_writer_ != 0) write_array();
  if (estimates_pending_) dds_write_flush(estimate_writer_);
  if (detections_pending_) dds_write_flush(detection_writer_);
  estimates_pending_ = false;
  detections_pending_ = false;
}

}  // namespace augur::server
