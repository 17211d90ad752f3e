// dds_endpoints.cpp: creating augurd's DDS entities and converting its records to wire types.
#include "dds_endpoints.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <optional>
#include <vector>

#include "augur/dds/input_limits.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/ros2_service.hpp"
#include "augur/dds/topics.hpp"
#include "estimate_message.hpp"
#include "log.hpp"

namespace augur::server {
namespace {

dds::Time wall_time(std::chrono::system_clock::time_point when) {
  const auto ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(when.time_since_epoch()).count();
  return dds::Time{static_cast<int32_t>(ns / 1000000000), static_cast<uint32_t>(ns % 1000000000)};
}

dds::Time now() {
  return wall_time(std::chrono::system_clock::now());
}

constexpr const char* kServiceClientPrefix = "rmw_cyclonedds/";

/// The client's 64-bit id when `client_id` names a client of the ROS 2 service.
std::optional<std::uint64_t> service_client_guid(const std::string& client_id) {
  const std::string prefix = kServiceClientPrefix;
  if (client_id.size() != prefix.size() + 16 || client_id.compare(0, prefix.size(), prefix) != 0) {
    return std::nullopt;
  }
  return std::stoull(client_id.substr(prefix.size()), nullptr, 16);
}

/// The clientid in the USER_DATA of each reply reader matched with `writer` holds `client`
/// (any matched reply reader will do when `client` is empty).
bool reply_reader_matched(dds_entity_t writer, const std::string& client) {
  const dds_return_t total = dds_get_matched_subscriptions(writer, nullptr, 0);
  if (total <= 0) return false;
  if (client.empty()) return true;
  std::vector<dds_instance_handle_t> readers(static_cast<std::size_t>(total));
  const dds_return_t count = dds_get_matched_subscriptions(writer, readers.data(), readers.size());
  for (dds_return_t i = 0; i < count && i < total; ++i) {
    dds_builtintopic_endpoint_t* endpoint =
        dds_get_matched_subscription_data(writer, readers[static_cast<std::size_t>(i)]);
    if (endpoint == nullptr) continue;
    const bool same = dds::user_data_value(endpoint->qos, dds::kClientIdKey) == client;
    dds_builtintopic_free_endpoint(endpoint);
    if (same) return true;
  }
  return false;
}

/// The catalogue's C form, pointing into `catalog` and into `storage` (strings it had to make).
struct CatalogMessage {
  explicit CatalogMessage(const registry::Catalog& catalog) {
    // A file whose newest content was rejected while an older version keeps serving gives two
    // entries: the serving model ("loaded") and the rejected file ("error", with its message).
    for (const registry::CatalogEntry& entry : catalog.entries) {
      infos.push_back(info_of(entry, entry.status == registry::ModelStatus::loaded));
      if (entry.status == registry::ModelStatus::loaded && !entry.last_error.empty()) {
        infos.push_back(info_of(entry, false));
      }
    }
    message.header.stamp = now();
    message.header.frame_id = const_cast<char*>("");
    message.revision = catalog.revision;
    message.models._buffer = infos.data();
    message.models._length = static_cast<uint32_t>(infos.size());
    message.models._maximum = message.models._length;
    message.models._release = false;
    fit_in_sample_limit();
  }
  /// Cyclone writes no sample above augurd's sample limit (dds::kMaxSampleBytes, in both
  /// directions): when the catalogue would be larger, every description longer than an equal
  /// share of the room the other fields leave is cut to that share (at a UTF-8 character
  /// boundary), so that the catalogue is still published. Only descriptions of hundreds of
  /// kilobytes, or thousands of models, get there.
  void fit_in_sample_limit() {
    constexpr std::size_t kPerModel = 128;  // the numbers, string lengths and CDR padding
    std::size_t fixed = 1024, descriptions = 0;
    for (const dds::ModelInfo& info : infos) {
      fixed += kPerModel + std::strlen(info.name) + std::strlen(info.version) +
               std::strlen(info.source) + std::strlen(info.kind) + std::strlen(info.encoder) +
               std::strlen(info.status) + std::strlen(info.error);
      descriptions += std::strlen(info.description);
    }
    if (infos.empty() || fixed + descriptions <= dds::kMaxSampleBytes) return;
    const std::size_t share =
        (fixed < dds::kMaxSampleBytes ? dds::kMaxSampleBytes - fixed : 0) / infos.size();
    for (dds::ModelInfo& info : infos) {
      if (std::strlen(info.description) <= share) continue;
      std::size_t cut = share;
      while (cut > 0 && (static_cast<unsigned char>(info.description[cut]) & 0xC0) == 0x80) --cut;
      storage.emplace_back(info.description, cut);
      info.description = storage.back().data();
    }
  }
  static dds::ModelInfo info_of(const registry::CatalogEntry& entry, bool serving) {
    dds::ModelInfo info{};
    info.name = c_text(entry.name);
    info.version = c_text(entry.version);
    info.description = c_text(entry.description);
    info.source = c_text(entry.source_file);
    info.kind = const_cast<char*>(registry::to_string(entry.kind));
    info.n_states = static_cast<uint32_t>(entry.num_states);
    info.n_symbols = static_cast<uint32_t>(entry.num_symbols);
    info.expected_length = entry.expected_length;
    info.threshold = entry.threshold;
    info.encoder = c_text(entry.encoder);
    info.status = const_cast<char*>(serving ? "loaded" : "error");
    info.error = serving ? const_cast<char*>("") : c_text(entry.last_error);
    info.load_time = wall_time(entry.load_time);
    return info;
  }
  std::vector<dds::ModelInfo> infos;
  std::deque<std::string> storage;  // shortened descriptions (a deque: their addresses stay)
  dds::ModelCatalog message{};
};

/// The reader of state-changing requests, on their own topic so that DDS Security can grant
/// writing it to the admin role only.
dds_entity_t make_admin_request_reader(const dds::Participant& participant, const dds::Qos& qos) {
  const auto topic =
      participant.topic(&augur_msgs_msg_dds__ControlRequest__desc, dds::kControlAdminRequestTopic);
  return dds::check(dds_create_reader(participant.handle(), topic, qos.get(), nullptr),
                    "dds_create_reader(control/admin_request)");
}

}  // namespace

DaemonEndpoints::DaemonEndpoints(const dds::Participant& participant) {
  const dds_entity_t p = participant.handle();
  const auto tracks = participant.topic(&augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic);
  const auto observations =
      participant.topic(&augur_msgs_msg_dds__ObservationArray__desc, dds::kObservationsTopic);
  const auto models = participant.topic(&augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic);
  const auto status = participant.topic(&augur_msgs_msg_dds__DaemonStatus__desc, dds::kStatusTopic);
  status_topic_ = status;
  const auto request =
      participant.topic(&augur_msgs_msg_dds__ControlRequest__desc, dds::kControlRequestTopic);
  const auto reply =
      participant.topic(&augur_msgs_msg_dds__ControlReply__desc, dds::kControlReplyTopic);

  const dds::Qos input = dds::input_reader_qos();
  const dds::Qos latest = dds::latest_state_qos();
  const dds::Qos control = dds::control_qos();
  tracks_reader_ =
      dds::check(dds_create_reader(p, tracks, input.get(), nullptr), "dds_create_reader(tracks)");
  observations_reader_ = dds::check(dds_create_reader(p, observations, input.get(), nullptr),
                                    "dds_create_reader(observations)");
  best_effort_tracks_ = std::make_unique<dds::BestEffortInput>(
      participant, &augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic);
  best_effort_observations_ = std::make_unique<dds::BestEffortInput>(
      participant, &augur_msgs_msg_dds__ObservationArray__desc, dds::kObservationsTopic);
  request_reader_ = dds::check(dds_create_reader(p, request, control.get(), nullptr),
                               "dds_create_reader(control/request)");
  admin_request_reader_ = make_admin_request_reader(participant, control);
  catalog_writer_ =
      dds::check(dds_create_writer(p, models, latest.get(), nullptr), "dds_create_writer(models)");
  status_writer_ =
      dds::check(dds_create_writer(p, status, latest.get(), nullptr), "dds_create_writer(status)");
  reply_writer_ = dds::check(dds_create_writer(p, reply, control.get(), nullptr),
                             "dds_create_writer(control/reply)");
  create_service_endpoints(participant);
}

void DaemonEndpoints::create_service_endpoints(const dds::Participant& participant) {
  const dds::Qos service = dds::ros2_service_qos(
      dds::ros2_user_data(dds::kServiceIdKey, dds::guid_id(participant.handle())));
  service_request_reader_ =
      dds::check(dds_create_reader(participant.handle(),
                                   participant.topic(&augur_msgs_srv_dds__Control_Request__desc,
                                                     dds::kControlServiceRequestTopic),
                                   service.get(), nullptr),
                 "dds_create_reader(rq/augur/controlRequest)");
  service_reply_writer_ =
      dds::check(dds_create_writer(participant.handle(),
                                   participant.topic(&augur_msgs_srv_dds__Control_Response__desc,
                                                     dds::kControlServiceReplyTopic),
                                   service.get(), nullptr),
                 "dds_create_writer(rr/augur/controlReply)");
}

std::string DaemonEndpoints::service_client_of(dds_instance_handle_t request_writer) const {
  std::string client;
  if (dds_builtintopic_endpoint_t* endpoint =
          dds_get_matched_publication_data(service_request_reader_, request_writer)) {
    client = dds::user_data_value(endpoint->qos, dds::kClientIdKey);
    dds_builtintopic_free_endpoint(endpoint);
  }
  return client;
}

bool DaemonEndpoints::service_client_ready(const std::string& client) const {
  return reply_reader_matched(service_reply_writer_, client);
}

std::string service_client_id(std::uint64_t client_guid) {
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(client_guid));
  return std::string(kServiceClientPrefix) + hex;
}

