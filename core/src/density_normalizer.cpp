// density_normalizer.cpp: certified bounds on max_O p(O_1..t | λ) of a DensityHmm, t = 1..T: box
// surrogates searched by the discrete branch-and-bound above, real sequences improved by EM below.
//
// docs/density-normalizer.md states and proves what follows.
//
// Upper bound. Partition R^D into closed boxes C_1..C_M that cover it. For every state j and box
// m let E_j(m) = Σ_k w_jk sup_{o∈C_m} N(o; μ_jk, σ²_jk) ≥ sup_{o∈C_m} b_j(o); the sup of a
// diagonal Gaussian over a box is at its mean clamped into the box. Any O has each o_s in some
// box m_s, and p(O) is a sum of products of non-negative factors, each b_j(o_s) ≤ E_j(m_s); so
// p(O) ≤ V(m_1..m_t), the value of the weighted HMM (π, A, E) on that box sequence, and
// max_O p(O) ≤ max_m V(m) ≤ the one-box-lookahead bound max_m Σ_j π_j E_j(m) u_{t-1}(j)
// (u as in the discrete normaliser). Where that is already close to the best real sequence,
// the discrete branch-and-bound (normalizer_search.hpp) tightens it, pruning against the real
// sequence's value; its result is an upper bound whether or not it finishes.
//
// Refinement. The bound is loose where one box holds the high parts of several components (a
// box next to one mean that reaches towards another). Each round gives every box a weight per
// state: its share of the bound, from the "flow" of the one-box-lookahead bound (add_flow())
// and the surrogate posteriors along the branch-and-bound's best box sequence; then the heaviest
// boxes are split, each where it lowers the bound most: among cuts between the clamped means of
// the components that carry its bound, the one that minimises the larger half's
// Σ_j g_j E_j(half) / Σ_j g_j E_j(box). Splitting never raises any E, so bounds only tighten.
// Refinement stops when every length is exact, at max_rounds or max_boxes, or on a plateau.
//
// Lower bound. Real sequences: a beam search over sequences of component means, the best
// sequence of length t-1 extended by one mean, the length-t prefix of the best length-(t+1)
// sequence, and (in a few rounds) the real sequence inside the best box sequence (every box's
// dominant mean clamped into it); each improved by EM ascent (mean-shift for the Gaussian
// mixture p(O) over the t·D vector O):  o_s ← (Σ_jk r_sjk Λ_jk)^-1 Σ_jk r_sjk Λ_jk μ_jk,
// r_sjk = γ_s(j) w_jk N_jk(o_s) / b_j(o_s), which never decreases p(O). The value reported is
// augur::log_likelihood of the sequence, so it is achieved up to rounding.
//
// Across lengths only max_{t+1} ≤ max_t · β, β = max_j sup_o b_j(o) ≤ max E, carries (p(O, o) =
// Σ_ij α_t(i) a_ij b_j(o) ≤ β p(O)); max_{t+1} ≤ max_t does not hold for densities.
//
// Range: every density is handled in log space; the surrogate table is scaled by its largest
// entry (exp(t·shift) factors out of V) and entries below 1e-300 of it are raised to 1e-300
// (raising an entry keeps it an upper bound), so e^±700 densities neither overflow nor vanish.
#include "augur/core/density_normalizer.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "augur/core/density_algorithms.hpp"
#include "density_steps.hpp"
#include "forward_step.hpp"
#include "normalizer_search.hpp"

namespace augur {
namespace {

using detail::DensityTables;
using detail::kNegInf;
using detail::log_sum_exp;
using detail::Prefix;
using detail::WeightedHmm;

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Surrogate entries are kept at or above this fraction of the largest (rounded up).
constexpr double kSurrogateFloor = 1e-300;

std::size_t index(std::size_t row, std::size_t width, std::size_t column) {
  return row * width + column;
}

// ---------------------------------------------------------------------------------------------
// Boxes

/// A partition of R^D into closed axis-aligned boxes (bounds may be ±inf) whose union is R^D:
/// it starts as one box, and a split replaces a box by two that cover it.
class Boxes {
 public:
  explicit Boxes(int dimensions)
      : d_(static_cast<std::size_t>(dimensions)), lo_(d_, -kInf), hi_(d_, kInf) {}

  int size() const { return static_cast<int>(lo_.size() / d_); }
  const double* lo(int box) const { return lo_.data() + static_cast<std::size_t>(box) * d_; }
  const double* hi(int box) const { return hi_.data() + static_cast<std::size_t>(box) * d_; }

  /// The first box that holds `o` (there is one for every finite o).
  int locate(const double* o) const {
    for (int box = 0; box < size(); ++box) {
      bool inside = true;
      for (std::size_t d = 0; d < d_ && inside; ++d) {
        inside = lo(box)[d] <= o[d] && o[d] <= hi(box)[d];
      }
      if (inside) return box;
    }
    return -1;
  }

  /// `box` becomes its part with o_dim ≤ at; the part with o_dim ≥ at is appended, its index
  /// returned. @pre lo < at < hi in `dim`.
  int split(int box, int dim, double at) {
    const std::size_t begin = static_cast<std::size_t>(box) * d_;
    for (std::size_t d = 0; d < d_; ++d) {
      lo_.push_back(lo_[begin + d]);
      hi_.push_back(hi_[begin + d]);
    }
    const int added = size() - 1;
    hi_[begin + static_cast<std::size_t>(dim)] = at;
    lo_[static_cast<std::size_t>(added) * d_ + static_cast<std::size_t>(dim)] = at;
    return added;
  }

