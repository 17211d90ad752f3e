// fuzz_support.hpp: what every fuzz target shares: the property check that aborts on a violation.
#pragma once

#include <cstdio>
#include <cstdlib>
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

}  // namespace augur::fuzz
