// dds_endpoints.hpp: augurd's readers and writers on the Augur topics, and what it writes on them.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <string>
#include <vector>

#include "augur/dds/participant.hpp"
#include "augur/registry/registry.hpp"
#include "estimate.hpp"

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
  double track_rate_hz = 0;
  double estimate_rate_hz = 0;
  std::vector<std::pair<std::string, std::uint64_t>> rejected;
};

/// The daemon's side of the DDS API (docs/protocol.md): readers of tracks, observations and
/// control requests; writers of likelihoods, the catalogue, status and control replies. The
/// writers are thread-safe (Cyclone serialises dds_write), so workers publish directly.
class DaemonEndpoints : public EstimateSink {
 public:
  /// @throws augur::Error [augur.dds.101] naming the DDS call that failed.
  explicit DaemonEndpoints(const dds::Participant& participant);

  dds_entity_t tracks_reader() const { return tracks_reader_; }
  dds_entity_t observations_reader() const { return observations_reader_; }
  dds_entity_t request_reader() const { return request_reader_; }
  /// rt/augur/control/admin_request: state-changing requests (admin role only, with security).
  dds_entity_t admin_request_reader() const { return admin_request_reader_; }

  void publish(const EstimateRecord& estimate) override;
  void publish_catalog(const registry::Catalog& catalog);
  void publish_status(const StatusRecord& status);
  void publish_reply(const std::string& client_id, std::uint64_t sequence_number, int status_code,
                     const std::string& message, const std::string& payload_json);

 private:
  dds_entity_t tracks_reader_ = 0;
  dds_entity_t observations_reader_ = 0;
  dds_entity_t request_reader_ = 0;
  dds_entity_t admin_request_reader_ = 0;
  dds_entity_t estimate_writer_ = 0;
  dds_entity_t catalog_writer_ = 0;
  dds_entity_t status_writer_ = 0;
  dds_entity_t reply_writer_ = 0;
};

/// The catalogue in the `augur models --json` form ({"revision", "models": [...]}).
nlohmann::json catalog_to_json(const registry::Catalog& catalog);

}  // namespace augur::server
