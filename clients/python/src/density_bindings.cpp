// density_bindings.cpp: augur.DensityHMM and augur.DensityBehaviorModel (HMMs over feature vectors,
// docs/model-format.md "Density models") with the core's algorithms over (T, D) float arrays:
// score, the forward filter, posteriors, Viterbi, prediction, sampling, the normaliser and L, and
// training (Baum-Welch, training from scratch, model selection), named as the discrete bindings.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <memory>
#include <set>
#include <tuple>
#include <utility>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/density_training.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"
#include "augur/core/recognizer.hpp"
#include "bindings.hpp"

namespace augur::python {

FeatureSequence feature_sequence_from_python(py::handle features) {
  if (py::isinstance<py::str>(features) || py::isinstance<py::bytes>(features)) {
    throw py::type_error("expected a (T, D) array of feature vectors, found a string");
  }
  py::array array = py::array::ensure(features);
  if (!array) throw py::type_error("expected a (T, D) array of feature vectors");
  const char kind = array.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u') {
    throw py::type_error("expected numbers as feature vectors, found an array of dtype " +
                         py::str(array.dtype()).cast<std::string>());
  }
  if (array.ndim() == 1 && array.size() == 0) return FeatureSequence(0, 0);
  if (array.ndim() != 2) {
    throw py::value_error("expected a (T, D) array of feature vectors, found " +
                          std::to_string(array.ndim()) + " dimensions");
  }
  const auto values = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(array);
  FeatureSequence sequence(values.shape(0), values.shape(1));
  if (values.size() > 0) {
    std::memcpy(sequence.data(), values.data(),
                static_cast<std::size_t>(values.size()) * sizeof(double));
  }
  return sequence;
}

std::vector<FeatureSequence> feature_sequences_from_python(py::handle sequences,
                                                           py::handle lengths) {
  std::vector<FeatureSequence> batch;
  if (!lengths.is_none()) {
    const FeatureSequence all = feature_sequence_from_python(sequences);
    const auto counts = py::array_t<long long, py::array::forcecast>::ensure(lengths);
    if (!counts || counts.ndim() != 1) throw py::value_error("lengths must be a 1-D integer array");
    Eigen::Index start = 0;
    for (py::ssize_t s = 0; s < counts.size(); ++s) {
      const long long length = counts.at(s);
      if (length < 0 || start + length > all.rows()) {
        throw py::value_error("lengths add up to more than the " + std::to_string(all.rows()) +
                              " rows given");
      }
      batch.emplace_back(all.middleRows(start, static_cast<Eigen::Index>(length)));
      start += static_cast<Eigen::Index>(length);
    }
    if (start != all.rows()) {
      throw py::value_error("lengths add up to " + std::to_string(start) + ", not the " +
                            std::to_string(all.rows()) + " rows given");
    }
    return batch;
  }
  if (py::isinstance<py::array>(sequences)) {
    const py::array array = py::reinterpret_borrow<py::array>(sequences);
    if (array.ndim() == 3) {
      for (py::ssize_t s = 0; s < array.shape(0); ++s) {
        batch.push_back(feature_sequence_from_python(sequences[py::int_(s)]));
      }
      return batch;
    }
    if (array.ndim() == 2) return {feature_sequence_from_python(array)};
  }
  for (py::handle sequence : sequences) batch.push_back(feature_sequence_from_python(sequence));
  return batch;
}

namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The HMM of either kind of density model object.
const DensityHmm& hmm_of(const DensityHmm& hmm) {
  return hmm;
}
const DensityHmm& hmm_of(const DensityBehaviorModel& model) {
  return model.hmm;
}

/// A read-only NumPy copy (the model is immutable; a writable array would suggest otherwise).
template <class Array>
Array read_only(Array array) {
  array.attr("flags").attr("writeable") = false;
  return array;
}

/// N×K×D, one of the mixtures' K×D matrices per state.
py::array_t<double> per_state(const DensityHmm& hmm, bool variances) {
  const int n = hmm.num_states();
  const int k = hmm.num_components();
  const int d = hmm.num_dimensions();
  py::array_t<double> out({n, k, d});
  auto view = out.mutable_unchecked<3>();
  for (int j = 0; j < n; ++j) {
    const GaussianMixture& b = hmm.emissions()[static_cast<std::size_t>(j)];
    for (int c = 0; c < k; ++c) {
      for (int f = 0; f < d; ++f) view(j, c, f) = variances ? b.variances(c, f) : b.means(c, f);
    }
  }
  return read_only(out);
}

