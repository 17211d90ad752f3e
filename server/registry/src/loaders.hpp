// loaders.hpp (private): turn one model file (JSON or .so) into a validated, immutable Model.
#pragma once

#include <memory>
#include <string>

#include "augur/registry/registry.hpp"

namespace augur::registry::detail {

/// Largest normaliser horizon (ceil(2 T_i)) the registry computes for a model; a file asking
/// for more is rejected (augur.registry.104) so that a hostile T_i cannot stall the loader.
inline constexpr std::size_t kMaxNormalizerHorizon = 4096;

/// Loads an "augur.behavior/1" file (size- and depth-limited parse, full validation,
/// normaliser computed when absent).
/// @throws augur::Error naming the file, the JSON pointer and the rule.
std::shared_ptr<const Model> load_json_model(const std::string& path,
                                             const RegistryOptions& options);

/// Copies the .so into `copy_dir`, dlopens the copy, unlinks it, checks the descriptor.
/// @throws augur::Error [augur.plugin.*] naming the file and the defect.
std::shared_ptr<const Model> load_plugin_model(const std::string& path, const std::string& copy_dir,
                                               const RegistryOptions& options);

/// Creates a private directory for plugin copies under $TMPDIR (or /tmp).
/// @throws augur::Error [augur.registry.103]
std::string make_private_copy_dir();

/// Removes `dir` and whatever is left in it (best effort; never throws).
void remove_private_copy_dir(const std::string& dir);

/// The file name without directory and extension ("models/square.json" -> "square").
std::string file_stem(const std::string& path);

}  // namespace augur::registry::detail
