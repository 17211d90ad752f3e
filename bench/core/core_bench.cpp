// core_bench.cpp: Google Benchmark cases for forward scoring, Baum-Welch and the normaliser.
//
// Every case reports `time_per_obs` (a counter, printed in seconds with an SI prefix, e.g.
// "5.6ns"): wall time divided by the observations processed (× iterations for Baum-Welch).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "augur/core/forward_filter.hpp"
#include "augur/core/normalizer.hpp"
#include "augur/core/thread_pool.hpp"
#include "forward_lanes.hpp"  // core/src (private): the lane kernels' builds
#include "posterior_lanes.hpp"
#include "sampled_symbols.hpp"

namespace {

constexpr int kStates = 8;
constexpr int kSymbols = 16;

using augur::bench::sample_symbols;

/// Seconds per unit, shown per observation: rate × invert, scaled by the work of one iteration.
benchmark::Counter per_observation(double observations_per_iteration) {
  return benchmark::Counter(
      observations_per_iteration,
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// log P(O | λ) of 10,000 sequences of length 50, N = 8, M = 16 (batch: interleaved lanes).
void BM_ForwardBatch(benchmark::State& state) {
  const augur::Hmm hmm = augur::random_hmm(kStates, kSymbols, 1);
  const std::vector<augur::Sequence> sequences = sample_symbols(hmm, 10000, 50, 2);
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences));
  }
  state.counters["time_per_obs"] = per_observation(10000.0 * 50.0);
}
BENCHMARK(BM_ForwardBatch)->Unit(benchmark::kMillisecond);

// The online step: ForwardFilter::observe, one event at a time (log P formed after every event),
// N = 8, M = 16, over a stream of 1,000,000 events.
// ForwardFilter::observe over `count` events sampled from `hmm`, log P formed after every one.
void time_online_steps(benchmark::State& state, const augur::Hmm& hmm, int count) {
  const augur::Sequence events = sample_symbols(hmm, 1, count, 3).front();
  augur::ForwardFilter filter(hmm);
  for (auto _ : state) {
    filter.reset();
    double log_p = 0.0;
    for (int symbol : events) log_p = filter.observe(symbol);
    benchmark::DoNotOptimize(log_p);
  }
  state.counters["time_per_obs"] = per_observation(count);
}

void BM_OnlineStep(benchmark::State& state) {
  time_online_steps(state, augur::random_hmm(kStates, kSymbols, 1), 1000000);
}
BENCHMARK(BM_OnlineStep)->Unit(benchmark::kMillisecond);

// The online step with the next-symbol prediction after every event, N = 8, M = 16, 100,000
// events: Arg 0 forms no prediction, 1 the whole one as a new vector (predict_next_symbol()),
// 2 the whole one into a buffer, 3 one entry (predict_symbol, as the spotter's P(stop)).
void BM_OnlineStepWithPrediction(benchmark::State& state) {
  const augur::Hmm hmm = augur::random_hmm(kStates, kSymbols, 1);
  const augur::Sequence events = sample_symbols(hmm, 1, 100000, 3).front();
  augur::ForwardFilter filter(hmm);
  std::vector<double> buffer(kSymbols);
  for (auto _ : state) {
    filter.reset();
    double sum = 0.0;
    for (int symbol : events) {
      filter.add(symbol);
      if (state.range(0) == 1) sum += filter.predict_next_symbol()(0);
      if (state.range(0) == 2) {
        filter.predict_next_symbol(buffer.data());
        sum += buffer[0];
      }
      if (state.range(0) == 3) sum += filter.predict_symbol(0);
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["time_per_obs"] = per_observation(100000);
}
BENCHMARK(BM_OnlineStepWithPrediction)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

// The log-space cliff: BM_OnlineStep's model with one transition, a_01, set to 1e-300 (its mass
// moved to a_00). The linear steps' floor comes from the global minima (1e-280 / (min a · min b)),
// so every step of every sequence now runs in log space, although one transition of one state
// is all that changed: what per-row floors (or at least a warning) would save.
augur::Hmm log_space_model() {
  const augur::Hmm base = augur::random_hmm(kStates, kSymbols, 1);
  Eigen::MatrixXd A = base.A();
  A(0, 0) += A(0, 1) - 1e-300;
  A(0, 1) = 1e-300;
  return augur::Hmm(base.pi(), A, base.B());
}

void BM_OnlineStepLogSpace(benchmark::State& state) {
  time_online_steps(state, log_space_model(), 100000);
}
BENCHMARK(BM_OnlineStepLogSpace)->Unit(benchmark::kMillisecond);

// The same model's batch scoring (BM_ForwardBatch's shape, 2,000 sequences of 50): every lane is
// flagged and rescored in log space.
void BM_ForwardBatchLogSpace(benchmark::State& state) {
  const augur::Hmm hmm = log_space_model();
  const std::vector<augur::Sequence> sequences = sample_symbols(hmm, 2000, 50, 2);
  for (auto _ : state) benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences));
  state.counters["time_per_obs"] = per_observation(2000.0 * 50.0);
}
BENCHMARK(BM_ForwardBatchLogSpace)->Unit(benchmark::kMillisecond);

