// offline_commands.cpp: `augur validate|score|decode|posterior|predict|train|normalize|sample`, on
// files.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/mirror.hpp"
#include "augur/core/model.hpp"
#include "augur/core/normalizer.hpp"
#include "commands.hpp"
#include "training_set.hpp"

namespace augur::cli {
namespace {

// SEQS argument: a JSON array of arrays of 0-based symbol ints.
std::vector<Sequence> load_sequences(const std::string& path) {
  const nlohmann::json json = read_json_file(path, 1024u * 1024u * 1024u);
  if (!json.is_array()) {
    throw Error("augur.cli.601", path, "/",
                "expected an array of sequences (arrays of symbol ints)");
  }
  std::vector<Sequence> sequences;
  sequences.reserve(json.size());
  for (std::size_t s = 0; s < json.size(); ++s) {
    if (!json[s].is_array()) {
      throw Error("augur.cli.601", path, "/" + std::to_string(s),
                  "expected an array of symbol ints");
    }
    Sequence sequence;
    sequence.reserve(json[s].size());
    for (std::size_t t = 0; t < json[s].size(); ++t) {
      const auto& symbol = json[s][t];
      if (!symbol.is_number_integer() || symbol.get<long long>() < 0 ||
          symbol.get<long long>() > 1000000) {
        throw Error("augur.cli.602", path, "/" + std::to_string(s) + "/" + std::to_string(t),
                    "expected a symbol int >= 0, found " + symbol.dump());
      }
      sequence.push_back(symbol.get<int>());
    }
    sequences.push_back(std::move(sequence));
  }
  return sequences;
}

void check_symbols(const std::vector<Sequence>& sequences, int num_symbols,
                   const std::string& path) {
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    for (std::size_t t = 0; t < sequences[s].size(); ++t) {
      if (sequences[s][t] >= num_symbols) {
        throw Error("augur.cli.603", path, "/" + std::to_string(s) + "/" + std::to_string(t),
                    "symbol " + std::to_string(sequences[s][t]) + " is out of range, expected 0.." +
                        std::to_string(num_symbols - 1) + " (M = " + std::to_string(num_symbols) +
                        ")");
      }
    }
  }
}

void write_output(const nlohmann::json& json, const std::string& out_path) {
  const std::string text = dump_json(json, out_path.empty() ? -1 : 1) + "\n";
  if (out_path.empty()) {
    std::cout << text;
    return;
  }
  std::ofstream out(out_path, std::ios::binary);
  if (!out) throw Error("augur.cli.604", out_path, "", "cannot open for writing");
  out << text;
  if (!out) throw Error("augur.cli.604", out_path, "", "write failed");
}

// A one-line progress bar on stderr, only when stderr is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(int total) : total_(total), enabled_(isatty(STDERR_FILENO) == 1) {}
  ~ProgressBar() {
    if (enabled_ && drawn_) std::fputs("\n", stderr);
  }
  void update(int done, const std::string& note) {
    if (!enabled_) return;
    const int width = 30;
    const int filled = total_ > 0 ? width * done / total_ : width;
    std::fprintf(stderr, "\r[%-*s] %d/%d %s\x1b[K", width, std::string(filled, '#').c_str(), done,
                 total_, note.c_str());
    std::fflush(stderr);
    drawn_ = true;
  }

 private:
  int total_;
  bool enabled_;
  bool drawn_ = false;
};

int run_validate(const std::vector<std::string>& files) {
  int bad = 0;
  for (const auto& file : files) {
    try {
      read_model_file(file);
    } catch (const Error& e) {
      std::cout << e.what() << "\n";
      ++bad;
    }
  }
  return bad == 0 ? 0 : 1;
}

