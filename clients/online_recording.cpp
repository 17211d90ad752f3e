// online_recording.cpp: `augur record`, `augur replay` and `augur publish-tracks` (JSON Lines files).
//
// File format: one JSON object per line,
//   {"topic": "tracks", "time_ns": 1234, "sample": {...}}
// where topic is tracks, observations, likelihoods, models or status (the rt/augur/<topic> name),
// time_ns is nanoseconds since the recording began, and sample is the message as the --json
// output of the other commands writes it. publish-tracks also accepts bare TrackArray objects
// ({"header": ..., "tracks": [...]}), timed by their header stamps.
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "augur/core/json_numbers.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/topics.hpp"
#include "online_common.hpp"

namespace augur::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

[[noreturn]] void exit_with(int code) { throw CLI::RuntimeError(code); }

struct RecordOptions {
  OnlineOptions online;
  std::string output;
  double duration_s = 0;
  std::size_t count = 0;
};

struct ReplayOptions {
  OnlineOptions online;
  std::string input;
  double rate = 1.0;          // 0 = as fast as possible
  double wait_s = 2.0;        // for subscribers to match before sending
  std::uint32_t subscribers = 1;  // how many to wait for
};

/// Reads everything available on `reader` and appends it to `out`; returns how many samples.
template <class T>
std::size_t drain(dds_entity_t reader, const char* topic, Clock::time_point start, std::ostream& out,
                  std::size_t budget) {
  std::size_t written = 0;
  constexpr int kBatch = 64;
  while (budget == 0 || written < budget) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader, samples, infos, kBatch, kBatch);
    if (count <= 0) break;
    const auto time_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
    for (int i = 0; i < count; ++i) {
      if (!infos[i].valid_data || (budget != 0 && written >= budget)) continue;
      json line = {{"topic", topic}, {"time_ns", time_ns},
                   {"sample", dds::to_json(*static_cast<const T*>(samples[i]))}};
      out << dump_json(line) << "\n";
      ++written;
    }
    dds_return_loan(reader, samples, count);
    if (count < kBatch) break;
  }
  return written;
}

void run_record(const RecordOptions& options) {
  std::ofstream out(options.output);
  if (!out) {
    std::cerr << "augur record: cannot write " << options.output << "\n";
    exit_with(kExitFailure);
  }
  dds::Participant participant(options.online.domain, options.online.dds_config);
  const dds::Qos input = dds::input_stream_qos();
  const dds::Qos lossless = dds::lossless_reader_qos();
  const dds::Qos latest = dds::latest_state_qos();
  const dds_entity_t tracks =
      make_reader(participant, &augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic, input);
  const dds_entity_t observations = make_reader(
      participant, &augur_msgs_msg_dds__ObservationArray__desc, dds::kObservationsTopic, input);
  const dds_entity_t likelihoods = make_reader(
      participant, &augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic, lossless);
  const dds_entity_t models =
      make_reader(participant, &augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic, latest);
  const dds_entity_t status =
      make_reader(participant, &augur_msgs_msg_dds__DaemonStatus__desc, dds::kStatusTopic, latest);
  const dds_entity_t waitset = dds::check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  for (dds_entity_t reader : {tracks, observations, likelihoods, models, status}) {
    const dds_entity_t condition =
        dds::check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
    dds::check_status(dds_waitset_attach(waitset, condition, 0), "dds_waitset_attach");
  }
  const auto start = Clock::now();
  std::size_t total = 0;
  while (true) {
    if (options.duration_s > 0 && Clock::now() - start >= std::chrono::duration<double>(options.duration_s)) break;
    if (options.count > 0 && total >= options.count) break;
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(100));
    const std::size_t budget = options.count > 0 ? options.count - total : 0;
    total += drain<dds::TrackArray>(tracks, "tracks", start, out, budget);
    total += drain<dds::ObservationArray>(observations, "observations", start, out, options.count > 0 ? options.count - total : 0);
    total += drain<dds::BehaviorEstimate>(likelihoods, "likelihoods", start, out, options.count > 0 ? options.count - total : 0);
    total += drain<dds::ModelCatalog>(models, "models", start, out, options.count > 0 ? options.count - total : 0);
    total += drain<dds::DaemonStatus>(status, "status", start, out, options.count > 0 ? options.count - total : 0);
    out.flush();
  }
  if (!options.online.json) std::cerr << "augur record: " << total << " samples to " << options.output << "\n";
}

