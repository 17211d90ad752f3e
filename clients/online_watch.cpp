// online_watch.cpp: `augur watch`: a live view of the likelihoods, redrawn in place with ANSI.
#include <csignal>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "augur/core/json_numbers.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/topics.hpp"
#include "online_common.hpp"

namespace augur::cli {
namespace {

using nlohmann::json;

/// Set by SIGINT/SIGTERM so the loop ends and the terminal (cursor) is restored.
volatile std::sig_atomic_t g_stop_requested = 0;
extern "C" void request_stop(int) { g_stop_requested = 1; }

struct WatchOptions {
  OnlineOptions online;
  std::optional<std::uint64_t> agent;
  std::size_t count = 0;   // 0 = no limit
  double duration_s = 0;   // 0 = no limit
};

std::string render(const std::map<std::pair<std::uint64_t, std::string>, json>& latest,
                   std::uint32_t domain) {
  std::ostringstream out;
  out << "augur watch  domain " << domain << "  " << latest.size()
      << " agent/encoder pairs   (Ctrl-C to quit)\n\n";
  for (const auto& [key, estimate] : latest) {
    const std::string best = estimate.at("most_likely").get<std::string>();
    out << "agent " << key.first << "  episode " << estimate.at("episode") << "  t "
        << estimate.at("t") << "  symbol " << estimate.at("symbol") << "  most likely: "
        << (best.empty() ? "(none fits)" : best) << "\n";
    out << "  " << std::left << std::setw(16) << "model" << std::setw(24) << "L (non-exclusive)"
        << std::setw(24) << "posterior" << "done\n";
    for (const auto& score : estimate.at("scores")) {
      const double likelihood = score.at("likelihood").is_null() ? 0.0 : score.at("likelihood").get<double>();
      const double posterior = score.at("posterior").is_null() ? 0.0 : score.at("posterior").get<double>();
      const double fraction = score.at("fraction").is_null() ? 0.0 : score.at("fraction").get<double>();
      std::ostringstream numbers;
      numbers << std::fixed << std::setprecision(2);
      out << (score.at("occurring").get<bool>() ? "* " : "  ") << std::left << std::setw(16)
          << score.at("model").get<std::string>().substr(0, 15) << bar(likelihood, 16) << " "
          << std::fixed << std::setprecision(2) << std::setw(6) << likelihood << bar(posterior, 16)
          << " " << std::setw(6) << posterior << std::setprecision(0) << std::setw(4)
          << fraction * 100 << "%\n";
    }
    out << "\n";
  }
  return out.str();
}

void run_watch(const WatchOptions& options) {
  dds::Participant participant(options.online.domain, options.online.dds_config);
  const dds_entity_t reader = make_reader(participant, &augur_msgs_msg_dds__BehaviorEstimate__desc,
                                          dds::kLikelihoodsTopic, dds::lossless_reader_qos());
  const dds_entity_t waitset = dds::check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  const dds_entity_t available = dds::check(dds_create_readcondition(reader, DDS_ANY_STATE),
                                            "dds_create_readcondition");
  dds::check_status(dds_waitset_attach(waitset, available, 0), "dds_waitset_attach");

  std::map<std::pair<std::uint64_t, std::string>, json> latest;
  const auto start = std::chrono::steady_clock::now();
  auto next_draw = start;
  std::size_t received = 0;
  const bool live_view = !options.online.json;
  if (live_view) std::cout << "\x1b[?25l";  // hide the cursor while redrawing
  std::signal(SIGINT, request_stop);
  std::signal(SIGTERM, request_stop);
  while (g_stop_requested == 0) {
    const auto now = std::chrono::steady_clock::now();
    if (options.duration_s > 0 && now - start >= std::chrono::duration<double>(options.duration_s)) break;
    if (options.count > 0 && received >= options.count) break;
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(100));
    constexpr int kBatch = 64;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int taken = dds_take(reader, samples, infos, kBatch, kBatch);
    for (int i = 0; i < taken; ++i) {
      if (!infos[i].valid_data) continue;
      const auto& estimate = *static_cast<const dds::BehaviorEstimate*>(samples[i]);
      if (options.agent.has_value() && estimate.agent_id != *options.agent) continue;
      if (options.count > 0 && received >= options.count) continue;
      ++received;
      json view = dds::to_json(estimate);
      if (options.online.json) {
        std::cout << dump_json(view) << "\n" << std::flush;
      } else {
        latest[{estimate.agent_id, estimate.encoder != nullptr ? estimate.encoder : ""}] = std::move(view);
      }
    }
    if (taken > 0) dds_return_loan(reader, samples, taken);
    if (live_view && std::chrono::steady_clock::now() >= next_draw) {
      std::cout << "\x1b[H\x1b[2J" << render(latest, options.online.domain) << std::flush;
      next_draw = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
    }
  }
  if (live_view) std::cout << "\x1b[?25h" << std::flush;
}

}  // namespace

void register_watch_command(CLI::App& app) {
  auto options = std::make_shared<WatchOptions>();
  CLI::App* command = app.add_subcommand(
      "watch",
      "Live view of every agent's likelihoods: a bar for each model's L and posterior,\n"
      "redrawn in place. With --json, one BehaviorEstimate per line instead.\n"
      "  augur watch --domain 0 --agent 7\n"
      "  augur watch --json --count 10");
  command->add_option("--agent", options->agent, "show only this agent");
  command->add_option("--count", options->count, "exit after this many estimates");
  command->add_option("--duration", options->duration_s, "exit after this many seconds");
  add_online_options(*command, options->online);
  command->callback([options] { run_watch(*options); });
}

}  // namespace augur::cli
