// normalizer.cpp: max_O P(O_1..t | λ) for t = 1..T by best-first branch-and-bound over prefixes.
//
// The search, for one target length t:
//   - A node is a prefix O_1..k, held as log P(O_1..k) plus the normalised forward vector
//     α̂_k = α_k / Σ α_k (Rabiner 1989, eqs. 19-20 with the scaling of section V.A), so nothing
//     underflows however long t is.
//   - Its upper bound is P(O_1..k) · Σ_s α̂_k(s) u_{t-k}(s), where u_r(s) bounds the best
//     continuation from state s:  max_{O_{k+1..k+r}} P(O_{k+1..k+r} | q_k = s) ≤ u_r(s), with
//         u_0(s) = 1,   u_r(s) = max_o Σ_j a_sj b_j(o) u_{r-1}(j)      (sum over states,
//     max over symbols). Induction on r proves it, because the max over a suffix of a sum is at
//     most the sum of the maxes. u_r ≤ g_r pointwise, where g_r(s) = Σ_j a_sj max_o b_j(o)
//     g_{r-1}(j) is the header's looser form (the max over the symbol sits outside the sum over j
//     instead of inside it), so every node the g-bound prunes is pruned here too, and many more. u
//     is tightened further by taking the max over blocks of up to 4 symbols at once (while M^L ≤
//     4096); see continuation_bound(). With one-symbol lookahead the bound never increases
//     from a node to its children; with longer blocks it can (a child's block starts one symbol
//     later), which best-first search tolerates: every node's bound is admissible for its own
//     subtree, so the search stays exact, and the certified upper bound is the largest bound
//     left unexplored.
//   - A beam search over all lengths at once, and the previous length's optimum extended by its
//     best next symbol, supply the starting lower bound (the incumbent).
//   - Nodes are popped highest bound first (an expanded node keeps its children ranked and has
//     only its best unexpanded one in the heap); children whose bound cannot beat the incumbent
//     are dropped, length-t children update the incumbent. The search ends, exact, when the best
//     open bound no longer beats the incumbent; or, inexact, when the node budget is spent.
//
// Across lengths: max_{t+1} ≤ max_t, because Σ_o P(O_1..t, o) = P(O_1..t). So upper bounds carry
// forward (upper_{t+1} ≤ upper_t), and lower bounds carry backward (the length-t prefix of the
// sequence behind lower_{t+1} has probability at least exp(lower_{t+1})).
#include "augur/core/normalizer.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <sstream>
#include <string>
#include <vector>

