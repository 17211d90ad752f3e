// train_set_command.cpp: `augur train-set`: a behavior set in, a directory of trained behavior
// models out (discrete ones for a track encoder, density ones for track_features). Records the
// polygons with augur-sim on training seeds (or reads labelled tracks), derives leg ratio edges
// from the data, picks each model's size by held-out likelihood under a ceiling tied to the
// data, sets each threshold, and writes the provenance.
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
#include "augur/core/density_normalizer.hpp"
#include "augur/core/density_training.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/mirror.hpp"
#include "augur/core/model.hpp"
#include "augur/core/normalizer.hpp"
#include "augur/core/recognizer.hpp"
#include "commands.hpp"
#include "offline_io.hpp"
#include "training_set.hpp"

extern char** environ;

namespace augur::cli {
namespace {

namespace fs = std::filesystem;

struct TrainSetArguments {
  std::string behaviors;
  std::string encoder;
  std::string out_dir;
  std::string simulator;                                          // augur-sim; found when empty
  std::vector<std::string> record = {"paper:9001", "hard:9002"};  // SETTING:SEED
  int episodes = 30;                                              // per behavior and SETTING:SEED
  std::string recordings_dir;                                     // keep the recordings here
  int min_states = 2;
  int max_states = 20;
  std::string components = "1:2";  // density models: K or MIN:MAX
  std::pair<int, int> components_range = {1, 2};
  bool components_given = false;
  // Density models: heavy tails chosen on tuning seeds 77 and 78 (docs/training.md).
  HeavyTails tails{0.1, 10.0};
  bool tails_given = false;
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
    for (const fs::path& candidate :
         {self.parent_path() / "augur-sim",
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
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(),
                                   O_WRONLY | O_CREAT | O_TRUNC, 0644);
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
      throw CLI::ValidationError("--record",
                                 "\"" + text + "\" is not SETTING:SEED (paper or hard)");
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
  const bool progress_auto =
      spec.contains("leg_progress_edges") && spec["leg_progress_edges"] == "auto";
  if (!ratio_auto && !progress_auto) return derived;
  const std::vector<double> edges = derive_leg_ratio_edges(turns, ratio_bins, mirror_invariant);
  if (edges.empty()) {
    throw Error("augur.cli.612", "--encoder", "/encoder/leg_ratio_edges",
                "the training tracks show a single leg ratio (" + std::to_string(turns.size()) +
                    " turns measured), so no edge can be derived; give \"leg_ratio_edges\"");
  }
  std::size_t measured = 0;
  for (const TurnMeasurement& turn : turns) measured += turn.leg_ratio > 0.0 ? 1 : 0;
  std::string rule =
      "valleys of the density of log leg ratios (Gaussian kernel, bandwidth by "
      "leave-one-out likelihood) between its " +
      std::to_string(ratio_bins) + " most persistent modes";
  if (mirror_invariant) rule += "; each ratio r also counted as 1/r (mirror-invariant set)";
  const nlohmann::json rule_json = {{"rule", rule}, {"ratios_measured", measured}};
  if (ratio_auto) {
    spec["leg_ratio_edges"] = edges;
    derived["leg_ratio_edges"] = rule_json;
  }
  if (progress_auto) {
    // A leg is announced once it is longer than the last by the first ratio edge above 1.
    const auto above_one =
        std::find_if(edges.begin(), edges.end(), [](double e) { return e > 1.0; });
    if (above_one == edges.end()) {
      spec.erase("leg_progress_edges");
    } else {
      spec["leg_progress_edges"] = {*above_one};
    }
    derived["leg_progress_edges"] = {{"rule", "the first derived leg ratio edge above 1"}};
  }
  return derived;
}

// What the steps of one train-set run share.
struct TrainSetRun {
  explicit TrainSetRun(const TrainSetArguments& arguments) : args(arguments) {}
  const TrainSetArguments& args;
  fs::path set_path;
  TrainingSet set;
  std::vector<RecordRun> runs;
  std::map<std::string, std::vector<std::string>> files;  // behavior -> its recordings
  std::map<std::string, SimRecording> loaded;             // recording file -> its tracks
  nlohmann::json derived = nlohmann::json::object();      // what the encoder took from the data
};

void check_enough(const TrainSetRun& run, const std::string& behavior, std::size_t sequences) {
  const std::size_t needed = 2 * static_cast<std::size_t>(run.args.heldout_every);
  if (sequences < needed) {
    throw Error("augur.cli.612", run.args.behaviors, "/behaviors/" + behavior,
                "only " + std::to_string(sequences) +
                    " completed tracks with events; need at least " + std::to_string(needed) +
                    " (more episodes or recordings)");
  }
}

// Step 1: the labelled tracks, recorded with augur-sim (polygons, into `work`) or given.
void gather_recordings(TrainSetRun& run, const fs::path& work) {
  const std::string simulator = find_simulator(run.args.simulator);
  for (const BehaviorSource& behavior : run.set.behaviors) {
    run.files[behavior.name] = behavior.recordings;
    if (!behavior.simulated || !behavior.recordings.empty()) continue;
    for (const RecordRun& record : run.runs) {
      const std::string file = (work / (behavior.name + "-" + record.setting + "-" +
                                        std::to_string(record.seed) + ".jsonl"))
                                   .string();
      std::cerr << "augur train-set: record " << behavior.name << " (" << record.setting
                << ", seed " << record.seed << ", " << run.args.episodes << " episodes)\n";
      run_program({simulator, "record", "-o", file, "--episodes", std::to_string(run.args.episodes),
                   "--behaviors", run.set_path.string(), "--behavior", behavior.name, "--seed",
                   std::to_string(record.seed), "--setting", record.setting},
                  file + ".log");
      run.files[behavior.name].push_back(file);
    }
  }
  for (const auto& [behavior, files] : run.files) {
    for (const std::string& file : files) {
      if (run.loaded.count(file) > 0) continue;
      std::ifstream in(file);
      if (!in) throw Error("augur.cli.611", file, "", "cannot open the recording");
      run.loaded[file] = read_sim_recording(in, file);
    }
  }
}

EncoderSpec parse_encoder_argument(const nlohmann::json& spec_json) {
  try {
    return parse_encoder_spec(spec_json, "/encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
}

// Step 2: the encoder: every turn measured once, the edges derived, the spec checked. A feature
// encoder (track_features, for density models) has no edges: it is used as given.
EncoderSpec choose_encoder(TrainSetRun& run, nlohmann::json spec_json) {
  if (spec_json.value("name", "") == "track_features") return parse_encoder_argument(spec_json);
  nlohmann::json plain = spec_json;  // the same settling and turn rules, no edges
  plain["name"] = "heading_change";
  plain.erase("leg_ratio_edges");
  plain.erase("leg_progress_edges");
  const EncoderSpec measuring = parse_encoder_spec(plain, "/encoder");
  EncodedTracks measured;
  for (const auto& [behavior, files] : run.files) {
    const std::size_t before = measured.sequences.size();
    for (const std::string& file : files)
      encode_recording(run.loaded.at(file), measuring.track, behavior, measured);
    check_enough(run, behavior, measured.sequences.size() - before);
  }
  run.derived =
      complete_encoder(spec_json, measured.turns, run.args.ratio_bins, run.set.mirror_invariant);
  const EncoderSpec encoder = parse_encoder_argument(spec_json);
  if (!encoder.tracks_based()) {
    throw Error("augur.cli.606", "--encoder", "/encoder/name",
                "only track encoders can encode recordings (\"heading_change\", "
                "\"turn_leg_ratio\", \"track_features\")");
  }
  if (run.derived.contains("leg_ratio_edges")) {
    std::cerr << "augur train-set: leg ratio edges derived from " << measured.turns.size()
              << " turns: " << nlohmann::json(encoder.track.leg_ratio_edges).dump() << "\n";
  }
  return encoder;
}

// What differs between the two kinds of model train-set makes, by HMM type: the discrete
// model of a track encoder's symbols, the density model of track_features' feature vectors.
template <class HmmType>
struct SetKind;

template <>
struct SetKind<Hmm> {
  static constexpr bool kDensity = false;
  using Encoded = EncodedTracks;
  using Observations = Sequence;
  using Selection = SelectionOptions;
  static void encode(const SimRecording& recording, const EncoderSpec& encoder,
                     const std::string& behavior, Encoded& out) {
    encode_recording(recording, encoder.track, behavior, out);
  }
  static SymbolMirror mirror(const EncoderSpec& encoder) { return encoder.mirror_symbols(); }
  static SelectionResult select(const EncoderSpec& encoder, const std::vector<Sequence>& sequences,
                                const Selection& options) {
    return select_model(encoder.alphabet_size(), sequences, options);
  }
  // The ceiling on N for the training part, and its provenance.
  static int ceiling(const std::vector<Sequence>& training, const TrainSetArguments& args,
                     const EncoderSpec&, nlohmann::json& provenance) {
    std::size_t observations = 0;
    std::set<int> used;
    for (const Sequence& sequence : training) {
      observations += sequence.size();
      used.insert(sequence.begin(), sequence.end());
    }
    const int states = state_ceiling(observations, static_cast<int>(used.size()), args.max_states);
    provenance = {{"states", states},
                  {"rule", "the most states whose free parameters (counting the " +
                               std::to_string(used.size()) + " symbols used) do not exceed the " +
                               std::to_string(observations) + " training symbols"}};
    return states;
  }
};

template <>
struct SetKind<DensityHmm> {
  static constexpr bool kDensity = true;
  using Encoded = EncodedFeatures;
  using Observations = FeatureSequence;
  using Selection = DensitySelectionOptions;
  static void encode(const SimRecording& recording, const EncoderSpec& encoder,
                     const std::string& behavior, Encoded& out) {
    encode_recording(recording, encoder, behavior, out);
  }
  static FeatureMirror mirror(const EncoderSpec& encoder) { return encoder.mirror_feature_signs(); }
  static DensitySelectionResult select(const EncoderSpec&,
                                       const std::vector<FeatureSequence>& sequences,
                                       const Selection& options) {
    return select_density_model(sequences, options);
  }
  // Counted with the most components tried, so that every candidate stays under it.
  static int ceiling(const std::vector<FeatureSequence>& training, const TrainSetArguments& args,
                     const EncoderSpec& encoder, nlohmann::json& provenance) {
    std::size_t observations = 0;
    for (const FeatureSequence& sequence : training) observations += observation_count(sequence);
    const int components = args.components_range.second;
    const int dimensions = encoder.feature_dimensions();
    const int states = density_state_ceiling(observations, components, dimensions, args.max_states);
    provenance = {
        {"states", states},
        {"components", components},
        {"dimensions", dimensions},
        {"observations", observations},
        {"rule",
         "the most states N whose free parameters N(N-1) + (N-1) + "
         "N(K-1 + 2KD), with the most components tried (K = " +
             std::to_string(components) + ", D = " + std::to_string(dimensions) +
             "), do not exceed the " + std::to_string(observations) + " training feature vectors"}};
    return states;
  }
};

// L at the last event of each sequence (docs/model-format.md), as a recogniser computes it.
std::vector<double> final_likelihoods(const BehaviorModel& model,
                                      const std::vector<Sequence>& sequences) {
  std::size_t longest = 1;
  for (const Sequence& s : sequences) longest = std::max(longest, s.size());
  const std::vector<NormalizerBound> bounds = compute_normalizer(model.hmm, longest);
  const std::vector<double> log_p = log_likelihoods(model.hmm, sequences);
  std::vector<double> out;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    out.push_back(
        nonexclusive_likelihood(log_p[s], sequences[s].size(), model.expected_length, bounds)
            .value);
  }
  return out;
}

// The same for a density model: its own normaliser (with_normalizer()), and past it the growth
// bound, exactly as DensityRecognizerSet computes L.
std::vector<double> final_likelihoods(const DensityBehaviorModel& model,
                                      const std::vector<FeatureSequence>& sequences) {
  const double growth = density_log_growth(model.hmm);
  const std::vector<double> log_p = log_likelihoods(model.hmm, sequences);
  std::vector<double> out;
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    out.push_back(nonexclusive_likelihood(log_p[s], observation_count(sequences[s]),
                                          model.expected_length, model.normalizer, growth)
                      .value);
  }
  return out;
}

// Step 3: one behavior's model, its size chosen under the ceiling the data sets. `held_out`
// gets the held-out sequences as recorded (not canonicalised), for the thresholds.
template <class HmmType>
BehaviorModelOf<HmmType> train_behavior(
    const TrainSetRun& run, const BehaviorSource& behavior,
    const typename SetKind<HmmType>::Encoded& encoded, const EncoderSpec& encoder,
    std::vector<typename SetKind<HmmType>::Observations>& held_out) {
  using K = SetKind<HmmType>;
  const TrainSetArguments& args = run.args;
  const auto mirror = K::mirror(encoder);
  auto sequences = encoded.sequences;
  if (run.set.mirror_invariant) {
    for (auto& sequence : sequences) sequence = canonical_handedness(sequence, mirror);
  }
  // The training part (selection holds out s % k == k - 1) sets the ceiling.
  std::vector<typename K::Observations> training_part;
  const auto every = static_cast<std::size_t>(args.heldout_every);
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    if (s % every != every - 1) training_part.push_back(sequences[s]);
  }
  nlohmann::json ceiling_json;
  const int ceiling = K::ceiling(training_part, args, encoder, ceiling_json);
  typename K::Selection selection;
  selection.min_states = std::min(args.min_states, ceiling);
  selection.max_states = ceiling;
  const bool heldout = args.select != "bic";
  selection.criterion = heldout ? SelectionCriterion::heldout : SelectionCriterion::bic;
  selection.heldout_every = args.heldout_every;
  selection.training.restarts = args.restarts;
  selection.training.seed = args.seed;
  selection.training.baum_welch.max_iterations = args.max_iterations;
  selection.training.baum_welch.tolerance = args.tolerance;
  selection.training.baum_welch.pseudocount = args.pseudocount;
  selection.training.baum_welch.threads = args.threads;
  std::string sizes =
      "N = " + std::to_string(selection.min_states) + ".." + std::to_string(ceiling);
  if constexpr (K::kDensity) {
    selection.min_components = args.components_range.first;
    selection.max_components = args.components_range.second;
    sizes += ", K = " + args.components;
  }
  std::cerr << "augur train-set: train " << behavior.name << ": " << sequences.size()
            << " sequences, " << sizes << " (ceiling " << ceiling << ")\n";
  const auto selected = K::select(encoder, sequences, selection);
  for (std::size_t s : selected.heldout) held_out.push_back(encoded.sequences[s]);

