// offline_commands.cpp: `augur validate|score|decode|posterior|predict|normalize|sample`, on
// files, for discrete and density models alike (`train` is in train_command.cpp).
#include <cmath>
#include <iostream>
#include <limits>
#include <type_traits>
#include <variant>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/density_algorithms.hpp"
#include "augur/core/density_training.hpp"
#include "augur/core/density_normalizer.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"
#include "augur/core/normalizer.hpp"
#include "commands.hpp"
#include "offline_io.hpp"

namespace augur::cli {
namespace {

nlohmann::json rows_json(const Eigen::MatrixXd& matrix) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < matrix.rows(); ++r) {
    std::vector<double> row;
    for (Eigen::Index c = 0; c < matrix.cols(); ++c) row.push_back(matrix(r, c));
    rows.push_back(json_numbers(row));
  }
  return rows;
}

// Runs `command(hmm, sequences)` on MODEL's HMM (of either kind) and SEQS read for it: the one
// place the offline commands tell the kinds apart.
template <class Command>
void with_model_and_sequences(const std::string& model_path, const std::string& sequences_path,
                              Command&& command) {
  std::visit(
      [&](const auto& model) { command(model.hmm, load_observations(model.hmm, sequences_path)); },
      read_any_model_file(model_path));
}

int run_validate(const std::vector<std::string>& files) {
  int bad = 0;
  for (const auto& file : files) {
    try {
      read_any_model_file(file);
    } catch (const Error& e) {
      std::cout << e.what() << "\n";
      ++bad;
    }
  }
  return bad == 0 ? 0 : 1;
}