void DaemonEndpoints::publish_catalog(const registry::Catalog& catalog) {
  const CatalogMessage message(catalog);
  const dds_return_t result = dds_write(catalog_writer_, &message.message);
  dds_write_flush(catalog_writer_);
  if (result < 0) log(LogLevel::warning, "dds_write(models) failed: {}", dds_strretcode(result));
}

void DaemonEndpoints::publish_status(const StatusRecord& status) {
  write_status(status_writer_, status);
}

std::string DaemonEndpoints::watch_status() {
  if (status_reader_ > 0) return "";
  // Deeper than the writers' keep-last 1: the topic is keyless, so one history holds the samples
  // of every instance, and each must be seen.
  dds::Qos qos = dds::latest_state_qos();
  dds_qset_history(qos.get(), DDS_HISTORY_KEEP_LAST, 256);
  const dds_entity_t reader =
      dds_create_reader(dds_get_participant(status_writer_), status_topic_, qos.get(), nullptr);
  if (reader < 0) return dds_strretcode(reader);
  status_reader_ = reader;
  return "";
}

std::vector<std::string> DaemonEndpoints::take_status_frame_ids() {
  std::vector<std::string> frame_ids;
  if (status_reader_ <= 0) return frame_ids;
  constexpr int kBatch = 32;
  while (true) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(status_reader_, samples, infos, kBatch, kBatch);
    if (count <= 0) break;
    for (int i = 0; i < count; ++i) {
      const auto& sample = *static_cast<const dds::DaemonStatus*>(samples[i]);
      if (infos[i].valid_data && sample.header.frame_id != nullptr) {
        frame_ids.emplace_back(sample.header.frame_id);
      }
    }
    dds_return_loan(status_reader_, samples, count);
    if (count < kBatch) break;
  }
  return frame_ids;
}

