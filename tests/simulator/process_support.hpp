// process_support.hpp: runs a command line for the simulator's binary tests and captures its
// output.
#pragma once

#include <cstdio>
#include <string>

namespace augur::sim::test {

/// Runs `program args` through the shell, stderr merged into stdout; `*status` gets pclose()'s.
inline std::string run_program(const std::string& program, const std::string& args, int* status) {
  const std::string command = program + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string out;
  char buffer[4096];
  std::size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  *status = pclose(pipe);
  return out;
}

/// Runs the augur-sim binary that the including test target names in AUGUR_SIM_EXE.
inline std::string run_augur_sim(const std::string& args, int* status) {
  return run_program(AUGUR_SIM_EXE, args, status);
}

}  // namespace augur::sim::test
