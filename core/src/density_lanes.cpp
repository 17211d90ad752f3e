// density_lanes.cpp: the density lane kernel (see density_lanes.hpp): DensityForwardFilter's
// linear steps for kDensityLanes feature sequences at once, one sequence per SIMD lane.
#include "density_lanes.hpp"

#include "cpu_clones.hpp"

// Bit-identity with the filter forbids fusing a*b+c into one FMA: core/CMakeLists.txt builds core
// with -ffp-contract=off.

#include <algorithm>
#include <cmath>
#include <limits>

#include "density_steps.hpp"
#include "forward_step.hpp"
#include "vector_exp.hpp"

namespace augur::detail {

void DensityLaneResume::resume(DensityForwardFilter& filter, const double* alpha,
                               std::size_t stride, double alpha_min, double log_scale,
                               std::size_t length) {
  for (Eigen::Index j = 0; j < filter.alpha_.size(); ++j) {
    filter.alpha_(j) = alpha[static_cast<std::size_t>(j) * stride];
  }
  filter.alpha_min_ = alpha_min;
  filter.in_log_ = false;
  filter.impossible_ = false;
  filter.length_ = length;
  filter.log_scale_ = log_scale;
}

namespace {

constexpr double kNegativeInfinity = -std::numeric_limits<double>::infinity();
constexpr int kLanes = kDensityLanes;
constexpr int kGroups = kLanes / kBlock;  // vectors of four lanes per state
static_assert(kGroups * kBlock == kLanes, "lanes come in whole blocks");
constexpr int kExpStates = 4;  // states whose exponentials run interleaved

// The sequence a lane is running, and its part of the filter's state.
struct Lane {
  std::size_t sequence = 0;
  const double* row = nullptr;  // its next observation (a row of zeros while idle)
  std::size_t step = 0;         // observations done
  std::size_t length = 0;
  double log_scale = 0.0;  // the filter's log_scale_
  double alpha_min = 0.0;  // the filter's alpha_min_
  bool active = false;
};

// The rest of lane's sequence by the filter's own steps, from the state the lane reached
// (alpha: the lane's α̂, every kLanes-th double); what score_one() in density_algorithms.cpp
// returns for the whole sequence.
double finish_with_filter(const DensityHmm& hmm, const FeatureSequence& observations,
                          const Lane& lane, const double* alpha) {
  DensityForwardFilter filter(hmm);
  if (lane.step > 0) {
    DensityLaneResume::resume(filter, alpha, kLanes, lane.alpha_min, lane.log_scale, lane.step);
  }
  for (auto t = static_cast<Eigen::Index>(lane.step); t < observations.rows(); ++t) {
    filter.add(observations.row(t).data());
    if (filter.impossible()) return kNegativeInfinity;
  }
  return filter.log_likelihood();
}

// States j..j+kStates-1 of α̂_t before scaling, for both groups of lanes: π_j b̃_j where a lane is
// on its first step, [Σ_i α̂_{t-1}(i) a_ij] b̃_j otherwise (i ascending from 0.0); each added to
// its lanes' scale in ascending j. Several states at once give independent sums to overlap.
template <int kStates>
__attribute__((always_inline)) inline void forward_states(int j, int n, const double* a,
                                                          const double* pi, const double* alpha,
                                                          const double* emission,
                                                          const Lanes* is_first, double* fresh,
                                                          Block* scale) {
  Block sum[kStates][kGroups];
  for (int s = 0; s < kStates; ++s) {
    for (int g = 0; g < kGroups; ++g) sum[s][g] = Block{0.0, 0.0, 0.0, 0.0};
  }
  for (int i = 0; i < n; ++i) {
    Block from[kGroups];
    for (int g = 0; g < kGroups; ++g) from[g] = block_at(alpha + i * kLanes + g * kBlock);
    for (int s = 0; s < kStates; ++s) {
      const double weight = a[i * n + j + s];
      for (int g = 0; g < kGroups; ++g) sum[s][g] += from[g] * weight;
    }
  }
  for (int s = 0; s < kStates; ++s) {
    for (int g = 0; g < kGroups; ++g) {
      const int at = (j + s) * kLanes + g * kBlock;
      const Block b = block_at(emission + at);
      const Block value = is_first[g] ? pi[j + s] * b : sum[s][g] * b;
      block_at(fresh + at) = value;
      scale[g] += value;
    }
  }
}

}  // namespace

// Compiled for AVX2 and for the baseline, chosen at run time; both run the same element-wise
// arithmetic, so the results are the same bits.
AUGUR_AVX2_CLONES void density_lanes(const DensityHmm& hmm,
                                     const std::vector<FeatureSequence>& sequences,
                                     std::atomic<std::size_t>& next, double* results) {
  const DensityTables& tables = *hmm.tables();
  const int n = tables.states;
  const int components = tables.components;
  const int dimensions = tables.dimensions;
  const int cells = n * components;
  const std::size_t count = sequences.size();
  // State-major storage: lane l of state j (or component c, or feature d) at [j * kLanes + l].
  const std::size_t per_state = static_cast<std::size_t>(n) * kLanes;
  std::vector<double> storage(4 * per_state + static_cast<std::size_t>(cells) * kLanes +
                                  static_cast<std::size_t>(dimensions) * kLanes,
                              0.0);
  double* alpha = storage.data();        // α̂_{t-1}
  double* fresh = alpha + per_state;     // α̂_t
  double* log_b = fresh + per_state;     // log b_j(O_t), then log b_j − best (K > 1: max_k c_jk)
  double* emission = log_b + per_state;  // b̃_j
  double* parts = emission + per_state;  // c_jk = log w_jk + log N_jk(O_t), then e_jk; K > 1
  double* observed = parts + static_cast<std::size_t>(cells) * kLanes;  // O_t, feature-major
  const std::vector<double> idle_row(static_cast<std::size_t>(dimensions), 0.0);
  const double* a = tables.A.data();  // a_ij at [i * N + j]
  const Block zero = {0.0, 0.0, 0.0, 0.0};
  const Block infinity = zero + std::numeric_limits<double>::infinity();
  const Block minus_infinity = -infinity;

  Lane lanes[kLanes];
  double first[kLanes];  // 1 on a lane's first step (π_j b̃_j), else 0 (Σ_i α̂(i) a_ij b̃_j)
  bool left = true;      // whether `next` may still hold a sequence
  // Lane l takes the next non-empty sequence (empty ones score 0) or goes idle.
  auto take = [&](int l) {
    Lane& lane = lanes[l];
    lane = Lane{};
    lane.row = idle_row.data();
    first[l] = 1.0;
    for (int j = 0; j < n; ++j) alpha[j * kLanes + l] = 0.0;
    while (left) {
      const std::size_t s = next++;
      if (s >= count) {
        left = false;
        break;
      }
      if (sequences[s].rows() == 0) {
        results[s] = 0.0;
        continue;
      }
      lane.sequence = s;
      lane.row = sequences[s].data();
      lane.length = static_cast<std::size_t>(sequences[s].rows());
      lane.active = true;
      return;
    }
  };
  for (int l = 0; l < kLanes; ++l) take(l);

  while (true) {
    int running = 0;
    for (const Lane& lane : lanes) running += lane.active ? 1 : 0;
    if (running == 0) break;
    if (!left && running <= kDensityTailLanes) {
      for (int l = 0; l < kLanes; ++l) {
        if (!lanes[l].active) continue;
        results[lanes[l].sequence] =
            finish_with_filter(hmm, sequences[lanes[l].sequence], lanes[l], alpha + l);
      }
      break;
    }
    // O_t of every lane, feature by feature.
    for (int d = 0; d < dimensions; ++d) {
      for (int g = 0; g < kGroups; ++g) {
        const Lane* four = lanes + g * kBlock;
        block_at(observed + d * kLanes + g * kBlock) =
            Block{four[0].row[d], four[1].row[d], four[2].row[d], four[3].row[d]};
      }
    }
    // log w_jk + log N(O_t; μ_jk, σ²_jk) for every component, in the arithmetic of
    // DensityTables::log_densities(): o − μ, (o − μ)² / σ² summed over d from 0.0, then
    // log_norm − ½·sum.
    double* out = components == 1 ? log_b : parts;
    for (int c = 0; c < cells; ++c) {
      const double* mean = tables.means.data() + static_cast<std::size_t>(c) * dimensions;
      const double* precision = tables.precisions.data() + static_cast<std::size_t>(c) * dimensions;
      Block squared[kGroups];
      for (int g = 0; g < kGroups; ++g) squared[g] = zero;
      for (int d = 0; d < dimensions; ++d) {
        for (int g = 0; g < kGroups; ++g) {
          const Block difference = block_at(observed + d * kLanes + g * kBlock) - mean[d];
          squared[g] += difference * difference * precision[d];
        }
      }
      const double norm = tables.log_norm[static_cast<std::size_t>(c)];
      for (int g = 0; g < kGroups; ++g) {
        block_at(out + c * kLanes + g * kBlock) = norm - 0.5 * squared[g];
      }
    }
    // The largest log-density of each lane, b̃_j and the smallest b̃_j that the step's floor test
    // takes (from 1.0).
    Block best[kGroups];
    Block smallest_emission[kGroups];
    for (int g = 0; g < kGroups; ++g) smallest_emission[g] = zero + 1.0;
    if (components == 1) {
      // b̃_j = exp(log b_j − best), the smallest b̃_j where b_j > 0.
      for (int g = 0; g < kGroups; ++g) best[g] = block_at(log_b + g * kBlock);
      for (int j = 1; j < n; ++j) {
        for (int g = 0; g < kGroups; ++g) {
          const Block value = block_at(log_b + j * kLanes + g * kBlock);
          best[g] = best[g] < value ? value : best[g];
        }
      }
      for (int j = 0; j < n; ++j) {
        for (int g = 0; g < kGroups; ++g) block_at(log_b + j * kLanes + g * kBlock) -= best[g];
      }
      int state = 0;  // the exponentials of kExpStates states' lanes interleaved
      for (; state + kExpStates <= n; state += kExpStates) {
        exp_nonpositive_blocks<kExpStates * kGroups>(log_b + state * kLanes,
                                                     emission + state * kLanes);
      }
      for (; state < n; ++state) {
        exp_nonpositive_blocks<kGroups>(log_b + state * kLanes, emission + state * kLanes);
      }
      for (int j = 0; j < n; ++j) {
        for (int g = 0; g < kGroups; ++g) {
          const Block b = block_at(emission + j * kLanes + g * kBlock);
          const Block smaller = b < smallest_emission[g] ? b : smallest_emission[g];
          smallest_emission[g] = block_at(log_b + j * kLanes + g * kBlock) > minus_infinity
                                     ? smaller
                                     : smallest_emission[g];
        }
      }
    } else {
      // The mixture's linear step (DensityTables::mixture_emissions), no logarithm per state:
      // best = max_jk c_jk, e_jk = exp(c_jk − best), b̃_j = Σ_k e_jk from 0.0 in k order, and
      // the smallest max_k e_jk over the states with a finite c_jk. log_b holds max_k c_jk.
      for (int g = 0; g < kGroups; ++g) best[g] = minus_infinity;
      for (int j = 0; j < n; ++j) {
        for (int g = 0; g < kGroups; ++g) {
          Block top = minus_infinity;
          for (int k = 0; k < components; ++k) {
            const Block value = block_at(parts + (j * components + k) * kLanes + g * kBlock);
            top = top < value ? value : top;
          }
          block_at(log_b + j * kLanes + g * kBlock) = top;
          best[g] = best[g] < top ? top : best[g];
        }
      }
      for (int c = 0; c < cells; ++c) {
        for (int g = 0; g < kGroups; ++g) block_at(parts + c * kLanes + g * kBlock) -= best[g];
      }
      int cell = 0;  // the exponentials of kExpStates components' lanes interleaved
      for (; cell + kExpStates <= cells; cell += kExpStates) {
        exp_nonpositive_blocks<kExpStates * kGroups>(parts + cell * kLanes, parts + cell * kLanes);
      }
      for (; cell < cells; ++cell) {
        exp_nonpositive_blocks<kGroups>(parts + cell * kLanes, parts + cell * kLanes);
      }
      for (int j = 0; j < n; ++j) {
        for (int g = 0; g < kGroups; ++g) {
          Block sum = zero;
          Block peak = zero;
          for (int k = 0; k < components; ++k) {
            const Block term = block_at(parts + (j * components + k) * kLanes + g * kBlock);
            sum += term;
            peak = peak < term ? term : peak;
          }
          block_at(emission + j * kLanes + g * kBlock) = sum;
          const Block smaller = peak < smallest_emission[g] ? peak : smallest_emission[g];
          smallest_emission[g] = block_at(log_b + j * kLanes + g * kBlock) > minus_infinity
                                     ? smaller
                                     : smallest_emission[g];
        }
      }
    }
    // α̂_t(j) before scaling: π_j b̃_j on a first step, [Σ_i α̂_{t-1}(i) a_ij] b̃_j (i ascending
    // from 0.0) otherwise; and the scale c_t = Σ_j of them, j ascending from 0.0.
    Block scale[kGroups];
    Lanes is_first[kGroups];
    for (int g = 0; g < kGroups; ++g) {
      scale[g] = zero;
      is_first[g] = block_at(first + g * kBlock) > zero;
    }
    int j = 0;
    for (; j + 3 < n; j += 4) {
      forward_states<4>(j, n, a, tables.pi.data(), alpha, emission, is_first, fresh, scale);
    }
    for (; j + 1 < n; j += 2) {
      forward_states<2>(j, n, a, tables.pi.data(), alpha, emission, is_first, fresh, scale);
    }
    for (; j < n; ++j) {
      forward_states<1>(j, n, a, tables.pi.data(), alpha, emission, is_first, fresh, scale);
    }
    // α̂_t = α_t / c_t and its smallest positive entry (normalize() in forward_step.hpp).
    Block inverse[kGroups];
    Block smallest[kGroups];
    for (int g = 0; g < kGroups; ++g) {
      inverse[g] = 1.0 / scale[g];
      smallest[g] = infinity;
    }
    for (int j = 0; j < n; ++j) {
      for (int g = 0; g < kGroups; ++g) {
        double* value = fresh + j * kLanes + g * kBlock;
        block_at(value) *= inverse[g];
        const Block positive = block_at(value) > zero ? block_at(value) : infinity;
        smallest[g] = positive < smallest[g] ? positive : smallest[g];
      }
    }
    // Lane by lane, what the filter decides after the same numbers.
    bool done[kLanes] = {};
    for (int l = 0; l < kLanes; ++l) {
      Lane& lane = lanes[l];
      if (!lane.active) continue;
      const int g = l / kBlock;
      const int k = l % kBlock;
      const double lane_best = best[g][k];
      double result = kNegativeInfinity;
      if (lane_best == kNegativeInfinity) {  // every density is 0: impossible
        done[l] = true;
      } else {
        const double lowest = smallest_emission[g][k];
        const bool linear = lane.step == 0
                                ? tables.pi_min * lowest >= kSafeDensityProduct
                                : lane.alpha_min * tables.a_min * lowest >= kSafeDensityProduct;
        const double lane_scale = scale[g][k];
        if (!linear) {  // a log-space step: the filter takes over from α̂_{t-1}
          result = finish_with_filter(hmm, sequences[lane.sequence], lane, alpha + l);
          done[l] = true;
        } else if (lane_scale == 0.0) {
          done[l] = true;
        } else {
          lane.log_scale += lane_best + std::log(lane_scale);
          lane.alpha_min = smallest[g][k];
          lane.row += dimensions;
          first[l] = 0.0;
          if (++lane.step == lane.length) {
            result = lane.log_scale;
            done[l] = true;
          }
        }
      }
      if (done[l]) results[lane.sequence] = result;
    }
    std::swap(alpha, fresh);
    for (int l = 0; l < kLanes; ++l) {
      if (done[l]) take(l);
    }
  }
}

}  // namespace augur::detail
