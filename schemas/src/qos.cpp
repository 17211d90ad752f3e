// qos.cpp: the QoS of every Augur topic (see docs/protocol.md for why).
#include "augur/dds/qos.hpp"

#include "augur/dds/input_limits.hpp"

namespace augur::dds {
namespace {

Qos reliable(dds_durability_kind_t durability, dds_history_kind_t history, int32_t depth,
             dds_duration_t max_blocking = DDS_MSECS(100)) {
  Qos qos(dds_create_qos());
  // A writer blocks at most max_blocking when a reader's resources are full, then reports a
  // timeout instead of silently dropping.
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, max_blocking);
  dds_qset_durability(qos.get(), durability);
  dds_qset_history(qos.get(), history, depth);
  return qos;
}

}  // namespace

Qos input_stream_qos() {
  // Keep-all within 4096 samples: a daemon that falls behind pushes back on the sensor (its
  // write blocks up to 1 s) instead of losing frames.
  Qos qos = reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_ALL, 0, DDS_SECS(1));
  dds_qset_resource_limits(qos.get(), 4096, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return qos;
}
Qos input_reader_qos() {
  Qos qos = input_stream_qos();
  dds_qset_resource_limits(qos.get(), kInputReaderMaxSamples, DDS_LENGTH_UNLIMITED,
                           DDS_LENGTH_UNLIMITED);
  return qos;
}
Qos estimate_writer_qos() {
  return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 16384);
}
Qos estimate_array_writer_qos() {
  return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 1024);
}
Qos event_writer_qos() {
  return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 4096);
}
Qos lossless_reader_qos() {
  return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_ALL, 0);
}
Qos latest_state_qos() {
  return reliable(DDS_DURABILITY_TRANSIENT_LOCAL, DDS_HISTORY_KEEP_LAST, 1);
}
Qos sensor_writer_qos() {
  return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 10);
}
Qos control_qos() {
  return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 64);
}

Qos ros2_sensor_data_qos() {
  Qos qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 5);
  return qos;
}

Qos best_effort_input_qos() {
  Qos qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, kBestEffortInputDepth);
  return qos;
}

Qos shard_heartbeat_qos(dds_duration_t lease) {
  Qos qos(dds_create_qos());
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(qos.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 1);
  dds_qset_liveliness(qos.get(), DDS_LIVELINESS_MANUAL_BY_TOPIC, lease);
  return qos;
}

std::string input_limits_config_xml() {
  // No XML declaration: Participant appends this after another document (CYCLONEDDS_URI's
  // comma-separated form, which dds_create_domain accepts too).
  return "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain Id=\"any\"><Internal>"
         "<MaxSampleSize>" +
         std::to_string(kMaxSampleBytes) +
         "B</MaxSampleSize>"
         "<DeliveryQueueMaxSamples>" +
         std::to_string(kDeliveryQueueMaxSamples) +
         "</DeliveryQueueMaxSamples>"
         "</Internal></Domain></CycloneDDS>";
}

}  // namespace augur::dds
