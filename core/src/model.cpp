// model.cpp: the "augur.behavior/1" model codec (JSON <-> BehaviorModel), with full validation.
#include "augur/core/model.hpp"

#include <cmath>
#include <utility>

#include "augur/core/json_numbers.hpp"
#include "augur/core/mirror.hpp"
#include "json_fields.hpp"

namespace augur {
namespace {

const std::vector<std::string> kModelKeys = {
    "format",          "name",      "version",    "description", "encoder", "hmm",
    "expected_length", "threshold", "normalizer", "training", "symmetry"};

Error located(const Error& error, const std::string& source) {
  return Error(error.id(), source, error.location(), error.rule());
}

// A JSON array of numbers at `path`; every element must be a finite number.
std::vector<double> number_array(const nlohmann::json& json, const std::string& path,
                                 const std::string& source) {
  if (!json.is_array()) {
    throw Error("augur.model.201", source, path,
                "expected an array of numbers, found " + detail::json_type_name(json));
  }
  std::vector<double> values;
  values.reserve(json.size());
  for (std::size_t k = 0; k < json.size(); ++k) {
    const auto& element = json[k];
    const std::string where = path + "/" + std::to_string(k);
    if (!element.is_number()) {
      throw Error("augur.model.202", source, where,
                  "expected a number, found " + detail::json_type_name(element) +
                      (element.is_string() ? " (" + element.dump() + ")" : ""));
    }
    values.push_back(element.get<double>());
  }
  return values;
}

// A JSON array of equal-length number arrays as a matrix; `columns` < 0 means "any, but equal".
Eigen::MatrixXd number_matrix(const nlohmann::json& json, const std::string& path,
                              const std::string& source, const std::string& name) {
  if (!json.is_array() || json.empty()) {
    throw Error(
        "augur.model.201", source, path,
        name + " must be a non-empty array of rows, found " +
            (json.is_array() ? std::string("an empty array") : detail::json_type_name(json)));
  }
  Eigen::MatrixXd matrix;
  for (std::size_t i = 0; i < json.size(); ++i) {
    const std::string row_path = path + "/" + std::to_string(i);
    const std::vector<double> row = number_array(json[i], row_path, source);
    if (i == 0)
      matrix.resize(static_cast<Eigen::Index>(json.size()), static_cast<Eigen::Index>(row.size()));
    if (static_cast<Eigen::Index>(row.size()) != matrix.cols()) {
      throw Error("augur.model.201", source, row_path,
                  name + " row " + std::to_string(i) + " has " + std::to_string(row.size()) +
                      " entries, expected " + std::to_string(matrix.cols()) + " like row 0");
    }
    for (std::size_t k = 0; k < row.size(); ++k) {
      matrix(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = row[k];
    }
  }
  return matrix;
}

nlohmann::json vector_to_json(const Eigen::VectorXd& vector) {
  return std::vector<double>(vector.begin(), vector.end());
}

// A matrix as a JSON array of its rows.
nlohmann::json rows_to_json(const Eigen::MatrixXd& matrix) {
  nlohmann::json json = nlohmann::json::array();
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) json.push_back(vector_to_json(matrix.row(i)));
  return json;
}

// `densities`: the bounds are of a density, which may exceed 1 (log_upper > 0 allowed).
std::vector<NormalizerBound> normalizer_from_json(const nlohmann::json& json,
                                                  const std::string& source, bool densities) {
  if (!json.is_array()) {
    throw Error("augur.model.401", source, "/normalizer",
                "expected an array of {log_lower, log_upper, exact}, found " +
                    detail::json_type_name(json));
  }
  std::vector<NormalizerBound> bounds;
  for (std::size_t k = 0; k < json.size(); ++k) {
    const std::string path = "/normalizer/" + std::to_string(k);
    const detail::JsonFields fields(json[k], path, source);
    fields.reject_unknown_keys({"log_lower", "log_upper", "exact"});
    // A log bound is a finite number, or null for -inf (no sequence of that length is possible).
    auto log_bound = [&](const std::string& key) {
      return fields.at(key).is_null() ? number_or_neg_inf(nullptr) : fields.number(key);
    };
    NormalizerBound bound{log_bound("log_lower"), log_bound("log_upper"), false};
    if (!fields.at("exact").is_boolean()) {
      throw fields.error("augur.model.102", "exact", "expected a boolean");
    }
    bound.exact = fields.at("exact").get<bool>();
    if (bound.log_lower > bound.log_upper || (!densities && bound.log_upper > 0.0)) {
      throw Error("augur.model.401", source, path,
                  densities ? "bounds must satisfy log_lower <= log_upper"
                            : "bounds must satisfy log_lower <= log_upper <= 0");
    }
    bounds.push_back(bound);
  }
  return bounds;
}

}  // namespace

bool is_valid_model_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

Hmm hmm_from_json(const nlohmann::json& json, const std::string& source, const std::string& path,
                  const std::vector<std::string>& allowed_extra_keys) {
  const detail::JsonFields fields(json, path, source);
  std::vector<std::string> allowed = {"pi", "A", "B"};
  allowed.insert(allowed.end(), allowed_extra_keys.begin(), allowed_extra_keys.end());
  fields.reject_unknown_keys(allowed);
  const std::vector<double> pi_values = number_array(fields.at("pi"), path + "/pi", source);
  const Eigen::MatrixXd A = number_matrix(fields.at("A"), path + "/A", source, "A");
  const Eigen::MatrixXd B = number_matrix(fields.at("B"), path + "/B", source, "B");
  const Eigen::VectorXd pi = Eigen::Map<const Eigen::VectorXd>(
      pi_values.data(), static_cast<Eigen::Index>(pi_values.size()));
  if (auto error = Hmm::check(pi, A, B)) throw error->relocated(source, path);
  return Hmm(pi, A, B);
}

DensityHmm density_hmm_from_json(const nlohmann::json& json, const std::string& source,
                                 const std::string& path,
                                 const std::vector<std::string>& allowed_extra_keys) {
  const detail::JsonFields fields(json, path, source);
  std::vector<std::string> allowed = {"pi", "A", "emissions"};
  allowed.insert(allowed.end(), allowed_extra_keys.begin(), allowed_extra_keys.end());
  fields.reject_unknown_keys(allowed);
  const std::vector<double> pi_values = number_array(fields.at("pi"), path + "/pi", source);
  const Eigen::MatrixXd A = number_matrix(fields.at("A"), path + "/A", source, "A");
  const nlohmann::json& states = fields.at("emissions");
  const std::string states_path = path + "/emissions";
  if (!states.is_array() || states.empty()) {
    throw Error("augur.model.201", source, states_path,
                "emissions must be a non-empty array with one mixture per state, found " +
                    (states.is_array() ? std::string("an empty array")
                                       : detail::json_type_name(states)));
  }
  std::vector<GaussianMixture> emissions;
  for (std::size_t j = 0; j < states.size(); ++j) {
    const std::string state_path = states_path + "/" + std::to_string(j);
    const detail::JsonFields state(states[j], state_path, source);
    state.reject_unknown_keys({"weights", "means", "variances"});
    const std::vector<double> weights = number_array(state.at("weights"), state_path + "/weights", source);
    emissions.push_back(GaussianMixture{
        Eigen::Map<const Eigen::VectorXd>(weights.data(), static_cast<Eigen::Index>(weights.size())),
        number_matrix(state.at("means"), state_path + "/means", source, "means"),
        number_matrix(state.at("variances"), state_path + "/variances", source, "variances")});
  }
  const Eigen::VectorXd pi = Eigen::Map<const Eigen::VectorXd>(
      pi_values.data(), static_cast<Eigen::Index>(pi_values.size()));
  if (auto error = DensityHmm::check(pi, A, emissions)) throw error->relocated(source, path);
  return DensityHmm(pi, A, std::move(emissions));
}

nlohmann::json density_hmm_to_json(const DensityHmm& hmm) {
  nlohmann::json emissions = nlohmann::json::array();
  for (const GaussianMixture& b : hmm.emissions()) {
    emissions.push_back({{"weights", vector_to_json(b.weights)},
                         {"means", rows_to_json(b.means)},
                         {"variances", rows_to_json(b.variances)}});
  }
  return {{"pi", vector_to_json(hmm.pi())}, {"A", rows_to_json(hmm.A())}, {"emissions", emissions}};
}

namespace {

// What differs between the two kinds of behavior model: how the HMM is read and matched to the
// encoder, and which normaliser and mirror checks apply.
template <class HmmType>
struct HmmKind;

template <>
struct HmmKind<Hmm> {
  // Densities: no. A discrete normaliser bounds a probability, so log_upper <= 0.
  static constexpr bool kDensities = false;
  static Hmm read(const nlohmann::json& json, const EncoderSpec& encoder,
                  const std::string& source) {
    if (json.is_object() && json.contains("emissions")) {
      if (encoder.feature_based()) {
        throw Error("augur.model.303", source, "/hmm/emissions",
                    "a density model (its HMM has \"emissions\") where a discrete one is "
                    "expected: this reads models over symbols only");
      }
      throw Error("augur.model.303", source, "/hmm/emissions",
                  "a density HMM (\"emissions\") is fed feature vectors, but encoder \"" +
                      encoder.name + "\" emits symbols; use \"track_features\"");
    }
    if (encoder.feature_based()) {
      throw Error("augur.model.303", source, "/hmm",
                  "encoder \"" + encoder.name +
                      "\" emits feature vectors: the HMM needs \"emissions\" (a density HMM), "
                      "not \"B\"");
    }
    Hmm hmm = hmm_from_json(json, source, "/hmm");
    if (hmm.num_symbols() != encoder.alphabet_size()) {
      throw Error("augur.model.303", source, "/hmm/B/0",
                  "B has M = " + std::to_string(hmm.num_symbols()) + " symbols, but encoder \"" +
                      encoder.name + "\" emits " + std::to_string(encoder.alphabet_size()));
    }
    return hmm;
  }
  static std::optional<Error> check_bounds(const Hmm& hmm, const std::vector<NormalizerBound>& bounds) {
    return check_normalizer(hmm, bounds);
  }
  static std::optional<Error> check_mirror(const Hmm& hmm, const EncoderSpec& encoder) {
    return check_mirror_tied(hmm, encoder.mirror_symbols());
  }
  static nlohmann::json to_json(const Hmm& hmm) { return hmm_to_json(hmm); }
};

template <>
struct HmmKind<DensityHmm> {
  static constexpr bool kDensities = true;
  static DensityHmm read(const nlohmann::json& json, const EncoderSpec& encoder,
                         const std::string& source) {
    if (!encoder.feature_based()) {
      throw Error("augur.model.303", source, "/hmm",
                  "encoder \"" + encoder.name +
                      "\" emits symbols: a density HMM needs a feature encoder (\"track_features\")");
    }
    DensityHmm hmm = density_hmm_from_json(json, source, "/hmm");
    if (hmm.num_dimensions() != encoder.feature_dimensions()) {
      throw Error("augur.model.303", source, "/hmm/emissions/0/means/0",
                  "the means have D = " + std::to_string(hmm.num_dimensions()) +
                      " features, but encoder \"" + encoder.name + "\" lists " +
                      std::to_string(encoder.feature_dimensions()));
    }
    return hmm;
  }
  static std::optional<Error> check_bounds(const DensityHmm& hmm,
                                           const std::vector<NormalizerBound>& bounds) {
    return check_density_normalizer(hmm, bounds);
  }
  static std::optional<Error> check_mirror(const DensityHmm& hmm, const EncoderSpec& encoder) {
    return check_mirror_tied(hmm, encoder.mirror_feature_signs());
  }
  static nlohmann::json to_json(const DensityHmm& hmm) { return density_hmm_to_json(hmm); }
};

template <class HmmType>
BehaviorModelOf<HmmType> behavior_from_json(const nlohmann::json& json, const std::string& source) {
  using Kind = HmmKind<HmmType>;
  const detail::JsonFields fields(json, "", source);
  fields.reject_unknown_keys(kModelKeys);
  const std::string format = fields.string("format");
  if (format != kBehaviorFormat) {
    throw fields.error(
        "augur.model.105", "format",
        "unsupported format \"" + format + "\", expected \"" + kBehaviorFormat + "\"");
  }
  const std::string name = fields.string("name");
  if (!is_valid_model_name(name)) {
    throw fields.error("augur.model.106", "name",
                       "name \"" + name + "\" must be 1-64 characters of [A-Za-z0-9_.-]");
  }
  EncoderSpec encoder;
  try {
    encoder = parse_encoder_spec(fields.at("encoder"), "/encoder");
  } catch (const Error& error) {
    throw located(error, source);
  }
  HmmType hmm = Kind::read(fields.at("hmm"), encoder, source);
  const double expected_length = fields.number("expected_length");
  if (!(expected_length > 0.0)) {
    throw fields.error("augur.model.107", "expected_length", "expected_length (T_i) must be > 0");
  }
  const double threshold = fields.number("threshold");
  if (!(threshold > 0.0 && threshold <= 1.0)) {
    throw fields.error("augur.model.108", "threshold", "threshold must lie in (0, 1]");
  }
  BehaviorModelOf<HmmType> model{name,
                                 fields.string("version"),
                                 fields.string_or("description", ""),
                                 encoder,
                                 std::move(hmm),
                                 expected_length,
                                 threshold,
                                 {},
                                 nullptr};
  if (fields.has("normalizer")) {
    model.normalizer = normalizer_from_json(fields.at("normalizer"), source, Kind::kDensities);
    if (auto error = Kind::check_bounds(model.hmm, model.normalizer)) throw located(*error, source);
  }
  if (fields.has("symmetry")) {
    const std::string symmetry = fields.string("symmetry");
    if (symmetry != "mirror" && symmetry != "none") {
      throw fields.error("augur.model.304", "symmetry",
                         "unknown symmetry \"" + symmetry + "\", expected \"mirror\" or \"none\"");
    }
    model.mirror_symmetric = symmetry == "mirror";
  }
  if (model.mirror_symmetric) {
    if (!model.encoder.tracks_based() && !model.encoder.feature_based()) {
      throw fields.error("augur.model.304", "symmetry",
                         "\"mirror\" needs a track encoder; an external encoder's symbols have no mirror");
    }
    if (auto error = Kind::check_mirror(model.hmm, model.encoder)) {
      throw error->relocated(source, "/hmm");
    }
  }
  if (fields.has("training")) {
    if (!fields.at("training").is_object()) {
      throw fields.error("augur.model.102", "training", "expected an object");
    }
    model.training = fields.at("training");
  }
  return model;
}

template <class HmmType>
nlohmann::json behavior_to_json(const BehaviorModelOf<HmmType>& model) {
  nlohmann::json json = {{"format", kBehaviorFormat},
                         {"name", model.name},
                         {"version", model.version},
                         {"description", model.description},
                         {"encoder", model.encoder.to_json()},
                         {"hmm", HmmKind<HmmType>::to_json(model.hmm)},
                         {"expected_length", model.expected_length},
                         {"threshold", model.threshold}};
  if (!model.normalizer.empty()) {
    nlohmann::json bounds = nlohmann::json::array();
    for (const auto& bound : model.normalizer) {
      bounds.push_back({{"log_lower", json_number(bound.log_lower)},
                        {"log_upper", json_number(bound.log_upper)},
                        {"exact", bound.exact}});
    }
    json["normalizer"] = bounds;
  }
  if (model.mirror_symmetric) json["symmetry"] = "mirror";
  if (model.training.is_object()) json["training"] = model.training;
  return json;
}

}  // namespace

BehaviorModel behavior_model_from_json(const nlohmann::json& json, const std::string& source) {
  return behavior_from_json<Hmm>(json, source);
}

bool is_density_model_json(const nlohmann::json& json) {
  return json.is_object() && json.contains("hmm") && json["hmm"].is_object() &&
         json["hmm"].contains("emissions");
}

DensityBehaviorModel density_behavior_model_from_json(const nlohmann::json& json,
                                                      const std::string& source) {
  return behavior_from_json<DensityHmm>(json, source);
}

DensityBehaviorModel load_density_behavior_model(const std::string& path) {
  return density_behavior_model_from_json(read_json_file(path), path);
}

BehaviorModel load_behavior_model(const std::string& path) {
  return behavior_model_from_json(read_json_file(path), path);
}

ModelFile model_file_from_json(const nlohmann::json& json, const std::string& source) {
  if (json.is_object() && json.contains("format")) {
    BehaviorModel model = behavior_model_from_json(json, source);
    Hmm hmm = model.hmm;
    return {std::move(model), std::move(hmm)};
  }
  return {std::nullopt, hmm_from_json(json, source)};
}

ModelFile read_model_file(const std::string& path) {
  return model_file_from_json(read_json_file(path), path);
}

AnyModelFile any_model_file_from_json(const nlohmann::json& json, const std::string& source,
                                      const std::vector<std::string>& bare_extra_keys) {
  if (json.is_object() && json.contains("format")) {
    if (is_density_model_json(json)) {
      DensityBehaviorModel model = density_behavior_model_from_json(json, source);
      DensityHmm hmm = model.hmm;
      return DensityModelFile{std::move(model), std::move(hmm)};
    }
    return model_file_from_json(json, source);
  }
  if (json.is_object() && json.contains("emissions")) {
    return DensityModelFile{std::nullopt, density_hmm_from_json(json, source, "", bare_extra_keys)};
  }
  return ModelFile{std::nullopt, hmm_from_json(json, source, "", bare_extra_keys)};
}

AnyModelFile read_any_model_file(const std::string& path,
                                 const std::vector<std::string>& bare_extra_keys) {
  return any_model_file_from_json(read_json_file(path), path, bare_extra_keys);
}

nlohmann::json hmm_to_json(const Hmm& hmm) {
  return {{"pi", vector_to_json(hmm.pi())}, {"A", rows_to_json(hmm.A())}, {"B", rows_to_json(hmm.B())}};
}

nlohmann::json behavior_model_to_json(const BehaviorModel& model) {
  return behavior_to_json(model);
}

nlohmann::json behavior_model_to_json(const DensityBehaviorModel& model) {
  return behavior_to_json(model);
}

BehaviorModel with_normalizer(BehaviorModel model, const NormalizerOptions& options) {
  if (model.normalizer.empty()) {
    model.normalizer = compute_normalizer(model.hmm, normalizer_horizon(model), options);
  }
  return model;
}

DensityBehaviorModel with_normalizer(DensityBehaviorModel model,
                                     const DensityNormalizerOptions& options) {
  if (model.normalizer.empty()) {
    model.normalizer = compute_density_normalizer(model.hmm, normalizer_horizon(model), options);
  }
  return model;
}

}  // namespace augur
