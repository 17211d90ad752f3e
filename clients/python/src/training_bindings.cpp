// training_bindings.cpp: Baum-Welch (HMM.fit, augur.baum_welch), training from scratch with
// seeded restarts (augur.train) and model selection over state counts (augur.select_model),
// with every option of the core's BaumWelchOptions as a keyword argument.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <set>

#include "augur/core/baum_welch.hpp"
#include "bindings.hpp"

namespace augur::python {
namespace {

const char* const kBaumWelchKeywords =
    "Keyword options (the core's BaumWelchOptions): max_iterations (100), tolerance (0: run\n"
    "every iteration; else stop when the relative gain in log L is below it), pseudocount (0),\n"
    "pi_pseudocount / A_pseudocount / B_pseudocount (per matrix, default pseudocount), freeze\n"
    "(matrices kept as given: any of 'pi', 'A', 'B'), weights (one per sequence, >= 0), threads\n"
    "(1), on_iteration (called with (iteration, log L before it)). Runs without the GIL.";

const std::set<std::string> kBaumWelchOptionNames = {
    "max_iterations", "tolerance", "pseudocount", "pi_pseudocount", "A_pseudocount",
    "B_pseudocount",  "freeze",    "weights",     "threads",        "on_iteration"};

BaumWelchOptions baum_welch_options(const py::kwargs& kwargs) {
  BaumWelchOptions options;
  if (kwargs.contains("max_iterations"))
    options.max_iterations = kwargs["max_iterations"].cast<int>();
  if (kwargs.contains("tolerance")) options.tolerance = kwargs["tolerance"].cast<double>();
  if (kwargs.contains("pseudocount")) options.pseudocount = kwargs["pseudocount"].cast<double>();
  if (kwargs.contains("pi_pseudocount") && !kwargs["pi_pseudocount"].is_none()) {
    options.pi_pseudocount = kwargs["pi_pseudocount"].cast<double>();
  }
  if (kwargs.contains("A_pseudocount") && !kwargs["A_pseudocount"].is_none()) {
    options.A_pseudocount = kwargs["A_pseudocount"].cast<double>();
  }
  if (kwargs.contains("B_pseudocount") && !kwargs["B_pseudocount"].is_none()) {
    options.B_pseudocount = kwargs["B_pseudocount"].cast<double>();
  }
  if (kwargs.contains("freeze")) {
    py::object freeze = kwargs["freeze"];
    std::vector<std::string> matrices;
    if (py::isinstance<py::str>(freeze)) {
      matrices.push_back(freeze.cast<std::string>());
    } else {
      matrices = freeze.cast<std::vector<std::string>>();
    }
    for (const std::string& matrix : matrices) {
      if (matrix == "pi") {
        options.freeze_pi = true;
      } else if (matrix == "A") {
        options.freeze_A = true;
      } else if (matrix == "B") {
        options.freeze_B = true;
      } else {
        throw py::value_error("freeze: '" + matrix + "' is not one of 'pi', 'A', 'B'");
      }
    }
  }
  if (kwargs.contains("weights") && !kwargs["weights"].is_none()) {
    options.weights = py::array_t<double, py::array::forcecast>::ensure(kwargs["weights"])
                          .cast<std::vector<double>>();
  }
  if (kwargs.contains("threads")) options.threads = kwargs["threads"].cast<int>();
  if (kwargs.contains("on_iteration")) {
    options.on_iteration = python_callback(kwargs["on_iteration"]);
  }
  return options;
}

/// restarts, seed and on_restart of train() and select_model().
TrainingOptions training_options(const py::kwargs& kwargs) {
  TrainingOptions options;
  options.baum_welch = baum_welch_options(kwargs);
  if (kwargs.contains("restarts")) options.restarts = kwargs["restarts"].cast<int>();
  if (kwargs.contains("seed")) options.seed = kwargs["seed"].cast<std::uint64_t>();
  if (kwargs.contains("on_restart")) options.on_restart = python_callback(kwargs["on_restart"]);
  return options;
}

BaumWelchResult run_baum_welch(const Hmm& initial, py::handle sequences, py::handle lengths,
                               const py::kwargs& kwargs) {
  check_keywords(kwargs, kBaumWelchOptionNames, {});
  const BaumWelchOptions options = baum_welch_options(kwargs);
  const std::vector<Sequence> batch = sequences_from_python(sequences, lengths);
  py::gil_scoped_release release;
  return baum_welch(initial, batch, options);
}

}  // namespace

void register_training(py::module_& module) {
  py::class_<BaumWelchResult>(module, "BaumWelchResult", "What Baum-Welch gives back.")
      .def_readonly("model", &BaumWelchResult::model, "The re-estimated HMM.")
      .def_property_readonly(
          "loglik_history",
          [](const BaumWelchResult& self) {
            return py::array_t<double>(static_cast<py::ssize_t>(self.loglik_history.size()),
                                       self.loglik_history.data());
          },
          "L_0..L_n: the total (weighted) log-likelihood after k iterations.")
      .def_readonly("skipped_sequences", &BaumWelchResult::skipped_sequences,
                    "Indices of sequences impossible under the initial model, empty, or of "
                    "weight 0.")
      .def_readonly("iterations", &BaumWelchResult::iterations)
      .def_readonly("converged", &BaumWelchResult::converged);

  py::class_<TrainingResult>(module, "TrainingResult", "The best of the seeded restarts.")
      .def_readonly("best", &TrainingResult::best, "The winning restart's BaumWelchResult.")
      .def_property_readonly(
          "model", [](const TrainingResult& self) { return self.best.model; }, "best.model.")
      .def_readonly("best_restart", &TrainingResult::best_restart)
      .def_readonly("restart_logliks", &TrainingResult::restart_logliks);

  py::class_<SelectionCandidate>(module, "SelectionCandidate", "One state count tried.")
      .def_readonly("states", &SelectionCandidate::states)
      .def_readonly("parameters", &SelectionCandidate::parameters)
      .def_readonly("loglik", &SelectionCandidate::loglik)
      .def_readonly("bic", &SelectionCandidate::bic)
      .def_readonly("heldout_loglik", &SelectionCandidate::heldout_loglik)
      .def("__repr__", [](const SelectionCandidate& self) {
        return "SelectionCandidate(states=" + std::to_string(self.states) +
               ", loglik=" + py::repr(py::float_(self.loglik)).cast<std::string>() +
               ", bic=" + py::repr(py::float_(self.bic)).cast<std::string>() + ")";
      });

  py::class_<SelectionResult>(module, "SelectionResult", "Model selection's outcome.")
      .def_readonly("best", &SelectionResult::best, "The winning size's TrainingResult.")
      .def_property_readonly(
          "model", [](const SelectionResult& self) { return self.best.best.model; },
          "best.best.model.")
      .def_readonly("best_states", &SelectionResult::best_states)
      .def_readonly("candidates", &SelectionResult::candidates)
      .def_readonly("heldout", &SelectionResult::heldout);

  auto hmm = py::reinterpret_borrow<py::class_<Hmm>>(module.attr("HMM"));
  hmm.def(
      "fit",
      [](const Hmm& self, py::handle sequences, py::handle lengths, const py::kwargs& kwargs) {
        return run_baum_welch(self, sequences, lengths, kwargs);
      },
      py::arg("sequences"), py::arg("lengths") = py::none(),
      (std::string("Baum-Welch from this model (which stays as it is): a BaumWelchResult whose\n"
                   "model is the trained HMM. sequences as in score_many.\n") +
       kBaumWelchKeywords)
          .c_str());
  module.def("baum_welch", &run_baum_welch, py::arg("initial"), py::arg("sequences"),
             py::arg("lengths") = py::none(),
             (std::string("Baum-Welch from `initial`; the same as initial.fit(...).\n") +
              kBaumWelchKeywords)
                 .c_str());
  module.def(
      "train",
      [](int num_symbols, py::handle sequences, py::handle lengths, int states,
         const py::kwargs& kwargs) {
        check_keywords(kwargs, kBaumWelchOptionNames, {"restarts", "seed", "on_restart"});
        TrainingOptions options = training_options(kwargs);
        options.states = states;
        const std::vector<Sequence> batch = sequences_from_python(sequences, lengths);
        py::gil_scoped_release release;
        return train(num_symbols, batch, options);
      },
      py::arg("num_symbols"), py::arg("sequences"), py::arg("lengths") = py::none(), py::kw_only(),
      py::arg("states"),
      (std::string("Training from scratch, as `augur train --states N`: `restarts` (1) seeded\n"
                   "random models (seed 1, then seed+1, ...) each through Baum-Welch; the best\n"
                   "final log L wins. Returns a TrainingResult.\n") +
       kBaumWelchKeywords)
          .c_str());
  module.def(
      "select_model",
      [](int num_symbols, py::handle sequences, py::handle lengths, py::handle states,
         const std::string& criterion, int heldout_every, const py::kwargs& kwargs) {
        check_keywords(kwargs, kBaumWelchOptionNames, {"restarts", "seed", "on_restart"});
        SelectionOptions options;
        const auto sizes = states.cast<std::vector<int>>();
        if (sizes.empty()) throw py::value_error("states: give (min, max) or a range");
        options.min_states = *std::min_element(sizes.begin(), sizes.end());
        options.max_states = *std::max_element(sizes.begin(), sizes.end());
        if (criterion == "bic") {
          options.criterion = SelectionCriterion::bic;
        } else if (criterion == "heldout") {
          options.criterion = SelectionCriterion::heldout;
        } else {
          throw py::value_error("criterion: '" + criterion + "' is not 'bic' or 'heldout'");
        }
        options.heldout_every = heldout_every;
        options.training = training_options(kwargs);
        const std::vector<Sequence> batch = sequences_from_python(sequences, lengths);
        py::gil_scoped_release release;
        return select_model(num_symbols, batch, options);
      },
      py::arg("num_symbols"), py::arg("sequences"), py::arg("lengths") = py::none(), py::kw_only(),
      py::arg("states"), py::arg("criterion") = "bic", py::arg("heldout_every") = 5,
      (std::string("Model selection over N = min(states)..max(states) (a (min, max) pair or a\n"
                   "range), as `augur train --states MIN:MAX --select`: each size trained as by\n"
                   "train(); 'bic' keeps the lowest BIC, 'heldout' the best log L on every\n"
                   "heldout_every-th sequence. Returns a SelectionResult.\n") +
       kBaumWelchKeywords)
          .c_str());
}

}  // namespace augur::python
