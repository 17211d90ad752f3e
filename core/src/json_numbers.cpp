// json_numbers.cpp: JSON output with -inf as null and doubles at 17 significant digits.
#include "augur/core/json_numbers.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

namespace augur {
namespace {

void write_double(std::string& out, double value) {
  if (!std::isfinite(value)) {
    out += "null";
    return;
  }
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  out += buffer;
  // Keep it visibly a floating-point number ("1" -> "1.0"), as JSON readers in typed
  // languages otherwise read an integer.
  const std::string_view text(buffer);
  if (text.find_first_of(".eEn") == std::string_view::npos) out += ".0";
}

void write_newline(std::string& out, int indent, int depth) {
  if (indent < 0) return;
  out += '\n';
  out.append(static_cast<std::size_t>(indent * depth), ' ');
}

void write(std::string& out, const nlohmann::json& json, int indent, int depth) {
  switch (json.type()) {
    case nlohmann::json::value_t::number_float:
      write_double(out, json.get<double>());
      return;
    case nlohmann::json::value_t::array: {
      if (json.empty()) {
        out += "[]";
        return;
      }
      out += '[';
      bool first = true;
      for (const auto& element : json) {
        if (!first) out += ',';
        first = false;
        write_newline(out, indent, depth + 1);
        write(out, element, indent, depth + 1);
      }
      write_newline(out, indent, depth);
      out += ']';
      return;
    }
    case nlohmann::json::value_t::object: {
      if (json.empty()) {
        out += "{}";
        return;
      }
      out += '{';
      bool first = true;
      for (auto it = json.begin(); it != json.end(); ++it) {
        if (!first) out += ',';
        first = false;
        write_newline(out, indent, depth + 1);
        out += nlohmann::json(it.key()).dump();
        out += indent < 0 ? ":" : ": ";
        write(out, it.value(), indent, depth + 1);
      }
      write_newline(out, indent, depth);
      out += '}';
      return;
    }
    default:
      out += json.dump();
  }
}

}  // namespace

nlohmann::json json_number(double value) {
  if (!std::isfinite(value)) return nullptr;
  return value;
}

nlohmann::json json_numbers(const std::vector<double>& values) {
  nlohmann::json array = nlohmann::json::array();
  for (double value : values) array.push_back(json_number(value));
  return array;
}

double number_or_neg_inf(const nlohmann::json& value) {
  if (value.is_null()) return -std::numeric_limits<double>::infinity();
  return value.get<double>();
}

std::string dump_json(const nlohmann::json& json, int indent) {
  std::string out;
  write(out, json, indent, 0);
  return out;
}

}  // namespace augur
