// sim_world_fuzz.cpp: libFuzzer target: augur-sim's world loader on arbitrary JSON. Only SimError
// may escape, naming the source and an augur.sim error id.
#include <cstddef>
#include <cstdint>
#include <string>

#include "augur/sim/error.hpp"
#include "augur/sim/world.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string source = "fuzz/world.json";
  // The loader parses with nlohmann (a syntax error is its own SimError); the fuzzer feeds the
  // documents that parse, capped in depth like every Augur parser.
  const nlohmann::json json = nlohmann::json::parse(data, data + size, nullptr, false);
  if (json.is_discarded()) return 0;
  try {
    const augur::sim::World world = augur::sim::World::from_json(json, source);
    (void)world;
  } catch (const augur::sim::SimError& error) {
    augur::fuzz::require(std::string(error.what()).rfind("[augur.sim.", 0) == 0 &&
                             std::string(error.what()).find(source) != std::string::npos,
                         "a world error names the file and an error id", error.what());
  }
  return 0;
}
