// encode_command.cpp: `augur encode`: turns recorded tracks (augur-sim JSON Lines) into symbol
// sequences for training, one sequence per episode and agent. Episodes that did not complete
// (timed out, or stopped) are left out: their tracks do not show the whole behavior.
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include "augur/core/encoder.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"
#include "commands.hpp"

namespace augur::cli {
namespace {

struct EpisodeTrack {
  long long episode = 0;
  std::string behavior;
  std::vector<TrackSample> samples;
};

struct Recording {
  std::map<std::pair<long long, long long>, EpisodeTrack> tracks;  // by (episode, agent id)
  std::set<long long> completed;                                   // episodes that completed
};

// Reads "episode" and "track" lines; other line types are skipped.
Recording read_recording(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("augur.cli.605", path, "", "cannot open recording");
  std::map<long long, std::string> behavior_of_episode;
  Recording recording;
  auto& tracks = recording.tracks;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::string where = "line " + std::to_string(number);
    nlohmann::json json;
    try {
      json = parse_json_text(line, path);
    } catch (const Error& e) {
      throw Error("augur.cli.605", path, where, e.rule());
    }
    const std::string type = json.value("type", "");
    try {
      if (type == "episode") {
        behavior_of_episode[json.at("episode").get<long long>()] = json.value("behavior", "");
      } else if (type == "episode_end") {
        if (json.at("completed").get<bool>()) recording.completed.insert(json.at("episode").get<long long>());
      } else if (type == "track") {
        const long long episode = json.at("episode").get<long long>();
        EpisodeTrack& track = tracks[{episode, json.at("agent_id").get<long long>()}];
        track.episode = episode;
        track.behavior = behavior_of_episode[episode];
        track.samples.push_back({json.at("t").get<double>(), json.at("x").get<double>(),
                                 json.at("y").get<double>(), json.at("vx").get<double>(),
                                 json.at("vy").get<double>()});
      }
    } catch (const nlohmann::json::exception& e) {
      throw Error("augur.cli.605", path, where, std::string("bad track line: ") + e.what());
    }
  }
  return recording;
}

void run_encode(const std::vector<std::string>& recordings, const std::string& encoder_json,
                const std::string& behavior, const std::string& out_path) {
  EncoderSpec spec;
  try {
    spec = parse_encoder_spec(parse_json_text(encoder_json, "--encoder"), "/encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
  if (!spec.tracks_based()) {
    throw Error("augur.cli.606", "--encoder", "/encoder/name",
                "only track encoders can encode recordings (\"heading_change\", \"turn_leg_ratio\")");
  }
  nlohmann::json sequences = nlohmann::json::array();
  std::size_t incomplete = 0;
  for (const auto& path : recordings) {
    const Recording recording = read_recording(path);
    for (const auto& [key, track] : recording.tracks) {
      if (!behavior.empty() && track.behavior != behavior) continue;
      if (recording.completed.count(track.episode) == 0) {
        ++incomplete;
        continue;
      }
      HeadingChangeEncoder encoder(spec.heading_change);
      nlohmann::json symbols = nlohmann::json::array();
      for (const auto& sample : track.samples) {
        if (auto symbol = encoder.observe(sample)) symbols.push_back(*symbol);
      }
      if (!symbols.empty()) sequences.push_back(symbols);
    }
  }
  if (incomplete > 0) {
    std::cerr << "augur encode: left out " << incomplete << " track(s) of episodes that did not complete\n";
  }
  const std::string text = dump_json(sequences) + "\n";
  if (out_path.empty()) {
    std::cout << text;
  } else {
    std::ofstream(out_path) << text;
  }
}

}  // namespace

void register_encode_command(CLI::App& app) {
  auto* command = app.add_subcommand("encode", "Encode recorded tracks (augur-sim JSONL) into symbol sequences.");
  auto recordings = std::make_shared<std::vector<std::string>>();
  auto encoder = std::make_shared<std::string>(R"({"name": "heading_change"})");
  auto behavior = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  command->add_option("RECORDING", *recordings, "JSON Lines files from `augur-sim record`")->required();
  command->add_option("--encoder", *encoder, "encoder spec as JSON (a model's \"encoder\" section)");
  command->add_option("--behavior", *behavior, "keep only episodes of this behavior");
  command->add_option("-o,--out", *out, "output SEQS file (default: stdout)");
  command->footer(
      "Example (train a behavior from simulated recordings):\n"
      "  augur-sim record -o runs.jsonl --episodes 60 --behavior triangle --seed 1\n"
      "  augur encode runs.jsonl -o triangle-seqs.json\n"
      "  augur train --states 6 --restarts 8 --seed 1 triangle-seqs.json -o triangle.json");
  command->callback([=] { run_encode(*recordings, *encoder, *behavior, *out); });
}

}  // namespace augur::cli
