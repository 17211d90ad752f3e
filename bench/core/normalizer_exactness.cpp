// normalizer_exactness.cpp: how often compute_normalizer stays inexact (budget spent) on random
// models.
//
// For every N in 4..12 (step 2) and M in {8, 12, 16}, `--models K` random HMMs (augur::random_hmm,
// seeds 1..K), the normaliser for t = 1..30 with the default options. Prints one row per (N, M):
// the fraction of the K·30 lengths left inexact, the number of models with any inexact length,
// the largest gap log_upper − log_lower, and the CPU seconds spent.
//
// Usage: augur_normalizer_exactness [--models K] [--length T]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "augur/core/baum_welch.hpp"
#include "augur/core/normalizer.hpp"

int main(int argc, char** argv) {
  int models = 3;
  std::size_t length = 30;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--models") models = std::max(1, std::atoi(argv[i + 1]));
    if (flag == "--length") length = static_cast<std::size_t>(std::max(1, std::atoi(argv[i + 1])));
  }
  std::printf(
      "| N | M | inexact lengths | models with an inexact length | largest gap (log) | CPU s |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (int n = 4; n <= 12; n += 2) {
    for (int m : {8, 12, 16}) {
      int inexact = 0, inexact_models = 0;
      double largest_gap = 0.0;
      const std::clock_t start = std::clock();
      for (int seed = 1; seed <= models; ++seed) {
        const augur::Hmm hmm = augur::random_hmm(n, m, static_cast<std::uint64_t>(seed));
        bool any = false;
        for (const augur::NormalizerBound& bound : augur::compute_normalizer(hmm, length)) {
          if (bound.exact) continue;
          ++inexact;
          any = true;
          largest_gap = std::max(largest_gap, bound.log_upper - bound.log_lower);
        }
        inexact_models += any ? 1 : 0;
      }
      const double seconds = static_cast<double>(std::clock() - start) / CLOCKS_PER_SEC;
      std::printf("| %d | %d | %d/%zu (%.1f%%) | %d/%d | %.3g | %.1f |\n", n, m, inexact,
                  models * length, 100.0 * inexact / static_cast<double>(models * length),
                  inexact_models, models, largest_gap, seconds);
      std::fflush(stdout);
    }
  }
  return 0;
}
