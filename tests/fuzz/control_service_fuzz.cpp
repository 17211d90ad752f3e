// control_service_fuzz.cpp: libFuzzer target: augurd's whole request dispatcher (ControlService)
// on a real worker pool (inline, so every reply is sent before handle() returns): every request
// kind (list_models, get_estimate, list_agents, reset_agent, stats, unknown commands, NULL
// strings), on both request topics, with repeated and new (client_id, sequence_number) keys,
// interleaved with tracks and observations that create, score and evict agents.
// Properties: exactly one reply per new request, a repeat gets the cached reply again byte for
// byte, only the documented status codes, each reply's payload is the JSON its command documents,
// and state-changing requests off the admin topic are refused and counted.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "augur/dds/topics.hpp"
#include "augur/registry/registry.hpp"
#include "control_service.hpp"
#include "fuzz_models.hpp"
#include "fuzz_support.hpp"
#include "reply_sink.hpp"
#include "worker_pool.hpp"

namespace {

namespace server = augur::server;
namespace dds = augur::dds;
using augur::fuzz::Bytes;
constexpr std::uint32_t kMaxAgents = 6;

struct SentReply {
  std::string client_id;
  std::uint64_t sequence_number = 0;
  int status_code = 0;
  std::string message;
  std::string payload;
  bool operator==(const SentReply& other) const {
    return client_id == other.client_id && sequence_number == other.sequence_number &&
           status_code == other.status_code && message == other.message && payload == other.payload;
  }
};

class RecordingReplies : public server::ReplySink {
 public:
  void publish_reply(const std::string& client_id, std::uint64_t sequence_number, int status_code,
                     const std::string& message, const std::string& payload_json) override {
    sent.push_back({client_id, sequence_number, status_code, message, payload_json});
  }
  std::vector<SentReply> sent;
};

class CheckingEstimates : public server::EstimateSink {
 public:
  void publish(const server::EstimateRecord& estimate) override {
    for (const auto& score : estimate.scores) {
      augur::fuzz::require(!(score.posterior < 0.0) && !(score.posterior > 1.0 + 1e-9),
                           "posterior in [0, 1]", std::to_string(score.posterior));
    }
  }
  void publish(const server::DetectionRecord&) override {}
};


/// The reply cache of ControlService as the fuzzer expects it to behave: the last
/// kReplyCacheSize keys, oldest evicted first, each with the reply it was given.
class ExpectedCache {
 public:
  const SentReply* find(const std::pair<std::string, std::uint64_t>& key) const {
    const auto it = replies_.find(key);
    return it != replies_.end() ? &it->second : nullptr;
  }
  void insert(const std::pair<std::string, std::uint64_t>& key, const SentReply& reply) {
    replies_.emplace(key, reply);
    order_.push_back(key);
    while (order_.size() > server::ControlService::kReplyCacheSize) {
      replies_.erase(order_.front());
      order_.pop_front();
    }
  }

