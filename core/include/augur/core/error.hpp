// error.hpp: the user-facing error type of libaugur-core: a stable id, a location and the rule broken.
#pragma once

#include <stdexcept>
#include <string>

namespace augur {

/// An error caused by bad input (a file, a caller, the network), never by a bug in Augur.
///
/// Every error carries a stable id (listed in docs/errors.md), the source it came from (a
/// file path or "<input>"), a location inside it (a JSON pointer such as "/hmm/A/2", or
/// "line 3, column 7") and the rule that was broken. what() renders them as
///   "<source>: <location>: <rule> [<id>]"
/// for example
///   "models/triangle.json: /hmm/A/2: row sums to 1.2, expected 1 ± 1e-6 [augur.model.204]".
/// Control characters there (a NUL or a newline quoted from the input) are written as \xNN, so
/// what() is one whole line; source(), location() and rule() keep them as given.
class Error : public std::runtime_error {
 public:
  Error(std::string id, std::string source, std::string location, std::string rule);

  const std::string& id() const { return id_; }
  const std::string& source() const { return source_; }
  const std::string& location() const { return location_; }
  const std::string& rule() const { return rule_; }

  /// A copy with another source (used when a parser that saw "<input>" learns the file name)
  /// and with `prefix` prepended to the location (e.g. "/hmm" before "/A/2").
  Error relocated(const std::string& source, const std::string& prefix = "") const;

 private:
  std::string id_;
  std::string source_;
  std::string location_;
  std::string rule_;
};

}  // namespace augur
