// log.cpp: one line per message on stderr with a "<N>" priority prefix.
#include "log.hpp"

#include <atomic>
#include <cstdio>
#include <mutex>
#include <stdexcept>

namespace augur::server {
namespace {
std::atomic<int> g_max_priority{static_cast<int>(LogLevel::info)};
std::mutex g_stderr_mutex;
}  // namespace

LogLevel parse_log_level(const std::string& name) {
  if (name == "error") return LogLevel::error;
  if (name == "warning") return LogLevel::warning;
  if (name == "notice") return LogLevel::notice;
  if (name == "info") return LogLevel::info;
  if (name == "debug") return LogLevel::debug;
  throw std::invalid_argument("unknown log level: " + name);
}

void set_log_level(LogLevel level) { g_max_priority = static_cast<int>(level); }

bool log_enabled(LogLevel level) { return static_cast<int>(level) <= g_max_priority.load(); }

void log_line(LogLevel level, std::string_view message) {
  std::lock_guard<std::mutex> lock(g_stderr_mutex);
  // Multi-line messages keep the priority on every line, as journald expects.
  std::size_t start = 0;
  while (start <= message.size()) {
    const std::size_t end = message.find('\n', start);
    const std::string_view line =
        message.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    std::fprintf(stderr, "<%d>%.*s\n", static_cast<int>(level), static_cast<int>(line.size()),
                 line.data());
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  std::fflush(stderr);
}

}  // namespace augur::server