  /// Splits the box holding `center` so that the part holding it lies within center ± radius.
  void carve(const double* center, const double* radius) {
    int box = locate(center);
    for (std::size_t d = 0; d < d_; ++d) {
      const double below = center[d] - radius[d];
      const double above = center[d] + radius[d];
      if (lo(box)[d] < below && below < center[d]) box = split(box, static_cast<int>(d), below);
      if (center[d] < above && above < hi(box)[d]) split(box, static_cast<int>(d), above);
    }
  }

 private:
  std::size_t d_;
  std::vector<double> lo_;
  std::vector<double> hi_;
};

/// log sup over the box [lo, hi] of w_c N(o; μ_c, σ²_c) for component c = j·K + k: the mean
/// clamped into the box. -inf (never NaN) when the box is astronomically far from the mean.
double log_sup_component(const DensityTables& tables, std::size_t c, const double* lo,
                         const double* hi) {
  const std::size_t width = static_cast<std::size_t>(tables.dimensions);
  const double* mean = tables.means.data() + c * width;
  const double* precision = tables.precisions.data() + c * width;
  double squared = 0.0;
  for (std::size_t d = 0; d < width; ++d) {
    const double difference = std::clamp(mean[d], lo[d], hi[d]) - mean[d];
    if (difference != 0.0) squared += difference * difference * precision[d];
  }
  return tables.log_norm[c] - 0.5 * squared;
}

/// The surrogate of a partition: log sups per component (NK × M, column-major by box) and per
/// state (N × M), and the scaled table E = exp(log sup − shift) (floored) the search runs on.
struct Surrogate {
  Eigen::MatrixXd component_log_sup;
  Eigen::MatrixXd state_log_sup;
  Eigen::MatrixXd E;
  double shift = 0.0;
};

void fill_box(const DensityTables& tables, const Boxes& boxes, int box, Surrogate& surrogate) {
  const int n = tables.states;
  const int k = tables.components;
  for (int j = 0; j < n; ++j) {
    for (int c = 0; c < k; ++c) {
      const std::size_t component = index(static_cast<std::size_t>(j), static_cast<std::size_t>(k),
                                          static_cast<std::size_t>(c));
      surrogate.component_log_sup(static_cast<Eigen::Index>(component), box) =
          log_sup_component(tables, component, boxes.lo(box), boxes.hi(box));
    }
    surrogate.state_log_sup(j, box) = log_sum_exp(
        surrogate.component_log_sup.col(box).data() + static_cast<std::ptrdiff_t>(j) * k, k);
  }
}

/// Recomputes the columns of boxes [first, M) and rebuilds E.
void update_surrogate(const DensityTables& tables, const Boxes& boxes, int first,
                      Surrogate& surrogate) {
  const int m = boxes.size();
  surrogate.component_log_sup.conservativeResize(tables.states * tables.components, m);
  surrogate.state_log_sup.conservativeResize(tables.states, m);
  for (int box = first; box < m; ++box) fill_box(tables, boxes, box, surrogate);
  surrogate.shift = surrogate.state_log_sup.maxCoeff();
  // Every box has a finite sup for the state whose mean it holds, so shift is finite.
  surrogate.E = (surrogate.state_log_sup.array() - surrogate.shift).exp().max(kSurrogateFloor);
}

/// The starting partition: a box of ±1 standard deviation around every component mean.
Boxes initial_boxes(const DensityTables& tables) {
  Boxes boxes(tables.dimensions);
  const std::size_t width = static_cast<std::size_t>(tables.dimensions);
  std::vector<double> radius(width);
  const std::size_t count = tables.means.size() / width;
  for (std::size_t c = 0; c < count; ++c) {
    for (std::size_t d = 0; d < width; ++d) {
      radius[d] = 1.0 / std::sqrt(tables.precisions[c * width + d]);
    }
    boxes.carve(tables.means.data() + c * width, radius.data());
  }
  return boxes;
}

// ---------------------------------------------------------------------------------------------
// Splitting

struct Cut {
  int dim = -1;
  double at = 0.0;
  double score = 1.0;  // the larger half's share of the box's bound
};

/// The cut of `box` that lowers Σ_j g_j E_j most (see the file comment), given state weights g.
Cut best_cut(const DensityTables& tables, const Boxes& boxes, int box, const double* log_sup,
             const Eigen::VectorXd& g) {
  const int n = tables.states;
  const int k = tables.components;
  const std::size_t width = static_cast<std::size_t>(tables.dimensions);
  const double total = g.sum();
  Cut best;
  if (!(total > 0.0)) return best;
  // share_c: component c's part of Σ_j g_j E_j(box) / Σ_j g_j (Σ over c of it is 1).
  struct Share {
    std::size_t component;
    double share;
  };
  std::vector<Share> shares;
  for (int j = 0; j < n; ++j) {
    if (!(g(j) > 0.0)) continue;
    const double state = log_sum_exp(log_sup + static_cast<std::ptrdiff_t>(j) * k, k);
    if (state == kNegInf) continue;  // nothing of this state's density reaches the box
    for (int c = 0; c < k; ++c) {
      const std::size_t component = static_cast<std::size_t>(j * k + c);
      const double share = g(j) / total * std::exp(log_sup[component] - state);
      if (share > 1e-15) shares.push_back({component, share});
    }
  }
  std::sort(shares.begin(), shares.end(),
            [](const Share& x, const Share& y) { return x.share > y.share; });
  if (shares.size() > 8) shares.resize(8);
  double kept = 0.0;
  for (const Share& s : shares) kept += s.share;
  const double rest = std::max(0.0, 1.0 - kept);  // shares left out count as unchanged

  const double* lo = boxes.lo(box);
  const double* hi = boxes.hi(box);
  std::vector<double> points;
  std::vector<double> cuts;
  for (std::size_t d = 0; d < width; ++d) {
    points.clear();
    for (const Share& s : shares) {
      points.push_back(std::clamp(tables.means[s.component * width + d], lo[d], hi[d]));
    }
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    cuts.clear();
    for (std::size_t p = 1; p < points.size(); ++p) {
      for (double q : {1.0 / 64, 1.0 / 8, 0.5, 7.0 / 8, 63.0 / 64}) {
        const double at = points[p - 1] + (points[p] - points[p - 1]) * q;
        if (lo[d] < at && at < hi[d]) cuts.push_back(at);
      }
    }
    for (double at : cuts) {
      double below = rest;
      double above = rest;
      for (const Share& s : shares) {
        const double mean = tables.means[s.component * width + d];
        const double precision = tables.precisions[s.component * width + d];
        const double now = std::clamp(mean, lo[d], hi[d]) - mean;
        const double low = std::clamp(mean, lo[d], at) - mean;
        const double high = std::clamp(mean, at, hi[d]) - mean;
        below += s.share * std::exp(-0.5 * precision * (low * low - now * now));
        above += s.share * std::exp(-0.5 * precision * (high * high - now * now));
      }
      const double score = std::max(below, above);
      if (score < best.score) best = Cut{static_cast<int>(d), at, score};
    }
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// Real sequences and EM ascent

/// EM (mean-shift) ascent of p(O), with a scaled linear forward-backward: each step's component
/// densities are divided by the largest of them (as DensityForwardFilter does), so nothing
/// overflows; responsibilities below 1e-300 of a step's largest are lost, which only makes the
/// proposal a little less good. The value that counts is evaluated by augur::log_likelihood.
class Ascent {
 public:
  explicit Ascent(const DensityTables& tables) : tables_(tables) {
    const std::size_t nk = static_cast<std::size_t>(tables.states * tables.components);
    const std::size_t width = static_cast<std::size_t>(tables.dimensions);
    scaled_precision_.resize(nk * width);
    for (std::size_t d = 0; d < width; ++d) {
      double largest = 0.0;
      for (std::size_t c = 0; c < nk; ++c) {
        largest = std::max(largest, tables.precisions[c * width + d]);
      }
      for (std::size_t c = 0; c < nk; ++c) {
        scaled_precision_[c * width + d] = tables.precisions[c * width + d] / largest;
      }
    }
  }

  /// Improves `o` in place by up to `iterations` EM steps, stopping once a step gains less than
  /// `stop_gain` in log p. Returns the last log p (by this forward pass), -inf if impossible.
  double run(FeatureSequence& o, std::size_t iterations, double stop_gain) {
    double log_p = forward_backward(o);
    FeatureSequence next;
    for (std::size_t it = 0; it < iterations && log_p > kNegInf; ++it) {
      next = o;
      update(next);
      const double value = forward_backward(next);
      if (!(value > log_p)) {
        forward_backward(o);  // keep the tables of the sequence kept
        break;
      }
      const double gain = value - log_p;
      o.swap(next);
      log_p = value;
      if (gain < stop_gain) break;
    }
    return log_p;
  }

 private:
  /// Fills the within-state component posteriors, the scaled densities, α̂ and β̂ for `o`;
  /// returns log p(o). Each step's component densities are divided by the largest among the
  /// states the step can reach (predicted weight > 0); unreachable states get 0, which changes
  /// nothing (they have no weight in α̂, and β̂ matters only where α̂ > 0).
  double forward_backward(const FeatureSequence& o) {
    const int n = tables_.states;
    const int k = tables_.components;
    const std::size_t un = static_cast<std::size_t>(n);
    const std::size_t nk = un * static_cast<std::size_t>(k);
    const std::size_t length = static_cast<std::size_t>(o.rows());
    component_.resize(length * nk);
    b_.resize(length * un);
    alpha_.resize(length * un);
    beta_.resize(length * un);
    scale_.resize(length);
    predicted_.resize(un);
    double log_p = 0.0;
    for (std::size_t s = 0; s < length; ++s) {
      double* component = component_.data() + s * nk;
      double largest = kNegInf;
      for (int j = 0; j < n; ++j) {
        double predicted = 0.0;
        if (s == 0) {
          predicted = tables_.pi[static_cast<std::size_t>(j)];
        } else {
          for (int i = 0; i < n; ++i) {
            predicted +=
                alpha_[(s - 1) * un + i] * tables_.A[index(static_cast<std::size_t>(i), un, j)];
          }
        }
        predicted_[j] = predicted;
        if (!(predicted > 0.0)) continue;
        double* own = component + static_cast<std::size_t>(j) * k;
        tables_.log_component_densities(j, o.row(static_cast<Eigen::Index>(s)).data(), own);
        for (int c = 0; c < k; ++c) largest = std::max(largest, own[c]);
      }
      if (largest == kNegInf) return kNegInf;
      double sum = 0.0;
      for (int j = 0; j < n; ++j) {
        double* own = component + static_cast<std::size_t>(j) * k;
        double b = 0.0;
        if (predicted_[j] > 0.0) {
          for (int c = 0; c < k; ++c) {
            own[c] = std::exp(own[c] - largest);
            b += own[c];
          }
          // w_jk N_jk(o) / b_j(o): the posterior of component k within state j.
          if (b > 0.0) {
            for (int c = 0; c < k; ++c) own[c] /= b;
          }
        } else {
          std::fill(own, own + k, 0.0);
        }
        b_[s * un + j] = b;
        alpha_[s * un + j] = predicted_[j] * b;
        sum += alpha_[s * un + j];
      }
      if (!(sum > 0.0)) return kNegInf;
      for (int j = 0; j < n; ++j) alpha_[s * un + j] /= sum;
      scale_[s] = sum;
      log_p += largest + std::log(sum);
    }
    for (int j = 0; j < n; ++j) beta_[(length - 1) * un + j] = 1.0;
    for (std::size_t s = length - 1; s-- > 0;) {
      for (int i = 0; i < n; ++i) {
        double sum = 0.0;
        for (int j = 0; j < n; ++j) {
          sum += tables_.A[index(static_cast<std::size_t>(i), un, j)] * b_[(s + 1) * un + j] *
                 beta_[(s + 1) * un + j];
        }
        beta_[s * un + i] = sum / scale_[s + 1];
      }
    }
    return log_p;
  }

  /// One EM step from the tables of the last forward_backward():
  /// o_sd ← Σ_jk r_sjk λ_jkd μ_jkd / Σ_jk r_sjk λ_jkd, r_sjk = γ_s(j) w_jk N_jk(o_s) / b_j(o_s).
  void update(FeatureSequence& o) {
    const int n = tables_.states;
    const int k = tables_.components;
    const std::size_t width = static_cast<std::size_t>(tables_.dimensions);
    const std::size_t un = static_cast<std::size_t>(n);
    const std::size_t nk = un * static_cast<std::size_t>(k);
    numerator_.resize(width);
    denominator_.resize(width);
    for (Eigen::Index s = 0; s < o.rows(); ++s) {
      const std::size_t row = static_cast<std::size_t>(s) * un;
      const double* component = component_.data() + static_cast<std::size_t>(s) * nk;
      std::fill(numerator_.begin(), numerator_.end(), 0.0);
      std::fill(denominator_.begin(), denominator_.end(), 0.0);
      double total = 0.0;
      for (int j = 0; j < n; ++j) total += alpha_[row + j] * beta_[row + j];
      if (!(total > 0.0)) continue;
      for (int j = 0; j < n; ++j) {
        const double gamma = alpha_[row + j] * beta_[row + j] / total;
        if (!(gamma > 0.0)) continue;
        for (int c = 0; c < k; ++c) {
          const std::size_t index_c = static_cast<std::size_t>(j * k + c);
          const double r = gamma * component[index_c];
          if (!(r > 0.0)) continue;
          for (std::size_t d = 0; d < width; ++d) {
            const double weight = r * scaled_precision_[index_c * width + d];
            numerator_[d] += weight * tables_.means[index_c * width + d];
            denominator_[d] += weight;
          }
        }
      }
      for (std::size_t d = 0; d < width; ++d) {
        const double value = numerator_[d] / denominator_[d];
        if (denominator_[d] > 0.0 && std::isfinite(value)) {
          o(s, static_cast<Eigen::Index>(d)) = value;
        }
      }
    }
  }

  const DensityTables& tables_;
  std::vector<double> scaled_precision_;  // precision / the largest precision of its feature
  std::vector<double> component_;         // w_jk N_jk(o_s) / b_j(o_s), T × N·K
  std::vector<double> b_;                 // b_j(o_s) / the step's largest, T × N
  std::vector<double> predicted_;         // scratch: P(q_s = j | o_1..s-1)
  std::vector<double> alpha_;
  std::vector<double> beta_;
  std::vector<double> scale_;
  std::vector<double> numerator_;
  std::vector<double> denominator_;
};

/// The real sequence of component means behind a sequence of "points" (component indices).
FeatureSequence means_sequence(const DensityTables& tables, const std::vector<int>& points) {
  const Eigen::Index width = tables.dimensions;
  FeatureSequence o(static_cast<Eigen::Index>(points.size()), width);
  for (std::size_t s = 0; s < points.size(); ++s) {
    for (Eigen::Index d = 0; d < width; ++d) {
      o(static_cast<Eigen::Index>(s), d) =
          tables.means[static_cast<std::size_t>(points[s]) * static_cast<std::size_t>(width) +
                       static_cast<std::size_t>(d)];
    }
  }
  return o;
}

/// The weighted HMM whose symbols are the component means and whose emissions are the real
/// densities there, E_j(p) = b_j(μ_p) (scaled by their largest); its sequences are real ones.
struct MeansProblem {
  Eigen::MatrixXd E;
  explicit MeansProblem(const DensityTables& tables) {
    const int n = tables.states;
    const int points = tables.states * tables.components;
    Eigen::MatrixXd log_e(n, points);
    std::vector<double> scratch(static_cast<std::size_t>(tables.padded_components));
    std::vector<double> out(static_cast<std::size_t>(n));
    for (int p = 0; p < points; ++p) {
      tables.log_densities(tables.means.data() + static_cast<std::size_t>(p) *
                                                     static_cast<std::size_t>(tables.dimensions),
                           out.data(), scratch.data());
      for (int j = 0; j < n; ++j) log_e(j, p) = out[static_cast<std::size_t>(j)];
    }
    // Raised to 1e-300 of the largest, so that a state far below the others still continues
    // sequences (this only proposes them: each is evaluated exactly).
    E = (log_e.array() - log_e.maxCoeff()).exp().max(kSurrogateFloor);
  }
};

/// log γ̄_s(j) of the surrogate on one box sequence, in log space: N per step, row-major.
std::vector<double> surrogate_posteriors(const DensityTables& tables, const Surrogate& surrogate,
                                         const std::vector<int>& boxes) {
  const int n = tables.states;
  const std::size_t un = static_cast<std::size_t>(n);
  const std::size_t length = boxes.size();
  std::vector<double> log_alpha(length * un);
  std::vector<double> log_beta(length * un, 0.0);
  std::vector<double> terms(un);
  for (std::size_t s = 0; s < length; ++s) {
    for (int j = 0; j < n; ++j) {
      double predicted = 0.0;
      if (s == 0) {
        predicted = tables.log_pi[static_cast<std::size_t>(j)];
      } else {
        for (int i = 0; i < n; ++i) {
          terms[static_cast<std::size_t>(i)] =
              log_alpha[(s - 1) * un + i] + tables.log_A[index(static_cast<std::size_t>(i), un, j)];
        }
        predicted = log_sum_exp(terms.data(), n);
      }
      log_alpha[s * un + j] = predicted + surrogate.state_log_sup(j, boxes[s]);
    }
  }
  for (std::size_t s = length - 1; s-- > 0;) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        terms[static_cast<std::size_t>(j)] =
            tables.log_A[index(static_cast<std::size_t>(i), un, j)] +
            surrogate.state_log_sup(j, boxes[s + 1]) + log_beta[(s + 1) * un + j];
      }
      log_beta[s * un + i] = log_sum_exp(terms.data(), n);
    }
  }
  for (std::size_t s = 0; s < length; ++s) {
    for (int j = 0; j < n; ++j) log_alpha[s * un + j] += log_beta[s * un + j];
    detail::log_normalize(log_alpha.data() + s * un, n);
  }
  return log_alpha;
}

/// The real sequence inside a box sequence: at each step the mean of the component that carries
/// most of the surrogate there, clamped into the box.
FeatureSequence witness_sequence(const DensityTables& tables, const Boxes& boxes,
                                 const Surrogate& surrogate, const std::vector<int>& sequence,
                                 const std::vector<double>& log_gamma) {
  const int n = tables.states;
  const int k = tables.components;
  const std::size_t width = static_cast<std::size_t>(tables.dimensions);
  FeatureSequence o(static_cast<Eigen::Index>(sequence.size()), static_cast<Eigen::Index>(width));
  for (std::size_t s = 0; s < sequence.size(); ++s) {
    const int box = sequence[s];
    double best = kNegInf;
    std::size_t chosen = 0;
    for (int j = 0; j < n; ++j) {
      for (int c = 0; c < k; ++c) {
        const std::size_t component = static_cast<std::size_t>(j * k + c);
        const double value = log_gamma[s * static_cast<std::size_t>(n) + j] +
                             surrogate.component_log_sup(static_cast<Eigen::Index>(component), box);
        if (value > best) {
          best = value;
          chosen = component;
        }
      }
    }
    for (std::size_t d = 0; d < width; ++d) {
      o(static_cast<Eigen::Index>(s), static_cast<Eigen::Index>(d)) =
          std::clamp(tables.means[chosen * width + d], boxes.lo(box)[d], boxes.hi(box)[d]);
    }
  }
  return o;
}

// ---------------------------------------------------------------------------------------------
// The normaliser

class DensityNormalizer {
 public:
  DensityNormalizer(const DensityHmm& hmm, std::size_t max_length,
                    const DensityNormalizerOptions& options)
      : hmm_(hmm),
        tables_(*hmm.tables()),
        max_length_(max_length),
        options_(options),
        tolerance_(std::max(0.0, options.relative_tolerance)),
        ascent_(tables_),
        best_(max_length + 1),
        polished_(max_length + 1, false),
        lower_(max_length + 1, kNegInf),
        upper_(max_length + 1, kInf) {}