void run_score(const std::string& model_path, const std::string& sequences_path, bool summary) {
  const ModelFile model = read_model_file(model_path);
  const auto sequences = load_sequences(sequences_path);
  check_symbols(sequences, model.hmm.num_symbols(), sequences_path);
  const std::vector<double> log_p = log_likelihoods(model.hmm, sequences);
  nlohmann::json out = {{"loglik", json_numbers(log_p)}};
  if (summary) {
    double total = 0.0;
    std::size_t observations = 0, impossible = 0;
    for (std::size_t s = 0; s < sequences.size(); ++s) {
      observations += sequences[s].size();
      if (std::isinf(log_p[s])) {
        ++impossible;
      } else {
        total += log_p[s];
      }
    }
    const int parameters = free_parameters(model.hmm);
    // With any impossible sequence the data's log-likelihood is -inf (null), reported as such.
    const double data_log_p = impossible > 0 ? -std::numeric_limits<double>::infinity() : total;
    const double per_observation =
        observations > 0 ? data_log_p / static_cast<double>(observations) : 0.0;
    out["summary"] = {
        {"sequences", sequences.size()},
        {"observations", observations},
        {"impossible_sequences", impossible},
        {"loglik", json_number(data_log_p)},
        {"loglik_per_observation", json_number(per_observation)},
        {"parameters", parameters},
        {"aic", json_number(-2.0 * data_log_p + 2.0 * parameters)},
        {"bic", json_number(-2.0 * data_log_p +
                            parameters * std::log(std::max<double>(
                                             1.0, static_cast<double>(observations))))}};
  }
  write_output(out, "");
}

void run_posterior(const std::string& model_path, const std::string& sequences_path) {
  const ModelFile model = read_model_file(model_path);
  const auto sequences = load_sequences(sequences_path);
  check_symbols(sequences, model.hmm.num_symbols(), sequences_path);
  const std::vector<double> log_p = log_likelihoods(model.hmm, sequences);
  nlohmann::json results = nlohmann::json::array();
  for (std::size_t s = 0; s < sequences.size(); ++s) {
    const Eigen::MatrixXd gamma = posterior_states(model.hmm, sequences[s]);
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index t = 0; t < gamma.rows(); ++t) {
      std::vector<double> row;
      for (Eigen::Index i = 0; i < gamma.cols(); ++i) row.push_back(gamma(t, i));
      rows.push_back(json_numbers(row));
    }
    results.push_back(
        {{"logp", json_number(log_p[s])}, {"gamma", rows}, {"map", posterior_decode(gamma)}});
  }
  write_output({{"posterior", results}}, "");
}

void run_predict(const std::string& model_path, const std::string& sequences_path, int steps) {
  const ModelFile model = read_model_file(model_path);
  const auto sequences = load_sequences(sequences_path);
  check_symbols(sequences, model.hmm.num_symbols(), sequences_path);
  nlohmann::json results = nlohmann::json::array();
  for (const auto& sequence : sequences) {
    const Eigen::MatrixXd next = predict_symbols(model.hmm, sequence, steps);
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index k = 0; k < next.rows(); ++k) {
      std::vector<double> row;
      for (Eigen::Index o = 0; o < next.cols(); ++o) row.push_back(next(k, o));
      rows.push_back(json_numbers(row));
    }
    results.push_back({{"after", sequence.size()}, {"next", rows}});
  }
  write_output({{"predict", results}}, "");
}

void run_decode(const std::string& model_path, const std::string& sequences_path) {
  const ModelFile model = read_model_file(model_path);
  const auto sequences = load_sequences(sequences_path);
  check_symbols(sequences, model.hmm.num_symbols(), sequences_path);
  nlohmann::json results = nlohmann::json::array();
  for (const auto& sequence : sequences) {
    const ViterbiResult result = viterbi(model.hmm, sequence);
    results.push_back({{"path", result.path}, {"logp", json_number(result.log_probability)}});
  }
  write_output({{"viterbi", results}}, "");
}

struct TrainArguments {
  std::string init;
  int iterations = -1;
  std::string states;  // "N" or "MIN:MAX"
  std::string select = "bic";
  int heldout_every = 5;
  double pi_pseudocount = std::nan("");  // NaN: not given, --pseudocount applies
  double A_pseudocount = std::nan("");
  double B_pseudocount = std::nan("");
  std::string freeze;  // comma-separated: pi, A, B
  std::string weights;
  int restarts = 1;
  std::uint64_t seed = 1;
  double tolerance = 1e-6;
  int max_iterations = 500;
  double pseudocount = 0.0;
  int threads = 1;
  std::string name;
  std::string encoder = R"({"name": "heading_change"})";
  double expected_length = 0.0;
  double threshold = 0.5;
  bool mirror = false;  // mirror-tied states (docs/model-format.md, "Mirror symmetry")
  std::vector<std::string> sequence_files;
  std::string out;
};

