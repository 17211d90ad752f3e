// online_watch.cpp: `augur watch`: a live view of several agents (likelihoods, detections and the
// simulator's truth), redrawn in place with ANSI.
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "augur/core/error.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/topics.hpp"
#include "online_common.hpp"
#include "watch_view.hpp"

namespace augur::cli {
namespace {

using nlohmann::json;

struct WatchOptions {
  OnlineOptions online;
  std::optional<std::uint64_t> agent;
  std::size_t count = 0;  // 0 = no limit
  double duration_s = 0;  // 0 = no limit
  std::size_t shown_agents = 4;
  std::string estimates = "single";  // "single": rt/augur/likelihoods; "array": likelihood_arrays
};

/// Takes every sample available on `reader` and hands each valid one to `use`.
template <class T, class Use>
void take_each(dds_entity_t reader, Use&& use) {
  constexpr int kBatch = 64;
  while (true) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int taken = dds_take(reader, samples, infos, kBatch, kBatch);
    if (taken <= 0) return;
    for (int i = 0; i < taken; ++i) {
      if (infos[i].valid_data) use(*static_cast<const T*>(samples[i]));
    }
    dds_return_loan(reader, samples, taken);
    if (taken < kBatch) return;
  }
}

void attach(dds_entity_t waitset, dds_entity_t reader) {
  const dds_entity_t available =
      dds::check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
  dds::check_status(dds_waitset_attach(waitset, available, 0), "dds_waitset_attach");
}

void run_watch(const WatchOptions& options) {
  dds::Participant participant(options.online.domain, options.online.dds_config);
  const bool live_view = !options.online.json;
  const dds_entity_t waitset =
      dds::check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  // One of the two forms augurd publishes estimates in (its "estimate_topics"): the same
  // estimates either way, one per sample or one array per worker per input message.
  const bool arrays = options.estimates == "array";
  const dds_entity_t estimates =
      arrays ? make_reader(participant, &augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                           dds::kLikelihoodArraysTopic, dds::lossless_reader_qos())
             : make_reader(participant, &augur_msgs_msg_dds__BehaviorEstimate__desc,
                           dds::kLikelihoodsTopic, dds::lossless_reader_qos());
  attach(waitset, estimates);
  // The live view also shows detections and, from augur-sim, the truth; --json prints estimates
  // only, as it always has (`augur detections --json` prints the detections).
  dds_entity_t detections = 0;
  dds_entity_t ground_truth = 0;
  dds_entity_t truth_segments = 0;
  if (live_view) {
    // Each is optional: a DDS Security profile that does not grant a topic leaves that part of
    // the view empty instead of stopping the watch.
    const auto optional_reader = [&](const dds_topic_descriptor_t* descriptor, const char* topic,
                                     const dds::Qos& qos) -> dds_entity_t {
      try {
        const dds_entity_t reader = make_reader(participant, descriptor, topic, qos);
        attach(waitset, reader);
        return reader;
      } catch (const augur::Error& e) {
        std::cerr << "augur watch: not reading " << topic << ": " << e.what() << "\n";
        return 0;
      }
    };
    detections = optional_reader(&augur_msgs_msg_dds__BehaviorDetection__desc,
                                 dds::kDetectionsTopic, dds::lossless_reader_qos());
    // The QoS augur-sim writes ground truth with: reliable keep-last, so a slow view loses old
    // frames and never stalls the simulation.
    ground_truth = optional_reader(&augur_msgs_msg_dds__GroundTruth__desc, dds::kGroundTruthTopic,
                                   dds::sensor_writer_qos());
    truth_segments = optional_reader(&augur_msgs_msg_dds__TruthSegment__desc, dds::kTruthTopic,
                                     dds::lossless_reader_qos());
  }

  WatchView view(options.shown_agents);
  const auto wanted = [&](std::uint64_t agent_id) {
    return !options.agent.has_value() || agent_id == *options.agent;
  };
  const auto start = std::chrono::steady_clock::now();
  auto next_draw = start;
  std::size_t received = 0;
  if (live_view) std::cout << "\x1b[?25l";  // hide the cursor while redrawing
  install_stop_handlers();                  // the loop ends and the terminal (cursor) is restored
  while (!stop_requested()) {
    const auto now = std::chrono::steady_clock::now();
    if (options.duration_s > 0 && now - start >= std::chrono::duration<double>(options.duration_s))
      break;
    if (options.count > 0 && received >= options.count) break;
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(100));
    const auto use_estimate = [&](const dds::BehaviorEstimate& estimate) {
      if (!wanted(estimate.agent_id)) return;
      if (options.count > 0 && received >= options.count) return;
      ++received;
      if (options.online.json) {
        std::cout << dump_json(dds::to_json(estimate)) << "\n" << std::flush;
      } else {
        view.add_estimate(dds::to_json(estimate));
      }
    };
    if (arrays) {
      take_each<dds::BehaviorEstimateArray>(
          estimates, [&](const dds::BehaviorEstimateArray& array) {
            for (std::uint32_t i = 0; i < array.estimates._length; ++i) {
              use_estimate(array.estimates._buffer[i]);
            }
          });
    } else {
      take_each<dds::BehaviorEstimate>(estimates, use_estimate);
    }
    if (live_view && detections != 0) {
      take_each<dds::BehaviorDetection>(detections, [&](const dds::BehaviorDetection& detection) {
        if (wanted(detection.agent_id)) view.add_detection(dds::to_json(detection));
      });
    }
    if (live_view && ground_truth != 0) {
      take_each<dds::GroundTruth>(ground_truth, [&](const dds::GroundTruth& truth) {
        if (wanted(truth.agent_id)) {
          view.add_ground_truth(truth.agent_id, truth.behavior != nullptr ? truth.behavior : "");
        }
      });
    }
    if (live_view && truth_segments != 0) {
      take_each<dds::TruthSegment>(truth_segments, [&](const dds::TruthSegment& segment) {
        if (wanted(segment.track_id)) view.add_truth_segment(dds::to_json(segment));
      });
    }
    if (live_view && std::chrono::steady_clock::now() >= next_draw) {
      std::cout << "\x1b[H\x1b[2J" << view.render(options.online.domain) << std::flush;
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
      "Live view of several agents, redrawn in place: per agent, a bar for each model's L and\n"
      "posterior, its detections under way (rt/augur/detections) and, when augur-sim publishes\n"
      "it, the truth. With --json, one BehaviorEstimate per line instead (from either\n"
      "estimate topic: --estimates array reads the arrays, one line per estimate in them).\n"
      "  augur watch --domain 0 --agents 6\n"
      "  augur watch --agent 7\n"
      "  augur watch --json --count 10");
  command->add_option("--agent", options->agent, "show only this agent");
  command
      ->add_option("--agents", options->shown_agents,
                   "show at most this many agents, the most recently updated (default 4)")
      ->check(CLI::PositiveNumber);
  command->add_option("--count", options->count, "exit after this many estimates");
  command
      ->add_option("--estimates", options->estimates,
                   "single (default): read rt/augur/likelihoods; array: read "
                   "rt/augur/likelihood_arrays, for an augurd run with \"estimate_topics\": "
                   "\"array\"")
      ->check(CLI::IsMember({"single", "array"}));
  command->add_option("--duration", options->duration_s, "exit after this many seconds");
  add_online_options(*command, options->online);
  command->callback([options] { run_watch(*options); });
}

}  // namespace augur::cli