  std::vector<NormalizerBound> run() {
    seed_lower_bounds();
    Boxes boxes = initial_boxes(tables_);
    Surrogate surrogate;
    update_surrogate(tables_, boxes, 0, surrogate);
    std::vector<double> history;  // Σ_t of the gaps after every round
    for (std::size_t round = 0;; ++round) {
      round_ = round;
      const Eigen::MatrixXd weights = bound_round(boxes, surrogate);
      history.push_back(total_gap());
      // A plateau: kPlateauRounds rounds gained less than kPlateauGain of the gap between them.
      if (history.size() > kPlateauRounds &&
          history.back() > (1.0 - kPlateauGain) * history[history.size() - 1 - kPlateauRounds]) {
        break;
      }
      if (!(weights.sum() > 0.0)) break;  // every length exact
      if (round == options_.max_rounds) break;
      if (static_cast<std::size_t>(boxes.size()) >= options_.max_boxes) break;
      const int before = boxes.size();
      refine(boxes, surrogate, weights);
      if (boxes.size() == before) break;  // nothing left that a cut improves
    }
    std::vector<NormalizerBound> bounds;
    bounds.reserve(max_length_);
    for (std::size_t t = 1; t <= max_length_; ++t) {
      // Bounds that meet within the tolerance (or cross by rounding) are the exact value. Bounds
      // that cross by more could only come from a bug, and are returned as they are.
      NormalizerBound bound{lower_[t], upper_[t], std::abs(upper_[t] - lower_[t]) <= tolerance_};
      if (bound.exact) bound.log_upper = bound.log_lower;
      bounds.push_back(bound);
    }
    return bounds;
  }

