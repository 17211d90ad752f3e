// density_bench.cpp: Google Benchmark cases for density HMMs (diagonal Gaussian emissions): the
// online step, batch scoring and, for comparison with a discrete model of the same N, nothing
// else. Every case reports `time_per_obs` like core_bench.
//
// The model: N = 8 states, D = 3 features, K = 1 (or 2) components, means uniform in [-3, 3),
// variances uniform in [0.2, 2.2), π and A rows uniform in [0.05, 1.05) normalised; observations
// sampled from it (seeded).
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "augur/core/density_hmm.hpp"

namespace {

augur::DensityHmm bench_model(int states, int components, int dimensions, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  auto row = [&](int size) {
    Eigen::VectorXd values(size);
    for (int i = 0; i < size; ++i) values(i) = uniform(rng) + 0.05;
    return Eigen::VectorXd(values / values.sum());
  };
  Eigen::VectorXd pi = row(states);
  Eigen::MatrixXd A(states, states);
  for (int i = 0; i < states; ++i) A.row(i) = row(states).transpose();
  std::vector<augur::GaussianMixture> emissions;
  for (int j = 0; j < states; ++j) {
    augur::GaussianMixture b{row(components), Eigen::MatrixXd(components, dimensions),
                             Eigen::MatrixXd(components, dimensions)};
    for (int k = 0; k < components; ++k) {
      for (int d = 0; d < dimensions; ++d) {
        b.means(k, d) = 6.0 * uniform(rng) - 3.0;
        b.variances(k, d) = 0.2 + 2.0 * uniform(rng);
      }
    }
    emissions.push_back(b);
  }
  return augur::DensityHmm(pi, A, emissions);
}

benchmark::Counter per_observation(double observations_per_iteration) {
  return benchmark::Counter(
      observations_per_iteration,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// The online step, DensityForwardFilter::observe with log p formed after every event, over a
// stream of 100,000 events; Arg = K.
void BM_DensityOnlineStep(benchmark::State& state) {
  const augur::DensityHmm hmm = bench_model(8, static_cast<int>(state.range(0)), 3, 1);
  const augur::FeatureSequence events = augur::sample(hmm, 1, 100000, 2).front().observations;
  augur::DensityForwardFilter filter(hmm);
  for (auto _ : state) {
    filter.reset();
    double log_p = 0.0;
    for (Eigen::Index t = 0; t < events.rows(); ++t) {
      filter.add(events.row(t).data());
      log_p = filter.log_likelihood();
    }
    benchmark::DoNotOptimize(log_p);
  }
  state.counters["time_per_obs"] = per_observation(100000.0);
}
BENCHMARK(BM_DensityOnlineStep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// log p(O | λ) of 2,000 sequences of length 50 (100,000 observations); Arg = K.
void BM_DensityForwardBatch(benchmark::State& state) {
  const augur::DensityHmm hmm = bench_model(8, static_cast<int>(state.range(0)), 3, 1);
  std::vector<augur::FeatureSequence> sequences;
  for (auto& sampled : augur::sample(hmm, 2000, 50, 3)) sequences.push_back(sampled.observations);
  for (auto _ : state) benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences));
  state.counters["time_per_obs"] = per_observation(2000.0 * 50.0);
}
BENCHMARK(BM_DensityForwardBatch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
