// hmm_bindings.cpp: augur.HMM and augur.BehaviorModel (the model file codec, load/save) with the
// per-sequence algorithms of the core: score, posteriors, Viterbi, prediction and sampling.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <fstream>
#include <limits>
#include <variant>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/density_normalizer.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"
#include "bindings.hpp"

namespace augur::python {
namespace {

/// The HMM of either kind of model object.
const Hmm& hmm_of(const Hmm& hmm) {
  return hmm;
}
const Hmm& hmm_of(const BehaviorModel& model) {
  return model.hmm;
}

py::tuple viterbi_tuple(const Hmm& hmm, const Sequence& sequence) {
  ViterbiResult result;
  {
    py::gil_scoped_release release;
    result = viterbi(hmm, sequence);
  }
  return py::make_tuple(result.log_probability, array_from_vector(std::move(result.path)));
}

/// The algorithms every model object offers, on its HMM.
template <class Model, class... Options>
void add_sequence_methods(py::class_<Model, Options...>& cls) {
  cls.def_property_readonly(
         "num_states", [](const Model& model) { return hmm_of(model).num_states(); },
         "N, the number of hidden states.")
      .def_property_readonly(
          "num_symbols", [](const Model& model) { return hmm_of(model).num_symbols(); },
          "M, the number of observation symbols (0..M-1).")
      .def(
          "score",
          [](const Model& model, py::handle symbols) {
            return log_likelihood(hmm_of(model), sequence_from_python(symbols));
          },
          py::arg("symbols"),
          "log P(O | λ) of one sequence (a 1-D integer array); -inf when impossible, 0 when empty.")
      .def(
          "score_many",
          [](const Model& model, py::handle sequences, py::handle lengths, int threads) {
            const SymbolBatch batch(sequences, lengths);  // a view of int32 arrays, no copy
            std::vector<double> log_p;
            {
              py::gil_scoped_release release;
              log_p = log_likelihoods(hmm_of(model), batch.view(), threads);
            }
            return array_from_vector(std::move(log_p));
          },
          py::arg("sequences"), py::arg("lengths") = py::none(), py::arg("threads") = 1,
          "log P(O | λ) of many sequences, as a float array: `sequences` is a 2-D integer array\n"
          "(a sequence per row) or a list of 1-D ones, or with `lengths` the concatenation of\n"
          "them (hmmlearn's X, lengths). Contiguous int32 (np.intc) arrays are read in place;\n"
          "other integer types are converted once. Runs on `threads` threads without the GIL;\n"
          "the results do not depend on the thread count and equal score() bit for bit.")
      .def(
          "posteriors",
          [](const Model& model, py::handle symbols) {
            const Sequence sequence = sequence_from_python(symbols);
            py::gil_scoped_release release;
            return Eigen::MatrixXd(posterior_states(hmm_of(model), sequence));
          },
          py::arg("symbols"),
          "γ[t, i] = P(q_t = i | O, λ), a T×N array (forward-backward); rows of an impossible\n"
          "sequence are 0.")
      .def(
          "score_samples",
          [](const Model& model, py::handle symbols) {
            const Sequence sequence = sequence_from_python(symbols);
            double log_p = 0.0;
            Eigen::MatrixXd gamma;
            {
              py::gil_scoped_release release;
              log_p = log_likelihood(hmm_of(model), sequence);
              gamma = posterior_states(hmm_of(model), sequence);
            }
            return py::make_tuple(log_p, std::move(gamma));
          },
          py::arg("symbols"), "(log P(O | λ), posteriors), as hmmlearn's score_samples.")
      .def(
          "posterior_decode",
          [](const Model& model, py::handle symbols) {
            const Sequence sequence = sequence_from_python(symbols);
            std::vector<int> states;
            {
              py::gil_scoped_release release;
              states = posterior_decode(posterior_states(hmm_of(model), sequence));
            }
            return array_from_vector(std::move(states));
          },
          py::arg("symbols"),
          "argmax_i γ[t, i] for each t (ties to the lowest state; -1 for an impossible sequence).")
      .def(
          "viterbi",
          [](const Model& model, py::handle symbols) {
            return viterbi_tuple(hmm_of(model), sequence_from_python(symbols));
          },
          py::arg("symbols"),
          "(log P(O, Q* | λ), Q*): the most likely state path, ties to the lowest state; an\n"
          "impossible sequence gives (-inf, an empty path).")
      .def(
          "predict",
          [](const Model& model, py::handle symbols, int steps) {
            const Sequence sequence = sequence_from_python(symbols);
            py::gil_scoped_release release;
            return Eigen::MatrixXd(predict_symbols(hmm_of(model), sequence, steps));
          },
          py::arg("symbols"), py::arg("steps") = 1,
          "P(O_{t+k} = o | O_1..t) for k = 1..steps: a steps×M array, row k-1 for k steps ahead\n"
          "of the sequence given (all zeros when it is impossible).")
      .def(
          "sample",
          [](const Model& model, int count, int length, std::uint64_t seed) {
            if (count < 0 || length < 0) throw py::value_error("count and length must be >= 0");
            std::vector<SampledSequence> sampled;
            {
              py::gil_scoped_release release;
              sampled = sample(hmm_of(model), count, length, seed);
            }
            py::array_t<int> symbols({count, length});
            py::array_t<int> states({count, length});
            auto symbol_view = symbols.mutable_unchecked<2>();
            auto state_view = states.mutable_unchecked<2>();
            for (int s = 0; s < count; ++s) {
              for (int t = 0; t < length; ++t) {
                symbol_view(s, t) =
                    sampled[static_cast<std::size_t>(s)].symbols[static_cast<std::size_t>(t)];
                state_view(s, t) =
                    sampled[static_cast<std::size_t>(s)].states[static_cast<std::size_t>(t)];
              }
            }
            return py::make_tuple(symbols, states);
          },
          py::arg("count"), py::arg("length"), py::arg("seed") = 1,
          "(symbols, states), two count×length integer arrays of seeded draws; the same seed "
          "gives\n"
          "the same sequences on every platform (and as `augur sample`).")
      .def_property_readonly(
          "free_parameters", [](const Model& model) { return free_parameters(hmm_of(model)); },
          "Free parameters: per row of π, A and B its positive entries minus one.");
}

BehaviorModel behavior_model_from_python(py::handle object, const std::string& source) {
  return behavior_model_from_json(json_from_python(object, source), source);
}

/// A model file's model as Python sees it: the BehaviorModel or DensityBehaviorModel, or the
/// HMM or DensityHMM of a bare file.
py::object model_to_python(AnyModelFile&& any) {
  if (auto* density = std::get_if<DensityModelFile>(&any)) {
    if (density->behavior) return py::cast(std::move(*density->behavior));
    return py::cast(std::move(density->hmm));
  }
  ModelFile& file = std::get<ModelFile>(any);
  if (file.behavior) return py::cast(std::move(*file.behavior));
  return py::cast(std::move(file.hmm));
}

}  // namespace

void register_hmm(py::module_& module) {
  py::class_<Hmm> hmm(module, "HMM",
                      "A validated, immutable discrete HMM λ = (π, A, B) with N states and M "
                      "symbols.\n\n"
                      "HMM(pi, A, B): pi has N entries, A is N×N, B is N×M, every row a "
                      "probability\ndistribution (within 1e-6; rows are renormalised). A bad "
                      "value raises augur.Error\nwith the JSON pointer of the row, e.g. '/A/1'.");
  hmm.def(py::init<Eigen::VectorXd, Eigen::MatrixXd, Eigen::MatrixXd>(), py::arg("pi"),
          py::arg("A"), py::arg("B"))
      .def_property_readonly(
          "pi", [](const Hmm& self) -> const Eigen::VectorXd& { return self.pi(); },
          py::return_value_policy::reference_internal, "π, a read-only view (N).")
      .def_property_readonly(
          "A", [](const Hmm& self) -> const Eigen::MatrixXd& { return self.A(); },
          py::return_value_policy::reference_internal, "A, a read-only view (N×N).")
      .def_property_readonly(
          "B", [](const Hmm& self) -> const Eigen::MatrixXd& { return self.B(); },
          py::return_value_policy::reference_internal, "B, a read-only view (N×M).")
      .def(
          "to_dict", [](const Hmm& self) { return json_to_python(hmm_to_json(self)); },
          "{'pi': [...], 'A': [[...]], 'B': [[...]]}, the bare-HMM file format.")
      .def_static(
          "from_dict",
          [](py::handle object) {
            return hmm_from_json(json_from_python(object, "<dict>"), "<dict>");
          },
          py::arg("hmm"), "The HMM of a {'pi', 'A', 'B'} dict (other keys are refused).")
      .def(
          "save",
          [](const Hmm& self, const std::string& path) {
            write_json_file(hmm_to_json(self), path);
          },
          py::arg("path"),
          "Writes the bare-HMM JSON file that augur.load() and `augur score` read.")
      .def("__repr__", [](const Hmm& self) {
        return "augur.HMM(states=" + std::to_string(self.num_states()) +
               ", symbols=" + std::to_string(self.num_symbols()) + ")";
      });
  add_sequence_methods(hmm);
  module.def(
      "_batch_is_view",
      [](py::handle sequences, py::handle lengths) {
        return SymbolBatch(sequences, lengths).borrowed();
      },
      py::arg("sequences"), py::arg("lengths") = py::none(),
      "Whether score_many reads this batch in place, without a copy (for the tests).");
  module.def(
      "random_hmm",
      [](int states, int symbols, std::uint64_t seed) {
        if (states < 1 || symbols < 1) throw py::value_error("states and symbols must be >= 1");
        return random_hmm(states, symbols, seed);
      },
      py::arg("states"), py::arg("symbols"), py::arg("seed") = 1,
      "The seeded random HMM that training restarts start from (entries uniform in [0.2, 1.2),\n"
      "rows normalised).");

  py::class_<NormalizerBound>(module, "NormalizerBound",
                              "Certified bounds on log max_O P(O_1..t | λ) for one t.")
      .def_readonly("log_lower", &NormalizerBound::log_lower)
      .def_readonly("log_upper", &NormalizerBound::log_upper)
      .def_readonly("exact", &NormalizerBound::exact)
      .def("__repr__", [](const NormalizerBound& bound) {
        return "NormalizerBound(log_lower=" +
               py::repr(py::float_(bound.log_lower)).cast<std::string>() +
               ", log_upper=" + py::repr(py::float_(bound.log_upper)).cast<std::string>() +
               ", exact=" + (bound.exact ? "True" : "False") + ")";
      });

  py::class_<BehaviorModel, std::shared_ptr<BehaviorModel>> behavior(
      module, "BehaviorModel",
      "One behavior of an 'augur.behavior/1' file: an HMM, its encoder, T_i and the threshold\n"
      "on L. Immutable; with_hmm() and with_normalizer() return changed copies.");
  behavior
      .def(py::init([](const std::string& name, const Hmm& hmm, py::handle encoder,
                       double expected_length, double threshold, const std::string& version,
                       const std::string& description, py::handle training) {
             nlohmann::json json = {{"format", kBehaviorFormat},
                                    {"name", name},
                                    {"version", version},
                                    {"description", description},
                                    {"encoder", json_from_python(encoder, "encoder")},
                                    {"hmm", hmm_to_json(hmm)},
                                    {"expected_length", expected_length},
                                    {"threshold", threshold}};
             if (!training.is_none()) json["training"] = json_from_python(training, "training");
             return behavior_model_from_json(json, "<arguments>");
           }),
           py::arg("name"), py::arg("hmm"), py::arg("encoder"), py::arg("expected_length"),
           py::arg("threshold"), py::arg("version") = "1.0.0", py::arg("description") = "",
           py::arg("training") = py::none(),
           "Validated as a model file is (augur.Error with the JSON pointer of a bad field).")
      .def_readonly("name", &BehaviorModel::name)
      .def_readonly("version", &BehaviorModel::version)
      .def_readonly("description", &BehaviorModel::description)
      .def_readonly("hmm", &BehaviorModel::hmm)
      .def_readonly("expected_length", &BehaviorModel::expected_length, "T_i, in events.")
      .def_readonly("threshold", &BehaviorModel::threshold,
                    "L_i at or above which the behavior is occurring.")
      .def_readonly(
          "normalizer", &BehaviorModel::normalizer,
          "NormalizerBound for t = 1.., from the file or with_normalizer(); may be empty.")
      .def_property_readonly(
          "encoder",
          [](const BehaviorModel& self) { return json_to_python(self.encoder.to_json()); },
          "The encoder spec, as a dict (give it to augur.Encoder).")
      .def_property_readonly(
          "training",
          [](const BehaviorModel& self) -> py::object {
            if (self.training.is_null()) return py::none();
            return json_to_python(self.training);
          },
          "The file's provenance section (a dict), or None.")
      .def(
          "with_hmm",
          [](const BehaviorModel& self, const Hmm& hmm) {
            BehaviorModel changed = self;
            changed.hmm = hmm;
            changed.normalizer.clear();  // it belonged to the old parameters
            return behavior_model_from_json(behavior_model_to_json(changed), "<with_hmm>");
          },
          py::arg("hmm"), "A copy with another HMM (same M as the encoder) and no normaliser.")
      .def(
          "with_normalizer",
          [](const BehaviorModel& self, std::size_t node_budget, std::size_t beam_width,
             double relative_tolerance) {
            NormalizerOptions options;
            options.node_budget = node_budget;
            options.beam_width = beam_width;
            options.relative_tolerance = relative_tolerance;
            py::gil_scoped_release release;
            return with_normalizer(self, options);
          },
          py::arg("node_budget") = NormalizerOptions{}.node_budget,
          py::arg("beam_width") = NormalizerOptions{}.beam_width,
          py::arg("relative_tolerance") = NormalizerOptions{}.relative_tolerance,
          "A copy with the normaliser computed up to ceil(2 T_i), as augurd does on load (kept\n"
          "as it is when the model already has one).")
      .def(
          "to_dict",
          [](const BehaviorModel& self) { return json_to_python(behavior_model_to_json(self)); },
          "The model file's JSON, as a dict.")
      .def_static(
          "from_dict",
          [](py::handle object, const std::string& source) {
            return behavior_model_from_python(object, source);
          },
          py::arg("model"), py::arg("source") = "<dict>",
          "Validates a model file's JSON given as a dict.")
      .def(
          "save",
          [](const BehaviorModel& self, const std::string& path) {
            write_json_file(behavior_model_to_json(self), path);
          },
          py::arg("path"), "Writes the 'augur.behavior/1' file (augurd and augur.load read it).")
      .def("__repr__", [](const BehaviorModel& self) {
        return "augur.BehaviorModel(name=" + py::repr(py::str(self.name)).cast<std::string>() +
               ", states=" + std::to_string(self.hmm.num_states()) +
               ", symbols=" + std::to_string(self.hmm.num_symbols()) +
               ", encoder=" + py::repr(py::str(self.encoder.name)).cast<std::string>() + ")";
      });
  add_sequence_methods(behavior);

  // Either kind of model file (core's read_model_file stays discrete; see model.hpp).
  module.def(
      "load",
      [](const std::string& path) {
        // As the CLI reads them: a bare HMM may carry the "loglik_history" `augur train` writes.
        return model_to_python(read_any_model_file(path, {"loglik_history"}));
      },
      py::arg("path"),
      "The model in a model file: a BehaviorModel for an 'augur.behavior/1' file, an HMM for a\n"
      "bare {'pi', 'A', 'B'} file; for a density model (an HMM with 'emissions', over feature\n"
      "vectors) a DensityBehaviorModel, or a DensityHMM for a bare {'pi', 'A', 'emissions'}\n"
      "file (a bare file may carry the loglik_history `augur train` writes). Raises\n"
      "augur.Error (id, JSON pointer) for a bad file.");
  module.def(
      "loads",
      [](const std::string& text, const std::string& source) {
        return model_to_python(
            any_model_file_from_json(parse_json_text(text, source), source, {"loglik_history"}));
      },
      py::arg("text"), py::arg("source") = "<input>", "load() of JSON text.");
  module.def(
      "normalizer",
      [](py::handle model, std::size_t length, py::handle node_budget, py::handle beam_width,
         py::handle relative_tolerance) {
        // Each kind's own defaults, unless given.
        const auto option = [](py::handle given, auto fallback) {
          return given.is_none() ? fallback : given.cast<decltype(fallback)>();
        };
        if (py::isinstance<DensityBehaviorModel>(model) || py::isinstance<DensityHmm>(model)) {
          const DensityHmm& hmm = py::isinstance<DensityBehaviorModel>(model)
                                      ? model.cast<const DensityBehaviorModel&>().hmm
                                      : model.cast<const DensityHmm&>();
          DensityNormalizerOptions options;
          options.node_budget = option(node_budget, options.node_budget);
          options.beam_width = option(beam_width, options.beam_width);
          options.relative_tolerance = option(relative_tolerance, options.relative_tolerance);
          py::gil_scoped_release release;
          return compute_density_normalizer(hmm, length, options);
        }
        const Hmm& hmm = py::isinstance<BehaviorModel>(model)
                             ? model.cast<const BehaviorModel&>().hmm
                             : model.cast<const Hmm&>();
        NormalizerOptions options;
        options.node_budget = option(node_budget, options.node_budget);
        options.beam_width = option(beam_width, options.beam_width);
        options.relative_tolerance = option(relative_tolerance, options.relative_tolerance);
        py::gil_scoped_release release;
        return compute_normalizer(hmm, length, options);
      },
      py::arg("model"), py::arg("length"), py::arg("node_budget") = py::none(),
      py::arg("beam_width") = py::none(), py::arg("relative_tolerance") = py::none(),
      "Bounds on log max_O P(O_1..t | λ) for t = 1..length (a list of NormalizerBound): exact\n"
      "within the node budget per t, a certified [log_lower, log_upper] otherwise. For a\n"
      "density model (DensityHMM, DensityBehaviorModel) the bounds are on log max_O p(O_1..t),\n"
      "a density (docs/density-normalizer.md). Options default to each kind's own\n"
      "(NormalizerOptions, DensityNormalizerOptions).");
}

}  // namespace augur::python
