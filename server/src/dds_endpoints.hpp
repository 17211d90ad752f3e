// dds_endpoints.hpp: augurd's readers and writers on the Augur topics, and what it writes on them.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "augur/dds/best_effort_input.hpp"
#include "augur/dds/participant.hpp"
#include "augur/registry/registry.hpp"
#include "reply_sink.hpp"

namespace augur::server {

/// One entry of rt/augur/status.
struct StatusRecord {
  double uptime_s = 0;
  std::uint32_t models_loaded = 0;
  std::uint32_t model_errors = 0;
  std::uint32_t agents = 0;
  std::uint32_t max_agents = 0;
  std::uint64_t agents_evicted = 0;
  std::uint64_t agents_expired = 0;
  std::uint64_t tracks_received = 0;
  std::uint64_t observations_received = 0;
  std::uint64_t estimates_published = 0;
  std::uint64_t detections_published = 0;  ///< in `augur stats` (not in DaemonStatus_)
  /// BehaviorEstimateArray_ samples written; in `augur stats` (not in DaemonStatus_).
  std::uint64_t estimate_arrays_published = 0;
  std::uint64_t control_requests = 0;  ///< received, in `augur stats` (not in DaemonStatus_)
  /// A passive standby's estimates and detections, scored but not written; in `augur stats`.
  std::uint64_t estimates_withheld = 0;
  std::uint64_t detections_withheld = 0;
  double track_rate_hz = 0;
  double estimate_rate_hz = 0;
  std::vector<std::pair<std::string, std::uint64_t>> rejected;
  std::vector<std::pair<std::string, std::uint64_t>> sessions_ended;  ///< by reason
  /// DaemonStatus_'s header.frame_id: which instance this is, "augur/shard/K/N" for shard K of N
  /// (config "shard"), "" for an unsharded augurd; a hot standby adds "/standby/active" or
  /// "/standby/passive" (docs/protocol.md, "status").
  std::string frame_id;
};

/// The daemon's side of the DDS API (docs/protocol.md): readers of tracks, observations and
/// control requests (tracks and observations each twice: a reliable reader for reliable
/// writers and a filtered best-effort one for best-effort writers, see dds::BestEffortInput);
/// writers of the catalogue, status and control replies. The workers publish estimates and
/// detections through writers of their own (WorkerPublisher). Every write here is flushed at
/// once, so these topics are sent without delay also when Internal/WriteBatch is on.
class DaemonEndpoints : public ReplySink {
 public:
  /// @throws augur::Error [augur.dds.101] naming the DDS call that failed.
  explicit DaemonEndpoints(const dds::Participant& participant);

  dds_entity_t tracks_reader() const { return tracks_reader_; }
  dds_entity_t observations_reader() const { return observations_reader_; }
  dds_entity_t request_reader() const { return request_reader_; }
  /// The request reader of the ROS 2 service /augur/control (rmw_cyclonedds form).
  dds_entity_t service_request_reader() const { return service_request_reader_; }
  dds::BestEffortInput& best_effort_tracks() { return *best_effort_tracks_; }
  dds::BestEffortInput& best_effort_observations() { return *best_effort_observations_; }
  /// rt/augur/control/admin_request: state-changing requests (admin role only, with security).
  dds_entity_t admin_request_reader() const { return admin_request_reader_; }

  void publish_catalog(const registry::Catalog& catalog);
  void publish_status(const StatusRecord& status);
  /// Starts reading rt/augur/status (every instance's samples, this one's included), for a
  /// sharded instance's ShardWatch. Returns DDS's error ("" when the reader was made), e.g. with
  /// DDS Security permissions that do not let augurd subscribe to the topic.
  std::string watch_status();
  /// The frame ids of the status samples that arrived since the last call (none before
  /// watch_status()).
  std::vector<std::string> take_status_frame_ids();
  /// Writes a shard-down notice (a DaemonStatus_ with only its header set) for each of
  /// `frame_ids`, each from a writer of its own, so that a monitor that joins late gets every
  /// one (the topic keeps the last sample per writer); the notices not listed are withdrawn
  /// (their writers deleted).
  void publish_shard_down_notices(const std::vector<std::string>& frame_ids);
  /// A reply to a control request; to a request of the ROS 2 service (client_id from
  /// service_client_id()) on its reply topic, with the rmw_cyclonedds header.
  void publish_reply(const std::string& client_id, std::uint64_t sequence_number, int status_code,
                     const std::string& message, const std::string& payload_json) override;
  /// The clientid in the USER_DATA of the service client whose request writer is
  /// `request_writer` ("" when it has none, or is gone).
  std::string service_client_of(dds_instance_handle_t request_writer) const;
  /// Whether that client's reply reader has matched the service's reply writer, so that a reply
  /// reaches it (rmw_cyclonedds's rule; a client without a clientid: any reply reader).
  bool service_client_ready(const std::string& client) const;

 private:
  void create_service_endpoints(const dds::Participant& participant);
  void write_status(dds_entity_t writer, const StatusRecord& status);
  void publish_service_reply(std::uint64_t client_guid, std::uint64_t sequence_number,
                             int status_code, const std::string& message,
                             const std::string& payload_json);

  dds_entity_t tracks_reader_ = 0;
  dds_entity_t observations_reader_ = 0;
  dds_entity_t request_reader_ = 0;
  std::unique_ptr<dds::BestEffortInput> best_effort_tracks_;
  std::unique_ptr<dds::BestEffortInput> best_effort_observations_;
  dds_entity_t admin_request_reader_ = 0;
  dds_entity_t catalog_writer_ = 0;
  dds_entity_t status_writer_ = 0;
  dds_entity_t status_topic_ = 0;
  dds_entity_t status_reader_ = 0;                          ///< watch_status()
  std::map<std::string, dds_entity_t> shard_down_writers_;  ///< by the notice's frame id
  dds_entity_t reply_writer_ = 0;
  dds_entity_t service_request_reader_ = 0;
  dds_entity_t service_reply_writer_ = 0;
};

/// The client id under which augurd keys and answers a request of the ROS 2 service:
/// "rmw_cyclonedds/" and the client's 64-bit id in 16 hex digits.
std::string service_client_id(std::uint64_t client_guid);

/// The catalogue in the `augur models --json` form ({"revision", "models": [...]}).
nlohmann::json catalog_to_json(const registry::Catalog& catalog);

}  // namespace augur::server
