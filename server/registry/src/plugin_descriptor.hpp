// plugin_descriptor.hpp (private): the checks on a plugin's descriptor, apart from dlopen, so that
// the loader, the tests and the fuzzer (tests/fuzz/plugin_descriptor_fuzz.cpp) call the same code.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "augur/plugin.h"
#include "augur/registry/registry.hpp"

namespace augur::registry::detail {

/// What a valid descriptor describes: the catalogue entry, the encoder (nothing for raw-sample
/// plugins), the HMM the host can score itself (nullptr when the plugin exports none: `behavior`
/// for a discrete HMM, `density` for the density HMM of a feature-vector plugin, ABI 1.1), and
/// the host's zero-filled copy of the descriptor (fields beyond the plugin's struct_size are
/// zero).
struct CheckedDescriptor {
  CatalogEntry entry;
  std::optional<EncoderSpec> encoder;
  std::shared_ptr<const BehaviorModel> behavior;
  std::shared_ptr<const DensityBehaviorModel> density;
  augur_plugin_descriptor descriptor;
};

/// Checks what the plugin's entry point returned (`given`, possibly NULL) for the plugin file
/// `path`: ABI, struct sizes, required callbacks, metadata, encoder and the optional HMM with its
/// normaliser (computed when the plugin supplies none). Reads only what the descriptor declares
/// (struct_size, num_states, num_symbols, feature_dimension, the density HMM's N, K, D and
/// normalizer_length) and nothing once a check failed.
/// The entry's status is loaded and its load_time now.
/// @throws augur::Error [augur.plugin.105] to [augur.plugin.114] or [augur.registry.104], naming
///         `path`, the descriptor field and the rule.
CheckedDescriptor check_plugin_descriptor(const augur_plugin_descriptor* given,
                                          const std::string& path, const RegistryOptions& options);

}  // namespace augur::registry::detail
