// bench_support.cpp: child processes and random models for the daemon benchmarks.
#include "bench_support.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

namespace augur::bench {
namespace {

std::vector<double> random_row(std::mt19937_64& rng, int size) {
  std::uniform_real_distribution<double> uniform(0.05, 1.0);
  std::vector<double> row(static_cast<std::size_t>(size));
  double sum = 0;
  for (auto& value : row) sum += value = uniform(rng);
  for (auto& value : row) value /= sum;
  return row;
}

}  // namespace

ChildProcess spawn(const std::vector<std::string>& argv, const std::string& output_path,
                   const std::string& cyclonedds_uri) {
  ChildProcess child{fork(), output_path};
  if (child.pid == 0) {
    if (!cyclonedds_uri.empty()) setenv("CYCLONEDDS_URI", cyclonedds_uri.c_str(), 1);
    const int fd = open(output_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    std::vector<char*> args;
    for (const auto& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
    args.push_back(nullptr);
    execvp(args[0], args.data());
    _exit(127);
  }
  return child;
}

int finish(const ChildProcess& child, bool terminate) {
  if (terminate) kill(child.pid, SIGTERM);
  int status = 0;
  waitpid(child.pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 128;
}

int run_to_exit(const std::vector<std::string>& argv, const std::string& output_path) {
  return finish(spawn(argv, output_path), false);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void write_random_models(const std::string& dir, const std::string& prefix, int count,
                         unsigned seed) {
  for (int m = 0; m < count; ++m) {
    std::mt19937_64 rng(seed + static_cast<unsigned>(m));
    const int states = 4 + m % 3 * 2;
    nlohmann::json a = nlohmann::json::array(), b = nlohmann::json::array();
    for (int i = 0; i < states; ++i) a.push_back(random_row(rng, states));
    for (int i = 0; i < states; ++i) b.push_back(random_row(rng, 12));
    const nlohmann::json model = {{"format", "augur.behavior/1"},
                                  {"name", prefix + std::to_string(m)},
                                  {"version", "1"},
                                  {"encoder", {{"name", "heading_change"}}},
                                  {"hmm", {{"pi", random_row(rng, states)}, {"A", a}, {"B", b}}},
                                  {"expected_length", 6.0},
                                  {"threshold", 0.5}};
    std::ofstream(dir + "/" + prefix + std::to_string(m) + ".json") << model.dump();
  }
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one, five;
  in >> one >> five;
  return one + " " + five;
}

}  // namespace augur::bench
