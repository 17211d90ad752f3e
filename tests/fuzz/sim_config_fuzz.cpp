// sim_config_fuzz.cpp: libFuzzer target: augur-sim's config overrides on arbitrary JSON. Only
// SimError may escape, naming the source and an augur.sim error id.
#include <cstddef>
#include <cstdint>
#include <string>

#include "augur/sim/config.hpp"
#include "augur/sim/error.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string source = "fuzz/config.json";
  const nlohmann::json json = nlohmann::json::parse(data, data + size, nullptr, false);
  if (json.is_discarded()) return 0;
  try {
    augur::sim::SimConfig config;
    config.apply(json, source);
    // What was applied reads back: the config's own JSON applies cleanly to a fresh config.
    augur::sim::SimConfig copy;
    copy.apply(config.to_json(), source);
    augur::fuzz::require(copy.to_json() == config.to_json(), "a config round-trips through JSON");
  } catch (const augur::sim::SimError& error) {
    augur::fuzz::require(std::string(error.what()).rfind("[augur.sim.", 0) == 0 &&
                             std::string(error.what()).find(source) != std::string::npos,
                         "a config error names the file and an error id", error.what());
  }
  return 0;
}
