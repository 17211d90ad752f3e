// encode_command.cpp: `augur encode`: turns recorded tracks (augur-sim JSON Lines) into symbol or
// feature sequences for training, one sequence per episode and agent. Episodes that did not
// complete (timed out, or stopped) are left out: their tracks do not show the whole behavior.
#include <fstream>
#include <iostream>
#include <variant>

#include "augur/core/encoder.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"
#include "commands.hpp"
#include "offline_io.hpp"
#include "recording_lines.hpp"
#include "training_set.hpp"

namespace augur::cli {
namespace {

SimRecording read_recording(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("augur.cli.607", path, "", "cannot open recording");
  return read_sim_recording(in, path);
}

// The encoder of `--model` (a behavior model of either kind), else of `--encoder`.
EncoderSpec encoder_to_use(const std::string& encoder_json, const std::string& model_path) {
  if (!model_path.empty()) {
    return std::visit(
        [&](const auto& model) {
          if (!model.behavior) {
            throw Error("augur.cli.606", model_path, "/",
                        "a bare HMM has no encoder: give a behavior model, or --encoder");
          }
          return model.behavior->encoder;
        },
        read_any_model_file(model_path));
  }
  try {
    return parse_encoder_spec(parse_json_text(encoder_json, "--encoder"), "/encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
}

void run_encode(const std::vector<std::string>& recordings, const std::string& encoder_json,
                const std::string& model_path, const std::string& behavior,
                const std::string& out_path) {
  const EncoderSpec spec = encoder_to_use(encoder_json, model_path);
  if (!spec.tracks_based() && !spec.feature_based()) {
    throw Error("augur.cli.606", model_path.empty() ? "--encoder" : model_path, "/encoder/name",
                "only track encoders can encode recordings (\"heading_change\", "
                "\"turn_leg_ratio\", \"track_features\")");
  }
  nlohmann::json sequences;
  std::size_t incomplete = 0;
  if (spec.feature_based()) {
    EncodedFeatures encoded;
    for (const auto& path : recordings)
      encode_recording(read_recording(path), spec, behavior, encoded);
    sequences = feature_sequences_to_json(encoded.sequences);
    incomplete = encoded.incomplete;
  } else {
    EncodedTracks encoded;
    for (const auto& path : recordings) {
      encode_recording(read_recording(path), spec.track, behavior, encoded);
    }
    sequences = encoded.sequences;
    incomplete = encoded.incomplete;
  }
  if (incomplete > 0) {
    std::cerr << "augur encode: left out " << incomplete
              << " track(s) of episodes that did not complete\n";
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
  auto* command = app.add_subcommand(
      "encode",
      "Encode recorded tracks (augur-sim JSONL) into symbol sequences, or feature sequences "
      "with track_features.");
  auto recordings = std::make_shared<std::vector<std::string>>();
  auto encoder = std::make_shared<std::string>(R"({"name": "heading_change"})");
  auto behavior = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  command->add_option("RECORDING", *recordings, "JSON Lines files from `augur-sim record`")
      ->required();
  auto model = std::make_shared<std::string>();
  auto* encoder_option = command->add_option(
      "--encoder", *encoder,
      "encoder spec as JSON (a model's \"encoder\" section; track_features writes feature "
      "vectors)");
  command->add_option("--model", *model, "use this behavior model's encoder (either kind)")
      ->excludes(encoder_option);
  command->add_option("--behavior", *behavior, "keep only episodes of this behavior");
  command->add_option("-o,--out", *out, "output SEQS file (default: stdout)");
  command->footer(
      "Example (train a behavior from simulated recordings):\n"
      "  augur-sim record -o runs.jsonl --episodes 60 --behavior triangle --seed 1\n"
      "  augur encode runs.jsonl -o triangle-seqs.json\n"
      "  augur train --states 6 --restarts 8 --seed 1 triangle-seqs.json -o triangle.json\n"
      "Feature sequences (one vector of D numbers per settled turn) for a density model:\n"
      "  augur encode runs.jsonl -o triangle-features.json --encoder \\\n"
      "      '{\"name\":\"track_features\",\"features\":[\"turn_deg\",\"log_leg_ratio\"]}'");
  command->callback([=] { run_encode(*recordings, *encoder, *model, *behavior, *out); });
}

}  // namespace augur::cli
