// density_bench.cpp: Google Benchmark cases for density HMMs (diagonal Gaussian emissions): the
// online step, batch scoring in lanes (log_likelihoods) and, for comparison in the same run, the
// online step as it was before it was made faster, batch scoring by the filter one sequence at a
// time and the discrete HMM's online step and batch kernel of the same N. Every case reports
// `time_per_obs` like core_bench.
//
// The model: N = 8 states, D = 3 features, K = 1, 2 or 4 components, means uniform in [-3, 3),
// variances uniform in [0.2, 2.2), π and A rows uniform in [0.05, 1.05) normalised; observations
// sampled from it (seeded). The discrete cases: augur::random_hmm(8, 16, 1), as in core_bench.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/density_algorithms.hpp"
#include "augur/core/density_hmm.hpp"
#include "augur/core/forward_filter.hpp"
#include "density_filter_reference.hpp"  // tests/core: the step before it was made faster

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
BENCHMARK(BM_DensityOnlineStep)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

// The same stream through the step as it was before it was made faster (frozen, with the same
// operations, in tests/core/density_filter_reference.hpp; for K > 1 its log-sum-exp step, the one
// before the mixture step), built for AVX2 and the baseline like the filter: the speed-up
// measured in the same run.
__attribute__((target_clones("avx2", "default"), flatten)) void frozen_add(
    augur::test::ReferenceDensityFilter& filter, const double* observation) {
  filter.add(observation);
}

void BM_DensityOnlineStepFrozen(benchmark::State& state) {
  const augur::DensityHmm hmm = bench_model(8, static_cast<int>(state.range(0)), 3, 1);
  const augur::FeatureSequence events = augur::sample(hmm, 1, 100000, 2).front().observations;
  for (auto _ : state) {
    augur::test::ReferenceDensityFilter filter(hmm, augur::test::MixtureStep::kLogSumExp);
    double log_p = 0.0;
    for (Eigen::Index t = 0; t < events.rows(); ++t) {
      frozen_add(filter, events.row(t).data());
      log_p = filter.log_likelihood();
    }
    benchmark::DoNotOptimize(log_p);
  }
  state.counters["time_per_obs"] = per_observation(100000.0);
}
BENCHMARK(BM_DensityOnlineStepFrozen)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

std::vector<augur::FeatureSequence> bench_sequences(const augur::DensityHmm& hmm, int count,
                                                    int length) {
  std::vector<augur::FeatureSequence> sequences;
  for (auto& sampled : augur::sample(hmm, count, length, 3)) {
    sequences.push_back(sampled.observations);
  }
  return sequences;
}

// log p(O | λ) of 2,000 sequences of length 50 (100,000 observations) by log_likelihoods, the lane
// kernel (eight sequences per vector); Arg = K.
void BM_DensityForwardBatch(benchmark::State& state) {
  const augur::DensityHmm hmm = bench_model(8, static_cast<int>(state.range(0)), 3, 1);
  const std::vector<augur::FeatureSequence> sequences = bench_sequences(hmm, 2000, 50);
  for (auto _ : state) benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences));
  state.counters["time_per_obs"] = per_observation(2000.0 * 50.0);
}
BENCHMARK(BM_DensityForwardBatch)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

// The same batch of 2,000 sequences, but lengths drawn from 1..99 (mean 50): lanes of different
// lengths, each taking the next sequence as its own ends; K = 1.
void BM_DensityForwardBatchMixedLengths(benchmark::State& state) {
  const augur::DensityHmm hmm = bench_model(8, 1, 3, 1);
  const std::vector<augur::FeatureSequence> full = bench_sequences(hmm, 2000, 99);
  std::mt19937_64 rng(4);
  std::vector<augur::FeatureSequence> sequences;
  double observations = 0.0;
  for (const augur::FeatureSequence& x : full) {
    const auto length = static_cast<Eigen::Index>(1 + rng() % 99);
    sequences.push_back(x.topRows(length));
    observations += static_cast<double>(length);
  }
  for (auto _ : state) benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences));
  state.counters["time_per_obs"] = per_observation(observations);
}
BENCHMARK(BM_DensityForwardBatchMixedLengths)->Unit(benchmark::kMillisecond);

// The batch of BM_DensityForwardBatch scored as batch scoring did before the lanes: the filter's
// steps one sequence at a time (DensityForwardFilter::add, log p read at the end); Arg = K.
void BM_DensityScalarBatch(benchmark::State& state) {
  const augur::DensityHmm hmm = bench_model(8, static_cast<int>(state.range(0)), 3, 1);
  const std::vector<augur::FeatureSequence> sequences = bench_sequences(hmm, 2000, 50);
  std::vector<double> results(sequences.size());
  for (auto _ : state) {
    for (std::size_t s = 0; s < sequences.size(); ++s) {
      augur::DensityForwardFilter filter(hmm);
      for (Eigen::Index t = 0; t < sequences[s].rows(); ++t) filter.add(sequences[s].row(t).data());
      results[s] = filter.log_likelihood();
    }
    benchmark::DoNotOptimize(results.data());
  }
  state.counters["time_per_obs"] = per_observation(2000.0 * 50.0);
}
BENCHMARK(BM_DensityScalarBatch)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

// The discrete HMM of the same N (M = 16 symbols), for ratios measured in the same run: the online
// step (ForwardFilter::observe over 100,000 events, core_bench's BM_OnlineStep) and batch scoring
// of 2,000 sequences of 50 (its lane kernel, core_bench's BM_ForwardBatch).
augur::Hmm discrete_model() {
  return augur::random_hmm(8, 16, 1);
}

std::vector<augur::Sequence> discrete_sequences(const augur::Hmm& hmm, int count, int length) {
  std::vector<augur::Sequence> sequences;
  for (augur::SampledSequence& sampled : augur::sample(hmm, count, length, 3)) {
    sequences.push_back(std::move(sampled.symbols));
  }
  return sequences;
}

void BM_DiscreteOnlineStep(benchmark::State& state) {
  const augur::Hmm hmm = discrete_model();
  const augur::Sequence events = discrete_sequences(hmm, 1, 100000).front();
  augur::ForwardFilter filter(hmm);
  for (auto _ : state) {
    filter.reset();
    double log_p = 0.0;
    for (int symbol : events) log_p = filter.observe(symbol);
    benchmark::DoNotOptimize(log_p);
  }
  state.counters["time_per_obs"] = per_observation(100000.0);
}
BENCHMARK(BM_DiscreteOnlineStep)->Unit(benchmark::kMillisecond);

void BM_DiscreteForwardBatch(benchmark::State& state) {
  const augur::Hmm hmm = discrete_model();
  const std::vector<augur::Sequence> sequences = discrete_sequences(hmm, 2000, 50);
  for (auto _ : state) benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences));
  state.counters["time_per_obs"] = per_observation(2000.0 * 50.0);
}
BENCHMARK(BM_DiscreteForwardBatch)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
