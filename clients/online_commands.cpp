// online_commands.cpp: `augur models|query|agents|reset|stats`, and registration of every online
// command.
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "augur/core/json_numbers.hpp"
#include "augur/dds/control_client.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/topics.hpp"
#include "commands.hpp"
#include "online_common.hpp"

namespace augur::cli {
namespace {

using nlohmann::json;

/// Waits for the daemon's TRANSIENT_LOCAL catalogue sample (a late joiner gets it at once).
std::optional<json> fetch_catalog(const OnlineOptions& options) {
  dds::Participant participant(options.domain, options.dds_config);
  const dds_entity_t reader = make_reader(participant, &augur_msgs_msg_dds__ModelCatalog__desc,
                                          dds::kModelsTopic, dds::latest_state_qos());
  const auto deadline = std::chrono::steady_clock::now() + options.timeout();
  while (std::chrono::steady_clock::now() < deadline) {
    void* samples[1] = {};
    dds_sample_info_t info;
    const int count = dds_take(reader, samples, &info, 1, 1);
    if (count > 0) {
      std::optional<json> catalog;
      if (info.valid_data)
        catalog = dds::to_json(*static_cast<const dds::ModelCatalog*>(samples[0]));
      dds_return_loan(reader, samples, count);
      if (catalog.has_value()) return catalog;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return std::nullopt;
}

void run_models(const OnlineOptions& options) {
  const auto catalog = fetch_catalog(options);
  if (!catalog.has_value()) {
    std::cerr << "augur models: no catalogue from augurd on domain " << options.domain << " within "
              << options.timeout_s << " s (is augurd running?)\n";
    exit_with(kExitFailure);
  }
  if (options.json) {
    json out = *catalog;
    out.erase("header");
    std::cout << dump_json(out) << "\n";
    return;
  }
  std::cout << "catalogue revision " << catalog->at("revision").get<std::uint64_t>() << "\n";
  std::cout << std::left << std::setw(20) << "NAME" << std::setw(10) << "VERSION" << std::setw(6)
            << "KIND" << std::setw(8) << "STATUS"
            << "SOURCE\n";
  for (const auto& model : catalog->at("models")) {
    std::cout << std::left << std::setw(20) << model.at("name").get<std::string>() << std::setw(10)
              << model.at("version").get<std::string>() << std::setw(6)
              << model.at("kind").get<std::string>() << std::setw(8)
              << model.at("status").get<std::string>() << model.at("source").get<std::string>()
              << "\n";
    if (!model.at("error").is_null()) {
      std::cout << "    error: " << model.at("error").get<std::string>() << "\n";
    }
  }
}

/// Runs `exchange` with a control client matched to the daemon and returns its reply (exits
/// when there was none within the timeout).
dds::ControlResult control_exchange(
    const OnlineOptions& options,
    const std::function<std::optional<dds::ControlResult>(dds::ControlClient&)>& exchange) {
  dds::Participant participant(options.domain, options.dds_config);
  dds::ControlClient client(participant);
  client.wait_for_daemon(options.timeout());
  const auto reply = exchange(client);
  if (!reply.has_value()) {
    std::cerr << "augur: no reply from augurd on domain " << options.domain << " within "
              << options.timeout_s << " s (is augurd running?)\n";
    exit_with(kExitFailure);
  }
  return *reply;
}

/// Sends one control request and returns its reply (exits on timeout).
dds::ControlResult control(const OnlineOptions& options, const std::string& command,
                           std::uint64_t agent_id) {
  return control_exchange(options, [&](dds::ControlClient& client) {
    return client.request(command, agent_id, options.timeout());
  });
}

/// Prints an error reply and exits with the matching code.
void fail_on_error(const dds::ControlResult& reply, const OnlineOptions& options) {
  if (reply.status_code == dds::kReplyOk) return;
  if (options.json) {
    std::cout << dump_json({{"status_code", reply.status_code}, {"error", reply.message}}) << "\n";
  } else {
    std::cerr << "augur: " << reply.message << "\n";
  }
  if (reply.status_code == dds::kReplyUnknownAgent) exit_with(kExitNotFound);
  if (reply.status_code == dds::kReplyNoEstimateYet) exit_with(kExitNoEstimate);
  exit_with(kExitFailure);
}

void print_estimate(const json& estimate) {
  std::cout << "agent " << estimate.at("agent_id") << "  episode " << estimate.at("episode")
            << "  t " << estimate.at("t") << "  symbol " << estimate.at("symbol") << "  encoder "
            << estimate.at("encoder").get<std::string>() << "\n";
  const std::string best = estimate.at("most_likely").get<std::string>();
  std::cout << "most likely: " << (best.empty() ? "(none fits)" : best) << "\n";
  std::cout << std::left << std::setw(20) << "MODEL" << std::setw(16) << "LOG P" << std::setw(12)
            << "POSTERIOR" << std::setw(12) << "L" << std::setw(10) << "FRACTION"
            << "OCCURRING\n";
  for (const auto& score : estimate.at("scores")) {
    std::ostringstream log_p;
    log_p << (score.at("log_p").is_null() ? std::string("-inf") : score.at("log_p").dump());
    std::cout << std::left << std::setw(20) << score.at("model").get<std::string>() << std::setw(16)
              << log_p.str().substr(0, 15) << std::setw(12) << std::setprecision(4)
              << score.at("posterior").get<double>() << std::setw(12)
              << score.at("likelihood").get<double>() << std::setw(10)
              << score.at("fraction").get<double>()
              << (score.at("occurring").get<bool>() ? "yes" : "no") << "\n";
  }
}

void run_query(const OnlineOptions& options, std::uint64_t agent_id) {
  const auto reply = control(options, dds::kGetEstimate, agent_id);
  fail_on_error(reply, options);
  const json payload = json::parse(reply.payload_json);
  if (options.json) {
    std::cout << dump_json(payload.at("estimate")) << "\n";
  } else {
    for (const auto& estimate : payload.at("estimates")) print_estimate(estimate);
  }
}

void run_agents(const OnlineOptions& options) {
  // Every page of list_agents, as one list.
  const auto reply = control_exchange(options, [&](dds::ControlClient& client) {
    return dds::list_all_agents(client, options.timeout());
  });
  fail_on_error(reply, options);
  const json payload = json::parse(reply.payload_json);
  if (options.json) {
    std::cout << dump_json(payload) << "\n";
    return;
  }
  std::cout << payload.at("agents").size() << " agents\n";
  for (const auto& agent : payload.at("agents")) {
    std::cout << agent.at("agent_id");
    for (const auto& encoder : agent.at("encoders")) {
      std::cout << "  [" << encoder.at("encoder").get<std::string>() << " episode "
                << encoder.at("episode") << " t " << encoder.at("t") << " "
                << encoder.at("most_likely").get<std::string>() << "]";
    }
    std::cout << "\n";
  }
}

void run_reset(const OnlineOptions& options, std::uint64_t agent_id) {
  const auto reply = control(options, dds::kResetAgent, agent_id);
  fail_on_error(reply, options);
  const json payload = json::parse(reply.payload_json);
  if (options.json) {
    std::cout << dump_json(payload) << "\n";
  } else {
    std::cout << "agent " << agent_id << " reset: " << payload.at("episodes").dump() << "\n";
  }
}

/// Prints one augurd's stats reply, counters indented by `indent`.
void print_stats(const json& payload, const std::string& indent) {
  for (const auto& [key, value] : payload.items()) {
    if (key == "rejected" || key == "shard") continue;
    // Wide enough for the longest key, observations_other_shards, and a space.
    std::cout << indent << std::left << std::setw(27) << key << value.dump() << "\n";
  }
  std::cout << indent << "rejected input:\n";
  for (const auto& [key, value] : payload.at("rejected").items()) {
    std::cout << indent << "  " << std::left << std::setw(25) << key << value.dump() << "\n";
  }
}

void run_stats(const OnlineOptions& options) {
  // Every shard answers stats (docs/protocol.md, "Sharding"); an unsharded augurd once.
  dds::Participant participant(options.domain, options.dds_config);
  dds::ControlClient client(participant);
  client.wait_for_daemon(options.timeout());
  const std::optional<dds::ControlResult> reply =
      dds::stats_of_every_shard(client, options.timeout());
  if (!reply.has_value()) {
    std::cerr << "augur: no reply from augurd on domain " << options.domain << " within "
              << options.timeout_s << " s (is augurd running?)\n";
    exit_with(kExitFailure);
  }
  fail_on_error(*reply, options);
  const json payload = json::parse(reply->payload_json);
  if (options.json) {
    std::cout << dump_json(payload) << "\n";
  } else if (!payload.contains("shards")) {
    print_stats(payload, "");
  } else {
    // Shards: each one's counters, and the shards that did not answer (down, or not started).
    const auto count = payload.at("shard_count").get<std::uint32_t>();
    for (const json& shard : payload.at("shards")) {
      std::cout << "shard " << shard.at("shard").at("index") << "/" << count << "\n";
      print_stats(shard, "  ");
    }
    for (const json& index : payload.at("missing_shards")) {
      std::cout << "shard " << index << "/" << count << ": no reply within " << options.timeout_s
                << " s (is that augurd instance running?)\n";
    }
    if (payload.at("shard_counts_disagree").get<bool>()) {
      std::cout << "augurd instances on domain " << options.domain
                << " disagree on the number of shards (check every instance's --shard K/N)\n";
    }
  }
  if (payload.contains("shards") &&
      (!payload.at("missing_shards").empty() || payload.at("shard_counts_disagree").get<bool>())) {
    exit_with(kExitFailure);
  }
}

}  // namespace

void register_online_commands(CLI::App& app) {
  {
    auto options = std::make_shared<OnlineOptions>();
    CLI::App* command = app.add_subcommand(
        "models",
        "List augurd's model catalogue, with load errors.\n"
        "  augur models --domain 0\n"
        "  augur models --json   # "
        "{\"models\":[{\"name\",\"version\",\"source\",\"kind\",\"status\",\"error\"},...]}");
    add_online_options(*command, *options);
    command->callback([options] { run_models(*options); });
  }
  {
    auto options = std::make_shared<OnlineOptions>();
    auto agent = std::make_shared<std::uint64_t>(0);
    CLI::App* command = app.add_subcommand(
        "query",
        "Print an agent's latest BehaviorEstimate.\n"
        "  augur query 7 --json\n"
        "Exit codes: 0 ok, 1 no reply, 2 unknown agent, 3 no estimate in this episode yet.");
    command->add_option("agent", *agent, "agent id")->required();
    add_online_options(*command, *options);
    command->callback([options, agent] { run_query(*options, *agent); });
  }
  {
    auto options = std::make_shared<OnlineOptions>();
    CLI::App* command =
        app.add_subcommand("agents",
                           "List the agents augurd tracks, in ascending id order (all of them: "
                           "augurd answers\nlist_agents in pages of 64 KiB, and this asks for "
                           "every page).\n  augur agents --json   # "
                           "{\"agents\":[{\"agent_id\",\"encoders\":[{\"encoder\",\"episode\","
                           "\"t\",\"most_likely\"}]},...]}");
    add_online_options(*command, *options);
    command->callback([options] { run_agents(*options); });
  }
  {
    auto options = std::make_shared<OnlineOptions>();
    auto agent = std::make_shared<std::uint64_t>(0);
    CLI::App* command =
        app.add_subcommand("reset",
                           "Restart an agent's recognisers (a new episode).\n  augur reset 7\n"
                           "Exit codes: 0 ok, 1 no reply, 2 unknown agent.");
    command->add_option("agent", *agent, "agent id")->required();
    add_online_options(*command, *options);
    command->callback([options, agent] { run_reset(*options, *agent); });
  }
  {
    auto options = std::make_shared<OnlineOptions>();
    CLI::App* command = app.add_subcommand(
        "stats",
        "Print augurd's counters: agents, rates, rejected input by reason; with several\n"
        "augurd instances sharing the agents (--shard K/N), each shard's, and the shards that\n"
        "did not answer (exit code 1).\n  augur stats --json");
    add_online_options(*command, *options);
    command->callback([options] { run_stats(*options); });
  }
  register_watch_command(app);
  register_detections_command(app);
  register_recording_commands(app);
}

}  // namespace augur::cli
