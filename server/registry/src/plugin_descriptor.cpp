// plugin_descriptor.cpp: the checks on a plugin's descriptor and HMM (ABI, sizes, callbacks,
// metadata, encoder, parameters, normaliser), and the catalogue entry they make.
#include "plugin_descriptor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>

#include "augur/core/density_normalizer.hpp"
#include "augur/core/model.hpp"
#include "augur/core/normalizer.hpp"
#include "loaders.hpp"

namespace augur::registry::detail {

// ABI 1.1 took its fields from ABI 1.0's reserved[]: the descriptor kept its size.
static_assert(sizeof(augur_plugin_descriptor) == AUGUR_PLUGIN_DESCRIPTOR_SIZE_V1,
              "a minor version must not change the size of the descriptor");

namespace {

std::string number(double v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

/// A supplied normaliser that its HMM cannot have (check_normalizer, check_density_normalizer),
/// reported at the descriptor's field (e.g. "descriptor.hmm.normalizer[3]").
[[noreturn]] void refuse_normalizer(const std::string& path, const std::string& field,
                                    const Error& error) {
  const std::string prefix = "/normalizer/";
  const std::string at = error.location().rfind(prefix, 0) == 0
                             ? "[" + error.location().substr(prefix.size()) + "]"
                             : "";
  throw Error("augur.plugin.113", path, field + at, error.rule() + " (" + error.id() + ")");
}

/// A normaliser the host is to compute must stay within what the registry computes.
template <class Model>
void check_normalizer_horizon(const std::string& path, const Model& model) {
  const std::size_t horizon = normalizer_horizon(model);
  if (horizon > kMaxNormalizerHorizon) {
    fail("augur.registry.104", path, "descriptor.expected_length",
         "expected_length " + number(model.expected_length) + " needs a normaliser of " +
             std::to_string(horizon) + " steps, more than the registry computes (" +
             std::to_string(kMaxNormalizerHorizon) + ")");
  }
}

/// Checks the optional HMM parameters and builds the BehaviorModel the host can score itself.
std::shared_ptr<const BehaviorModel> hmm_model(const augur_plugin_descriptor& d,
                                               const std::string& path, const CatalogEntry& entry,
                                               const EncoderSpec& encoder,
                                               const RegistryOptions& options) {
  augur_plugin_hmm h{};
  const std::uint32_t given = d.hmm->struct_size;
  const std::size_t min_size =
      offsetof(augur_plugin_hmm, normalizer_exact) + sizeof(const uint8_t*);
  if (given < min_size) {
    fail("augur.plugin.107", path, "descriptor.hmm",
         "struct_size is " + std::to_string(given) + ", expected at least " +
             std::to_string(min_size));
  }
  std::memcpy(&h, d.hmm, std::min<std::size_t>(given, sizeof h));
  const int n = static_cast<int>(h.num_states);
  const int m = static_cast<int>(h.num_symbols);
  if (h.num_states == 0 || h.num_states > 4096 || h.pi == nullptr || h.a == nullptr ||
      h.b == nullptr) {
    fail("augur.plugin.112", path, "descriptor.hmm",
         "num_states must be in 1..4096 and pi, a, b must not be NULL");
  }
  if (h.num_symbols != d.num_symbols) {
    fail("augur.plugin.112", path, "descriptor.hmm.num_symbols",
         "HMM has " + std::to_string(h.num_symbols) +
             " symbols but the descriptor declares num_symbols = " + std::to_string(d.num_symbols));
  }
  if (d.num_states != 0 && d.num_states != h.num_states) {
    fail("augur.plugin.112", path, "descriptor.hmm.num_states",
         "HMM has " + std::to_string(h.num_states) +
             " states but the descriptor declares num_states = " + std::to_string(d.num_states));
  }
  Eigen::VectorXd pi = Eigen::Map<const Eigen::VectorXd>(h.pi, n);
  Eigen::MatrixXd A =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          h.a, n, n);
  Eigen::MatrixXd B =
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          h.b, n, m);
  if (auto error = Hmm::check(pi, A, B)) {
    throw Error("augur.plugin.112", path, "descriptor.hmm" + error->location(),
                error->rule() + " (" + error->id() + ")");
  }
  BehaviorModel model{entry.name,      entry.version,         entry.description, encoder,
                      Hmm(pi, A, B),   entry.expected_length, entry.threshold,   {},
                      nlohmann::json()};
  if (h.normalizer_length > 0) {
    if (h.normalizer_log_lower == nullptr || h.normalizer_log_upper == nullptr ||
        h.normalizer_exact == nullptr) {
      fail("augur.plugin.113", path, "descriptor.hmm",
           "normalizer_length is " + std::to_string(h.normalizer_length) +
               " but a normaliser array is NULL");
    }
    if (h.normalizer_length > 1000000)
      fail("augur.plugin.113", path, "descriptor.hmm", "normalizer_length is too large");
    for (std::uint32_t t = 0; t < h.normalizer_length; ++t) {
      const double lo = h.normalizer_log_lower[t];
      const double hi = h.normalizer_log_upper[t];
      if (std::isnan(lo) || std::isnan(hi) || lo > hi || hi > 0.0) {
        fail("augur.plugin.113", path, "descriptor.hmm.normalizer[" + std::to_string(t) + "]",
             "bounds [" + number(lo) + ", " + number(hi) +
                 "] are not an interval of log probabilities");
      }
      model.normalizer.push_back(NormalizerBound{lo, hi, h.normalizer_exact[t] != 0});
    }
    // As for a model file's normaliser: bounds the HMM cannot have are refused.
    if (auto error = check_normalizer(model.hmm, model.normalizer)) {
      refuse_normalizer(path, "descriptor.hmm.normalizer", *error);
    }
  } else {
    check_normalizer_horizon(path, model);
    model = with_normalizer(std::move(model), options.normalizer);
  }
  return std::make_shared<const BehaviorModel>(std::move(model));
}

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Checks the optional density HMM of a feature-vector plugin (ABI 1.1) and builds the
/// DensityBehaviorModel the host can score itself, as it would a density model file.
std::shared_ptr<const DensityBehaviorModel> density_model(const augur_plugin_descriptor& d,
                                                          const std::string& path,
                                                          const CatalogEntry& entry,
                                                          const EncoderSpec& encoder,
                                                          const RegistryOptions& options) {
  augur_plugin_density_hmm h{};
  const std::uint32_t given = d.density_hmm->struct_size;
  const std::size_t min_size =
      offsetof(augur_plugin_density_hmm, normalizer_exact) + sizeof(const uint8_t*);
  if (given < min_size) {
    fail("augur.plugin.107", path, "descriptor.density_hmm",
         "struct_size is " + std::to_string(given) + ", expected at least " +
             std::to_string(min_size));
  }
  std::memcpy(&h, d.density_hmm, std::min<std::size_t>(given, sizeof h));
  if (h.num_states == 0 || h.num_states > 4096 || h.num_components == 0 ||
      h.num_components > 4096 || h.pi == nullptr || h.a == nullptr || h.weights == nullptr ||
      h.means == nullptr || h.variances == nullptr) {
    fail("augur.plugin.112", path, "descriptor.density_hmm",
         "num_states and num_components must be in 1..4096 and pi, a, weights, means, "
         "variances must not be NULL");
  }
  if (h.num_dimensions != d.feature_dimension) {
    fail("augur.plugin.112", path, "descriptor.density_hmm.num_dimensions",
         "density HMM has " + std::to_string(h.num_dimensions) +
             " dimensions but the descriptor declares feature_dimension = " +
             std::to_string(d.feature_dimension));
  }
  if (d.num_states != 0 && d.num_states != h.num_states) {
    fail("augur.plugin.112", path, "descriptor.density_hmm.num_states",
         "density HMM has " + std::to_string(h.num_states) +
             " states but the descriptor declares num_states = " + std::to_string(d.num_states));
  }
  const int n = static_cast<int>(h.num_states);
  const int k = static_cast<int>(h.num_components);
  const int dimensions = static_cast<int>(h.num_dimensions);
  const Eigen::VectorXd pi = Eigen::Map<const Eigen::VectorXd>(h.pi, n);
  const Eigen::MatrixXd A = Eigen::Map<const RowMajor>(h.a, n, n);
  std::vector<GaussianMixture> emissions;
  for (int j = 0; j < n; ++j) {
    const std::size_t first = static_cast<std::size_t>(j) * static_cast<std::size_t>(k);
    const std::size_t cells = first * static_cast<std::size_t>(dimensions);
    emissions.push_back(
        GaussianMixture{Eigen::Map<const Eigen::VectorXd>(h.weights + first, k),
                        Eigen::Map<const RowMajor>(h.means + cells, k, dimensions),
                        Eigen::Map<const RowMajor>(h.variances + cells, k, dimensions)});
  }
  if (auto error = DensityHmm::check(pi, A, emissions)) {
    throw Error("augur.plugin.112", path, "descriptor.density_hmm" + error->location(),
                error->rule() + " (" + error->id() + ")");
  }
  DensityBehaviorModel model{entry.name,
                             entry.version,
                             entry.description,
                             encoder,
                             DensityHmm(pi, A, std::move(emissions)),
                             entry.expected_length,
                             entry.threshold,
                             {},
                             nlohmann::json()};
  if (h.normalizer_length > 0) {
    if (h.normalizer_log_lower == nullptr || h.normalizer_log_upper == nullptr ||
        h.normalizer_exact == nullptr) {
      fail("augur.plugin.113", path, "descriptor.density_hmm",
           "normalizer_length is " + std::to_string(h.normalizer_length) +
               " but a normaliser array is NULL");
    }
    if (h.normalizer_length > 1000000)
      fail("augur.plugin.113", path, "descriptor.density_hmm", "normalizer_length is too large");
    for (std::uint32_t t = 0; t < h.normalizer_length; ++t) {
      const double lo = h.normalizer_log_lower[t];
      const double hi = h.normalizer_log_upper[t];
      // A density may exceed 1: unlike a discrete model's, log_upper may be positive.
      if (std::isnan(lo) || std::isnan(hi) || lo > hi || hi == INFINITY) {
        fail(
            "augur.plugin.113", path,
            "descriptor.density_hmm.normalizer[" + std::to_string(t) + "]",
            "bounds [" + number(lo) + ", " + number(hi) + "] are not an interval of log densities");
      }
      model.normalizer.push_back(NormalizerBound{lo, hi, h.normalizer_exact[t] != 0});
    }
    // As for a density model file's normaliser: bounds the HMM cannot have are refused.
    if (auto error = check_density_normalizer(model.hmm, model.normalizer)) {
      refuse_normalizer(path, "descriptor.density_hmm.normalizer", *error);
    }
  } else {
    check_normalizer_horizon(path, model);
    model = with_normalizer(std::move(model), options.density_normalizer);
  }
  return std::make_shared<const DensityBehaviorModel>(std::move(model));
}

}  // namespace

