// fuzz_support.hpp: what every fuzz target shares: the property check that aborts on a violation,
// and the reader that turns the fuzzer's bytes into the values a target needs.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace augur::fuzz {

/// A violated property is a bug in Augur, never bad input: print it and abort, so that
/// libFuzzer (or the corpus replay) reports the input that caused it.
inline void require(bool condition, const char* property, const std::string& detail = "") {
  if (!condition) {
    std::fprintf(stderr, "fuzz property violated: %s\n%s\n", property, detail.c_str());
    std::abort();
  }
}

/// True when an error message names the source, a location and an Augur error id.
inline bool names_source_and_id(const std::string& message, const std::string& source) {
  return message.find(source) != std::string::npos && message.find("[augur.") != std::string::npos;
}

/// The fuzzer's input, read front to back; past the end every byte reads as 0, so a target
/// never runs out of input halfway through a decision.
struct Bytes {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t at = 0;

  bool empty() const { return at >= size; }
  std::uint8_t byte() { return at < size ? data[at++] : 0; }
  /// Four bytes, big-endian.
  std::uint32_t u32() {
    std::uint32_t value = 0;
    for (int i = 0; i < 4; ++i) value = value << 8 | byte();
    return value;
  }
  /// The raw bits of a double from eight bytes: NaN, Inf, denormals and huge values included.
  double raw_double() {
    const std::uint64_t bits = static_cast<std::uint64_t>(u32()) << 32 | u32();
    double value = 0;
    std::memcpy(&value, &bits, sizeof value);
    return value;
  }
  /// Up to `most` bytes of the input as a string (may hold NUL bytes and invalid UTF-8); the
  /// first byte says how many.
  std::string text(std::size_t most) {
    const std::size_t wanted = byte() % (most + 1);
    const std::size_t length = std::min<std::size_t>(wanted, at < size ? size - at : 0);
    std::string value(reinterpret_cast<const char*>(data) + at, length);
    at += length;
    return value;
  }
};

}  // namespace augur::fuzz
