// json_reader.cpp: size- and depth-limited JSON parsing with errors that name file, line, column.
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>

#include "augur/core/model.hpp"

namespace augur {
namespace {

// "line L, column C" of a byte offset.
std::string line_and_column(const std::string& text, std::size_t offset) {
  std::size_t line = 1, column = 1;
  for (std::size_t k = 0; k < offset && k < text.size(); ++k) {
    if (text[k] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

/// The offset of the first byte that is not part of UTF-8 text: a NUL byte, or the first byte of
/// a sequence that is not well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, nothing
/// above U+10FFFF); text.size() when the text ends inside a sequence. Nothing when the whole
/// text is UTF-8.
std::optional<std::size_t> first_non_text_byte(const std::string& text) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  for (std::size_t k = 0; k < text.size();) {
    const unsigned char lead = byte(k);
    if (lead == 0x00) return k;
    if (lead < 0x80) {
      ++k;
      continue;
    }
    std::size_t length = 0;
    unsigned char low = 0x80, high = 0xBF;  // the range of the second byte
    if (lead >= 0xC2 && lead <= 0xDF) {
      length = 2;
    } else if (lead >= 0xE0 && lead <= 0xEF) {
      length = 3;
      if (lead == 0xE0) low = 0xA0;   // overlong
      if (lead == 0xED) high = 0x9F;  // surrogates
    } else if (lead >= 0xF0 && lead <= 0xF4) {
      length = 4;
      if (lead == 0xF0) low = 0x90;   // overlong
      if (lead == 0xF4) high = 0x8F;  // above U+10FFFF
    } else {
      return k;
    }
    for (std::size_t i = 1; i < length; ++i) {
      if (k + i >= text.size()) return text.size();  // cut short by the end of the text
      const unsigned char next = byte(k + i);
      // A malformed sequence is named by its first byte (a Latin-1 'é' is 0xe9, not the byte
      // after it).
      if (next < (i == 1 ? low : 0x80) || next > (i == 1 ? high : 0xBF)) return k;
    }
    k += length;
  }
  return std::nullopt;
}

std::string hex_byte(unsigned char value) {
  char text[8];
  std::snprintf(text, sizeof text, "0x%02x", value);
  return text;
}

}  // namespace

nlohmann::json parse_json_text(const std::string& text, const std::string& source) {
  // A binary file (or one in another encoding) is named for what it is, before the JSON parser
  // calls it truncated or malformed.
  if (const auto offset = first_non_text_byte(text)) {
    const std::string what =
        *offset < text.size()
            ? "byte " + hex_byte(static_cast<unsigned char>(text[*offset])) + " at offset " +
                  std::to_string(*offset)
            : "the text ends at offset " + std::to_string(*offset) + " inside a UTF-8 sequence";
    throw Error("augur.json.108", source, line_and_column(text, *offset),
                "not UTF-8 text: " + what + " (a binary file, or text in another encoding?)");
  }
  if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
    throw Error("augur.json.101", source, "line 1, column 1", "file is empty, expected a JSON object");
  }
  // A linear pre-scan bounds the nesting before any tree is built, so hostile input can't
  // exhaust the stack, neither while parsing nor while destroying the tree.
  std::size_t depth = 0;
  bool in_string = false;
  for (std::size_t k = 0; k < text.size(); ++k) {
    const char c = text[k];
    if (in_string) {
      if (c == '\\') {
        ++k;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > kMaxJsonDepth) {
        throw Error("augur.json.103", source, line_and_column(text, k),
                    "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      }
    } else if (c == '}' || c == ']') {
      if (depth > 0) --depth;
    }
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    std::string rule = e.what();
    // nlohmann's text is "[json.exception.parse_error.101] parse error at line 1, column 5: ...".
    const std::size_t colon = rule.find(": ");
    if (colon != std::string::npos) rule = rule.substr(colon + 2);
    const bool truncated =
        rule.find("unexpected end of input") != std::string::npos || e.byte > text.size();
    throw Error(truncated ? "augur.json.104" : "augur.json.102", source,
                line_and_column(text, e.byte == 0 ? 0 : e.byte - 1),
                (truncated ? "truncated JSON: " : "malformed JSON: ") + rule);
  } catch (const nlohmann::json::out_of_range& e) {
    // A number too large for a double ("1e999"): nlohmann reports the token but no position.
    const std::string what = e.what();
    const std::size_t open = what.find('\'');
    const std::size_t close = open == std::string::npos ? open : what.find('\'', open + 1);
    const std::string token =
        close == std::string::npos ? "" : what.substr(open + 1, close - open - 1);
    const std::size_t at = token.empty() ? std::string::npos : text.find(token);
    throw Error(
        "augur.json.107", source, line_and_column(text, at == std::string::npos ? 0 : at),
        "number out of range: " + (token.empty() ? what : token) + " does not fit in a double");
  }
}

nlohmann::json read_json_file(const std::string& path, std::size_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw Error("augur.json.105", path, "", std::string("cannot open: ") + std::strerror(errno));
  }
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size > static_cast<std::streamoff>(max_bytes)) {
    throw Error("augur.json.106", path, "",
                "file is " + std::to_string(size) + " bytes, larger than the limit of " +
                    std::to_string(max_bytes) + " bytes");
  }
  in.seekg(0, std::ios::beg);
  std::ostringstream contents;
  contents << in.rdbuf();
  return parse_json_text(contents.str(), path);
}

}  // namespace augur
