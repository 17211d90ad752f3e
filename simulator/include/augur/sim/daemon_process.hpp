// daemon_process.hpp: runs augurd as a child process for the experiment, and stops it.
#pragma once

#include <string>
#include <vector>

namespace augur::sim {

/// Starts `program` with `args` (its stdout and stderr go to `log_file`); the destructor sends
/// SIGTERM and waits (SIGKILL after 5 s).
/// @throws SimError 161 when the program cannot be started.
class DaemonProcess {
 public:
  DaemonProcess(const std::string& program, const std::vector<std::string>& args, const std::string& log_file);
  ~DaemonProcess();
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  /// False once the process has exited.
  bool running();

 private:
  int pid_ = -1;
};

/// The augurd executable beside this augur-sim: <exe dir>/augurd (an install) or
/// <exe dir>/../server/augurd (a build tree); "" when neither exists.
std::string find_augurd();

}  // namespace augur::sim
