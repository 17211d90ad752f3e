// control_client.cpp: request/reply with client id and sequence number, retry and filtering.
#include "augur/dds/control_client.hpp"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "augur/core/json_numbers.hpp"
#include "augur/dds/qos.hpp"
#include "augur/dds/topics.hpp"

namespace augur::dds {

std::string make_client_id() {
  std::array<char, 256> host{};
  if (gethostname(host.data(), host.size() - 1) != 0) host[0] = '\0';
  std::random_device entropy;
  const std::uint64_t nonce = (static_cast<std::uint64_t>(entropy()) << 32) ^ entropy();
  std::array<char, 17> hex{};
  std::snprintf(hex.data(), hex.size(), "%016llx", static_cast<unsigned long long>(nonce));
  return std::string(host.data()) + "/" + std::to_string(getpid()) + "/" + hex.data();
}

ControlClient::ControlClient(const Participant& participant)
    : client_id_(make_client_id()), participant_(participant) {
  const Qos qos = control_qos();
  const dds_entity_t request_topic =
      participant.topic(&augur_msgs_msg_dds__ControlRequest__desc, kControlRequestTopic);
  const dds_entity_t reply_topic =
      participant.topic(&augur_msgs_msg_dds__ControlReply__desc, kControlReplyTopic);
  request_writer_ = check(dds_create_writer(participant.handle(), request_topic, qos.get(), nullptr),
                          "dds_create_writer(control/request)");
  reply_reader_ = check(dds_create_reader(participant.handle(), reply_topic, qos.get(), nullptr),
                        "dds_create_reader(control/reply)");
  waitset_ = check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  reply_available_ = check(dds_create_readcondition(reply_reader_, DDS_ANY_STATE),
                           "dds_create_readcondition");
  check_status(dds_waitset_attach(waitset_, reply_available_, 0), "dds_waitset_attach");
}

ControlClient::~ControlClient() {
  // Entities belong to the participant; delete ours so a long-lived participant does not grow.
  dds_delete(waitset_);
  dds_delete(reply_reader_);
  if (admin_writer_ > 0) dds_delete(admin_writer_);
  dds_delete(request_writer_);
}

bool ControlClient::wait_for_daemon(std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    dds_publication_matched_status_t publication{};
    dds_subscription_matched_status_t subscription{};
    dds_get_publication_matched_status(request_writer_, &publication);
    dds_get_subscription_matched_status(reply_reader_, &subscription);
    if (publication.current_count > 0 && subscription.current_count > 0) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

dds_entity_t ControlClient::writer_for(const std::string& command) {
  if (!changes_state(command.c_str())) return request_writer_;
  if (admin_writer_ == 0) {
    // dds_create_topic or dds_create_writer fail (NOT_ALLOWED_BY_SECURITY) for a participant
    // whose permissions do not grant the admin topic; any other failure is a real error.
    const dds_entity_t topic =
        dds_create_topic(participant_.handle(), &augur_msgs_msg_dds__ControlRequest__desc,
                         kControlAdminRequestTopic, nullptr, nullptr);
    const Qos qos = control_qos();
    admin_writer_ =
        topic < 0 ? topic : dds_create_writer(participant_.handle(), topic, qos.get(), nullptr);
    if (admin_writer_ < 0 && admin_writer_ != DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
      check(admin_writer_, "dds_create_writer(control/admin_request)");
    }
    if (admin_writer_ > 0) {
      // Wait briefly for augurd's admin reader so that the first write is not sent to nobody
      // (the retry would cover it, one retry_interval later).
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
      dds_publication_matched_status_t matched{};
      while (dds_get_publication_matched_status(admin_writer_, &matched) == DDS_RETCODE_OK &&
             matched.current_count == 0 && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
  }
  return admin_writer_ > 0 ? admin_writer_ : request_writer_;
}

void ControlClient::send(const std::string& command, std::uint64_t agent_id,
                         std::uint64_t sequence_number) {
  ControlRequest request{};
  request.client_id = const_cast<char*>(client_id_.c_str());
  request.sequence_number = sequence_number;
  request.command = const_cast<char*>(command.c_str());
  request.agent_id = agent_id;
  check_status(dds_write(writer_for(command), &request), "dds_write(control/request)");
}

std::optional<ControlResult> ControlClient::request(const std::string& command,
                                                    std::uint64_t agent_id,
                                                    std::chrono::milliseconds timeout,
                                                    std::chrono::milliseconds retry_interval) {
  const std::uint64_t sequence_number = next_sequence_number_++;
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + timeout;
  auto next_send = start;
  while (true) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return std::nullopt;
    if (now >= next_send) {
      send(command, agent_id, sequence_number);
      next_send = now + retry_interval;
    }
    const auto wake = std::min(deadline, next_send);
    const auto wait_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(wake - now).count();
    dds_waitset_wait(waitset_, nullptr, 0, wait_ns > 0 ? wait_ns : 0);

    constexpr int kBatch = 16;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reply_reader_, samples, infos, kBatch, kBatch);
    std::optional<ControlResult> result;
    for (int i = 0; i < count; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* reply = static_cast<const ControlReply*>(samples[i]);
      const bool mine = reply->client_id != nullptr && client_id_ == reply->client_id;
      if (!mine) {
        ++foreign_replies_dropped_;
        continue;
      }
      if (reply->sequence_number != sequence_number || result.has_value()) continue;  // a stale duplicate
      result = ControlResult{reply->status_code, reply->message ? reply->message : "",
                             reply->payload_json ? reply->payload_json : ""};
    }
    if (count > 0) dds_return_loan(reply_reader_, samples, count);
    if (result.has_value()) return result;
  }
}

std::optional<ControlResult> list_all_agents(ControlClient& client,
                                             std::chrono::milliseconds timeout) {
  nlohmann::json agents = nlohmann::json::array();
  std::uint64_t cursor = 0;
  while (true) {
    std::optional<ControlResult> reply = client.request(kListAgents, cursor, timeout);
    if (!reply.has_value() || reply->status_code != kReplyOk) return reply;
    const auto bad_page = [&](const std::string& why) {
      return ControlResult{
          kReplyInternalError,
          "augurd's list_agents reply from agent_id " + std::to_string(cursor) + " " + why, "{}"};
    };
    nlohmann::json page = nlohmann::json::parse(reply->payload_json, nullptr, false);
    if (!page.is_object() || !page.contains("agents") || !page["agents"].is_array())
      return bad_page("is not a page: " + reply->payload_json.substr(0, 200));
    for (auto& agent : page["agents"]) agents.push_back(std::move(agent));
    const auto next = page.find("next_agent_id");
    if (next == page.end()) break;
    if (!next->is_number_unsigned() || next->get<std::uint64_t>() <= cursor)
      return bad_page("has next_agent_id " + next->dump() + ", not above the cursor");
    cursor = next->get<std::uint64_t>();
  }
  return ControlResult{kReplyOk, "ok", dump_json({{"agents", std::move(agents)}})};
}

}  // namespace augur::dds
