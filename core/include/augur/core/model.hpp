// model.hpp: behavior models ("augur.behavior/1" files) and their JSON codec.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "augur/core/density_hmm.hpp"
#include "augur/core/density_normalizer.hpp"
#include "augur/core/encoder.hpp"
#include "augur/core/error.hpp"
#include "augur/core/hmm.hpp"
#include "augur/core/normalizer.hpp"

namespace augur {

inline constexpr const char* kBehaviorFormat = "augur.behavior/1";
/// Files larger than this are rejected before parsing (a model is a few KB).
inline constexpr std::size_t kMaxModelFileBytes = 8u * 1024u * 1024u;
/// JSON nested deeper than this is rejected while parsing, before any tree is built.
inline constexpr std::size_t kMaxJsonDepth = 64;

/// One behavior: an HMM, the encoder that feeds it, and what the recogniser needs.
/// See docs/model-format.md and schemas/behavior-model.schema.json. HmmType is Hmm (symbols from
/// a symbol encoder) or DensityHmm (feature vectors from a feature encoder).
template <class HmmType>
struct BehaviorModelOf {
  std::string name;
  std::string version;
  std::string description;
  EncoderSpec encoder;
  HmmType hmm;
  double expected_length;  ///< T_i, in events (> 0)
  double threshold;        ///< L_i at or above which the behavior is "occurring", in (0, 1]
  /// Bounds for t = 1..normalizer.size(); empty until computed (see with_normalizer()).
  std::vector<NormalizerBound> normalizer;
  nlohmann::json training;  ///< provenance, free-form object; null when absent
  /// "symmetry": "mirror" in the file: a lap and its mirror image score the same, because the
  /// HMM's states are mirror-tied (mirror.hpp); checked when the file is loaded.
  bool mirror_symmetric = false;
};

/// A behavior over symbols (the paper's discrete HMM).
using BehaviorModel = BehaviorModelOf<Hmm>;
/// A behavior over feature vectors: a DensityHmm fed by the "track_features" encoder.
using DensityBehaviorModel = BehaviorModelOf<DensityHmm>;

/// True for a valid model name: 1-64 characters of [A-Za-z0-9_.-] (file names and topics stay
/// safe).
bool is_valid_model_name(const std::string& name);

/// Parses JSON text with the depth limit, so hostile input can't overflow the stack.
/// @throws augur::Error [augur.json.*] naming `source` and the line/column.
nlohmann::json parse_json_text(const std::string& text, const std::string& source);

/// Reads and parses a JSON file (size-limited, depth-limited).
/// @throws augur::Error naming the file.
nlohmann::json read_json_file(const std::string& path, std::size_t max_bytes = kMaxModelFileBytes);

/// Validates a behavior-model JSON object and builds the model. Unknown keys are rejected.
/// @throws augur::Error naming `source`, the JSON pointer and the rule.
BehaviorModel behavior_model_from_json(const nlohmann::json& json, const std::string& source);

/// Parses a bare HMM object {"pi": [...], "A": [[...]], "B": [[...]]} (extra keys rejected
/// unless listed in `allowed_extra_keys`).
/// @throws augur::Error
Hmm hmm_from_json(const nlohmann::json& json, const std::string& source,
                  const std::string& path = "",
                  const std::vector<std::string>& allowed_extra_keys = {});

/// Parses a density HMM object {"pi": [N], "A": [[N]*N], "emissions": [{"weights": [K],
/// "means": [[D]*K], "variances": [[D]*K]}*N]} (see docs/model-format.md); extra keys rejected
/// unless listed in `allowed_extra_keys`.
/// @throws augur::Error naming `source` and the JSON pointer under `path`, e.g.
///         "/hmm/emissions/2/variances/0/1".
DensityHmm density_hmm_from_json(const nlohmann::json& json, const std::string& source,
                                 const std::string& path = "",
                                 const std::vector<std::string>& allowed_extra_keys = {});
nlohmann::json density_hmm_to_json(const DensityHmm& hmm);

/// True when a behavior-model JSON object holds a density HMM (its "hmm" has "emissions").
bool is_density_model_json(const nlohmann::json& json);

/// Validates a behavior-model JSON object whose HMM is a density HMM and builds the model: the
/// same keys and rules as behavior_model_from_json(), with "hmm" a density HMM
/// (density_hmm_from_json) and "encoder" a feature encoder with one feature per dimension.
/// @throws augur::Error naming `source`, the JSON pointer and the rule.
DensityBehaviorModel density_behavior_model_from_json(const nlohmann::json& json,
                                                      const std::string& source);

/// Loads a behavior model file.
/// @throws augur::Error
BehaviorModel load_behavior_model(const std::string& path);
/// Loads a density behavior model file.
/// @throws augur::Error
DensityBehaviorModel load_density_behavior_model(const std::string& path);

/// What a discrete model file holds: a behavior model ('augur.behavior/1', recognised by its
/// "format" key) or a bare HMM {"pi", "A", "B"}. `hmm` is the model's HMM either way.
struct ModelFile {
  std::optional<BehaviorModel> behavior;  ///< empty for a bare HMM
  Hmm hmm;
};

/// The model of a discrete model file's JSON, of either form, validated.
/// @throws augur::Error naming `source`, the JSON pointer and the rule.
ModelFile model_file_from_json(const nlohmann::json& json, const std::string& source);

/// Reads and validates a discrete model file of either form (behavior model or bare HMM).
/// It stays discrete: a ModelFile holds an Hmm, which a density HMM is not, and its callers that
/// take symbols rely on that. A density file is refused with augur.model.303 ("a density model
/// ... where a discrete one is expected"); read_any_model_file() reads files of either kind.
/// @throws augur::Error naming the file.
ModelFile read_model_file(const std::string& path);

/// What a density model file holds: a density behavior model, or a bare density HMM
/// {"pi", "A", "emissions"}. `hmm` is the model's HMM either way (as ModelFile's).
struct DensityModelFile {
  std::optional<DensityBehaviorModel> behavior;  ///< empty for a bare HMM
  DensityHmm hmm;
};

/// A model file of either kind, told apart by its content: a behavior model whose "hmm" has
/// "emissions" (is_density_model_json), or a bare object with "emissions", is a density model;
/// anything else is read as a discrete one. What `augur score` and augur.load() take.
using AnyModelFile = std::variant<ModelFile, DensityModelFile>;

/// The model of a model file's JSON, of either kind and either form, validated: a density
/// behavior model as density_behavior_model_from_json() (load_density_behavior_model) reads it,
/// a discrete one as model_file_from_json(). A bare HMM may carry `bare_extra_keys` besides its
/// matrices (`augur train --init` writes "loglik_history" beside one).
/// @throws augur::Error naming `source`, the JSON pointer and the rule.
AnyModelFile any_model_file_from_json(const nlohmann::json& json, const std::string& source,
                                      const std::vector<std::string>& bare_extra_keys = {});

/// Reads and validates a model file of either kind.
/// @throws augur::Error naming the file.
AnyModelFile read_any_model_file(const std::string& path,
                                 const std::vector<std::string>& bare_extra_keys = {});

nlohmann::json hmm_to_json(const Hmm& hmm);
nlohmann::json behavior_model_to_json(const BehaviorModel& model);
nlohmann::json behavior_model_to_json(const DensityBehaviorModel& model);

/// The normaliser horizon used for a model: ceil(2 * T_i), at least 1. A T_i whose horizon no
/// std::size_t holds (only a bad file or descriptor has one: callers refuse any horizon above
/// what they compute) gives the largest std::size_t instead of an out-of-range conversion.
template <class HmmType>
std::size_t normalizer_horizon(const BehaviorModelOf<HmmType>& model) {
  const double steps = std::ceil(2.0 * model.expected_length);
  // The largest std::size_t as a double (2^64 where it has 64 bits): a double below it converts.
  constexpr auto kLargest = std::numeric_limits<std::size_t>::max();
  if (!(steps < static_cast<double>(kLargest))) return kLargest;
  return std::max<std::size_t>(1, static_cast<std::size_t>(steps));
}

/// Returns `model` with its normaliser computed up to normalizer_horizon(), unless present.
BehaviorModel with_normalizer(BehaviorModel model, const NormalizerOptions& options = {});
/// The same for a density model (compute_density_normalizer, docs/density-normalizer.md).
DensityBehaviorModel with_normalizer(DensityBehaviorModel model,
                                     const DensityNormalizerOptions& options = {});

}  // namespace augur
