// qos.cpp: the QoS of every Augur topic (see docs/protocol.md for why).
#include "augur/dds/qos.hpp"

namespace augur::dds {
namespace {

Qos reliable(dds_durability_kind_t durability, dds_history_kind_t history, int32_t depth) {
  Qos qos(dds_create_qos());
  // A writer blocks at most 100 ms when a reader's resources are full, then reports a timeout.
  dds_qset_reliability(qos.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(qos.get(), durability);
  dds_qset_history(qos.get(), history, depth);
  return qos;
}

}  // namespace

Qos input_stream_qos() { return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 256); }
Qos estimate_writer_qos() { return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 256); }
Qos lossless_reader_qos() { return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_ALL, 0); }
Qos latest_state_qos() { return reliable(DDS_DURABILITY_TRANSIENT_LOCAL, DDS_HISTORY_KEEP_LAST, 1); }
Qos control_qos() { return reliable(DDS_DURABILITY_VOLATILE, DDS_HISTORY_KEEP_LAST, 64); }

}  // namespace augur::dds
