// systemd_notifier.cpp: thin wrapper over libsystemd's sd_notify.
#include "systemd_notifier.hpp"

#include <systemd/sd-daemon.h>

#include <ctime>

namespace augur::server {

SystemdNotifier::SystemdNotifier() {
  uint64_t usec = 0;
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_ = std::chrono::microseconds(usec);
}

void SystemdNotifier::ready() const { sd_notify(0, "READY=1"); }

void SystemdNotifier::reloading() const {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  const unsigned long long usec =
      static_cast<unsigned long long>(now.tv_sec) * 1000000ULL + static_cast<unsigned long long>(now.tv_nsec / 1000);
  sd_notifyf(0, "RELOADING=1\nMONOTONIC_USEC=%llu", usec);
}

void SystemdNotifier::stopping() const { sd_notify(0, "STOPPING=1"); }

void SystemdNotifier::status(const std::string& line) const {
  sd_notifyf(0, "STATUS=%s", line.c_str());
}

void SystemdNotifier::watchdog() const {
  if (watchdog_.has_value()) sd_notify(0, "WATCHDOG=1");
}

}  // namespace augur::server
