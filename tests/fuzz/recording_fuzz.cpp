// recording_fuzz.cpp: libFuzzer target: the CLI's JSON Lines readers on arbitrary lines:
// `augur replay` / `publish-tracks` (parse_recorded_line, then the sample's conversion to its DDS
// type, as publish_recorded does), and `augur encode` (read_sim_recording).
// Properties: a line is either read or refused with RecordingLineError (a sample that does not
// convert: a JSON exception, as replay reports it); a time is finite and in the range replay can
// wait for; encode's reader refuses with augur::Error naming the file, the line and an id.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "augur/core/error.hpp"
#include "augur/dds/json_views.hpp"
#include "augur/dds/topics.hpp"
#include "fuzz_support.hpp"
#include "recording_lines.hpp"

namespace {

namespace cli = augur::cli;
namespace dds = augur::dds;

template <class T>
void convert(const nlohmann::json& sample, const dds_topic_descriptor_t* descriptor) {
  dds::OwnedSample<T> owned(descriptor);
  dds::from_json(sample, owned);
}

/// What publish_recorded does before dds_write: the sample as its topic's DDS type.
void convert_sample(const cli::RecordedLine& line) {
  if (line.topic == "tracks") {
    convert<dds::TrackArray>(line.sample, &augur_msgs_msg_dds__TrackArray__desc);
  } else if (line.topic == "observations") {
    convert<dds::ObservationArray>(line.sample, &augur_msgs_msg_dds__ObservationArray__desc);
  } else if (line.topic == "likelihoods") {
    convert<dds::BehaviorEstimate>(line.sample, &augur_msgs_msg_dds__BehaviorEstimate__desc);
  } else if (line.topic == "likelihood_arrays") {
    convert<dds::BehaviorEstimateArray>(line.sample,
                                        &augur_msgs_msg_dds__BehaviorEstimateArray__desc);
  } else if (line.topic == "detections") {
    convert<dds::BehaviorDetection>(line.sample, &augur_msgs_msg_dds__BehaviorDetection__desc);
  } else if (line.topic == "truth") {
    convert<dds::TruthSegment>(line.sample, &augur_msgs_msg_dds__TruthSegment__desc);
  } else if (line.topic == "models") {
    convert<dds::ModelCatalog>(line.sample, &augur_msgs_msg_dds__ModelCatalog__desc);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    try {
      const auto recorded = cli::parse_recorded_line(line);
      if (!recorded.has_value()) continue;
      augur::fuzz::require(std::isfinite(recorded->time_s) && recorded->time_s >= 0 &&
                               recorded->time_s <= cli::kMaxRecordedTimeS,
                           "a recorded time is one replay can wait for",
                           std::to_string(recorded->time_s));
      convert_sample(*recorded);
    } catch (const cli::RecordingLineError&) {
      // Refused with its reason; replay names the file and line.
    } catch (const nlohmann::json::exception&) {
      // A sample that does not convert: replay reports "not a <topic> sample (...)".
    }
  }
  const std::string path = "fuzz/run.jsonl";
  std::istringstream in(text);
  try {
    const cli::SimRecording recording = cli::read_sim_recording(in, path);
    for (const auto& [key, track] : recording.tracks) {
      for (const auto& sample : track.samples) {
        augur::fuzz::require(std::isfinite(sample.t) && std::isfinite(sample.x) &&
                                 std::isfinite(sample.y) && std::isfinite(sample.vx) &&
                                 std::isfinite(sample.vy),
                             "encode reads finite samples");
      }
    }
  } catch (const augur::Error& error) {
    augur::fuzz::require(augur::fuzz::names_source_and_id(error.what(), path),
                         "an encode error names the file and an id", error.what());
    augur::fuzz::require(!error.location().empty(), "an encode error names the line", error.what());
  }
  return 0;
}