 private:
  /// Whether the bounds of length t meet; crossing ones (a bug) count too, so that nothing is
  /// spent on them.
  bool exact(std::size_t t) const { return upper_[t] - lower_[t] <= tolerance_; }

  double total_gap() const {
    double total = 0.0;
    for (std::size_t t = 1; t <= max_length_; ++t) {
      if (!exact(t)) total += upper_[t] - lower_[t];
    }
    return total;
  }

  /// Ascends `o` (until a step gains less than kCoarseGain) and keeps it for length t if it
  /// beats the best so far. With `trial`, only a few steps are spent unless it gets ahead.
  void consider(std::size_t t, FeatureSequence o, bool trial = false) {
    const std::size_t iterations = options_.ascent_iterations;
    if (trial) {
      if (ascent_.run(o, std::min<std::size_t>(iterations, kTrialIterations), kCoarseGain) <
          lower_[t]) {
        return;
      }
    }
    if (ascent_.run(o, iterations, kCoarseGain) == kNegInf) return;
    const double value = log_likelihood(hmm_, o);
    if (value > lower_[t]) {
      lower_[t] = value;
      best_[t] = std::move(o);
      polished_[t] = false;
    }
  }

  /// Once the bounds of length t are close, runs its best sequence's ascent to convergence.
  void polish(std::size_t t) {
    if (polished_[t] || !(upper_[t] - lower_[t] <= kPolishGap)) return;
    polished_[t] = true;
    FeatureSequence o = best_[t];
    ascent_.run(o, options_.ascent_iterations, 1e-3 * tolerance_);
    const double value = log_likelihood(hmm_, o);
    if (value > lower_[t]) {
      lower_[t] = value;
      best_[t] = std::move(o);
    }
  }