  double total_length = 0.0;
  for (const auto& sequence : sequences) {
    total_length += static_cast<double>(observation_count(sequence));
  }
  BehaviorModelOf<HmmType> model{behavior.name,
                                 args.version,
                                 "",
                                 encoder,
                                 selected.best.best.model,
                                 total_length / static_cast<double>(sequences.size()),
                                 0.5,
                                 {},
                                 {}};
  if (run.set.mirror_invariant) {
    model.hmm = mirror_tied(model.hmm, mirror);
    model.mirror_symmetric = true;
  }
  nlohmann::json sources = nlohmann::json::array();
  for (const std::string& file : run.files.at(behavior.name)) {
    sources.push_back(behavior.recordings.empty() ? fs::path(file).filename().string() : file);
  }
  nlohmann::json data = {{"recordings", sources}};
  if (behavior.recordings.empty()) {
    nlohmann::json record_runs = nlohmann::json::array();
    for (const RecordRun& record : run.runs)
      record_runs.push_back({{"setting", record.setting}, {"seed", record.seed}});
    data["simulator"] = "augur-sim record";
    data["runs"] = record_runs;
    data["episodes_per_run"] = args.episodes;
  }
  model.training = {
      {"algorithm", "baum_welch"},
      {"tool", "augur train-set"},
      {"behavior_set", fs::path(args.behaviors).filename().string()},
      {"data", data},
      {"sequences", sequences.size()},
      {"left_out_incomplete", encoded.incomplete},
      {"iterations", selected.best.best.iterations},
      {"converged", selected.best.best.converged},
      {"restarts", args.restarts},
      {"seed", args.seed},
      {"pseudocount", args.pseudocount},
      {"selection",
       {{"criterion", args.select},
        {"rule", heldout ? "best held-out log-likelihood (every " +
                               std::to_string(args.heldout_every) + "th sequence held out)"
                         : "lowest BIC"},
        {"ceiling", ceiling_json},
        {"chosen_states", selected.best_states},
        {"candidates", selection_candidates_json(selected, heldout)}}}};
  if constexpr (K::kDensity) {
    model.training["selection"]["components"] = args.components;
    model.training["selection"]["chosen_components"] = selected.best_components;
    const Eigen::VectorXd& applied = selected.best.best.variance_floor;
    model.training["variance_floor"]["applied"] =
        json_numbers(std::vector<double>(applied.data(), applied.data() + applied.size()));
    describe_variance_floor(selection.training.baum_welch, model.training);
    model.hmm = apply_heavy_tails(model.hmm, args.tails, model.training);
  }
  if (!run.derived.empty()) model.training["encoder_derived"] = run.derived;
  if (run.set.mirror_invariant) {
    model.training["mirror"] = mirror_provenance(selected.best_states);
  }
  return model;
}

// Step 4: the threshold (the L at the end of held-out sequences that best separates the
// behavior's own from the others'), the description, and the file, checked as a loader will.
// A density model's normaliser is computed here and written with it: L needs it.
template <class HmmType>
void finish_and_write(
    const TrainSetRun& run, BehaviorModelOf<HmmType>& model,
    const std::map<std::string, std::vector<typename SetKind<HmmType>::Observations>>& held_out) {
  if constexpr (SetKind<HmmType>::kDensity) model = with_normalizer(std::move(model));
  const std::vector<double> own = final_likelihoods(model, held_out.at(model.name));
  std::vector<double> others;
  for (const auto& [other, sequences] : held_out) {
    if (other == model.name) continue;
    const std::vector<double> theirs = final_likelihoods(model, sequences);
    others.insert(others.end(), theirs.begin(), theirs.end());
  }
  model.threshold = choose_threshold(
      own, others, SetKind<HmmType>::kDensity ? kDensityThresholdFloor : kThresholdFloor);
  model.training["threshold_rule"] =
      "the L at the end of held-out sequences that best separates this behavior's from the "
      "others' (balanced accuracy)";
  std::string description = run.args.description;
  if (description.empty()) {
    description = "The {behavior} behavior of " + fs::path(run.args.behaviors).filename().string() +
                  ", " + model.encoder.name + " encoder, trained by augur train-set.";
  }
  std::string spaced = model.name;
  std::replace(spaced.begin(), spaced.end(), '_', ' ');
  for (std::size_t at = description.find("{behavior}"); at != std::string::npos;
       at = description.find("{behavior}", at + spaced.size())) {
    description.replace(at, 10, spaced);
  }
  model.description = description;
  const nlohmann::json json = behavior_model_to_json(model);
  const std::string path = (fs::path(run.args.out_dir) / (model.name + ".json")).string();
  any_model_file_from_json(json, path);  // exactly as a loader will check it
  std::ofstream out(path, std::ios::binary);
  out << json.dump(1) << "\n";
  if (!out) throw Error("augur.cli.604", path, "", "write failed");
  const nlohmann::json& selection = model.training["selection"];
  std::cerr << "augur train-set: " << path << ": N = " << selection["chosen_states"].get<int>()
            << " of " << selection["ceiling"]["states"].get<int>();
  if (selection.contains("chosen_components")) {
    std::cerr << ", K = " << selection["chosen_components"].get<int>();
  }
  std::cerr << ", threshold " << model.threshold << "\n";
}

// Steps 3 and 4 for every behavior, with the encoder's kind of model.
template <class HmmType>
void train_and_write(const TrainSetRun& run, const EncoderSpec& encoder) {
  using K = SetKind<HmmType>;
  std::map<std::string, typename K::Encoded> encoded;
  for (const auto& [behavior, files] : run.files) {
    for (const std::string& file : files)
      K::encode(run.loaded.at(file), encoder, behavior, encoded[behavior]);
    check_enough(run, behavior, encoded[behavior].sequences.size());
  }
  fs::create_directories(run.args.out_dir);
  std::vector<BehaviorModelOf<HmmType>> models;
  std::map<std::string, std::vector<typename K::Observations>> held_out;
  for (const BehaviorSource& behavior : run.set.behaviors) {
    models.push_back(train_behavior<HmmType>(run, behavior, encoded.at(behavior.name), encoder,
                                             held_out[behavior.name]));
  }
  for (auto& model : models) finish_and_write<HmmType>(run, model, held_out);
}

// A temporary directory for the recordings, removed when done (unless --recordings names one).
class WorkDirectory {
 public:
  explicit WorkDirectory(const std::string& keep) : path_(keep), remove_(keep.empty()) {
    if (remove_) {
      std::string pattern = (fs::temp_directory_path() / "augur-train-set-XXXXXX").string();
      if (mkdtemp(pattern.data()) == nullptr)
        throw Error("augur.cli.604", pattern, "", "cannot create");
      path_ = pattern;
    }
    fs::create_directories(path_);
  }
  ~WorkDirectory() {
    std::error_code ignored;
    if (remove_) fs::remove_all(path_, ignored);
  }
  WorkDirectory(const WorkDirectory&) = delete;
  WorkDirectory& operator=(const WorkDirectory&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  bool remove_;
};

void run_train_set(const TrainSetArguments& args) {
  TrainSetRun run(args);
  run.set_path = fs::absolute(args.behaviors);
  run.runs = parse_record_runs(args.record);
  run.set = parse_training_set(read_json_file(run.set_path.string()), args.behaviors,
                               run.set_path.parent_path().string());
  nlohmann::json spec_json;
  try {
    spec_json = parse_json_text(args.encoder, "--encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
  if (!spec_json.is_object() || !spec_json.contains("name")) {
    throw Error("augur.cli.606", "--encoder", "/encoder",
                "expected {\"name\": \"heading_change\", \"turn_leg_ratio\" or "
                "\"track_features\", ...}");
  }
  const WorkDirectory work(args.recordings_dir);
  gather_recordings(run, work.path());
  const EncoderSpec encoder = choose_encoder(run, spec_json);
  if (encoder.feature_based()) {
    train_and_write<DensityHmm>(run, encoder);
  } else {
    if (args.components_given || args.tails_given) {
      throw CLI::ValidationError(args.components_given ? "--components" : "--tail-weight/--tail-scale",
                                 "is for density models (a track_features "
                                 "encoder); \"" +
                                     encoder.name + "\" trains discrete models");
    }
    train_and_write<Hmm>(run, encoder);
  }
}

}  // namespace

void register_train_set_command(CLI::App& app) {
  auto* command = app.add_subcommand("train-set",
                                     "Train a model per behavior of a behavior set (recorded with "
                                     "augur-sim, or labelled tracks).");
  auto args = std::make_shared<TrainSetArguments>();
  command->add_option("--behaviors", args->behaviors, "behavior set file (docs/training.md)")
      ->required();
  command
      ->add_option(
          "--encoder", args->encoder,
          "encoder spec as JSON; turn_leg_ratio edges are derived when left out (or \"auto\")")
      ->required();
  command->add_option("-o,--out", args->out_dir, "output directory: OUT/<behavior>.json")
      ->required();
  command->add_option("--simulator", args->simulator,
                      "augur-sim to record with (default: next to augur)");
  command
      ->add_option(
          "--record", args->record,
          "SETTING:SEED runs recorded per simulated behavior (default paper:9001 hard:9002); "
          "training seeds, never evaluation seeds")
      ->delimiter(',');
  command->add_option("--episodes", args->episodes, "episodes per behavior and --record run")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command->add_option("--recordings", args->recordings_dir,
                      "keep the recordings in this directory");
  command->add_option("--min-states", args->min_states, "smallest N tried")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command
      ->add_option("--max-states", args->max_states,
                   "largest N tried, below the ceiling the data sets")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command
      ->add_option("--components", args->components,
                   "density models (track_features): Gaussians per state K, or MIN:MAX to "
                   "select from with N")
      ->capture_default_str();
  command
      ->add_option("--tail-weight", args->tails.weight,
                   "density models: weight of the heavy tails added to every Gaussian, in [0, 1) "
                   "(0: none)")
      ->capture_default_str();
  command
      ->add_option("--tail-scale", args->tails.scale,
                   "density models: the tails' standard deviation over the Gaussian's, >= 1")
      ->capture_default_str();
  command->add_option("--select", args->select, "heldout or bic")
      ->check(CLI::IsMember({"heldout", "bic"}))
      ->capture_default_str();
  command->add_option("--heldout-every", args->heldout_every, "every k-th sequence is held out")
      ->check(CLI::Range(2, 1000))
      ->capture_default_str();
  command->add_option("--restarts", args->restarts, "seeded restarts per N")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command->add_option("--seed", args->seed, "seed of the first restart")->capture_default_str();
  command->add_option("--pseudocount", args->pseudocount, "added to every expected count")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  command->add_option("--tolerance", args->tolerance, "relative log L improvement to stop at")
      ->capture_default_str();
  command->add_option("--max-iterations", args->max_iterations, "Baum-Welch iterations per restart")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  command->add_option("--ratio-bins", args->ratio_bins, "leg ratio bins when the edges are derived")
      ->check(CLI::Range(2, 9))
      ->capture_default_str();
  command->add_option("--threads", args->threads, "worker threads over sequences")
      ->check(CLI::Range(1, 256));
  command->add_option("--version", args->version, "the models' version")->capture_default_str();
  command->add_option("--description", args->description,
                      "the models' description; {behavior} is replaced");
  command->footer(
      "Example (a behavior set of your own, see docs/training.md):\n"
      "  augur train-set --behaviors yard.json --encoder '{\"name\": \"turn_leg_ratio\", "
      "\"stop_time\": 3}' "
      "-o models/yard\n"
      "  augur-sim experiment --behaviors yard.json --models models/yard --seeds 1,2,3 -o "
      "results/yard");
  command->callback([command, args] {
    args->components_given = command->count("--components") > 0;
    args->components_range = parse_range(args->components, "--components");
    args->tails_given = command->count("--tail-weight") + command->count("--tail-scale") > 0;
    check_heavy_tails_options(args->tails);
    run_train_set(*args);
  });
}

}  // namespace augur::cli