namespace augur {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

double log_or_neg_inf(double x) {
  return x > 0.0 ? std::log(x) : kNegInf;
}

/// u_r for r = 0..max_r, each stored as exp(log_scale[r]) · scaled[r] with max_s scaled[r](s) = 1,
/// so that long horizons do not underflow.
struct ContinuationBound {
  std::vector<Eigen::VectorXd> scaled;
  std::vector<double> log_scale;
};

/// Lookahead blocks are enumerated while M^L stays within this many symbol blocks per step.
constexpr double kMaxLookaheadBlocks = 4096.0;
constexpr int kMaxLookahead = 4;

/// best(s) ← max(best(s), max over blocks o_1..o_level of
/// [A·diag(b(o_1))···A·diag(b(o_level))·tail](s)), i.e. the best block of `level` symbols from
/// state s followed by the continuation bound `tail`.
void block_maximum(const Hmm& hmm, const Eigen::VectorXd& tail, int level, Eigen::VectorXd& best) {
  for (int o = 0; o < hmm.num_symbols(); ++o) {
    const Eigen::VectorXd through = hmm.A() * hmm.B().col(o).cwiseProduct(tail);
    if (level == 1) {
      best = best.cwiseMax(through);
    } else {
      block_maximum(hmm, through, level - 1, best);
    }
  }
}

/// u_0 = 1 and, for r ≥ 1, the tightest of the L-symbol lookahead bounds for L = 1..min(r, Lmax):
///   u_r(s) = min_L  max_{o_1..o_L} Σ_{j_1..j_L} a_{s j_1} b_{j_1}(o_1) ··· a_{j_{L-1} j_L}
///   b_{j_L}(o_L) u_{r-L}(j_L).
/// L = 1 is u_r(s) = max_o Σ_j a_sj b_j(o) u_{r-1}(j). Each is admissible by induction on r (a
/// block chosen for the whole sum is one of the blocks each state may choose), so their minimum is.
/// A longer block is tighter, because one block must serve every path through it.
ContinuationBound continuation_bound(const Hmm& hmm, std::size_t max_r) {
  const Eigen::Index n = hmm.num_states();
  int lookahead = 1;
  while (lookahead < kMaxLookahead &&
         std::pow(static_cast<double>(hmm.num_symbols()), lookahead + 1) <= kMaxLookaheadBlocks) {
    ++lookahead;
  }
  ContinuationBound u;
  u.scaled.reserve(max_r + 1);
  u.log_scale.reserve(max_r + 1);
  u.scaled.push_back(Eigen::VectorXd::Ones(n));
  u.log_scale.push_back(0.0);
  for (std::size_t r = 1; r <= max_r; ++r) {
    const double reference = u.log_scale[r - 1];  // candidates are expressed relative to u_{r-1}
    Eigen::VectorXd next = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
    if (reference == kNegInf) next.setZero();
    for (int level = 1;
         level <= lookahead && static_cast<std::size_t>(level) <= r && reference > kNegInf;
         ++level) {
      Eigen::VectorXd candidate = Eigen::VectorXd::Zero(n);
      block_maximum(hmm, u.scaled[r - level], level, candidate);
      candidate *= std::exp(u.log_scale[r - level] - reference);
      next = next.cwiseMin(candidate);
    }
    const double peak = next.maxCoeff();
    double log_peak = kNegInf;
    if (peak > 0.0) {
      next /= peak;
      log_peak = std::log(peak);
    }
    u.scaled.push_back(std::move(next));
    u.log_scale.push_back(reference + log_peak);
  }
  return u;
}

/// The slack in log space; a negative or NaN option means none.
double search_tolerance(const NormalizerOptions& options) {
  return std::max(0.0, options.relative_tolerance);
}

/// One prefix kept by the beam search: log P(O_1..k) and α̂_k.
struct Prefix {
  double log_probability = kNegInf;
  Eigen::VectorXd alpha;
};

/// Extends a prefix by `symbol`: α_{k+1}(j) = [Σ_i α̂_k(i) a_ij] b_j(o) (Rabiner eq. 20),
/// normalised. `predicted` is Aᵀα̂_k. Returns a prefix with log P = -inf when the symbol is
/// impossible.
Prefix extend(const Prefix& prefix, const Eigen::VectorXd& predicted, const Eigen::MatrixXd& B,
              int symbol) {
  Prefix child;
  child.alpha = predicted.cwiseProduct(B.col(symbol));
  const double scale = child.alpha.sum();
  if (scale > 0.0) {
    child.alpha /= scale;
    child.log_probability = prefix.log_probability + std::log(scale);
  }
  return child;
}

/// The root "prefix": the empty sequence, whose next-state distribution is π rather than Aᵀα̂.
/// Extending it by o gives α_1 = π ∘ b(o) (Rabiner eq. 19).
Eigen::VectorXd predicted_state(const Hmm& hmm, const Prefix& prefix, std::size_t length) {
  if (length == 0) return hmm.pi();
  return hmm.A().transpose() * prefix.alpha;
}

/// Best prefix of every length 1..max_length found by a beam of the `width` most likely prefixes.
std::vector<Prefix> beam_search(const Hmm& hmm, std::size_t max_length, std::size_t width) {
  const int m = hmm.num_symbols();
  width = std::max<std::size_t>(width, 1);
  std::vector<Prefix> best(max_length + 1);
  std::vector<Prefix> beam(1);
  beam[0].log_probability = 0.0;
  beam[0].alpha = hmm.pi();

  struct Candidate {
    double log_probability;
    std::size_t parent;
    int symbol;
  };
  std::vector<Candidate> candidates;
  std::vector<Eigen::VectorXd> predicted;
  for (std::size_t length = 0; length < max_length; ++length) {
    candidates.clear();
    predicted.resize(beam.size());
    for (std::size_t b = 0; b < beam.size(); ++b) {
      predicted[b] = predicted_state(hmm, beam[b], length);
      const Eigen::VectorXd scale = hmm.B().transpose() * predicted[b];  // P(o | prefix)
      for (int o = 0; o < m; ++o) {
        if (scale(o) > 0.0) {
          candidates.push_back({beam[b].log_probability + std::log(scale(o)), b, o});
        }
      }
    }
    // A valid HMM always has a possible next symbol (each row of B sums to 1).
    if (candidates.empty()) break;
    const std::size_t keep = std::min(width, candidates.size());
    // Highest probability first; ties by (parent, symbol) so the result is deterministic.
    std::partial_sort(candidates.begin(), candidates.begin() + static_cast<std::ptrdiff_t>(keep),
                      candidates.end(), [](const Candidate& x, const Candidate& y) {
                        if (x.log_probability != y.log_probability) {
                          return x.log_probability > y.log_probability;
                        }
                        if (x.parent != y.parent) return x.parent < y.parent;
                        return x.symbol < y.symbol;
                      });
    std::vector<Prefix> next_beam;
    next_beam.reserve(keep);
    for (std::size_t c = 0; c < keep; ++c) {
      next_beam.push_back(extend(beam[candidates[c].parent], predicted[candidates[c].parent],
                                 hmm.B(), candidates[c].symbol));
    }
    beam = std::move(next_beam);
    best[length + 1] = beam.front();
  }
  return best;
}

/// Best-first branch-and-bound for one target length.
///
/// An expanded node is a "record": log P of its prefix, its depth, its next-state distribution
/// Aᵀα̂ (π for the root) and its children's symbols sorted by bound, best first. The open list
/// holds at most one entry per record, its best child not yet expanded: popping child k pushes
/// child k+1, whose bound is no larger. That keeps the heap at about one entry per expansion
/// instead of M, which matters because the heap, not the arithmetic, is what runs out of cache.
class BranchAndBound {
 public:
  BranchAndBound(const Hmm& hmm, const ContinuationBound& u, const NormalizerOptions& options)
      : hmm_(hmm),
        u_(u),
        options_(options),
        n_(hmm.num_states()),
        m_(hmm.num_symbols()),
        alpha_(n_),
        predicted_(n_),
        weighted_(n_),
        child_bound_(m_),
        tolerance_(search_tolerance(options)) {}

