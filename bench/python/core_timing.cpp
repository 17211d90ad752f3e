// core_timing.cpp: the C++ side of bench/python/bench.py: times augur::log_likelihoods and
// augur::baum_welch on the very model and sequences the Python benchmark used, so that the Python
// call overhead (conversion in and out, the binding) is the difference between the two.
//
// Usage: augur_python_core_timing MODEL.json SCORE_SEQS.json FIT_SEQS.json ITERATIONS REPEATS
// Prints {"score_s": seconds, "fit_s": seconds} on one line: the best of REPEATS runs each (noise
// on a shared machine only ever adds time, so the minimum is the cost of the work itself).
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/json_numbers.hpp"
#include "augur/core/model.hpp"

namespace {

/// The sequences of a JSON file, each allocated after the one before, as the Python binding
/// converts an array (parsing leaves them scattered among the JSON tree's nodes, which would
/// make the core's memory access slower here than from Python).
std::vector<augur::Sequence> read_sequences(const std::string& path) {
  const auto parsed =
      augur::read_json_file(path, 1024u * 1024u * 1024u).get<std::vector<augur::Sequence>>();
  return std::vector<augur::Sequence>(parsed.begin(), parsed.end());
}

/// The shortest wall time of `repeats` runs of `work`, in seconds.
double best_seconds(int repeats, const std::function<void()>& work) {
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    work();
    times.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return *std::min_element(times.begin(), times.end());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 6) {
    std::cerr << "usage: " << argv[0]
              << " MODEL.json SCORE_SEQS.json FIT_SEQS.json ITERATIONS REPEATS\n";
    return 2;
  }
  try {
    const augur::Hmm hmm = augur::hmm_from_json(augur::read_json_file(argv[1]), argv[1]);
    const auto score_sequences = read_sequences(argv[2]);
    const auto fit_sequences = read_sequences(argv[3]);
    augur::BaumWelchOptions options;
    options.max_iterations = std::atoi(argv[4]);
    const int repeats = std::atoi(argv[5]);
    double checksum = 0;
    const double score_s =
        best_seconds(repeats, [&] { checksum += augur::log_likelihoods(hmm, score_sequences)[0]; });
    const double fit_s = best_seconds(repeats, [&] {
      checksum += augur::baum_welch(hmm, fit_sequences, options).loglik_history.back();
    });
    std::cout << augur::dump_json({{"score_s", score_s}, {"fit_s", fit_s}, {"checksum", checksum}})
              << "\n";
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}
