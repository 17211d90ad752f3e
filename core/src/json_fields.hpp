// json_fields.hpp (private): typed access to the fields of a JSON object, with errors that name
// the JSON pointer and the rule broken. Used by the model and encoder codecs.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "augur/core/error.hpp"

namespace augur::detail {

class JsonFields {
 public:
  /// @throws augur::Error [augur.model.102] when `json` is not an object.
  JsonFields(const nlohmann::json& json, std::string path, std::string source);

  /// Rejects any key not in `allowed` [augur.model.103].
  void reject_unknown_keys(const std::vector<std::string>& allowed) const;
  bool has(const std::string& key) const { return json_.contains(key); }
  const nlohmann::json& at(const std::string& key) const;  // required [augur.model.101]

  std::string string(const std::string& key) const;
  std::string string_or(const std::string& key, const std::string& fallback) const;
  double number(const std::string& key) const;  // finite [augur.model.104]
  double number_or(const std::string& key, double fallback) const;
  int integer(const std::string& key) const;

  std::string pointer(const std::string& key) const { return path_ + "/" + key; }
  Error error(const char* id, const std::string& key, const std::string& rule) const;

 private:
  const nlohmann::json& json_;
  std::string path_;
  std::string source_;
};

/// "a string", "a number", ... for messages.
std::string json_type_name(const nlohmann::json& json);

}  // namespace augur::detail
