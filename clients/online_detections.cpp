// online_detections.cpp: `augur detections`: the rt/augur/detections stream, a line per update.
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "augur/core/json_numbers.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/topics.hpp"
#include "online_common.hpp"

namespace augur::cli {
namespace {

struct DetectionsOptions {
  OnlineOptions online;
  std::optional<std::uint64_t> agent;
  std::size_t count = 0;  // 0 = no limit
  double duration_s = 0;  // 0 = no limit
};

double seconds(const dds::Time& time) {
  return time.sec + time.nanosec * 1e-9;
}

/// One readable line: time, agent, behavior, state, start–end, t, L, posterior, confidence.
std::string describe(const dds::BehaviorDetection& detection) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << seconds(detection.header.stamp) << "  agent "
      << detection.agent_id << "  " << std::left << std::setw(14)
      << (detection.behavior != nullptr ? detection.behavior : "") << " " << std::setw(10)
      << (detection.state != nullptr ? detection.state : "") << " " << seconds(detection.start)
      << "–" << seconds(detection.end) << " s  t " << detection.t << std::setprecision(2) << "  L "
      << detection.likelihood << "  posterior " << detection.posterior << "  confidence "
      << detection.confidence;
  return out.str();
}

void run_detections(const DetectionsOptions& options) {
  dds::Participant participant(options.online.domain, options.online.dds_config);
  const dds_entity_t reader = make_reader(participant, &augur_msgs_msg_dds__BehaviorDetection__desc,
                                          dds::kDetectionsTopic, dds::lossless_reader_qos());
  const dds_entity_t waitset =
      dds::check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  const dds_entity_t available =
      dds::check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
  dds::check_status(dds_waitset_attach(waitset, available, 0), "dds_waitset_attach");

  const auto start = std::chrono::steady_clock::now();
  std::size_t printed = 0;
  install_stop_handlers();
  while (!stop_requested()) {
    if (options.duration_s > 0 && std::chrono::steady_clock::now() - start >=
                                      std::chrono::duration<double>(options.duration_s)) {
      break;
    }
    if (options.count > 0 && printed >= options.count) break;
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(100));
    constexpr int kBatch = 64;
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int taken = dds_take(reader, samples, infos, kBatch, kBatch);
    for (int i = 0; i < taken; ++i) {
      if (!infos[i].valid_data) continue;
      const auto& detection = *static_cast<const dds::BehaviorDetection*>(samples[i]);
      if (options.agent.has_value() && detection.agent_id != *options.agent) continue;
      if (options.count > 0 && printed >= options.count) continue;
      ++printed;
      if (options.online.json) {
        std::cout << dump_json(dds::to_json(detection)) << "\n";
      } else {
        std::cout << describe(detection) << "\n";
      }
    }
    if (taken > 0) dds_return_loan(reader, samples, taken);
    std::cout << std::flush;
  }
}

}  // namespace

void register_detections_command(CLI::App& app) {
  auto options = std::make_shared<DetectionsOptions>();
  CLI::App* command = app.add_subcommand(
      "detections",
      "Print the behavior instances augurd detects (rt/augur/detections) as they change: a line\n"
      "per update (time, agent, behavior, state, start-end, t, L, posterior, confidence), or one\n"
      "BehaviorDetection JSON object per line with --json.\n"
      "  augur detections --domain 0 --agent 7\n"
      "  augur detections --json --duration 60 > detections.jsonl");
  command->add_option("--agent", options->agent, "print only this agent's detections");
  command->add_option("--count", options->count, "exit after this many detections");
  command->add_option("--duration", options->duration_s, "exit after this many seconds");
  add_online_options(*command, options->online);
  command->callback([options] { run_detections(*options); });
}

}  // namespace augur::cli