CheckedDescriptor check_plugin_descriptor(const augur_plugin_descriptor* given,
                                          const std::string& path, const RegistryOptions& options) {
  if (given == nullptr)
    fail("augur.plugin.105", path, AUGUR_PLUGIN_ENTRY_POINT, "the entry point returned NULL");

  // The three header fields are at fixed offsets in every ABI version.
  if (given->abi_major != AUGUR_PLUGIN_ABI_MAJOR) {
    fail("augur.plugin.106", path, "descriptor.abi_major",
         "plugin ABI " + std::to_string(given->abi_major) + "." + std::to_string(given->abi_minor) +
             " is not supported; this host supports ABI " + std::to_string(AUGUR_PLUGIN_ABI_MAJOR) +
             ".x (up to " + std::to_string(AUGUR_PLUGIN_ABI_MAJOR) + "." +
             std::to_string(AUGUR_PLUGIN_ABI_MINOR) +
             "); rebuild the plugin against this plugin.h");
  }
  if (given->struct_size < AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1) {
    fail("augur.plugin.107", path, "descriptor.struct_size",
         "struct_size is " + std::to_string(given->struct_size) + ", expected at least " +
             std::to_string(AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1) + " for ABI 1.x");
  }
  augur_plugin_descriptor d;
  std::memset(&d, 0, sizeof d);
  std::memcpy(&d, given, std::min<std::size_t>(given->struct_size, sizeof d));

  const char* missing = d.create_session == nullptr    ? "create_session"
                        : d.destroy_session == nullptr ? "destroy_session"
                        : d.reset == nullptr           ? "reset"
                                                       : nullptr;
  const bool raw = d.encoder != nullptr && std::strcmp(d.encoder, AUGUR_PLUGIN_ENCODER_RAW) == 0;
  // ABI 1.1: a plugin of feature vectors (a 1.0 plugin has zeros here).
  const bool features = d.feature_dimension != 0;
  if (missing == nullptr && raw && d.observe_sample == nullptr) missing = "observe_sample";
  if (missing == nullptr && !raw && features && d.observe_features == nullptr) {
    missing = "observe_features";
  }
  if (missing == nullptr && !raw && !features && d.observe_symbol == nullptr) {
    missing = "observe_symbol";
  }
  if (missing != nullptr) {
    fail("augur.plugin.108", path, std::string("descriptor.") + missing,
         std::string("required callback ") + missing + " is NULL");
  }

  CatalogEntry entry;
  entry.source_file = path;
  entry.kind = ModelKind::plugin;
  entry.name = d.name != nullptr ? d.name : "";
  if (!is_valid_model_name(entry.name)) {
    fail("augur.plugin.109", path, "descriptor.name",
         "name \"" + entry.name + "\" is not 1-64 characters of [A-Za-z0-9_.-]");
  }
  entry.version = d.version != nullptr ? d.version : "";
  entry.description = d.description != nullptr ? d.description : "";
  if (!(std::isfinite(d.expected_length) && d.expected_length > 0.0)) {
    fail("augur.plugin.109", path, "descriptor.expected_length",
         "expected_length is " + number(d.expected_length) + ", expected > 0");
  }
  if (!(d.threshold > 0.0 && d.threshold <= 1.0)) {
    fail("augur.plugin.109", path, "descriptor.threshold",
         "threshold is " + number(d.threshold) + ", expected in (0, 1]");
  }
  if (features && d.num_symbols != 0) {
    fail("augur.plugin.109", path, "descriptor.num_symbols",
         "num_symbols is " + std::to_string(d.num_symbols) +
             ", expected 0 for a plugin of feature vectors (feature_dimension = " +
             std::to_string(d.feature_dimension) + ")");
  }
  if (!features && (d.num_symbols == 0 || d.num_symbols > 65536)) {
    fail("augur.plugin.109", path, "descriptor.num_symbols",
         "num_symbols is " + std::to_string(d.num_symbols) + ", expected 1..65536");
  }
  if (!features && d.observe_features != nullptr) {
    fail("augur.plugin.114", path, "descriptor.feature_dimension",
         "observe_features is set but feature_dimension is 0; give D, the length of the "
         "feature vectors");
  }
  if (!features && d.density_hmm != nullptr) {
    fail("augur.plugin.114", path, "descriptor.feature_dimension",
         "density_hmm is set but feature_dimension is 0; give D, the length of the feature "
         "vectors");
  }
  if (features && raw) {
    fail("augur.plugin.114", path, "descriptor.feature_dimension",
         "feature_dimension is " + std::to_string(d.feature_dimension) +
             " but encoder is \"raw\": a raw-sample plugin takes no feature vectors");
  }
  entry.expected_length = d.expected_length;
  entry.threshold = d.threshold;
  entry.num_symbols = static_cast<int>(d.num_symbols);
  entry.num_states = static_cast<int>(d.num_states);

  std::optional<EncoderSpec> encoder;
  if (d.encoder == nullptr) fail("augur.plugin.110", path, "descriptor.encoder", "encoder is NULL");
  if (raw) {
    entry.encoder = kRawEncoderKey;
  } else {
    try {
      encoder = parse_encoder_spec(parse_json_text(d.encoder, path), "descriptor.encoder");
    } catch (const Error& e) {
      throw Error("augur.plugin.110", path,
                  e.location().empty() ? "descriptor.encoder" : e.location(),
                  e.rule() + " (" + e.id() + ")");
    }
    if (features != encoder->feature_based() ||
        (features &&
         static_cast<std::uint32_t>(encoder->feature_dimensions()) != d.feature_dimension)) {
      fail("augur.plugin.114", path, "descriptor.feature_dimension",
           "feature_dimension is " + std::to_string(d.feature_dimension) + " but encoder " +
               encoder->key() +
               (encoder->feature_based()
                    ? " measures " + std::to_string(encoder->feature_dimensions()) + " features"
                    : " emits symbols, not feature vectors"));
    }
    if (encoder->alphabet_size() != entry.num_symbols) {
      fail("augur.plugin.111", path, "descriptor.num_symbols",
           "num_symbols is " + std::to_string(entry.num_symbols) + " but encoder " +
               encoder->key() + " has " + std::to_string(encoder->alphabet_size()) + " symbols");
    }
    entry.encoder = encoder->key();
  }

  std::shared_ptr<const BehaviorModel> behavior;
  if (d.hmm != nullptr) {
    if (raw)
      fail("augur.plugin.112", path, "descriptor.hmm",
           "a raw-sample plugin cannot export a discrete HMM");
    if (features)
      fail("augur.plugin.112", path, "descriptor.hmm",
           "a plugin of feature vectors cannot export a discrete HMM; use density_hmm");
    behavior = hmm_model(d, path, entry, *encoder, options);
    entry.num_states = behavior->hmm.num_states();
  }
  std::shared_ptr<const DensityBehaviorModel> density;
  if (d.density_hmm != nullptr) {
    density = density_model(d, path, entry, *encoder, options);
    entry.num_states = density->hmm.num_states();
  }
  entry.status = ModelStatus::loaded;
  entry.load_time = std::chrono::system_clock::now();
  return CheckedDescriptor{std::move(entry), std::move(encoder), std::move(behavior),
                           std::move(density), d};
}

}  // namespace augur::registry::detail