  /// Lower bounds before any box: means sequences, extensions, prefixes.
  void seed_lower_bounds() {
    const MeansProblem means(tables_);
    const WeightedHmm weighted{hmm_.pi(), hmm_.A(), means.E};
    const std::vector<Prefix> beam = detail::beam_search(
        weighted, max_length_, std::max<std::size_t>(options_.beam_width, 1), true);
    for (std::size_t t = 1; t <= max_length_; ++t) {
      if (beam[t].symbols.size() == t) consider(t, means_sequence(tables_, beam[t].symbols));
      if (t > 1 && lower_[t - 1] > kNegInf) consider(t, extend(best_[t - 1]));
    }
    for (std::size_t t = max_length_; t-- > 1;) {
      if (!(lower_[t + 1] > kNegInf)) continue;
      FeatureSequence prefix = best_[t + 1].topRows(static_cast<Eigen::Index>(t));
      if (log_likelihood(hmm_, prefix) > lower_[t]) consider(t, std::move(prefix));
    }
  }

  /// `o` followed by the component mean that makes the longer sequence most likely.
  FeatureSequence extend(const FeatureSequence& o) const {
    DensityForwardFilter filter(hmm_);
    for (Eigen::Index s = 0; s < o.rows(); ++s) filter.add(o.row(s).data());
    const Eigen::VectorXd predicted = hmm_.A().transpose() * filter.state_probabilities();
    const std::size_t width = static_cast<std::size_t>(tables_.dimensions);
    const std::size_t points = tables_.means.size() / width;
    std::vector<double> log_b(static_cast<std::size_t>(tables_.states));
    std::vector<double> scratch(static_cast<std::size_t>(tables_.padded_components));
    double best = kNegInf;
    std::size_t chosen = 0;
    std::vector<double> terms(static_cast<std::size_t>(tables_.states));
    for (std::size_t p = 0; p < points; ++p) {
      tables_.log_densities(tables_.means.data() + p * width, log_b.data(), scratch.data());
      // log Σ_j P(q_{t+1} = j | o) b_j(μ_p), in log space whatever the range.
      for (int j = 0; j < tables_.states; ++j) {
        terms[static_cast<std::size_t>(j)] =
            (predicted(j) > 0.0 ? std::log(predicted(j)) : kNegInf) +
            log_b[static_cast<std::size_t>(j)];
      }
      const double value = log_sum_exp(terms.data(), tables_.states);
      if (value > best) {
        best = value;
        chosen = p;
      }
    }
    FeatureSequence longer(o.rows() + 1, o.cols());
    longer.topRows(o.rows()) = o;
    for (std::size_t d = 0; d < width; ++d) {
      longer(o.rows(), static_cast<Eigen::Index>(d)) = tables_.means[chosen * width + d];
    }
    return longer;
  }

