// progress.hpp: a one-line progress bar on stderr (on a terminal), or a few plain lines (in a log).
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

namespace augur::sim {

/// Redraws "record [#####.....] 12/100 episodes  6.4 s, 98x real time" in place with '\r' on a
/// terminal. A log file or a pipe gets no control characters: a plain line at every tenth of the
/// total instead ("record: 10/100 episodes  5.3 s, 98x real time").
class ProgressBar {
 public:
  /// `unit` names what is counted ("episodes", "minutes").
  ProgressBar(std::FILE* stream, std::size_t total, std::string label,
              std::string unit = "episodes");
  /// Shows `done` of total; `sim_seconds` is the simulated time so far.
  void update(std::size_t done, double sim_seconds);
  /// Ends the line.
  void finish();
  bool terminal() const { return terminal_; }

 private:
  std::FILE* stream_;
  std::size_t total_;
  std::string label_;
  std::string unit_;
  bool terminal_;
  std::size_t next_line_ = 0;  // off a terminal: the next `done` that gets a line
  std::chrono::steady_clock::time_point start_;
};

}  // namespace augur::sim