/// weights N×K, means and variances N×K×D (array-likes) as the states' mixtures.
std::vector<GaussianMixture> mixtures_from_python(py::handle weights, py::handle means,
                                                  py::handle variances) {
  const auto w = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(weights);
  const auto mu = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(means);
  const auto var =
      py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(variances);
  if (!w || !mu || !var || w.ndim() != 2 || mu.ndim() != 3 || var.ndim() != 3) {
    throw py::value_error(
        "expected weights of shape (N, K) and means and variances of shape (N, K, D)");
  }
  const py::ssize_t n = w.shape(0), k = w.shape(1), d = mu.shape(2);
  for (const auto* array : {&mu, &var}) {
    if (array->shape(0) != n || array->shape(1) != k || array->shape(2) != d) {
      throw py::value_error("means and variances must both be (N, K, D) = (" + std::to_string(n) +
                            ", " + std::to_string(k) + ", " + std::to_string(d) +
                            ") for weights of shape (N, K)");
    }
  }
  std::vector<GaussianMixture> mixtures;
  for (py::ssize_t j = 0; j < n; ++j) {
    mixtures.push_back(GaussianMixture{
        Eigen::Map<const Eigen::VectorXd>(w.data(j, 0), static_cast<Eigen::Index>(k)),
        Eigen::Map<const RowMajor>(mu.data(j, 0, 0), static_cast<Eigen::Index>(k),
                                   static_cast<Eigen::Index>(d)),
        Eigen::Map<const RowMajor>(var.data(j, 0, 0), static_cast<Eigen::Index>(k),
                                   static_cast<Eigen::Index>(d))});
  }
  return mixtures;
}

/// The online forward filter over feature vectors (DensityForwardFilter), owning nothing but
/// the model's shared tables.
class PyDensityForwardFilter {
 public:
  explicit PyDensityForwardFilter(const DensityHmm& hmm) : filter_(hmm) {}
  DensityForwardFilter& filter() { return filter_; }

 private:
  DensityForwardFilter filter_;
};

PyDensityForwardFilter filter_of(py::handle model) {
  if (py::isinstance<DensityBehaviorModel>(model)) {
    return PyDensityForwardFilter(model.cast<const DensityBehaviorModel&>().hmm);
  }
  return PyDensityForwardFilter(model.cast<const DensityHmm&>());
}