  struct Result {
    Prefix best;       // the incumbent on return: the best length-t sequence found
    double log_upper;  // certified upper bound on log max_O P(O_1..t)
    bool budget_exhausted;
  };

  /// Searches length `t`, starting from the incumbent `start` (a real length-t sequence).
  Result run(std::size_t t, Prefix start) {
    target_ = t;
    incumbent_ = start.log_probability;
    incumbent_record_ = kNoRecord;
    max_pruned_bound_ = kNegInf;
    records_log_probability_.clear();
    records_depth_.clear();
    records_bound_.clear();
    records_predicted_.clear();
    records_children_.clear();
    records_child_count_.clear();
    open_ = decltype(open_)();

    if (options_.node_budget == 0) {
      const double upper = std::max(start.log_probability, root_bound());
      return Result{std::move(start), upper, true};
    }
    predicted_ = hmm_.pi();
    expand(0.0, 0, std::numeric_limits<double>::infinity());  // the root: the empty prefix, π
    std::size_t expansions = 1;
    bool exhausted = false;
    while (!open_.empty()) {
      const OpenNode top = open_.top();
      if (top.bound <= incumbent_ + tolerance_) break;  // nothing left can win
      if (expansions >= options_.node_budget) {
        exhausted = true;
        break;
      }
      open_.pop();
      offer_child(top.record, top.rank + 1);  // the next sibling takes this one's place
      double log_probability = 0.0;
      materialise(top.record, child_symbol(top.record, top.rank), alpha_, log_probability);
      predicted_.noalias() = hmm_.A().transpose() * alpha_;
      expand(log_probability, records_depth_[top.record] + 1, top.bound);
      ++expansions;
    }

    Result result;
    result.budget_exhausted = exhausted;
    if (incumbent_record_ != kNoRecord) {
      start.alpha.resize(n_);
      materialise(incumbent_record_, incumbent_symbol_, start.alpha, start.log_probability);
    }
    result.best = std::move(start);
    // Every child never opened had a bound ≤ max_pruned_bound_; every open child, and each of
    // its unopened siblings, ≤ the top of the heap.
    double upper = std::max(result.best.log_probability, max_pruned_bound_);
    if (!open_.empty()) upper = std::max(upper, open_.top().bound);
    result.log_upper = upper;
    return result;
  }

