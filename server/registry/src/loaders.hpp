// loaders.hpp (private): turn one model file (JSON or .so) into a validated, immutable Model.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "augur/core/error.hpp"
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

/// Throws augur::Error(id, path, location, rule): the loaders' one way to reject a file.
[[noreturn]] inline void fail(const std::string& id, const std::string& path,
                              const std::string& location, const std::string& rule) {
  throw Error(id, path, location, rule);
}

/// The file name without directory and extension ("models/square.json" -> "square").
std::string file_stem(const std::string& path);

/// A file that failed with one of these ids is loaded again every kResourceRetry, changed or not
/// (while the watcher runs), so that it loads once the limit is raised: augurd was out of open
/// files or memory, the file is not at fault.
inline constexpr auto kResourceRetry = std::chrono::seconds(2);
inline constexpr const char* kOutOfFilesId = "augur.registry.106";
inline constexpr const char* kOutOfMemoryId = "augur.registry.107";

/// True for EMFILE (this process's RLIMIT_NOFILE) and ENFILE (the system's file table).
bool is_out_of_files(int error_number);
/// [augur.registry.106] "`action`: too many open files (RLIMIT_NOFILE N)" (or ENFILE's reason).
Error out_of_files_error(const std::string& path, const std::string& action, int error_number);
/// [augur.registry.107] "out of memory (RLIMIT_AS N MiB)", for std::bad_alloc or ENOMEM.
Error out_of_memory_error(const std::string& path);

}  // namespace augur::registry::detail