/// The algorithms every density model object offers, on its HMM.
template <class Model, class... Options>
void add_feature_methods(py::class_<Model, Options...>& cls) {
  cls.def_property_readonly(
         "num_states", [](const Model& model) { return hmm_of(model).num_states(); },
         "N, the number of hidden states.")
      .def_property_readonly(
          "num_components", [](const Model& model) { return hmm_of(model).num_components(); },
          "K, the Gaussian components of every state's mixture.")
      .def_property_readonly(
          "num_dimensions", [](const Model& model) { return hmm_of(model).num_dimensions(); },
          "D, the length of every feature vector.")
      .def(
          "score",
          [](const Model& model, py::handle features) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            py::gil_scoped_release release;
            return log_likelihood(hmm_of(model), sequence);
          },
          py::arg("features"),
          "log p(O | λ), a log-density, of one (T, D) float array; 0 when empty, -inf when\n"
          "impossible. A value that is not finite, or another D, raises ValueError.")
      .def(
          "score_many",
          [](const Model& model, py::handle sequences, py::handle lengths, int threads) {
            const std::vector<FeatureSequence> batch =
                feature_sequences_from_python(sequences, lengths);
            std::vector<double> log_p;
            {
              py::gil_scoped_release release;
              log_p = log_likelihoods(hmm_of(model), batch, threads);
            }
            return array_from_vector(std::move(log_p));
          },
          py::arg("sequences"), py::arg("lengths") = py::none(), py::arg("threads") = 1,
          "log p(O | λ) of many sequences, as a float array: `sequences` is a list of (T, D)\n"
          "arrays, an (S, T, D) array, or with `lengths` their concatenation (hmmlearn's X,\n"
          "lengths). Runs on `threads` threads without the GIL; the results equal score() bit\n"
          "for bit whatever the thread count.")
      .def(
          "filter",
          [](const Model& model, py::handle features) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            check_features(hmm_of(model), sequence);
            const int n = hmm_of(model).num_states();
            Eigen::VectorXd log_p(sequence.rows());
            Eigen::MatrixXd states(sequence.rows(), n);
            {
              py::gil_scoped_release release;
              DensityForwardFilter filter(hmm_of(model));
              for (Eigen::Index t = 0; t < sequence.rows(); ++t) {
                filter.add(sequence.row(t).data());
                log_p(t) = filter.log_likelihood();
                states.row(t) = filter.state_probabilities().transpose();
              }
            }
            return py::make_tuple(std::move(log_p), std::move(states));
          },
          py::arg("features"),
          "The online forward filter over a (T, D) array: (log_p, states), log p(O_1..t) for\n"
          "each t (T) and the filtered P(q_t = i | O_1..t) (T×N); what augurd computes as the\n"
          "vectors arrive, bit for bit (augur.DensityForwardFilter steps one vector at a time).")
      .def(
          "posteriors",
          [](const Model& model, py::handle features) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            py::gil_scoped_release release;
            return posterior_states(hmm_of(model), sequence);
          },
          py::arg("features"),
          "γ[t, i] = P(q_t = i | O, λ), a T×N array (forward-backward in log space); rows of an\n"
          "impossible sequence are 0.")
      .def(
          "score_samples",
          [](const Model& model, py::handle features) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            double log_p = 0.0;
            Eigen::MatrixXd gamma;
            {
              py::gil_scoped_release release;
              log_p = log_likelihood(hmm_of(model), sequence);
              gamma = posterior_states(hmm_of(model), sequence);
            }
            return py::make_tuple(log_p, std::move(gamma));
          },
          py::arg("features"), "(log p(O | λ), posteriors), as hmmlearn's score_samples.")
      .def(
          "posterior_decode",
          [](const Model& model, py::handle features) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            std::vector<int> states;
            {
              py::gil_scoped_release release;
              states = posterior_decode(posterior_states(hmm_of(model), sequence));
            }
            return array_from_vector(std::move(states));
          },
          py::arg("features"),
          "argmax_i γ[t, i] for each t (ties to the lowest state; -1 for an impossible sequence).")
      .def(
          "viterbi",
          [](const Model& model, py::handle features) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            ViterbiResult result;
            {
              py::gil_scoped_release release;
              result = viterbi(hmm_of(model), sequence);
            }
            return py::make_tuple(result.log_probability,
                                  array_from_vector(std::move(result.path)));
          },
          py::arg("features"),
          "(log p(O, Q* | λ), Q*): the most likely state path, ties to the lowest state; an\n"
          "impossible sequence gives (-inf, an empty path).")
      .def(
          "predict",
          [](const Model& model, py::handle features, int steps) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            FeaturePrediction prediction;
            {
              py::gil_scoped_release release;
              prediction = predict_features(hmm_of(model), sequence, steps);
            }
            py::dict out;
            out["states"] = std::move(prediction.states);
            out["mean"] = std::move(prediction.mean);
            out["variance"] = std::move(prediction.variance);
            return out;
          },
          py::arg("features"), py::arg("steps") = 1,
          "What the model expects k = 1..steps vectors after the sequence given, row k-1 each:\n"
          "a dict of 'states' (steps×N, P(q_{t+k} | O_1..t)), 'mean' and 'variance' (steps×D,\n"
          "the moments of the predictive density p(O_{t+k} | O_1..t)); zeros when impossible.")
      .def(
          "sample",
          [](const Model& model, int count, int length, std::uint64_t seed) {
            if (count < 0 || length < 0) throw py::value_error("count and length must be >= 0");
            const int d = hmm_of(model).num_dimensions();
            std::vector<SampledFeatures> sampled;
            {
              py::gil_scoped_release release;
              sampled = sample(hmm_of(model), count, length, seed);
            }
            py::array_t<double> features({count, length, d});
            py::array_t<int> states({count, length});
            auto feature_view = features.mutable_unchecked<3>();
            auto state_view = states.mutable_unchecked<2>();
            for (int s = 0; s < count; ++s) {
              const SampledFeatures& one = sampled[static_cast<std::size_t>(s)];
              for (int t = 0; t < length; ++t) {
                state_view(s, t) = one.states[static_cast<std::size_t>(t)];
                for (int f = 0; f < d; ++f) feature_view(s, t, f) = one.observations(t, f);
              }
            }
            return py::make_tuple(features, states);
          },
          py::arg("count"), py::arg("length"), py::arg("seed") = 1,
          "(features, states): a count×length×D float array and a count×length integer array\n"
          "of seeded draws; the same seed gives the same sequences on every platform (and as\n"
          "`augur sample`).")
      .def_property_readonly(
          "free_parameters", [](const Model& model) { return free_parameters(hmm_of(model)); },
          "Free parameters: per row of π and A its positive entries minus one; per state its\n"
          "positive weights minus one plus 2·D per component of positive weight.");
}

// --- training ---

const std::set<std::string> kDensityBaumWelchOptionNames = {
    "max_iterations", "tolerance",           "pseudocount", "pi_pseudocount",
    "A_pseudocount",  "weights_pseudocount", "freeze",      "weights",
    "threads",        "variance_floor",      "on_iteration"};

const char* const kDensityBaumWelchKeywords =
    "Keyword options (the core's DensityBaumWelchOptions): max_iterations (100), tolerance (0:\n"
    "run every iteration; else stop when the gain in log L is below tolerance · max(|L|, 1)),\n"
    "pseudocount (0), pi_pseudocount / A_pseudocount / weights_pseudocount (per parameter set,\n"
    "default pseudocount), freeze (kept as given: any of 'pi', 'A', 'emissions'), weights (one\n"
    "per sequence, >= 0), threads (1), variance_floor (the absolute floor as a float, or a dict\n"
    "with 'absolute' (1e-9), 'relative' (1e-3, of each feature's data variance) and\n"
    "'per_feature' (D floors)), on_iteration (called with (iteration, log L before it)). Runs\n"
    "without the GIL.";