  /// The bound of the whole tree before any expansion: max_o Σ_j π_j b_j(o) u_{t-1}(j).
  double root_bound() const {
    const Eigen::VectorXd weighted = hmm_.pi().cwiseProduct(u_.scaled[target_ - 1]);
    const double best = (hmm_.B().transpose() * weighted).maxCoeff();
    return log_or_neg_inf(best) + u_.log_scale[target_ - 1];
  }

 private:
  static constexpr std::uint32_t kNoRecord = std::numeric_limits<std::uint32_t>::max();

  /// The child of rank `rank` (0 = best bound) of an expanded record, not yet expanded itself.
  struct OpenNode {
    double bound;
    std::uint32_t record;
    std::uint32_t rank;
  };
  struct LowerPriority {
    // Highest bound first; among equal bounds the most recently expanded parent (deeper, so it
    // reaches complete sequences and raises the incumbent sooner).
    bool operator()(const OpenNode& x, const OpenNode& y) const {
      if (x.bound != y.bound) return x.bound < y.bound;
      return x.record < y.record;
    }
  };

  int child_symbol(std::uint32_t record, std::uint32_t rank) const {
    return records_children_[static_cast<std::size_t>(record) * m_ + rank];
  }

  Eigen::Map<const Eigen::VectorXd> predicted(std::uint32_t record) const {
    return Eigen::Map<const Eigen::VectorXd>(
        records_predicted_.data() + static_cast<std::size_t>(record) * n_, n_);
  }

  /// α̂ and log P of the child (record, symbol) from the parent's stored Aᵀα̂.
  void materialise(std::uint32_t record, int symbol, Eigen::VectorXd& alpha,
                   double& log_probability) const {
    alpha = predicted(record).cwiseProduct(hmm_.B().col(symbol));
    const double scale = alpha.sum();  // > 0: impossible children are never stored
    alpha /= scale;
    log_probability = records_log_probability_[record] + std::log(scale);
  }

  /// Bound of the child (record, symbol): P(O_1..depth) · Σ_j predicted_j b_j(o) u_remaining(j).
  double child_log_bound(std::uint32_t record, int symbol) const {
    const std::size_t remaining = target_ - records_depth_[record] - 1;
    const double weighted_sum =
        (predicted(record).cwiseProduct(u_.scaled[remaining])).dot(hmm_.B().col(symbol));
    return records_log_probability_[record] + u_.log_scale[remaining] + std::log(weighted_sum);
  }

  /// Opens the child of rank `rank` of `record` if it exists and can still beat the incumbent.
  void offer_child(std::uint32_t record, std::uint32_t rank) {
    if (rank >= records_child_count_[record]) return;
    // The parent's bound holds for the child's subtree too: the smaller of the two is admissible.
    const double bound =
        std::min(child_log_bound(record, child_symbol(record, rank)), records_bound_[record]);
    if (bound > incumbent_ + tolerance_) {
      open_.push({bound, record, rank});
    } else {
      // Its later siblings have smaller bounds still, so this one stands for them all.
      max_pruned_bound_ = std::max(max_pruned_bound_, bound);
    }
  }

  /// Expands the node with log P(O_1..depth) = log_probability and next-state distribution
  /// predicted_ (Σ = 1): complete sequences update the incumbent; otherwise its children are
  /// ranked by bound and the best one is opened.
  void expand(double log_probability, std::size_t depth, double bound) {
    const std::size_t remaining = target_ - depth - 1;  // steps after the child's symbol
    if (remaining == 0) {
      // Children are complete sequences: P(O_1..t) = P(O_1..t-1) · Σ_j predicted_j b_j(o).
      child_bound_.noalias() = hmm_.B().transpose() * predicted_;
      std::uint32_t record = kNoRecord;  // stored only if one of them becomes the incumbent
      for (int o = 0; o < m_; ++o) {
        const double value = log_probability + log_or_neg_inf(child_bound_(o));
        if (value > incumbent_) {
          if (record == kNoRecord) record = push_record(log_probability, depth, bound);
          incumbent_ = value;
          incumbent_record_ = record;
          incumbent_symbol_ = o;
        }
      }
      return;
    }
    weighted_ = predicted_.cwiseProduct(u_.scaled[remaining]);
    child_bound_.noalias() = hmm_.B().transpose() * weighted_;
    const std::uint32_t record = push_record(log_probability, depth, bound);
    int* children = records_children_.data() + static_cast<std::size_t>(record) * m_;
    int count = 0;
    for (int o = 0; o < m_; ++o) {
      if (child_bound_(o) > 0.0) children[count++] = o;  // a zero bound: the child is impossible
    }
    // Best bound first; ties by symbol, so the search is deterministic.
    std::sort(children, children + count, [this](int x, int y) {
      if (child_bound_(x) != child_bound_(y)) return child_bound_(x) > child_bound_(y);
      return x < y;
    });
    records_child_count_.back() = static_cast<std::uint32_t>(count);
    offer_child(record, 0);
  }