void DaemonEndpoints::publish_shard_down_notices(const std::vector<std::string>& frame_ids) {
  for (auto it = shard_down_writers_.begin(); it != shard_down_writers_.end();) {
    if (std::find(frame_ids.begin(), frame_ids.end(), it->first) == frame_ids.end()) {
      dds_delete(it->second);
      it = shard_down_writers_.erase(it);
    } else {
      ++it;
    }
  }
  for (const std::string& frame_id : frame_ids) {
    auto found = shard_down_writers_.find(frame_id);
    if (found == shard_down_writers_.end()) {
      const dds::Qos qos = dds::latest_state_qos();
      const dds_entity_t writer =
          dds_create_writer(dds_get_participant(status_writer_), status_topic_, qos.get(), nullptr);
      if (writer < 0) {
        log(LogLevel::warning, "dds_create_writer(status, {}) failed: {}", frame_id,
            dds_strretcode(writer));
        continue;
      }
      found = shard_down_writers_.emplace(frame_id, writer).first;
    }
    StatusRecord notice;
    notice.frame_id = frame_id;
    write_status(found->second, notice);
  }
}

void DaemonEndpoints::write_status(dds_entity_t writer, const StatusRecord& status) {
  std::vector<dds::Counter> rejected;
  for (const auto& [name, value] : status.rejected)
    rejected.push_back(dds::Counter{c_text(name), value});
  dds::DaemonStatus message{};
  message.header.stamp = now();
  message.header.frame_id = const_cast<char*>(status.frame_id.c_str());
  message.uptime_s = status.uptime_s;
  message.models_loaded = status.models_loaded;
  message.model_errors = status.model_errors;
  message.agents = status.agents;
  message.max_agents = status.max_agents;
  message.agents_evicted = status.agents_evicted;
  message.agents_expired = status.agents_expired;
  message.tracks_received = status.tracks_received;
  message.observations_received = status.observations_received;
  message.estimates_published = status.estimates_published;
  message.track_rate_hz = status.track_rate_hz;
  message.estimate_rate_hz = status.estimate_rate_hz;
  message.rejected._buffer = rejected.data();
  message.rejected._length = static_cast<uint32_t>(rejected.size());
  message.rejected._maximum = message.rejected._length;
  message.rejected._release = false;
  std::vector<dds::Counter> sessions_ended;
  for (const auto& [name, value] : status.sessions_ended)
    sessions_ended.push_back(dds::Counter{c_text(name), value});
  message.sessions_ended._buffer = sessions_ended.data();
  message.sessions_ended._length = static_cast<uint32_t>(sessions_ended.size());
  message.sessions_ended._maximum = message.sessions_ended._length;
  message.sessions_ended._release = false;
  const dds_return_t result = dds_write(writer, &message);
  dds_write_flush(writer);
  if (result < 0) log(LogLevel::warning, "dds_write(status) failed: {}", dds_strretcode(result));
}