 private:
  std::map<std::pair<std::string, std::uint64_t>, SentReply> replies_;
  std::deque<std::pair<std::string, std::uint64_t>> order_;
};

void check_payload(const std::string& command, const SentReply& reply) {
  const nlohmann::json payload = nlohmann::json::parse(reply.payload, nullptr, false);
  augur::fuzz::require(!payload.is_discarded() && payload.is_object(),
                       "a reply's payload is a JSON object", reply.payload);
  const std::set<int> documented = {dds::kReplyOk, dds::kReplyUnknownCommand,
                                    dds::kReplyUnknownAgent, dds::kReplyNoEstimateYet,
                                    dds::kReplyNotPermitted};
  augur::fuzz::require(documented.count(reply.status_code) == 1, "a documented status code",
                       std::to_string(reply.status_code));
  augur::fuzz::require(!reply.message.empty(), "every reply has a message");
  if (reply.status_code != dds::kReplyOk) {
    augur::fuzz::require(payload.empty(), "an error reply has an empty payload", reply.payload);
    return;
  }
  if (command == dds::kListModels) {
    augur::fuzz::require(payload.contains("models") && payload["models"].size() == 2,
                         "list_models lists both models", reply.payload);
  } else if (command == dds::kStats) {
    augur::fuzz::require(payload.contains("model_errors"), "stats has model_errors", reply.payload);
  } else if (command == dds::kGetEstimate) {
    augur::fuzz::require(payload.contains("estimate") && payload["estimates"].is_array() &&
                             !payload["estimates"].empty(),
                         "get_estimate has the newest estimate and the latest per encoder",
                         reply.payload);
  } else if (command == dds::kListAgents) {
    augur::fuzz::require(payload["agents"].is_array() && payload["agents"].size() <= kMaxAgents,
                         "list_agents lists at most max_agents agents", reply.payload);
  } else if (command == dds::kResetAgent) {
    // The new episode per encoder.
  } else {
    augur::fuzz::require(false, "only known commands are answered ok", command);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const augur::registry::Snapshot models = augur::fuzz::load_two_models("control");
  server::DaemonConfig config;
  config.models_dir = "fuzz";
  config.workers = 0;  // inline: the pool handles each message before post() returns
  config.max_agents = kMaxAgents;
  CheckingEstimates estimates;
  server::WorkerPool pool(config, estimates);
  pool.post(0, server::CatalogUpdate{models});
  RecordingReplies replies;
  server::ControlService control(
      replies, pool, [] { return models; },
      [] {
        return nlohmann::json{{"model_errors", 0}, {"agents", 0}};
      });

  static const char* const kCommands[] = {dds::kListModels, dds::kGetEstimate, dds::kListAgents,
                                          dds::kResetAgent, dds::kStats};
  static const char* const kClients[] = {"a", "b", "rmw_cyclonedds/0000000000000001"};
  ExpectedCache expected;
  std::set<std::uint64_t> agents_seen;
  std::uint64_t refused = 0;
  Bytes in{data, size};
  auto frame_id = std::make_shared<const std::string>("fuzz");
  std::int32_t sec = 1;
  while (!in.empty()) {
    const std::uint8_t op = in.byte();
    const std::uint64_t agent = in.byte() % 12;
    if (op % 4 == 0) {
      // Tracks and observations: agents appear, score, get evicted (the shard's own rules).
      sec += in.byte() % 3;
      const server::Stamp stamp{sec, 0};
      const double step = static_cast<double>(in.byte() % 8) - 3.5;
      server::TrackBatch tracks;
      tracks.add({agent, step * sec, -step * sec, step, -step, stamp}, frame_id);
      pool.post(pool.shard_of(agent), std::move(tracks));
      std::vector<server::ObservationInput> observations{
          {agent, "t", static_cast<std::uint32_t>(in.byte() % 4), static_cast<std::uint64_t>(sec),
           stamp, frame_id}};
      pool.post(pool.shard_of(agent), std::move(observations));
      agents_seen.insert(agent);
      continue;
    }
    // A control request.
    const std::uint8_t kind = in.byte();
    std::string command_text;
    const char* command = nullptr;
    if (kind < 200) {
      command = kCommands[kind % 5];
    } else if (kind < 240) {
      command_text = in.text(24);
      command = command_text.c_str();
    }  // else: a NULL command
    const std::uint8_t who = in.byte();
    std::string client_text;
    const char* client_id = nullptr;
    if (who < 200) {
      client_id = kClients[who % 3];
    } else if (who < 240) {
      client_text = in.text(16);
      client_id = client_text.c_str();
    }
    dds::ControlRequest request{};
    request.client_id = const_cast<char*>(client_id);
    request.command = const_cast<char*>(command);
    request.sequence_number = in.byte() % 24;
    request.agent_id = op % 8 == 1 ? in.byte() : agent;  // now and then an agent never seen
    const auto channel = op % 3 == 0 ? server::ControlService::Channel::admin_request
                                     : server::ControlService::Channel::request;

    const std::pair<std::string, std::uint64_t> key{client_id != nullptr ? client_id : "",
                                                    request.sequence_number};
    const SentReply* cached = expected.find(key);
    const SentReply cached_copy = cached != nullptr ? *cached : SentReply{};
    const std::size_t before = replies.sent.size();
    control.handle(request, channel);
    augur::fuzz::require(replies.sent.size() == before + 1, "exactly one reply per request",
                         std::to_string(replies.sent.size() - before) + " replies");
    const SentReply& reply = replies.sent.back();
    augur::fuzz::require(reply.client_id == key.first && reply.sequence_number == key.second,
                         "a reply carries the request's client id and sequence number");
    if (cached != nullptr) {
      augur::fuzz::require(reply == cached_copy, "a repeated request gets the cached reply",
                           reply.message + " vs " + cached_copy.message);
      continue;
    }
    expected.insert(key, reply);
    const std::string command_name = command != nullptr ? command : "";
    check_payload(command_name, reply);
    const bool known = command_name == dds::kListModels || command_name == dds::kGetEstimate ||
                       command_name == dds::kListAgents || command_name == dds::kResetAgent ||
                       command_name == dds::kStats;
    augur::fuzz::require(known || reply.status_code == dds::kReplyUnknownCommand,
                         "an unknown command is answered kReplyUnknownCommand", command_name);
    const bool needs_admin = command_name == dds::kResetAgent;
    if (needs_admin && channel == server::ControlService::Channel::request) {
      ++refused;
      augur::fuzz::require(reply.status_code == dds::kReplyNotPermitted,
                           "reset_agent off the admin topic is refused");
    }
    if ((command_name == dds::kGetEstimate || command_name == dds::kResetAgent) &&
        agents_seen.count(request.agent_id) == 0 && reply.status_code != dds::kReplyNotPermitted) {
      augur::fuzz::require(reply.status_code == dds::kReplyUnknownAgent,
                           "an agent never seen is unknown", std::to_string(request.agent_id));
    }
    augur::fuzz::require(control.not_permitted() == refused, "refusals are counted",
                         std::to_string(control.not_permitted()));
  }
  return 0;
}