  /// Stores the node being expanded (predicted_ and its log P) and returns its index.
  std::uint32_t push_record(double log_probability, std::size_t depth, double bound) {
    const auto record = static_cast<std::uint32_t>(records_depth_.size());
    records_log_probability_.push_back(log_probability);
    records_depth_.push_back(depth);
    records_bound_.push_back(bound);
    records_predicted_.insert(records_predicted_.end(), predicted_.data(), predicted_.data() + n_);
    records_children_.resize(records_children_.size() + static_cast<std::size_t>(m_));
    records_child_count_.push_back(0);
    return record;
  }

  const Hmm& hmm_;
  const ContinuationBound& u_;
  const NormalizerOptions& options_;
  const Eigen::Index n_;
  const int m_;
  Eigen::VectorXd alpha_;        // scratch: α̂ of the node being expanded
  Eigen::VectorXd predicted_;    // scratch: its Aᵀα̂
  Eigen::VectorXd weighted_;     // scratch: predicted ∘ û_remaining
  Eigen::VectorXd child_bound_;  // scratch: per symbol, the (scaled) bound of each child
  const double tolerance_;

  std::size_t target_ = 0;
  double incumbent_ = kNegInf;
  std::uint32_t incumbent_record_ = kNoRecord;
  int incumbent_symbol_ = 0;
  double max_pruned_bound_ = kNegInf;
  // Expanded nodes ("records"), structure of arrays.
  std::vector<double> records_log_probability_;
  std::vector<std::size_t> records_depth_;
  std::vector<double> records_bound_;               // the bound the record had when it was opened
  std::vector<double> records_predicted_;           // N per record: Aᵀα̂ (π for the root)
  std::vector<int> records_children_;               // M per record: symbols, best bound first
  std::vector<std::uint32_t> records_child_count_;  // how many of them are possible
  std::priority_queue<OpenNode, std::vector<OpenNode>, LowerPriority> open_;
};

/// The best length+1 sequence that starts with `prefix`.
Prefix extend_greedily(const Hmm& hmm, const Prefix& prefix, std::size_t length) {
  const Eigen::VectorXd predicted = predicted_state(hmm, prefix, length);
  const Eigen::VectorXd scale = hmm.B().transpose() * predicted;
  Eigen::Index symbol = 0;
  scale.maxCoeff(&symbol);
  return extend(prefix, predicted, hmm.B(), static_cast<int>(symbol));
}

/// The admissible bound u_r with one-symbol lookahead only: log max_O P(O_1..t) ≤ log of
/// max_o Σ_j π_j b_j(o) u_{t-1}(j), for t = 1..max_length. O(T·M·N²).
std::vector<double> simple_upper_bounds(const Hmm& hmm, std::size_t max_length) {
  const Eigen::Index n = hmm.num_states();
  std::vector<double> bounds;
  Eigen::VectorXd u = Eigen::VectorXd::Ones(n);  // u_{t-1}, scaled to max 1
  double log_scale = 0.0;
  for (std::size_t t = 1; t <= max_length; ++t) {
    double best = 0.0;
    for (int o = 0; o < hmm.num_symbols(); ++o) {
      best = std::max(best, hmm.pi().dot(hmm.B().col(o).cwiseProduct(u)));
    }
    bounds.push_back(log_or_neg_inf(best) + log_scale);
    Eigen::VectorXd next = Eigen::VectorXd::Zero(n);
    for (int o = 0; o < hmm.num_symbols(); ++o) {
      next = next.cwiseMax(hmm.A() * hmm.B().col(o).cwiseProduct(u));
    }
    const double peak = next.maxCoeff();
    if (!(peak > 0.0)) {
      bounds.resize(max_length, kNegInf);
      break;
    }
    u = next / peak;
    log_scale += std::log(peak);
  }
  return bounds;
}

}  // namespace

