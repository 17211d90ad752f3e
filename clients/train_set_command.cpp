// train_set_command.cpp: `augur train-set`: a behavior set in, a directory of trained behavior
// models out. Records the polygons with augur-sim on training seeds (or reads labelled tracks),
// derives leg ratio edges from the data, picks each model's number of states by held-out
// likelihood under a ceiling tied to the data, sets each threshold, and writes the provenance.
// docs/training.md describes every rule.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include "augur/core/baum_welch.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/mirror.hpp"
#include "augur/core/model.hpp"
#include "augur/core/normalizer.hpp"
#include "commands.hpp"
#include "training_set.hpp"

extern char** environ;

namespace augur::cli {
namespace {

namespace fs = std::filesystem;

struct TrainSetArguments {
  std::string behaviors;
  std::string encoder;
  std::string out_dir;
  std::string simulator;                                 // augur-sim; found when empty
  std::vector<std::string> record = {"paper:9001", "hard:9002"};  // SETTING:SEED
  int episodes = 30;                                     // per behavior and SETTING:SEED
  std::string recordings_dir;                            // keep the recordings here
  int min_states = 2;
  int max_states = 20;
  std::string select = "heldout";
  int heldout_every = 5;
  int restarts = 6;
  std::uint64_t seed = 1;
  double pseudocount = 0.01;
  double tolerance = 1e-7;
  int max_iterations = 300;
  int ratio_bins = 5;
  int threads = 1;
  std::string version = "1.0.0";
  std::string description;  // "{behavior}" is replaced by the behavior's name
};

// `augur-sim`: --simulator, else next to this program (installed), else the build tree's.
std::string find_simulator(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    for (const fs::path& candidate : {self.parent_path() / "augur-sim",
                                      self.parent_path().parent_path() / "simulator" / "augur-sim"}) {
      if (fs::exists(candidate, error)) return candidate.string();
    }
  }
  return "augur-sim";  // from PATH
}

// Runs `argv` (no shell), its output into `log`; throws augur.cli.611 with the log on failure.
void run_program(const std::vector<std::string>& argv, const std::string& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  if (spawned == 0) waitpid(pid, &status, 0);
  if (spawned == 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  std::ifstream in(log);
  const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::string command;
  for (const std::string& arg : argv) command += (command.empty() ? "" : " ") + arg;
  throw Error("augur.cli.611", argv[0], "",
              spawned != 0 ? "cannot start it (" + std::string(std::strerror(spawned)) +
                                 "); give --simulator PATH"
                           : "`" + command + "` failed:\n" + output);
}

struct RecordRun {
  std::string setting;
  long long seed = 0;
};

std::vector<RecordRun> parse_record_runs(const std::vector<std::string>& texts) {
  std::vector<RecordRun> runs;
  for (const std::string& text : texts) {
    const std::size_t colon = text.find(':');
    RecordRun run;
    if (colon != std::string::npos) {
      run.setting = text.substr(0, colon);
      try {
        std::size_t used = 0;
        run.seed = std::stoll(text.substr(colon + 1), &used);
        if (used != text.size() - colon - 1) run.setting.clear();
      } catch (const std::exception&) {
        run.setting.clear();
      }
    }
    if (run.setting != "paper" && run.setting != "hard") {
      throw CLI::ValidationError("--record", "\"" + text + "\" is not SETTING:SEED (paper or hard)");
    }
    runs.push_back(run);
  }
  return runs;
}

// The encoder spec as given, with leg ratio edges (and "auto" progress edges) derived from the
// measured turns. Returns what was derived, for the provenance.
nlohmann::json complete_encoder(nlohmann::json& spec, const std::vector<TurnMeasurement>& turns,
                                int ratio_bins, bool mirror_invariant) {
  nlohmann::json derived = nlohmann::json::object();
  if (spec.value("name", "") != "turn_leg_ratio") return derived;
  const bool ratio_auto = !spec.contains("leg_ratio_edges") || spec["leg_ratio_edges"] == "auto";
  const bool progress_auto = spec.contains("leg_progress_edges") && spec["leg_progress_edges"] == "auto";
  if (!ratio_auto && !progress_auto) return derived;
  const std::vector<double> edges = derive_leg_ratio_edges(turns, ratio_bins, mirror_invariant);
  if (edges.empty()) {
    throw Error("augur.cli.612", "--encoder", "/encoder/leg_ratio_edges",
                "the training tracks show a single leg ratio (" + std::to_string(turns.size()) +
                    " turns measured), so no edge can be derived; give \"leg_ratio_edges\"");
  }
  std::size_t measured = 0;
  for (const TurnMeasurement& turn : turns) measured += turn.leg_ratio > 0.0 ? 1 : 0;
  const nlohmann::json rule = {
      {"rule", "valleys of the density of log leg ratios (Gaussian kernel, bandwidth by leave-one-out likelihood) "
               "between its " + std::to_string(ratio_bins) + " most persistent modes" +
                   (mirror_invariant ? "; each ratio r also counted as 1/r (mirror-invariant set)" : "")},
      {"ratios_measured", measured}};
  if (ratio_auto) {
    spec["leg_ratio_edges"] = edges;
    derived["leg_ratio_edges"] = rule;
  }
  if (progress_auto) {
    // A leg is announced once it is longer than the last by the first ratio edge above 1.
    const auto above_one = std::find_if(edges.begin(), edges.end(), [](double e) { return e > 1.0; });
    if (above_one == edges.end()) {
      spec.erase("leg_progress_edges");
    } else {
      spec["leg_progress_edges"] = {*above_one};
    }
    derived["leg_progress_edges"] = {{"rule", "the first derived leg ratio edge above 1"}};
  }
  return derived;
}

// L at the last event of each sequence (docs/model-format.md): P / max P · min(t, T) / T.
std::vector<double> final_likelihoods(const BehaviorModel& model, const std::vector<Sequence>& sequences) {
  std::size_t longest = 1;
  for (const Sequence& s : sequences) longest = std::max(longest, s.size());
  const std::vector<NormalizerBound> bounds = compute_normalizer(model.hmm, longest);
  const std::vector<double> log_p = log_likelihoods(model.hmm, sequences);
  std::vector<double> out;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const std::size_t t = sequences[s].size();
    if (t == 0 || std::isinf(log_p[s])) {
      out.push_back(0.0);
      continue;
    }
    const double length_factor = std::min<double>(static_cast<double>(t), model.expected_length) /
                                 model.expected_length;
    out.push_back(std::exp(log_p[s] - bounds[t - 1].log_upper) * length_factor);
  }
  return out;
}

struct BehaviorData {
  std::vector<Sequence> sequences;
  std::vector<std::string> sources;  // recordings read, for the provenance
};

void run_train_set(const TrainSetArguments& args) {
  const fs::path set_path = fs::absolute(args.behaviors);
  const TrainingSet set =
      parse_training_set(read_json_file(set_path.string()), args.behaviors, set_path.parent_path().string());
  const std::vector<RecordRun> runs = parse_record_runs(args.record);
  nlohmann::json spec_json;
  try {
    spec_json = parse_json_text(args.encoder, "--encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
  if (!spec_json.is_object() || !spec_json.contains("name")) {
    throw Error("augur.cli.606", "--encoder", "/encoder", "expected {\"name\": \"heading_change\" or \"turn_leg_ratio\", ...}");
  }

  // 1. The labelled tracks: recorded with augur-sim for polygons, read for recordings.
  fs::path work = args.recordings_dir;
  bool temporary = false;
  if (work.empty()) {
    std::string pattern = (fs::temp_directory_path() / "augur-train-set-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw Error("augur.cli.604", pattern, "", "cannot create");
    work = pattern;
    temporary = true;
  }
  fs::create_directories(work);
  struct RemoveWork {
    fs::path path;
    bool remove;
    ~RemoveWork() {
      std::error_code ignored;
      if (remove) fs::remove_all(path, ignored);
    }
  } remove_work{work, temporary};
  const std::string simulator = find_simulator(args.simulator);
  std::map<std::string, std::vector<std::string>> recordings;  // behavior -> files
  for (const BehaviorSource& behavior : set.behaviors) {
    recordings[behavior.name] = behavior.recordings;
    if (!behavior.simulated || !behavior.recordings.empty()) continue;
    for (const RecordRun& run : runs) {
      const std::string file =
          (work / (behavior.name + "-" + run.setting + "-" + std::to_string(run.seed) + ".jsonl")).string();
      std::cerr << "augur train-set: record " << behavior.name << " (" << run.setting << ", seed "
                << run.seed << ", " << args.episodes << " episodes)\n";
      run_program({simulator, "record", "-o", file, "--episodes", std::to_string(args.episodes),
                   "--behaviors", set_path.string(), "--behavior", behavior.name, "--seed",
                   std::to_string(run.seed), "--setting", run.setting},
                  file + ".log");
      recordings[behavior.name].push_back(file);
    }
  }
  std::map<std::string, SimRecording> loaded;
  for (const auto& [behavior, files] : recordings) {
    for (const std::string& file : files) {
      if (loaded.count(file) > 0) continue;
      std::ifstream in(file);
      if (!in) throw Error("augur.cli.611", file, "", "cannot open the recording");
      loaded[file] = read_sim_recording(in, file);
    }
  }

  // 2. The encoder: measure every turn once, derive the edges, then encode.
  EncoderSpec measuring;
  {
    nlohmann::json plain = spec_json;
    plain["name"] = "heading_change";
    plain.erase("leg_ratio_edges");
    plain.erase("leg_progress_edges");
    measuring = parse_encoder_spec(plain, "/encoder");
  }
  const auto check_enough = [&](const std::string& behavior, std::size_t sequences) {
    if (sequences < static_cast<std::size_t>(2 * args.heldout_every)) {
      throw Error("augur.cli.612", args.behaviors, "/behaviors/" + behavior,
                  "only " + std::to_string(sequences) + " completed tracks with events; need at least " +
                      std::to_string(2 * args.heldout_every) + " (more episodes or recordings)");
    }
  };
  EncodedTracks measured;
  for (const auto& [behavior, files] : recordings) {
    const std::size_t before = measured.sequences.size();
    for (const std::string& file : files) encode_recording(loaded[file], measuring.track, behavior, measured);
    check_enough(behavior, measured.sequences.size() - before);
  }
  const nlohmann::json derived = complete_encoder(spec_json, measured.turns, args.ratio_bins, set.mirror_invariant);
  EncoderSpec encoder;
  try {
    encoder = parse_encoder_spec(spec_json, "/encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
  if (!encoder.tracks_based()) {
    throw Error("augur.cli.606", "--encoder", "/encoder/name",
                "only track encoders can encode recordings (\"heading_change\", \"turn_leg_ratio\")");
  }
  if (derived.contains("leg_ratio_edges")) {
    std::cerr << "augur train-set: leg ratio edges derived from " << measured.turns.size()
              << " turns: " << nlohmann::json(encoder.track.leg_ratio_edges).dump() << "\n";
  }
  std::map<std::string, EncodedTracks> encoded;
  for (const auto& [behavior, files] : recordings) {
    for (const std::string& file : files) encode_recording(loaded[file], encoder.track, behavior, encoded[behavior]);
    check_enough(behavior, encoded[behavior].sequences.size());
  }

  // 3. Each behavior's model: the states by held-out likelihood (or BIC) under the ceiling.
  const SymbolMirror mirror = encoder.mirror_symbols();
  fs::create_directories(args.out_dir);
  std::map<std::string, BehaviorModel> models;
  std::map<std::string, std::vector<Sequence>> held_out;  // as recorded (not canonicalised)
  for (const BehaviorSource& behavior : set.behaviors) {
    std::vector<Sequence> sequences = encoded[behavior.name].sequences;
    if (set.mirror_invariant) {
      for (auto& sequence : sequences) sequence = canonical_handedness(sequence, mirror);
    }
    std::size_t observations = 0;
    std::set<int> used;
    for (std::size_t s = 0; s < sequences.size(); ++s) {
      if (static_cast<int>(s % static_cast<std::size_t>(args.heldout_every)) == args.heldout_every - 1) continue;
      observations += sequences[s].size();
      used.insert(sequences[s].begin(), sequences[s].end());
    }
    const int ceiling = state_ceiling(observations, static_cast<int>(used.size()), args.max_states);
    SelectionOptions selection;
    selection.min_states = std::min(args.min_states, ceiling);
    selection.max_states = ceiling;
    selection.criterion = args.select == "bic" ? SelectionCriterion::bic : SelectionCriterion::heldout;
    selection.heldout_every = args.heldout_every;
    selection.training.restarts = args.restarts;
    selection.training.seed = args.seed;
    selection.training.baum_welch.max_iterations = args.max_iterations;
    selection.training.baum_welch.tolerance = args.tolerance;
    selection.training.baum_welch.pseudocount = args.pseudocount;
    selection.training.baum_welch.threads = args.threads;
    std::cerr << "augur train-set: train " << behavior.name << ": " << sequences.size()
              << " sequences, " << observations << " training symbols, N = "
              << selection.min_states << ".." << ceiling << "\n";
    const SelectionResult selected = select_model(encoder.alphabet_size(), sequences, selection);
    double total_length = 0.0;
    for (const Sequence& sequence : sequences) total_length += static_cast<double>(sequence.size());
    BehaviorModel model{behavior.name, args.version, "", encoder, selected.best.best.model,
                        total_length / static_cast<double>(sequences.size()), 0.5, {}, {}};
    if (set.mirror_invariant) {
      model.hmm = mirror_tied(model.hmm, mirror);
      model.mirror_symmetric = true;
    }
    for (std::size_t s : selected.heldout) held_out[behavior.name].push_back(encoded[behavior.name].sequences[s]);
    nlohmann::json candidates = nlohmann::json::array();
    for (const SelectionCandidate& candidate : selected.candidates) {
      nlohmann::json entry = {{"states", candidate.states},
                              {"parameters", candidate.parameters},
                              {"loglik", json_number(candidate.loglik)},
                              {"bic", json_number(candidate.bic)}};
      if (selection.criterion == SelectionCriterion::heldout) {
        entry["heldout_loglik"] = json_number(candidate.heldout_loglik);
      }
      candidates.push_back(entry);
    }
    nlohmann::json sources = nlohmann::json::array();
    for (const std::string& file : recordings[behavior.name]) {
      sources.push_back(behavior.recordings.empty() ? fs::path(file).filename().string() : file);
    }
    nlohmann::json record_runs = nlohmann::json::array();
    for (const RecordRun& run : runs) record_runs.push_back({{"setting", run.setting}, {"seed", run.seed}});
    model.training = {
        {"algorithm", "baum_welch"},
        {"tool", "augur train-set"},
        {"behavior_set", fs::path(args.behaviors).filename().string()},
        {"data", behavior.recordings.empty()
                     ? nlohmann::json{{"simulator", "augur-sim record"},
                                      {"runs", record_runs},
                                      {"episodes_per_run", args.episodes},
                                      {"recordings", sources}}
                     : nlohmann::json{{"recordings", sources}}},
        {"sequences", sequences.size()},
        {"left_out_incomplete", encoded[behavior.name].incomplete},
        {"iterations", selected.best.best.iterations},
        {"converged", selected.best.best.converged},
        {"restarts", args.restarts},
        {"seed", args.seed},
        {"pseudocount", args.pseudocount},
        {"selection",
         {{"criterion", args.select},
          {"rule", args.select == "bic" ? "lowest BIC" : "best held-out log-likelihood (every " +
                                              std::to_string(args.heldout_every) + "th sequence held out)"},
          {"ceiling", {{"states", ceiling},
                       {"rule", "the most states whose free parameters (counting the " +
                                    std::to_string(used.size()) + " symbols used) do not exceed the " +
                                    std::to_string(observations) + " training symbols"}}},
          {"chosen_states", selected.best_states},
          {"candidates", candidates}}}};
    if (!derived.empty()) model.training["encoder_derived"] = derived;
    if (set.mirror_invariant) {
      model.training["mirror"] = {
          {"rule", "trained on sequences of canonical handedness, then mirror-tied states"},
          {"base_states", selected.best_states}};
    }
    models.emplace(behavior.name, std::move(model));
  }

  // 4. Thresholds: the L at the end of held-out sequences that best separates a behavior's own
  // from the others', then write and check every model as a loader will.
  for (auto& [name, model] : models) {
    const std::vector<double> own = final_likelihoods(model, held_out[name]);
    std::vector<double> others;
    for (const auto& [other, sequences] : held_out) {
      if (other == name) continue;
      const std::vector<double> theirs = final_likelihoods(model, sequences);
      others.insert(others.end(), theirs.begin(), theirs.end());
    }
    model.threshold = choose_threshold(own, others);
    model.training["threshold_rule"] =
        "the L at the end of held-out sequences that best separates this behavior's from the "
        "others' (balanced accuracy)";
    std::string description = args.description.empty()
                                  ? "The {behavior} behavior of " + fs::path(args.behaviors).filename().string() +
                                        ", " + encoder.name + " encoder, trained by augur train-set."
                                  : args.description;
    for (std::size_t at = description.find("{behavior}"); at != std::string::npos;
         at = description.find("{behavior}")) {
      std::string spaced = name;
      std::replace(spaced.begin(), spaced.end(), '_', ' ');
      description.replace(at, 10, spaced);
    }
    model.description = description;
    const nlohmann::json json = behavior_model_to_json(model);
    const std::string path = (fs::path(args.out_dir) / (name + ".json")).string();
    behavior_model_from_json(json, path);  // exactly as a loader will check it
    std::ofstream out(path, std::ios::binary);
    out << json.dump(1) << "\n";
    if (!out) throw Error("augur.cli.604", path, "", "write failed");
    std::cerr << "augur train-set: " << path << ": N = "
              << model.training["selection"]["chosen_states"].get<int>() << " of "
              << model.training["selection"]["ceiling"]["states"].get<int>() << ", threshold "
              << model.threshold << "\n";
  }
}

}  // namespace

void register_train_set_command(CLI::App& app) {
  auto* command = app.add_subcommand(
      "train-set", "Train a model per behavior of a behavior set (recorded with augur-sim, or labelled tracks).");
  auto args = std::make_shared<TrainSetArguments>();
  command->add_option("--behaviors", args->behaviors, "behavior set file (docs/training.md)")->required();
  command->add_option("--encoder", args->encoder,
                      "encoder spec as JSON; turn_leg_ratio edges are derived when left out (or \"auto\")")
      ->required();
  command->add_option("-o,--out", args->out_dir, "output directory: OUT/<behavior>.json")->required();
  command->add_option("--simulator", args->simulator, "augur-sim to record with (default: next to augur)");
  command->add_option("--record", args->record,
                      "SETTING:SEED runs recorded per simulated behavior (default paper:9001 hard:9002); "
                      "training seeds, never evaluation seeds")
      ->delimiter(',');
  command->add_option("--episodes", args->episodes, "episodes per behavior and --record run")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command->add_option("--recordings", args->recordings_dir, "keep the recordings in this directory");
  command->add_option("--min-states", args->min_states, "smallest N tried")->check(CLI::Range(1, 1000))->capture_default_str();
  command->add_option("--max-states", args->max_states, "largest N tried, below the ceiling the data sets")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command->add_option("--select", args->select, "heldout or bic")->check(CLI::IsMember({"heldout", "bic"}))->capture_default_str();
  command->add_option("--heldout-every", args->heldout_every, "every k-th sequence is held out")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  command->add_option("--restarts", args->restarts, "seeded restarts per N")->check(CLI::Range(1, 1000))->capture_default_str();
  command->add_option("--seed", args->seed, "seed of the first restart")->capture_default_str();
  command->add_option("--pseudocount", args->pseudocount, "added to every expected count")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_option("--tolerance", args->tolerance, "relative log L improvement to stop at")->capture_default_str();
  command->add_option("--max-iterations", args->max_iterations, "Baum-Welch iterations per restart")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command->add_option("--ratio-bins", args->ratio_bins, "leg ratio bins when the edges are derived")
      ->check(CLI::Range(2, 9))
      ->capture_default_str();
  command->add_option("--threads", args->threads, "worker threads over sequences")->check(CLI::Range(1, 256));
  command->add_option("--version", args->version, "the models' version")->capture_default_str();
  command->add_option("--description", args->description, "the models' description; {behavior} is replaced");
  command->footer(
      "Example (a behavior set of your own, see docs/training.md):\n"
      "  augur train-set --behaviors yard.json --encoder '{\"name\": \"turn_leg_ratio\", \"stop_time\": 3}' "
      "-o models/yard\n"
      "  augur-sim experiment --behaviors yard.json --models models/yard --seeds 1,2,3 -o results/yard");
  command->callback([args] { run_train_set(*args); });
}

}  // namespace augur::cli
