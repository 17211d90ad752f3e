// control_client.cpp: request/reply with client id and sequence number, retry and filtering.
#include "augur/dds/control_client.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cstdint>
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
  request_writer_ =
      check(dds_create_writer(participant.handle(), request_topic, qos.get(), nullptr),
            "dds_create_writer(control/request)");
  reply_reader_ = check(dds_create_reader(participant.handle(), reply_topic, qos.get(), nullptr),
                        "dds_create_reader(control/reply)");
  waitset_ = check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  reply_available_ =
      check(dds_create_readcondition(reply_reader_, DDS_ANY_STATE), "dds_create_readcondition");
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

void ControlClient::exchange(const std::string& command, std::uint64_t agent_id,
                             std::chrono::milliseconds timeout,
                             std::chrono::milliseconds retry_interval,
                             const std::function<bool(ControlResult)>& take) {
  const std::uint64_t sequence_number = next_sequence_number_++;
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = start + timeout;
  auto next_send = start;
  bool done = false;
  while (!done) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return;
    if (now >= next_send) {
      send(command, agent_id, sequence_number);
      next_send = now + retry_interval;
    }
    const auto wake = std::min(deadline, next_send);
    const auto wait_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wake - now).count();
    dds_waitset_wait(waitset_, nullptr, 0, wait_ns > 0 ? wait_ns : 0);

    constexpr int kBatch = 16;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reply_reader_, samples, infos, kBatch, kBatch);
    for (int i = 0; i < count; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* reply = static_cast<const ControlReply*>(samples[i]);
      const bool mine = reply->client_id != nullptr && client_id_ == reply->client_id;
      if (!mine) {
        ++foreign_replies_dropped_;
        continue;
      }
      if (reply->sequence_number != sequence_number || done) continue;  // a stale duplicate
      done = take(ControlResult{reply->status_code, reply->message ? reply->message : "",
                                reply->payload_json ? reply->payload_json : ""});
    }
    if (count > 0) dds_return_loan(reply_reader_, samples, count);
  }
}

std::optional<ControlResult> ControlClient::request(const std::string& command,
                                                    std::uint64_t agent_id,
                                                    std::chrono::milliseconds timeout,
                                                    std::chrono::milliseconds retry_interval) {
  std::optional<ControlResult> result;
  exchange(command, agent_id, timeout, retry_interval, [&](ControlResult reply) {
    result = std::move(reply);
    return true;
  });
  return result;
}

namespace {

/// A reply's `"shard": {"index", "count"}`, if it has a valid one.
std::optional<std::pair<std::uint32_t, std::uint32_t>> shard_of_reply(const ControlResult& reply) {
  const nlohmann::json payload = nlohmann::json::parse(reply.payload_json, nullptr, false);
  if (!payload.is_object()) return std::nullopt;
  const auto shard = payload.find("shard");
  if (shard == payload.end() || !shard->is_object()) return std::nullopt;
  const auto index = shard->find("index");
  const auto count = shard->find("count");
  if (index == shard->end() || count == shard->end() || !index->is_number_unsigned() ||
      !count->is_number_unsigned())
    return std::nullopt;
  const auto i = index->get<std::uint64_t>();
  const auto n = count->get<std::uint64_t>();
  if (n < 1 || n > UINT32_MAX || i >= n) return std::nullopt;
  return std::make_pair(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(n));
}

/// "5 s", "0.5 s".
std::string seconds_text(std::chrono::milliseconds duration) {
  std::array<char, 32> text{};
  std::snprintf(text.data(), text.size(), "%g s", static_cast<double>(duration.count()) / 1000.0);
  return text.data();
}

}  // namespace

std::vector<std::uint32_t> ShardReplies::missing() const {
  std::vector<std::uint32_t> indexes;
  for (std::uint32_t i = 0; i < count; ++i) {
    if (by_shard.count(i) == 0) indexes.push_back(i);
  }
  return indexes;
}