// Batch scoring on 1 and 2 worker threads (the argument), N = 8, M = 16, 10,000 × 50. Timed in
// wall time: the point is how much sooner the answer comes.
void BM_ForwardBatchThreads(benchmark::State& state) {
  const augur::Hmm hmm = augur::random_hmm(kStates, kSymbols, 1);
  const std::vector<augur::Sequence> sequences = sample_symbols(hmm, 10000, 50, 2);
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences, threads));
  }
  state.counters["time_per_obs"] = per_observation(10000.0 * 50.0);
}
BENCHMARK(BM_ForwardBatchThreads)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The same on a ThreadPool of T threads made once, outside the timed loop.
void BM_ForwardBatchPool(benchmark::State& state) {
  const augur::Hmm hmm = augur::random_hmm(kStates, kSymbols, 1);
  const std::vector<augur::Sequence> sequences = sample_symbols(hmm, 10000, 50, 2);
  augur::ThreadPool pool(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences, pool));
  state.counters["time_per_obs"] = per_observation(10000.0 * 50.0);
}
BENCHMARK(BM_ForwardBatchPool)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The large case: N = 32, M = 64, batch forward over 2,000 sequences of length 50.
void BM_ForwardBatchLarge(benchmark::State& state) {
  const augur::Hmm hmm = augur::random_hmm(32, 64, 1);
  const std::vector<augur::Sequence> sequences = sample_symbols(hmm, 2000, 50, 2);
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::log_likelihoods(hmm, sequences));
  }
  state.counters["time_per_obs"] = per_observation(2000.0 * 50.0);
}
BENCHMARK(BM_ForwardBatchLarge)->Unit(benchmark::kMillisecond);

// The lane kernel alone, each instruction-set build (Arg: 0 baseline, 1 AVX2, 2 AVX-512; a build
// this CPU cannot run is skipped): BM_ForwardBatch's 10,000 sequences of 50, in blocks of 16.
void BM_ForwardLanesKernel(benchmark::State& state) {
  const auto build = static_cast<augur::detail::LaneBuild>(state.range(0));
  if (!augur::detail::cpu_runs(build)) {
    state.SkipWithError("this CPU lacks the build's instruction set");
    return;
  }
  const augur::detail::LaneKernel kernel = augur::detail::forward_lanes_build(build);
  const augur::Hmm hmm = augur::random_hmm(kStates, kSymbols, 1);
  const std::vector<augur::Sequence> sequences = sample_symbols(hmm, 10000, 50, 2);
  constexpr int kLanes = augur::detail::kForwardLanes;
  std::vector<double> results(sequences.size());
  for (auto _ : state) {
    for (std::size_t start = 0; start < sequences.size(); start += kLanes) {
      augur::detail::SymbolSpan lanes[kLanes];
      bool out_of_range[kLanes];
      const int used = static_cast<int>(std::min<std::size_t>(kLanes, sequences.size() - start));
      for (int l = 0; l < used; ++l) {
        lanes[l] = {sequences[start + l].data(), sequences[start + l].size()};
      }
      kernel(*hmm.tables(), lanes, used, results.data() + start, out_of_range);
    }
    benchmark::DoNotOptimize(results.data());
  }
  state.counters["time_per_obs"] = per_observation(10000.0 * 50.0);
}
BENCHMARK(BM_ForwardLanesKernel)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Baum-Welch's lane E-step alone, each instruction-set build (Arg as BM_ForwardLanesKernel):
// BM_BaumWelch20's 1,000 sequences of 50 under its initial model, in blocks of 16, the counts
// left in the kernel's layout; time_per_obs is per observation of one E-step.
void BM_PosteriorLanesKernel(benchmark::State& state) {
  const auto build = static_cast<augur::detail::LaneBuild>(state.range(0));
  if (!augur::detail::cpu_runs(build)) {
    state.SkipWithError("this CPU lacks the build's instruction set");
    return;
  }
  const augur::detail::PosteriorLaneKernel kernel = augur::detail::posterior_lanes_build(build);
  const augur::Hmm truth = augur::random_hmm(kStates, kSymbols, 1);
  const augur::Hmm initial = augur::random_hmm(kStates, kSymbols, 4);
  const std::vector<augur::Sequence> sequences = sample_symbols(truth, 1000, 50, 5);
  constexpr int kLanes = augur::detail::kForwardLanes;
  const double weights[kLanes] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  augur::detail::LaneWork work;
  augur::detail::LaneCounts counts;
  for (auto _ : state) {
    for (std::size_t start = 0; start < sequences.size(); start += kLanes) {
      augur::detail::SymbolSpan lanes[kLanes];
      const int used = static_cast<int>(std::min<std::size_t>(kLanes, sequences.size() - start));
      for (int l = 0; l < used; ++l) {
        lanes[l] = {sequences[start + l].data(), sequences[start + l].size()};
      }
      kernel(*initial.tables(), lanes, used, weights, work, counts);
      benchmark::DoNotOptimize(counts.A_numerator.data());
    }
  }
  state.counters["time_per_obs"] = per_observation(1000.0 * 50.0);
}
BENCHMARK(BM_PosteriorLanesKernel)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// log P(O | λ) of one sequence of length 1,000,000 (latency-bound: one step depends on the last).
void BM_ForwardLongSequence(benchmark::State& state) {
  const augur::Hmm hmm = augur::random_hmm(kStates, kSymbols, 1);
  const augur::Sequence sequence = sample_symbols(hmm, 1, 1000000, 3).front();
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::log_likelihood(hmm, sequence));
  }
  state.counters["time_per_obs"] = per_observation(1e6);
}
BENCHMARK(BM_ForwardLongSequence)->Unit(benchmark::kMillisecond);

