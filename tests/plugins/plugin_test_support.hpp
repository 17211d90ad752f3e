// plugin_test_support.hpp: temp directories, file helpers and model generators for the plugin
// tests.
#pragma once

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <thread>

#include "augur/registry/registry.hpp"

namespace augur::test {

/// The built test plugins (tests/plugins/CMakeLists.txt) and example plugins.
inline std::string so_path(const std::string& name) {
  return std::string(AUGUR_TEST_SO_DIR) + "/" + name + ".so";
}
inline std::string example_so(const std::string& name) {
  return std::string(AUGUR_EXAMPLE_SO_DIR) + "/" + name + ".so";
}
inline std::string plugin_data(const std::string& name) {
  return std::string(AUGUR_PLUGIN_TEST_DATA) + "/" + name;
}

/// A fresh directory under $TMPDIR, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir() {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp != nullptr ? tmp : "/tmp") + "/augur-test-XXXXXX";
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

/// Writes next to `path` and renames over it (how a careful installer replaces a file).
inline void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string temp = std::filesystem::path(path).parent_path().string() + "/.tmp-" +
                           std::filesystem::path(path).filename().string();
  write_file(temp, text);
  std::filesystem::rename(temp, path);
}

inline void copy_file(const std::string& from, const std::string& to) {
  std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing);
}

/// Copies then renames into place (atomic replacement of a .so).
inline void install_file(const std::string& from, const std::string& to) {
  const std::string temp = std::filesystem::path(to).parent_path().string() + "/.tmp-" +
                           std::filesystem::path(to).filename().string();
  copy_file(from, temp);
  std::filesystem::rename(temp, to);
}

/// P(symbol 0) in every step of the "signature" model of version v: 1 / (v + 1).
inline double signature_probability(int version) {
  return 1.0 / (version + 1.0);
}

/// A valid one-state model whose version is readable from its scores: after one symbol 0,
/// log P = log(1 / (version + 1)). M = 4 (external encoder, channel "test").
inline std::string signature_model(const std::string& name, int version) {
  const double p = signature_probability(version);
  const double q = (1.0 - p) / 3.0;
  nlohmann::json model = {
      {"format", "augur.behavior/1"},
      {"name", name},
      {"version", std::to_string(version)},
      {"description", "signature model"},
      {"encoder", {{"name", "external"}, {"channel", "test"}, {"alphabet_size", 4}}},
      {"hmm", {{"pi", {1.0}}, {"A", {{1.0}}}, {"B", {{p, q, q, 1.0 - p - q - q}}}}},
      {"expected_length", 4},
      {"threshold", 0.5}};
  return model.dump(1);
}

/// Polls `condition` every 2 ms until it holds or `timeout` passes.
inline bool eventually(const std::function<bool()>& condition,
                       std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return condition();
}

/// The catalogue entry for `file` (a name in the directory), or nullptr.
inline const registry::CatalogEntry* entry_for(const registry::Catalog& catalog,
                                               const std::string& file) {
  for (const auto& e : catalog.entries) {
    if (std::filesystem::path(e.source_file).filename() == file) return &e;
  }
  return nullptr;
}

}  // namespace augur::test