  /// Bounds every length not yet exact over the current boxes. Returns, per box, the state
  /// weights g (N × M) of the refinement (all zero when every length is exact): for each length
  /// still inexact, the surrogate posteriors along its best box sequence and the "flow" of its
  /// one-box-lookahead bound (add_flow()).
  Eigen::MatrixXd bound_round(const Boxes& boxes, const Surrogate& surrogate) {
    const int n = tables_.states;
    Eigen::MatrixXd weights = Eigen::MatrixXd::Zero(n, boxes.size());
    std::size_t longest = 0;
    for (std::size_t t = 1; t <= max_length_; ++t) {
      if (!exact(t)) longest = t;
    }
    if (longest == 0) return weights;
    const WeightedHmm weighted{hmm_.pi(), hmm_.A(), surrogate.E};
    const detail::ContinuationBound u = detail::continuation_bound(weighted, longest, 1, true);
    const double shift = surrogate.shift;
    // The one-box-lookahead bound of every length, certified by itself. The branch-and-bound is
    // only worth its cost where that bound is already close to the real sequence found (on
    // separated models), and the beam it starts from (also the source of the witnesses) only
    // where it runs or in the rounds that try witnesses.
    const bool trial_round = (round_ & (round_ - 1)) == 0;  // rounds 0, 1, 2, 4, 8, ...
    bool need_beam = trial_round;
    for (std::size_t t = 1; t <= longest; ++t) {
      const double scale = static_cast<double>(t) * shift;  // V = exp(t · shift) · V_scaled
      if (t > 1) upper_[t] = std::min(upper_[t], upper_[t - 1] + shift);
      if (exact(t)) continue;
      const Eigen::VectorXd root = weighted.pi.cwiseProduct(u.scaled[t - 1]);
      upper_[t] = std::min(upper_[t], std::log((weighted.E.transpose() * root).maxCoeff()) +
                                          u.log_scale[t - 1] + scale);
      polish(t);
      if (!exact(t) && upper_[t] - lower_[t] <= kSearchGap) need_beam = true;
    }
    std::vector<Prefix> beam;
    if (need_beam) {
      beam = detail::beam_search(weighted, longest, std::max<std::size_t>(options_.beam_width, 1),
                                 true);
    }
    NormalizerOptions search_options;
    search_options.node_budget = options_.node_budget;
    search_options.relative_tolerance = tolerance_;
    detail::BranchAndBound search(weighted, u, search_options, true);
    for (std::size_t t = 1; t <= longest; ++t) {
      const double scale = static_cast<double>(t) * shift;
      if (t > 1) upper_[t] = std::min(upper_[t], upper_[t - 1] + shift);
      if (exact(t)) continue;
      std::vector<int> sequence;
      if (!beam.empty() && upper_[t] - lower_[t] <= kSearchGap) {
        detail::BranchAndBound::Result result = search.run(t, beam[t], lower_[t] - scale);
        upper_[t] = std::min(upper_[t], result.log_upper + scale);
        polish(t);
        if (exact(t)) continue;
        sequence = std::move(result.best.symbols);
      } else if (trial_round) {
        sequence = beam[t].symbols;
      }
      if (sequence.size() == t) {
        const std::vector<double> log_gamma = surrogate_posteriors(tables_, surrogate, sequence);
        // The real sequence inside the best box sequence; it rarely beats the ascents from the
        // means, so it is tried in few rounds.
        if (trial_round) {
          consider(t, witness_sequence(tables_, boxes, surrogate, sequence, log_gamma), true);
        }
        for (std::size_t s = 0; s < t; ++s) {
          for (int j = 0; j < n; ++j) {
            weights(j, sequence[s]) += std::exp(log_gamma[s * static_cast<std::size_t>(n) + j]);
          }
        }
      }
      if (!exact(t)) add_flow(weighted, u, t, weights);
    }
    return weights;
  }

