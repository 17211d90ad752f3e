// compare_ghmm.cpp: runs the same forward and Baum-Welch work through Augur and GHMM, side by side.
//
// Prints exactly
//   forward_ns_per_obs augur=X ghmm=Y ratio=Z
//   baum_welch_ns_per_obs_iter augur=X ghmm=Y ratio=Z
// (ratio = augur / ghmm; each time is the process CPU time of the best of --repeats runs) and exits 1 when the two libraries
// disagree: per-sequence log P(O | λ) beyond 1e-9 relative, or the total log-likelihood after
// the Baum-Welch iterations beyond 1e-8 relative. Usage: see bench/compare-ghmm.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <time.h>
#include <vector>

#include "augur/core/algorithms.hpp"
#include "augur/core/baum_welch.hpp"
#include "sampled_symbols.hpp"

extern "C" {
#include <ghmm/ghmm.h>
#include <ghmm/foba.h>
#include <ghmm/model.h>
#include <ghmm/reestimate.h>
#include <ghmm/sequence.h>
}

namespace {

struct Settings {
  int states = 8;
  int symbols = 16;
  int forward_sequences = 10000;
  int bw_sequences = 1000;
  int length = 50;
  int iterations = 20;
  int repeats = 3;
  std::uint64_t seed = 1;
};

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr,
               "augur_compare_ghmm: %s\n"
               "usage: augur_compare_ghmm [--states N] [--symbols M] [--sequences K]\n"
               "       [--bw-sequences K] [--length T] [--iterations n] [--repeats R] [--seed S]\n",
               message.c_str());
  std::exit(2);
}

Settings parse(int argc, char** argv) {
  Settings settings;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage_error("missing value after " + flag);
    const long value = std::strtol(argv[++i], nullptr, 10);
    if (value < 1) usage_error(flag + " must be a positive integer");
    const int v = static_cast<int>(value);
    if (flag == "--states") settings.states = v;
    else if (flag == "--symbols") settings.symbols = v;
    else if (flag == "--sequences") settings.forward_sequences = v;
    else if (flag == "--bw-sequences") settings.bw_sequences = v;
    else if (flag == "--length") settings.length = v;
    else if (flag == "--iterations") settings.iterations = v;
    else if (flag == "--repeats") settings.repeats = v;
    else if (flag == "--seed") settings.seed = static_cast<std::uint64_t>(value);
    else usage_error("unknown option " + flag);
  }
  return settings;
}

/// The same λ as a GHMM discrete model: every transition present (a dense A), no silent states.
ghmm_dmodel* to_ghmm(const augur::Hmm& hmm) {
  const int n = hmm.num_states();
  const int m = hmm.num_symbols();
  std::vector<int> degree(static_cast<std::size_t>(n), n);
  ghmm_dmodel* model = ghmm_dmodel_calloc(m, n, GHMM_kDiscreteHMM, degree.data(), degree.data());
  if (model == nullptr) {
    std::fprintf(stderr, "augur_compare_ghmm: ghmm_dmodel_calloc failed\n");
    std::exit(1);
  }
  model->prior = -1.0;
  for (int i = 0; i < n; ++i) {
    ghmm_dstate& state = model->s[i];
    state.pi = hmm.pi()(i);
    state.fix = 0;
    for (int k = 0; k < m; ++k) state.b[k] = hmm.B()(i, k);
    state.out_states = n;
    state.in_states = n;
    for (int j = 0; j < n; ++j) {
      state.out_id[j] = j;
      state.out_a[j] = hmm.A()(i, j);
      state.in_id[j] = j;
      state.in_a[j] = hmm.A()(j, i);
    }
  }
  return model;
}

/// The sequences as a GHMM sequence set (weights 1); freed by ghmm_dseq_free.
ghmm_dseq* to_ghmm(const std::vector<augur::Sequence>& sequences) {
  ghmm_dseq* set = ghmm_dseq_calloc(static_cast<long>(sequences.size()));
  set->total_w = 0.0;
  for (std::size_t i = 0; i < sequences.size(); ++i) {
    const std::size_t length = sequences[i].size();
    set->seq[i] = static_cast<int*>(std::malloc(std::max<std::size_t>(length, 1) * sizeof(int)));
    std::memcpy(set->seq[i], sequences[i].data(), length * sizeof(int));
    set->seq_len[i] = static_cast<int>(length);
    set->seq_w[i] = 1.0;
    set->total_w += 1.0;
  }
  return set;
}

/// CPU time of this process in nanoseconds. Both libraries run on one thread here, so CPU time
/// equals wall time on an idle machine and stays honest on a shared one.
double cpu_time_ns() {
  timespec now{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) * 1e9 + static_cast<double>(now.tv_nsec);
}

/// Best CPU time of `repeats` runs of `work`, in nanoseconds.
double best_time_ns(int repeats, const std::function<void()>& work) {
  double best = 0.0;
  for (int r = 0; r < repeats; ++r) {
    const double start = cpu_time_ns();
    work();
    const double ns = cpu_time_ns() - start;
    if (r == 0 || ns < best) best = ns;
  }
  return best;
}

