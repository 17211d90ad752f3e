// encode_command.cpp: `augur encode`: turns recorded tracks (augur-sim JSON Lines) into symbol
// sequences for training, one sequence per episode and agent. Episodes that did not complete
// (timed out, or stopped) are left out: their tracks do not show the whole behavior.
#include <fstream>
#include <iostream>

#include "augur/core/encoder.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"
#include "commands.hpp"
#include "recording_lines.hpp"
#include "training_set.hpp"

namespace augur::cli {
namespace {

SimRecording read_recording(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("augur.cli.607", path, "", "cannot open recording");
  return read_sim_recording(in, path);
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
  EncodedTracks encoded;
  for (const auto& path : recordings) encode_recording(read_recording(path), spec.track, behavior, encoded);
  if (encoded.incomplete > 0) {
    std::cerr << "augur encode: left out " << encoded.incomplete
              << " track(s) of episodes that did not complete\n";
  }
  const nlohmann::json sequences = encoded.sequences;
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