void run_score(const std::string& model_path, const std::string& sequences_path, bool summary) {
  with_model_and_sequences(model_path, sequences_path, [&](const auto& hmm, const auto& sequences) {
    const std::vector<double> log_p = log_likelihoods(hmm, sequences);
    nlohmann::json out = {{"loglik", json_numbers(log_p)}};
    if (summary) {
      double total = 0.0;
      std::size_t observations = 0, impossible = 0;
      for (std::size_t s = 0; s < sequences.size(); ++s) {
        observations += observation_count(sequences[s]);
        if (std::isinf(log_p[s])) {
          ++impossible;
        } else {
          total += log_p[s];
        }
      }
      const int parameters = free_parameters(hmm);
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
  });
}

void run_posterior(const std::string& model_path, const std::string& sequences_path) {
  with_model_and_sequences(model_path, sequences_path, [&](const auto& hmm, const auto& sequences) {
    const std::vector<double> log_p = log_likelihoods(hmm, sequences);
    nlohmann::json results = nlohmann::json::array();
    for (std::size_t s = 0; s < sequences.size(); ++s) {
      const Eigen::MatrixXd gamma = posterior_states(hmm, sequences[s]);
      results.push_back({{"logp", json_number(log_p[s])},
                         {"gamma", rows_json(gamma)},
                         {"map", posterior_decode(gamma)}});
    }
    write_output({{"posterior", results}}, "");
  });
}

// What the model expects after a sequence, k = 1..steps ahead: the symbols' distribution for a
// discrete model; the states' distribution and the predictive mean and variance of each feature
// for a density model.
nlohmann::json prediction_json(const Hmm& hmm, const Sequence& sequence, int steps) {
  return {{"after", sequence.size()}, {"next", rows_json(predict_symbols(hmm, sequence, steps))}};
}

nlohmann::json prediction_json(const DensityHmm& hmm, const FeatureSequence& sequence, int steps) {
  const FeaturePrediction next = predict_features(hmm, sequence, steps);
  return {{"after", sequence.rows()},
          {"states", rows_json(next.states)},
          {"mean", rows_json(next.mean)},
          {"variance", rows_json(next.variance)}};
}

void run_predict(const std::string& model_path, const std::string& sequences_path, int steps) {
  with_model_and_sequences(model_path, sequences_path, [&](const auto& hmm, const auto& sequences) {
    nlohmann::json results = nlohmann::json::array();
    for (const auto& sequence : sequences) results.push_back(prediction_json(hmm, sequence, steps));
    write_output({{"predict", results}}, "");
  });
}

void run_decode(const std::string& model_path, const std::string& sequences_path) {
  with_model_and_sequences(model_path, sequences_path, [&](const auto& hmm, const auto& sequences) {
    nlohmann::json results = nlohmann::json::array();
    for (const auto& sequence : sequences) {
      const ViterbiResult result = viterbi(hmm, sequence);
      results.push_back({{"path", result.path}, {"logp", json_number(result.log_probability)}});
    }
    write_output({{"viterbi", results}}, "");
  });
}

void run_normalize(const std::string& model_path, int length, std::size_t node_budget) {
  const AnyModelFile any = read_any_model_file(model_path);
  std::vector<NormalizerBound> bounds;
  if (const auto* density = std::get_if<DensityModelFile>(&any)) {
    bounds = compute_density_normalizer(density->hmm, static_cast<std::size_t>(length));
  } else {
    NormalizerOptions options;
    options.node_budget = node_budget;
    bounds =
        compute_normalizer(std::get<ModelFile>(any).hmm, static_cast<std::size_t>(length), options);
  }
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

// Sampled sequences in the format the commands read back: symbol or feature sequences.
nlohmann::json samples_json(const std::vector<SampledSequence>& samples) {
  nlohmann::json sequences = nlohmann::json::array();
  for (const auto& sampled : samples) sequences.push_back(sampled.symbols);
  return sequences;
}

nlohmann::json samples_json(const std::vector<SampledFeatures>& samples) {
  std::vector<FeatureSequence> sequences;
  for (const auto& sampled : samples) sequences.push_back(sampled.observations);
  return feature_sequences_to_json(sequences);
}

void run_sample(const std::string& model_path, int count, int length, std::uint64_t seed) {
  std::visit(
      [&](const auto& model) {
        write_output(samples_json(sample(model.hmm, count, length, seed)), "");
      },
      read_any_model_file(model_path));
}

constexpr const char* kModelHelp =
    "behavior model or bare HMM JSON, discrete ({\"pi\",\"A\",\"B\"}) or density "
    "({\"pi\",\"A\",\"emissions\"})";
constexpr const char* kSequencesHelp =
    "JSON array of sequences: arrays of 0-based symbols (discrete MODEL) or of feature vectors, "
    "arrays of D numbers (density MODEL)";

}  // namespace

void register_offline_commands(CLI::App& app) {
  {
    auto* command =
        app.add_subcommand("validate", "Check behavior model files; one line per bad file.");
    auto files = std::make_shared<std::vector<std::string>>();
    command
        ->add_option("FILE", *files,
                     "model files (behavior models or bare HMMs, discrete or density)")
        ->required();
    command->footer(
        "Example:\n  augur validate plugins/models/*.json\n"
        "Prints `file: json-path: rule [id]` per bad file; exit 1 if any is bad.");
    command->callback([files] {
      const int code = run_validate(*files);
      if (code != 0) throw CLI::RuntimeError(code);
    });
  }
  {
    auto* command = app.add_subcommand(
        "score", "Forward log-likelihood (a density model: log-density) of each sequence.");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    command->add_option("MODEL", *model, kModelHelp)->required();
    command->add_option("SEQS", *seqs, kSequencesHelp)->required();
    auto summary = std::make_shared<bool>(false);
    command->add_flag("--summary", *summary,
                      "also print totals: observations, log L, log L per observation, free "
                      "parameters, AIC and BIC");
    command->footer(
        "Examples:\n  augur score model.json seqs.json\n  {\"loglik\":[-3.3164886537352007,null]}\n"
        "  augur score corners.json features.json   # [[[90.1,0.02],[-89.5,0.0]],...]");
    command->callback([model, seqs, summary] { run_score(*model, *seqs, *summary); });
  }
  {
    auto* command = app.add_subcommand(
        "posterior", "Per-step state posteriors γ_t(i) and the MAP state of each step.");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    command->add_option("MODEL", *model, kModelHelp)->required();
    command->add_option("SEQS", *seqs, kSequencesHelp)->required();
    command->footer(
        "Example:\n  augur posterior model.json seqs.json\n"
        "  {\"posterior\":[{\"logp\":-2.1,\"gamma\":[[0.9,0.1],...],\"map\":[0,...]}]}");
    command->callback([model, seqs] { run_posterior(*model, *seqs); });
  }
  {
    auto* command = app.add_subcommand(
        "predict",
        "What the model expects k steps after each sequence: the symbols' distribution (density: "
        "the states', and each feature's predictive mean and variance).");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    auto steps = std::make_shared<int>(1);
    command->add_option("MODEL", *model, kModelHelp)->required();
    command->add_option("SEQS", *seqs, kSequencesHelp)->required();
    command->add_option("--steps", *steps, "k: how many observations ahead")
        ->check(CLI::Range(0, 100000));
    command->footer(
        "Examples:\n  augur predict model.json seqs.json --steps 2\n"
        "  {\"predict\":[{\"after\":3,\"next\":[[0.5,0.3,0.2],[0.4,0.35,0.25]]}]}\n"
        "  augur predict density.json features.json --steps 1\n"
        "  {\"predict\":[{\"after\":4,\"states\":[[0.9,0.1]],\"mean\":[[88.2,0.01]],"
        "\"variance\":[[310.5,0.02]]}]}");
    command->callback([model, seqs, steps] { run_predict(*model, *seqs, *steps); });
  }
  {
    auto* command =
        app.add_subcommand("decode", "Viterbi path of each sequence (ties to the lowest state).");
    auto model = std::make_shared<std::string>();
    auto seqs = std::make_shared<std::string>();
    command->add_option("MODEL", *model, kModelHelp)->required();
    command->add_option("SEQS", *seqs, kSequencesHelp)->required();
    command->footer(
        "Example:\n  augur decode model.json seqs.json\n  "
        "{\"viterbi\":[{\"path\":[0,0,1],\"logp\":-4.19}]}");
    command->callback([model, seqs] { run_decode(*model, *seqs); });
  }
  register_train_command(app);
  {
    auto* command = app.add_subcommand(
        "normalize",
        "max_O P(O_1..t) (of a density model: max_O p(O_1..t)) for t = 1..T, exact or bounded.");
    auto model = std::make_shared<std::string>();
    auto length = std::make_shared<int>(0);
    auto budget = std::make_shared<std::size_t>(NormalizerOptions{}.node_budget);
    command->add_option("MODEL", *model, kModelHelp)->required();
    command->add_option("--length", *length, "T")->required()->check(CLI::Range(1, 100000));
    command->add_option("--node-budget", *budget,
                        "search nodes per t before returning bounds (discrete models)");
    command->footer(
        "Example:\n  augur normalize model.json --length 3\n"
        "  "
        "{\"normalizer\":[{\"t\":1,\"log_max\":-0.51,\"log_lower\":-0.51,\"log_upper\":-0.51,"
        "\"exact\":true},...]}\n"
        "A density model's bounds are of its density (docs/density-normalizer.md); they may be > 0.");
    command->callback([model, length, budget] { run_normalize(*model, *length, *budget); });
  }
  {
    auto* command = app.add_subcommand(
        "sample", "Seeded sampling of symbol sequences, or of feature sequences (density MODEL).");
    auto model = std::make_shared<std::string>();
    auto count = std::make_shared<int>(1);
    auto length = std::make_shared<int>(10);
    auto seed = std::make_shared<std::uint64_t>(1);
    command->add_option("MODEL", *model, kModelHelp)->required();
    command->add_option("--count", *count)->required()->check(CLI::Range(0, 10000000));
    command->add_option("--length", *length)->required()->check(CLI::Range(0, 10000000));
    command->add_option("--seed", *seed)->required();
    command->footer(
        "Examples:\n  augur sample model.json --count 2 --length 3 --seed 7\n  [[0,2,2],[1,1,0]]\n"
        "  augur sample density.json --count 1 --length 2 --seed 7\n"
        "  [[[91.3,0.012],[-88.7,-0.004]]]");
    command->callback([model, count, length, seed] { run_sample(*model, *count, *length, *seed); });
  }
}

}  // namespace augur::cli
