// model_loader_fuzz.cpp: libFuzzer target: model file bytes -> JSON parse -> model validation
// -> normaliser. Only augur::Error may escape, and it must name the file and carry an error id.
#include <cstddef>
#include <cstdint>
#include <string>

#include "augur/core/error.hpp"
#include "augur/core/model.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string source = "fuzz/model.json";
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::json json = augur::parse_json_text(text, source);
    augur::BehaviorModel model = augur::behavior_model_from_json(json, source);
    augur::fuzz::require(augur::is_valid_model_name(model.name), "a loaded model has a valid name",
                         model.name);
    augur::fuzz::require(model.hmm.num_states() > 0 && model.hmm.num_symbols() > 0,
                         "a loaded model has states and symbols");
    // The registry refuses horizons above 4096; keep the fuzzer fast on the ones it accepts.
    if (augur::normalizer_horizon(model) <= 64 && model.hmm.num_states() <= 16) {
      model = augur::with_normalizer(std::move(model));
      augur::fuzz::require(!model.normalizer.empty(), "with_normalizer fills the normaliser");
    }
    // A valid model survives its own round trip.
    const augur::BehaviorModel again =
        augur::behavior_model_from_json(augur::behavior_model_to_json(model), source);
    augur::fuzz::require(again.name == model.name, "a model round-trips through JSON");
  } catch (const augur::Error& error) {
    augur::fuzz::require(augur::fuzz::names_source_and_id(error.what(), source),
                         "a model error names the file and an error id", error.what());
    augur::fuzz::require(!error.location().empty(), "a model error names a position or JSON path",
                         error.what());
  }
  return 0;
}
