// error.cpp: augur::Error formatting.
#include "augur/core/error.hpp"

#include <utility>

namespace augur {
namespace {
/// `text` with every control character (below 0x20, and 0x7f) written as \xNN: a rule that quotes
/// the input (a model name with a NUL in it, a newline) stays one whole line in what(), which a
/// C string would otherwise end at the NUL, before the error id.
std::string printable(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) {
      constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[byte >> 4];
      out += kHex[byte & 0xf];
    } else {
      out += c;
    }
  }
  return out;
}

std::string render(const std::string& id, const std::string& source, const std::string& location,
                   const std::string& rule) {
  std::string text = printable(source);
  if (!location.empty()) text += ": " + printable(location);
  text += ": " + printable(rule) + " [" + id + "]";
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
