// error.cpp: augur::Error formatting.
#include "augur/core/error.hpp"

#include <utility>

namespace augur {
namespace {
std::string render(const std::string& id, const std::string& source, const std::string& location,
                   const std::string& rule) {
  std::string text = source;
  if (!location.empty()) text += ": " + location;
  text += ": " + rule + " [" + id + "]";
  return text;
}
}  // namespace

Error::Error(std::string id, std::string source, std::string location, std::string rule)
    : std::runtime_error(render(id, source, location, rule)),
      id_(std::move(id)),
      source_(std::move(source)),
      location_(std::move(location)),
      rule_(std::move(rule)) {}

Error Error::relocated(const std::string& source, const std::string& prefix) const {
  return Error(id_, source, prefix + location_, rule_);
}

}  // namespace augur
