// systemd_notifier.hpp: sd_notify(3) state reports (READY, RELOADING, STOPPING, STATUS, WATCHDOG).
#pragma once

#include <chrono>
#include <optional>
#include <string>

namespace augur::server {

/// Reports augurd's state to systemd. Every call is a no-op when not started by systemd
/// (NOTIFY_SOCKET unset), so the daemon runs the same from a shell.
class SystemdNotifier {
 public:
  SystemdNotifier();
  void ready() const;
  /// RELOADING=1 with MONOTONIC_USEC, as systemd 253+ Type=notify-reload expects.
  void reloading() const;
  void stopping() const;
  void status(const std::string& line) const;
  void watchdog() const;
  /// The watchdog period systemd asked for (WatchdogSec=), if any.
  const std::optional<std::chrono::microseconds>& watchdog_interval() const { return watchdog_; }

 private:
  std::optional<std::chrono::microseconds> watchdog_;
};

}  // namespace augur::server