  /// The flow of the one-box-lookahead bound of length t, max_m Σ_j π_j E_j(m) u_{t-1}(j) with
  /// u_r(s) = max_m Σ_j a_sj E_j(m) u_{r-1}(j): at the first step the box m attaining the root
  /// maximum gets the normalised terms π_j E_j(m) u_{t-1}(j), which become the weights ρ of the
  /// states there; at each later step, state s of weight ρ(s) passes it on through the box that
  /// attains u_r(s). Each weight is the share of the bound carried by E_j(m) at that step (the
  /// derivative of its log), so the boxes with large weights are where cuts lower the bound.
  void add_flow(const WeightedHmm& weighted, const detail::ContinuationBound& u, std::size_t t,
                Eigen::MatrixXd& weights) const {
    const Eigen::VectorXd root = weighted.pi.cwiseProduct(u.scaled[t - 1]);
    Eigen::Index first = 0;
    (weighted.E.transpose() * root).maxCoeff(&first);
    Eigen::VectorXd rho = root.cwiseProduct(weighted.E.col(first));
    if (!(rho.sum() > 0.0)) return;
    rho /= rho.sum();
    weights.col(first) += rho;
    Eigen::VectorXd next(rho.size());
    for (std::size_t step = 2; step <= t; ++step) {
      const std::size_t r = t - step + 1;  // u_r(s) covers this step and the t - step after it
      next.setZero();
      for (Eigen::Index s = 0; s < rho.size(); ++s) {
        if (!(rho(s) > 0.0)) continue;
        const int box = u.best_symbol[r][static_cast<std::size_t>(s)];
        Eigen::VectorXd terms = weighted.A.row(s)
                                    .transpose()
                                    .cwiseProduct(weighted.E.col(box))
                                    .cwiseProduct(u.scaled[r - 1]);
        const double sum = terms.sum();
        if (!(sum > 0.0)) continue;
        terms *= rho(s) / sum;
        weights.col(box) += terms;
        next += terms;
      }
      const double total = next.sum();
      if (!(total > 0.0)) return;
      rho = next / total;
    }
  }

  /// Splits the boxes with refinement weight where a cut lowers their bound, the heaviest first.
  void refine(Boxes& boxes, Surrogate& surrogate, const Eigen::MatrixXd& weights) {
    const int m = boxes.size();
    std::vector<int> order;
    const double heaviest = weights.colwise().sum().maxCoeff();
    for (int box = 0; box < m; ++box) {
      if (weights.col(box).sum() > kRelevantWeight * heaviest) order.push_back(box);
    }
    std::sort(order.begin(), order.end(), [&](int x, int y) {
      const double wx = weights.col(x).sum();
      const double wy = weights.col(y).sum();
      return wx != wy ? wx > wy : x < y;
    });
    std::vector<double> log_sup(static_cast<std::size_t>(tables_.states * tables_.components));
    std::vector<bool> changed(static_cast<std::size_t>(m), false);
    for (int box : order) {
      int piece = box;
      for (int level = 0; level < kSplitsPerBox; ++level) {
        if (static_cast<std::size_t>(boxes.size()) >= options_.max_boxes) break;
        for (std::size_t c = 0; c < log_sup.size(); ++c) {
          log_sup[c] = log_sup_component(tables_, c, boxes.lo(piece), boxes.hi(piece));
        }
        const Eigen::VectorXd g = weights.col(box);
        const Cut cut = best_cut(tables_, boxes, piece, log_sup.data(), g);
        if (cut.dim < 0 || !(cut.score < 1.0 - 1e-3 * tolerance_)) break;
        const int added = boxes.split(piece, cut.dim, cut.at);
        if (piece < m) changed[static_cast<std::size_t>(piece)] = true;
        // Go on with the half that keeps more of the bound.
        piece = larger_half(boxes, piece, added, g);
      }
    }
    if (boxes.size() == m) return;
    surrogate.component_log_sup.conservativeResize(tables_.states * tables_.components,
                                                   boxes.size());
    surrogate.state_log_sup.conservativeResize(tables_.states, boxes.size());
    for (int box = 0; box < m; ++box) {
      if (changed[static_cast<std::size_t>(box)]) fill_box(tables_, boxes, box, surrogate);
    }
    update_surrogate(tables_, boxes, m, surrogate);
  }