VarianceFloor variance_floor_from_python(py::handle floor) {
  VarianceFloor result;
  if (py::isinstance<py::float_>(floor) || py::isinstance<py::int_>(floor)) {
    result.absolute = floor.cast<double>();
    return result;
  }
  if (!py::isinstance<py::dict>(floor)) {
    throw py::type_error("variance_floor: give a float (the absolute floor) or a dict");
  }
  const auto items = floor.cast<py::dict>();
  for (const auto& item : items) {
    const std::string key = py::str(item.first);
    if (key == "absolute") {
      result.absolute = item.second.cast<double>();
    } else if (key == "relative") {
      result.relative = item.second.cast<double>();
    } else if (key == "per_feature") {
      result.per_feature = py::array_t<double, py::array::forcecast>::ensure(item.second)
                               .cast<std::vector<double>>();
    } else {
      throw py::value_error("variance_floor: '" + key +
                            "' is not one of 'absolute', 'relative', 'per_feature'");
    }
  }
  return result;
}

DensityBaumWelchOptions density_baum_welch_options(const py::kwargs& kwargs) {
  DensityBaumWelchOptions options;
  if (kwargs.contains("max_iterations"))
    options.max_iterations = kwargs["max_iterations"].cast<int>();
  if (kwargs.contains("tolerance")) options.tolerance = kwargs["tolerance"].cast<double>();
  if (kwargs.contains("pseudocount")) options.pseudocount = kwargs["pseudocount"].cast<double>();
  for (const auto& [name, field] :
       {std::pair{"pi_pseudocount", &options.pi_pseudocount},
        std::pair{"A_pseudocount", &options.A_pseudocount},
        std::pair{"weights_pseudocount", &options.weights_pseudocount}}) {
    if (kwargs.contains(name) && !kwargs[name].is_none()) *field = kwargs[name].cast<double>();
  }
  if (kwargs.contains("freeze")) {
    py::object freeze = kwargs["freeze"];
    std::vector<std::string> parts;
    if (py::isinstance<py::str>(freeze)) {
      parts.push_back(freeze.cast<std::string>());
    } else {
      parts = freeze.cast<std::vector<std::string>>();
    }
    for (const std::string& part : parts) {
      if (part == "pi") {
        options.freeze_pi = true;
      } else if (part == "A") {
        options.freeze_A = true;
      } else if (part == "emissions") {
        options.freeze_emissions = true;
      } else {
        throw py::value_error("freeze: '" + part + "' is not one of 'pi', 'A', 'emissions'");
      }
    }
  }
  if (kwargs.contains("weights") && !kwargs["weights"].is_none()) {
    options.weights = py::array_t<double, py::array::forcecast>::ensure(kwargs["weights"])
                          .cast<std::vector<double>>();
  }
  if (kwargs.contains("threads")) options.threads = kwargs["threads"].cast<int>();
  if (kwargs.contains("variance_floor")) {
    options.variance_floor = variance_floor_from_python(kwargs["variance_floor"]);
  }
  if (kwargs.contains("on_iteration")) {
    options.on_iteration = python_callback(kwargs["on_iteration"]);
  }
  return options;
}

/// states, components, restarts, seed, restart_init, kmeans_iterations, label_pseudocount and
/// on_restart of train_density() and select_density_model().
DensityTrainingOptions density_training_options(const py::kwargs& kwargs) {
  DensityTrainingOptions options;
  options.baum_welch = density_baum_welch_options(kwargs);
  if (kwargs.contains("restarts")) options.restarts = kwargs["restarts"].cast<int>();
  if (kwargs.contains("seed")) options.seed = kwargs["seed"].cast<std::uint64_t>();
  if (kwargs.contains("restart_init")) {
    const auto init = kwargs["restart_init"].cast<std::string>();
    if (init == "kmeans") {
      options.restart_init = DensityRestartInit::kmeans;
    } else if (init == "random") {
      options.restart_init = DensityRestartInit::random;
    } else {
      throw py::value_error("restart_init: '" + init + "' is not 'kmeans' or 'random'");
    }
  }
  if (kwargs.contains("kmeans_iterations")) {
    options.kmeans_iterations = kwargs["kmeans_iterations"].cast<int>();
  }
  if (kwargs.contains("label_pseudocount")) {
    options.label_pseudocount = kwargs["label_pseudocount"].cast<double>();
  }
  if (kwargs.contains("on_restart")) options.on_restart = python_callback(kwargs["on_restart"]);
  return options;
}

const std::set<std::string> kDensityTrainingNames = {
    "restarts", "seed", "restart_init", "kmeans_iterations", "label_pseudocount", "on_restart"};

DensityBaumWelchResult run_density_baum_welch(const DensityHmm& initial, py::handle sequences,
                                              py::handle lengths, const py::kwargs& kwargs) {
  check_keywords(kwargs, kDensityBaumWelchOptionNames, {});
  const DensityBaumWelchOptions options = density_baum_welch_options(kwargs);
  const std::vector<FeatureSequence> batch = feature_sequences_from_python(sequences, lengths);
  py::gil_scoped_release release;
  return density_baum_welch(initial, batch, options);
}

