// json_optional.hpp (private): an optional figure as JSON, null when it is absent, as the
// experiment summaries write them.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>

namespace augur::sim {

template <class T>
nlohmann::json optional_json(const std::optional<T>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json();
}

}  // namespace augur::sim