std::optional<Error> check_normalizer(const Hmm& hmm, const std::vector<NormalizerBound>& bounds) {
  if (bounds.empty()) return std::nullopt;
  const std::vector<Prefix> found = beam_search(hmm, bounds.size(), 16);
  const std::vector<double> upper = simple_upper_bounds(hmm, bounds.size());
  auto slack = [](double x) { return std::isfinite(x) ? 1e-9 * std::max(1.0, std::abs(x)) : 0.0; };
  auto format = [](double x) {
    std::ostringstream out;
    out.precision(10);
    out << x;
    return out.str();
  };
  for (std::size_t k = 0; k < bounds.size(); ++k) {
    const NormalizerBound& bound = bounds[k];
    const std::string where = "/normalizer/" + std::to_string(k);
    const std::string t = "t = " + std::to_string(k + 1);
    const double achieved = found[k + 1].log_probability;
    if (bound.log_upper < achieved - slack(achieved)) {
      return Error("augur.model.402", "<input>", where,
                   t + ": log_upper " + format(bound.log_upper) +
                       " is below the log P of a real sequence (" + format(achieved) +
                       "), so it is not an upper bound for this HMM");
    }
    if (bound.log_lower > upper[k] + slack(upper[k])) {
      return Error("augur.model.402", "<input>", where,
                   t + ": log_lower " + format(bound.log_lower) +
                       " is above what any sequence can reach (" + format(upper[k]) + ")");
    }
    if (bound.exact && bound.log_upper - bound.log_lower > slack(bound.log_upper)) {
      return Error("augur.model.402", "<input>", where,
                   t + ": marked exact, but log_lower " + format(bound.log_lower) +
                       " differs from log_upper " + format(bound.log_upper));
    }
  }
  return std::nullopt;
}

std::vector<NormalizerBound> compute_normalizer(const Hmm& hmm, std::size_t max_length,
                                                const NormalizerOptions& options) {
  std::vector<NormalizerBound> bounds;
  if (max_length == 0) return bounds;
  bounds.reserve(max_length);
  const double tolerance = search_tolerance(options);
  const ContinuationBound u = continuation_bound(hmm, max_length);
  const std::vector<Prefix> beam_best = beam_search(hmm, max_length, options.beam_width);
  BranchAndBound search(hmm, u, options);

  Prefix previous_best;         // the optimum (or the best found) for length t-1
  double previous_upper = 0.0;  // log 1: no sequence is more likely than certain
  for (std::size_t t = 1; t <= max_length; ++t) {
    Prefix start = beam_best[t];
    if (t > 1 && previous_best.log_probability > kNegInf) {
      Prefix extended = extend_greedily(hmm, previous_best, t - 1);
      if (extended.log_probability > start.log_probability) start = std::move(extended);
    }
    NormalizerBound bound;
    if (start.log_probability >= previous_upper - tolerance) {
      // The incumbent already meets max_{t-1} ≥ max_t: it is optimal, no search needed.
      bound.log_lower = start.log_probability;
      bound.log_upper = previous_upper;
      previous_best = std::move(start);
    } else {
      BranchAndBound::Result result = search.run(t, std::move(start));
      bound.log_lower = result.best.log_probability;
      bound.log_upper = std::min(result.log_upper, previous_upper);
      previous_best = std::move(result.best);
    }
    bound.exact = false;  // settled below, once the lower bounds have been carried back
    previous_upper = bound.log_upper;
    bounds.push_back(bound);
  }
  // lower_t ≥ lower_{t+1}: the length-t prefix of that sequence is at least as likely.
  for (std::size_t i = max_length - 1; i-- > 0;) {
    bounds[i].log_lower = std::max(bounds[i].log_lower, bounds[i + 1].log_lower);
  }
  for (NormalizerBound& bound : bounds) {
    // Bounds that meet within the tolerance (or cross by rounding) are the exact value.
    bound.exact = bound.log_upper - bound.log_lower <= tolerance;
    if (bound.exact) bound.log_upper = bound.log_lower;
  }
  return bounds;
}

}  // namespace augur