/// Waits up to `wait_s` until `writer` has `subscribers` matched readers, then a little
/// longer: discovery is not symmetric, and a reader that the writer has matched may not yet
/// have matched the writer, so it would drop the first samples.
void wait_for_reader(dds_entity_t writer, double wait_s, std::uint32_t subscribers) {
  constexpr auto kReaderSideDiscovery = std::chrono::milliseconds(500);
  const auto deadline = Clock::now() + std::chrono::duration<double>(wait_s);
  while (Clock::now() < deadline) {
    dds_publication_matched_status_t status{};
    dds_get_publication_matched_status(writer, &status);
    if (status.current_count >= subscribers) {
      std::this_thread::sleep_for(kReaderSideDiscovery);
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

/// Writers for the topics a recording can replay, created on first use.
class ReplayWriters {
 public:
  /// Each writer, when created, waits up to `wait_s` for a subscriber so its first samples
  /// are not lost to discovery.
  ReplayWriters(const dds::Participant& participant, double wait_s, std::uint32_t subscribers)
      : participant_(participant), wait_s_(wait_s), subscribers_(subscribers) {}

  dds_entity_t writer(const std::string& topic) {
    auto& slot = writers_[topic];
    if (slot != 0) return slot;
    if (topic == "tracks") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic, dds::input_stream_qos());
    } else if (topic == "observations") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__ObservationArray__desc, dds::kObservationsTopic,
                         dds::input_stream_qos());
    } else if (topic == "likelihoods") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__BehaviorEstimate__desc, dds::kLikelihoodsTopic,
                         dds::estimate_writer_qos());
    } else if (topic == "models") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic,
                         dds::latest_state_qos());
    }
    if (slot != 0) wait_for_reader(slot, wait_s_, subscribers_);
    return slot;
  }

 private:
  const dds::Participant& participant_;
  double wait_s_;
  std::uint32_t subscribers_;
  std::map<std::string, dds_entity_t> writers_;
};

template <class T>
bool publish_json(dds_entity_t writer, const json& sample, const dds_topic_descriptor_t* descriptor) {
  dds::OwnedSample<T> owned(descriptor);
  dds::from_json(sample, owned);
  const dds_return_t result = dds_write(writer, &owned.get());
  if (result < 0) std::cerr << "augur: dds_write failed: " << dds_strretcode(result) << "\n";
  return result >= 0;
}

