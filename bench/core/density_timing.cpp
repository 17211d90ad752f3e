// density_timing.cpp: times augur's density HMM on a model and feature sequences read from files,
// for bench/core/density_vs_pomegranate.py (which times pomegranate on the same files).
//
// Usage: augur_density_timing MODEL.json SEQUENCES.json
// Prints {"online_ns": ..., "batch_ns_per_obs": ..., "loglik_sum": ...}: the best of 5 runs of
// DensityForwardFilter::observe over every sequence one step at a time (log p formed after every
// step), and of log_likelihoods() over the batch, both per observation.
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/model.hpp"

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: augur_density_timing MODEL.json SEQUENCES.json\n");
    return 2;
  }
  const augur::DensityHmm hmm =
      augur::density_hmm_from_json(augur::read_json_file(argv[1]), argv[1]);
  const nlohmann::json data = augur::read_json_file(argv[2], 1u << 30);
  std::vector<augur::FeatureSequence> sequences;
  std::size_t observations = 0;
  for (const auto& rows : data) {
    augur::FeatureSequence x(static_cast<Eigen::Index>(rows.size()), hmm.num_dimensions());
    for (std::size_t t = 0; t < rows.size(); ++t) {
      for (int d = 0; d < hmm.num_dimensions(); ++d) {
        x(static_cast<Eigen::Index>(t), d) = rows[t][static_cast<std::size_t>(d)].get<double>();
      }
    }
    observations += rows.size();
    sequences.push_back(std::move(x));
  }
  double online = 1e300, batch = 1e300, sum = 0.0;
  for (int run = 0; run < 5; ++run) {
    auto start = std::chrono::steady_clock::now();
    double total = 0.0;
    augur::DensityForwardFilter filter(hmm);
    for (const auto& x : sequences) {
      filter.reset();
      double log_p = 0.0;
      for (Eigen::Index t = 0; t < x.rows(); ++t) {
        filter.add(x.row(t).data());
        log_p = filter.log_likelihood();
      }
      total += log_p;
    }
    online = std::min(online, seconds_since(start));
    start = std::chrono::steady_clock::now();
    const std::vector<double> log_p = augur::log_likelihoods(hmm, sequences);
    batch = std::min(batch, seconds_since(start));
    sum = 0.0;
    for (double value : log_p) sum += value;
    if (total != sum) {
      std::fprintf(stderr, "online and batch disagree: %.17g vs %.17g\n", total, sum);
      return 1;
    }
  }
  const double n = static_cast<double>(observations);
  std::printf("{\"online_ns\": %.3f, \"batch_ns_per_obs\": %.3f, \"loglik_sum\": %.17g}\n",
              1e9 * online / n, 1e9 * batch / n, sum);
  return 0;
}
