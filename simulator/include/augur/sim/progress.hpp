// progress.hpp: a one-line progress bar on stderr, drawn only when stderr is a terminal.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace augur::sim {

/// Redraws "record [#####.....] 12/100 episodes  6.4 s, 98x real time" in place with '\r'.
/// Silent when the stream is not a terminal (a log file or a pipe gets no control characters).
class ProgressBar {
 public:
  ProgressBar(std::FILE* stream, std::size_t total, std::string label);
  /// Shows `done` of total; `sim_seconds` is the simulated time so far.
  void update(std::size_t done, double sim_seconds);
  /// Ends the line.
  void finish();
  bool enabled() const { return enabled_; }

 private:
  std::FILE* stream_;
  std::size_t total_;
  std::string label_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace augur::sim
