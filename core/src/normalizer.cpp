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
//
// The search itself (namespace detail, declared in normalizer_search.hpp) never uses that the
// rows of B sum to 1: it runs on any non-negative emission table E, which is how the density
// normaliser (density_normalizer.cpp) bounds its box surrogate. Only compute_normalizer's carry
// across lengths, and its starting upper bound log 1, need a probability.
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

#include "normalizer_search.hpp"

namespace augur {
namespace detail {
namespace {

double log_or_neg_inf(double x) {
  return x > 0.0 ? std::log(x) : kNegInf;
}

/// Lookahead blocks are enumerated while M^L stays within this many symbol blocks per step.
constexpr double kMaxLookaheadBlocks = 4096.0;

/// best(s) ← max(best(s), max over blocks o_1..o_level of
/// [A·diag(E(o_1))···A·diag(E(o_level))·tail](s)), i.e. the best block of `level` symbols from
/// state s followed by the continuation bound `tail`.
void block_maximum(const WeightedHmm& hmm, const Eigen::VectorXd& tail, int level,
                   Eigen::VectorXd& best) {
  for (int o = 0; o < hmm.symbols(); ++o) {
    const Eigen::VectorXd through = hmm.A * hmm.E.col(o).cwiseProduct(tail);
    if (level == 1) {
      best = best.cwiseMax(through);
    } else {
      block_maximum(hmm, through, level - 1, best);
    }
  }
}

/// Extends a prefix by `symbol`: α_{k+1}(j) = [Σ_i α̂_k(i) a_ij] E_j(o) (Rabiner eq. 20),
/// normalised. `predicted` is Aᵀα̂_k. Returns a prefix with log V = -inf when the symbol is
/// impossible. Symbols are not copied.
Prefix extend(const Prefix& prefix, const Eigen::VectorXd& predicted, const Eigen::MatrixXd& E,
              int symbol) {
  Prefix child;
  child.alpha = predicted.cwiseProduct(E.col(symbol));
  const double scale = child.alpha.sum();
  if (scale > 0.0) {
    child.alpha /= scale;
    child.log_probability = prefix.log_probability + std::log(scale);
  }
  return child;
}

/// The root "prefix": the empty sequence, whose next-state distribution is π rather than Aᵀα̂.
/// Extending it by o gives α_1 = π ∘ E(o) (Rabiner eq. 19).
Eigen::VectorXd predicted_state(const WeightedHmm& hmm, const Prefix& prefix, std::size_t length) {
  if (length == 0) return hmm.pi;
  return hmm.A.transpose() * prefix.alpha;
}

}  // namespace

/// u_0 = 1 and, for r ≥ 1, the tightest of the L-symbol lookahead bounds for L = 1..min(r, Lmax):
///   u_r(s) = min_L  max_{o_1..o_L} Σ_{j_1..j_L} a_{s j_1} E_{j_1}(o_1) ··· a_{j_{L-1} j_L}
///   E_{j_L}(o_L) u_{r-L}(j_L).
/// L = 1 is u_r(s) = max_o Σ_j a_sj E_j(o) u_{r-1}(j). Each is admissible by induction on r (a
/// block chosen for the whole sum is one of the blocks each state may choose), so their minimum is.
/// A longer block is tighter, because one block must serve every path through it. Nothing here
/// needs the rows of E to sum to 1.
ContinuationBound continuation_bound(const WeightedHmm& hmm, std::size_t max_r, int max_lookahead,
                                     bool record_symbols) {
  const Eigen::Index n = hmm.states();
  int lookahead = 1;
  while (lookahead < max_lookahead &&
         std::pow(static_cast<double>(hmm.symbols()), lookahead + 1) <= kMaxLookaheadBlocks) {
    ++lookahead;
  }
  ContinuationBound u;
  u.scaled.reserve(max_r + 1);
  u.log_scale.reserve(max_r + 1);
  u.scaled.push_back(Eigen::VectorXd::Ones(n));
  u.log_scale.push_back(0.0);
  record_symbols = record_symbols && max_lookahead == 1;
  if (record_symbols) u.best_symbol.resize(max_r + 1);
  for (std::size_t r = 1; r <= max_r; ++r) {
    const double reference = u.log_scale[r - 1];  // candidates are expressed relative to u_{r-1}
    Eigen::VectorXd next = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
    if (reference == kNegInf) next.setZero();
    if (record_symbols) {
      // The one-symbol bound itself, keeping where each state's maximum is attained.
      next.setZero();
      std::vector<int>& best = u.best_symbol[r];
      best.assign(static_cast<std::size_t>(n), 0);
      if (reference > kNegInf) {
        // through(s, o) = Σ_j a_sj E_j(o) u_{r-1}(j), one matrix product for every symbol.
        const Eigen::MatrixXd through = hmm.A * (u.scaled[r - 1].asDiagonal() * hmm.E);
        for (Eigen::Index s = 0; s < n; ++s) {
          Eigen::Index o = 0;
          next(s) = through.row(s).maxCoeff(&o);
          best[static_cast<std::size_t>(s)] = static_cast<int>(o);
        }
      }
    }
    for (int level = 1; !record_symbols && level <= lookahead &&
                        static_cast<std::size_t>(level) <= r && reference > kNegInf;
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

double search_tolerance(const NormalizerOptions& options) {
  return std::max(0.0, options.relative_tolerance);
}

std::vector<Prefix> beam_search(const WeightedHmm& hmm, std::size_t max_length, std::size_t width,
                                bool track_symbols) {
  const int m = hmm.symbols();
  width = std::max<std::size_t>(width, 1);
  std::vector<Prefix> best(max_length + 1);
  std::vector<Prefix> beam(1);
  beam[0].log_probability = 0.0;
  beam[0].alpha = hmm.pi;

  struct Candidate {
    double log_probability;
    std::size_t parent;
    int symbol;
  };
  std::vector<Candidate> candidates;
  std::vector<Eigen::VectorXd> predicted;
  std::vector<int> symbols;
  // history[k][b] = (parent in beam k-1, symbol) of entry b of the beam after k symbols.
  std::vector<std::vector<std::pair<std::size_t, int>>> history(1);
  for (std::size_t length = 0; length < max_length; ++length) {
    candidates.clear();
    predicted.resize(beam.size());
    for (std::size_t b = 0; b < beam.size(); ++b) {
      predicted[b] = predicted_state(hmm, beam[b], length);
      const Eigen::VectorXd scale = hmm.E.transpose() * predicted[b];  // V(o | prefix)
      symbols.clear();
      for (int o = 0; o < m; ++o) {
        if (scale(o) > 0.0) symbols.push_back(o);
      }
      // Only a parent's `width` best children can be among the `width` best of all.
      if (symbols.size() > width) {
        std::nth_element(
            symbols.begin(), symbols.begin() + static_cast<std::ptrdiff_t>(width), symbols.end(),
            [&scale](int x, int y) { return scale(x) != scale(y) ? scale(x) > scale(y) : x < y; });
        symbols.resize(width);
      }
      for (int o : symbols) {
        candidates.push_back({beam[b].log_probability + std::log(scale(o)), b, o});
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
    if (track_symbols) history.emplace_back();
    for (std::size_t c = 0; c < keep; ++c) {
      next_beam.push_back(extend(beam[candidates[c].parent], predicted[candidates[c].parent], hmm.E,
                                 candidates[c].symbol));
      if (track_symbols) history.back().emplace_back(candidates[c].parent, candidates[c].symbol);
    }
    beam = std::move(next_beam);
    best[length + 1] = beam.front();
    if (track_symbols) {
      std::vector<int>& symbols = best[length + 1].symbols;
      symbols.resize(length + 1);
      std::size_t entry = 0;
      for (std::size_t k = length + 1; k > 0; --k) {
        symbols[k - 1] = history[k][entry].second;
        entry = history[k][entry].first;
      }
    }
  }
  return best;
}

Prefix extend_greedily(const WeightedHmm& hmm, const Prefix& prefix, std::size_t length) {
  const Eigen::VectorXd predicted = predicted_state(hmm, prefix, length);
  const Eigen::VectorXd scale = hmm.E.transpose() * predicted;
  Eigen::Index symbol = 0;
  scale.maxCoeff(&symbol);
  Prefix child = extend(prefix, predicted, hmm.E, static_cast<int>(symbol));
  if (prefix.symbols.size() == length) {
    child.symbols = prefix.symbols;
    child.symbols.push_back(static_cast<int>(symbol));
  }
  return child;
}

std::vector<double> simple_upper_bounds(const WeightedHmm& hmm, std::size_t max_length) {
  const Eigen::Index n = hmm.states();
  std::vector<double> bounds;
  Eigen::VectorXd u = Eigen::VectorXd::Ones(n);  // u_{t-1}, scaled to max 1
  double log_scale = 0.0;
  for (std::size_t t = 1; t <= max_length; ++t) {
    double best = 0.0;
    for (int o = 0; o < hmm.symbols(); ++o) {
      best = std::max(best, hmm.pi.dot(hmm.E.col(o).cwiseProduct(u)));
    }
    bounds.push_back(log_or_neg_inf(best) + log_scale);
    Eigen::VectorXd next = Eigen::VectorXd::Zero(n);
    for (int o = 0; o < hmm.symbols(); ++o) {
      next = next.cwiseMax(hmm.A * hmm.E.col(o).cwiseProduct(u));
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

// ---------------------------------------------------------------------------------------------
// Branch-and-bound

BranchAndBound::BranchAndBound(const WeightedHmm& hmm, const ContinuationBound& u,
                               const NormalizerOptions& options, bool track_symbols)
    : hmm_(hmm),
      u_(u),
      options_(options),
      track_symbols_(track_symbols),
      n_(hmm.states()),
      m_(hmm.symbols()),
      alpha_(n_),
      predicted_(n_),
      weighted_(n_),
      child_bound_(m_),
      tolerance_(search_tolerance(options)) {}

BranchAndBound::Result BranchAndBound::run(std::size_t t, Prefix start, double log_floor) {
  target_ = t;
  incumbent_ = std::max(start.log_probability, log_floor);
  incumbent_record_ = kNoRecord;
  max_pruned_bound_ = kNegInf;
  records_log_probability_.clear();
  records_depth_.clear();
  records_bound_.clear();
  records_predicted_.clear();
  records_parent_.clear();
  records_symbol_.clear();
  records_children_begin_.clear();
  records_children_.clear();
  records_child_count_.clear();
  open_ = decltype(open_)();

  if (options_.node_budget == 0) {
    const double upper = std::max(incumbent_, root_bound());
    return Result{std::move(start), upper, true, 0};
  }
  predicted_ = hmm_.pi;
  // The root: the empty prefix, π.
  expand(0.0, 0, std::numeric_limits<double>::infinity(), kNoRecord, -1);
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
    const int symbol = child_symbol(top.record, top.rank);
    materialise(top.record, symbol, alpha_, log_probability);
    predicted_.noalias() = hmm_.A.transpose() * alpha_;
    expand(log_probability, records_depth_[top.record] + 1, top.bound, top.record, symbol);
    ++expansions;
  }

  Result result;
  result.budget_exhausted = exhausted;
  result.expansions = expansions;
  if (incumbent_record_ != kNoRecord) {
    start.alpha.resize(n_);
    materialise(incumbent_record_, incumbent_symbol_, start.alpha, start.log_probability);
    start.symbols.clear();
    if (track_symbols_) start.symbols = symbols_of(incumbent_record_, incumbent_symbol_);
  }
  result.best = std::move(start);
  // Every child never opened had a bound ≤ max_pruned_bound_; every open child, and each of
  // its unopened siblings, ≤ the top of the heap.
  double upper = std::max(result.best.log_probability, max_pruned_bound_);
  upper = std::max(upper, log_floor);
  if (!open_.empty()) upper = std::max(upper, open_.top().bound);
  result.log_upper = upper;
  return result;
}

double BranchAndBound::root_bound() const {
  const Eigen::VectorXd weighted = hmm_.pi.cwiseProduct(u_.scaled[target_ - 1]);
  const double best = (hmm_.E.transpose() * weighted).maxCoeff();
  return log_or_neg_inf(best) + u_.log_scale[target_ - 1];
}

/// α̂ and log V of the child (record, symbol) from the parent's stored Aᵀα̂.
void BranchAndBound::materialise(std::uint32_t record, int symbol, Eigen::VectorXd& alpha,
                                 double& log_probability) const {
  alpha = predicted(record).cwiseProduct(hmm_.E.col(symbol));
  const double scale = alpha.sum();  // > 0: impossible children are never stored
  alpha /= scale;
  log_probability = records_log_probability_[record] + std::log(scale);
}

/// Bound of the child (record, symbol): V(o_1..depth) · Σ_j predicted_j E_j(o) u_remaining(j).
double BranchAndBound::child_log_bound(std::uint32_t record, int symbol) const {
  const std::size_t remaining = target_ - records_depth_[record] - 1;
  const double weighted_sum =
      (predicted(record).cwiseProduct(u_.scaled[remaining])).dot(hmm_.E.col(symbol));
  return records_log_probability_[record] + u_.log_scale[remaining] + std::log(weighted_sum);
}

/// Opens the child of rank `rank` of `record` if it exists and can still beat the incumbent.
void BranchAndBound::offer_child(std::uint32_t record, std::uint32_t rank) {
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

/// Expands the node with log V(o_1..depth) = log_probability and next-state distribution
/// predicted_ (Σ = 1), reached from record `parent` by `symbol`: complete sequences update the
/// incumbent; otherwise its children that can still beat the incumbent are ranked by bound and
/// the best one is opened.
void BranchAndBound::expand(double log_probability, std::size_t depth, double bound,
                            std::uint32_t parent, int symbol) {
  const std::size_t remaining = target_ - depth - 1;  // steps after the child's symbol
  if (remaining == 0) {
    // Children are complete sequences: V(o_1..t) = V(o_1..t-1) · Σ_j predicted_j E_j(o).
    child_bound_.noalias() = hmm_.E.transpose() * predicted_;
    std::uint32_t record = kNoRecord;  // stored only if one of them becomes the incumbent
    for (int o = 0; o < m_; ++o) {
      const double value = log_probability + log_or_neg_inf(child_bound_(o));
      if (value > incumbent_) {
        if (record == kNoRecord)
          record = push_record(log_probability, depth, bound, parent, symbol);
        incumbent_ = value;
        incumbent_record_ = record;
        incumbent_symbol_ = o;
      }
    }
    return;
  }
  weighted_ = predicted_.cwiseProduct(u_.scaled[remaining]);
  child_bound_.noalias() = hmm_.E.transpose() * weighted_;
  const std::uint32_t record = push_record(log_probability, depth, bound, parent, symbol);
  // A child whose bound cannot beat the incumbent now never will (the incumbent only rises):
  // it is not stored, and the largest such bound is kept in max_pruned_bound_. A zero bound is
  // an impossible child.
  const double offset = log_probability + u_.log_scale[remaining];
  const double threshold = std::exp(incumbent_ + tolerance_ - offset);
  double pruned = 0.0;
  const std::size_t begin = records_children_.size();
  for (int o = 0; o < m_; ++o) {
    const double value = child_bound_(o);
    if (value > threshold) {
      records_children_.push_back(o);
    } else {
      pruned = std::max(pruned, value);
    }
  }
  if (pruned > 0.0) {
    max_pruned_bound_ = std::max(max_pruned_bound_, std::min(offset + std::log(pruned), bound));
  }
  // Best bound first; ties by symbol, so the search is deterministic.
  std::sort(records_children_.begin() + static_cast<std::ptrdiff_t>(begin), records_children_.end(),
            [this](int x, int y) {
              if (child_bound_(x) != child_bound_(y)) return child_bound_(x) > child_bound_(y);
              return x < y;
            });
  records_child_count_.back() = static_cast<std::uint32_t>(records_children_.size() - begin);
  offer_child(record, 0);
}

/// Stores the node being expanded (predicted_ and its log V) and returns its index.
std::uint32_t BranchAndBound::push_record(double log_probability, std::size_t depth, double bound,
                                          std::uint32_t parent, int symbol) {
  const auto record = static_cast<std::uint32_t>(records_depth_.size());
  records_log_probability_.push_back(log_probability);
  records_depth_.push_back(depth);
  records_bound_.push_back(bound);
  records_predicted_.insert(records_predicted_.end(), predicted_.data(), predicted_.data() + n_);
  records_parent_.push_back(parent);
  records_symbol_.push_back(symbol);
  records_children_begin_.push_back(records_children_.size());
  records_child_count_.push_back(0);
  return record;
}

/// The symbols of the prefix of `record` followed by `last_symbol`.
std::vector<int> BranchAndBound::symbols_of(std::uint32_t record, int last_symbol) const {
  std::vector<int> symbols(records_depth_[record] + 1);
  symbols.back() = last_symbol;
  for (std::uint32_t r = record; records_parent_[r] != kNoRecord; r = records_parent_[r]) {
    symbols[records_depth_[r] - 1] = records_symbol_[r];
  }
  return symbols;
}

}  // namespace detail

namespace {

using detail::BranchAndBound;
using detail::kNegInf;
using detail::Prefix;
using detail::WeightedHmm;

}  // namespace

std::optional<Error> check_normalizer(const Hmm& hmm, const std::vector<NormalizerBound>& bounds) {
  if (bounds.empty()) return std::nullopt;
  const WeightedHmm weighted{hmm.pi(), hmm.A(), hmm.B()};
  const std::vector<Prefix> found = detail::beam_search(weighted, bounds.size(), 16);
  const std::vector<double> upper = detail::simple_upper_bounds(weighted, bounds.size());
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
  const double tolerance = detail::search_tolerance(options);
  const WeightedHmm weighted{hmm.pi(), hmm.A(), hmm.B()};
  const detail::ContinuationBound u = detail::continuation_bound(weighted, max_length);
  const std::vector<Prefix> beam_best =
      detail::beam_search(weighted, max_length, options.beam_width);
  BranchAndBound search(weighted, u, options);

  Prefix previous_best;         // the optimum (or the best found) for length t-1
  double previous_upper = 0.0;  // log 1: no sequence is more likely than certain
  for (std::size_t t = 1; t <= max_length; ++t) {
    Prefix start = beam_best[t];
    if (t > 1 && previous_best.log_probability > kNegInf) {
      Prefix extended = detail::extend_greedily(weighted, previous_best, t - 1);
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