/// Publishes the lines of a recording. `only_tracks` skips every other topic and accepts bare
/// TrackArray lines.
void replay(const ReplayOptions& options, bool only_tracks) {
  std::ifstream in(options.input);
  if (!in) {
    std::cerr << "augur: cannot read " << options.input << "\n";
    exit_with(kExitFailure);
  }
  dds::Participant participant(options.online.domain, options.online.dds_config);
  ReplayWriters writers(participant, options.wait_s, options.subscribers);
  const auto start = Clock::now();
  std::optional<double> first_time_s;
  std::size_t published = 0;
  std::size_t line_number = 0;
  std::string text;
  while (std::getline(in, text)) {
    ++line_number;
    if (text.empty()) continue;
    json line;
    try {
      line = json::parse(text);
    } catch (const json::parse_error&) {
      std::cerr << "augur: " << options.input << ": line " << line_number << ": not JSON\n";
      exit_with(kExitFailure);
    }
    std::string topic;
    json sample;
    double time_s = 0;
    if (line.contains("topic")) {
      topic = line.at("topic").get<std::string>();
      sample = line.at("sample");
      time_s = line.value("time_ns", 0.0) * 1e-9;
    } else {
      topic = "tracks";  // a bare TrackArray, timed by its stamp
      sample = line;
      const json& stamp = line.at("header").at("stamp");
      time_s = stamp.at("sec").get<double>() + stamp.at("nanosec").get<double>() * 1e-9;
    }
    if (only_tracks && topic != "tracks") continue;
    const dds_entity_t writer = writers.writer(topic);
    if (writer == 0) continue;  // status is recorded but never replayed
    if (!first_time_s.has_value()) first_time_s = time_s;
    if (options.rate > 0) {
      const double due = (time_s - *first_time_s) / options.rate;
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>(due)));
    }
    bool ok = false;
    if (topic == "tracks") ok = publish_json<dds::TrackArray>(writer, sample, &augur_msgs_msg_dds__TrackArray__desc);
    if (topic == "observations") ok = publish_json<dds::ObservationArray>(writer, sample, &augur_msgs_msg_dds__ObservationArray__desc);
    if (topic == "likelihoods") ok = publish_json<dds::BehaviorEstimate>(writer, sample, &augur_msgs_msg_dds__BehaviorEstimate__desc);
    if (topic == "models") ok = publish_json<dds::ModelCatalog>(writer, sample, &augur_msgs_msg_dds__ModelCatalog__desc);
    if (ok) ++published;
  }
  // Let reliable delivery finish before the participant goes away.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  if (options.online.json) {
    std::cout << dump_json({{"published", published}}) << "\n";
  } else {
    std::cerr << "augur: published " << published << " samples\n";
  }
}

}  // namespace

void register_recording_commands(CLI::App& app) {
  {
    auto options = std::make_shared<RecordOptions>();
    CLI::App* command = app.add_subcommand(
        "record",
        "Record the rt/augur/* topics (tracks, observations, likelihoods, models, status) to JSON Lines.\n"
        "  augur record -o session.jsonl --duration 60");
    command->add_option("-o,--output", options->output, "output file (.jsonl)")->required();
    command->add_option("--duration", options->duration_s, "stop after this many seconds");
    command->add_option("--count", options->count, "stop after this many samples");
    add_online_options(*command, options->online);
    command->callback([options] { run_record(*options); });
  }
  {
    auto options = std::make_shared<ReplayOptions>();
    CLI::App* command = app.add_subcommand(
        "replay",
        "Publish a recording again (tracks, observations, likelihoods, models; status is skipped).\n"
        "  augur replay session.jsonl --rate 2");
    command->add_option("input", options->input, "a file written by augur record")->required();
    command->add_option("--rate", options->rate, "speed-up factor; 0 = as fast as possible (default 1)");
    command->add_option("--wait", options->wait_s, "seconds to wait for subscribers of each topic (default 2)");
    command->add_option("--subscribers", options->subscribers, "subscribers to wait for (default 1)");
    add_online_options(*command, options->online);
    command->callback([options] { replay(*options, false); });
  }
  {
    auto options = std::make_shared<ReplayOptions>();
    CLI::App* command = app.add_subcommand(
        "publish-tracks",
        "Feed recorded tracks to augurd on rt/augur/tracks: lines of augur record, or bare\n"
        "TrackArray objects {\"header\":{\"stamp\":{\"sec\",\"nanosec\"},\"frame_id\"},\"tracks\":[{\"agent_id\",\"x\",\"y\",\"vx\",\"vy\"}]}.\n"
        "  augur publish-tracks tracks.jsonl --rate 0");
    command->add_option("input", options->input, "JSON Lines file of tracks")->required();
    command->add_option("--rate", options->rate, "speed-up factor; 0 = as fast as possible (default 1)");
    command->add_option("--wait", options->wait_s, "seconds to wait for augurd to match first (default 2)");
    command->add_option("--subscribers", options->subscribers,
                        "subscribers to wait for, e.g. 2 for augurd and a recorder (default 1)");
    add_online_options(*command, options->online);
    command->callback([options] { replay(*options, true); });
  }
}

}  // namespace augur::cli
