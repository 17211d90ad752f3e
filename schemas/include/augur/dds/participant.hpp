// participant.hpp: a Cyclone DDS participant on Augur's loopback-only default config (or an
// explicit one).
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>

#include "augur/core/error.hpp"

namespace augur::dds {

/// Throws augur::Error [augur.dds.101] "<call> failed: <dds_strretcode>" when `result` < 0;
/// returns `result` otherwise. Every DDS call in Augur goes through it.
dds_entity_t check(dds_entity_t result, const char* call);
/// The same for calls that return a dds_return_t status.
void check_status(dds_return_t status, const char* call);

/// Waits up to `wait_s` seconds until `writer` has matched `readers` readers, then half a second
/// longer: discovery is not symmetric, and a reader that the writer has matched may not have
/// matched the writer yet, so it would drop the first samples. Returns whether they matched.
/// What the CLI's publish-tracks and replay, and the Python client's publish_tracks, wait with.
bool wait_for_readers(dds_entity_t writer, double wait_s, std::uint32_t readers);

/// The config that a participant is created with: the embedded loopback-only XML unless a
/// file is named. A file's contents are used as they are (it may open DDS to a network).
/// @throws augur::Error [augur.dds.102] when the file cannot be read.
std::string dds_config_xml(const std::string& config_file);

/// A domain created explicitly from the config (so CYCLONEDDS_URI never silently opens the
/// process to a network) and one participant on it. Deleting it deletes every entity made
/// from it. Participants of one process on one domain share the domain, which is deleted with
/// the last of them (never under another participant).
///
/// Example:
///   augur::dds::Participant participant(60, "");   // loopback only
///   dds_entity_t topic = participant.topic(&augur_msgs_msg_dds__TrackArray__desc, kTracksTopic);
class Participant {
 public:
  /// @throws augur::Error [augur.dds.101/102/103] when the config is unreadable or invalid,
  ///         or DDS cannot start; [augur.dds.104] when another Participant of this process
  ///         uses the domain with a different config.
  Participant(std::uint32_t domain_id, const std::string& config_file);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t handle() const { return participant_; }
  std::uint32_t domain_id() const { return domain_id_; }
  /// Creates (or finds) a topic of this participant.
  dds_entity_t topic(const dds_topic_descriptor_t* descriptor, const char* name) const;

 private:
  std::uint32_t domain_id_;
  dds_entity_t participant_ = 0;
};

}  // namespace augur::dds