ShardReplies ControlClient::request_shards(const std::string& command, std::uint64_t agent_id,
                                           std::chrono::milliseconds timeout,
                                           std::chrono::milliseconds retry_interval) {
  ShardReplies replies;
  exchange(command, agent_id, timeout, retry_interval, [&](ControlResult reply) {
    const auto shard = shard_of_reply(reply);
    if (!shard.has_value()) {
      // An unsharded augurd's reply, or an error: the whole answer, unless shards answered
      // already (then an unsharded augurd shares their domain; an error is still the answer).
      if (replies.count > 1 && reply.status_code == kReplyOk) {
        replies.counts_disagree = true;
        return true;
      }
      replies.count = 1;
      replies.by_shard.clear();
      replies.by_shard.emplace(0, std::move(reply));
      return true;
    }
    if (replies.count == 0) replies.count = shard->second;
    if (shard->second != replies.count) {
      replies.counts_disagree = true;
      return true;
    }
    replies.by_shard.emplace(shard->first, std::move(reply));  // a repeat of a shard: ignored
    return replies.complete();
  });
  return replies;
}

std::optional<ControlResult> list_all_agents(ControlClient& client,
                                             std::chrono::milliseconds timeout) {
  nlohmann::json agents = nlohmann::json::array();
  std::uint64_t cursor = 0;
  while (true) {
    ShardReplies replies = client.request_shards(kListAgents, cursor, timeout);
    if (replies.count == 0) return std::nullopt;
    const auto failed = [&](const std::string& why) {
      return ControlResult{
          kReplyInternalError,
          "augurd's list_agents reply from agent_id " + std::to_string(cursor) + " " + why, "{}"};
    };
    if (replies.counts_disagree) {
      return failed(
          "came from augurd instances that disagree on the number of shards (check every "
          "instance's --shard K/N)");
    }
    if (!replies.complete()) {
      std::string missing;
      for (std::uint32_t index : replies.missing())
        missing += (missing.empty() ? "" : ", ") + std::to_string(index);
      return failed("did not come from shard " + missing + " of " + std::to_string(replies.count) +
                    " within " + seconds_text(timeout) + " (is that augurd instance running?)");
    }
    // Each shard's page holds its agents from the cursor up to its own next_agent_id; below the
    // smallest of those, every shard's agents are all here.
    std::optional<std::uint64_t> next_cursor;
    std::vector<nlohmann::json> pages;
    for (auto& [index, reply] : replies.by_shard) {
      if (reply.status_code != kReplyOk) return reply;
      nlohmann::json page = nlohmann::json::parse(reply.payload_json, nullptr, false);
      if (!page.is_object() || !page.contains("agents") || !page["agents"].is_array())
        return failed("is not a page: " + reply.payload_json.substr(0, 200));
      const auto next = page.find("next_agent_id");
      if (next != page.end()) {
        if (!next->is_number_unsigned() || next->get<std::uint64_t>() <= cursor)
          return failed("has next_agent_id " + next->dump() + ", not above the cursor");
        if (!next_cursor || next->get<std::uint64_t>() < *next_cursor)
          next_cursor = next->get<std::uint64_t>();
      }
      pages.push_back(std::move(page));
    }
    std::vector<std::pair<std::uint64_t, nlohmann::json>> round;
    for (auto& page : pages) {
      for (auto& agent : page["agents"]) {
        const auto id = agent.find("agent_id");
        if (!agent.is_object() || id == agent.end() || !id->is_number_unsigned())
          return failed("lists an agent without an agent_id: " + agent.dump().substr(0, 200));
        const auto agent_id = id->get<std::uint64_t>();
        if (!next_cursor || agent_id < *next_cursor) round.emplace_back(agent_id, std::move(agent));
      }
    }
    std::stable_sort(round.begin(), round.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& agent : round) agents.push_back(std::move(agent.second));
    if (!next_cursor) break;
    cursor = *next_cursor;
  }
  return ControlResult{kReplyOk, "ok", dump_json({{"agents", std::move(agents)}})};
}

std::optional<ControlResult> stats_of_every_shard(ControlClient& client,
                                                  std::chrono::milliseconds timeout) {
  ShardReplies replies = client.request_shards(kStats, 0, timeout);
  if (replies.count == 0) return std::nullopt;
  if (replies.count == 1 && !replies.counts_disagree) return replies.by_shard.begin()->second;
  nlohmann::json shards = nlohmann::json::array();
  for (auto& [index, reply] : replies.by_shard) {
    if (reply.status_code != kReplyOk) return reply;
    shards.push_back(nlohmann::json::parse(reply.payload_json, nullptr, false));
  }
  return ControlResult{kReplyOk, "ok",
                       dump_json({{"shard_count", replies.count},
                                  {"shards", std::move(shards)},
                                  {"missing_shards", replies.missing()},
                                  {"shard_counts_disagree", replies.counts_disagree}})};
}

}  // namespace augur::dds
