// error.hpp: the simulator's user-facing error type, with a stable id and a location.
#pragma once

#include <stdexcept>
#include <string>

namespace augur::sim {

/// Bad input from a file or the command line. what() reads
/// "[augur.sim.<id>] <where>: <what was wrong, and what was expected>".
/// The ids are listed in docs/simulator.md.
class SimError : public std::runtime_error {
 public:
  SimError(int id, const std::string& where, const std::string& message)
      : std::runtime_error("[augur.sim." + std::to_string(id) + "] " + where + ": " + message), id_(id) {}
  int id() const { return id_; }

 private:
  int id_;
};

}  // namespace augur::sim
