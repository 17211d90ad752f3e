// recognition_bindings.cpp: the paper's non-exclusive likelihood L for a model and a sequence
// prefix, and augur.Recognizer, the core's online recogniser set (what augurd runs per agent).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>

#include "augur/core/recognizer.hpp"
#include "bindings.hpp"

namespace augur::python {
namespace {

/// `model`, with its normaliser computed when the file had none.
std::shared_ptr<const BehaviorModel> normalized(const BehaviorModel& model) {
  if (!model.normalizer.empty()) return std::make_shared<const BehaviorModel>(model);
  return std::make_shared<const BehaviorModel>(with_normalizer(model));
}

py::dict score_dict(const BehaviorModel& model, const ModelScore& score) {
  py::dict entry;
  entry["model"] = model.name;
  entry["log_p"] = score.log_p;
  entry["posterior"] = score.posterior;
  entry["likelihood"] = score.likelihood;
  entry["fraction"] = score.fraction;
  entry["occurring"] = score.occurring;
  entry["normalizer_exact"] = score.normalizer_exact;
  return entry;
}

/// Owns the models of a RecognizerSet (with their normalisers).
class Recognizer {
 public:
  explicit Recognizer(const std::vector<std::shared_ptr<BehaviorModel>>& models) {
    std::vector<std::shared_ptr<const BehaviorModel>> ready;
    {
      py::gil_scoped_release release;
      for (const auto& model : models) ready.push_back(normalized(*model));
    }
    set_ = std::make_unique<RecognizerSet>(std::move(ready));
  }

  RecognizerSet& set() { return *set_; }

  py::list scores() const {
    py::list out;
    for (std::size_t i = 0; i < set_->models().size(); ++i) {
      out.append(score_dict(*set_->models()[i], set_->scores()[i]));
    }
    return out;
  }

  /// Every score after each symbol, as T×K arrays (K models), and the most likely model per t.
  py::dict run(const Sequence& symbols) {
    const auto steps = static_cast<py::ssize_t>(symbols.size());
    const auto count = static_cast<py::ssize_t>(set_->models().size());
    py::array_t<double> log_p({steps, count}), posterior({steps, count}),
        likelihood({steps, count}), fraction({steps, count});
    py::array_t<bool> occurring({steps, count});
    py::array_t<int> most_likely(steps);
    auto log_p_view = log_p.mutable_unchecked<2>();
    auto posterior_view = posterior.mutable_unchecked<2>();
    auto likelihood_view = likelihood.mutable_unchecked<2>();
    auto fraction_view = fraction.mutable_unchecked<2>();
    auto occurring_view = occurring.mutable_unchecked<2>();
    auto most_likely_view = most_likely.mutable_unchecked<1>();
    {
      py::gil_scoped_release release;
      for (py::ssize_t t = 0; t < steps; ++t) {
        set_->observe(symbols[static_cast<std::size_t>(t)]);
        for (py::ssize_t i = 0; i < count; ++i) {
          const ModelScore& score = set_->scores()[static_cast<std::size_t>(i)];
          log_p_view(t, i) = score.log_p;
          posterior_view(t, i) = score.posterior;
          likelihood_view(t, i) = score.likelihood;
          fraction_view(t, i) = score.fraction;
          occurring_view(t, i) = score.occurring;
        }
        most_likely_view(t) = set_->most_likely();
      }
    }
    py::dict out;
    out["log_p"] = log_p;
    out["posterior"] = posterior;
    out["likelihood"] = likelihood;
    out["fraction"] = fraction;
    out["occurring"] = occurring;
    out["most_likely"] = most_likely;
    return out;
  }

 private:
  std::unique_ptr<RecognizerSet> set_;
};

}  // namespace

void register_recognition(py::module_& module) {
  module.def(
      "nonexclusive_likelihood",
      [](const BehaviorModel& model, py::handle symbols) {
        const Sequence prefix = sequence_from_python(symbols);
        Likelihood result{};
        {
          py::gil_scoped_release release;
          const auto ready = normalized(model);
          result = nonexclusive_likelihood(log_likelihood(ready->hmm, prefix), prefix.size(),
                                           ready->expected_length, ready->normalizer);
        }
        return py::make_tuple(result.value, result.exact);
      },
      py::arg("model"), py::arg("symbols"),
      "(L, exact): the paper's L_i(t) = P(O_1..t | λ) / max_O' P(O'_1..t | λ) · min(t, T_i) / "
      "T_i\nfor the prefix O_1..t given, with the model's normaliser (computed now when the "
      "model\nhas none: call model.with_normalizer() once to keep it). exact is False when the\n"
      "normaliser is a bound there.");

  py::class_<Recognizer>(module, "Recognizer",
                         "The online recogniser set over behaviors that share an encoder, as "
                         "augurd runs\nit per agent: after each symbol, every model's log P, "
                         "exclusive posterior, L,\nfraction done and whether it is occurring.")
      .def(py::init<const std::vector<std::shared_ptr<BehaviorModel>>&>(), py::arg("models"),
           "Raises augur.Error when the encoders differ (augur.recognizer.501).")
      .def(
          "observe",
          [](Recognizer& self, int symbol) {
            self.set().observe(symbol);
            return self.scores();
          },
          py::arg("symbol"), "Adds one symbol; returns scores.")
      .def(
          "run",
          [](Recognizer& self, py::handle symbols) {
            return self.run(sequence_from_python(symbols));
          },
          py::arg("symbols"),
          "observe() of each symbol in turn; a dict of T×K arrays (log_p, posterior,\n"
          "likelihood, fraction, occurring) and most_likely (T: the model index, -1 for none).")
      .def(
          "reset", [](Recognizer& self) { self.set().reset(); }, "Starts a new episode.")
      .def_property_readonly(
          "scores", &Recognizer::scores,
          "A dict per model: model, log_p, posterior, likelihood, fraction, occurring, "
          "normalizer_exact.")
      .def_property_readonly("length", [](Recognizer& self) { return self.set().length(); })
      .def_property_readonly(
          "most_likely", [](Recognizer& self) { return self.set().most_likely(); },
          "Index of the most likely model, -1 when none is possible.")
      .def_property_readonly(
          "occurring", [](Recognizer& self) { return self.set().occurring(); },
          "Indices of the models whose L reached their threshold.")
      .def_property_readonly("model_names",
                             [](Recognizer& self) {
                               std::vector<std::string> names;
                               for (const auto& model : self.set().models())
                                 names.push_back(model->name);
                               return names;
                             })
      .def(
          "predict_next",
          [](Recognizer& self, int model_index) {
            if (model_index < 0 || model_index >= static_cast<int>(self.set().models().size())) {
              throw py::index_error("no model " + std::to_string(model_index));
            }
            return Eigen::VectorXd(self.set().predict_next_symbol(model_index));
          },
          py::arg("model_index"), "P(O_{t+1} | O_1..t) under one model (M).");
}

}  // namespace augur::python