// The Baum-Welch options shared by both modes: pseudocounts per matrix, freezing, weights.
void apply_common_options(const TrainArguments& args, std::size_t sequence_count,
                          BaumWelchOptions& options) {
  options.pseudocount = args.pseudocount;
  if (!std::isnan(args.pi_pseudocount)) options.pi_pseudocount = args.pi_pseudocount;
  if (!std::isnan(args.A_pseudocount)) options.A_pseudocount = args.A_pseudocount;
  if (!std::isnan(args.B_pseudocount)) options.B_pseudocount = args.B_pseudocount;
  std::vector<std::string> frozen;
  for (std::size_t start = 0; !args.freeze.empty() && start <= args.freeze.size();) {
    const std::size_t comma = std::min(args.freeze.find(',', start), args.freeze.size());
    frozen.push_back(args.freeze.substr(start, comma - start));
    start = comma + 1;
  }
  for (const std::string& matrix : frozen) {
    if (matrix == "pi") {
      options.freeze_pi = true;
    } else if (matrix == "A") {
      options.freeze_A = true;
    } else if (matrix == "B") {
      options.freeze_B = true;
    } else {
      throw CLI::ValidationError("--freeze", "\"" + matrix + "\" is not one of pi, A, B");
    }
  }
  options.threads = args.threads;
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
void describe_common_options(const TrainArguments& args, const BaumWelchOptions& options,
                             nlohmann::json& training) {
  training["pseudocount"] = args.pseudocount;
  training["pseudocounts"] = {{"pi", options.pi_pseudocount.value_or(options.pseudocount)},
                              {"A", options.A_pseudocount.value_or(options.pseudocount)},
                              {"B", options.B_pseudocount.value_or(options.pseudocount)}};
  nlohmann::json frozen = nlohmann::json::array();
  if (options.freeze_pi) frozen.push_back("pi");
  if (options.freeze_A) frozen.push_back("A");
  if (options.freeze_B) frozen.push_back("B");
  if (!frozen.empty()) training["frozen"] = frozen;
  if (!args.weights.empty()) training["weights"] = args.weights;
}

nlohmann::json training_section(const BaumWelchResult& result, std::size_t sequences,
                                const std::vector<std::string>& files) {
  return {{"algorithm", "baum_welch"},
          {"iterations", result.iterations},
          {"converged", result.converged},
          {"sequences", sequences},
          {"skipped_sequences", result.skipped_sequences},
          {"data", files},
          {"loglik_history", json_numbers(result.loglik_history)}};
}

// --init: exactly n iterations from a given model, no restarts.
void run_train_from_init(const TrainArguments& args) {
  if (args.iterations < 0) {
    throw CLI::ValidationError("--iterations", "is required with --init");
  }
  if (args.sequence_files.size() != 1) {
    throw CLI::ValidationError("SEQS", "--init takes exactly one SEQS file");
  }
  const ModelFile model = read_model_file(args.init);
  if (args.mirror || (model.behavior && model.behavior->mirror_symmetric)) {
    // Baum-Welch on the 2N states would untie the twins; the base model is what gets trained.
    throw CLI::ValidationError("--init", args.init +
                                             " is mirror-tied (or --mirror was given): "
                                             "train it from scratch with --states N --mirror");
  }
  const auto sequences = load_sequences(args.sequence_files[0]);
  check_symbols(sequences, model.hmm.num_symbols(), args.sequence_files[0]);
  BaumWelchOptions options;
  options.max_iterations = args.iterations;
  apply_common_options(args, sequences.size(), options);
  ProgressBar progress(args.iterations);
  options.on_iteration = [&](int k, double loglik) {
    progress.update(k, "log L = " + std::to_string(loglik));
  };
  const BaumWelchResult result = baum_welch(model.hmm, sequences, options);
  if (!model.behavior) {
    nlohmann::json out = hmm_to_json(result.model);
    out["loglik_history"] = json_numbers(result.loglik_history);
    write_output(out, args.out);
    return;
  }
  BehaviorModel trained = *model.behavior;
  trained.hmm = result.model;
  trained.normalizer.clear();  // it belonged to the old parameters
  trained.training = training_section(result, sequences.size(), args.sequence_files);
  describe_common_options(args, options, trained.training);
  write_output(behavior_model_to_json(trained), args.out);
}

// "N" or "MIN:MAX" for --states.
std::pair<int, int> parse_states(const std::string& text) {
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
      throw CLI::ValidationError("--states",
                                 "\"" + text + "\" is not N or MIN:MAX with sizes >= 1");
    }
    return value;
  };
  if (colon == std::string::npos) return {number(text), number(text)};
  const int low = number(text.substr(0, colon));
  const int high = number(text.substr(colon + 1));
  if (high < low) throw CLI::ValidationError("--states", "\"" + text + "\": MAX is below MIN");
  return {low, high};
}