void DaemonEndpoints::publish_reply(const std::string& client_id, std::uint64_t sequence_number,
                                    int status_code, const std::string& message,
                                    const std::string& payload_json) {
  if (const auto guid = service_client_guid(client_id)) {
    publish_service_reply(*guid, sequence_number, status_code, message, payload_json);
    return;
  }
  dds::ControlReply reply{};
  reply.client_id = c_text(client_id);
  reply.sequence_number = sequence_number;
  reply.status_code = status_code;
  reply.message = c_text(message);
  reply.payload_json = c_text(payload_json);
  const dds_return_t result = dds_write(reply_writer_, &reply);
  dds_write_flush(reply_writer_);
  if (result < 0)
    log(LogLevel::warning, "dds_write(control/reply) failed: {}", dds_strretcode(result));
}

void DaemonEndpoints::publish_service_reply(std::uint64_t client_guid,
                                            std::uint64_t sequence_number, int status_code,
                                            const std::string& message,
                                            const std::string& payload_json) {
  dds::ControlServiceResponse response{};
  response.client_guid = client_guid;
  response.sequence_number = static_cast<std::int64_t>(sequence_number);
  response.status_code = status_code;
  response.message = c_text(message);
  response.payload_json = c_text(payload_json);
  const dds_return_t result = dds_write(service_reply_writer_, &response);
  dds_write_flush(service_reply_writer_);
  if (result < 0)
    log(LogLevel::warning, "dds_write(rr/augur/controlReply) failed: {}", dds_strretcode(result));
}

nlohmann::json catalog_to_json(const registry::Catalog& catalog) {
  const CatalogMessage message(catalog);
  nlohmann::json json = dds::to_json(message.message);
  json.erase("header");
  return json;
}

}  // namespace augur::server
