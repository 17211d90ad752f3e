// plugin_descriptor_fuzz.cpp: libFuzzer target: the registry's checks on a plugin's descriptor
// (check_plugin_descriptor, what load_plugin_model runs after dlopen) on descriptors built from
// the input: struct sizes, ABI versions, NULL or present callbacks, names, encoder JSON, numbers
// (NaN, Inf, huge), an optional HMM with its arrays and normaliser, and (ABI 1.1, read from the
// input's end so that older inputs mean what they meant) a feature dimension, observe_features
// and a density HMM with its arrays and normaliser. The arrays are as long
// as the descriptor declares (the ABI's contract; a plugin that lies about them is beyond any
// check). Only augur::Error may escape, naming the file and an [augur.plugin.*] or
// [augur.registry.*] id; an accepted descriptor gives a catalogue entry that keeps its invariants.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "augur/core/error.hpp"
#include "augur/core/model.hpp"
#include "augur/plugin.h"
#include "fuzz_support.hpp"
#include "plugin_descriptor.hpp"

namespace {

using augur::fuzz::Bytes;

/// Mostly ordinary numbers, sometimes the raw bits of a double (NaN, Inf, huge).
double number(Bytes& in) {
  const std::uint8_t kind = in.byte();
  if (kind < 220) return static_cast<double>(in.byte()) / 32.0;
  return in.raw_double();
}
/// A probability-like number: mostly in [0, 1], sometimes anything number() gives.
double probability(Bytes& in) {
  const std::uint8_t kind = in.byte();
  return kind < 240 ? static_cast<double>(in.byte()) / 255.0 : number(in);
}


// Callbacks the descriptor points at; the checks never call them.
augur_plugin_session* create_session() {
  return nullptr;
}
void destroy_session(augur_plugin_session*) {}
void reset(augur_plugin_session*) {}
std::int32_t observe_symbol(augur_plugin_session*, std::int32_t, augur_plugin_score*, double*,
                            std::uint32_t) {
  return AUGUR_PLUGIN_OK;
}
std::int32_t observe_sample(augur_plugin_session*, const augur_track_sample*, augur_plugin_score*,
                            double*, std::uint32_t) {
  return AUGUR_PLUGIN_OK;
}

std::int32_t observe_features(augur_plugin_session*, const double*, std::uint32_t,
                              augur_plugin_score*, double*, std::uint32_t) {
  return AUGUR_PLUGIN_OK;
}

/// Everything a fuzzed descriptor points at, kept alive while it is checked.
struct Storage {
  std::string name, version, description, encoder;
  std::vector<double> pi, a, b, lower, upper;
  std::vector<std::uint8_t> exact;
  augur_plugin_hmm hmm{};
  std::vector<double> density_pi, density_a, weights, means, variances, density_lower,
      density_upper;
  std::vector<std::uint8_t> density_exact;
  augur_plugin_density_hmm density{};
};

std::uint32_t struct_size(Bytes& in, std::uint32_t real, std::uint32_t minimum) {
  switch (in.byte() % 5) {
    case 0:
      return minimum;
    case 1:
      return minimum - 1;
    case 2:
      return in.u32();
    default:
      return real;
  }
}

/// A small count most of the time; now and then 0 or one far out of range.
std::uint32_t count(Bytes& in, std::uint32_t small, std::uint32_t large) {
  const std::uint8_t kind = in.byte();
  if (kind < 230) return 1 + kind % small;
  return kind % 2 == 0 ? 0 : large;
}

const char* encoder_text(Bytes& in, Storage& storage, std::uint32_t symbols) {
  switch (in.byte() % 6) {
    case 0:
      return nullptr;
    case 1:
      return AUGUR_PLUGIN_ENCODER_RAW;
    case 2:
      storage.encoder = in.text(64);  // anything, NUL bytes included (they end the C string)
      return storage.encoder.c_str();
    case 3:
      storage.encoder = R"({"name": "heading_change"})";
      return storage.encoder.c_str();
    default:
      storage.encoder = R"({"name": "external", "channel": "c", "alphabet_size": )" +
                        std::to_string(in.byte() % 2 == 0 ? symbols : in.byte()) + "}";
      return storage.encoder.c_str();
  }
}

const augur_plugin_hmm* hmm_arrays(Bytes& in, Storage& storage, std::uint32_t symbols) {
  if (in.byte() % 3 == 0) return nullptr;
  augur_plugin_hmm& h = storage.hmm;
  h.struct_size = struct_size(in, sizeof(augur_plugin_hmm),
                              offsetof(augur_plugin_hmm, normalizer_exact) + sizeof(void*));
  // Past 4096 states the check must refuse before it reads an array; below, the arrays are
  // as long as declared (at most 6 states here, so the fuzzer stays fast).
  h.num_states = count(in, 6, 4097);
  h.num_symbols = in.byte() < 240 ? symbols : in.byte();
  const bool readable = h.num_states <= 6 && h.num_symbols == symbols && symbols <= 64;
  const std::size_t n = readable ? h.num_states : 0;
  const std::size_t m = readable ? h.num_symbols : 0;
  storage.pi.resize(n);
  storage.a.resize(n * n);
  storage.b.resize(n * m);
  for (auto* values : {&storage.pi, &storage.a, &storage.b}) {
    for (double& v : *values) v = probability(in);
  }
  const bool null_arrays = in.byte() % 8 == 0;
  h.pi = null_arrays ? nullptr : storage.pi.data();
  h.a = storage.a.data();
  h.b = storage.b.data();
  if (!readable) {
    // Never read: the check must reject the sizes first.
    h.pi = h.a = h.b = nullptr;
    if (h.num_states > 0 && h.num_states <= 4096) h.num_states = 4097;
  }
  const std::uint8_t normaliser = in.byte();
  if (normaliser < 160) {
    h.normalizer_length = 0;  // the host computes it
  } else if (normaliser < 250) {
    h.normalizer_length = 1 + in.byte() % 8;
    storage.lower.resize(h.normalizer_length);
    storage.upper.resize(h.normalizer_length);
    storage.exact.resize(h.normalizer_length);
    for (std::uint32_t t = 0; t < h.normalizer_length; ++t) {
      storage.lower[t] = -number(in);
      storage.upper[t] = -number(in);
      storage.exact[t] = in.byte() % 2;
    }
    h.normalizer_log_lower = storage.lower.data();
    h.normalizer_log_upper = storage.upper.data();
    h.normalizer_exact = in.byte() % 8 == 0 ? nullptr : storage.exact.data();
  } else {
    h.normalizer_length = 2000000;  // refused before the (absent) arrays are read
  }
  return &h;
}

/// The optional density HMM of a feature plugin (ABI 1.1), with arrays as long as declared.
const augur_plugin_density_hmm* density_arrays(Bytes& in, Storage& storage,
                                               std::uint32_t dimension) {
  if (in.byte() % 3 == 0) return nullptr;
  augur_plugin_density_hmm& h = storage.density;
  h.struct_size = struct_size(in, sizeof(augur_plugin_density_hmm),
                              offsetof(augur_plugin_density_hmm, normalizer_exact) + sizeof(void*));
  h.num_states = count(in, 4, 4097);
  h.num_components = count(in, 3, 4097);
  h.num_dimensions = in.byte() < 230 ? dimension : in.byte();
  const bool readable =
      h.num_states <= 4 && h.num_components <= 3 && h.num_dimensions == dimension && dimension <= 4;
  const std::size_t n = readable ? h.num_states : 0;
  const std::size_t cells = readable ? n * h.num_components : 0;
  const std::size_t values = readable ? cells * h.num_dimensions : 0;
  storage.density_pi.resize(n);
  storage.density_a.resize(n * n);
  storage.weights.resize(cells);
  storage.means.resize(values);
  storage.variances.resize(values);
  for (auto* row : {&storage.density_pi, &storage.density_a, &storage.weights}) {
    for (double& v : *row) v = probability(in);
  }
  for (double& v : storage.means) v = in.byte() < 250 ? number(in) - 4.0 : in.raw_double();
  for (double& v : storage.variances) v = in.byte() < 250 ? number(in) + 0.1 : in.raw_double();
  h.pi = in.byte() % 8 == 0 ? nullptr : storage.density_pi.data();
  h.a = storage.density_a.data();
  h.weights = storage.weights.data();
  h.means = storage.means.data();
  h.variances = storage.variances.data();
  if (!readable) {
    // Never read: the check must reject the sizes first.
    h.pi = h.a = h.weights = h.means = h.variances = nullptr;
    if (h.num_states > 0 && h.num_states <= 4096) h.num_states = 4097;
  }
  const std::uint8_t normaliser = in.byte();
  if (normaliser < 160) {
    h.normalizer_length = 0;  // the host computes it
  } else if (normaliser < 250) {
    h.normalizer_length = 1 + in.byte() % 4;
    storage.density_lower.resize(h.normalizer_length);
    storage.density_upper.resize(h.normalizer_length);
    storage.density_exact.resize(h.normalizer_length);
    for (std::uint32_t t = 0; t < h.normalizer_length; ++t) {
      storage.density_lower[t] = number(in) - 4.0;  // a density's bounds may be positive
      storage.density_upper[t] = number(in) - 4.0;
      storage.density_exact[t] = in.byte() % 2;
    }
    h.normalizer_log_lower = storage.density_lower.data();
    h.normalizer_log_upper = storage.density_upper.data();
    h.normalizer_exact = in.byte() % 8 == 0 ? nullptr : storage.density_exact.data();
  } else {
    h.normalizer_length = 2000000;  // refused before the (absent) arrays are read
  }
  return &h;
}

/// ABI 1.1's fields: now and then a plugin of feature vectors, mostly consistent (a
/// track_features encoder of D features, num_symbols 0, observe_features), sometimes not.
void feature_fields(Bytes& in, Storage& storage, augur_plugin_descriptor& d) {
  if (in.byte() % 4 != 1) return;  // 0 past the input's end: an ABI 1.0 descriptor
  const std::uint8_t dimension = in.byte();
  d.feature_dimension = dimension < 240 ? 1u + dimension % 4u : dimension;
  static const char* const kFeatures[] = {"turn_deg", "log_leg_ratio", "leg_length_m",
                                          "leg_duration_s"};
  const std::uint8_t encoder = in.byte();
  if (encoder < 200) {
    const std::uint32_t features = encoder < 180 ? d.feature_dimension : 1u + encoder % 4u;
    storage.encoder = R"({"name": "track_features", "features": [)";
    for (std::uint32_t f = 0; f < features && f < 4; ++f) {
      storage.encoder += std::string(f > 0 ? ", " : "") + "\"" + kFeatures[f] + "\"";
    }
    storage.encoder += "]}";
    d.encoder = storage.encoder.c_str();
  }
  if (in.byte() % 3 != 0) d.num_symbols = 0;
  d.observe_features = in.byte() % 5 == 0 ? nullptr : &observe_features;
  if (in.byte() % 3 != 0) d.hmm = nullptr;
  d.density_hmm = density_arrays(in, storage, d.feature_dimension);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = "fuzz/plugin.so";
  Bytes in{data, size};
  Storage storage;
  augur_plugin_descriptor d;
  std::memset(&d, 0, sizeof d);
  d.struct_size = struct_size(in, sizeof d, AUGUR_PLUGIN_DESCRIPTOR_MIN_SIZE_V1);
  d.abi_major = in.byte() < 240 ? AUGUR_PLUGIN_ABI_MAJOR : in.byte();
  d.abi_minor = in.byte();
  const std::uint8_t strings = in.byte();
  static const char* const kNames[] = {"fuzzed", "a.b-c_9", "", "with space", "x"};
  storage.name = strings % 4 == 0 ? in.text(70) : kNames[strings % 5];
  d.name = strings % 7 == 0 ? nullptr : storage.name.c_str();
  storage.version = in.text(8);
  d.version = strings % 3 == 0 ? nullptr : storage.version.c_str();
  storage.description = in.text(8);
  d.description = strings % 5 == 0 ? nullptr : storage.description.c_str();
  d.num_symbols = in.byte() < 230 ? 1 + in.byte() % 12 : in.u32();
  d.num_states = in.byte() < 200 ? 0 : in.byte() % 8;
  d.encoder = encoder_text(in, storage, d.num_symbols);
  d.expected_length = number(in);
  d.threshold = probability(in);
  const std::uint8_t callbacks = in.byte();
  d.create_session = callbacks & 1 ? nullptr : &create_session;
  d.destroy_session = callbacks & 2 ? nullptr : &destroy_session;
  d.reset = callbacks & 4 ? nullptr : &reset;
  d.observe_symbol = callbacks & 8 ? nullptr : &observe_symbol;
  d.observe_sample = callbacks & 16 ? nullptr : &observe_sample;
  d.hmm = hmm_arrays(in, storage, d.num_symbols);
  const bool null_descriptor = in.byte() == 255;
  feature_fields(in, storage, d);

  augur::registry::RegistryOptions options;
  try {
    const auto checked = augur::registry::detail::check_plugin_descriptor(
        null_descriptor ? nullptr : &d, path, options);
    const auto& entry = checked.entry;
    augur::fuzz::require(entry.status == augur::registry::ModelStatus::loaded,
                         "an accepted descriptor is loaded");
    augur::fuzz::require(augur::is_valid_model_name(entry.name), "an accepted name is valid",
                         entry.name);
    augur::fuzz::require(entry.expected_length > 0 && std::isfinite(entry.expected_length),
                         "expected_length is finite and positive");
    augur::fuzz::require(entry.threshold > 0 && entry.threshold <= 1, "threshold in (0, 1]");
    const bool features = checked.descriptor.feature_dimension != 0;
    augur::fuzz::require(
        features ? entry.num_symbols == 0 : entry.num_symbols >= 1 && entry.num_symbols <= 65536,
        "num_symbols in 1..65536, 0 for a plugin of feature vectors");
    augur::fuzz::require(checked.encoder.has_value() == (entry.encoder != "raw"),
                         "an encoder exactly for symbol and feature plugins");
    if (features) {
      augur::fuzz::require(checked.encoder.has_value() && checked.encoder->feature_based() &&
                               static_cast<std::uint32_t>(checked.encoder->feature_dimensions()) ==
                                   checked.descriptor.feature_dimension,
                           "a feature plugin's encoder measures feature_dimension features");
      augur::fuzz::require(
          checked.descriptor.observe_features != nullptr && checked.behavior == nullptr,
          "a feature plugin has observe_features and no discrete HMM");
    } else {
      augur::fuzz::require(
          checked.descriptor.observe_features == nullptr && checked.density == nullptr,
          "no feature callback or density HMM without feature_dimension");
    }
    if (checked.density != nullptr) {
      const auto& model = *checked.density;
      augur::fuzz::require(model.hmm.num_states() == entry.num_states &&
                               static_cast<std::uint32_t>(model.hmm.num_dimensions()) ==
                                   checked.descriptor.feature_dimension,
                           "the density HMM has the entry's states and the feature dimension");
      augur::fuzz::require(!model.normalizer.empty(), "a density model has its normaliser");
      for (const auto& bound : model.normalizer) {
        augur::fuzz::require(!std::isnan(bound.log_lower) && bound.log_lower <= bound.log_upper,
                             "density normaliser bounds are intervals");
      }
    }
    if (checked.encoder.has_value()) {
      augur::fuzz::require(checked.encoder->alphabet_size() == entry.num_symbols,
                           "the encoder's alphabet is num_symbols");
    }
    if (checked.behavior != nullptr) {
      const auto& model = *checked.behavior;
      augur::fuzz::require(model.hmm.num_symbols() == entry.num_symbols &&
                               model.hmm.num_states() == entry.num_states,
                           "the HMM has the entry's states and symbols");
      augur::fuzz::require(!model.normalizer.empty(), "an HMM model has its normaliser");
      for (const auto& bound : model.normalizer) {
        augur::fuzz::require(!std::isnan(bound.log_lower) && bound.log_lower <= bound.log_upper &&
                                 bound.log_upper <= 0.0,
                             "normaliser bounds are intervals of log probabilities");
      }
    }
    augur::fuzz::require(checked.descriptor.create_session != nullptr &&
                             checked.descriptor.destroy_session != nullptr &&
                             checked.descriptor.reset != nullptr,
                         "an accepted descriptor has its required callbacks");
  } catch (const augur::Error& error) {
    const std::string what = error.what();
    augur::fuzz::require(augur::fuzz::names_source_and_id(what, path),
                         "a descriptor error names the file and an error id", what);
    augur::fuzz::require(
        error.id().rfind("augur.plugin.", 0) == 0 || error.id().rfind("augur.registry.", 0) == 0,
        "a descriptor error has a plugin or registry id", what);
    augur::fuzz::require(!error.location().empty(), "a descriptor error names the field", what);
  }
  return 0;
}
