// json_fields.cpp: typed JSON field access with located errors.
#include "json_fields.hpp"

#include <cmath>

namespace augur::detail {

std::string json_type_name(const nlohmann::json& json) {
  switch (json.type()) {
    case nlohmann::json::value_t::null: return "null";
    case nlohmann::json::value_t::object: return "an object";
    case nlohmann::json::value_t::array: return "an array";
    case nlohmann::json::value_t::string: return "a string";
    case nlohmann::json::value_t::boolean: return "a boolean";
    default: return "a number";
  }
}

JsonFields::JsonFields(const nlohmann::json& json, std::string path, std::string source)
    : json_(json), path_(std::move(path)), source_(std::move(source)) {
  if (!json_.is_object()) {
    throw Error("augur.model.102", source_, path_.empty() ? "/" : path_,
                "expected an object, found " + json_type_name(json_));
  }
}

void JsonFields::reject_unknown_keys(const std::vector<std::string>& allowed) const {
  for (auto it = json_.begin(); it != json_.end(); ++it) {
    bool known = false;
    for (const auto& key : allowed) known = known || key == it.key();
    if (!known) {
      std::string list;
      for (const auto& key : allowed) list += (list.empty() ? "" : ", ") + key;
      throw error("augur.model.103", it.key(), "unknown key \"" + it.key() + "\", expected one of: " + list);
    }
  }
}

const nlohmann::json& JsonFields::at(const std::string& key) const {
  if (!json_.contains(key)) {
    throw Error("augur.model.101", source_, path_.empty() ? "/" : path_,
                "missing required key \"" + key + "\"");
  }
  return json_.at(key);
}

std::string JsonFields::string(const std::string& key) const {
  const auto& value = at(key);
  if (!value.is_string()) {
    throw error("augur.model.102", key, "expected a string, found " + json_type_name(value));
  }
  return value.get<std::string>();
}

std::string JsonFields::string_or(const std::string& key, const std::string& fallback) const {
  return has(key) ? string(key) : fallback;
}

double JsonFields::number(const std::string& key) const {
  const auto& value = at(key);
  if (!value.is_number()) {
    throw error("augur.model.102", key, "expected a number, found " + json_type_name(value));
  }
  const double number = value.get<double>();
  if (!std::isfinite(number)) throw error("augur.model.104", key, "expected a finite number");
  return number;
}

double JsonFields::number_or(const std::string& key, double fallback) const {
  return has(key) ? number(key) : fallback;
}

int JsonFields::integer(const std::string& key) const {
  const auto& value = at(key);
  if (!value.is_number_integer()) {
    throw error("augur.model.102", key, "expected an integer, found " + json_type_name(value));
  }
  const auto number = value.get<long long>();
  if (number < -1000000000LL || number > 1000000000LL) {
    throw error("augur.model.104", key, "integer " + std::to_string(number) + " is out of range");
  }
  return static_cast<int>(number);
}

Error JsonFields::error(const char* id, const std::string& key, const std::string& rule) const {
  return Error(id, source_, pointer(key), rule);
}

}  // namespace augur::detail
