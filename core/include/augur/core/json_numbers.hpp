// json_numbers.hpp: how Augur writes doubles in JSON: 17 significant digits, -inf as null.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace augur {

/// A double as JSON: null for -inf/+inf/NaN (JSON has no infinities), the number otherwise.
nlohmann::json json_number(double value);
nlohmann::json json_numbers(const std::vector<double>& values);

/// A JSON number or null read back: null becomes -inf.
double number_or_neg_inf(const nlohmann::json& value);

/// Serialises with every double at full precision (17 significant digits).
/// nlohmann::json already round-trips doubles exactly (shortest representation), which this
/// keeps; `indent` < 0 means compact.
std::string dump_json(const nlohmann::json& json, int indent = -1);

}  // namespace augur
