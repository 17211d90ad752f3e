// best_effort_input.hpp: a reader that meets best-effort (ROS 2 sensor-data) publishers of an input
// topic.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <mutex>
#include <vector>

#include "augur/dds/participant.hpp"

namespace augur::dds {

/// A best-effort reader of an input topic that keeps only samples written by best-effort writers.
///
/// A reliable reader does not match a best-effort writer (ROS 2's sensor-data QoS), so augurd
/// reads each input topic twice: a reliable reader (input_stream_qos) that gives reliable
/// writers lossless back-pressure, and this one (best_effort_input_qos). A reliable writer
/// matches both; a filter on this reader's own topic entity drops its samples here before they
/// are stored, so each sample is read exactly once, whatever mix of writers shares the topic.
///
/// The filter accepts a sample only when its writer is known to be best effort. The set of
/// such writers is rebuilt from the matched publications by refresh_writers(), which the owner
/// calls when the reader's SUBSCRIPTION_MATCHED status triggers (attach reader() to a waitset:
/// its status mask is set to that status alone). A sample that arrives from a new writer
/// before the refresh is dropped, which best effort allows; nothing is ever taken twice.
///
/// Example:
///   BestEffortInput tracks(participant, &augur_msgs_msg_dds__TrackArray__desc, kTracksTopic);
///   dds_waitset_attach(waitset, tracks.reader(), 0);                      // matched status
///   dds_waitset_attach(waitset, dds_create_readcondition(tracks.reader(), DDS_ANY_STATE), 0);
///   ... after each wake-up: if (tracks.writers_changed()) tracks.refresh_writers();
class BestEffortInput {
 public:
  /// @throws augur::Error [augur.dds.101] naming the DDS call that failed.
  BestEffortInput(const Participant& participant, const dds_topic_descriptor_t* descriptor,
                  const char* topic_name);
  ~BestEffortInput();
  BestEffortInput(const BestEffortInput&) = delete;
  BestEffortInput& operator=(const BestEffortInput&) = delete;

  dds_entity_t reader() const { return reader_; }
  /// True (once) when writers matched or unmatched since the last call.
  bool writers_changed() const;
  /// Rebuilds the set of accepted (best-effort) writers from the reader's matched publications.
  void refresh_writers();
  /// How many matched writers are best effort (their samples are read here).
  std::size_t best_effort_writers() const;

 private:
  static bool accept(const dds_sample_info_t* info, void* self);

  dds_entity_t topic_ = 0;
  dds_entity_t reader_ = 0;
  mutable std::mutex mutex_;  // the filter runs on Cyclone's receive threads
  std::vector<dds_instance_handle_t> best_effort_writers_;
};

}  // namespace augur::dds