  /// Of two boxes, the one with the larger Σ_j g_j E_j.
  int larger_half(const Boxes& boxes, int a, int b, const Eigen::VectorXd& g) const {
    auto value = [&](int box) {
      const int k = tables_.components;
      std::vector<double> terms(static_cast<std::size_t>(tables_.states));
      std::vector<double> log_sup(static_cast<std::size_t>(k));
      for (int j = 0; j < tables_.states; ++j) {
        for (int c = 0; c < k; ++c) {
          log_sup[static_cast<std::size_t>(c)] = log_sup_component(
              tables_, static_cast<std::size_t>(j * k + c), boxes.lo(box), boxes.hi(box));
        }
        terms[static_cast<std::size_t>(j)] =
            (g(j) > 0.0 ? std::log(g(j)) : kNegInf) + log_sum_exp(log_sup.data(), k);
      }
      return log_sum_exp(terms.data(), tables_.states);
    };
    return value(b) > value(a) ? b : a;
  }

  /// A box is cut at most this many times per round (each time the half keeping more).
  static constexpr int kSplitsPerBox = 4;
  /// Refinement stops once kPlateauRounds rounds in a row have closed less than kPlateauGain of
  /// the summed gap.
  static constexpr std::size_t kPlateauRounds = 4;
  static constexpr double kPlateauGain = 0.02;
  /// The branch-and-bound runs for a length once its one-box-lookahead bound is this close.
  static constexpr double kSearchGap = 0.05;
  /// Ascents stop at this gain per step until the bounds are within kPolishGap (then they run
  /// to 1e-3 of the tolerance); a trial ascent of a surrogate witness takes kTrialIterations.
  static constexpr double kCoarseGain = 1e-7;
  static constexpr double kPolishGap = 1e-3;
  static constexpr std::size_t kTrialIterations = 10;
  /// Boxes with less than this fraction of the heaviest box's refinement weight are left alone.
  static constexpr double kRelevantWeight = 1e-3;

  const DensityHmm& hmm_;
  const DensityTables& tables_;
  const std::size_t max_length_;
  const DensityNormalizerOptions& options_;
  const double tolerance_;
  Ascent ascent_;
  std::vector<FeatureSequence> best_;  // the best real sequence of each length
  std::vector<bool> polished_;         // whether its ascent ran to convergence
  std::vector<double> lower_;          // its log p (log_likelihood)
  std::vector<double> upper_;          // the certified upper bound so far
  std::size_t round_ = 0;              // the refinement round under way
};

std::string format_number(double x) {
  std::ostringstream out;
  out.precision(10);
  out << x;
  return out.str();
}

}  // namespace

std::vector<NormalizerBound> compute_density_normalizer(const DensityHmm& hmm,
                                                        std::size_t max_length,
                                                        const DensityNormalizerOptions& options) {
  if (max_length == 0) return {};
  return DensityNormalizer(hmm, max_length, options).run();
}

std::optional<Error> check_density_normalizer(const DensityHmm& hmm,
                                              const std::vector<NormalizerBound>& bounds) {
  if (bounds.empty()) return std::nullopt;
  const DensityTables& tables = *hmm.tables();
  const std::size_t length = bounds.size();
  // Real sequences: a small beam over component means, each given a short ascent.
  const MeansProblem means(tables);
  const std::vector<Prefix> beam =
      detail::beam_search(WeightedHmm{hmm.pi(), hmm.A(), means.E}, length, 16, true);
  Ascent ascent(tables);
  // The admissible one-box-lookahead bound over the starting partition.
  const Boxes boxes = initial_boxes(tables);
  Surrogate surrogate;
  update_surrogate(tables, boxes, 0, surrogate);
  const std::vector<double> upper =
      detail::simple_upper_bounds(WeightedHmm{hmm.pi(), hmm.A(), surrogate.E}, length);
  auto slack = [](double x) { return std::isfinite(x) ? 1e-9 * std::max(1.0, std::abs(x)) : 0.0; };
  for (std::size_t k = 0; k < length; ++k) {
    const NormalizerBound& bound = bounds[k];
    const std::string where = "/normalizer/" + std::to_string(k);
    const std::string t = "t = " + std::to_string(k + 1);
    double achieved = kNegInf;
    if (beam[k + 1].symbols.size() == k + 1) {
      FeatureSequence o = means_sequence(tables, beam[k + 1].symbols);
      ascent.run(o, 8, 1e-12);
      achieved = log_likelihood(hmm, o);
    }
    if (bound.log_upper < achieved - slack(achieved)) {
      return Error("augur.model.402", "<input>", where,
                   t + ": log_upper " + format_number(bound.log_upper) +
                       " is below the log density of a real sequence (" + format_number(achieved) +
                       "), so it is not an upper bound for this HMM");
    }
    const double reachable = upper[k] + static_cast<double>(k + 1) * surrogate.shift;
    if (bound.log_lower > reachable + slack(reachable)) {
      return Error("augur.model.402", "<input>", where,
                   t + ": log_lower " + format_number(bound.log_lower) +
                       " is above what any sequence can reach (" + format_number(reachable) + ")");
    }
    if (bound.exact && bound.log_upper - bound.log_lower > slack(bound.log_upper)) {
      return Error("augur.model.402", "<input>", where,
                   t + ": marked exact, but log_lower " + format_number(bound.log_lower) +
                       " differs from log_upper " + format_number(bound.log_upper));
    }
  }
  return std::nullopt;
}

}  // namespace augur