/// A (min, max) pair or a range as two ints.
std::pair<int, int> size_range(py::handle sizes, const char* what) {
  const auto values = sizes.cast<std::vector<int>>();
  if (values.empty()) throw py::value_error(std::string(what) + ": give (min, max) or a range");
  return {*std::min_element(values.begin(), values.end()),
          *std::max_element(values.begin(), values.end())};
}

DensityBehaviorModel density_behavior_model_from_python(py::handle object,
                                                        const std::string& source) {
  return density_behavior_model_from_json(json_from_python(object, source), source);
}

}  // namespace

void register_density(py::module_& module) {
  py::class_<DensityHmm> hmm(
      module, "DensityHMM",
      "A validated, immutable HMM over feature vectors: N states, each emitting a mixture of K\n"
      "diagonal Gaussians over D features (docs/model-format.md, 'Density models').\n\n"
      "DensityHMM(pi, A, weights, means, variances): pi has N entries, A is N×N, weights N×K,\n"
      "means and variances N×K×D; rows of pi, A and weights are probability distributions\n"
      "(within 1e-6; renormalised), variances >= 1e-300. A bad value raises augur.Error with\n"
      "the JSON pointer of the cell, e.g. '/emissions/1/variances/0/1'.");
  hmm.def(py::init([](Eigen::VectorXd pi, Eigen::MatrixXd A, py::handle weights, py::handle means,
                      py::handle variances) {
            return DensityHmm(std::move(pi), std::move(A),
                              mixtures_from_python(weights, means, variances));
          }),
          py::arg("pi"), py::arg("A"), py::arg("weights"), py::arg("means"), py::arg("variances"))
      .def_property_readonly(
          "pi", [](const DensityHmm& self) -> const Eigen::VectorXd& { return self.pi(); },
          py::return_value_policy::reference_internal, "π, a read-only view (N).")
      .def_property_readonly(
          "A", [](const DensityHmm& self) -> const Eigen::MatrixXd& { return self.A(); },
          py::return_value_policy::reference_internal, "A, a read-only view (N×N).")
      .def_property_readonly(
          "weights",
          [](const DensityHmm& self) {
            py::array_t<double> out({self.num_states(), self.num_components()});
            auto view = out.mutable_unchecked<2>();
            for (int j = 0; j < self.num_states(); ++j) {
              for (int c = 0; c < self.num_components(); ++c) {
                view(j, c) = self.emissions()[static_cast<std::size_t>(j)].weights(c);
              }
            }
            return read_only(out);
          },
          "The mixture weights, N×K (read-only).")
      .def_property_readonly(
          "means", [](const DensityHmm& self) { return per_state(self, false); },
          "The component means, N×K×D (read-only).")
      .def_property_readonly(
          "variances", [](const DensityHmm& self) { return per_state(self, true); },
          "The component variances, N×K×D (read-only).")
      .def(
          "log_densities",
          [](const DensityHmm& self, py::handle features) {
            const FeatureSequence sequence = feature_sequence_from_python(features);
            check_features(self, sequence);
            Eigen::MatrixXd out(sequence.rows(), self.num_states());
            std::vector<double> row(static_cast<std::size_t>(self.num_states()));
            for (Eigen::Index t = 0; t < sequence.rows(); ++t) {
              self.log_densities(sequence.row(t).data(), row.data());
              for (int j = 0; j < self.num_states(); ++j)
                out(t, j) = row[static_cast<std::size_t>(j)];
            }
            return out;
          },
          py::arg("features"), "log b_j(O_t) for every t and state j, a T×N array.")
      .def(
          "to_dict",
          [](const DensityHmm& self) { return json_to_python(density_hmm_to_json(self)); },
          "{'pi': [...], 'A': [[...]], 'emissions': [{'weights', 'means', 'variances'}, ...]},\n"
          "the bare density HMM file format.")
      .def_static(
          "from_dict",
          [](py::handle object) {
            return density_hmm_from_json(json_from_python(object, "<dict>"), "<dict>");
          },
          py::arg("hmm"), "The density HMM of a {'pi', 'A', 'emissions'} dict.")
      .def(
          "save",
          [](const DensityHmm& self, const std::string& path) {
            write_json_file(density_hmm_to_json(self), path);
          },
          py::arg("path"), "Writes the bare density HMM JSON file that augur.load() reads.")
      .def("__repr__", [](const DensityHmm& self) {
        return "augur.DensityHMM(states=" + std::to_string(self.num_states()) +
               ", components=" + std::to_string(self.num_components()) +
               ", dimensions=" + std::to_string(self.num_dimensions()) + ")";
      });
  add_feature_methods(hmm);

  py::class_<DensityBehaviorModel, std::shared_ptr<DensityBehaviorModel>> behavior(
      module, "DensityBehaviorModel",
      "One behavior of an 'augur.behavior/1' file whose HMM is a density HMM: fed feature\n"
      "vectors by a feature encoder ('track_features'), with T_i and the threshold on L.\n"
      "Immutable; with_hmm() and with_normalizer() return changed copies.");
  behavior
      .def(py::init([](const std::string& name, const DensityHmm& hmm, py::handle encoder,
                       double expected_length, double threshold, const std::string& version,
                       const std::string& description, py::handle training) {
             nlohmann::json json = {{"format", kBehaviorFormat},
                                    {"name", name},
                                    {"version", version},
                                    {"description", description},
                                    {"encoder", json_from_python(encoder, "encoder")},
                                    {"hmm", density_hmm_to_json(hmm)},
                                    {"expected_length", expected_length},
                                    {"threshold", threshold}};
             if (!training.is_none()) json["training"] = json_from_python(training, "training");
             return density_behavior_model_from_json(json, "<arguments>");
           }),
           py::arg("name"), py::arg("hmm"), py::arg("encoder"), py::arg("expected_length"),
           py::arg("threshold"), py::arg("version") = "1.0.0", py::arg("description") = "",
           py::arg("training") = py::none(),
           "Validated as a model file is (augur.Error with the JSON pointer of a bad field); the\n"
           "encoder must measure D features.")
      .def_readonly("name", &DensityBehaviorModel::name)
      .def_readonly("version", &DensityBehaviorModel::version)
      .def_readonly("description", &DensityBehaviorModel::description)
      .def_readonly("hmm", &DensityBehaviorModel::hmm)
      .def_readonly("expected_length", &DensityBehaviorModel::expected_length, "T_i, in events.")
      .def_readonly("threshold", &DensityBehaviorModel::threshold,
                    "L_i at or above which the behavior is occurring.")
      .def_readonly("normalizer", &DensityBehaviorModel::normalizer,
                    "NormalizerBound for t = 1.. (bounds on log max_O p(O_1..t), a density: may\n"
                    "be positive), from the file or with_normalizer(); may be empty.")
      .def_property_readonly(
          "encoder",
          [](const DensityBehaviorModel& self) { return json_to_python(self.encoder.to_json()); },
          "The encoder spec, as a dict.")
      .def_property_readonly(
          "training",
          [](const DensityBehaviorModel& self) -> py::object {
            if (self.training.is_null()) return py::none();
            return json_to_python(self.training);
          },
          "The file's provenance section (a dict), or None.")
      .def(
          "with_hmm",
          [](const DensityBehaviorModel& self, const DensityHmm& hmm) {
            DensityBehaviorModel changed = self;
            changed.hmm = hmm;
            changed.normalizer.clear();  // it belonged to the old parameters
            return density_behavior_model_from_json(behavior_model_to_json(changed), "<with_hmm>");
          },
          py::arg("hmm"), "A copy with another density HMM (same D) and no normaliser.")
      .def(
          "with_normalizer",
          [](const DensityBehaviorModel& self, double relative_tolerance, std::size_t max_rounds,
             std::size_t max_boxes, std::size_t node_budget, std::size_t beam_width) {
            DensityNormalizerOptions options;
            options.relative_tolerance = relative_tolerance;
            options.max_rounds = max_rounds;
            options.max_boxes = max_boxes;
            options.node_budget = node_budget;
            options.beam_width = beam_width;
            py::gil_scoped_release release;
            return with_normalizer(self, options);
          },
          py::arg("relative_tolerance") = DensityNormalizerOptions{}.relative_tolerance,
          py::arg("max_rounds") = DensityNormalizerOptions{}.max_rounds,
          py::arg("max_boxes") = DensityNormalizerOptions{}.max_boxes,
          py::arg("node_budget") = DensityNormalizerOptions{}.node_budget,
          py::arg("beam_width") = DensityNormalizerOptions{}.beam_width,
          "A copy with the density normaliser computed up to ceil(2 T_i), as augurd does on\n"
          "load (kept as it is when the model already has one; docs/density-normalizer.md).")
      .def(
          "to_dict",
          [](const DensityBehaviorModel& self) {
            return json_to_python(behavior_model_to_json(self));
          },
          "The model file's JSON, as a dict.")
      .def_static(
          "from_dict",
          [](py::handle object, const std::string& source) {
            return density_behavior_model_from_python(object, source);
          },
          py::arg("model"), py::arg("source") = "<dict>",
          "Validates a density model file's JSON given as a dict.")
      .def(
          "save",
          [](const DensityBehaviorModel& self, const std::string& path) {
            write_json_file(behavior_model_to_json(self), path);
          },
          py::arg("path"), "Writes the 'augur.behavior/1' file (augurd and augur.load read it).")
      .def("__repr__", [](const DensityBehaviorModel& self) {
        return "augur.DensityBehaviorModel(name=" +
               py::repr(py::str(self.name)).cast<std::string>() +
               ", states=" + std::to_string(self.hmm.num_states()) +
               ", components=" + std::to_string(self.hmm.num_components()) +
               ", dimensions=" + std::to_string(self.hmm.num_dimensions()) +
               ", encoder=" + py::repr(py::str(self.encoder.name)).cast<std::string>() + ")";
      });
  add_feature_methods(behavior);

  py::class_<PyDensityForwardFilter>(
      module, "DensityForwardFilter",
      "The online forward filter of a density model (what augurd runs per agent and model):\n"
      "observe() one feature vector at a time. The same bits as model.filter() and score().")
      .def(py::init(&filter_of), py::arg("model"), "For a DensityHMM or a DensityBehaviorModel.")
      .def(
          "observe",
          [](PyDensityForwardFilter& self, const Eigen::VectorXd& features) {
            return self.filter().observe(features);
          },
          py::arg("features"),
          "Adds one vector of D finite values; returns log p(O_1..t). A value that is not\n"
          "finite, or another D, raises ValueError and changes nothing.")
      .def(
          "reset", [](PyDensityForwardFilter& self) { self.filter().reset(); },
          "Forgets every observation.")
      .def_property_readonly(
          "log_likelihood",
          [](PyDensityForwardFilter& self) { return self.filter().log_likelihood(); },
          "log p(O_1..t); 0 before any observation, -inf once impossible.")
      .def_property_readonly("length",
                             [](PyDensityForwardFilter& self) { return self.filter().length(); })
      .def_property_readonly(
          "impossible", [](PyDensityForwardFilter& self) { return self.filter().impossible(); })
      .def_property_readonly(
          "state_probabilities",
          [](PyDensityForwardFilter& self) {
            return Eigen::VectorXd(self.filter().state_probabilities());
          },
          "P(q_t = i | O_1..t) (N); π before any observation, zeros once impossible.");

  module.def(
      "nonexclusive_likelihood",
      [](const DensityBehaviorModel& model, py::handle features) {
        const FeatureSequence prefix = feature_sequence_from_python(features);
        Likelihood result{};
        {
          py::gil_scoped_release release;
          const DensityBehaviorModel ready = with_normalizer(model);
          result = nonexclusive_likelihood(
              log_likelihood(ready.hmm, prefix), static_cast<std::size_t>(prefix.rows()),
              ready.expected_length, ready.normalizer, density_log_growth(ready.hmm));
        }
        return py::make_tuple(result.value, result.exact);
      },
      py::arg("model"), py::arg("features"),
      "(L, exact) of a density model for the prefix O_1..t of feature vectors given (a (t, D)\n"
      "array): p(O_1..t | λ) / max_O' p(O'_1..t | λ) · min(t, T_i) / T_i, past the normaliser's\n"
      "table with its growth bound per step, as augurd computes it.");

  // --- training ---
  py::class_<DensityBaumWelchResult>(module, "DensityBaumWelchResult",
                                     "What Baum-Welch for a density HMM gives back.")
      .def_readonly("model", &DensityBaumWelchResult::model, "The re-estimated DensityHMM.")
      .def_property_readonly(
          "loglik_history",
          [](const DensityBaumWelchResult& self) {
            return py::array_t<double>(static_cast<py::ssize_t>(self.loglik_history.size()),
                                       self.loglik_history.data());
          },
          "L_0..L_n: the total (weighted) log-likelihood after k iterations.")
      .def_readonly("skipped_sequences", &DensityBaumWelchResult::skipped_sequences,
                    "Indices of sequences that are empty, of weight 0, or impossible.")
      .def_readonly("iterations", &DensityBaumWelchResult::iterations)
      .def_readonly("converged", &DensityBaumWelchResult::converged)
      .def_property_readonly(
          "variance_floor",
          [](const DensityBaumWelchResult& self) { return Eigen::VectorXd(self.variance_floor); },
          "The floor f_d applied to the re-estimated variances (D).");

  py::class_<DensityTrainingResult>(module, "DensityTrainingResult",
                                    "The best of the seeded restarts.")
      .def_readonly("best", &DensityTrainingResult::best,
                    "The winning restart's DensityBaumWelchResult.")
      .def_property_readonly(
          "model", [](const DensityTrainingResult& self) { return self.best.model; }, "best.model.")
      .def_readonly("best_restart", &DensityTrainingResult::best_restart)
      .def_readonly("restart_logliks", &DensityTrainingResult::restart_logliks);

  py::class_<DensitySelectionCandidate>(module, "DensitySelectionCandidate",
                                        "One size (N states, K components) tried.")
      .def_readonly("states", &DensitySelectionCandidate::states)
      .def_readonly("components", &DensitySelectionCandidate::components)
      .def_readonly("parameters", &DensitySelectionCandidate::parameters)
      .def_readonly("loglik", &DensitySelectionCandidate::loglik)
      .def_readonly("bic", &DensitySelectionCandidate::bic)
      .def_readonly("heldout_loglik", &DensitySelectionCandidate::heldout_loglik)
      .def("__repr__", [](const DensitySelectionCandidate& self) {
        return "DensitySelectionCandidate(states=" + std::to_string(self.states) +
               ", components=" + std::to_string(self.components) +
               ", loglik=" + py::repr(py::float_(self.loglik)).cast<std::string>() +
               ", bic=" + py::repr(py::float_(self.bic)).cast<std::string>() + ")";
      });

  py::class_<DensitySelectionResult>(module, "DensitySelectionResult",
                                     "Model selection's outcome over density HMMs.")
      .def_readonly("best", &DensitySelectionResult::best, "The winner's DensityTrainingResult.")
      .def_property_readonly(
          "model", [](const DensitySelectionResult& self) { return self.best.best.model; },
          "best.best.model.")
      .def_readonly("best_states", &DensitySelectionResult::best_states)
      .def_readonly("best_components", &DensitySelectionResult::best_components)
      .def_readonly("candidates", &DensitySelectionResult::candidates)
      .def_readonly("heldout", &DensitySelectionResult::heldout);

  hmm.def(
      "fit",
      [](const DensityHmm& self, py::handle sequences, py::handle lengths,
         const py::kwargs& kwargs) {
        return run_density_baum_welch(self, sequences, lengths, kwargs);
      },
      py::arg("sequences"), py::arg("lengths") = py::none(),
      (std::string("Baum-Welch from this model (which stays as it is): a DensityBaumWelchResult\n"
                   "whose model is the trained DensityHMM. sequences as in score_many.\n") +
       kDensityBaumWelchKeywords)
          .c_str());
  module.def("density_baum_welch", &run_density_baum_welch, py::arg("initial"),
             py::arg("sequences"), py::arg("lengths") = py::none(),
             (std::string("Baum-Welch from `initial`; the same as initial.fit(...).\n") +
              kDensityBaumWelchKeywords)
                 .c_str());
  module.def(
      "train_density",
      [](py::handle sequences, py::handle lengths, int states, int components,
         const py::kwargs& kwargs) {
        check_keywords(kwargs, kDensityBaumWelchOptionNames, kDensityTrainingNames);
        DensityTrainingOptions options = density_training_options(kwargs);
        options.states = states;
        options.components = components;
        const std::vector<FeatureSequence> batch =
            feature_sequences_from_python(sequences, lengths);
        py::gil_scoped_release release;
        return train_density(batch, options);
      },
      py::arg("sequences"), py::arg("lengths") = py::none(), py::kw_only(), py::arg("states"),
      py::arg("components") = 1,
      (std::string(
           "Training from scratch, as `augur train --states N --components K` on a feature\n"
           "sequence file: `restarts` (1) seeded initial models (restart 0 from k-means with\n"
           "`seed` (1), later ones as `restart_init` says: 'kmeans' or 'random'), each through\n"
           "Baum-Welch; the best final log L wins. Also kmeans_iterations (50),\n"
           "label_pseudocount (1.0), on_restart(index, log L). Returns a "
           "DensityTrainingResult.\n") +
       kDensityBaumWelchKeywords)
          .c_str());
  module.def(
      "select_density_model",
      [](py::handle sequences, py::handle lengths, py::handle states, py::handle components,
         const std::string& criterion, int heldout_every, const py::kwargs& kwargs) {
        check_keywords(kwargs, kDensityBaumWelchOptionNames, kDensityTrainingNames);
        DensitySelectionOptions options;
        std::tie(options.min_states, options.max_states) = size_range(states, "states");
        std::tie(options.min_components, options.max_components) =
            size_range(components, "components");
        if (criterion == "bic") {
          options.criterion = SelectionCriterion::bic;
        } else if (criterion == "heldout") {
          options.criterion = SelectionCriterion::heldout;
        } else {
          throw py::value_error("criterion: '" + criterion + "' is not 'bic' or 'heldout'");
        }
        options.heldout_every = heldout_every;
        options.training = density_training_options(kwargs);
        const std::vector<FeatureSequence> batch =
            feature_sequences_from_python(sequences, lengths);
        py::gil_scoped_release release;
        return select_density_model(batch, options);
      },
      py::arg("sequences"), py::arg("lengths") = py::none(), py::kw_only(), py::arg("states"),
      py::arg("components") = std::vector<int>{1}, py::arg("criterion") = "bic",
      py::arg("heldout_every") = 5,
      (std::string(
           "Model selection over N = min(states)..max(states) and K = min(components)..\n"
           "max(components) (pairs or ranges), as `augur train --states MIN:MAX\n"
           "--components MIN:MAX --select`: each size trained as by train_density(); 'bic'\n"
           "keeps the lowest BIC, 'heldout' the best log L on every heldout_every-th\n"
           "sequence. Returns a DensitySelectionResult.\n") +
       kDensityBaumWelchKeywords)
          .c_str());
}

}  // namespace augur::python
