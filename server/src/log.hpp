// log.hpp: augurd's journald-friendly logging to stderr ("<N>" syslog-priority prefix per line).
#pragma once

#include <fmt/format.h>

#include <string>
#include <string_view>

namespace augur::server {

/// Syslog priorities (sd-daemon(3)): journald reads the "<N>" prefix as the level and adds
/// the time and the unit itself, so lines carry neither.
enum class LogLevel { error = 3, warning = 4, notice = 5, info = 6, debug = 7 };

/// @throws std::invalid_argument for an unknown name (config validation rejects those first).
LogLevel parse_log_level(const std::string& name);
void set_log_level(LogLevel level);
bool log_enabled(LogLevel level);
/// Writes one line, atomically with respect to other threads.
void log_line(LogLevel level, std::string_view message);

template <class... Args>
void log(LogLevel level, fmt::format_string<Args...> format, Args&&... args) {
  if (log_enabled(level)) log_line(level, fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace augur::server
