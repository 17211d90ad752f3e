// online_recording.cpp: `augur record`, `augur replay` and `augur publish-tracks` (JSON Lines
// files).
//
// File format: one JSON object per line,
//   {"topic": "tracks", "time_ns": 1234, "sample": {...}}
// where topic is tracks, observations, likelihoods, likelihood_arrays, detections, truth, models
// or status (the rt/augur/<topic> name), time_ns is nanoseconds since the recording began, and
// sample is the message as the --json output of the other commands writes it (a
// likelihood_arrays sample: {"header", "estimates": [each as a likelihoods sample]}). Recordings
// made before likelihood_arrays lines existed replay as before. publish-tracks also accepts
// bare TrackArray objects ({"header": ..., "tracks": [...]}), timed by their header stamps, and
// with --format the pedestrian-annotation layouts of track_files.hpp.
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "augur/core/json_numbers.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/topics.hpp"
#include "online_common.hpp"
#include "recording_lines.hpp"
#include "track_files.hpp"

namespace augur::cli {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

struct RecordOptions {
  OnlineOptions online;
  std::string output;
  double duration_s = 0;
  std::size_t count = 0;
};

struct ReplayOptions {
  OnlineOptions online;
  std::string input;
  double rate = 1.0;              // 0 = as fast as possible
  double wait_s = 2.0;            // for subscribers to match before sending
  std::uint32_t subscribers = 1;  // how many to wait for
};

/// Reads everything available on `reader` and appends it to `out`; returns how many samples.
template <class T>
std::size_t drain(dds_entity_t reader, const char* topic, Clock::time_point start,
                  std::ostream& out, std::size_t budget) {
  std::size_t written = 0;
  constexpr int kBatch = 64;
  while (budget == 0 || written < budget) {
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    const int count = dds_take(reader, samples, infos, kBatch, kBatch);
    if (count <= 0) break;
    const auto time_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - start).count();
    for (int i = 0; i < count; ++i) {
      if (!infos[i].valid_data || (budget != 0 && written >= budget)) continue;
      json line = {{"topic", topic},
                   {"time_ns", time_ns},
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
  // augurd's other form of the same estimates ("estimate_topics": "array" or "both").
  const dds_entity_t likelihood_arrays =
      make_reader(participant, &augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                  dds::kLikelihoodArraysTopic, lossless);
  const dds_entity_t detections = make_reader(
      participant, &augur_msgs_msg_dds__BehaviorDetection__desc, dds::kDetectionsTopic, lossless);
  const dds_entity_t truth =
      make_reader(participant, &augur_msgs_msg_dds__TruthSegment__desc, dds::kTruthTopic, lossless);
  const dds_entity_t models =
      make_reader(participant, &augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic, latest);
  const dds_entity_t status =
      make_reader(participant, &augur_msgs_msg_dds__DaemonStatus__desc, dds::kStatusTopic, latest);
  const dds_entity_t waitset =
      dds::check(dds_create_waitset(participant.handle()), "dds_create_waitset");
  for (dds_entity_t reader :
       {tracks, observations, likelihoods, likelihood_arrays, detections, truth, models, status}) {
    const dds_entity_t condition =
        dds::check(dds_create_readcondition(reader, DDS_ANY_STATE), "dds_create_readcondition");
    dds::check_status(dds_waitset_attach(waitset, condition, 0), "dds_waitset_attach");
  }
  const auto start = Clock::now();
  std::size_t total = 0;
  install_stop_handlers();  // Ctrl-C or SIGTERM ends the recording after whole lines
  while (!stop_requested()) {
    if (options.duration_s > 0 &&
        Clock::now() - start >= std::chrono::duration<double>(options.duration_s))
      break;
    if (options.count > 0 && total >= options.count) break;
    dds_waitset_wait(waitset, nullptr, 0, DDS_MSECS(100));
    const auto budget = [&] { return options.count > 0 ? options.count - total : 0; };
    total += drain<dds::TrackArray>(tracks, "tracks", start, out, budget());
    total += drain<dds::ObservationArray>(observations, "observations", start, out, budget());
    total += drain<dds::BehaviorEstimate>(likelihoods, "likelihoods", start, out, budget());
    total += drain<dds::BehaviorEstimateArray>(likelihood_arrays, "likelihood_arrays", start, out,
                                               budget());
    total += drain<dds::BehaviorDetection>(detections, "detections", start, out, budget());
    total += drain<dds::TruthSegment>(truth, "truth", start, out, budget());
    total += drain<dds::ModelCatalog>(models, "models", start, out, budget());
    total += drain<dds::DaemonStatus>(status, "status", start, out, budget());
    out.flush();
  }
  if (!options.online.json)
    std::cerr << "augur record: " << total << " samples to " << options.output << "\n";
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
      slot = make_writer(participant_, &augur_msgs_msg_dds__TrackArray__desc, dds::kTracksTopic,
                         dds::input_stream_qos());
    } else if (topic == "observations") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__ObservationArray__desc,
                         dds::kObservationsTopic, dds::input_stream_qos());
    } else if (topic == "likelihoods") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__BehaviorEstimate__desc,
                         dds::kLikelihoodsTopic, dds::estimate_writer_qos());
    } else if (topic == "likelihood_arrays") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__BehaviorEstimateArray__desc,
                         dds::kLikelihoodArraysTopic, dds::estimate_array_writer_qos());
    } else if (topic == "detections") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__BehaviorDetection__desc,
                         dds::kDetectionsTopic, dds::event_writer_qos());
    } else if (topic == "truth") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__TruthSegment__desc, dds::kTruthTopic,
                         dds::event_writer_qos());
    } else if (topic == "models") {
      slot = make_writer(participant_, &augur_msgs_msg_dds__ModelCatalog__desc, dds::kModelsTopic,
                         dds::latest_state_qos());
    }
    if (slot != 0) dds::wait_for_readers(slot, wait_s_, subscribers_);
    return slot;
  }

 private:
  const dds::Participant& participant_;
  double wait_s_;
  std::uint32_t subscribers_;
  std::map<std::string, dds_entity_t> writers_;
};

