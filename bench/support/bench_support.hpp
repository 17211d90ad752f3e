// bench_support.hpp: what the daemon benchmarks share: child processes and random models.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace augur::bench {

/// A child process whose stdout and stderr go to a file.
struct ChildProcess {
  pid_t pid = -1;
  std::string output_path;
};

/// Starts argv[0] (looked up on PATH when it has no slash) with its output in `output_path`.
/// With `cyclonedds_uri`, the child gets CYCLONEDDS_URI set to it.
ChildProcess spawn(const std::vector<std::string>& argv, const std::string& output_path,
                   const std::string& cyclonedds_uri = "");

/// Waits for `child` to exit (sending SIGTERM first with `terminate`); returns its exit code,
/// or 128 + the signal that ended it.
int finish(const ChildProcess& child, bool terminate);

/// spawn() then finish(): runs a command to its end.
int run_to_exit(const std::vector<std::string>& argv, const std::string& output_path);

/// The 1- and 5-minute load averages ("1.04 1.59"), to print beside a benchmark's figures.
std::string load_average();

/// A whole file, "" when it cannot be read.
std::string read_text(const std::string& path);

/// Writes `count` random heading_change models (4, 6 or 8 states, every symbol possible, so each
/// event gives an estimate) as DIR/PREFIX<m>.json, model m seeded with seed + m.
void write_random_models(const std::string& dir, const std::string& prefix, int count,
                         unsigned seed);

}  // namespace augur::bench
