// progress.cpp: terminal progress bar.
#include "augur/sim/progress.hpp"

#include <unistd.h>

namespace augur::sim {

ProgressBar::ProgressBar(std::FILE* stream, std::size_t total, std::string label)
    : stream_(stream),
      total_(total),
      label_(std::move(label)),
      enabled_(isatty(fileno(stream)) != 0),
      start_(std::chrono::steady_clock::now()) {}

void ProgressBar::update(std::size_t done, double sim_seconds) {
  if (!enabled_) return;
  constexpr int kWidth = 30;
  const int filled = total_ == 0 ? kWidth : static_cast<int>(kWidth * done / total_);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stream_, "\r%s [%s] %zu/%zu episodes  %.1f s, %.0fx real time  ", label_.c_str(), bar.c_str(), done,
               total_, wall, wall > 0 ? sim_seconds / wall : 0.0);
  std::fflush(stream_);
}

void ProgressBar::finish() {
  if (!enabled_) return;
  std::fputc('\n', stream_);
  std::fflush(stream_);
}

}  // namespace augur::sim
