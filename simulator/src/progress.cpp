// progress.cpp: terminal progress bar.
#include "augur/sim/progress.hpp"

#include <unistd.h>

namespace augur::sim {

ProgressBar::ProgressBar(std::FILE* stream, std::size_t total, std::string label, std::string unit)
    : stream_(stream),
      total_(total),
      label_(std::move(label)),
      unit_(std::move(unit)),
      terminal_(isatty(fileno(stream)) != 0),
      start_(std::chrono::steady_clock::now()) {}

void ProgressBar::update(std::size_t done, double sim_seconds) {
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double speed = wall > 0 ? sim_seconds / wall : 0.0;
  if (!terminal_) {
    if (done < next_line_ || done == 0) return;
    std::fprintf(stream_, "%s: %zu/%zu %s  %.1f s, %.0fx real time\n", label_.c_str(), done, total_,
                 unit_.c_str(), wall, speed);
    std::fflush(stream_);
    const std::size_t step = total_ >= 10 ? total_ / 10 : 1;
    next_line_ = done >= total_ ? total_ + 1 : (done / step + 1) * step;
    return;
  }
  constexpr int kWidth = 30;
  const int filled = total_ == 0 ? kWidth : static_cast<int>(kWidth * done / total_);
  std::string bar(static_cast<size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stream_, "\r%s [%s] %zu/%zu %s  %.1f s, %.0fx real time  ", label_.c_str(),
               bar.c_str(), done, total_, unit_.c_str(), wall, speed);
  std::fflush(stream_);
}

void ProgressBar::finish() {
  if (!terminal_) return;
  std::fputc('\n', stream_);
  std::fflush(stream_);
}

}  // namespace augur::sim