// --states: training from scratch with seeded restarts, giving a behavior model; with a range of
// sizes, the best by --select.
void run_train_from_scratch(const TrainArguments& args) {
  const auto [min_states, max_states] = parse_states(args.states);
  if (args.select != "bic" && args.select != "heldout") {
    throw CLI::ValidationError("--select", "\"" + args.select + "\" is not bic or heldout");
  }
  EncoderSpec encoder;
  try {
    encoder = parse_encoder_spec(parse_json_text(args.encoder, "--encoder"), "/encoder");
  } catch (const Error& e) {
    throw Error(e.id(), "--encoder", e.location(), e.rule());
  }
  std::vector<Sequence> sequences;
  for (const auto& file : args.sequence_files) {
    auto more = load_sequences(file);
    check_symbols(more, encoder.alphabet_size(), file);
    sequences.insert(sequences.end(), more.begin(), more.end());
  }
  const SymbolMirror mirror = encoder.mirror_symbols();
  if (args.mirror) {
    if (mirror.empty()) {
      throw CLI::ValidationError("--mirror", "needs a track encoder; \"" + encoder.name +
                                                 "\" symbols have no mirror image");
    }
    // Both handednesses of a lap become one; mirror_tied() below gives the other back.
    for (auto& sequence : sequences) sequence = canonical_handedness(sequence, mirror);
  }
  SelectionOptions selection;
  selection.min_states = min_states;
  selection.max_states = max_states;
  selection.criterion =
      args.select == "heldout" ? SelectionCriterion::heldout : SelectionCriterion::bic;
  selection.heldout_every = args.heldout_every;
  TrainingOptions& options = selection.training;
  options.restarts = args.restarts;
  options.seed = args.seed;
  options.baum_welch.max_iterations = args.max_iterations;
  options.baum_welch.tolerance = args.tolerance;
  apply_common_options(args, sequences.size(), options.baum_welch);
  const int sizes = max_states - min_states + 1;
  ProgressBar progress(args.restarts * sizes);
  int done = 0;
  options.on_restart = [&](int r, double loglik) {
    progress.update(++done, "restart " + std::to_string(r) + ": log L = " + std::to_string(loglik));
  };
  const SelectionResult selected = select_model(encoder.alphabet_size(), sequences, selection);
  const TrainingResult& result = selected.best;
  // T_i: the mean length of the training sequences, in events.
  double total_length = 0.0;
  for (const auto& sequence : sequences) total_length += static_cast<double>(sequence.size());
  const double mean_length =
      sequences.empty() ? 1.0 : total_length / static_cast<double>(sequences.size());
  std::string name = args.name;
  if (name.empty()) {
    name = args.out.substr(args.out.find_last_of('/') + 1);
    name = name.substr(0, name.find('.'));
  }
  BehaviorModel model{name,
                      "1.0.0",
                      "trained by augur train",
                      encoder,
                      result.best.model,
                      args.expected_length > 0.0 ? args.expected_length : mean_length,
                      args.threshold,
                      {},
                      training_section(result.best, sequences.size(), args.sequence_files)};
  model.training["restarts"] = args.restarts;
  model.training["seed"] = args.seed;
  model.training["best_restart"] = result.best_restart;
  describe_common_options(args, options.baum_welch, model.training);
  if (args.mirror) {
    model.hmm = mirror_tied(model.hmm, mirror);
    model.mirror_symmetric = true;
    model.training["mirror"] = mirror_provenance(selected.best_states);
  }
  if (sizes > 1) {
    const nlohmann::json candidates =
        selection_candidates_json(selected, selection.criterion == SelectionCriterion::heldout);
    model.training["selection"] = {{"criterion", args.select},
                                   {"states", args.states},
                                   {"chosen_states", selected.best_states},
                                   {"candidates", candidates}};
    if (selection.criterion == SelectionCriterion::heldout) {
      model.training["selection"]["heldout_sequences"] = selected.heldout;
    }
  }
  // Validate what we are about to write exactly as a loader will.
  behavior_model_from_json(behavior_model_to_json(model), args.out);
  write_output(behavior_model_to_json(model), args.out);
}