template <class T>
bool publish_json(dds_entity_t writer, const json& sample,
                  const dds_topic_descriptor_t* descriptor) {
  dds::OwnedSample<T> owned(descriptor);
  dds::from_json(sample, owned);
  const dds_return_t result = dds_write(writer, &owned.get());
  if (result < 0) std::cerr << "augur: dds_write failed: " << dds_strretcode(result) << "\n";
  return result >= 0;
}

/// Publishes one recorded sample of `topic` (a topic ReplayWriters has a writer for).
bool publish_recorded(dds_entity_t writer, const std::string& topic, const json& sample) {
  if (topic == "tracks") {
    return publish_json<dds::TrackArray>(writer, sample, &augur_msgs_msg_dds__TrackArray__desc);
  } else if (topic == "observations") {
    return publish_json<dds::ObservationArray>(writer, sample,
                                               &augur_msgs_msg_dds__ObservationArray__desc);
  } else if (topic == "likelihoods") {
    return publish_json<dds::BehaviorEstimate>(writer, sample,
                                               &augur_msgs_msg_dds__BehaviorEstimate__desc);
  } else if (topic == "likelihood_arrays") {
    return publish_json<dds::BehaviorEstimateArray>(
        writer, sample, &augur_msgs_msg_dds__BehaviorEstimateArray__desc);
  } else if (topic == "detections") {
    return publish_json<dds::BehaviorDetection>(writer, sample,
                                                &augur_msgs_msg_dds__BehaviorDetection__desc);
  } else if (topic == "truth") {
    return publish_json<dds::TruthSegment>(writer, sample, &augur_msgs_msg_dds__TruthSegment__desc);
  } else if (topic == "models") {
    return publish_json<dds::ModelCatalog>(writer, sample, &augur_msgs_msg_dds__ModelCatalog__desc);
  }
  return false;
}

/// Publishes the lines of a recording. `only_tracks` skips every other topic and accepts bare
/// TrackArray lines.
void replay(const ReplayOptions& options, bool only_tracks) {
  const std::string command = only_tracks ? "publish-tracks" : "replay";
  std::ifstream in(options.input);
  if (!in) {
    std::cerr << "augur " << command << ": cannot read " << options.input << "\n";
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
    std::optional<RecordedLine> line;
    try {
      line = parse_recorded_line(text);
    } catch (const RecordingLineError& e) {
      std::cerr << "augur " << command << ": " << options.input << ":" << line_number << ": "
                << e.what() << "\n";
      exit_with(kExitFailure);
    }
    if (!line.has_value()) continue;
    const std::string& topic = line->topic;
    const json& sample = line->sample;
    const double time_s = line->time_s;
    const std::string where =
        "augur " + command + ": " + options.input + ":" + std::to_string(line_number) + ": ";
    if (only_tracks && topic != "tracks") continue;
    const dds_entity_t writer = writers.writer(topic);
    if (writer == 0) continue;  // status is recorded but never replayed
    if (!first_time_s.has_value()) first_time_s = time_s;
    if (options.rate > 0) {
      const double due = (time_s - *first_time_s) / options.rate;
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due)));
    }
    bool ok = false;
    try {
      ok = publish_recorded(writer, topic, sample);
    } catch (const json::exception& e) {
      std::cerr << where << "not a " << topic << " sample (" << e.what() << ")\n";
      exit_with(kExitFailure);
    }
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