bool close(double x, double y, double relative) {
  if (std::isinf(x) || std::isinf(y)) return x == y;
  return std::abs(x - y) <= relative * std::max(std::abs(x), std::abs(y));
}

using augur::bench::sample_symbols;

}  // namespace

int main(int argc, char** argv) {
  const Settings settings = parse(argc, argv);
  const augur::Hmm truth = augur::random_hmm(settings.states, settings.symbols, settings.seed);
  bool agree = true;

  // Forward: log P(O | λ) of every sequence (Rabiner 1989, eqs. 19-21 with scaling).
  const std::vector<augur::Sequence> forward_data =
      sample_symbols(truth, settings.forward_sequences, settings.length, settings.seed + 1);
  ghmm_dmodel* ghmm_truth = to_ghmm(truth);
  std::vector<double> augur_logp;
  std::vector<double> ghmm_logp(forward_data.size());
  const double augur_forward_ns = best_time_ns(settings.repeats, [&] {
    augur_logp = augur::log_likelihoods(truth, forward_data);
  });
  const double ghmm_forward_ns = best_time_ns(settings.repeats, [&] {
    for (std::size_t i = 0; i < forward_data.size(); ++i) {
      if (ghmm_dmodel_logp(ghmm_truth, forward_data[i].data(),
                           static_cast<int>(forward_data[i].size()), &ghmm_logp[i]) != 0) {
        ghmm_logp[i] = -INFINITY;  // GHMM's way of saying the sequence is impossible
      }
    }
  });
  for (std::size_t i = 0; i < forward_data.size(); ++i) {
    if (!close(augur_logp[i], ghmm_logp[i], 1e-9)) {
      if (agree) {
        std::fprintf(stderr, "forward mismatch: sequence %zu augur=%.17g ghmm=%.17g\n", i,
                     augur_logp[i], ghmm_logp[i]);
      }
      agree = false;
    }
  }
  const double forward_observations = double(settings.forward_sequences) * settings.length;

  // Baum-Welch: exactly `iterations` re-estimations from the same initial model.
  const augur::Hmm initial =
      augur::random_hmm(settings.states, settings.symbols, settings.seed + 1000);
  const std::vector<augur::Sequence> bw_data =
      sample_symbols(truth, settings.bw_sequences, settings.length, settings.seed + 2);
  augur::BaumWelchOptions options;
  options.max_iterations = settings.iterations;
  options.tolerance = 0.0;
  double augur_final = 0.0;
  const double augur_bw_ns = best_time_ns(settings.repeats, [&] {
    augur_final = augur::baum_welch(initial, bw_data, options).loglik_history.back();
  });
  ghmm_dseq* ghmm_bw_data = to_ghmm(bw_data);
  double ghmm_final = 0.0;
  double ghmm_bw_ns = 0.0;
  for (int r = 0; r < settings.repeats; ++r) {
    ghmm_dmodel* model = to_ghmm(initial);
    const double ns = best_time_ns(1, [&] {
      for (int n = 0; n < settings.iterations; ++n) {
        ghmm_dmodel_baum_welch_nstep(model, ghmm_bw_data, 1, 0.0);
      }
    });
    if (r == 0 || ns < ghmm_bw_ns) ghmm_bw_ns = ns;
    ghmm_final = 0.0;
    for (const augur::Sequence& sequence : bw_data) {
      double logp = 0.0;
      ghmm_dmodel_logp(model, sequence.data(), static_cast<int>(sequence.size()), &logp);
      ghmm_final += logp;
    }
    ghmm_dmodel_free(&model);
  }
  if (!close(augur_final, ghmm_final, 1e-8)) {
    std::fprintf(stderr, "baum-welch mismatch: total log-likelihood after %d iterations augur=%.17g ghmm=%.17g\n",
                 settings.iterations, augur_final, ghmm_final);
    agree = false;
  }
  const double bw_work = double(settings.bw_sequences) * settings.length * settings.iterations;

  const double augur_f = augur_forward_ns / forward_observations;
  const double ghmm_f = ghmm_forward_ns / forward_observations;
  const double augur_b = augur_bw_ns / bw_work;
  const double ghmm_b = ghmm_bw_ns / bw_work;
  std::printf("forward_ns_per_obs augur=%.3f ghmm=%.3f ratio=%.3f\n", augur_f, ghmm_f, augur_f / ghmm_f);
  std::printf("baum_welch_ns_per_obs_iter augur=%.3f ghmm=%.3f ratio=%.3f\n", augur_b, ghmm_b,
              augur_b / ghmm_b);
  ghmm_dseq_free(&ghmm_bw_data);
  ghmm_dmodel_free(&ghmm_truth);
  if (!agree) {
    std::fprintf(stderr, "augur_compare_ghmm: Augur and GHMM disagree\n");
    return 1;
  }
  return 0;
}
