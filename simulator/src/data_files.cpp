// data_files.cpp: data directory lookup (environment, install prefix, source tree).
#include "augur/sim/data_files.hpp"

#include <cstdlib>
#include <filesystem>
#include <system_error>

namespace augur::sim {

std::string data_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("AUGUR_SIM_DATA_DIR"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path installed = exe.parent_path().parent_path() / "share" / "augur" / "simulator";
    if (fs::exists(installed / "data" / "behaviors.json", ec)) return installed.string();
  }
  return AUGUR_SIM_SOURCE_DATA_DIR;
}

std::string resolve_world(const std::string& name_or_path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(name_or_path, ec)) return name_or_path;
  return data_dir() + "/worlds/" + name_or_path + ".json";
}

std::string default_behaviors_file() { return data_dir() + "/data/behaviors.json"; }

}  // namespace augur::sim