struct PublishTracksOptions {
  ReplayOptions replay;
  std::string format = "jsonl";
  TrackFileOptions file;
  std::string frame_id = "map";
};

/// The checks on --format, --fps, --hz and --max-gap that CLI11 cannot express; exits on error.
void check_publish_options(const PublishTracksOptions& options) {
  const auto fail = [](const std::string& message) {
    std::cerr << "augur publish-tracks: " << message << "\n";
    exit_with(kExitFailure);
  };
  if (options.format == "jsonl") {
    if (options.file.fps != 0 || options.file.hz != 0 || options.file.max_gap_s != 0) {
      fail("--fps, --hz and --max-gap apply to --format obsmat, trajnet and csv, not jsonl");
    }
    return;
  }
  if (!track_file_format(options.format).has_value()) {
    fail("unknown --format " + options.format + " (expected jsonl, obsmat, trajnet or csv)");
  }
  if (options.format == "csv" && options.file.fps != 0) {
    fail("--fps does not apply to csv, whose t column is in seconds");
  }
  if (options.format != "csv" && !(options.file.fps > 0)) {
    fail("--format " + options.format +
         " needs --fps F (frame numbers to seconds: t = frame / F; --fps 1 when frames are "
         "seconds)");
  }
}

/// publish-tracks --format obsmat|trajnet|csv: reads and resamples the whole file first (so a
/// bad line publishes nothing), then one TrackArray per frame, paced by the frames' times.
void publish_track_file(const PublishTracksOptions& options) {
  const ReplayOptions& replay_options = options.replay;
  std::ifstream in(replay_options.input);
  if (!in) {
    std::cerr << "augur publish-tracks: cannot read " << replay_options.input << "\n";
    exit_with(kExitFailure);
  }
  std::vector<TrackFrame> frames;
  try {
    frames =
        read_track_file(in, replay_options.input, *track_file_format(options.format), options.file);
  } catch (const TrackFileError& e) {
    std::cerr << "augur publish-tracks: " << e.what() << "\n";
    exit_with(kExitFailure);
  }
  dds::Participant participant(replay_options.online.domain, replay_options.online.dds_config);
  const dds_entity_t writer = make_writer(participant, &augur_msgs_msg_dds__TrackArray__desc,
                                          dds::kTracksTopic, dds::input_stream_qos());
  dds::wait_for_readers(writer, replay_options.wait_s, replay_options.subscribers);
  const auto start = Clock::now();
  std::size_t published = 0;
  std::size_t samples = 0;
  std::vector<dds::Track> tracks;
  for (const TrackFrame& frame : frames) {
    if (replay_options.rate > 0) {
      const double due = (frame.t - frames.front().t) / replay_options.rate;
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(due)));
    }
    tracks.assign(frame.tracks.size(), dds::Track{});
    for (std::size_t i = 0; i < frame.tracks.size(); ++i) {
      const TrackSample& sample = frame.tracks[i];
      tracks[i].agent_id = sample.agent_id;
      tracks[i].x = sample.x;
      tracks[i].y = sample.y;
      tracks[i].vx = sample.vx;
      tracks[i].vy = sample.vy;
    }
    dds::TrackArray message{};
    message.header.stamp = dds::time_from_seconds(frame.t);
    message.header.frame_id = const_cast<char*>(options.frame_id.c_str());
    message.tracks._buffer = tracks.data();
    message.tracks._length = static_cast<std::uint32_t>(tracks.size());
    message.tracks._maximum = message.tracks._length;
    message.tracks._release = false;  // the vector owns the tracks
    const dds_return_t result = dds_write(writer, &message);
    if (result < 0) {
      std::cerr << "augur publish-tracks: dds_write failed: " << dds_strretcode(result) << "\n";
      continue;
    }
    ++published;
    samples += tracks.size();
  }
  // Let reliable delivery finish before the participant goes away.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  if (replay_options.online.json) {
    std::cout << dump_json({{"published", published}, {"tracks", samples}}) << "\n";
  } else {
    std::cerr << "augur publish-tracks: published " << published << " frames (" << samples
              << " track samples) from " << replay_options.input << "\n";
  }
}

}  // namespace

