// recording_lines.cpp: parsing the lines of `augur record` and `augur-sim record` files.
#include "recording_lines.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

#include "augur/core/error.hpp"
#include "augur/core/model.hpp"

namespace augur::cli {
namespace {

using nlohmann::json;

/// A JSON number as a double; `what` names it in the error.
double finite_number(const json& value, const std::string& what) {
  if (!value.is_number()) throw RecordingLineError(what + " is not a number");
  const double number = value.get<double>();
  if (!std::isfinite(number)) throw RecordingLineError(what + " is not finite");
  return number;
}

/// A recorded time in seconds, checked to be one replay can wait for.
double recorded_time(double seconds, const std::string& what) {
  if (!(seconds >= 0.0 && seconds <= kMaxRecordedTimeS)) {
    throw RecordingLineError(what + " is " + std::to_string(seconds) + " s, expected 0 to " +
                             std::to_string(static_cast<long long>(kMaxRecordedTimeS)) + " s");
  }
  return seconds;
}

/// An integer field of a JSON object, exactly representable in T (never a cast of a double
/// that does not fit).
template <class T>
T integer_at(const json& object, const char* key) {
  const json& value = object.at(key);
  if (value.is_number_integer()) {
    if (value.is_number_unsigned()) {
      const auto number = value.get<std::uint64_t>();
      if (number <= static_cast<std::uint64_t>(std::numeric_limits<T>::max()))
        return static_cast<T>(number);
    } else {
      const auto number = value.get<std::int64_t>();
      const bool fits = number < 0
                            ? number >= static_cast<std::int64_t>(std::numeric_limits<T>::min())
                            : static_cast<std::uint64_t>(number) <=
                                  static_cast<std::uint64_t>(std::numeric_limits<T>::max());
      if (fits) return static_cast<T>(number);
    }
  }
  throw RecordingLineError(std::string("\"") + key + "\" is not an integer in range");
}

}  // namespace

std::optional<RecordedLine> parse_recorded_line(const std::string& text) {
  if (text.empty()) return std::nullopt;
  json line;
  try {
    line = json::parse(text);
  } catch (const json::parse_error&) {
    throw RecordingLineError("not JSON");
  }
  RecordedLine recorded;
  try {
    if (line.is_object() && line.contains("topic")) {
      recorded.topic = line.at("topic").get<std::string>();
      recorded.sample = line.at("sample");
      const auto time_ns = line.find("time_ns");
      const double ns = time_ns == line.end() ? 0.0 : finite_number(*time_ns, "time_ns");
      recorded.time_s = recorded_time(ns * 1e-9, "time_ns");
    } else {
      recorded.topic = "tracks";  // a bare TrackArray, timed by its stamp
      const json& stamp = line.at("header").at("stamp");
      const double seconds = finite_number(stamp.at("sec"), "header.stamp.sec") +
                             finite_number(stamp.at("nanosec"), "header.stamp.nanosec") * 1e-9;
      recorded.time_s = recorded_time(seconds, "header.stamp");
      recorded.sample = std::move(line);
    }
  } catch (const std::exception& e) {
    throw RecordingLineError(
        std::string("neither a recorded line {\"topic\", \"time_ns\", \"sample\"} nor a "
                    "TrackArray (") +
        e.what() + ")");
  }
  return recorded;
}

SimRecording read_sim_recording(std::istream& in, const std::string& path) {
  std::map<long long, std::string> behavior_of_episode;
  SimRecording recording;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::string where = "line " + std::to_string(number);
    json object;
    try {
      object = parse_json_text(line, path);
    } catch (const Error& e) {
      throw Error("augur.cli.607", path, where, e.rule());
    }
    try {
      const std::string type = object.is_object() ? object.value("type", "") : "";
      if (type == "episode") {
        behavior_of_episode[integer_at<long long>(object, "episode")] =
            object.value("behavior", "");
      } else if (type == "episode_end") {
        if (object.at("completed").get<bool>())
          recording.completed.insert(integer_at<long long>(object, "episode"));
      } else if (type == "track") {
        const auto episode = integer_at<long long>(object, "episode");
        EpisodeTrack& track =
            recording.tracks[{episode, integer_at<long long>(object, "agent_id")}];
        track.episode = episode;
        track.behavior = behavior_of_episode[episode];
        track.samples.push_back(
            {finite_number(object.at("t"), "t"), finite_number(object.at("x"), "x"),
             finite_number(object.at("y"), "y"), finite_number(object.at("vx"), "vx"),
             finite_number(object.at("vy"), "vy")});
      }
    } catch (const std::exception& e) {
      throw Error("augur.cli.607", path, where, std::string("bad track line: ") + e.what());
    }
  }
  return recording;
}

}  // namespace augur::cli
