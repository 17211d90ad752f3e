// core_timing.cpp: the C++ side of bench/python/bench.py: times augur::log_likelihoods and
// augur::baum_welch on the very model and sequences the Python benchmark used, so that the Python
// call overhead (conversion in and out, the binding) is the difference between the two.
//
// Usage: augur_python_core_timing MODEL.json SCORE_SEQS.json FIT_SEQS.json ITERATIONS REPEATS
// Prints {"score_s": s, "score_vectors_s": s, "fit_s": s} and the same as CPU time of the thread
// ("score_cpu_s", ...) on one line: the best of REPEATS runs each (noise on a shared machine only
// ever adds time, so the minimum is the cost of the work itself). score_s scores a flat
// SequenceBatch (one buffer and offsets, what the binding hands the core for a NumPy batch);
// score_vectors_s the same sequences as a std::vector per sequence.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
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

/// The sequences of a JSON file, each allocated after the one before (parsing leaves them
/// scattered among the JSON tree's nodes, which would make the core's memory access slower
/// here than in any program that builds its sequences itself).
std::vector<augur::Sequence> read_sequences(const std::string& path) {
  const auto parsed =
      augur::read_json_file(path, 1024u * 1024u * 1024u).get<std::vector<augur::Sequence>>();
  return std::vector<augur::Sequence>(parsed.begin(), parsed.end());
}

/// This thread's CPU time in seconds: unlike wall time, it does not count the time the thread
/// waits for a core that other processes hold (the development machine is shared).
double thread_cpu_seconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

/// The shortest wall time and the shortest CPU time of `repeats` runs of `work`, in seconds.
struct Best {
  double wall_s;
  double cpu_s;
};
Best best_seconds(int repeats, const std::function<void()>& work) {
  std::vector<double> walls, cpus;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = thread_cpu_seconds();
    work();
    cpus.push_back(thread_cpu_seconds() - cpu_start);
    walls.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return {*std::min_element(walls.begin(), walls.end()),
          *std::min_element(cpus.begin(), cpus.end())};
}

/// Sequences copied one after another into one buffer, with their offsets.
struct FlatSequences {
  explicit FlatSequences(const std::vector<augur::Sequence>& sequences) : offsets{0} {
    for (const augur::Sequence& sequence : sequences) {
      symbols.insert(symbols.end(), sequence.begin(), sequence.end());
      offsets.push_back(symbols.size());
    }
  }
  augur::SequenceBatch view() const { return {symbols.data(), offsets.data(), offsets.size() - 1}; }
  std::vector<int> symbols;
  std::vector<std::size_t> offsets;
};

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
    const FlatSequences flat(score_sequences);
    const Best score =
        best_seconds(repeats, [&] { checksum += augur::log_likelihoods(hmm, flat.view())[0]; });
    const Best score_vectors =
        best_seconds(repeats, [&] { checksum += augur::log_likelihoods(hmm, score_sequences)[0]; });
    const Best fit = best_seconds(repeats, [&] {
      checksum += augur::baum_welch(hmm, fit_sequences, options).loglik_history.back();
    });
    std::cout << augur::dump_json({{"score_s", score.wall_s},
                                   {"score_vectors_s", score_vectors.wall_s},
                                   {"fit_s", fit.wall_s},
                                   {"score_cpu_s", score.cpu_s},
                                   {"score_vectors_cpu_s", score_vectors.cpu_s},
                                   {"fit_cpu_s", fit.cpu_s},
                                   {"checksum", checksum}})
              << "\n";
  } catch (const std::exception& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    return 1;
  }
  return 0;
}