void register_recording_commands(CLI::App& app) {
  {
    auto options = std::make_shared<RecordOptions>();
    CLI::App* command = app.add_subcommand(
        "record",
        "Record the rt/augur/* topics (tracks, observations, likelihoods, likelihood_arrays,\n"
        "detections, truth, models, status) to JSON Lines, one sample per line (an estimate\n"
        "array is one likelihood_arrays line).\n"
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
        "Publish a recording again (tracks, observations, likelihoods, likelihood_arrays,\n"
        "detections, truth, models; status is skipped), each with the QoS its topic is written "
        "with.\n"
        "  augur replay session.jsonl --rate 2");
    command->add_option("input", options->input, "a file written by augur record")->required();
    command->add_option("--rate", options->rate,
                        "speed-up factor; 0 = as fast as possible (default 1)");
    command->add_option("--wait", options->wait_s,
                        "seconds to wait for subscribers of each topic (default 2)");
    command->add_option("--subscribers", options->subscribers,
                        "subscribers to wait for (default 1)");
    add_online_options(*command, options->online);
    command->callback([options] { replay(*options, false); });
  }
  {
    auto options = std::make_shared<PublishTracksOptions>();
    CLI::App* command = app.add_subcommand(
        "publish-tracks",
        "Feed tracks from a file to augurd on rt/augur/tracks. --format says the layout:\n"
        "  jsonl    (default) lines of augur record, or bare TrackArray objects\n"
        "           "
        "{\"header\":{\"stamp\":{\"sec\",\"nanosec\"},\"frame_id\"},\"tracks\":[{\"agent_id\","
        "\"x\",\"y\",\"vx\",\"vy\"}]}\n"
        "  obsmat   whitespace columns: frame id x z y vx vz vy (ETH/BIWI; metres, z ignored)\n"
        "  trajnet  frame id x y, whitespace or comma separated\n"
        "  csv      a header row naming t (s), id, x, y and optionally vx, vy; other columns "
        "ignored\n"
        "obsmat and trajnet need --fps (t = frame / fps). --hz resamples each track to that rate "
        "on\n"
        "the grid k / hz (linear in position; velocity from the file, else finite differences).\n"
        "A track whose samples are more than --max-gap s apart (default: 3 times the file's "
        "median\n"
        "sample interval) ends there and starts again after the gap; nothing is made up in "
        "between.\n"
        "  augur publish-tracks tracks.jsonl --rate 0\n"
        "  augur publish-tracks eth/obsmat.txt --format obsmat --fps 25 --hz 10");
    command->add_option("input", options->replay.input, "the track file")->required();
    command->add_option("--format", options->format, "jsonl (default), obsmat, trajnet or csv");
    command
        ->add_option(
            "--fps", options->file.fps,
            "frames per second of obsmat and trajnet frame numbers (1: frames are seconds)")
        ->check(CLI::PositiveNumber);
    command->add_option("--hz", options->file.hz, "resample every track to this rate")
        ->check(CLI::PositiveNumber);
    command
        ->add_option(
            "--max-gap", options->file.max_gap_s,
            "seconds between samples beyond which a track is split (default: 3 median intervals)")
        ->check(CLI::PositiveNumber);
    command->add_option("--frame-id", options->frame_id,
                        "header.frame_id of the frames read with --format (default map)");
    command->add_option(
        "--rate", options->replay.rate,
        "speed-up factor over the file's times; 0 = as fast as possible (default 1)");
    command->add_option("--wait", options->replay.wait_s,
                        "seconds to wait for augurd to match first (default 2)");
    command->add_option("--subscribers", options->replay.subscribers,
                        "subscribers to wait for, e.g. 2 for augurd and a recorder (default 1)");
    add_online_options(*command, options->replay.online);
    command->callback([options] {
      check_publish_options(*options);
      if (options->format == "jsonl") {
        replay(options->replay, true);
      } else {
        publish_track_file(*options);
      }
    });
  }
}

}  // namespace augur::cli
