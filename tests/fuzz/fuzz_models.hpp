// fuzz_models.hpp: the model sets the augurd fuzz targets (shard, control_service, spotter) score
// with, loaded once through a real registry. Apart from fuzz_support.hpp because only the targets
// that link the registry may include it.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "augur/registry/registry.hpp"
#include "fuzz_support.hpp"

namespace augur::fuzz {

/// Writes `files` (name -> JSON text) into a fresh directory, loads them with a registry that
/// does not watch, removes the directory and returns the snapshot; aborts unless every file
/// loaded. `tag` names the directory (one per target and process).
inline registry::Snapshot load_models(const std::string& tag,
                                      const std::map<std::string, std::string>& files) {
  const std::string dir = std::filesystem::temp_directory_path() /
                          ("augur-" + tag + "-fuzz-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  for (const auto& [name, text] : files) std::ofstream(dir + "/" + name) << text;
  registry::RegistryOptions options;
  options.watch = false;
  registry::Snapshot snapshot;
  {
    registry::ModelRegistry models(dir, options);
    models.start();
    snapshot = models.snapshot();
  }
  std::filesystem::remove_all(dir);
  require(snapshot->models.size() == files.size(), "every fuzz model loads", tag);
  return snapshot;
}

/// The two models of the shard and control_service targets: "heading" on the heading-change
/// encoder (M = 12) and "external" on channel "t" (M = 3).
inline registry::Snapshot load_two_models(const std::string& tag) {
  return load_models(
      tag,
      {{"heading.json", R"({"format": "augur.behavior/1", "name": "heading", "version": "1",
    "description": "fuzz", "encoder": {"name": "heading_change"}, "expected_length": 3,
    "threshold": 0.5, "hmm": {"pi": [0.5, 0.5], "A": [[0.9, 0.1], [0.2, 0.8]],
    "B": [[0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.05,0.05,0.05,0.05],
          [0.05,0.05,0.05,0.05,0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1]]}})"},
       {"external.json", R"({"format": "augur.behavior/1", "name": "external", "version": "1",
    "description": "fuzz", "encoder": {"name": "external", "channel": "t", "alphabet_size": 3},
    "expected_length": 2, "threshold": 0.5,
    "hmm": {"pi": [1.0, 0.0], "A": [[0.5, 0.5], [0.0, 1.0]], "B": [[1.0, 0.0, 0.0], [0.0, 0.5, 0.5]]}})"}});
}

}  // namespace augur::fuzz
