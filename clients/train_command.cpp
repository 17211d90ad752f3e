// train_command.cpp: `augur train`: Baum-Welch for discrete and density models, from a model
// (--init) or from scratch (--states), with seeded restarts, size selection and mirror tying.
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <type_traits>
#include <variant>

#include "augur/core/baum_welch.hpp"
#include "augur/core/density_training.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/mirror.hpp"
#include "augur/core/model.hpp"
#include "commands.hpp"
#include "offline_io.hpp"
#include "training_set.hpp"

namespace augur::cli {
namespace {

constexpr const char* kDefaultEncoder = R"({"name": "heading_change"})";

struct TrainArguments {
  std::string init;
  int iterations = -1;
  std::string states;  // "N" or "MIN:MAX"
  std::string select = "bic";
  int heldout_every = 5;
  double pi_pseudocount = std::nan("");  // NaN: not given, --pseudocount applies
  double A_pseudocount = std::nan("");
  double B_pseudocount = std::nan("");
  std::string freeze;  // comma-separated: pi, A, B (density: emissions)
  std::string weights;
  int restarts = 1;
  std::uint64_t seed = 1;
  double tolerance = 1e-6;
  int max_iterations = 500;
  double pseudocount = 0.0;
  int threads = 1;
  std::string name;
  std::string encoder;  // empty: not given
  double expected_length = 0.0;
  double threshold = 0.5;
  bool mirror = false;  // mirror-tied states (docs/model-format.md, "Mirror symmetry")
  // Density models only.
  std::string components = "1";  // "K" or "MIN:MAX"
  double weights_pseudocount = std::nan("");
  double variance_floor = std::nan("");  // NaN: VarianceFloor's default
  double variance_floor_relative = std::nan("");
  std::string variance_floor_per_feature;  // comma-separated numbers
  HeavyTails tails;  // none unless asked for
  std::string restart_init = "kmeans";
  int kmeans_iterations = 50;
  std::vector<std::string> sequence_files;
  std::string out;
  std::set<std::string> given;  // the options on the command line, e.g. "--threshold"
};

// The options that only one kind of model has.
const std::vector<std::string> kDiscreteOnly = {"--pseudocount-B"};
const std::vector<std::string> kDensityOnly = {"--components",
                                               "--pseudocount-weights",
                                               "--variance-floor",
                                               "--variance-floor-relative",
                                               "--variance-floor-per-feature",
                                               "--tail-weight",
                                               "--tail-scale",
                                               "--restart-init",
                                               "--kmeans-iterations"};

// What differs between training the two kinds of model, by HMM type.
template <class HmmType>
struct Kind;

template <>
struct Kind<Hmm> {
  static constexpr bool kDensity = false;
  using Observations = std::vector<Sequence>;
  using BaumWelch = BaumWelchOptions;
  using Selection = SelectionOptions;
  static constexpr const char* kEmissions = "B";  // the emission parameters' name in --freeze
  static constexpr const char* kEmissionPseudocount = "B";  // its key in "pseudocounts"
  static constexpr std::optional<double> BaumWelch::*kPseudocount = &BaumWelch::B_pseudocount;
  static constexpr bool BaumWelch::*kFreeze = &BaumWelch::freeze_B;
  static constexpr double TrainArguments::*kPseudocountArgument = &TrainArguments::B_pseudocount;
  static SymbolMirror mirror(const EncoderSpec& encoder) { return encoder.mirror_symbols(); }
  static BaumWelchResult baum_welch(const Hmm& initial, const Observations& sequences,
                                    const BaumWelch& options) {
    return augur::baum_welch(initial, sequences, options);
  }
  static SelectionResult select(const EncoderSpec& encoder, const Observations& sequences,
                                const Selection& options) {
    return select_model(encoder.alphabet_size(), sequences, options);
  }
  static nlohmann::json to_json(const Hmm& hmm) { return hmm_to_json(hmm); }
};

template <>
struct Kind<DensityHmm> {
  static constexpr bool kDensity = true;
  using Observations = std::vector<FeatureSequence>;
  using BaumWelch = DensityBaumWelchOptions;
  using Selection = DensitySelectionOptions;
  static constexpr const char* kEmissions = "emissions";
  static constexpr const char* kEmissionPseudocount = "weights";
  static constexpr std::optional<double> BaumWelch::*kPseudocount = &BaumWelch::weights_pseudocount;
  static constexpr bool BaumWelch::*kFreeze = &BaumWelch::freeze_emissions;
  static constexpr double TrainArguments::*kPseudocountArgument =
      &TrainArguments::weights_pseudocount;
  static FeatureMirror mirror(const EncoderSpec& encoder) { return encoder.mirror_feature_signs(); }
  static DensityBaumWelchResult baum_welch(const DensityHmm& initial, const Observations& sequences,
                                           const BaumWelch& options) {
    return density_baum_welch(initial, sequences, options);
  }
  static DensitySelectionResult select(const EncoderSpec&, const Observations& sequences,
                                       const Selection& options) {
    return select_density_model(sequences, options);
  }
  static nlohmann::json to_json(const DensityHmm& hmm) { return density_hmm_to_json(hmm); }
};

// Refuses the options of the other kind of model, and those of the other mode.
void check_given_options(const TrainArguments& args, bool density, bool from_scratch) {
  for (const std::string& option : density ? kDiscreteOnly : kDensityOnly) {
    if (args.given.count(option) == 0) continue;
    throw CLI::ValidationError(
        option, density ? "is for discrete models, and this is a density model (feature vectors)"
                        : "is for density models (feature sequences), and this is a discrete "
                          "model (symbols)");
  }
  const std::vector<std::string> scratch_only = {"--components", "--restart-init",
                                                 "--kmeans-iterations", "--tail-weight",
                                                 "--tail-scale"};
  for (const std::string& option : scratch_only) {
    if (!from_scratch && args.given.count(option) > 0) {
      throw CLI::ValidationError(option, "is for training from scratch (--states), not --init");
    }
  }
  if (from_scratch && args.given.count("--iterations") > 0) {
    throw CLI::ValidationError("--iterations",
                               "is for --init; from scratch, --max-iterations caps each restart");
  }
}

// --variance-floor-per-feature: "0.5,1e-4,...".
std::vector<double> per_feature_floors(const std::string& text) {
  std::vector<double> floors;
  for (std::size_t start = 0; !text.empty() && start <= text.size();) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string part = text.substr(start, comma - start);
    std::size_t used = 0;
    double value = 0.0;
    try {
      value = std::stod(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (part.empty() || used != part.size()) {
      throw CLI::ValidationError("--variance-floor-per-feature",
                                 "\"" + part +
                                     "\" is not a number (give one per feature, "
                                     "comma-separated)");
    }
    floors.push_back(value);
    start = comma + 1;
  }
  return floors;
}

// The Baum-Welch options shared by both modes: pseudocounts per parameter group, freezing,
// weights, threads, and a density model's variance floor.
template <class HmmType>
void apply_common_options(const TrainArguments& args, std::size_t sequence_count,
                          typename Kind<HmmType>::BaumWelch& options) {
  using K = Kind<HmmType>;
  options.pseudocount = args.pseudocount;
  if (!std::isnan(args.pi_pseudocount)) options.pi_pseudocount = args.pi_pseudocount;
  if (!std::isnan(args.A_pseudocount)) options.A_pseudocount = args.A_pseudocount;
  if (!std::isnan(args.*K::kPseudocountArgument)) {
    options.*K::kPseudocount = args.*K::kPseudocountArgument;
  }
  std::vector<std::string> frozen;
  for (std::size_t start = 0; !args.freeze.empty() && start <= args.freeze.size();) {
    const std::size_t comma = std::min(args.freeze.find(',', start), args.freeze.size());
    frozen.push_back(args.freeze.substr(start, comma - start));
    start = comma + 1;
  }
  for (const std::string& part : frozen) {
    if (part == "pi") {
      options.freeze_pi = true;
    } else if (part == "A") {
      options.freeze_A = true;
    } else if (part == K::kEmissions) {
      options.*K::kFreeze = true;
    } else {
      throw CLI::ValidationError("--freeze", "\"" + part + "\" is not one of pi, A, " +
                                                 K::kEmissions +
                                                 (K::kDensity ? " (a density model)" : ""));
    }
  }
  options.threads = args.threads;
  if constexpr (K::kDensity) {
    if (!std::isnan(args.variance_floor)) options.variance_floor.absolute = args.variance_floor;
    if (!std::isnan(args.variance_floor_relative)) {
      options.variance_floor.relative = args.variance_floor_relative;
    }
    options.variance_floor.per_feature = per_feature_floors(args.variance_floor_per_feature);
  }
  if (args.weights.empty()) return;
  const nlohmann::json json = read_json_file(args.weights);
  if (!json.is_array() || json.size() != sequence_count) {
    throw Error("augur.cli.605", args.weights, "/",
                "expected an array of " + std::to_string(sequence_count) +
                    " weights (one per sequence, in the order of the SEQS files)");
  }
  for (std::size_t s = 0; s < json.size(); ++s) {
    if (!json[s].is_number() || !(json[s].get<double>() >= 0.0)) {
      throw Error("augur.cli.605", args.weights, "/" + std::to_string(s),
                  "expected a number >= 0, found " + json[s].dump());
    }
    options.weights.push_back(json[s].get<double>());
  }
}

// What the options were, for the model's "training" section.
template <class HmmType>
void describe_common_options(const TrainArguments& args,
                             const typename Kind<HmmType>::BaumWelch& options,
                             nlohmann::json& training) {
  using K = Kind<HmmType>;
  training["pseudocount"] = args.pseudocount;
  training["pseudocounts"] = {
      {"pi", options.pi_pseudocount.value_or(options.pseudocount)},
      {"A", options.A_pseudocount.value_or(options.pseudocount)},
      {K::kEmissionPseudocount, (options.*K::kPseudocount).value_or(options.pseudocount)}};
  nlohmann::json frozen = nlohmann::json::array();
  if (options.freeze_pi) frozen.push_back("pi");
  if (options.freeze_A) frozen.push_back("A");
  if (options.*K::kFreeze) frozen.push_back(K::kEmissions);
  if (!frozen.empty()) training["frozen"] = frozen;
  if (!args.weights.empty()) training["weights"] = args.weights;
}

template <class Result>
nlohmann::json training_section(const Result& result, std::size_t sequences,
                                const std::vector<std::string>& files) {
  nlohmann::json training = {{"algorithm", "baum_welch"},
                             {"iterations", result.iterations},
                             {"converged", result.converged},
                             {"sequences", sequences},
                             {"skipped_sequences", result.skipped_sequences},
                             {"data", files},
                             {"loglik_history", json_numbers(result.loglik_history)}};
  if constexpr (std::is_same_v<Result, DensityBaumWelchResult>) {
    const Eigen::VectorXd& floor = result.variance_floor;
    training["variance_floor"] = {
        {"applied", json_numbers(std::vector<double>(floor.data(), floor.data() + floor.size()))}};
  }
  return training;
}

// --init: exactly n iterations from a given model, no restarts.
template <class File>
void run_train_from_init(const TrainArguments& args, const File& model) {
  using HmmType = std::decay_t<decltype(model.hmm)>;
  using K = Kind<HmmType>;
  check_given_options(args, K::kDensity, false);
  if (args.iterations < 0) {
    throw CLI::ValidationError("--iterations", "is required with --init");
  }
  if (args.sequence_files.size() != 1) {
    throw CLI::ValidationError("SEQS", "--init takes exactly one SEQS file");
  }
  if (args.mirror || (model.behavior && model.behavior->mirror_symmetric)) {
    // Baum-Welch on the 2N states would untie the twins; the base model is what gets trained.
    throw CLI::ValidationError("--init", args.init +
                                             " is mirror-tied (or --mirror was given): "
                                             "train it from scratch with --states N --mirror");
  }
  const auto sequences = load_observations(model.hmm, args.sequence_files[0]);
  typename K::BaumWelch options;
  options.max_iterations = args.iterations;
  apply_common_options<HmmType>(args, sequences.size(), options);
  ProgressBar progress(args.iterations);
  options.on_iteration = [&](int k, double loglik) {
    progress.update(k, "log L = " + std::to_string(loglik));
  };
  const auto result = K::baum_welch(model.hmm, sequences, options);
  if (!model.behavior) {
    nlohmann::json out = K::to_json(result.model);
    out["loglik_history"] = json_numbers(result.loglik_history);
    write_output(out, args.out);
    return;
  }
  auto trained = *model.behavior;
  trained.hmm = result.model;
  trained.normalizer.clear();  // it belonged to the old parameters
  trained.training = training_section(result, sequences.size(), args.sequence_files);
  describe_common_options<HmmType>(args, options, trained.training);
  if constexpr (K::kDensity) describe_variance_floor(options, trained.training);
  write_output(behavior_model_to_json(trained), args.out);
}

EncoderSpec parse_encoder_option(const std::string& text) {
  try {
    return parse_encoder_spec(parse_json_text(text, "--encoder"), "/encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
}

// The training sequences of every SEQS file, checked against the encoder (symbols < M; D
// features, or the first file's D without an encoder).
std::vector<Sequence> training_sequences(const TrainArguments& args, const Hmm*,
                                         const std::optional<EncoderSpec>& encoder) {
  std::vector<Sequence> sequences;
  for (const auto& file : args.sequence_files) {
    auto more = symbol_sequences_from_json(read_json_file(file, kMaxSequenceFileBytes), file);
    check_symbols(more, encoder->alphabet_size(), file);
    sequences.insert(sequences.end(), more.begin(), more.end());
  }
  return sequences;
}

std::vector<FeatureSequence> training_sequences(const TrainArguments& args, const DensityHmm*,
                                                const std::optional<EncoderSpec>& encoder) {
  std::vector<FeatureSequence> sequences;
  int dimensions = encoder ? encoder->feature_dimensions() : 0;
  std::string source = "the --encoder's features";
  for (const auto& file : args.sequence_files) {
    auto more = feature_sequences_from_json(read_json_file(file, kMaxSequenceFileBytes), file,
                                            dimensions, source);
    for (const auto& sequence : more) {
      if (sequence.rows() == 0 || dimensions > 0) continue;
      dimensions = static_cast<int>(sequence.cols());
      source = "as in " + file;
    }
    sequences.insert(sequences.end(), more.begin(), more.end());
  }
  return sequences;
}

// --states: training from scratch with seeded restarts; with a range of sizes, the best by
// --select. Writes a behavior model, or a bare density HMM when a density model is trained
// without --encoder.
template <class HmmType>
void train_from_scratch(const TrainArguments& args, const std::optional<EncoderSpec>& encoder) {
  using K = Kind<HmmType>;
  check_given_options(args, K::kDensity, true);
  const auto [min_states, max_states] = parse_range(args.states, "--states");
  const auto [min_components, max_components] = parse_range(args.components, "--components");
  if (args.select != "bic" && args.select != "heldout") {
    throw CLI::ValidationError("--select", "\"" + args.select + "\" is not bic or heldout");
  }
  const bool bare = !encoder.has_value();  // only a density model is trained without one
  if (bare) {
    for (const std::string option : {"--name", "--threshold", "--expected-length", "--mirror"}) {
      if (args.given.count(option) == 0) continue;
      const std::string why = option == "--mirror"
                                  ? "needs to know which features change sign under reflection"
                                  : "makes a behavior model";
      throw CLI::ValidationError(
          option,
          why +
              ", so it needs --encoder: a feature encoder, e.g. "
              "'{\"name\":\"track_features\",\"features\":[\"turn_deg\",\"log_leg_ratio\"]}'");
    }
  }
  auto sequences = training_sequences(args, static_cast<const HmmType*>(nullptr), encoder);
  const auto mirror = bare ? decltype(K::mirror(*encoder)){} : K::mirror(*encoder);
  if (args.mirror) {
    if (mirror.empty()) {
      throw CLI::ValidationError("--mirror", "needs a track encoder; \"" + encoder->name +
                                                 "\" symbols have no mirror image");
    }
    // Both handednesses of a lap become one; mirror_tied() below gives the other back.
    for (auto& sequence : sequences) sequence = canonical_handedness(sequence, mirror);
  }
  typename K::Selection selection;
  selection.min_states = min_states;
  selection.max_states = max_states;
  selection.criterion =
      args.select == "heldout" ? SelectionCriterion::heldout : SelectionCriterion::bic;
  selection.heldout_every = args.heldout_every;
  auto& options = selection.training;
  options.restarts = args.restarts;
  options.seed = args.seed;
  options.baum_welch.max_iterations = args.max_iterations;
  options.baum_welch.tolerance = args.tolerance;
  apply_common_options<HmmType>(args, sequences.size(), options.baum_welch);
  int sizes = max_states - min_states + 1;
  if constexpr (K::kDensity) {
    selection.min_components = min_components;
    selection.max_components = max_components;
    sizes *= max_components - min_components + 1;
    if (args.restart_init != "kmeans" && args.restart_init != "random") {
      throw CLI::ValidationError("--restart-init",
                                 "\"" + args.restart_init + "\" is not kmeans or random");
    }
    options.restart_init =
        args.restart_init == "random" ? DensityRestartInit::random : DensityRestartInit::kmeans;
    options.kmeans_iterations = args.kmeans_iterations;
  }
  ProgressBar progress(args.restarts * sizes);
  int done = 0;
  options.on_restart = [&](int r, double loglik) {
    progress.update(++done, "restart " + std::to_string(r) + ": log L = " + std::to_string(loglik));
  };
  const auto selected = K::select(encoder.value_or(EncoderSpec{}), sequences, selection);
  const auto& result = selected.best;
  nlohmann::json training = training_section(result.best, sequences.size(), args.sequence_files);
  training["restarts"] = args.restarts;
  training["seed"] = args.seed;
  training["best_restart"] = result.best_restart;
  describe_common_options<HmmType>(args, options.baum_welch, training);
  if constexpr (K::kDensity) {
    describe_variance_floor(options.baum_welch, training);
    training["restart_init"] = args.restart_init;
  }
  HmmType hmm = result.best.model;
  if (args.mirror) {
    hmm = mirror_tied(hmm, mirror);
    training["mirror"] = mirror_provenance(selected.best_states);
  }
  if constexpr (K::kDensity) hmm = apply_heavy_tails(hmm, args.tails, training);
  if (sizes > 1) {
    const bool heldout = selection.criterion == SelectionCriterion::heldout;
    training["selection"] = {{"criterion", args.select},
                             {"states", args.states},
                             {"chosen_states", selected.best_states},
                             {"candidates", selection_candidates_json(selected, heldout)}};
    if constexpr (K::kDensity) {
      training["selection"]["components"] = args.components;
      training["selection"]["chosen_components"] = selected.best_components;
    }
    if (heldout) training["selection"]["heldout_sequences"] = selected.heldout;
  }
  if (bare) {
    nlohmann::json out = K::to_json(hmm);
    out["loglik_history"] = json_numbers(result.best.loglik_history);
    write_output(out, args.out);
    return;
  }
  // T_i: the mean length of the training sequences, in events.
  double total_length = 0.0;
  for (const auto& sequence : sequences) {
    total_length += static_cast<double>(observation_count(sequence));
  }
  const double mean_length =
      sequences.empty() ? 1.0 : total_length / static_cast<double>(sequences.size());
  const double expected_length = args.expected_length > 0.0 ? args.expected_length : mean_length;
  std::string name = args.name;
  if (name.empty()) {
    name = args.out.substr(args.out.find_last_of('/') + 1);
    name = name.substr(0, name.find('.'));
  }
  const BehaviorModelOf<HmmType> model{name,           "1.0.0", "trained by augur train",
                                       *encoder,       hmm,     expected_length,
                                       args.threshold, {},      training,
                                       args.mirror};
  const nlohmann::json json = behavior_model_to_json(model);
  // Validate what we are about to write exactly as a loader will.
  any_model_file_from_json(json, args.out);
  write_output(json, args.out);
}

// The kind of model trained from scratch: the encoder's (a feature encoder trains a density
// model), else the data's (feature vectors train a density model, symbols a discrete one with
// the default encoder).
void run_train_from_scratch(const TrainArguments& args) {
  std::optional<EncoderSpec> encoder;
  if (!args.encoder.empty()) encoder = parse_encoder_option(args.encoder);
  const bool density =
      encoder
          ? encoder->feature_based()
          : holds_feature_vectors(read_json_file(args.sequence_files.at(0), kMaxSequenceFileBytes));
  if (density) {
    train_from_scratch<DensityHmm>(args, encoder);
  } else {
    train_from_scratch<Hmm>(args, encoder ? encoder : parse_encoder_option(kDefaultEncoder));
  }
}

}  // namespace

std::pair<int, int> parse_range(const std::string& text, const std::string& option) {
  const std::size_t colon = text.find(':');
  auto number = [&](const std::string& part) {
    std::size_t used = 0;
    int value = 0;
    try {
      value = std::stoi(part, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != part.size() || part.empty() || value < 1) {
      throw CLI::ValidationError(option, "\"" + text + "\" is not N or MIN:MAX with sizes >= 1");
    }
    return value;
  };
  if (colon == std::string::npos) return {number(text), number(text)};
  const int low = number(text.substr(0, colon));
  const int high = number(text.substr(colon + 1));
  if (high < low) throw CLI::ValidationError(option, "\"" + text + "\": MAX is below MIN");
  return {low, high};
}

void register_train_command(CLI::App& app) {
  auto* command = app.add_subcommand(
      "train",
      "Baum-Welch training of a discrete model (symbol sequences) or a density model (feature "
      "sequences).");
  auto args = std::make_shared<TrainArguments>();
  command->add_option("--init", args->init,
                      "start from this model (either kind); runs exactly --iterations");
  command->add_option("--iterations", args->iterations, "with --init: exact iteration count");
  command->add_option("--states", args->states,
                      "from scratch: number of hidden states N, or a range MIN:MAX to select from");
  command
      ->add_option("--select", args->select, "with a range of --states: bic (default) or heldout")
      ->check(CLI::IsMember({"bic", "heldout"}));
  command
      ->add_option("--heldout-every", args->heldout_every,
                   "with --select heldout: every k-th sequence is held out (default 5)")
      ->check(CLI::Range(2, 1000000));
  command->add_option("--pseudocount-pi", args->pi_pseudocount,
                      "pseudocount of π (default --pseudocount)");
  command->add_option("--pseudocount-A", args->A_pseudocount,
                      "pseudocount of A (default --pseudocount)");
  command->add_option("--pseudocount-B", args->B_pseudocount,
                      "discrete: pseudocount of B (default --pseudocount)");
  command->add_option("--freeze", args->freeze,
                      "parameters kept as initialised: pi, A, B (density: pi, A, emissions), "
                      "comma-separated");
  command->add_option("--weights", args->weights,
                      "JSON array of per-sequence weights (>= 0), in the order of the SEQS files");
  command->add_option("--restarts", args->restarts, "from scratch: seeded restarts (best kept)");
  command->add_option("--seed", args->seed, "from scratch: seed of the first restart");
  command->add_option("--max-iterations", args->max_iterations,
                      "from scratch: iteration cap per restart");
  command->add_option("--tolerance", args->tolerance,
                      "from scratch: relative log L improvement to stop at");
  command->add_option("--pseudocount", args->pseudocount,
                      "added to every non-structural expected count (density: of π, A and the "
                      "mixture weights)");
  command->add_option("--threads", args->threads, "worker threads over sequences");
  command->add_option("--name", args->name, "from scratch: model name (default: OUT's stem)");
  command->add_option("--encoder", args->encoder,
                      "from scratch: encoder spec as JSON (default heading_change for symbols; "
                      "a track_features spec trains a density behavior model)");
  command->add_option("--expected-length", args->expected_length,
                      "from scratch: T_i (default: mean length)");
  command->add_option("--threshold", args->threshold, "from scratch: occurring threshold on L");
  command->add_flag("--mirror", args->mirror,
                    "from scratch: a lap and its mirror image score the same (2N mirror-tied "
                    "states; track encoders and track_features only)");
  command->add_option("--components", args->components,
                      "density, from scratch: Gaussians per state K, or a range MIN:MAX to select "
                      "from with the states (default 1)");
  command->add_option("--pseudocount-weights", args->weights_pseudocount,
                      "density: pseudocount of the mixture weights (default --pseudocount)");
  command->add_option("--variance-floor", args->variance_floor,
                      "density: absolute floor of every variance (default 1e-9)");
  command->add_option("--variance-floor-relative", args->variance_floor_relative,
                      "density: floor as a fraction of each feature's pooled data variance "
                      "(default 1e-3; the larger floor wins)");
  command->add_option("--variance-floor-per-feature", args->variance_floor_per_feature,
                      "density: absolute floors, one per feature, comma-separated (in place of "
                      "--variance-floor)");
  command->add_option("--tail-weight", args->tails.weight,
                      "density, from scratch: weight of heavy tails added to every Gaussian after "
                      "training, in [0, 1) (default 0: none; docs/training.md)");
  command->add_option("--tail-scale", args->tails.scale,
                      "density, from scratch: the tails' standard deviation over the Gaussian's, "
                      ">= 1 (default 1)");
  command->add_option("--restart-init", args->restart_init,
                      "density, from scratch: restarts after the first start from kmeans "
                      "(default) or random models");
  command->add_option("--kmeans-iterations", args->kmeans_iterations,
                      "density, from scratch: Lloyd iterations of the k-means initialisation "
                      "(default 50)");
  command
      ->add_option("SEQS", args->sequence_files,
                   "JSON sequence files: symbol sequences, or feature sequences (arrays of "
                   "feature vectors) for a density model")
      ->required();
  command->add_option("-o,--out", args->out, "output model file")->required();
  command->footer(
      "Examples:\n"
      "  augur train --init model.json --iterations 5 seqs.json -o trained.json\n"
      "  augur train --states 6 --restarts 8 --seed 1 square.json more.json -o square.json\n"
      "  augur train --states 2:6 --select bic --restarts 4 square.json -o square.json\n"
      "  augur train --states 4 --components 2 --restarts 4 features.json -o density.json\n"
      "  augur train --states 4 --mirror --encoder "
      "'{\"name\":\"track_features\",\"features\":[\"turn_deg\",\"log_leg_ratio\"]}' \\\n"
      "      features.json -o corners.json\n"
      "The model's kind follows --init's model, else --encoder, else the data: feature "
      "sequences train a density model (a bare one without --encoder).");
  command->callback([command, args] {
    for (const CLI::Option* option : command->get_options()) {
      if (option->count() > 0) args->given.insert(option->get_name());
    }
    check_heavy_tails_options(args->tails);
    if (!args->init.empty() && !args->states.empty()) {
      throw CLI::ValidationError("--init and --states", "choose one");
    }
    if (!args->init.empty()) {
      std::visit([&](const auto& model) { run_train_from_init(*args, model); },
                 read_any_model_file(args->init));
    } else if (!args->states.empty()) {
      run_train_from_scratch(*args);
    } else {
      throw CLI::ValidationError("train", "give --init MODEL --iterations n, or --states N");
    }
  });
}

}  // namespace augur::cli
