// reply_sink.hpp: where augurd's control replies go (DaemonEndpoints on DDS; a recorder in tests
// and in the dispatcher's fuzz target).
#pragma once

#include <cstdint>
#include <string>

namespace augur::server {

/// Receives every control reply. Called on the ingest thread or on a worker thread.
class ReplySink {
 public:
  virtual ~ReplySink() = default;
  /// One reply to the request (client_id, sequence_number); payload_json is a JSON document.
  virtual void publish_reply(const std::string& client_id, std::uint64_t sequence_number,
                             int status_code, const std::string& message,
                             const std::string& payload_json) = 0;
};

}  // namespace augur::server