void run_normalize(const std::string& model_path, int length, std::size_t node_budget) {
  const ModelFile model = read_model_file(model_path);
  NormalizerOptions options;
  options.node_budget = node_budget;
  const auto bounds = compute_normalizer(model.hmm, static_cast<std::size_t>(length), options);
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t t = 0; t < bounds.size(); ++t) {
    rows.push_back(
        {{"t", t + 1},
         {"log_max", json_number(bounds[t].exact ? bounds[t].log_lower : bounds[t].log_upper)},
         {"log_lower", json_number(bounds[t].log_lower)},
         {"log_upper", json_number(bounds[t].log_upper)},
         {"exact", bounds[t].exact}});
  }
  write_output({{"normalizer", rows}}, "");
}

void run_sample(const std::string& model_path, int count, int length, std::uint64_t seed) {
  const ModelFile model = read_model_file(model_path);
  nlohmann::json sequences = nlohmann::json::array();
  for (const auto& sampled : sample(model.hmm, count, length, seed))
    sequences.push_back(sampled.symbols);
  write_output(sequences, "");
}

}  // namespace

void register_offline_commands(CLI::App& app) {
  {
    auto* command =
        app.add_subcommand("validate", "Check behavior model files; one line per bad file.");
    auto files = std::make_shared<std::vector<std::string>>();
    command->add_option("FILE", *files, "model files (behavior models or bare HMMs)")->required();
    command->footer(
        "Example:\n  augur validate plugins/models/*.json\n"
        "Prints `file: json-path: rule [id]` per bad file; exit 1 if any is bad.");
    command->callback([files] {
      const int code = run_validate(*files);
      if (code != 0) throw CLI::RuntimeError(code);
    });
  }
  {
    auto* command = app.add_subcommand("score", "Forward log-likelihood of each sequence.");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    command->add_option("MODEL", *model, "behavior model or bare HMM JSON")->required();
    command->add_option("SEQS", *seqs, "JSON array of arrays of 0-based symbols")->required();
    auto summary = std::make_shared<bool>(false);
    command->add_flag("--summary", *summary,
                      "also print totals: observations, log L, log L per observation, free "
                      "parameters, AIC and BIC");
    command->footer(
        "Example:\n  augur score model.json seqs.json\n  {\"loglik\":[-3.3164886537352007,null]}");
    command->callback([model, seqs, summary] { run_score(*model, *seqs, *summary); });
  }
  {
    auto* command = app.add_subcommand(
        "posterior", "Per-step state posteriors γ_t(i) and the MAP state of each step.");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    command->add_option("MODEL", *model, "behavior model or bare HMM JSON")->required();
    command->add_option("SEQS", *seqs, "JSON array of arrays of 0-based symbols")->required();
    command->footer(
        "Example:\n  augur posterior model.json seqs.json\n"
        "  {\"posterior\":[{\"logp\":-2.1,\"gamma\":[[0.9,0.1],...],\"map\":[0,...]}]}");
    command->callback([model, seqs] { run_posterior(*model, *seqs); });
  }
  {
    auto* command = app.add_subcommand(
        "predict", "Distribution of each of the next k symbols after each sequence.");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    auto steps = std::make_shared<int>(1);
    command->add_option("MODEL", *model, "behavior model or bare HMM JSON")->required();
    command->add_option("SEQS", *seqs, "JSON array of arrays of 0-based symbols")->required();
    command->add_option("--steps", *steps, "k: how many symbols ahead")
        ->check(CLI::Range(0, 100000));
    command->footer(
        "Example:\n  augur predict model.json seqs.json --steps 2\n"
        "  {\"predict\":[{\"after\":3,\"next\":[[0.5,0.3,0.2],[0.4,0.35,0.25]]}]}");
    command->callback([model, seqs, steps] { run_predict(*model, *seqs, *steps); });
  }
  {
    auto* command =
        app.add_subcommand("decode", "Viterbi path of each sequence (ties to the lowest state).");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    command->add_option("MODEL", *model)->required();
    command->add_option("SEQS", *seqs)->required();
    command->footer(
        "Example:\n  augur decode model.json seqs.json\n  "
        "{\"viterbi\":[{\"path\":[0,0,1],\"logp\":-4.19}]}");
    command->callback([model, seqs] { run_decode(*model, *seqs); });
  }
  {
    auto* command = app.add_subcommand("train", "Baum-Welch training.");
    auto args = std::make_shared<TrainArguments>();
    command->add_option("--init", args->init, "start from this model; runs exactly --iterations");
    command->add_option("--iterations", args->iterations, "with --init: exact iteration count");
    command->add_option(
        "--states", args->states,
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
                        "pseudocount of B (default --pseudocount)");
    command->add_option("--freeze", args->freeze,
                        "matrices kept as initialised: pi, A, B (comma-separated)");
    command->add_option(
        "--weights", args->weights,
        "JSON array of per-sequence weights (>= 0), in the order of the SEQS files");
    command->add_option("--restarts", args->restarts,
                        "from scratch: seeded random restarts (best kept)");
    command->add_option("--seed", args->seed, "from scratch: seed of the first restart");
    command->add_option("--max-iterations", args->max_iterations,
                        "from scratch: iteration cap per restart");
    command->add_option("--tolerance", args->tolerance,
                        "from scratch: relative log L improvement to stop at");
    command->add_option("--pseudocount", args->pseudocount,
                        "added to every non-structural expected count");
    command->add_option("--threads", args->threads, "worker threads over sequences");
    command->add_option("--name", args->name, "from scratch: model name (default: OUT's stem)");
    command->add_option("--encoder", args->encoder, "from scratch: encoder spec as JSON");
    command->add_option("--expected-length", args->expected_length,
                        "from scratch: T_i (default: mean length)");
    command->add_option("--threshold", args->threshold, "from scratch: occurring threshold on L");
    command->add_flag("--mirror", args->mirror,
                      "from scratch: a lap and its mirror image score the same (2N mirror-tied "
                      "states; track encoders only)");
    command->add_option("SEQS", args->sequence_files, "JSON sequence files")->required();
    command->add_option("-o,--out", args->out, "output model file")->required();
    command->footer(
        "Examples:\n"
        "  augur train --init model.json --iterations 5 seqs.json -o trained.json\n"
        "  augur train --states 6 --restarts 8 --seed 1 square.json more.json -o square.json\n"
        "  augur train --states 2:6 --select bic --restarts 4 square.json -o square.json");
    command->callback([args] {
      if (!args->init.empty() && !args->states.empty()) {
        throw CLI::ValidationError("--init and --states", "choose one");
      }
      if (!args->init.empty()) {
        run_train_from_init(*args);
      } else if (!args->states.empty()) {
        run_train_from_scratch(*args);
      } else {
        throw CLI::ValidationError("train", "give --init MODEL --iterations n, or --states N");
      }
    });
  }
  {
    auto* command =
        app.add_subcommand("normalize", "max_O P(O_1..t) for t = 1..T, exact or bounded.");
    auto model = std::make_shared<std::string>();
    auto length = std::make_shared<int>(0);
    auto budget = std::make_shared<std::size_t>(NormalizerOptions{}.node_budget);
    command->add_option("MODEL", *model)->required();
    command->add_option("--length", *length, "T")->required()->check(CLI::Range(1, 100000));
    command->add_option("--node-budget", *budget, "search nodes per t before returning bounds");
    command->footer(
        "Example:\n  augur normalize model.json --length 3\n"
        "  "
        "{\"normalizer\":[{\"t\":1,\"log_max\":-0.51,\"log_lower\":-0.51,\"log_upper\":-0.51,"
        "\"exact\":true},...]}");
    command->callback([model, length, budget] { run_normalize(*model, *length, *budget); });
  }
  {
    auto* command = app.add_subcommand("sample", "Seeded sampling of symbol sequences.");
    auto model = std::make_shared<std::string>();
    auto count = std::make_shared<int>(1);
    auto length = std::make_shared<int>(10);
    auto seed = std::make_shared<std::uint64_t>(1);
    command->add_option("MODEL", *model)->required();
    command->add_option("--count", *count)->required()->check(CLI::Range(0, 10000000));
    command->add_option("--length", *length)->required()->check(CLI::Range(0, 10000000));
    command->add_option("--seed", *seed)->required();
    command->footer(
        "Example:\n  augur sample model.json --count 2 --length 3 --seed 7\n  [[0,2,2],[1,1,0]]");
    command->callback([model, count, length, seed] { run_sample(*model, *count, *length, *seed); });
  }
}

}  // namespace augur::cli