// Exactly 20 Baum-Welch iterations over 1,000 sequences of length 50, N = 8, M = 16.
void BM_BaumWelch20(benchmark::State& state) {
  const augur::Hmm truth = augur::random_hmm(kStates, kSymbols, 1);
  const augur::Hmm initial = augur::random_hmm(kStates, kSymbols, 4);
  const std::vector<augur::Sequence> sequences = sample_symbols(truth, 1000, 50, 5);
  augur::BaumWelchOptions options;
  options.max_iterations = 20;
  options.tolerance = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::baum_welch(initial, sequences, options));
  }
  state.counters["time_per_obs_iter"] = per_observation(1000.0 * 50.0 * 20.0);
}
BENCHMARK(BM_BaumWelch20)->Unit(benchmark::kMillisecond);

// 5 Baum-Welch iterations, 1,000 sequences of length 50, on 1 and 2 threads (wall time).
void BM_BaumWelchThreads(benchmark::State& state) {
  const augur::Hmm truth = augur::random_hmm(kStates, kSymbols, 1);
  const augur::Hmm initial = augur::random_hmm(kStates, kSymbols, 4);
  const std::vector<augur::Sequence> sequences = sample_symbols(truth, 1000, 50, 5);
  augur::BaumWelchOptions options;
  options.max_iterations = 5;
  options.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::baum_welch(initial, sequences, options));
  }
  state.counters["time_per_obs_iter"] = per_observation(1000.0 * 50.0 * 5.0);
}
BENCHMARK(BM_BaumWelchThreads)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The same on a ThreadPool of T threads made once, outside the timed loop (no thread started per
// E-step).
void BM_BaumWelchPool(benchmark::State& state) {
  const augur::Hmm truth = augur::random_hmm(kStates, kSymbols, 1);
  const augur::Hmm initial = augur::random_hmm(kStates, kSymbols, 4);
  const std::vector<augur::Sequence> sequences = sample_symbols(truth, 1000, 50, 5);
  augur::ThreadPool pool(static_cast<int>(state.range(0)));
  augur::BaumWelchOptions options;
  options.max_iterations = 5;
  options.pool = &pool;
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::baum_welch(initial, sequences, options));
  }
  state.counters["time_per_obs_iter"] = per_observation(1000.0 * 50.0 * 5.0);
}
BENCHMARK(BM_BaumWelchPool)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// The large case: 5 Baum-Welch iterations, N = 32, M = 64, 500 sequences of length 50.
void BM_BaumWelchLarge(benchmark::State& state) {
  const augur::Hmm truth = augur::random_hmm(32, 64, 1);
  const augur::Hmm initial = augur::random_hmm(32, 64, 4);
  const std::vector<augur::Sequence> sequences = sample_symbols(truth, 500, 50, 5);
  augur::BaumWelchOptions options;
  options.max_iterations = 5;
  for (auto _ : state) {
    benchmark::DoNotOptimize(augur::baum_welch(initial, sequences, options));
  }
  state.counters["time_per_obs_iter"] = per_observation(500.0 * 50.0 * 5.0);
}
BENCHMARK(BM_BaumWelchLarge)->Unit(benchmark::kMillisecond);

// The normaliser for t = 1..30 of a 6-state, 16-symbol random model (the argument is its seed:
// seed 1 is easy, seeds 2 and 3 spend the node budget at some lengths). `exact` is the fraction
// of the 30 lengths proved exact; time_per_obs is per length t.
void BM_Normalizer(benchmark::State& state) {
  const augur::Hmm hmm = augur::random_hmm(6, kSymbols, static_cast<std::uint64_t>(state.range(0)));
  double exact = 0.0;
  for (auto _ : state) {
    const std::vector<augur::NormalizerBound> bounds = augur::compute_normalizer(hmm, 30);
    exact = 0.0;
    for (const augur::NormalizerBound& bound : bounds) exact += bound.exact ? 1.0 : 0.0;
    benchmark::DoNotOptimize(bounds.data());
  }
  state.counters["time_per_obs"] = per_observation(30.0);
  state.counters["exact"] = exact / 30.0;
}
BENCHMARK(BM_Normalizer)->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
